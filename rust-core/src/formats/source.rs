//! Any texture source a user names, recognised in one place: a texture folder (`report.json`:
//! a reconstruction or a remix), a capture folder (`capture.json`, reconstructed with the
//! given options), a float height TIFF (mm, its pixel size given), or an instrument file
//! ([`super::InstrumentFormat`]: X3P, SDF, SUR, PLU, OPD, its pixel size from the file).
//! The command line, the C ABI and the library open their inputs through [`identify`] and
//! [`open`] instead of looking at the files themselves.
//!
//! An instrument file opens as a height field in mm with the file's two spacings and its
//! non-measured points as NaN ([`height_field`]); [`open_texture`] makes it a texture (normals
//! from the heights, a uniform grey albedo). Each entry point then takes them as it can: the
//! analysis skips or fills non-measured points as ISO 25178 does, and what needs a complete
//! grid or square pixels fills them ([`Texture::filled`]) or refuses them by name
//! ([`Texture::require_measured`], [`Texture::require_square`]).

use std::path::Path;

use super::{read_as, InstrumentFormat, ReadLimits, Topography};
use crate::capture::Capture;
use crate::error::{Error, Result};
use crate::formats::maps::read_tiff_grid;
use crate::grid::Grid;
use crate::heightfield::{check_pixel_size_mm, Edges, HeightField};
use crate::pipeline::{reconstruct, ReconstructOptions};
use crate::progress::NoProgress;
use crate::texture::{Provenance, Texture};

use super::texture_folder::{read_texture, FolderReport};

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
            SourceKind::Instrument(format) => {
                let article = match format {
                    InstrumentFormat::X3p | InstrumentFormat::Sdf => "an",
                    _ => "a",
                };
                format!("{article} {} file", format.name())
            }
        }
    }
}

/// What [`identify`] finds at `path` (a folder's `report.json` first, then `capture.json`; a
/// file's first bytes). Errors name the path and what was expected.
pub fn identify(path: &Path) -> Result<SourceKind> {
    // Nothing there at all is the file system's answer (not found), not a format's.
    std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if FolderReport::exists_in(path) {
        return Ok(SourceKind::TextureFolder);
    }
    if path.join(crate::capture::MANIFEST_FILE).is_file() {
        return Ok(SourceKind::Capture);
    }
    if path.is_file() {
        if let Some(format) = InstrumentFormat::sniff(path) {
            return Ok(SourceKind::Instrument(format));
        }
        // A file named as an instrument's that does not begin as one is that format damaged,
        // not a height TIFF.
        let extension = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        if let Some(format) = InstrumentFormat::ALL
            .into_iter()
            .find(|f| extension.as_deref() == Some(f.extension()))
        {
            return Err(Error::Format {
                path: path.to_owned(),
                message: format!(
                    "its extension .{} says {} file, but it does not begin as one",
                    format.extension(),
                    SourceKind::Instrument(format).describe()
                ),
            });
        }
        return Ok(SourceKind::HeightTiff);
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
            Opened::Height(HeightField::square(read_tiff_grid(path)?, pixel_size_mm))
        }
        SourceKind::Instrument(format) => Opened::Height(height_field(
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

/// `topography` as a height field in mm: its heights (NaN where not measured) and both
/// spacings, each checked ([`check_pixel_size_mm`]; errors name the file). A spacing that
/// differs from the other by at most [`crate::heightfield::SQUARE_TOLERANCE`] (writers round
/// the spacing they print) is taken as square.
pub fn height_field(path: &Path, topography: &Topography) -> Result<HeightField> {
    let spacing = |metres: f64, axis: &str| {
        check_pixel_size_mm(metres * 1e3).map_err(|e| Error::Format {
            path: path.to_owned(),
            message: format!("its spacing along {axis}: {e}"),
        })
    };
    let mut field = HeightField {
        heights_mm: topography.heights_mm(),
        pixel_size_mm: spacing(topography.dx_m, "x")?,
        pixel_size_y_mm: spacing(topography.dy_m, "y")?,
    };
    if field.is_square() {
        field.pixel_size_y_mm = field.pixel_size_mm;
    }
    Ok(field)
}

/// The grey of the uniform albedo an instrument's or a height TIFF's texture has (linear).
pub const UNIFORM_ALBEDO: f32 = 0.5;

/// Heights alone as a texture: normals from the heights (one-sided at the border, NaN next
/// to a non-measured point), a uniform albedo of [`UNIFORM_ALBEDO`], the provenance
/// `method` (`"instrument"`, `"height"`) with `path` as its source and `parameters`.
pub fn height_texture(
    height: HeightField,
    method: &str,
    path: &Path,
    parameters: serde_json::Value,
) -> Result<Texture> {
    let (w, h) = (height.width(), height.height());
    let normals = height.normals(Edges::OneSided);
    let mut provenance = Provenance::new(method);
    provenance.sources.push(path.to_owned());
    provenance.parameters = parameters;
    Texture::new(
        height,
        normals,
        Grid::filled(w, h, [UNIFORM_ALBEDO; 3]),
        provenance,
    )
}

/// Any texture source at `path` as a texture ([`open`]): a texture folder or a reconstructed
/// capture as it is, a height TIFF or an instrument file through [`height_texture`] (with the
/// format, the instrument and the non-measured points in the provenance). Non-measured points
/// and non-square pixels are kept: the caller fills or refuses them.
pub fn open_texture(path: &Path, options: &OpenOptions) -> Result<Texture> {
    let (kind, opened) = open(path, options)?;
    match opened {
        Opened::Texture(texture) => Ok(texture),
        Opened::Height(height) => {
            let (method, parameters) = match kind {
                SourceKind::Instrument(format) => (
                    "instrument",
                    serde_json::json!({
                        "format": format.name(),
                        "pixel_size_mm": height.pixel_size_mm,
                        "pixel_size_y_mm": height.pixel_size_y_mm,
                        "non_measured_points": height.non_measured(),
                    }),
                ),
                _ => (
                    "height",
                    serde_json::json!({"pixel_size_mm": height.pixel_size_mm}),
                ),
            };
            height_texture(height, method, path, parameters)
        }
    }
}

/// [`open_texture`] for the entry points that need every height (remix, displace, print, the
/// library): non-measured points filled by the documented method ([`Texture::filled`]:
/// Laplace interpolation, recorded in the provenance), with what the fill did when there were
/// any. Non-square pixels are kept (what cannot take them refuses them by name).
pub fn open_complete_texture(
    path: &Path,
    options: &OpenOptions,
) -> Result<(Texture, Option<crate::fill::Fill>)> {
    let texture = open_texture(path, options)?;
    if texture.height_field().non_measured() == 0 {
        return Ok((texture, None));
    }
    let (filled, fill) = texture.filled()?;
    Ok((filled, Some(fill)))
}
