//! A library's records as a table for spreadsheets: CSV (RFC 4180: comma-separated, fields with
//! commas, quotes or line breaks quoted, quotes doubled; one header line) or JSON (an array of
//! [`Record::to_json`]). Columns: the record's metadata, then every ISO 25178 parameter of its
//! analysis under its `analysis.json` name (units in the names; empty where undefined), then the
//! spectrum's dominant period, lay direction and PSD slope. Written atomically; an existing
//! file is replaced only when asked.

use std::path::Path;

use serde_json::{json, Value};

use super::Record;
use crate::error::Result;
use crate::staging;

/// The spectrum summary's columns.
pub(crate) const SPECTRUM_COLUMNS: [&str; 3] =
    ["dominant_period_mm", "lay_direction_deg", "psd_slope"];

/// The records as CSV text.
pub fn csv(records: &[Record]) -> String {
    // The parameter names of the first record's analysis (every record has the same analysis).
    let parameters: Vec<String> = records
        .first()
        .and_then(|r| r.scan.analysis["parameters"].as_object())
        .map(|p| p.keys().cloned().collect())
        .unwrap_or_default();
    let mut header: Vec<String> = [
        "name",
        "material",
        "tags",
        "sample",
        "date",
        "added_utc",
        "folder",
        "width",
        "height",
        "pixel_size_mm",
    ]
    .map(String::from)
    .to_vec();
    header.extend(parameters.iter().cloned());
    header.extend(SPECTRUM_COLUMNS.map(String::from));
    let mut text = line(&header);
    for record in records {
        let mut row = vec![
            record.name.clone(),
            record.material.clone(),
            record.tags.join(";"),
            record
                .sample
                .as_ref()
                .map(|s| s.0.clone())
                .unwrap_or_default(),
            record
                .sample
                .as_ref()
                .map(|s| s.1.clone())
                .unwrap_or_default(),
            record.added_utc.clone(),
            record.scan.folder.display().to_string(),
            record.scan.size.0.to_string(),
            record.scan.size.1.to_string(),
            record.scan.pixel_size_mm.to_string(),
        ];
        let number = |v: &Value| v.as_f64().map(|v| v.to_string()).unwrap_or_default();
        row.extend(
            parameters
                .iter()
                .map(|p| number(&record.scan.analysis["parameters"][p])),
        );
        let summary = &record.scan.analysis["spectrum"]["summary"];
        row.extend(SPECTRUM_COLUMNS.iter().map(|c| number(&summary[c])));
        text += &line(&row);
    }
    text
}

fn line(fields: &[String]) -> String {
    let quoted: Vec<String> = fields
        .iter()
        .map(|f| {
            if f.contains([',', '"', '\n', '\r']) {
                format!("\"{}\"", f.replace('"', "\"\""))
            } else {
                f.clone()
            }
        })
        .collect();
    quoted.join(",") + "\r\n"
}

/// The records as JSON (format `microtexture-library-export/1`).
pub fn json(records: &[Record]) -> Value {
    json!({
        "format": "microtexture-library-export/1",
        "records": records.iter().map(Record::to_json).collect::<Vec<_>>(),
    })
}

/// Writes [`csv`] to `path` ([`staging::FileClaim`]): an existing file is replaced only with
/// `replace`, and never one of `inputs` (the library's own files, [`super::Library::files`]).
pub fn write_csv(
    path: &Path,
    records: &[Record],
    replace: bool,
    inputs: impl IntoIterator<Item = impl AsRef<Path>>,
) -> Result<()> {
    let claim = staging::FileClaim::new(path, replace, inputs)?;
    staging::write_bytes(&claim.path(), csv(records).as_bytes())?;
    claim.commit()
}

/// Writes [`json`] to `path`, as [`write_csv`].
pub fn write_json(
    path: &Path,
    records: &[Record],
    replace: bool,
    inputs: impl IntoIterator<Item = impl AsRef<Path>>,
) -> Result<()> {
    let claim = staging::FileClaim::new(path, replace, inputs)?;
    staging::write_json(&claim.path(), &json(records))?;
    claim.commit()
}
