//! Writing a [`Texture`] as a folder of files: float and PNG maps, meshes, a preview and
//! `report.json` — all staged and moved into place together, so a failure leaves nothing. A
//! reconstruction adds its [`Diagnostics`] (`residual.tiff`, `confidence.tiff` and the fit's
//! numbers in the report); any other texture (simulated, later remixed) is written the same way
//! without them.
//!
//! Files: `normals.tiff` (f32 unit normals), `normals.png` (16-bit, (n+1)/2, OpenGL +Y up by
//! default), `albedo.png` (8-bit sRGB), `height.tiff` (f32 mm), `height.png` (16-bit, min→0,
//! max→65535; the range is in the report), `residual.tiff` (f32 RMS fit residual),
//! `confidence.tiff` (f32 per-pixel confidence 0..=1, [`crate::solve::confidence`]), `mesh.obj` +
//! `mesh.mtl`, `mesh.ply`, `mesh.stl`, `preview.png`, `report.json`.
//!
//! An [`Analysis`] is written the same way by [`write_analysis`]: `analysis.json`, its plots
//! ([`crate::plots`]) and the haptic card (`haptic.json`, `haptic.png`).

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::{json, Map, Value};

use crate::analysis::haptic::{HapticCard, HapticOptions};
use crate::analysis::{analyze, Analysis, AnalysisOptions};
use crate::capture::frame::{Frame, Samples};
use crate::capture::manifest::lights_summary_json;
use crate::capture::{Capture, CAPTURE_FORMAT};
use crate::color::Encoding;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::heightfield::{check_pixel_size_mm, HeightField};
use crate::maps::{self, NormalConvention};
use crate::mesh::{Mesh, MeshOptions, ObjMaterial};
use crate::pipeline::{reconstruct, Diagnostics, ReconstructOptions, Reconstruction};
use crate::plots;
use crate::preview;
use crate::progress::{Progress, Timings};
use crate::staging::{self, Staging};
use crate::texture::statistics::{albedo_grey_statistics, height_statistics};
use crate::texture::{Provenance, Texture};

/// The `format` of `report.json`.
pub const REPORT_FORMAT: &str = "microtexture-report/1";

/// Every file [`write_reconstruction`] produces.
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
    /// Green channel of `normals.png`.
    pub normal_convention: NormalConvention,
    /// How the meshes are built.
    pub mesh: MeshOptions,
    /// Replace outputs that exist already.
    pub replace: bool,
}

/// The headline numbers of a written report (the full report is `json`).
#[derive(Debug, Clone)]
pub struct Report {
    /// Lowest height, mm (black in `height.png`).
    pub height_min_mm: f64,
    /// Highest height, mm (white in `height.png`).
    pub height_max_mm: f64,
    /// Earlier stages (`prior`) plus the reconstruction plus writing, ms.
    pub total_ms: f64,
    /// The whole `report.json`.
    pub json: Value,
}

/// The files only a reconstruction's [`Diagnostics`] add.
const DIAGNOSTIC_FILES: [&str; 2] = ["residual.tiff", "confidence.tiff"];

/// Writes all outputs of `reconstruction` into `dir`. `prior` holds the times of stages run
/// before the reconstruction (e.g. decoding), reported with the others.
pub fn write_reconstruction(
    dir: &Path,
    reconstruction: &Reconstruction,
    prior: &Timings,
    options: &ExportOptions,
) -> Result<Report> {
    let mut timings = prior.clone();
    timings
        .stages
        .extend(reconstruction.timings.stages.iter().copied());
    write(
        dir,
        &reconstruction.texture,
        Some(&reconstruction.diagnostics),
        timings,
        options,
    )
}

/// An output folder claimed for a reconstruction's outputs ([`claim_outputs`]): no other run
/// writes into it until it is committed or dropped.
#[derive(Debug)]
pub struct OutputClaim(Staging);

/// Claims `dir` for every output of a reconstruction before any work is done: fails at once if
/// another run writes there, or (unless `export.replace`) if an output exists.
pub fn claim_outputs(dir: &Path, export: &ExportOptions) -> Result<OutputClaim> {
    Staging::new(dir, OUTPUT_FILES, export.replace).map(OutputClaim)
}

/// Reconstructs `capture` and writes every output into the claimed folder: what `microtexture
/// reconstruct`, a scan's `--reconstruct` and the C ABI do. Outputs that would replace one of
/// the capture's own files are refused. `prior` holds the times of earlier stages (e.g.
/// decoding); `progress` hears the reconstruction's stages and then `"write"`, and may cancel
/// before writing.
pub fn reconstruct_into(
    claim: OutputClaim,
    capture: &Capture,
    options: &ReconstructOptions,
    export: &ExportOptions,
    prior: &Timings,
    progress: &mut dyn Progress,
) -> Result<(Reconstruction, Report)> {
    let OutputClaim(staging) = claim;
    staging.refuse_inputs(
        OUTPUT_FILES,
        capture.input_files().iter().map(PathBuf::as_path),
    )?;
    let reconstruction = reconstruct(capture, options, progress)?;
    if !progress.report(1.0, "write") {
        return Err(Error::Cancelled);
    }
    let mut timings = prior.clone();
    timings
        .stages
        .extend(reconstruction.timings.stages.iter().copied());
    let report = write_staged(
        staging,
        &reconstruction.texture,
        Some(&reconstruction.diagnostics),
        timings,
        export,
    )?;
    Ok((reconstruction, report))
}

/// Writes the outputs of any texture into `dir`: every file of [`OUTPUT_FILES`] but the
/// reconstruction's diagnostics. `timings` holds the stages that made it.
pub fn write_texture(
    dir: &Path,
    texture: &Texture,
    timings: &Timings,
    options: &ExportOptions,
) -> Result<Report> {
    write(dir, texture, None, timings.clone(), options)
}

fn write(
    dir: &Path,
    texture: &Texture,
    diagnostics: Option<&Diagnostics>,
    timings: Timings,
    options: &ExportOptions,
) -> Result<Report> {
    let files: Vec<&str> = OUTPUT_FILES
        .iter()
        .copied()
        .filter(|f| diagnostics.is_some() || !DIAGNOSTIC_FILES.contains(f))
        .collect();
    let staging = Staging::new(dir, &files, options.replace)?;
    write_staged(staging, texture, diagnostics, timings, options)
}

/// Writes the outputs into a claimed `staging` and commits them.
fn write_staged(
    staging: Staging,
    texture: &Texture,
    diagnostics: Option<&Diagnostics>,
    mut timings: Timings,
    options: &ExportOptions,
) -> Result<Report> {
    let mesh_options = &options.mesh;
    let start = Instant::now();
    let (height, normals, albedo) = (texture.height_field(), texture.normals(), texture.albedo());
    let mesh = Mesh::from_height_field(height, Some(albedo), mesh_options)?;
    let material = ObjMaterial {
        name: "scan".into(),
        albedo_texture: "albedo.png".into(),
        normal_texture: Some("normals.png".into()),
    };
    type Job<'a> = Box<dyn FnOnce() -> Result<()> + Send + 'a>;
    // Each job reports into its own slot; nothing blocks inside the scope, so this cannot
    // deadlock however few threads the pool has.
    let mut jobs: Vec<Job<'_>> = vec![
        Box::new(|| maps::write_tiff_rgb_f32(&staging.path("normals.tiff"), normals)),
        Box::new(|| {
            maps::write_normal_png(
                &staging.path("normals.png"),
                normals,
                options.normal_convention,
            )
        }),
        Box::new(|| maps::write_albedo_png(&staging.path("albedo.png"), albedo)),
        Box::new(|| maps::write_tiff_f32(&staging.path("height.tiff"), &height.heights_mm)),
    ];
    if let Some(diagnostics) = diagnostics {
        jobs.push(Box::new(|| {
            maps::write_tiff_f32(&staging.path("residual.tiff"), &diagnostics.residual)
        }));
        jobs.push(Box::new(|| {
            maps::write_tiff_f32(&staging.path("confidence.tiff"), &diagnostics.confidence)
        }));
    }
    jobs.extend([
        Box::new(|| mesh.write_obj(&staging.path("mesh.obj"), Some(&material))) as Job<'_>,
        Box::new(|| mesh.write_ply(&staging.path("mesh.ply"))),
        Box::new(|| mesh.write_stl(&staging.path("mesh.stl"))),
        Box::new(|| {
            preview::write_preview_png(&staging.path("preview.png"), height, albedo, normals)
        }),
    ]);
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
    timings
        .stages
        .push(("write", start.elapsed().as_secs_f64() * 1e3));
    let analysis = timings.time("analysis", || analyze(texture, &AnalysisOptions::default()));
    let mut report = report_json(texture, diagnostics, &mesh, height_range, &timings, options);
    // The default analysis (plane form, no S/L filter); a texture too small for it is still
    // written, with the reason.
    report["analysis"] = match analysis {
        Ok(analysis) => analysis.to_json(),
        Err(error) => json!({"error": error.to_string()}),
    };
    staging::write_bytes(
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
    texture: &Texture,
    diagnostics: Option<&Diagnostics>,
    mesh: &Mesh,
    (min_mm, max_mm): (f32, f32),
    timings: &Timings,
    options: &ExportOptions,
) -> Value {
    let (width, height) = texture.size();
    let mut report = Map::new();
    let mut put = |key: &str, value: Value| {
        report.insert(key.into(), value);
    };
    put("format", json!(REPORT_FORMAT));
    if diagnostics.is_some() {
        put("capture_format", json!(CAPTURE_FORMAT));
    }
    let source = texture.provenance().sources.first();
    put("source", json!(source.map(|p| p.display().to_string())));
    put("width", json!(width));
    put("height", json!(height));
    put("pixel_size_mm", json!(texture.pixel_size_mm()));
    if let Some(d) = diagnostics {
        put("encoding", json!(d.encoding.as_str()));
        put("light_model", lights_summary_json(&d.lights));
        put("dark_frame", json!(d.dark_frame));
        put("solver", json!(d.options.solver.as_str()));
        let kept = d.kept.as_slice();
        put(
            "observations_kept",
            json!({
                "lights": d.lights.len(),
                "min": kept.iter().min(),
                "mean": kept.iter().map(|&k| k as f64).sum::<f64>() / kept.len() as f64,
            }),
        );
        let confidence = d.confidence.as_slice();
        put(
            "confidence_mean",
            json!(confidence.iter().map(|&c| c as f64).sum::<f64>() / confidence.len() as f64),
        );
        put("plausibility", d.plausibility.to_json());
        put("integration", json!(d.options.integration.as_str()));
        put("plane_removed", json!(d.options.remove_plane));
    }
    put("height_min_mm", json!(min_mm));
    put("height_max_mm", json!(max_mm));
    put(
        "height_png",
        json!({"black_mm": min_mm, "white_mm": max_mm, "bits": 16}),
    );
    put(
        "normal_convention",
        json!(options.normal_convention.as_str()),
    );
    put(
        "mesh",
        json!({
            "step": options.mesh.step,
            "vertices": mesh.positions_mm.len(),
            "triangles": mesh.triangles.len(),
            "units": "mm",
        }),
    );
    if let Some(d) = diagnostics {
        put("residual", residual_json(d));
    }
    put(
        "statistics",
        json!({
            "height": height_statistics(texture.height_field().heights_mm.as_slice()).to_json("mm"),
            "albedo_grey": albedo_grey_statistics(texture.albedo().as_slice()).to_json("linear reflectance"),
        }),
    );
    put("provenance", texture.provenance().to_json());
    if let Some(d) = diagnostics {
        put("warnings", json!(d.warnings));
    }
    let mut timings_ms = Map::new();
    for (stage, ms) in &timings.stages {
        timings_ms.insert((*stage).to_string(), json!(ms));
    }
    timings_ms.insert("total".into(), json!(timings.total()));
    put("timings_ms", Value::Object(timings_ms));
    put(
        "peak_memory_mib",
        json!(crate::progress::peak_resident_memory_mib()),
    );
    Value::Object(report)
}

/// The analysis itself, [`write_analysis`]'s first file.
pub const ANALYSIS_FILE: &str = "analysis.json";
/// The haptic card's numbers.
pub const HAPTIC_FILE: &str = "haptic.json";

/// What [`write_analysis`] writes besides [`ANALYSIS_FILE`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalysisExport {
    /// Draw the plots ([`plots::PLOT_FILES`], and [`plots::HAPTIC_CARD_FILE`] with the card).
    pub plots: bool,
    /// Write the haptic card for a contact sliding so ([`HAPTIC_FILE`]).
    pub haptic: Option<HapticOptions>,
    /// Replace outputs that exist already.
    pub replace: bool,
}

impl Default for AnalysisExport {
    /// Plots and the haptic card at the default sliding; nothing replaced.
    fn default() -> Self {
        AnalysisExport {
            plots: true,
            haptic: Some(HapticOptions::default()),
            replace: false,
        }
    }
}

/// Every file [`write_analysis`] may write.
pub fn analysis_files() -> Vec<&'static str> {
    let mut files = vec![ANALYSIS_FILE, HAPTIC_FILE, plots::HAPTIC_CARD_FILE];
    files.extend(plots::PLOT_FILES);
    files
}

/// Writes `analysis.json` into `dir` (created if missing), with the plots and the haptic card
/// as `export` asks, all or nothing. Existing outputs are replaced only with `export.replace`,
/// and then the analysis files of an earlier run that this one does not write are removed, so
/// the folder never mixes two analyses. The haptic card's options are checked before anything
/// is written.
pub fn write_analysis(dir: &Path, analysis: &Analysis, export: &AnalysisExport) -> Result<()> {
    let card = export
        .haptic
        .map(|options| HapticCard::new(analysis, &options))
        .transpose()?;
    let mut files = vec![ANALYSIS_FILE];
    if card.is_some() {
        files.push(HAPTIC_FILE);
    }
    if export.plots {
        files.extend(plots::PLOT_FILES);
        if card.is_some() {
            files.push(plots::HAPTIC_CARD_FILE);
        }
    }
    let mut staging = Staging::new(dir, &files, export.replace)?;
    if export.replace {
        staging.retire(
            analysis_files()
                .into_iter()
                .filter(|f| !files.contains(f))
                .map(str::to_owned),
        );
    }
    type Job<'a> = Box<dyn FnOnce() -> Result<()> + Send + 'a>;
    let staging_ref = &staging;
    let plot = |file: &'static str, draw: fn(&Analysis) -> Result<plots::Plot>| -> Job<'_> {
        Box::new(move || draw(analysis)?.write_png(&staging_ref.path(file)))
    };
    let mut jobs: Vec<Job<'_>> = vec![Box::new(|| {
        staging::write_json(&staging_ref.path(ANALYSIS_FILE), &analysis.to_json())
    })];
    if let Some(card) = &card {
        jobs.push(Box::new(move || {
            staging::write_json(&staging_ref.path(HAPTIC_FILE), &card.to_json(analysis))
        }));
        if export.plots {
            jobs.push(Box::new(move || {
                plots::haptic_card(card)?.write_png(&staging_ref.path(plots::HAPTIC_CARD_FILE))
            }));
        }
    }
    if export.plots {
        jobs.extend([
            plot(plots::HISTOGRAMS_FILE, plots::histograms),
            plot(plots::ABBOTT_FIRESTONE_FILE, plots::abbott_firestone),
            plot(plots::RADIAL_PSD_FILE, plots::radial_psd),
            plot(plots::PSD_FILE, plots::psd_image),
            plot(plots::FFT_MAGNITUDE_FILE, plots::fft_magnitude_image),
        ]);
    }
    let mut results: Vec<Option<Result<()>>> = jobs.iter().map(|_| None).collect();
    rayon::scope(|scope| {
        for (job, slot) in jobs.into_iter().zip(results.iter_mut()) {
            scope.spawn(move |_| *slot = Some(job()));
        }
    });
    results.into_iter().flatten().collect::<Result<Vec<()>>>()?;
    staging.commit()
}

/// Reads the texture a reconstruction folder holds back: `height.tiff` (mm), `normals.tiff`,
/// `albedo.png` (sRGB, linearised) and `pixel_size_mm` from `report.json`.
pub fn read_texture(dir: &Path) -> Result<Texture> {
    let report_path = dir.join("report.json");
    let text = std::fs::read_to_string(&report_path).map_err(|e| Error::io(&report_path, e))?;
    let format_error = |message: String| Error::Format {
        path: report_path.clone(),
        message,
    };
    let report: Value =
        serde_json::from_str(&text).map_err(|e| format_error(format!("not JSON: {e}")))?;
    if report["format"] != REPORT_FORMAT {
        return Err(format_error(format!(
            "`format` is {}, expected \"{REPORT_FORMAT}\"",
            report["format"]
        )));
    }
    let pixel_size_mm = report["pixel_size_mm"]
        .as_f64()
        .ok_or_else(|| format_error("`pixel_size_mm` missing or not a number".into()))?;
    let pixel_size_mm = check_pixel_size_mm(pixel_size_mm)
        .map_err(|e| format_error(format!("`pixel_size_mm`: {e}")))?;
    let heights_mm = maps::read_tiff_grid(&dir.join("height.tiff"))?;
    let normals = maps::read_tiff_rgb_grid(&dir.join("normals.tiff"))?;
    let albedo_path = dir.join("albedo.png");
    let frame = Frame::read(&albedo_path)?;
    let albedo = match (&frame.samples, frame.channels) {
        (Samples::U8(samples), 3) => Grid::from_vec(
            frame.width,
            frame.height,
            samples
                .chunks_exact(3)
                .map(|c| [c[0], c[1], c[2]].map(|v| Encoding::Srgb.decode(v as f32 / 255.0)))
                .collect(),
        )
        .expect("decoded size"),
        _ => {
            return Err(Error::Image {
                path: albedo_path,
                message: "expected an 8-bit RGB PNG, as `reconstruct` writes".into(),
            })
        }
    };
    let mut provenance = Provenance::new("read");
    provenance.sources.push(dir.to_owned());
    Texture::new(
        HeightField {
            heights_mm,
            pixel_size_mm,
        },
        normals,
        albedo,
        provenance,
    )
}

/// Mean, median, 95th percentile and maximum of the fit residual.
fn residual_json(diagnostics: &Diagnostics) -> Value {
    let mut residuals: Vec<f32> = diagnostics.residual.as_slice().to_vec();
    residuals.sort_unstable_by(f32::total_cmp);
    let quantile = |q: f64| residuals[((residuals.len() - 1) as f64 * q).round() as usize];
    let mean = residuals.iter().map(|&r| r as f64).sum::<f64>() / residuals.len() as f64;
    json!({
        "unit": "linear intensity (RMS over lights)",
        "mean": mean,
        "median": quantile(0.5),
        "p95": quantile(0.95),
        "max": quantile(1.0),
    })
}
