//! Printable solids of a texture: its height field enlarged to a print scale, optionally
//! smoothed to what the printer can form, meshed (adaptively by default) and closed on a base
//! into a watertight solid, written as binary STL or 3MF, with a report that compares the
//! solid's ISO 25178 parameters and PSD summary with the source's at the same scale.
//!
//! **Scale.** A pixel centre (c, r) of a W × H field of pixels Δx × Δy (square for the scanner's
//! own fields) becomes x = (c + ½ − W/2)·Δx·s, y = (H/2 − r − ½)·Δy·s (the frame of
//! [`crate::mesh`]), and its height h becomes z = h·s·e:
//! `scale` s enlarges laterally (5 prints the 5:1 of the thesis, Chi 2019), `relief_exaggeration` e multiplies
//! the relief on top of it (1 keeps the true shape, enlarged). The top's extents are therefore
//! (W − 1)·Δx·s × (H − 1)·Δy·s, the pixel centres' rectangle.
//!
//! **Base.** Vertical walls down from the border to a flat bottom `base_mm` below the lowest
//! point of the top, so the solid's volume is ∫∫ (top − bottom) over that rectangle; it is
//! watertight and consistently oriented by construction ([`crate::mesh`]), on the adaptive
//! mesh too, whose walls close on exactly its border vertices.
//!
//! **Printer-aware S-filter.** A nozzle (or XY resolution) of d mm cannot form lateral features
//! smaller than d at print scale, and a single-pixel spike would print as a blob. With
//! `smallest_feature_mm` d, the heights first pass the ISO 16610-61 Gaussian S-filter of the
//! analysis ([`crate::analysis::filter::gaussian_low_pass`]) with nesting index λs = d / s in
//! the object's mm (d at print scale): wavelengths shorter than d are removed (50 % at d).
//!
//! **Mesh error.** `adaptive.max_error_um` bounds the vertical deviation of the top from the
//! (filtered) print-scale heights at every pixel centre, in µm at print scale; `None` meshes
//! the full grid.
//!
//! **Report** (format [`PRINT_REPORT_FORMAT`]): the default analysis ([`crate::analysis`],
//! plane form, no S/L filter) of the source at print scale (h·s·e on pixels of Δ·s: what a
//! perfect print would measure) and of the solid's top sampled at the same pixel centres (the
//! mesh's piecewise-linear surface), each parameter side by side with the relative difference;
//! the same for the PSD summary.

use std::path::Path;

use serde_json::{json, Map, Value};

use crate::analysis::filter::gaussian_low_pass;
use crate::analysis::{analyze_height, AnalysisOptions};
use crate::error::{Error, Result};
use crate::heightfield::HeightField;
use crate::mesh::{interpolate, AdaptiveOptions, Mesh, MeshOptions};
use crate::progress::{Progress, Timings};
use crate::staging::{self, Staging};
use crate::texture::Texture;

/// The `format` of the print report.
pub const PRINT_REPORT_FORMAT: &str = "microtexture-print/1";

/// How [`solid`] shapes the print.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrintOptions {
    /// Lateral enlargement, print mm per object mm (> 0; 5 is 5:1).
    pub scale: f64,
    /// Multiplies the (enlarged) relief (> 0; 1 keeps the true shape).
    pub relief_exaggeration: f64,
    /// Thickness of the base below the lowest point of the top, print mm (> 0).
    pub base_mm: f64,
    /// Adaptive top to this error in µm at print scale; `None`: the full grid.
    pub adaptive: Option<AdaptiveOptions>,
    /// Smallest lateral feature the printer forms (nozzle or XY resolution), print mm: the
    /// S-filter's nesting index at print scale; `None`: no filter.
    pub smallest_feature_mm: Option<f64>,
}

impl Default for PrintOptions {
    /// 5:1, true relief, a 2 mm base, adaptive to 5 µm at print scale (the reconstruction's
    /// 1 µm at 5:1, far below any printer's layer or XY resolution), no filter.
    fn default() -> Self {
        PrintOptions {
            scale: 5.0,
            relief_exaggeration: 1.0,
            base_mm: 2.0,
            adaptive: Some(AdaptiveOptions {
                max_error_um: 5.0,
                max_triangles: None,
            }),
            smallest_feature_mm: None,
        }
    }
}

impl PrintOptions {
    /// Fails, naming the option, on a non-positive or non-finite scale, exaggeration, base or
    /// feature size, or an invalid adaptive error or budget.
    pub fn check(&self) -> Result<()> {
        let positive = |name: &'static str, value: f64, unit: &str| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(Error::parameter(
                    name,
                    format!("{value}{unit}; must be finite and > 0"),
                ))
            }
        };
        positive("print scale", self.scale, "")?;
        positive("relief exaggeration", self.relief_exaggeration, "")?;
        positive("base thickness", self.base_mm, " mm")?;
        if let Some(d) = self.smallest_feature_mm {
            positive("smallest printable feature", d, " mm")?;
        }
        if let Some(adaptive) = &self.adaptive {
            adaptive.check()?;
        }
        Ok(())
    }
}

/// A printable solid and what was measured on it.
#[derive(Debug, Clone)]
pub struct Solid {
    /// The closed mesh, print mm; its first `top_triangles` triangles are the top.
    pub mesh: Mesh,
    /// Triangles of the top (the rest are walls and bottom).
    pub top_triangles: usize,
    /// Largest deviation of the top from the (filtered) print-scale heights at any pixel
    /// centre, µm at print scale (0 for the grid).
    pub deviation_um: f64,
    /// Enclosed volume, mm³ (divergence theorem over the triangles).
    pub volume_mm3: f64,
    /// Extents along x, y, z, mm.
    pub extents_mm: [f64; 3],
    /// The report (module doc).
    pub report: Value,
    /// Time per stage, ms.
    pub timings: Timings,
}

/// The file formats of a solid, chosen by the output's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolidFormat {
    /// Binary STL (`.stl`).
    Stl,
    /// 3MF (`.3mf`).
    ThreeMf,
}

impl SolidFormat {
    /// The format of `path` by its extension (case-insensitive); fails naming the path
    /// otherwise.
    pub fn from_path(path: &Path) -> Result<SolidFormat> {
        let extension = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match extension.as_deref() {
            Some("stl") => Ok(SolidFormat::Stl),
            Some("3mf") => Ok(SolidFormat::ThreeMf),
            _ => Err(Error::parameter(
                "solid output",
                format!(
                    "{}: the format follows the extension, .3mf or .stl",
                    path.display()
                ),
            )),
        }
    }
}

/// Builds the printable solid of `texture` (module doc). `progress` hears `"filter"`,
/// `"mesh"`, `"analysis"` and `"done"`, and may cancel between them.
pub fn solid(
    texture: &Texture,
    options: &PrintOptions,
    progress: &mut dyn Progress,
) -> Result<Solid> {
    options.check()?;
    let mut stage = |fraction: f64, name: &str| {
        if progress.report(fraction, name) {
            Ok(())
        } else {
            Err(Error::Cancelled)
        }
    };
    let mut timings = Timings::default();
    let source = texture.height_field();
    let (w, h) = (source.width(), source.height());
    let vertical = options.scale * options.relief_exaggeration;
    let at_print_scale = |heights: &[f64]| -> Result<HeightField> {
        // Each axis scaled by its own spacing (non-square pixels stay non-square).
        let field = HeightField {
            heights_mm: crate::grid::Grid::from_vec(
                w,
                h,
                heights.iter().map(|&z| (z * vertical) as f32).collect(),
            )
            .expect("the field's size"),
            pixel_size_mm: source.pixel_size_mm * options.scale,
            pixel_size_y_mm: source.pixel_size_y_mm * options.scale,
        };
        field.check_spacing()?;
        Ok(field)
    };
    let heights: Vec<f64> = source
        .heights_mm
        .as_slice()
        .iter()
        .map(|&z| z as f64)
        .collect();
    stage(0.0, "filter")?;
    let filtered = timings.time("filter", || match options.smallest_feature_mm {
        Some(d) => gaussian_low_pass(&heights, (w, h), source.spacing_mm(), d / options.scale),
        None => heights.clone(),
    });
    let top = at_print_scale(&filtered)?;

    stage(0.2, "mesh")?;
    let mesh_options = MeshOptions {
        base_thickness_mm: Some(options.base_mm),
        ..MeshOptions::default()
    };
    let (mesh, top_triangles, deviation_um, top_surface) = timings.time("mesh", || {
        Ok::<_, Error>(match &options.adaptive {
            Some(adaptive) => {
                let (mesh, triangulation) =
                    Mesh::adaptive_parts(&top, None, &mesh_options, adaptive)?;
                let z: Vec<f64> = mesh.positions_mm[..triangulation.pixels.len()]
                    .iter()
                    .map(|p| p[2] as f64)
                    .collect();
                let surface = HeightField {
                    heights_mm: interpolate(&triangulation, &z, (w, h)),
                    ..top.clone()
                };
                let n = triangulation.triangles.len();
                (mesh, n, triangulation.max_error * 1e3, surface)
            }
            None => {
                let mesh = Mesh::from_height_field(&top, None, &mesh_options)?;
                (mesh, 2 * (w - 1) * (h - 1), 0.0, top.clone())
            }
        })
    })?;
    let volume_mm3 = signed_volume_mm3(&mesh);
    let extents_mm = extents_mm(&mesh);

    stage(0.4, "analysis")?;
    let source_print = at_print_scale(&heights)?;
    let (source_analysis, solid_analysis) = timings.time("analysis", || {
        rayon::join(
            || analyze_height(&source_print, &AnalysisOptions::default()),
            || analyze_height(&top_surface, &AnalysisOptions::default()),
        )
    });
    let comparison = match (source_analysis, solid_analysis) {
        (Ok(source), Ok(solid)) => compare(&source.to_json(), &solid.to_json()),
        (Err(error), _) | (_, Err(error)) => json!({"error": error.to_string()}),
    };
    let report = json!({
        "format": PRINT_REPORT_FORMAT,
        "source": texture.provenance().sources.first().map(|p| p.display().to_string()),
        "units": "mm",
        "width": w,
        "height": h,
        "source_pixel_size_mm": source.pixel_size_mm,
        "print_pixel_size_mm": top.pixel_size_mm,
        "source_pixel_size_y_mm": source.pixel_size_y_mm,
        "print_pixel_size_y_mm": top.pixel_size_y_mm,
        "scale": options.scale,
        "relief_exaggeration": options.relief_exaggeration,
        "vertical_scale": vertical,
        "base_mm": options.base_mm,
        "s_filter": options.smallest_feature_mm.map(|d| json!({
            "smallest_feature_print_mm": d,
            "nesting_index_object_mm": d / options.scale,
            "filter": "ISO 16610-61 Gaussian",
        })),
        "mesh": {
            "kind": if options.adaptive.is_some() { "adaptive" } else { "grid" },
            "max_error_um": options.adaptive.map(|a| a.max_error_um),
            "max_triangles": options.adaptive.and_then(|a| a.max_triangles),
            "deviation_um": deviation_um,
            "error_definition": "largest |top z − filtered print-scale height| over every pixel centre, µm at print scale",
            "top_triangles": top_triangles,
            "grid_triangles": 2 * (w - 1) * (h - 1),
            "vertices": mesh.positions_mm.len(),
            "triangles": mesh.triangles.len(),
        },
        "solid": {
            "volume_mm3": volume_mm3,
            "extents_mm": extents_mm,
        },
        "comparison": comparison,
        "timings_ms": timings.stages.iter().map(|(s, ms)| (s.to_string(), json!(ms))).collect::<Map<_, _>>(),
    });
    let _ = progress.report(1.0, "done");
    Ok(Solid {
        mesh,
        top_triangles,
        deviation_um,
        volume_mm3,
        extents_mm,
        report,
        timings,
    })
}

/// Each parameter and PSD summary number of the source (at print scale) beside the solid's,
/// with the solid's relative difference in percent (null where either is undefined or the
/// source is 0).
fn compare(source: &Value, solid: &Value) -> Value {
    let side_by_side = |a: &Value, b: &Value| -> Value {
        let mut out = Map::new();
        for (name, value) in a.as_object().into_iter().flatten() {
            let (Some(x), other) = (value.as_f64(), b.get(name)) else {
                continue;
            };
            let y = other.and_then(Value::as_f64);
            let difference = y.filter(|_| x != 0.0).map(|y| 100.0 * (y - x) / x.abs());
            out.insert(
                name.clone(),
                json!({"source": x, "solid": y, "difference_percent": difference}),
            );
        }
        Value::Object(out)
    };
    json!({
        "analysis": "default (plane form, no S/L filter) at print scale",
        "parameters": side_by_side(&source["parameters"], &solid["parameters"]),
        "spectrum": side_by_side(&source["spectrum"]["summary"], &solid["spectrum"]["summary"]),
    })
}

/// Σ over triangles of p·(q × r)/6: the enclosed volume of a closed mesh oriented outward.
fn signed_volume_mm3(mesh: &Mesh) -> f64 {
    mesh.triangles
        .iter()
        .map(|t| {
            let [p, q, r] = t.map(|v| mesh.positions_mm[v as usize].map(f64::from));
            let cross = [
                q[1] * r[2] - q[2] * r[1],
                q[2] * r[0] - q[0] * r[2],
                q[0] * r[1] - q[1] * r[0],
            ];
            (p[0] * cross[0] + p[1] * cross[1] + p[2] * cross[2]) / 6.0
        })
        .sum()
}

fn extents_mm(mesh: &Mesh) -> [f64; 3] {
    std::array::from_fn(|k| {
        let (lo, hi) = mesh
            .positions_mm
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[k] as f64), hi.max(p[k] as f64))
            });
        hi - lo
    })
}

/// Writes `solid` to `out` in the format of its extension and, with `report`, its report as
/// JSON, together: both are staged in `out`'s folder and moved into place at once, so a failure
/// leaves neither. `report` must be in the same folder; existing files are replaced only with
/// `replace`.
pub fn write_solid(out: &Path, report: Option<&Path>, solid: &Solid, replace: bool) -> Result<()> {
    let format = SolidFormat::from_path(out)?;
    let folder_of = |path: &Path| match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => Path::new(".").to_owned(),
    };
    let name_of = |path: &Path, what: &'static str| {
        path.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| Error::parameter(what, format!("{}: no file name", path.display())))
    };
    let folder = folder_of(out);
    let solid_name = name_of(out, "solid output")?;
    let mut names = vec![solid_name.clone()];
    if let Some(report) = report {
        if folder_of(report) != folder {
            return Err(Error::parameter(
                "print report",
                format!(
                    "{} must be in the folder of the solid ({}): both are committed together",
                    report.display(),
                    folder.display()
                ),
            ));
        }
        let report_name = name_of(report, "print report")?;
        if report_name == solid_name {
            return Err(Error::parameter(
                "print report",
                "is the solid's own file name",
            ));
        }
        names.push(report_name);
    }
    let name_refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let staging = Staging::new(&folder, &name_refs, replace)?;
    let staged = staging.path(&solid_name);
    match format {
        SolidFormat::Stl => solid.mesh.write_stl(&staged)?,
        SolidFormat::ThreeMf => solid.mesh.write_3mf(&staged)?,
    }
    if let Some(report_name) = names.get(1) {
        staging::write_json(&staging.path(report_name), &solid.report)?;
    }
    staging.commit()
}
