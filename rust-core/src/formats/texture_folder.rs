//! The texture folder — what `reconstruct`, `remix` and any export of a texture write, and
//! what every later command reads back: `height.tiff` (f32 mm), `normals.tiff` (f32 unit
//! normals), `albedo.png` (8-bit sRGB), for a texture with specular maps `reflectance.tiff`
//! ([`write_reflectance_tiff`]) and `report.json` (format [`REPORT_FORMAT`]: the grid,
//! the pixel size, how the texture was made, the statistics), besides the maps, meshes and
//! previews [`crate::export`] writes beside them ([`crate::outputs`] lists them all).
//!
//! This module owns the folder's format in both directions: [`FolderReport`] reads
//! `report.json` (the one parser of it), [`read_texture`] the texture, and [`report_json`]
//! builds the report [`crate::export`] writes.

use std::path::{Path, PathBuf};

use serde_json::{json, Map, Value};

use crate::analysis::Analysis;
use crate::capture::frame::{Frame, Samples};
use crate::capture::manifest::lights_summary_json;
use crate::capture::CAPTURE_FORMAT;
use crate::color::Encoding;
use crate::error::{Error, Result};
use crate::formats::maps;
use crate::grid::Grid;
use crate::heightfield::{check_pixel_size_mm, HeightField};
use crate::mesh::AdaptiveOptions;
use crate::pipeline::Diagnostics;
use crate::progress::Timings;
use crate::rounding::round;
use crate::solve::PixelModel;
use crate::texture::statistics::{albedo_grey_statistics, height_statistics};
use crate::texture::{Provenance, Reflectance, Texture};

/// The `format` of `report.json`.
pub const REPORT_FORMAT: &str = "microtexture-report/1";

/// The report's file name in a texture folder.
pub const REPORT_FILE: &str = "report.json";

/// `report.json` of a texture folder, read and checked: its format, grid and pixel size typed,
/// the whole report kept as JSON.
#[derive(Debug, Clone, PartialEq)]
pub struct FolderReport {
    /// The report file.
    pub path: PathBuf,
    /// Columns and rows, when the report states them.
    pub size: Option<(usize, usize)>,
    /// Pixel size, mm.
    pub pixel_size_mm: f64,
    /// The whole report.
    pub json: Value,
}

impl FolderReport {
    /// Reads `dir/report.json`: refused unless it is JSON of format [`REPORT_FORMAT`] with a
    /// valid `pixel_size_mm`; errors name the file and the field.
    pub fn read(dir: &Path) -> Result<FolderReport> {
        let report_path = dir.join(REPORT_FILE);
        let text =
            crate::input::read_to_string(&report_path).map_err(|e| Error::io(&report_path, e))?;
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
        let size = report["width"]
            .as_u64()
            .zip(report["height"].as_u64())
            .map(|(w, h)| (w as usize, h as usize));
        Ok(FolderReport {
            path: report_path,
            size,
            pixel_size_mm,
            json: report,
        })
    }

    /// Whether `dir` holds a report (a texture folder, maybe malformed).
    pub fn exists_in(dir: &Path) -> bool {
        dir.join(REPORT_FILE).is_file()
    }
}

/// Peak bytes per pixel of reading a texture folder: the texture (f32 height, normals and
/// linear albedo), the albedo PNG's decoded samples while they are converted, and the TIFF
/// decoder's buffers (measured through `mt_texture_open`: a rise of 122 MiB at 4 Mpx, above
/// the 31 bytes a pixel counted from the maps alone).
pub const TEXTURE_READ_BYTES_PER_PIXEL: f64 = 36.0;

/// Bytes per pixel of a texture in memory (f32 height, normals and albedo).
pub const TEXTURE_BYTES_PER_PIXEL: f64 = 28.0;

/// The size of the texture in folder `dir`, from `height.tiff`'s header alone (nothing is
/// decoded): what a command estimates its memory from before reading the folder.
pub fn texture_size(dir: &Path) -> Result<(usize, usize)> {
    maps::tiff_dimensions(&dir.join("height.tiff"))
}

/// The pixel size `report.json` of the texture folder `dir` states, checked
/// ([`FolderReport::read`]).
pub fn texture_pixel_size_mm(dir: &Path) -> Result<f64> {
    Ok(FolderReport::read(dir)?.pixel_size_mm)
}

/// The peak memory of [`read_texture`] for a `size` texture ([`crate::budget`]).
pub fn read_memory(size: (usize, usize)) -> crate::budget::Estimate {
    crate::budget::Estimate::new(
        format!("reading a {}×{} px texture", size.0, size.1),
        crate::budget::bytes(size.0.saturating_mul(size.1), TEXTURE_READ_BYTES_PER_PIXEL),
    )
}

/// The files of the texture folder `dir` that [`read_texture`] reads: what no output of a run
/// reading it may replace.
pub fn texture_files(dir: &Path) -> [PathBuf; 4] {
    [REPORT_FILE, "height.tiff", "normals.tiff", "albedo.png"].map(|name| dir.join(name))
}

/// Writes a texture's specular maps as a 3-channel f32 TIFF, atomically: per pixel `F₀`, the
/// glTF roughness and the confidence — NaN throughout for maps without one (remixed,
/// simulated) — the exact values [`read_texture`] reads back.
pub fn write_reflectance_tiff(path: &Path, maps: &Reflectance) -> Result<()> {
    let (width, height) = maps.size();
    let (f0, roughness) = (maps.specular().as_slice(), maps.roughness().as_slice());
    let confidence = maps.confidence().map(Grid::as_slice);
    let cells = (0..width * height)
        .map(|i| [f0[i], roughness[i], confidence.map_or(f32::NAN, |c| c[i])])
        .collect();
    maps::write_tiff_rgb_f32(path, &Grid::from_vec(width, height, cells).expect("size"))
}

/// Reads [`write_reflectance_tiff`]'s file back; errors name the file.
fn read_reflectance_tiff(path: &Path) -> Result<Reflectance> {
    let cells = maps::read_tiff_rgb_grid(path)?;
    let channel = |c: usize| cells.map(|v| v[c]);
    let confidence = channel(2);
    let confidence = (!confidence.as_slice().iter().all(|v| v.is_nan())).then_some(confidence);
    Reflectance::new(channel(0), channel(1), confidence).map_err(|e| Error::Format {
        path: path.to_owned(),
        message: format!("expected F₀, roughness and confidence per pixel: {e}"),
    })
}

/// Reads the texture a reconstruction folder holds back: `height.tiff` (mm), `normals.tiff`,
/// `albedo.png` (sRGB, linearised), `reflectance.tiff` where the folder has one, and
/// `pixel_size_mm` from `report.json`; its memory ([`read_memory`], from `height.tiff`'s
/// header) admitted by the budget first.
pub fn read_texture(dir: &Path) -> Result<Texture> {
    let pixel_size_mm = FolderReport::read(dir)?.pixel_size_mm;
    crate::budget::admit(&read_memory(texture_size(dir)?))?;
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
    let reflectance_path = dir.join("reflectance.tiff");
    let reflectance = if reflectance_path.is_file() {
        Some(read_reflectance_tiff(&reflectance_path)?)
    } else {
        None
    };
    Texture::new(
        HeightField::square(heights_mm, pixel_size_mm),
        normals,
        albedo,
        provenance,
    )?
    .with_reflectance(reflectance)
    .map_err(|e| Error::Format {
        path: reflectance_path,
        message: e.to_string(),
    })
}

/// Mean, median, 95th percentile and maximum of the fit residual.
fn residual_json(diagnostics: &Diagnostics) -> Value {
    let residuals = diagnostics.residual.as_slice();
    let mean = residuals.iter().map(|&r| r as f64).sum::<f64>() / residuals.len() as f64;
    let [median, p95, max] = order_statistics(residuals, [0.5, 0.95, 1.0]);
    json!({
        "unit": "linear intensity (RMS over lights)",
        "mean": mean,
        "median": median,
        "p95": p95,
        "max": max,
    })
}

/// The values at ranks `round((n − 1) · q)` of `values` in `f32::total_cmp` order, for rising
/// `quantiles` in `0..=1`: the entries a full sort would put there, found by successive
/// selections (linear time; the report is written after every other output, on the critical path).
fn order_statistics<const N: usize>(values: &[f32], quantiles: [f64; N]) -> [f32; N] {
    let mut buffer = values.to_vec();
    let last = (buffer.len() - 1) as f64;
    let mut out = [0.0; N];
    // Each selection leaves the higher ranks to its right, where the next one looks.
    let mut selected: Option<(usize, f32)> = None;
    for (slot, q) in out.iter_mut().zip(quantiles) {
        let rank = round(last * q) as usize;
        *slot = match selected {
            Some((previous, value)) if previous == rank => value,
            _ => {
                let start = selected.map_or(0, |(previous, _)| previous + 1);
                let (_, &mut value, _) =
                    buffer[start..].select_nth_unstable_by(rank - start, f32::total_cmp);
                selected = Some((rank, value));
                value
            }
        };
    }
    out
}

/// What `report.json` says of the mesh.
pub(crate) struct MeshSummary {
    pub(crate) vertices: usize,
    pub(crate) triangles: usize,
    /// The adaptive mesh's stop conditions and largest deviation; `None` for the grid.
    pub(crate) adapted: Option<crate::mesh::Adapted>,
}

/// Each [`PixelModel`]'s code in `solver_model.png` and its share of the pixels.
fn solver_models_json(models: &Grid<u8>) -> Value {
    let mut counts = [0usize; 256];
    for &code in models.as_slice() {
        counts[code as usize] += 1;
    }
    let total = models.as_slice().len().max(1) as f64;
    Value::Array(
        PixelModel::ALL
            .iter()
            .map(|m| {
                json!({
                    "model": m.as_str(),
                    "code": *m as u8,
                    "share": counts[*m as usize] as f64 / total,
                })
            })
            .collect(),
    )
}

/// What a run wrote, as its report states it.
pub(crate) struct Written<'a> {
    /// The files, in the order of [`OUTPUT_FILES`].
    pub(crate) files: &'a [&'static str],
    /// The mesh, when one was built.
    pub(crate) mesh: Option<&'a MeshSummary>,
    /// The finite heights' range (what `height.png` spans), mm.
    pub(crate) height_range_mm: (f32, f32),
    /// The convention of `normals.png`.
    pub(crate) normal_convention: &'static str,
    /// The mesh formats asked for.
    pub(crate) mesh_formats: Vec<&'static str>,
    /// The grid mesh's step, pixels.
    pub(crate) mesh_step: usize,
    /// The adaptive mesh's options, `None` for the grid.
    pub(crate) adaptive: Option<AdaptiveOptions>,
}

/// `report.json` of `texture` written as `written` says, without the analysis and the
/// writing's own times, which [`crate::export`] adds.
pub(crate) fn report_json(
    texture: &Texture,
    diagnostics: Option<&Diagnostics>,
    written: &Written<'_>,
    timings: &Timings,
    analysis: Option<&Analysis>,
) -> Value {
    let Written {
        files,
        mesh,
        height_range_mm: (min_mm, max_mm),
        ..
    } = *written;
    let (width, height) = texture.size();
    let mut report = Map::new();
    let mut put = |key: &str, value: Value| {
        report.insert(key.into(), value);
    };
    put("format", json!(REPORT_FORMAT));
    if diagnostics.is_some() {
        put("capture_format", json!(CAPTURE_FORMAT));
    }
    put("outputs", json!(files));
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
        put("solver_models", solver_models_json(&d.model));
        put(
            "shared_lobe",
            json!(d.shared_lobe.map(|lobe| json!({
                "strength": lobe.strength,
                "shininess": lobe.shininess,
            }))),
        );
        put(
            "shading_offset",
            json!(d.shading_offset.map(|offset| json!({
                "fraction_of_albedo": offset.offset,
                "pixels": offset.pixels,
            }))),
        );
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
        // True when at least the plane was removed (as before `height_filters` existed).
        put("plane_removed", json!(d.options.form.degree() >= 1));
        put("height_filters", d.options.height_filters().to_json());
        put("instrument_limits", d.instrument.to_json());
    }
    put("height_min_mm", json!(min_mm));
    put("height_max_mm", json!(max_mm));
    put(
        "height_png",
        json!(files
            .contains(&"height.png")
            .then(|| json!({"black_mm": min_mm, "white_mm": max_mm, "bits": 16}))),
    );
    put("normal_convention", json!(written.normal_convention));
    // The meshes written (null when none was asked for): a grid of `step`, or adaptive to
    // `max_error_um` (requested) with the largest deviation at any pixel centre left.
    put(
        "mesh",
        json!(mesh.map(|mesh| json!({
            "formats": written.mesh_formats,
            "kind": if mesh.adapted.is_some() { "adaptive" } else { "grid" },
            "step": written.mesh_step,
            "max_error_um": mesh.adapted.map(|a| a.tolerance_um),
            "requested_max_error_um": written.adaptive.map(|a| a.max_error_um),
            "height_noise_um": mesh.adapted.and_then(|a| a.height_noise_um),
            "max_triangles": mesh.adapted.map(|a| a.max_triangles),
            "deviation_um": mesh.adapted.map(|a| a.deviation_um),
            "error_definition": mesh.adapted.map(|_| "largest |mesh z − height| over every pixel centre, the mesh evaluated as the plane of the triangle holding the centre"),
            "vertices": mesh.vertices,
            "triangles": mesh.triangles,
            "grid_triangles": 2 * (width - 1) * (height - 1),
            "units": "mm",
        }))),
    );
    if let Some(d) = diagnostics {
        put("residual", residual_json(d));
    }
    // The analysis computed the same statistics of the stored height and the albedo.
    let height_stats = analysis.map_or_else(
        || height_statistics(texture.height_field().heights_mm.as_slice()),
        |a| a.height_statistics.clone(),
    );
    let albedo_stats = match analysis.and_then(|a| a.albedo_statistics.clone()) {
        Some(stats) => stats,
        None => albedo_grey_statistics(texture.albedo().as_slice()),
    };
    put(
        "statistics",
        json!({
            "height": height_stats.to_json("mm"),
            "albedo_grey": albedo_stats.to_json("linear reflectance"),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_statistics_are_the_entries_a_full_sort_puts_at_their_ranks() {
        // Ties, a NaN-free but unordered field and quantiles sharing a rank (n = 3: 0.5 and 0.6).
        for values in [
            (0..1001)
                .map(|i| ((i * 7919) % 1009) as f32 * 0.25)
                .collect::<Vec<_>>(),
            vec![3.0, 1.0, 2.0],
            vec![5.0; 17],
            vec![-0.0, 0.0, 1.5, -2.0, 1.5],
        ] {
            let quantiles = [0.0, 0.5, 0.6, 0.95, 1.0];
            let mut sorted = values.clone();
            sorted.sort_by(f32::total_cmp);
            let expected = quantiles
                .map(|q| sorted[((sorted.len() - 1) as f64 * q).round() as usize].to_bits());
            assert_eq!(
                order_statistics(&values, quantiles).map(f32::to_bits),
                expected,
                "{values:?}"
            );
        }
    }
}
