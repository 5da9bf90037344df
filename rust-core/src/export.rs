//! Writing a [`Texture`] as a folder of files: float and PNG maps, meshes, a preview and
//! `report.json` — all staged and moved into place together, so a failure leaves nothing. A
//! reconstruction adds its [`Diagnostics`] (`residual.tiff`, `confidence.tiff` and the fit's
//! numbers in the report); any other texture (simulated, later remixed) is written the same way
//! without them.
//!
//! Files: `normals.tiff` (f32 unit normals), `normals.png` (16-bit, (n+1)/2, OpenGL +Y up by
//! default), `albedo.png` (8-bit sRGB), `height.tiff` (f32 mm), `height.png` (16-bit, min→0,
//! max→65535; the range is in the report); for a texture with specular maps
//! ([`crate::texture::Reflectance`]) `roughness.png` (8-bit linear glTF roughness),
//! `specular.png` (8-bit linear, the renderers' "specular": 0.5 at `F₀` = 0.04),
//! `orm.png` (glTF's occlusion–roughness–metallic pack) and `reflectance.tiff` (f32 `F₀`,
//! roughness, confidence; [`crate::formats::texture_folder`]); `residual.tiff` (f32 RMS fit residual),
//! `confidence.tiff` (f32 per-pixel confidence 0..=1, [`crate::solve::confidence`]),
//! `solver_model.png` (8-bit grey: the [`crate::solve::PixelModel`] code of the model that solved
//! each pixel; the report's `solver_models` gives each model's share), the meshes
//! asked for ([`MeshFormats`]: `mesh.obj` + `mesh.mtl`, `mesh.ply`, `mesh.stl`), `preview.png`,
//! `report.json` (which lists the files written, `outputs`).
//!
//! Meshes are adaptive by default ([`ExportOptions::adaptive`], 1 µm at every pixel centre; the
//! tolerance and the deviation left are in the report's `mesh`), the full grid on request.
//!
//! Progress: the files, the mesh (built, then its formats written in parallel, in one job) and
//! the default analysis run in parallel, the longest of them started first, and [`Progress`]
//! hears `"write"` once before them and again as each job is complete (from the calling
//! thread), then `"analysis"` (already computed) and `"done"`; a cancel is honoured when the
//! jobs in flight are complete, before anything is moved into place. `timings_ms.within_write`
//! gives the mesh's and the analysis' own times.
//!
//! An [`Analysis`] is written the same way by [`write_analysis`]: `analysis.json`, its plots
//! ([`crate::plots`]) and the haptic card (`haptic.json`, `haptic.png`).

use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, TryRecvError};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

use crate::analysis::haptic::{HapticCard, HapticOptions};
use crate::analysis::{Analysis, AnalysisOptions};
use crate::capture::Capture;
use crate::error::{Error, Result};
use crate::formats::maps::{self, NormalConvention};
use crate::formats::texture_folder::{self, report_json, MeshSummary, Written, REPORT_FILE};
use crate::mesh::{AdaptiveOptions, Mesh, MeshOptions, ObjMaterial};
use crate::outputs::REFLECTANCE_FILES;
pub use crate::outputs::{MeshFormats, Outputs, OUTPUT_FILES};
use crate::pipeline::{reconstruct, Diagnostics, ReconstructOptions, Reconstruction};
use crate::plots;
use crate::preview;
use crate::progress::{Part, Progress, Timings};
use crate::staging::{self, Staging};
use crate::texture::Texture;

/// How to write the outputs.
#[derive(Debug, Clone)]
pub struct ExportOptions {
    /// Green channel of `normals.png`.
    pub normal_convention: NormalConvention,
    /// How the meshes are built.
    pub mesh: MeshOptions,
    /// Mesh adaptively to this error ([`Mesh::adaptive`]; `mesh.step` must then be 1); `None`:
    /// the grid of every `mesh.step`-th pixel ([`Mesh::from_height_field`]).
    pub adaptive: Option<AdaptiveOptions>,
    /// Which files are written and whether the report carries the default analysis.
    pub outputs: Outputs,
    /// Replace outputs that exist already (and remove this program's outputs of an earlier run
    /// that this set does not write, so the folder holds one consistent set).
    pub replace: bool,
}

impl Default for ExportOptions {
    /// OpenGL normals, every output, adaptive meshes at the default error (1 µm), nothing
    /// replaced.
    fn default() -> Self {
        ExportOptions {
            normal_convention: NormalConvention::default(),
            mesh: MeshOptions::default(),
            adaptive: Some(AdaptiveOptions::default()),
            outputs: Outputs::ALL,
            replace: false,
        }
    }
}

impl ExportOptions {
    /// The files these options write, in the order of [`OUTPUT_FILES`] ([`Outputs::files`]).
    pub fn files(&self, diagnostics: bool) -> Vec<&'static str> {
        self.outputs.files(diagnostics)
    }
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

/// Peak bytes per pixel of each file's job in the write stage beside the texture (its
/// encoder's buffers and the encoded file), measured from 1 to 64 Mpx ([`crate::budget`]).
fn file_job_bytes_per_pixel(file: &str) -> f64 {
    match file {
        "normals.tiff" => 12.5,
        "normals.png" => 20.0,
        "albedo.png" => 6.5,
        "height.tiff" | "residual.tiff" | "confidence.tiff" => 4.5,
        "height.png" => 8.5,
        "solver_model.png" => 2.5,
        "preview.png" => 14.0,
        _ => 0.0,
    }
}

/// Peak bytes of the mesh job of `options` for a `size` field: the mesh's worst case (every
/// triangle its budget allows, [`crate::mesh::mesh_memory`]) and its formats' writers.
fn mesh_job_bytes(size: (usize, usize), options: &ExportOptions) -> u64 {
    crate::mesh::mesh_memory(size, &options.mesh, options.adaptive.as_ref())
}

/// The peak memory of writing `options`' outputs of a `size` texture (with a reconstruction's
/// `diagnostics`) beside the texture itself ([`crate::budget`]): the jobs run at once on the
/// pool's threads, and a thread waiting inside a job (the analysis' parallel branches) takes up
/// another, so the sum of the largest ones, one more than there are threads.
pub fn write_memory(
    size: (usize, usize),
    options: &ExportOptions,
    diagnostics: bool,
) -> crate::budget::Estimate {
    let pixels = size.0.saturating_mul(size.1);
    let mut jobs: Vec<u64> = options
        .files(diagnostics)
        .iter()
        .map(|file| crate::budget::bytes(pixels, file_job_bytes_per_pixel(file)))
        .collect();
    if options.outputs.analysis() {
        jobs.push(crate::budget::bytes(pixels, WRITE_ANALYSIS_BYTES_PER_PIXEL));
    }
    if options.outputs.mesh_formats().any() {
        jobs.push(mesh_job_bytes(size, options));
    }
    jobs.sort_unstable_by(|a, b| b.cmp(a));
    let concurrent: u64 = jobs
        .iter()
        .take(crate::budget::threads() + 1)
        .fold(0u64, |sum, &b| sum.saturating_add(b));
    // The report's residual quantiles copy the residual map after the jobs.
    let report = if diagnostics {
        crate::budget::bytes(pixels, 4.0)
    } else {
        0
    };
    crate::budget::Estimate::new(
        format!("writing the outputs of {}×{} px", size.0, size.1),
        concurrent
            .max(report)
            .saturating_add(crate::budget::overhead(
                pixels,
                WRITE_OVERHEAD_BYTES_PER_PIXEL,
                WRITE_OVERHEAD_BYTES,
            )),
    )
}

/// What the analysis adds at the write stage's peak, per pixel: less than alone
/// ([`crate::analysis::ANALYSIS_BYTES_PER_PIXEL`]), since its branches share the pool with the
/// files' jobs (measured from 1 to 64 Mpx).
const WRITE_ANALYSIS_BYTES_PER_PIXEL: f64 = 48.0;

/// The write stage's buffers of fixed size: each file's 1 MiB writer (2 MiB mapped), the
/// flushing threads, the rounding of mid-size blocks to 2 MiB — this much a pixel up to
/// [`WRITE_OVERHEAD_BYTES`] (measured: 14 MiB at 0.1 Mpx, about 40 MiB from 1 Mpx).
const WRITE_OVERHEAD_BYTES_PER_PIXEL: f64 = 90.0;

/// The most [`WRITE_OVERHEAD_BYTES_PER_PIXEL`] adds.
const WRITE_OVERHEAD_BYTES: u64 = 56 << 20;

/// Bytes per pixel of a reconstruction's result: its texture and diagnostics.
pub const RESULT_BYTES_PER_PIXEL: f64 = 39.0;

/// The peak memory of a whole reconstruction run — decoding `capture`, reconstructing it with
/// `options` and writing `export`'s outputs — beside the process itself ([`crate::budget`]):
/// the decoded images stay alive throughout, so the peak is theirs plus the larger of the
/// reconstruction ([`crate::pipeline::reconstruction_memory`]) and its result with the writing
/// ([`write_memory`]). What `reconstruct` and a scan's `--reconstruct` admit before any work.
pub fn reconstruction_run_memory(
    capture: &crate::capture::CaptureSize,
    options: &ReconstructOptions,
    export: &ExportOptions,
) -> crate::budget::Estimate {
    let size = (capture.width, capture.height);
    let result = crate::budget::bytes(capture.pixels(), RESULT_BYTES_PER_PIXEL);
    let frames = capture.decoded_bytes;
    crate::budget::peak_of(
        format!(
            "reconstructing {} images of {}×{} px with these outputs",
            capture.lights, capture.width, capture.height
        ),
        &[
            capture.decode_memory().bytes,
            frames.saturating_add(
                crate::pipeline::reconstruction_memory(size, capture.lights, options).bytes,
            ),
            frames
                .saturating_add(result)
                .saturating_add(write_memory(size, export, true).bytes),
        ],
    )
}

/// Where [`reconstruct_into`]'s progress puts the end of the reconstruction (solve, plausibility,
/// integration); the outputs fill the rest. Measured on the 640×480 sample with every output:
/// ~80 ms of reconstruction before ~280 ms of files and ~130 ms of analysis.
const RECONSTRUCTION_SHARE: f64 = 0.2;

/// Where the writing's progress puts the end of the files (one step per file); the analysis
/// and `report.json` fill the rest (the same measurement).
const FILES_SHARE: f64 = 0.7;

/// Writes all outputs of `reconstruction` into `dir`. `prior` holds the times of stages run
/// before the reconstruction (e.g. decoding), reported with the others; `progress` hears the
/// writing (see the module doc) and may cancel it.
pub fn write_reconstruction(
    dir: &Path,
    reconstruction: &Reconstruction,
    prior: &Timings,
    options: &ExportOptions,
    progress: &mut dyn Progress,
) -> Result<Report> {
    let mut timings = prior.clone();
    timings
        .stages
        .extend(reconstruction.timings.stages.iter().copied());
    let claim = claim(dir, options, true)?;
    write_staged(
        claim,
        &reconstruction.texture,
        Some(&reconstruction.diagnostics),
        timings,
        options,
        progress,
    )
}

/// An output folder claimed for a reconstruction's outputs ([`claim_outputs`]): no other run
/// writes into it until it is committed or dropped.
#[derive(Debug)]
pub struct OutputClaim {
    staging: Staging,
    /// The files it was claimed for, which are the files written.
    files: Vec<&'static str>,
}

/// Claims `dir` for the outputs of a reconstruction with `export` before any work is done:
/// fails at once if another run writes there, or (unless `export.replace`) if an output exists.
pub fn claim_outputs(dir: &Path, export: &ExportOptions) -> Result<OutputClaim> {
    claim(dir, export, true)
}

/// Claims `dir` for the files `export` writes; with `replace`, this program's other outputs in
/// it (an earlier run's meshes or diagnostics) go when the new set is committed.
fn claim(dir: &Path, export: &ExportOptions, diagnostics: bool) -> Result<OutputClaim> {
    let files = export.files(diagnostics);
    let mut staging = Staging::new(dir, &files, export.replace)?;
    if export.replace {
        staging.retire(
            OUTPUT_FILES
                .iter()
                .filter(|f| !files.contains(f))
                .map(|f| f.to_string()),
        );
    }
    Ok(OutputClaim { staging, files })
}

/// Reconstructs `capture` and writes its outputs into the claimed folder: what `microtexture
/// reconstruct`, a scan's `--reconstruct` and the C ABI do. Outputs that would replace one of
/// the capture's own files are refused. `prior` holds the times of earlier stages (e.g.
/// decoding); `progress` hears the reconstruction's stages in `0..0.2` and the writing's (see
/// the module doc) in `0.2..=1`, and may cancel either.
pub fn reconstruct_into(
    claim: OutputClaim,
    capture: &Capture,
    options: &ReconstructOptions,
    export: &ExportOptions,
    prior: &Timings,
    progress: &mut dyn Progress,
) -> Result<(Reconstruction, Report)> {
    // With `replace` the commit may also retire any other output of this program.
    let touched = if export.replace {
        OUTPUT_FILES
    } else {
        &claim.files[..]
    };
    claim
        .staging
        .refuse_inputs(touched, capture.input_files().iter().map(PathBuf::as_path))?;
    let mut part = Part::new(progress, 0.0, RECONSTRUCTION_SHARE);
    // The reconstruction's "done" is not the run's: the writing follows at the same fraction.
    let reconstruction = reconstruct(capture, options, &mut |fraction: f64, stage: &str| {
        stage == "done" || part.report(fraction, stage)
    })?;
    let mut timings = prior.clone();
    timings
        .stages
        .extend(reconstruction.timings.stages.iter().copied());
    let report = write_staged(
        claim,
        &reconstruction.texture,
        Some(&reconstruction.diagnostics),
        timings,
        export,
        &mut Part::new(progress, RECONSTRUCTION_SHARE, 1.0),
    )?;
    Ok((reconstruction, report))
}

/// Writes the outputs of any texture into `dir`: the files of [`ExportOptions::files`] but the
/// reconstruction's diagnostics. `timings` holds the stages that made it; `progress` hears the
/// writing (see the module doc).
pub fn write_texture(
    dir: &Path,
    texture: &Texture,
    timings: &Timings,
    options: &ExportOptions,
    progress: &mut dyn Progress,
) -> Result<Report> {
    let claim = claim(dir, options, false)?;
    write_staged(claim, texture, None, timings.clone(), options, progress)
}

/// Claims `dir` for the outputs [`write_texture`] writes, before the texture is made: fails at
/// once if another run writes there, if an output exists (unless `options.replace`), or if an
/// output — with `replace`, any of this program's outputs, which the commit may retire —
/// would replace one of `inputs` (e.g. the files of the texture folder being remixed,
/// [`crate::formats::texture_folder::texture_files`]).
pub fn claim_texture_outputs(
    dir: &Path,
    options: &ExportOptions,
    inputs: impl IntoIterator<Item = impl AsRef<Path>>,
) -> Result<OutputClaim> {
    let claim = claim(dir, options, false)?;
    let touched = if options.replace {
        OUTPUT_FILES
    } else {
        &claim.files[..]
    };
    claim.staging.refuse_inputs(touched, inputs)?;
    Ok(claim)
}

/// [`write_texture`] into a folder claimed before the work ([`claim_texture_outputs`]).
pub fn write_texture_into(
    claim: OutputClaim,
    texture: &Texture,
    timings: &Timings,
    options: &ExportOptions,
    progress: &mut dyn Progress,
) -> Result<Report> {
    write_staged(claim, texture, None, timings.clone(), options, progress)
}

/// One output's writer, run on the thread pool.
type Job<'a> = Box<dyn FnOnce() -> Result<()> + Send + 'a>;

/// A job of [`run_jobs`]: returns how many output files it wrote.
type CountedJob<'a> = Box<dyn FnOnce() -> Result<usize> + Send + 'a>;

/// Runs `jobs` on the thread pool and hands each result (the files it wrote) to `finished` on
/// the calling thread as it comes, with the number of jobs finished so far; an error of `finished` (a cancel) is returned once
/// every job is over, since they borrow what they write. The calling thread runs queued jobs
/// itself while it waits when it is one of the pool's, so a pool of one thread cannot deadlock.
fn run_jobs<'a>(
    jobs: impl Iterator<Item = CountedJob<'a>>,
    mut finished: impl FnMut(usize, Result<usize>) -> Result<()>,
) -> Result<()> {
    let (sender, receiver) = mpsc::channel();
    let mut outcome = Ok(());
    rayon::in_place_scope(|scope| {
        for job in jobs {
            let sender = sender.clone();
            scope.spawn(move |_| {
                // The receiver outlives the scope.
                let _ = sender.send(job());
            });
        }
        drop(sender);
        let mut done = 0;
        // `None` once every sender is gone: a job panicked (the scope then re-raises it).
        while let Some(result) = next_result(&receiver) {
            done += 1;
            let heard = finished(done, result);
            if outcome.is_ok() {
                outcome = heard;
            }
        }
    });
    outcome
}

/// The next job's result; `None` when no job is left to send one.
fn next_result(receiver: &Receiver<Result<usize>>) -> Option<Result<usize>> {
    loop {
        match receiver.try_recv() {
            Ok(result) => return Some(result),
            Err(TryRecvError::Disconnected) => return None,
            Err(TryRecvError::Empty) => {}
        }
        match rayon::yield_now() {
            Some(rayon::Yield::Executed) => {}
            // Every job left is running on another thread of the pool.
            Some(rayon::Yield::Idle) => match receiver.recv_timeout(Duration::from_millis(1)) {
                Ok(result) => return Some(result),
                Err(RecvTimeoutError::Disconnected) => return None,
                Err(RecvTimeoutError::Timeout) => {}
            },
            // Not a thread of the pool: the pool runs the jobs.
            None => return receiver.recv().ok(),
        }
    }
}

/// Writes the claimed files, reporting progress in `0..=1` (files to [`FILES_SHARE`], then the
/// analysis and the report), and commits them.
fn write_staged(
    claim: OutputClaim,
    texture: &Texture,
    diagnostics: Option<&Diagnostics>,
    mut timings: Timings,
    options: &ExportOptions,
    progress: &mut dyn Progress,
) -> Result<Report> {
    let OutputClaim {
        mut staging,
        mut files,
    } = claim;
    crate::budget::admit(&write_memory(
        texture.size(),
        options,
        diagnostics.is_some(),
    ))?;
    // A texture without specular maps writes none: an earlier run's go with the old set.
    if texture.reflectance().is_none() {
        files.retain(|f| !REFLECTANCE_FILES.contains(f));
        staging.retire(REFLECTANCE_FILES.map(str::to_owned));
    }
    let mut stage = |fraction: f64, name: &str| {
        if progress.report(fraction, name) {
            Ok(())
        } else {
            Err(Error::Cancelled)
        }
    };
    stage(0.0, "write")?;
    let (height, normals, albedo) = (texture.height_field(), texture.normals(), texture.albedo());
    let start = Instant::now();
    let material = ObjMaterial {
        name: "scan".into(),
        albedo_texture: "albedo.png".into(),
        normal_texture: Some("normals.png".into()),
    };
    // The finite heights' range, as height.png maps it to 0 and 65535 (also when it is not
    // among the outputs: the report states the range either way).
    let height_range = maps::finite_range(height.heights_mm.as_slice()).unwrap_or((0.0, 0.0));
    // The mesh's size and, when adaptive, the largest deviation it has left (µm); the time of
    // building it and of the analysis, which run beside the files.
    let mut mesh_summary: Option<MeshSummary> = None;
    let mut analysis_slot = None;
    let mut concurrent_ms = [0.0f64; 2];
    let [mesh_ms, analysis_ms] = &mut concurrent_ms;
    let staged = &staging;
    let mut jobs: Vec<(&str, Job<'_>)> = vec![
        (
            "analysis",
            Box::new(|| {
                let started = Instant::now();
                analysis_slot = Some(crate::analysis::analyze_texture_admitted(
                    texture,
                    &AnalysisOptions::default(),
                ));
                *analysis_ms = started.elapsed().as_secs_f64() * 1e3;
                Ok(())
            }),
        ),
        (
            "normals.tiff",
            Box::new(|| maps::write_tiff_rgb_f32(&staged.path("normals.tiff"), normals)),
        ),
        (
            "normals.png",
            Box::new(|| {
                maps::write_normal_png(
                    &staged.path("normals.png"),
                    normals,
                    options.normal_convention,
                )
            }),
        ),
        (
            "albedo.png",
            Box::new(|| maps::write_albedo_png(&staged.path("albedo.png"), albedo)),
        ),
        (
            "height.tiff",
            Box::new(|| maps::write_tiff_f32(&staged.path("height.tiff"), &height.heights_mm)),
        ),
        (
            "height.png",
            Box::new(|| {
                maps::write_height_png_spanning(
                    &staged.path("height.png"),
                    &height.heights_mm,
                    height_range,
                )
            }),
        ),
        (
            "preview.png",
            Box::new(|| {
                preview::write_preview_png(&staged.path("preview.png"), height, albedo, normals)
            }),
        ),
    ];
    if let Some(maps) = texture.reflectance() {
        let staged = &staging;
        jobs.push((
            "roughness.png",
            Box::new(move || {
                maps::write_roughness_png(&staged.path("roughness.png"), maps.roughness())
            }),
        ));
        jobs.push((
            "specular.png",
            Box::new(move || {
                maps::write_specular_png(&staged.path("specular.png"), maps.specular())
            }),
        ));
        jobs.push((
            "orm.png",
            Box::new(move || maps::write_orm_png(&staged.path("orm.png"), maps.roughness())),
        ));
        jobs.push((
            "reflectance.tiff",
            Box::new(move || {
                texture_folder::write_reflectance_tiff(&staged.path("reflectance.tiff"), maps)
            }),
        ));
    }
    if let Some(d) = diagnostics {
        jobs.push((
            "residual.tiff",
            Box::new(|| maps::write_tiff_f32(&staged.path("residual.tiff"), &d.residual)),
        ));
        jobs.push((
            "confidence.tiff",
            Box::new(|| maps::write_tiff_f32(&staged.path("confidence.tiff"), &d.confidence)),
        ));
        jobs.push((
            "solver_model.png",
            Box::new(|| maps::write_code_png(&staged.path("solver_model.png"), &d.model)),
        ));
    }
    if options.outputs.mesh_formats().any() {
        let (material, summary) = (&material, &mut mesh_summary);
        // One job builds the mesh, then writes its files (small for an adaptive mesh).
        jobs.push((
            "meshes",
            Box::new(move || {
                let started = Instant::now();
                let (mesh, adapted) = match &options.adaptive {
                    Some(adaptive) => {
                        let (mesh, adapted) =
                            Mesh::adaptive_report(height, Some(albedo), &options.mesh, adaptive)?;
                        (mesh, Some(adapted))
                    }
                    None => (
                        Mesh::from_height_field(height, Some(albedo), &options.mesh)?,
                        None,
                    ),
                };
                *mesh_ms = started.elapsed().as_secs_f64() * 1e3;
                *summary = Some(MeshSummary {
                    vertices: mesh.positions_mm.len(),
                    triangles: mesh.triangles.len(),
                    adapted,
                });
                // The formats in parallel: this job is often the last one running.
                let formats = options.outputs.mesh_formats();
                let mesh = &mesh;
                let ((obj, ply), stl) = rayon::join(
                    || {
                        rayon::join(
                            || {
                                formats.obj.then(|| {
                                    mesh.write_obj(&staged.path("mesh.obj"), Some(material))
                                })
                            },
                            || {
                                formats
                                    .ply
                                    .then(|| mesh.write_ply(&staged.path("mesh.ply")))
                            },
                        )
                    },
                    || {
                        formats
                            .stl
                            .then(|| mesh.write_stl(&staged.path("mesh.stl")))
                    },
                );
                obj.into_iter().chain(ply).chain(stl).collect()
            }),
        ));
    }
    jobs.retain(|(name, _)| match *name {
        "analysis" => options.outputs.analysis(),
        "meshes" => true,
        file => files.contains(&file),
    });
    // The longest jobs first, so that none of them starts last and runs alone at the end.
    jobs.sort_by_key(|(name, _)| match *name {
        "analysis" => 0,
        "meshes" => 1,
        "preview.png" => 2,
        _ => 3,
    });
    // Progress steps once per file on disk: the analysis writes none (its numbers go into
    // report.json, written last), the meshes job one per format (mesh.mtl goes with mesh.obj).
    let files_of = |name: &str| match name {
        "analysis" => 0,
        "meshes" => options.outputs.mesh_formats().names().len(),
        _ => 1,
    };
    let count: usize = jobs.iter().map(|(name, _)| files_of(name)).sum();
    let mut written = 0;
    let mut failure = None;
    let counted = jobs.into_iter().map(|(name, job)| {
        let files = files_of(name);
        Box::new(move || job().map(|()| files)) as CountedJob<'_>
    });
    run_jobs(counted, |_, result| match result {
        Ok(files) => (0..files).try_for_each(|_| {
            written += 1;
            stage(FILES_SHARE * written as f64 / count as f64, "write")
        }),
        Err(error) => {
            failure.get_or_insert(error);
            Ok(())
        }
    })?;
    if let Some(error) = failure {
        return Err(error);
    }
    timings
        .stages
        .push(("write", start.elapsed().as_secs_f64() * 1e3));
    stage(FILES_SHARE, "analysis")?;
    let written = Written {
        files: &files,
        mesh: mesh_summary.as_ref(),
        height_range_mm: height_range,
        normal_convention: options.normal_convention.as_str(),
        mesh_formats: options.outputs.mesh_formats().names(),
        mesh_step: options.mesh.step,
        adaptive: options.adaptive,
    };
    let mut report = report_json(
        texture,
        diagnostics,
        &written,
        &timings,
        analysis_slot.as_ref().and_then(|a| a.as_ref().ok()),
    );
    // Run beside the files, so inside `write`'s time rather than after it.
    report["timings_ms"]["within_write"] =
        json!({"mesh": concurrent_ms[0], "analysis": concurrent_ms[1]});
    // The default analysis (plane form, no S/L filter); a texture too small for it is still
    // written, with the reason; null when the outputs leave it out.
    report["analysis"] = match analysis_slot {
        Some(Ok(analysis)) => analysis.to_json(),
        Some(Err(error)) => json!({"error": error.to_string()}),
        None => Value::Null,
    };
    staging::write_bytes(
        &staging.path(REPORT_FILE),
        (serde_json::to_string_pretty(&report).expect("JSON value") + "\n").as_bytes(),
    )?;
    staging.commit()?;
    let _ = progress.report(1.0, "done");
    Ok(Report {
        height_min_mm: height_range.0 as f64,
        height_max_mm: height_range.1 as f64,
        total_ms: timings.total(),
        json: report,
    })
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
    let claim = claim_analysis_outputs(dir, export, std::iter::empty::<&Path>())?;
    write_analysis_into(claim, analysis, export)
}

/// An output folder claimed for an analysis' files ([`claim_analysis_outputs`]).
#[derive(Debug)]
pub struct AnalysisClaim {
    staging: Staging,
}

/// Claims `dir` for the files [`write_analysis`] writes with `export`, before the analysis is
/// made: fails at once if another run writes there, if an output exists (unless
/// `export.replace`), or if an output — with `replace`, any analysis file, which the commit
/// may retire — would replace one of `inputs` (the analysed folder's or file's own files).
pub fn claim_analysis_outputs(
    dir: &Path,
    export: &AnalysisExport,
    inputs: impl IntoIterator<Item = impl AsRef<Path>>,
) -> Result<AnalysisClaim> {
    let mut files = vec![ANALYSIS_FILE];
    if export.haptic.is_some() {
        files.push(HAPTIC_FILE);
    }
    if export.plots {
        files.extend(plots::PLOT_FILES);
        if export.haptic.is_some() {
            files.push(plots::HAPTIC_CARD_FILE);
        }
    }
    let mut staging = Staging::new(dir, &files, export.replace)?;
    let every = analysis_files();
    if export.replace {
        staging.retire(
            every
                .iter()
                .filter(|f| !files.contains(f))
                .map(|f| f.to_string()),
        );
    }
    staging.refuse_inputs(if export.replace { &every } else { &files }, inputs)?;
    Ok(AnalysisClaim { staging })
}

/// [`write_analysis`] into a folder claimed before the work ([`claim_analysis_outputs`] with
/// the same `export`).
pub fn write_analysis_into(
    claim: AnalysisClaim,
    analysis: &Analysis,
    export: &AnalysisExport,
) -> Result<()> {
    let staging = claim.staging;
    let card = export
        .haptic
        .map(|options| HapticCard::new(analysis, &options))
        .transpose()?;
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs three jobs with `run_jobs`, returning the counts `finished` heard, in order.
    fn three_jobs() -> Vec<usize> {
        let mut heard = Vec::new();
        let jobs: Vec<CountedJob<'_>> = (0..3)
            .map(|_| Box::new(|| Ok(1usize)) as CountedJob<'_>)
            .collect();
        run_jobs(jobs.into_iter(), |done, result| {
            heard.push(done);
            result.map(drop)
        })
        .unwrap();
        heard
    }

    #[test]
    fn jobs_report_one_by_one_from_inside_and_outside_a_pool_of_one_thread() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        // Called from the pool's only thread, which must run the jobs itself.
        assert_eq!(pool.install(three_jobs), [1, 2, 3]);
        assert_eq!(three_jobs(), [1, 2, 3]);
    }
}
