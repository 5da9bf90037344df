//! A library record: what the user says about a scan ([`Entry`]: name, material, tags, notes,
//! the physical sample and date) and what is read from its texture folder ([`Scan`]: the
//! device and capture metadata of `report.json`, the pixel size, the analysis with the filters
//! applied, the [`Descriptor`], a thumbnail, the folder and the content hash).
//!
//! **Content hash**: SHA-256 over the decoded maps — width, height and pixel size, then the
//! height field (f32 mm, little-endian) and the linear albedo as read (f32 RGB) — so the same
//! scan is recognised whatever folder it is in (a moved or copied folder), and re-encoding its
//! files without changing a value does not make it a new scan.

use std::path::{Path, PathBuf};

use serde_json::{json, Map, Value};
use sha2::{Digest, Sha256};

use super::descriptor::Descriptor;
use crate::analysis::{analyze, Analysis, AnalysisOptions};
use crate::error::{Error, Result};
use crate::formats::maps;
use crate::formats::source::{identify, open_complete_texture, OpenOptions, SourceKind};
use crate::formats::texture_folder::FolderReport;
use crate::texture::Texture;

/// Longer side of a record's thumbnail, pixels (at most; block means of the albedo).
pub const THUMBNAIL_PX: usize = 128;

/// The keys of `report.json` kept as a record's capture metadata (those present).
const CAPTURE_KEYS: &[&str] = &[
    "capture_format",
    "source",
    "width",
    "height",
    "pixel_size_mm",
    "encoding",
    "light_model",
    "dark_frame",
    "solver",
    "integration",
    "plane_removed",
    "height_filters",
    "normal_convention",
    "provenance",
];

/// What the user says about a scan.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Entry {
    /// The record's name, unique in its library (default: the folder's name).
    pub name: Option<String>,
    /// The material (e.g. "denim", "P120 sandpaper").
    pub material: String,
    /// Free tags.
    pub tags: Vec<String>,
    /// Free notes.
    pub notes: String,
    /// The physical sample this scan is of, with the date it was scanned (`YYYY-MM-DD`): scans
    /// of one sample over time.
    pub sample: Option<(String, String)>,
}

/// What a record keeps of a texture folder (besides its descriptor and thumbnail).
#[derive(Debug, Clone, PartialEq)]
pub struct ScanInfo {
    /// The folder, absolute.
    pub folder: PathBuf,
    /// The content hash ([`record`](self) module doc), hex.
    pub content_hash: String,
    /// Columns and rows.
    pub size: (usize, usize),
    /// Pixel size, mm.
    pub pixel_size_mm: f64,
    /// Device and capture metadata from `report.json` (`CAPTURE_KEYS`; `{}` without a report).
    pub capture: Value,
    /// `analysis.json` of the default analysis (plane form, no S/L filter), without timings.
    pub analysis: Value,
}

/// What is read from a texture folder: everything a record stores about the scan.
#[derive(Debug, Clone)]
pub struct Scan {
    /// The folder, hash, size, metadata and analysis.
    pub info: ScanInfo,
    /// The descriptor.
    pub descriptor: Descriptor,
    /// The thumbnail, PNG.
    pub thumbnail_png: Vec<u8>,
}

impl Scan {
    /// Reads and analyses the texture source `folder`: a reconstruction or remix folder, or
    /// another instrument's file (its non-measured points filled, [`open_complete_texture`];
    /// non-square pixels refused, as the descriptors compare spectra on square pixels).
    pub fn read(folder: &Path) -> Result<Scan> {
        let kind = identify(folder)?;
        let (texture, _) = open_complete_texture(folder, &OpenOptions::default())?;
        texture.require_square("the library")?;
        let analysis = analyze(&texture, &AnalysisOptions::default())?;
        let report = match kind {
            SourceKind::TextureFolder => FolderReport::read(folder)?.json,
            _ => Value::Object(Map::new()),
        };
        let capture: Map<String, Value> = CAPTURE_KEYS
            .iter()
            .filter_map(|&key| report.get(key).map(|v| (key.to_string(), v.clone())))
            .collect();
        let folder = std::path::absolute(folder).map_err(|e| Error::io(folder, e))?;
        Scan::from_analysis(&texture, &analysis, folder, Value::Object(capture))
    }

    /// A scan of `texture` (in `folder`) with its `analysis` computed already: what
    /// [`Scan::read`] does after reading, for callers that hold the texture (the C ABI,
    /// Grasshopper) or analyse many at once.
    pub fn from_analysis(
        texture: &Texture,
        analysis: &Analysis,
        folder: PathBuf,
        capture: Value,
    ) -> Result<Scan> {
        let mut analysis_json = analysis.to_json();
        if let Some(object) = analysis_json.as_object_mut() {
            object.remove("timings_ms");
        }
        Ok(Scan {
            info: ScanInfo {
                folder,
                content_hash: content_hash(texture),
                size: texture.size(),
                pixel_size_mm: texture.pixel_size_mm(),
                capture,
                analysis: analysis_json,
            },
            descriptor: Descriptor::new(analysis, texture),
            thumbnail_png: thumbnail(texture)?,
        })
    }
}

/// The content hash of the module doc, lower-case hex.
pub fn content_hash(texture: &Texture) -> String {
    let mut hasher = Sha256::new();
    let (w, h) = texture.size();
    hasher.update((w as u64).to_le_bytes());
    hasher.update((h as u64).to_le_bytes());
    hasher.update(texture.pixel_size_mm().to_le_bytes());
    for z in texture.height_field().heights_mm.as_slice() {
        hasher.update(z.to_le_bytes());
    }
    for rgb in texture.albedo().as_slice() {
        for c in rgb {
            hasher.update(c.to_le_bytes());
        }
    }
    hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The albedo in block means to at most [`THUMBNAIL_PX`] on the longer side, as PNG.
fn thumbnail(texture: &Texture) -> Result<Vec<u8>> {
    let (w, h) = texture.size();
    let factor = w.max(h).div_ceil(THUMBNAIL_PX).max(1);
    let small = if factor > 1 {
        texture.downsampled(factor)?.albedo().clone()
    } else {
        texture.albedo().clone()
    };
    maps::encode_albedo_png(&small)
}

/// Checks a date as `YYYY-MM-DD` (a real day of the Gregorian calendar).
pub fn check_date(date: &str) -> Result<()> {
    let parts: Vec<&str> = date.split('-').collect();
    let number = |s: &str, digits: usize| {
        (s.len() == digits && s.bytes().all(|b| b.is_ascii_digit()))
            .then(|| s.parse::<u32>().ok())
            .flatten()
    };
    let valid = match parts.as_slice() {
        [y, m, d] => match (number(y, 4), number(m, 2), number(d, 2)) {
            (Some(y), Some(m @ 1..=12), Some(d)) => {
                let leap = y % 4 == 0 && (y % 100 != 0 || y % 400 == 0);
                let days = [
                    31,
                    if leap { 29 } else { 28 },
                    31,
                    30,
                    31,
                    30,
                    31,
                    31,
                    30,
                    31,
                    30,
                    31,
                ];
                (1..=days[m as usize - 1]).contains(&d)
            }
            _ => false,
        },
        _ => false,
    };
    if valid {
        Ok(())
    } else {
        Err(Error::parameter(
            "date",
            format!("`{date}`: expected a day as YYYY-MM-DD, e.g. 2026-03-01"),
        ))
    }
}

/// The day number of a date `YYYY-MM-DD` ([`check_date`]): days since 1970-01-01 in the
/// proleptic Gregorian calendar (H. Hinnant's `days_from_civil`).
pub fn day_number(date: &str) -> Result<i64> {
    check_date(date)?;
    let part = |range: std::ops::Range<usize>| date[range].parse::<i64>().expect("checked digits");
    let (y, m, d) = (part(0..4), part(5..7), part(8..10));
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let year_of_era = y - era * 400;
    let day_of_year = (153 * (m + if m > 2 { -3 } else { 9 }) + 2) / 5 + d - 1;
    let day_of_era = year_of_era * 365 + year_of_era / 4 - year_of_era / 100 + day_of_year;
    Ok(era * 146_097 + day_of_era - 719_468)
}

/// Checks what the user says about a scan, and names it: `name`, or the folder's name.
pub(crate) fn checked_name(entry: &Entry, folder: &Path) -> Result<String> {
    let name = match &entry.name {
        Some(name) => name.clone(),
        None => folder
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
    };
    let text_ok = |s: &str| !s.trim().is_empty() && !s.chars().any(char::is_control);
    if !text_ok(&name) {
        return Err(Error::parameter(
            "name",
            format!("`{name}`: a record's name must be non-empty text without control characters"),
        ));
    }
    if !text_ok(&entry.material) {
        return Err(Error::parameter(
            "material",
            format!(
                "`{}`: must be non-empty text without control characters",
                entry.material
            ),
        ));
    }
    if let Some(tag) = entry.tags.iter().find(|t| !text_ok(t)) {
        return Err(Error::parameter(
            "tag",
            format!("`{tag}`: a tag must be non-empty text without control characters"),
        ));
    }
    if let Some((sample, date)) = &entry.sample {
        if !text_ok(sample) {
            return Err(Error::parameter(
                "sample",
                format!("`{sample}`: must be non-empty text without control characters"),
            ));
        }
        check_date(date)?;
    }
    Ok(name)
}

/// A stored record (everything but its descriptor and thumbnail, which
/// [`super::Library::index`] and [`super::Library::thumbnail_png`] give).
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Its id in the library.
    pub id: i64,
    /// Its unique name.
    pub name: String,
    /// Its material.
    pub material: String,
    /// Its tags, sorted.
    pub tags: Vec<String>,
    /// Free notes.
    pub notes: String,
    /// The physical sample and the date of the scan.
    pub sample: Option<(String, String)>,
    /// When it was added, UTC, `YYYY-MM-DD HH:MM:SS`.
    pub added_utc: String,
    /// The scan: folder, content hash, size, metadata, analysis.
    pub scan: ScanInfo,
}

impl Record {
    /// The record as JSON (`library show --json`, `library export --json`).
    pub fn to_json(&self) -> Value {
        let scan = &self.scan;
        json!({
            "name": self.name,
            "material": self.material,
            "tags": self.tags,
            "notes": self.notes,
            "sample": self.sample.as_ref().map(|(s, _)| s),
            "date": self.sample.as_ref().map(|(_, d)| d),
            "added_utc": self.added_utc,
            "folder": scan.folder.display().to_string(),
            "content_hash": scan.content_hash,
            "width": scan.size.0,
            "height": scan.size.1,
            "pixel_size_mm": scan.pixel_size_mm,
            "capture": scan.capture,
            "filters": scan.analysis["filters"],
            "parameters": scan.analysis["parameters"],
            "spectrum": scan.analysis["spectrum"]["summary"],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn day_numbers_count_days_across_months_leap_years_and_centuries() {
        assert_eq!(day_number("1970-01-01").unwrap(), 0);
        assert_eq!(day_number("1969-12-31").unwrap(), -1);
        assert_eq!(
            day_number("2000-03-01").unwrap() - day_number("2000-02-28").unwrap(),
            2
        );
        assert_eq!(
            day_number("1900-03-01").unwrap() - day_number("1900-02-28").unwrap(),
            1
        );
        // 2026-03-01 is 56 years and 14 leap days after 1970 plus January and February.
        assert_eq!(day_number("2026-03-01").unwrap(), 56 * 365 + 14 + 31 + 28);
        assert!(day_number("2026-02-30").is_err());
    }

    #[test]
    fn dates_are_real_days() {
        for good in ["2026-03-01", "2024-02-29", "2000-02-29", "1999-12-31"] {
            assert!(check_date(good).is_ok(), "{good}");
        }
        for bad in [
            "2026-3-01",
            "2023-02-29",
            "1900-02-29",
            "2026-13-01",
            "2026-04-31",
            "yesterday",
            "2026-03-01x",
        ] {
            let error = check_date(bad).unwrap_err().to_string();
            assert!(
                error.contains(bad) && error.contains("YYYY-MM-DD"),
                "{error}"
            );
        }
    }
}
