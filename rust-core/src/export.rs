//! Writing a reconstruction as a folder of files: float and PNG maps, meshes, a preview and
//! `report.json` — all staged and moved into place together, so a failure leaves nothing.
//!
//! Files: `normals.tiff` (f32 unit normals), `normals.png` (16-bit, (n+1)/2, OpenGL +Y up by
//! default), `albedo.png` (8-bit sRGB), `height.tiff` (f32 mm), `height.png` (16-bit, min→0,
//! max→65535; the range is in the report), `residual.tiff` (f32 RMS fit residual),
//! `confidence.tiff` (f32 per-pixel confidence 0..=1, [`crate::solve::confidence`]), `mesh.obj` +
//! `mesh.mtl`, `mesh.ply`, `mesh.stl`, `preview.png`, `report.json`.

use std::path::Path;
use std::time::Instant;

use serde_json::{json, Value};

use crate::analyze::{albedo_grey_statistics, height_statistics};
use crate::atomic::{self, Staging};
use crate::capture::{Capture, ManifestLights, CAPTURE_FORMAT};
use crate::error::Result;
use crate::maps::{self, NormalConvention};
use crate::mesh::{Mesh, MeshOptions, ObjMaterial};
use crate::pipeline::{Reconstruction, Timings};

/// The `format` of `report.json`.
pub const REPORT_FORMAT: &str = "microtexture-report/1";

/// Every file [`write_outputs`] produces.
pub const OUTPUT_FILES: &[&str] = &[
    "normals.tiff",
    "normals.png",
    "albedo.png",
    "height.tiff",
    "height.png",
    "residual.tiff",
    "confidence.tiff",
    "mesh.obj",
    "mesh.mtl",
    "mesh.ply",
    "mesh.stl",
    "preview.png",
    "report.json",
];

/// How to write the outputs.
#[derive(Debug, Clone, Default)]
pub struct ExportOptions {
    pub normal_convention: NormalConvention,
    pub mesh: MeshOptions,
    /// Replace outputs that exist already.
    pub replace: bool,
}

/// The headline numbers of a written report (the full report is `json`).
#[derive(Debug, Clone)]
pub struct Report {
    pub height_min_mm: f64,
    pub height_max_mm: f64,
    /// Earlier stages (`prior`) plus the reconstruction plus writing, ms.
    pub total_ms: f64,
    pub json: Value,
}

/// Writes all outputs of `reconstruction` into `dir`. `prior` holds the times of stages run
/// before the reconstruction (e.g. decoding), reported with the others.
pub fn write_outputs(
    dir: &Path,
    capture: &Capture,
    reconstruction: &Reconstruction,
    prior: &Timings,
    options: &ExportOptions,
) -> Result<Report> {
    let mesh_options = &options.mesh;
    let start = Instant::now();
    let staging = Staging::new(dir, OUTPUT_FILES, options.replace)?;
    let solution = &reconstruction.solution;
    let height = &reconstruction.height;
    let mesh = Mesh::from_height_field(height, Some(&solution.albedo), mesh_options)?;
    let material = ObjMaterial {
        name: "scan".into(),
        albedo_texture: "albedo.png".into(),
        normal_texture: Some("normals.png".into()),
    };

    // Each job reports into its own slot; nothing blocks inside the scope, so this cannot
    // deadlock however few threads the pool has.
    let jobs: Vec<Box<dyn FnOnce() -> Result<()> + Send + '_>> = vec![
        Box::new(|| maps::write_tiff_rgb_f32(&staging.path("normals.tiff"), &solution.normals)),
        Box::new(|| {
            maps::write_normal_png(
                &staging.path("normals.png"),
                &solution.normals,
                options.normal_convention,
            )
        }),
        Box::new(|| maps::write_albedo_png(&staging.path("albedo.png"), &solution.albedo)),
        Box::new(|| maps::write_tiff_f32(&staging.path("height.tiff"), &height.heights_mm)),
        Box::new(|| maps::write_tiff_f32(&staging.path("residual.tiff"), &solution.residual)),
        Box::new(|| maps::write_tiff_f32(&staging.path("confidence.tiff"), &solution.confidence)),
        Box::new(|| mesh.write_obj(&staging.path("mesh.obj"), Some(&material))),
        Box::new(|| mesh.write_ply(&staging.path("mesh.ply"))),
        Box::new(|| mesh.write_stl(&staging.path("mesh.stl"))),
        Box::new(|| {
            maps::write_preview_png(
                &staging.path("preview.png"),
                height,
                &solution.albedo,
                &solution.normals,
            )
        }),
    ];
    let mut results: Vec<Option<Result<()>>> = jobs.iter().map(|_| None).collect();
    let mut height_range = Ok((0f32, 0f32));
    rayon::scope(|scope| {
        for (job, slot) in jobs.into_iter().zip(results.iter_mut()) {
            scope.spawn(move |_| *slot = Some(job()));
        }
        height_range = maps::write_height_png(&staging.path("height.png"), &height.heights_mm);
    });
    results.into_iter().flatten().collect::<Result<Vec<()>>>()?;
    let height_range = height_range?;

    let mut timings = prior.clone();
    timings
        .stages
        .extend(reconstruction.timings.stages.iter().copied());
    timings
        .stages
        .push(("write", start.elapsed().as_secs_f64() * 1e3));
    let report = report_json(
        capture,
        reconstruction,
        &mesh,
        height_range,
        &timings,
        options,
    );
    atomic::write_bytes(
        &staging.path("report.json"),
        (serde_json::to_string_pretty(&report).expect("JSON value") + "\n").as_bytes(),
    )?;
    staging.commit()?;
    Ok(Report {
        height_min_mm: height_range.0 as f64,
        height_max_mm: height_range.1 as f64,
        total_ms: timings.total(),
        json: report,
    })
}

fn report_json(
    capture: &Capture,
    reconstruction: &Reconstruction,
    mesh: &Mesh,
    (min_mm, max_mm): (f32, f32),
    timings: &Timings,
    options: &ExportOptions,
) -> Value {
    let manifest = &capture.manifest();
    let solution = &reconstruction.solution;
    let light_model = match &manifest.lights {
        ManifestLights::Distant { directions, .. } => {
            json!({"type": "distant", "count": directions.len()})
        }
        ManifestLights::Ring { ring, .. } => json!({
            "type": "ring", "count": ring.count, "radius_mm": ring.radius_mm,
            "height_mm": ring.height_mm, "first_azimuth_deg": ring.first_azimuth_deg,
        }),
        ManifestLights::Points {
            positions_mm,
            intensities,
            ..
        } => json!({
            "type": "point_lights", "count": positions_mm.len(),
            "positions_mm": positions_mm, "intensities": intensities,
        }),
    };
    let mut residuals: Vec<f32> = solution.residual.as_slice().to_vec();
    residuals.sort_unstable_by(f32::total_cmp);
    let quantile = |q: f64| residuals[((residuals.len() - 1) as f64 * q).round() as usize];
    let residual_mean = residuals.iter().map(|&r| r as f64).sum::<f64>() / residuals.len() as f64;
    let mut timings_ms = serde_json::Map::new();
    for (stage, ms) in &timings.stages {
        timings_ms.insert((*stage).to_string(), json!(ms));
    }
    timings_ms.insert("total".into(), json!(timings.total()));
    json!({
        "format": REPORT_FORMAT,
        "capture_format": CAPTURE_FORMAT,
        "source": capture.source().as_ref().map(|p| p.display().to_string()),
        "width": capture.width(),
        "height": capture.height(),
        "pixel_size_mm": manifest.pixel_size_mm,
        "encoding": manifest.encoding.as_str(),
        "light_model": light_model,
        "dark_frame": manifest.dark.is_some(),
        "solver": reconstruction.options.solver.as_str(),
        "observations_kept": {
            "lights": capture.frames().len(),
            "min": solution.kept.as_slice().iter().min(),
            "mean": solution.kept.as_slice().iter().map(|&k| k as f64).sum::<f64>()
                / solution.kept.as_slice().len() as f64,
        },
        "confidence_mean": solution.confidence.as_slice().iter().map(|&c| c as f64).sum::<f64>()
            / solution.confidence.as_slice().len() as f64,
        "integration": reconstruction.options.integration.as_str(),
        "plane_removed": reconstruction.options.remove_plane,
        "height_min_mm": min_mm,
        "height_max_mm": max_mm,
        "height_png": {"black_mm": min_mm, "white_mm": max_mm, "bits": 16},
        "normal_convention": options.normal_convention.as_str(),
        "mesh": {
            "step": options.mesh.step,
            "vertices": mesh.positions_mm.len(),
            "triangles": mesh.triangles.len(),
            "units": "mm",
        },
        "residual": {
            "unit": "linear intensity (RMS over lights)",
            "mean": residual_mean,
            "median": quantile(0.5),
            "p95": quantile(0.95),
            "max": quantile(1.0),
        },
        "statistics": {
            "height": height_statistics(reconstruction.height.heights_mm.as_slice()).to_json("mm"),
            "albedo_grey": albedo_grey_statistics(solution.albedo.as_slice()).to_json("linear reflectance"),
        },
        "warnings": capture.warnings(),
        "timings_ms": timings_ms,
        "peak_memory_mib": peak_resident_memory_mib(),
    })
}

/// The process's peak resident set (Linux `VmHWM`), MiB; `None` where unavailable.
fn peak_resident_memory_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}
