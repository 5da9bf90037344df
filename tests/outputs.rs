//! The written outputs read back by independent readers: OBJ through `tobj`, PLY and STL
//! through minimal parsers written here from the format specifications, TIFF and PNG through
//! the `tiff` and `image` decoders.

use std::path::Path;

use microtexture::capture::Capture;
use microtexture::export::{
    claim_outputs, reconstruct_into, write_reconstruction, ExportOptions, MeshFormats, Outputs,
    OUTPUT_FILES,
};
use microtexture::formats::maps::{read_tiff_grid, NormalConvention};
use microtexture::mesh::MeshOptions;
use microtexture::pipeline::{reconstruct, ReconstructOptions, Reconstruction};
use microtexture::progress::{NoProgress, Timings};
use microtexture_e2e::twill_sample;

fn reconstruct_sample(
    out: &Path,
    step: usize,
    convention: NormalConvention,
) -> (Capture, Reconstruction, serde_json::Value) {
    let capture = Capture::open(&twill_sample()).unwrap();
    let reconstruction =
        reconstruct(&capture, &ReconstructOptions::default(), &mut NoProgress).unwrap();
    let options = ExportOptions {
        normal_convention: convention,
        mesh: MeshOptions {
            step,
            ..MeshOptions::default()
        },
        adaptive: None,
        ..ExportOptions::default()
    };
    let report = write_reconstruction(
        out,
        &reconstruction,
        &Timings::default(),
        &options,
        &mut NoProgress,
    )
    .unwrap();
    (capture, reconstruction, report.json)
}

/// Vertices along one axis of a grid mesh with `step`, including the last row/column.
fn grid_count(n: usize, step: usize) -> usize {
    (n - 1).div_ceil(step) + 1
}

#[test]
fn obj_reads_back_with_tobj_in_millimetres_with_uvs() {
    let dir = tempfile::tempdir().unwrap();
    let step = 3;
    let (capture, reconstruction, _) =
        reconstruct_sample(dir.path(), step, NormalConvention::OpenGl);
    let (models, materials) = tobj::load_obj(
        dir.path().join("mesh.obj"),
        &tobj::LoadOptions {
            triangulate: true,
            single_index: true,
            ..Default::default()
        },
    )
    .unwrap();
    let mesh = &models[0].mesh;
    let (w, h) = (capture.width(), capture.height());
    let expected = grid_count(w, step) * grid_count(h, step);
    assert_eq!(mesh.positions.len() / 3, expected);
    assert_eq!(mesh.texcoords.len() / 2, expected);
    assert_eq!(
        mesh.indices.len() / 3,
        2 * (grid_count(w, step) - 1) * (grid_count(h, step) - 1)
    );

    // Extents: pixel centres from the first to the last, in mm, centred on the optical axis.
    let pixel = capture.manifest().pixel_size_mm as f32;
    let axis = |c: usize| {
        mesh.positions
            .iter()
            .skip(c)
            .step_by(3)
            .fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)))
    };
    let half_x = (w - 1) as f32 / 2.0 * pixel;
    let half_y = (h - 1) as f32 / 2.0 * pixel;
    let (x, y, z) = (axis(0), axis(1), axis(2));
    assert!(
        (x.0 + half_x).abs() < 1e-4 && (x.1 - half_x).abs() < 1e-4,
        "x extent {x:?}"
    );
    assert!(
        (y.0 + half_y).abs() < 1e-4 && (y.1 - half_y).abs() < 1e-4,
        "y extent {y:?}"
    );
    let (lo, hi) = reconstruction.texture.height_field().range_mm();
    assert!(
        z.0 >= lo - 1e-6 && z.1 <= hi + 1e-6 && z.1 - z.0 > 0.5 * (hi - lo),
        "z extent {z:?} vs {lo}..{hi}"
    );
    assert!(mesh.texcoords.iter().all(|&t| (0.0..=1.0).contains(&t)));

    let materials = materials.unwrap();
    assert_eq!(materials[0].diffuse_texture.as_deref(), Some("albedo.png"));
}

fn ply_counts(bytes: &[u8]) -> (usize, usize) {
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .expect("PLY header end")
        + 11;
    let header = std::str::from_utf8(&bytes[..end]).unwrap();
    assert!(
        header.starts_with("ply\nformat binary_little_endian 1.0\n"),
        "{header}"
    );
    let element = |name: &str| -> usize {
        header
            .lines()
            .find_map(|l| l.strip_prefix(&format!("element {name} ")))
            .unwrap()
            .parse()
            .unwrap()
    };
    let (vertices, faces) = (element("vertex"), element("face"));
    // Vertex record size from its property list; faces are `uchar 3` + 3 int32 each.
    let vertex_header = header
        .split("element vertex")
        .nth(1)
        .unwrap()
        .split("element face")
        .next()
        .unwrap();
    let vertex_size: usize = vertex_header
        .lines()
        .filter_map(|l| l.strip_prefix("property "))
        .map(|p| match p.split_whitespace().next().unwrap() {
            "float" | "int" | "uint" | "float32" | "int32" => 4,
            "uchar" | "char" | "uint8" => 1,
            "double" => 8,
            other => panic!("unexpected PLY type {other}"),
        })
        .sum();
    let face_start = end + vertices * vertex_size;
    assert_eq!(bytes.len(), face_start + faces * 13, "PLY body size");
    for f in 0..faces {
        let record = &bytes[face_start + f * 13..face_start + f * 13 + 13];
        assert_eq!(record[0], 3);
        for i in 0..3 {
            let index =
                u32::from_le_bytes(record[1 + 4 * i..5 + 4 * i].try_into().unwrap()) as usize;
            assert!(index < vertices);
        }
    }
    (vertices, faces)
}

#[test]
fn ply_and_stl_parse_and_agree_on_triangles() {
    let dir = tempfile::tempdir().unwrap();
    let (capture, _, report) = reconstruct_sample(dir.path(), 2, NormalConvention::OpenGl);
    let (vertices, faces) = ply_counts(&std::fs::read(dir.path().join("mesh.ply")).unwrap());
    assert_eq!(
        vertices,
        grid_count(capture.width(), 2) * grid_count(capture.height(), 2)
    );

    let stl = std::fs::read(dir.path().join("mesh.stl")).unwrap();
    let triangles = u32::from_le_bytes(stl[80..84].try_into().unwrap()) as usize;
    assert_eq!(stl.len(), 84 + triangles * 50);
    assert_eq!(triangles, faces);
    assert_eq!(report["mesh"]["triangles"].as_u64(), Some(faces as u64));
    // Facet normals point up (toward the camera) on a height field.
    let upward = (0..triangles)
        .filter(|t| {
            f32::from_le_bytes(stl[84 + t * 50 + 8..84 + t * 50 + 12].try_into().unwrap()) > 0.0
        })
        .count();
    assert_eq!(upward, triangles);
}

#[test]
fn height_tiff_equals_the_solver_array_and_the_report_matches_it() {
    let dir = tempfile::tempdir().unwrap();
    let (_, reconstruction, report) = reconstruct_sample(dir.path(), 4, NormalConvention::OpenGl);
    let written = read_tiff_grid(&dir.path().join("height.tiff")).unwrap();
    assert_eq!(written, reconstruction.texture.height_field().heights_mm);
    let (lo, hi) = reconstruction.texture.height_field().range_mm();
    assert_eq!(report["height_min_mm"].as_f64(), Some(lo as f64));
    assert_eq!(report["height_max_mm"].as_f64(), Some(hi as f64));

    // height.png maps min → 0 and max → 65535.
    let png = image::open(dir.path().join("height.png"))
        .unwrap()
        .into_luma16();
    let (argmin, argmax) = {
        let data = written.as_slice();
        let index = |target: f32| data.iter().position(|&z| z == target).unwrap();
        (index(lo), index(hi))
    };
    let w = written.width();
    assert_eq!(
        png.get_pixel((argmin % w) as u32, (argmin / w) as u32).0[0],
        0
    );
    assert_eq!(
        png.get_pixel((argmax % w) as u32, (argmax / w) as u32).0[0],
        65535
    );

    for field in [
        "width",
        "height",
        "pixel_size_mm",
        "light_model",
        "residual",
        "statistics",
        "timings_ms",
    ] {
        assert!(!report[field].is_null(), "report.json lacks {field}");
    }
    let stats = &report["statistics"]["height"];
    let std = stats["std_dev"].as_f64().unwrap();
    assert!((std - reconstruction.texture.height_field().rms_mm()).abs() < 1e-6 * std.max(1e-9));
}

#[test]
fn normal_png_encodes_normals_in_opengl_and_directx_conventions() {
    let gl_dir = tempfile::tempdir().unwrap();
    let (_, reconstruction, _) = reconstruct_sample(gl_dir.path(), 4, NormalConvention::OpenGl);
    let dx_dir = tempfile::tempdir().unwrap();
    reconstruct_sample(dx_dir.path(), 4, NormalConvention::DirectX);
    let gl = image::open(gl_dir.path().join("normals.png"))
        .unwrap()
        .into_rgb16();
    let dx = image::open(dx_dir.path().join("normals.png"))
        .unwrap()
        .into_rgb16();
    let normals = &reconstruction.texture.normals();
    let decode = |v: u16| v as f32 / 65535.0 * 2.0 - 1.0;
    for (i, n) in normals.as_slice().iter().enumerate().step_by(97) {
        let (x, y) = ((i % normals.width()) as u32, (i / normals.width()) as u32);
        let (g, d) = (gl.get_pixel(x, y).0, dx.get_pixel(x, y).0);
        for c in 0..3 {
            assert!((decode(g[c]) - n[c]).abs() <= 2.0 / 65535.0);
        }
        assert!(
            (decode(d[1]) + n[1]).abs() <= 2.0 / 65535.0,
            "DirectX flips green"
        );
        assert_eq!((g[0], g[2]), (d[0], d[2]));
    }
}

/// The names in a folder, sorted.
fn folder_listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Reconstructs the sample into `out` through `reconstruct_into` (what the CLI runs), recording
/// every progress report.
fn recorded_reconstruction(out: &Path, export: &ExportOptions) -> Vec<(f64, String)> {
    let capture = Capture::open(&twill_sample()).unwrap();
    let mut heard = Vec::new();
    let claim = claim_outputs(out, export).unwrap();
    reconstruct_into(
        claim,
        &capture,
        &ReconstructOptions::default(),
        export,
        &Timings::default(),
        &mut |fraction: f64, stage: &str| {
            heard.push((fraction, stage.to_owned()));
            true
        },
    )
    .unwrap();
    heard
}

#[test]
fn progress_of_a_reconstruction_rises_to_one_with_a_step_for_every_file_written() {
    for formats in [MeshFormats::ALL, MeshFormats::NONE] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let export = ExportOptions {
            outputs: Outputs::ALL.with_meshes_only(formats),
            ..ExportOptions::default()
        };
        let heard = recorded_reconstruction(&out, &export);
        assert!(
            heard.windows(2).all(|w| w[0].0 <= w[1].0),
            "{formats}: progress went back: {heard:?}"
        );
        assert_eq!(heard.first().map(|(f, _)| *f), Some(0.0), "{heard:?}");
        assert_eq!(heard.last(), Some(&(1.0, "done".to_owned())), "{heard:?}");
        // The write stage: one report before the files, then one as each is complete. What is
        // on disk decides how many: every file but report.json (written after the analysis)
        // and mesh.mtl (written with mesh.obj).
        let write: Vec<f64> = heard
            .iter()
            .filter(|(_, stage)| stage == "write")
            .map(|(fraction, _)| *fraction)
            .collect();
        let files_on_disk = folder_listing(&out)
            .into_iter()
            .filter(|name| name != "report.json" && name != "mesh.mtl")
            .count();
        assert_eq!(write.len(), 1 + files_on_disk, "{formats}: {heard:?}");
        assert!(
            write.windows(2).all(|w| w[0] < w[1]),
            "{formats}: every file written moves the progress on: {write:?}"
        );
        // The write spans most of the bar, not a single point of it.
        assert!(write[write.len() - 1] - write[0] > 0.4, "{write:?}");
    }
}

#[test]
fn a_cancel_during_the_write_leaves_no_output_folder() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let capture = Capture::open(&twill_sample()).unwrap();
    let export = ExportOptions::default();
    let claim = claim_outputs(&out, &export).unwrap();
    let mut writes = 0;
    let result = reconstruct_into(
        claim,
        &capture,
        &ReconstructOptions::default(),
        &export,
        &Timings::default(),
        &mut |_: f64, stage: &str| {
            writes += usize::from(stage == "write");
            writes < 4
        },
    );
    assert!(
        matches!(result, Err(microtexture::Error::Cancelled)),
        "{result:?}"
    );
    assert!(
        !out.exists(),
        "a cancelled write left {:?}",
        folder_listing(&out)
    );
}

#[test]
fn without_meshes_only_the_maps_are_written_and_the_report_lists_them() {
    let dir = tempfile::tempdir().unwrap();
    let capture = Capture::open(&twill_sample()).unwrap();
    let reconstruction = reconstruct(&capture, &with_reflectance(), &mut NoProgress).unwrap();
    let out = dir.path().join("out");
    let export = |formats| ExportOptions {
        outputs: Outputs::ALL.with_meshes_only(formats),
        replace: true,
        ..ExportOptions::default()
    };
    let write = |formats: MeshFormats| {
        write_reconstruction(
            &out,
            &reconstruction,
            &Timings::default(),
            &export(formats),
            &mut NoProgress,
        )
        .unwrap()
        .json
    };
    let outputs = |report: &serde_json::Value| -> Vec<String> {
        let mut names: Vec<String> = report["outputs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap().to_owned())
            .collect();
        names.sort();
        names
    };
    // A first run with every mesh, then one with STL only, then none, into the same folder:
    // each leaves exactly the files its report lists.
    let all = write(MeshFormats::ALL);
    assert_eq!(outputs(&all), folder_listing(&out));
    assert!(folder_listing(&out).contains(&"mesh.obj".to_owned()));
    let stl: MeshFormats = "stl".parse().unwrap();
    let report = write(stl);
    assert_eq!(outputs(&report), folder_listing(&out));
    assert_eq!(report["mesh"]["formats"], serde_json::json!(["stl"]));
    let report = write(MeshFormats::NONE);
    let listing = folder_listing(&out);
    assert_eq!(outputs(&report), listing);
    assert!(
        listing.iter().all(|name| !name.starts_with("mesh.")),
        "{listing:?}"
    );
    assert!(report["mesh"].is_null(), "{}", report["mesh"]);
    assert_eq!(listing.len(), 14, "{listing:?}"); // the maps (the specular ones too), diagnostics (solver_model.png too), preview, report
}

#[test]
fn an_output_selection_writes_exactly_its_files_and_leaves_the_analysis_out_when_asked() {
    let dir = tempfile::tempdir().unwrap();
    let capture = Capture::open(&twill_sample()).unwrap();
    let reconstruction = reconstruct(&capture, &with_reflectance(), &mut NoProgress).unwrap();
    let out = dir.path().join("out");
    let write = |text: &str| {
        let export = ExportOptions {
            outputs: text.parse().unwrap(),
            replace: true,
            ..ExportOptions::default()
        };
        write_reconstruction(
            &out,
            &reconstruction,
            &Timings::default(),
            &export,
            &mut NoProgress,
        )
        .unwrap()
        .json
    };
    let report = write("height.tiff,stl");
    assert_eq!(
        folder_listing(&out),
        ["height.tiff", "mesh.stl", "report.json"]
    );
    assert!(report["analysis"].is_null(), "{}", report["analysis"]);
    // The report's statistics do not depend on the analysis having run.
    let stored = read_tiff_grid(&out.join("height.tiff")).unwrap();
    let mean =
        stored.as_slice().iter().map(|&v| v as f64).sum::<f64>() / stored.as_slice().len() as f64;
    let reported = report["statistics"]["height"]["mean"].as_f64().unwrap();
    assert!((reported - mean).abs() < 1e-9, "{reported} vs {mean}");
    // Nor does the height range, which height.png is not here to state.
    let lowest = stored
        .as_slice()
        .iter()
        .copied()
        .fold(f32::INFINITY, f32::min);
    let highest = stored
        .as_slice()
        .iter()
        .copied()
        .fold(f32::NEG_INFINITY, f32::max);
    assert!(lowest < highest);
    assert_eq!(report["height_min_mm"].as_f64(), Some(lowest as f64));
    assert_eq!(report["height_max_mm"].as_f64(), Some(highest as f64));
    assert!(report["height_png"].is_null(), "{}", report["height_png"]);

    // Everything but the meshes, into the same folder: the STL of the run before goes.
    let report = write("-meshes");
    let listing = folder_listing(&out);
    assert!(
        listing.iter().all(|name| !name.starts_with("mesh.")),
        "{listing:?}"
    );
    assert_eq!(listing.len(), OUTPUT_FILES.len() - 4, "{listing:?}");
    assert_eq!(report["analysis"]["format"], "microtexture-analysis/1");
    assert_eq!(
        report["statistics"]["height"]["mean"].as_f64().unwrap(),
        reported,
        "the analysis' statistics are the report's"
    );
}

/// The default options with the reflectance fit, so that the specular maps are written too.
fn with_reflectance() -> ReconstructOptions {
    ReconstructOptions {
        reflectance: true,
        ..ReconstructOptions::default()
    }
}
