//! Any texture source a user names, recognised in one place: a texture folder (`report.json`:
//! a reconstruction or a remix), a capture folder (`capture.json`, reconstructed with the
//! given options), a float height TIFF (mm, its pixel size given), or an instrument file
//! ([`super::InstrumentFormat`]: X3P, SDF, SUR, PLU, OPD, its pixel size from the file).
//! The command line, the C ABI and the library open their inputs through [`identify`] and
//! [`open`] instead of looking at the files themselves.
//!
//! An instrument file opens as a height field in mm with the file's spacing. Its non-measured
//! points and non-square pixels are refused here by name (the file, the share of points, the
//! two spacings), for the entry points that need a complete grid of square pixels.

use std::path::Path;

use super::{read_as, InstrumentFormat, ReadLimits, Topography};
use crate::capture::Capture;
use crate::error::{Error, Result};
use crate::formats::maps::read_tiff_grid;
use crate::heightfield::{check_pixel_size_mm, HeightField};
use crate::pipeline::{reconstruct, ReconstructOptions};
use crate::progress::NoProgress;
use crate::texture::Texture;

use super::texture_folder::{read_texture, FolderReport};

/// The largest relative difference of dx and dy still taken as square pixels (writers round
/// the spacing they print: 6.45000000000095e-07 × 6.45e-07 m is square).
pub const SQUARE_TOLERANCE: f64 = 1e-9;

/// What a path holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SourceKind {
    /// A folder with `report.json`: a reconstruction or a remix.
    TextureFolder,
    /// A folder with `capture.json`.
    Capture,
    /// A file of heights in mm, a float TIFF.
    HeightTiff,
    /// Another instrument's topography file.
    Instrument(InstrumentFormat),
}

impl SourceKind {
    /// `"a reconstruction folder"`, `"an X3P (ISO 25178-72) file"`, … for messages.
    pub fn describe(self) -> String {
        match self {
            SourceKind::TextureFolder => "a reconstruction folder".into(),
            SourceKind::Capture => "a capture folder".into(),
            SourceKind::HeightTiff => "a height TIFF".into(),
            SourceKind::Instrument(format) => format!("an {} file", format.name()),
        }
    }
}

/// What [`identify`] finds at `path` (a folder's `report.json` first, then `capture.json`; a
/// file's first bytes). Errors name the path and what was expected.
pub fn identify(path: &Path) -> Result<SourceKind> {
    if FolderReport::exists_in(path) {
        return Ok(SourceKind::TextureFolder);
    }
    if path.join(crate::capture::MANIFEST_FILE).is_file() {
        return Ok(SourceKind::Capture);
    }
    if path.is_file() {
        return Ok(match InstrumentFormat::sniff(path) {
            Some(format) => SourceKind::Instrument(format),
            None => SourceKind::HeightTiff,
        });
    }
    Err(Error::Format {
        path: path.to_owned(),
        message: "neither a reconstruction folder (report.json), a capture folder (capture.json), a height TIFF nor an instrument file (X3P, SDF, SUR, PLU, OPD)".into(),
    })
}

/// How [`open`] opens what it finds.
#[derive(Debug, Clone, Default)]
pub struct OpenOptions {
    /// The pixel size of a height TIFF, mm; refused for every other source (they state theirs).
    pub pixel_size_mm: Option<f64>,
    /// How a capture folder is reconstructed.
    pub reconstruct: ReconstructOptions,
    /// What reading a capture or an instrument file may take.
    pub limits: ReadLimits,
}

/// An opened source: a texture (height, normals, albedo), or heights alone (a height TIFF, an
/// instrument file).
#[derive(Debug, Clone)]
// One value per opened source, moved out at once: boxing the texture would only add a hop.
#[allow(clippy::large_enum_variant)]
pub enum Opened {
    /// A texture folder or a reconstructed capture.
    Texture(Texture),
    /// Heights in mm with their pixel size.
    Height(HeightField),
}

/// Opens `path` as [`identify`] finds it, with `options`. A `pixel_size_mm` given for a source
/// that states its own is refused (the error names `pixel_size_mm`), as is a height TIFF
/// without one.
pub fn open(path: &Path, options: &OpenOptions) -> Result<(SourceKind, Opened)> {
    let kind = identify(path)?;
    if kind != SourceKind::HeightTiff && options.pixel_size_mm.is_some() {
        return Err(Error::Parameter {
            name: "pixel_size_mm",
            message: format!(
                "{} is {}, which states its own pixel size; the option is for a height TIFF",
                path.display(),
                kind.describe()
            ),
        });
    }
    let opened = match kind {
        SourceKind::TextureFolder => Opened::Texture(read_texture(path)?),
        SourceKind::Capture => {
            let capture = Capture::open_limited(path, None, &options.limits)?;
            Opened::Texture(reconstruct(&capture, &options.reconstruct, &mut NoProgress)?.texture)
        }
        SourceKind::HeightTiff => {
            let pixel_size_mm = options.pixel_size_mm.ok_or_else(|| Error::Parameter {
                name: "pixel_size_mm",
                message: format!("required for the height TIFF {}", path.display()),
            })?;
            let pixel_size_mm = check_pixel_size_mm(pixel_size_mm)?;
            Opened::Height(HeightField {
                heights_mm: read_tiff_grid(path)?,
                pixel_size_mm,
            })
        }
        SourceKind::Instrument(format) => Opened::Height(complete_square_height(
            path,
            &read_as(path, format, &options.limits)?,
        )?),
    };
    Ok((kind, opened))
}

/// The texture of a texture folder at `path`; anything else is refused naming what it is.
pub fn open_texture_folder(path: &Path) -> Result<Texture> {
    match identify(path) {
        Ok(SourceKind::TextureFolder) => read_texture(path),
        found => Err(Error::Format {
            path: path.to_owned(),
            message: format!(
                "not a reconstruction or remix folder (no report.json{}); run `microtexture reconstruct` on a capture first",
                found.map_or(String::new(), |kind| format!("; it is {}", kind.describe()))
            ),
        }),
    }
}

/// `topography` as a height field in mm, refused when it has non-measured points or non-square
/// pixels (naming the file, the share, the spacings).
pub fn complete_square_height(path: &Path, topography: &Topography) -> Result<HeightField> {
    let missing = topography.non_measured();
    if missing > 0 {
        return Err(Error::Format {
            path: path.to_owned(),
            message: format!(
                "{missing} non-measured points ({:.2} % of the grid); this needs every point measured",
                100.0 * topography.non_measured_share()
            ),
        });
    }
    let (dx, dy) = (topography.dx_m, topography.dy_m);
    if (dx - dy).abs() > SQUARE_TOLERANCE * dx.max(dy) {
        return Err(Error::Format {
            path: path.to_owned(),
            message: format!(
                "non-square pixels, {} × {} µm; this needs square pixels",
                dx * 1e6,
                dy * 1e6
            ),
        });
    }
    Ok(HeightField {
        heights_mm: topography.heights_mm(),
        pixel_size_mm: check_pixel_size_mm(dx * 1e3)?,
    })
}
