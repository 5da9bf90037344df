//! Two scans of one physical sample compared — e.g. a bioplastic before and after ageing: the
//! later scan B registered to the earlier A by sub-pixel phase correlation, their height
//! difference `B − A` mapped over the area both cover, and every parameter's change
//! ([`crate::registration`] for the method, the sign convention and the placement plane).
//!
//! **Parameters** are compared over the same area of the sample: both scans are cropped to
//! the rectangle they have in common at the shift rounded to whole pixels
//! ([`crate::registration::common_area`], neither resampled) and each crop is analysed with the
//! default analysis (plane form, no S/L filter, as the library's records) — every ISO 25178
//! parameter of `analysis.json` and the spectrum's dominant period, lay direction and PSD
//! slope, with A's value, B's, the absolute change `B − A` and the relative change
//! `(B − A)/|A|` (none where A is 0 or either is undefined). Parameters that depend on the
//! area (Sz, Spd, …) would otherwise change with the framing alone.
//!
//! **Outputs** ([`Comparison::write`], staged all or nothing): [`DIFFERENCE_TIFF`] (f32, mm,
//! the overlap's size), [`DIFFERENCE_PNG`] (a diverging colour scale,
//! [`crate::formats::maps::write_difference_png`]) and [`COMPARE_JSON`] (format [`COMPARE_FORMAT`]):
//! the scans, the shift in px and mm, the overlap in A's pixels and mm, the placement plane,
//! the difference's statistics and the parameter changes.

use std::path::{Path, PathBuf};

use serde_json::{json, Map, Value};

use super::record::content_hash;
use super::table::SPECTRUM_COLUMNS;
use super::{Library, Record};
use crate::analysis::{analyze_height, AnalysisOptions};
use crate::error::Result;
use crate::formats::maps;
use crate::formats::source::{open_complete_texture, OpenOptions};
use crate::registration::{common_area, difference, Difference};
use crate::staging::{self, Staging};
use crate::texture::Texture;

/// The `format` of [`COMPARE_JSON`].
pub const COMPARE_FORMAT: &str = "microtexture-compare/1";
/// The difference map, f32 mm.
pub const DIFFERENCE_TIFF: &str = "difference.tiff";
/// The difference map, viewable.
pub const DIFFERENCE_PNG: &str = "difference.png";
/// The numbers.
pub const COMPARE_JSON: &str = "compare.json";
/// Every file [`Comparison::write`] writes.
pub const COMPARE_FILES: [&str; 3] = [DIFFERENCE_TIFF, DIFFERENCE_PNG, COMPARE_JSON];

/// One of the two scans compared.
#[derive(Debug, Clone, PartialEq)]
pub struct Side {
    /// The record's name, or the folder as given.
    pub label: String,
    /// The library record, when the scan is one.
    pub record: Option<Record>,
    /// Its texture folder.
    pub folder: PathBuf,
}

impl Side {
    fn to_json(&self) -> Value {
        let record = self.record.as_ref();
        json!({
            "label": self.label,
            "record": record.map(|r| &r.name),
            "sample": record.and_then(|r| r.sample.as_ref().map(|s| &s.0)),
            "date": record.and_then(|r| r.sample.as_ref().map(|s| &s.1)),
            "folder": self.folder.display().to_string(),
        })
    }
}

/// One parameter of both scans.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterChange {
    /// Its `analysis.json` name (unit in the name).
    pub name: String,
    /// A's value (`None`: undefined).
    pub a: Option<f64>,
    /// B's value.
    pub b: Option<f64>,
}

impl ParameterChange {
    /// `B − A`, in the parameter's unit.
    pub fn absolute(&self) -> Option<f64> {
        Some(self.b? - self.a?)
    }

    /// `(B − A)/|A|` (none for A = 0).
    pub fn relative(&self) -> Option<f64> {
        let (a, b) = (self.a?, self.b?);
        (a != 0.0).then(|| (b - a) / a.abs())
    }
}

/// The comparison of two scans (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// The earlier scan (the reference).
    pub a: Side,
    /// The later scan.
    pub b: Side,
    /// The registration and the difference map.
    pub difference: Difference,
    /// Columns and rows of the common area the parameters were computed on.
    pub analysed_size: (usize, usize),
    /// Every parameter's change.
    pub parameters: Vec<ParameterChange>,
}

/// Compares the textures `a` and `b` (module doc).
pub fn compare_textures(a: (&Texture, Side), b: (&Texture, Side)) -> Result<Comparison> {
    let (ta, tb) = (a.0.height_field(), b.0.height_field());
    let difference = difference(ta, tb)?;
    let (ca, cb) = common_area(ta, tb, &difference.registration)?;
    let options = AnalysisOptions::default();
    let (aa, ab) = rayon::join(
        || analyze_height(&ca, &options),
        || analyze_height(&cb, &options),
    );
    let (aa, ab) = (aa?.to_json(), ab?.to_json());
    let values = |analysis: &Value, name: &str| -> Option<f64> {
        analysis["parameters"][name]
            .as_f64()
            .or_else(|| analysis["spectrum"]["summary"][name].as_f64())
    };
    let names: Vec<String> = aa["parameters"]
        .as_object()
        .map(|p| p.keys().cloned().collect())
        .unwrap_or_default();
    let parameters = names
        .iter()
        .map(String::as_str)
        .chain(SPECTRUM_COLUMNS)
        .map(|name| ParameterChange {
            name: name.to_string(),
            a: values(&aa, name),
            b: values(&ab, name),
        })
        .collect();
    Ok(Comparison {
        a: a.1,
        b: b.1,
        difference,
        analysed_size: (ca.width(), ca.height()),
        parameters,
    })
}

impl Library {
    /// Compares the scans `a` and `b`, each a record's name or id ([`Library::resolve`]) or
    /// else a texture folder (module doc).
    pub fn compare(&self, a: &str, b: &str) -> Result<Comparison> {
        let (ta, sa) = self.scan_of(a)?;
        let (tb, sb) = self.scan_of(b)?;
        compare_textures((&ta, sa), (&tb, sb))
    }

    /// The texture `reference` names: a record's (read from its folder, which must still
    /// hold it) or a folder's.
    fn scan_of(&self, reference: &str) -> Result<(Texture, Side)> {
        let record = match self.resolve(reference) {
            Ok(record) => record,
            Err(error) => {
                let folder = Path::new(reference);
                if !folder.join("report.json").is_file() && !folder.is_file() {
                    return Err(error);
                }
                let texture = open_complete_texture(folder, &OpenOptions::default())?.0;
                let side = Side {
                    label: reference.to_string(),
                    record: None,
                    folder: folder.to_owned(),
                };
                return Ok((texture, side));
            }
        };
        let folder = record.scan.folder.clone();
        let texture = open_complete_texture(&folder, &OpenOptions::default())
            .map(|(texture, _)| texture)
            .map_err(|e| {
                self.error(format!(
                    "record `{}`: its folder cannot be read ({e}); if it was moved, `library add` \
                 the moved folder to relink the record",
                    record.name
                ))
            })?;
        if content_hash(&texture) != record.scan.content_hash {
            return Err(self.error(format!(
                "record `{}`: its folder {} holds another scan now (its maps changed since it \
                 was added)",
                record.name,
                folder.display()
            )));
        }
        let side = Side {
            label: record.name.clone(),
            record: Some(record),
            folder,
        };
        Ok((texture, side))
    }
}

impl Comparison {
    /// [`COMPARE_JSON`]: everything but the map itself; `png_range_um` is the |Δ| at the PNG's
    /// full colours.
    pub fn to_json(&self, png_range_um: f64) -> Value {
        let d = &self.difference;
        let registration = &d.registration;
        let (w, h) = d.overlap.size();
        let corner = d.position_mm(0, 0);
        let far = d.position_mm(w - 1, h - 1);
        let step = registration.pixel_size_mm;
        let stats = &d.statistics;
        let largest = &stats.largest;
        let parameters: Map<String, Value> = self
            .parameters
            .iter()
            .map(|p| {
                (
                    p.name.clone(),
                    json!({
                        "a": p.a,
                        "b": p.b,
                        "absolute_change": p.absolute(),
                        "relative_change": p.relative(),
                    }),
                )
            })
            .collect();
        json!({
            "format": COMPARE_FORMAT,
            "a": self.a.to_json(),
            "b": self.b.to_json(),
            "conventions": {
                "frame": "x right, y up, mm from scan A's image centre",
                "shift": "the surface point at p in A lies at p + shift in B",
                "difference": "B − A after the robust placement plane, mm in difference.tiff",
            },
            "pixel_size_mm": step,
            "shift_px": registration.shift_px,
            "shift_mm": registration.shift_mm(),
            "peak_correlation": registration.peak_correlation,
            "overlap": {
                "columns": [d.overlap.columns.start, d.overlap.columns.end],
                "rows": [d.overlap.rows.start, d.overlap.rows.end],
                "width": w,
                "height": h,
                "x_mm": [corner.0 - step / 2.0, far.0 + step / 2.0],
                "y_mm": [far.1 - step / 2.0, corner.1 + step / 2.0],
                "area_mm2": (w * h) as f64 * step * step,
            },
            "placement_plane": {
                "offset_um": d.placement_plane.0 * 1e3,
                "slope_x_um_per_mm": d.placement_plane.1 * 1e3,
                "slope_y_um_per_mm": d.placement_plane.2 * 1e3,
            },
            "difference": {
                "mean_um": stats.mean_um,
                "rms_um": stats.rms_um,
                "volume_change_mm3": stats.volume_change_mm3,
                "png_range_um": png_range_um,
                "largest_change": {
                    "value_um": largest.value_um,
                    "at_mm": largest.at_mm,
                    "region_centroid_mm": largest.centroid_mm,
                    "region_area_mm2": largest.area_mm2,
                    "region_equivalent_radius_mm": largest.equivalent_radius_mm,
                },
            },
            "parameters_area_px": [self.analysed_size.0, self.analysed_size.1],
            "parameters": parameters,
        })
    }

    /// Writes [`COMPARE_FILES`] into `folder` (created if missing), all or nothing; existing
    /// ones are replaced only with `replace`.
    pub fn write(&self, folder: &Path, replace: bool) -> Result<()> {
        let staging = Staging::new(folder, &COMPARE_FILES, replace)?;
        let map = &self.difference.map.heights_mm;
        maps::write_tiff_f32(&staging.path(DIFFERENCE_TIFF), map)?;
        let range_mm = maps::write_difference_png(&staging.path(DIFFERENCE_PNG), map)?;
        staging::write_json(
            &staging.path(COMPARE_JSON),
            &self.to_json(range_mm as f64 * 1e3),
        )?;
        staging.commit()
    }
}
