//! `microtexture gltf`: a texture folder (or an instrument file) as a glTF 2.0 binary
//! (`microtexture::formats::gltf`): the tile as a plane with the normal map, or the relief as
//! the adaptive mesh, with the measured material (base colour, roughness, specular) embedded.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use microtexture::budget::{bytes, peak_of, PROCESS_BYTES};
use microtexture::formats::gltf::{write_glb, GltfMesh};
use microtexture::formats::source::{source_files, SourceHeader};
use microtexture::mesh::{mesh_memory, AdaptiveOptions, MeshOptions};
use microtexture::staging::FileClaim;

use crate::ui::{admit_source, option_error, printable, CliResult};

/// Peak bytes per pixel of encoding a glTF binary beside the texture: one 8-bit RGBA image
/// at a time (base colour, normal, occlusion–roughness–metallic) and the binary buffer of their
/// PNG encodings (measured: 23–25 MiB of peak for a 0.3 Mpx texture, the process included).
const GLB_BYTES_PER_PIXEL: f64 = 10.0;

/// The library's parameter names of the mesh options, as this command's options.
const OPTION_NAMES: &[(&str, &str)] = &[
    ("mesh error", "--mesh-error-um"),
    ("mesh triangle budget", "--mesh-max-triangles"),
];

#[derive(Clone, Copy, ValueEnum)]
enum MeshKind {
    /// The tile as a flat rectangle with the normal map (4 vertices; the relief is shading).
    Plane,
    /// The relief as the adaptive mesh of the heights, the measured normals at its vertices.
    Adaptive,
}

#[derive(Args)]
pub struct GltfArgs {
    /// A reconstruction or remix output folder (report.json, height.tiff, normals.tiff,
    /// albedo.png, reflectance.tiff where measured), or an instrument file (X3P, SDF, SUR, PLU,
    /// OPD; non-measured points filled by Laplace interpolation).
    input: PathBuf,
    /// The glTF binary to write (`.glb`); positions in metres, the sample's true size.
    #[arg(long)]
    out: PathBuf,
    /// The mesh.
    #[arg(long, value_enum, default_value = "plane")]
    mesh: MeshKind,
    /// Largest vertical deviation of the adaptive mesh from the heights at any pixel centre, µm.
    #[arg(long, default_value_t = AdaptiveOptions::default().max_error_um, allow_negative_numbers = true)]
    mesh_error_um: f64,
    /// Most triangles of the adaptive mesh (it stops there even above the error).
    #[arg(long)]
    mesh_max_triangles: Option<usize>,
    /// Replace an existing file.
    #[arg(long)]
    force: bool,
    /// No summary on stderr.
    #[arg(long)]
    quiet: bool,
}

pub fn run(args: GltfArgs) -> CliResult {
    let mesh = match args.mesh {
        MeshKind::Plane => {
            if args.mesh_max_triangles.is_some() {
                return Err("--mesh-max-triangles applies to --mesh adaptive".into());
            }
            GltfMesh::Plane
        }
        MeshKind::Adaptive => {
            let adaptive = AdaptiveOptions {
                max_error_um: args.mesh_error_um,
                max_triangles: args.mesh_max_triangles,
                ..AdaptiveOptions::default()
            };
            adaptive
                .check()
                .map_err(|e| option_error(e, &[], OPTION_NAMES))?;
            GltfMesh::Adaptive(adaptive)
        }
    };
    if args.out.extension().and_then(|e| e.to_str()) != Some("glb") {
        return Err(format!(
            "--out {}: expected a `.glb` file (glTF 2.0 binary)",
            args.out.display()
        )
        .into());
    }
    // From the source's headers, before any work: the run's memory, then the file claimed
    // (never over the source's own files).
    let work = |size: (usize, usize), opening: u64| {
        let relief = match &mesh {
            GltfMesh::Plane => 0,
            GltfMesh::Adaptive(adaptive) => {
                mesh_memory(size, &MeshOptions::default(), Some(adaptive))
            }
        };
        let encoding = bytes(size.0.saturating_mul(size.1), GLB_BYTES_PER_PIXEL);
        peak_of(
            format!("a glTF binary of {}×{} px", size.0, size.1),
            &[opening, SourceHeader::held_bytes(size) + relief + encoding],
        )
        .plus(PROCESS_BYTES)
    };
    admit_source(&args.input, work)?;
    let claim = FileClaim::new(&args.out, args.force, source_files(&args.input)?)?;
    let texture = crate::ui::open_complete_texture(&args.input, work)?;
    let written = write_glb(&claim.path(), &texture, mesh)?;
    claim.commit()?;
    if !args.quiet {
        let (lo, hi) = written.bounds_m;
        let size_mm = |k: usize| (hi[k] - lo[k]) as f64 * 1e3;
        eprintln!(
            "{:.3} × {:.3} mm ({} vertices, {} triangles{}), {} material, {} bytes: {}",
            size_mm(0),
            size_mm(1),
            written.vertices,
            written.triangles,
            match mesh {
                GltfMesh::Plane => ", relief in the normal map".to_string(),
                GltfMesh::Adaptive(_) =>
                    format!(", within {:.3} µm of the heights", written.deviation_um),
            },
            if written.measured_reflectance {
                "measured roughness and specular"
            } else {
                "matte (no specular maps)"
            },
            written.bytes,
            printable(&args.out.display().to_string())
        );
    }
    Ok(())
}
