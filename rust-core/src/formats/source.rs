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

use super::texture_folder::{
    read_memory, read_texture, texture_files, texture_size, FolderReport, TEXTURE_BYTES_PER_PIXEL,
};
use crate::budget::{bytes, Estimate};
use crate::capture::CaptureSize;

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

/// What the headers of the source at `path` say, read before anything is decoded
/// ([`header`]): what a caller estimates the memory of opening it from ([`SourceHeader::open_memory`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SourceHeader {
    /// What the path holds.
    pub kind: SourceKind,
    /// Columns and rows, from the headers alone; `None` for an instrument file, whose header is
    /// inside the file and read with it (its reader checks what the file decodes to against
    /// the read limits before it allocates), so a caller admits its work once it is read.
    pub size: Option<(usize, usize)>,
    /// The pixel spacing `(Δx, Δy)` in mm a texture folder's report or a capture's manifest
    /// states; `None` for a height TIFF and an instrument file.
    pub spacing_mm: Option<(f64, f64)>,
    /// A capture's images, from its manifest and image headers.
    pub capture: Option<CaptureSize>,
}

/// Reads what the headers of the source at `path` say ([`SourceHeader`]): a texture folder's
/// `height.tiff` header, a capture's manifest and image headers, a height TIFF's header.
pub fn header(path: &Path) -> Result<SourceHeader> {
    let kind = identify(path)?;
    let (size, spacing_mm, capture) = match kind {
        SourceKind::TextureFolder => {
            let d = FolderReport::read(path)?.pixel_size_mm;
            (Some(texture_size(path)?), Some((d, d)), None)
        }
        SourceKind::Capture => {
            let capture = Capture::size_of(path, None)?;
            let d = capture.pixel_size_mm;
            (
                Some((capture.width, capture.height)),
                Some((d, d)),
                Some(capture),
            )
        }
        SourceKind::HeightTiff => (Some(super::maps::tiff_dimensions(path)?), None, None),
        SourceKind::Instrument(_) => (None, None, None),
    };
    Ok(SourceHeader {
        kind,
        size,
        spacing_mm,
        capture,
    })
}

/// Peak bytes per pixel of opening heights alone (a height TIFF, an instrument file once read)
/// as a complete texture: the file's grid in f64 and its heights in mm, then the texture
/// (height, normals, albedo: [`TEXTURE_BYTES_PER_PIXEL`]) with, when points are not measured,
/// the fill's f64 heights and conjugate-gradient vectors and the filled texture beside it.
pub const HEIGHTS_OPEN_BYTES_PER_PIXEL: f64 = 104.0;

impl SourceHeader {
    /// The peak memory of [`open`] or [`open_complete_texture`] with `options` for a field of
    /// `size` (the header's, or an instrument file's once read), the opened texture included:
    /// a texture folder's read ([`read_memory`]), a capture's decoding and reconstruction
    /// ([`crate::export::reconstruction_run_memory`]'s first two phases), or heights alone
    /// ([`HEIGHTS_OPEN_BYTES_PER_PIXEL`]; an instrument file's own bytes besides).
    pub fn open_memory(&self, size: (usize, usize), options: &OpenOptions) -> Estimate {
        let pixels = size.0.saturating_mul(size.1);
        let what = format!(
            "opening a {}×{} px {}",
            size.0,
            size.1,
            self.kind.describe()
        );
        match (self.kind, &self.capture) {
            (SourceKind::TextureFolder, _) => Estimate::new(what, read_memory(size).bytes),
            (SourceKind::Capture, Some(capture)) => {
                let reconstruction = crate::pipeline::reconstruction_memory(
                    size,
                    capture.lights,
                    &options.reconstruct,
                );
                Estimate::new(
                    what,
                    capture
                        .decode_memory()
                        .bytes
                        .max(capture.decoded_bytes.saturating_add(reconstruction.bytes)),
                )
            }
            _ => Estimate::new(what, bytes(pixels, HEIGHTS_OPEN_BYTES_PER_PIXEL)),
        }
    }

    /// The bytes of the opened texture of a `size` field, held by the work that follows.
    pub fn held_bytes(size: (usize, usize)) -> u64 {
        bytes(size.0.saturating_mul(size.1), TEXTURE_BYTES_PER_PIXEL)
    }
}

/// The files opening the source at `path` reads: what no output of a run reading it may
/// replace (a texture folder's maps and report, a capture's manifest and images, the file).
pub fn source_files(path: &Path) -> Result<Vec<std::path::PathBuf>> {
    Ok(match identify(path)? {
        SourceKind::TextureFolder => texture_files(path).into(),
        SourceKind::Capture => {
            let (manifest, _) = crate::capture::Manifest::read(path)?;
            manifest
                .images
                .iter()
                .chain(&manifest.dark)
                .map(|name| path.join(name))
                .chain(std::iter::once(path.join(crate::capture::MANIFEST_FILE)))
                .collect()
        }
        SourceKind::HeightTiff | SourceKind::Instrument(_) => vec![path.to_owned()],
    })
}

impl SourceHeader {
    /// Admits by the memory budget ([`crate::budget::admit`]) the run `work` estimates for a
    /// field of `size` whose opening peaks at the given bytes ([`SourceHeader::open_memory`]),
    /// from the headers, before anything is decoded; an instrument file's run is admitted by
    /// [`open_complete_admitted`] once its file is read.
    pub fn admit(
        &self,
        options: &OpenOptions,
        work: impl Fn((usize, usize), u64) -> Estimate,
    ) -> Result<()> {
        match self.size {
            Some(size) => crate::budget::admit(&work(size, self.open_memory(size, options).bytes)),
            None => Ok(()),
        }
    }
}

/// [`open_complete_texture`] of the source whose `header` was read (and admitted,
/// [`SourceHeader::admit`]): an instrument file's run — `work` for its field — is admitted once
/// its file is read, before any other work.
pub fn open_complete_admitted(
    path: &Path,
    header: &SourceHeader,
    options: &OpenOptions,
    work: impl Fn((usize, usize), u64) -> Estimate,
) -> Result<(Texture, Option<crate::fill::Fill>)> {
    let opened = open_complete_texture(path, options)?;
    if header.size.is_none() {
        let size = opened.0.size();
        crate::budget::admit(&work(size, header.open_memory(size, options).bytes))?;
    }
    Ok(opened)
}

/// The texture of a texture folder at `path`; anything else is refused naming what it is
/// ([`check_texture_folder`]).
pub fn open_texture_folder(path: &Path) -> Result<Texture> {
    check_texture_folder(path)?;
    read_texture(path)
}

/// Refuses anything at `path` but a texture folder, naming what it is: what a command checks
/// before it reads the folder's headers.
pub fn check_texture_folder(path: &Path) -> Result<()> {
    match identify(path) {
        Ok(SourceKind::TextureFolder) => Ok(()),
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

/// The waveband in which the heights at `path` (of `kind`, a field of `size` pixels of
/// `pixel_size_mm`) are trustworthy, for an analysis' default S- and L-filters
/// ([`crate::characteristics`]), or why there is none: a reconstruction folder's
/// `report.json` states it (`instrument_limits`); a capture folder has its
/// `characterization.json`'s or the model's; another instrument's file or a bare height TIFF
/// has none of this scanner's.
pub fn trusted_waveband(
    path: &Path,
    kind: SourceKind,
    size: (usize, usize),
    pixel_size_mm: f64,
) -> std::result::Result<crate::characteristics::Waveband, String> {
    use crate::characteristics::{self, CharacterizationSummary, InstrumentLimits};
    match kind {
        SourceKind::TextureFolder => {
            let report = FolderReport::read(path).map_err(|e| e.to_string())?;
            InstrumentLimits::from_report(&report.json).ok_or_else(|| {
                "its report.json states no trusted waveband (a remix, or a reconstruction by an \
                 older version)"
                    .to_string()
            })
        }
        SourceKind::Capture => {
            let file = path.join(characteristics::CHARACTERIZATION_FILE);
            let found = file
                .is_file()
                .then(|| CharacterizationSummary::read(&file))
                .transpose()
                .map_err(|e| e.to_string())?;
            Ok(characteristics::limits(found.as_ref(), pixel_size_mm, size, None).waveband)
        }
        SourceKind::HeightTiff | SourceKind::Instrument(_) => Err(format!(
            "{} carries no waveband of this scanner",
            kind.describe()
        )),
    }
}
