//! Every file format of the library, in both directions, in one home:
//! - the **texture folder** ([`texture_folder`]: `report.json` typed, the texture read back,
//!   the report built) and its **maps** ([`maps`]: the one PNG/TIFF encoder and decoder);
//! - **mesh files**: OBJ + MTL, PLY, STL written by [`crate::mesh::Mesh`]'s methods
//!   (`mesh_write`), 3MF (`threemf`), and OBJ, PLY, STL designs read ([`mesh_read`]);
//! - the **glTF 2.0 binary** of a texture's mesh and material ([`gltf`]);
//! - **any texture source** a user names, recognised in one place ([`source`]);
//! - **other instruments' files**, below.
//!
//! # Other instruments' files
//!
//! The areal topographies that confocal microscopes, white-light interferometers and stylus
//! profilometers write, read into one typed [`Topography`] (heights in metres with their
//! non-measured points, the two pixel spacings, the file's metadata), and written as X3P or
//! SDF.
//!
//! | format | read | write | standard or owner |
//! |---|---|---|---|
//! | X3P ([`x3p`]) | yes | yes | ISO 25178-72 (ISO 5436-2 XML + binary in a zip) |
//! | SDF ([`sdf`]) | ASCII and binary | ASCII and binary | ISO 25178-71 |
//! | SUR ([`sur`]) | yes | no | Digital Surf (MountainsMap) |
//! | PLU ([`plu`]) | yes | no | Sensofar |
//! | OPD ([`opd`]) | yes | no | Veeco/Wyko Vision |
//!
//! **Frame.** A [`Topography`]'s grid is stored as every grid of the library: row 0 is the top
//! of the image as Gwyddion shows the file, column 0 its left; x runs along the columns (right),
//! y up (against the row index). Each format's module states how its stored order maps to that
//! (X3P, SDF, SUR and PLU store the top row first; OPD stores columns, bottom to top).
//!
//! **Units.** Heights and spacings are in metres (`heights_m`, `dx_m`, `dy_m`), whatever the
//! file's unit: metres are what X3P and SDF store, so their round trips are bit-exact.
//! [`Topography::heights_mm`] gives the library's unit.
//!
//! **Non-measured points** are NaN in [`Topography::heights_m`], whatever marked them in the
//! file (a NaN, an invalid-points mask, a sentinel value); [`Topography::non_measured`] counts
//! them.
//!
//! **Memory.** Every reader checks what a file would decode to against
//! [`ReadLimits::max_decoded_bytes`] (the budget of captures, 1 GiB by default) before it
//! allocates, and every size read from a file is checked against the file's length: a malformed
//! file is an [`Error::Format`] naming the file and the field, never a panic or a huge
//! allocation.

pub(crate) mod bytes;
pub mod gltf;
pub mod maps;
pub mod mesh_read;
mod mesh_write;
pub mod opd;
pub mod plu;
pub mod sdf;
pub mod source;
pub mod sur;
pub mod texture_folder;
mod threemf;
pub mod x3p;
pub(crate) mod zip;

use std::path::Path;

pub use crate::capture::ReadLimits;
use crate::error::{Error, Result};
use crate::grid::Grid;

/// The instrument formats this module reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum InstrumentFormat {
    /// ISO 25178-72 XML 3D surface profile (`.x3p`).
    X3p,
    /// ISO 25178-71 surface data file (`.sdf`), ASCII or binary.
    Sdf,
    /// Digital Surf / MountainsMap surface (`.sur`).
    Sur,
    /// Sensofar (`.plu`).
    Plu,
    /// Veeco/Wyko Vision (`.opd`).
    Opd,
}

impl InstrumentFormat {
    /// Every format, in the order of the module doc's table.
    pub const ALL: [InstrumentFormat; 5] = [
        InstrumentFormat::X3p,
        InstrumentFormat::Sdf,
        InstrumentFormat::Sur,
        InstrumentFormat::Plu,
        InstrumentFormat::Opd,
    ];

    /// Its usual file extension, lower case, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            InstrumentFormat::X3p => "x3p",
            InstrumentFormat::Sdf => "sdf",
            InstrumentFormat::Sur => "sur",
            InstrumentFormat::Plu => "plu",
            InstrumentFormat::Opd => "opd",
        }
    }

    /// Its name for messages and reports, e.g. `"X3P (ISO 25178-72)"`.
    pub fn name(self) -> &'static str {
        match self {
            InstrumentFormat::X3p => "X3P (ISO 25178-72)",
            InstrumentFormat::Sdf => "SDF (ISO 25178-71)",
            InstrumentFormat::Sur => "Digital Surf SUR",
            InstrumentFormat::Plu => "Sensofar PLU",
            InstrumentFormat::Opd => "Veeco/Wyko OPD",
        }
    }

    /// The format of the file at `path`, from its first bytes (PLU, which has no signature,
    /// from a leading date and its extension); `None` when it is none of these.
    pub fn sniff(path: &Path) -> Option<InstrumentFormat> {
        use std::io::Read;
        let mut head = [0u8; 64];
        let mut file = std::fs::File::open(path).ok()?;
        let mut len = 0;
        while len < head.len() {
            match file.read(&mut head[len..]) {
                Ok(0) | Err(_) => break,
                Ok(n) => len += n,
            }
        }
        let head = &head[..len];
        let extension = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        if head.starts_with(b"PK\x03\x04") {
            // A zip: an X3P unless it says otherwise by its name (3MF and others are zips too).
            return matches!(extension.as_deref(), Some("x3p") | None)
                .then_some(InstrumentFormat::X3p);
        }
        if [b"aISO-1.0", b"bISO-1.0", b"aISO-2.0", b"bISO-2.0"]
            .iter()
            .any(|magic| head.starts_with(*magic))
        {
            return Some(InstrumentFormat::Sdf);
        }
        if head.starts_with(b"DIGITAL SURF") || head.starts_with(b"DSCOMPRESSED") {
            return Some(InstrumentFormat::Sur);
        }
        if head.starts_with(opd::MAGIC) {
            return Some(InstrumentFormat::Opd);
        }
        if plu::looks_like_plu(head) || matches!(extension.as_deref(), Some("plu" | "apx")) {
            return Some(InstrumentFormat::Plu);
        }
        None
    }
}

/// The instrument that measured a topography, as its file names it (ISO 25178-72's Record2).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Instrument {
    /// Its maker.
    pub manufacturer: Option<String>,
    /// Its model.
    pub model: Option<String>,
    /// Its serial number.
    pub serial: Option<String>,
    /// Its software or firmware version.
    pub version: Option<String>,
}

impl Instrument {
    /// `"Sensofar Sneox1 (serial 350262016, version 1.2)"`, from the parts the file gives;
    /// `None` when it gives none.
    pub fn describe(&self) -> Option<String> {
        let name = [&self.manufacturer, &self.model]
            .into_iter()
            .flatten()
            .cloned()
            .collect::<Vec<_>>()
            .join(" ");
        let details: Vec<String> = [("serial", &self.serial), ("version", &self.version)]
            .into_iter()
            .filter_map(|(label, value)| value.as_ref().map(|v| format!("{label} {v}")))
            .collect();
        match (name.is_empty(), details.is_empty()) {
            (true, true) => None,
            (false, true) => Some(name),
            (true, false) => Some(details.join(", ")),
            (false, false) => Some(format!("{name} ({})", details.join(", "))),
        }
    }
}

/// What a file says of its topography besides the heights.
#[derive(Debug, Clone, PartialEq)]
pub struct Metadata {
    /// The format it was read from (X3P for a topography built in memory).
    pub format: InstrumentFormat,
    /// The instrument, where the file names it.
    pub instrument: Instrument,
    /// Who or what made the file.
    pub creator: Option<String>,
    /// The measurement's date and time, ISO 8601 (`2018-09-15T17:46:09`) where the file gives it.
    pub date: Option<String>,
    /// The file's comment.
    pub comment: Option<String>,
    /// The probing system (ISO 25178-72: `Type` and `Identification`, e.g. an objective).
    pub probing_system: Option<String>,
    /// Other named fields of the file's header, as `(name, value)` in the file's order.
    pub fields: Vec<(String, String)>,
}

impl Metadata {
    /// Metadata of `format` with nothing known.
    pub fn new(format: InstrumentFormat) -> Metadata {
        Metadata {
            format,
            instrument: Instrument::default(),
            creator: None,
            date: None,
            comment: None,
            probing_system: None,
            fields: Vec::new(),
        }
    }
}

/// A measured areal topography: heights on a regular grid with non-square pixels allowed and
/// non-measured points as NaN (module doc for the frame and the units).
#[derive(Debug, Clone, PartialEq)]
pub struct Topography {
    /// Heights, metres, positive toward the instrument; NaN where nothing was measured. Row 0
    /// is the image top, column 0 its left.
    pub heights_m: Grid<f64>,
    /// Distance between neighbouring columns (along x), metres.
    pub dx_m: f64,
    /// Distance between neighbouring rows (along y), metres.
    pub dy_m: f64,
    /// What the file says besides the heights.
    pub metadata: Metadata,
    /// What the reader noticed but did not refuse (a checksum of main.xml that does not match,
    /// objects of a file left unread), for the user.
    pub warnings: Vec<String>,
}

impl Topography {
    /// `(columns, rows)`.
    pub fn size(&self) -> (usize, usize) {
        (self.heights_m.width(), self.heights_m.height())
    }

    /// How many points hold no measurement (NaN).
    pub fn non_measured(&self) -> usize {
        self.heights_m
            .as_slice()
            .iter()
            .filter(|z| z.is_nan())
            .count()
    }

    /// The share of non-measured points, 0..=1.
    pub fn non_measured_share(&self) -> f64 {
        self.non_measured() as f64 / self.heights_m.as_slice().len().max(1) as f64
    }

    /// Root-mean-square height about the mean over the measured points, metres (NaN when none
    /// is measured).
    pub fn rms_m(&self) -> f64 {
        let measured = || self.heights_m.as_slice().iter().filter(|z| !z.is_nan());
        let n = measured().count() as f64;
        let mean = measured().sum::<f64>() / n;
        (measured().map(|z| (z - mean).powi(2)).sum::<f64>() / n).sqrt()
    }

    /// Heights in mm as f32, NaN where nothing was measured.
    pub fn heights_mm(&self) -> Grid<f32> {
        self.heights_m.map(|&z| (z * 1e3) as f32)
    }

    /// Checks what every reader and writer relies on: at least 1 × 1 points, spacings positive
    /// and finite, heights finite or NaN. `path` names the file in the error.
    pub fn check(&self, path: &Path) -> Result<()> {
        let fail = |message: String| Error::Format {
            path: path.to_owned(),
            message,
        };
        let (w, h) = self.size();
        if w == 0 || h == 0 {
            return Err(fail(format!(
                "the grid is {w} × {h} points; expected at least 1 × 1"
            )));
        }
        for (name, value) in [("dx", self.dx_m), ("dy", self.dy_m)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(fail(format!(
                    "{name} is {value} m; the spacing must be a positive length"
                )));
            }
        }
        if let Some(z) = self.heights_m.as_slice().iter().find(|z| z.is_infinite()) {
            return Err(fail(format!(
                "a height is {z}; heights are finite or NaN (not measured)"
            )));
        }
        Ok(())
    }
}

/// Reads the topography in `path`, whichever of [`InstrumentFormat::ALL`] it is (from its first
/// bytes, [`InstrumentFormat::sniff`]), within `limits`.
pub fn read_topography(path: &Path, limits: &ReadLimits) -> Result<Topography> {
    let format = InstrumentFormat::sniff(path).ok_or_else(|| {
        if !path.exists() {
            return Error::io(path, std::io::Error::from(std::io::ErrorKind::NotFound));
        }
        Error::Format {
            path: path.to_owned(),
            message: "is not a topography file this program reads (X3P, SDF, SUR, PLU, OPD)".into(),
        }
    })?;
    read_as(path, format, limits)
}

/// Reads `path` as `format`, within `limits`.
pub fn read_as(path: &Path, format: InstrumentFormat, limits: &ReadLimits) -> Result<Topography> {
    let topography = match format {
        InstrumentFormat::X3p => x3p::read(path, limits),
        InstrumentFormat::Sdf => sdf::read(path, limits),
        InstrumentFormat::Sur => sur::read(path, limits),
        InstrumentFormat::Plu => plu::read(path, limits),
        InstrumentFormat::Opd => opd::read(path, limits),
    }?;
    topography.check(path)?;
    Ok(topography)
}

/// Refuses a read that would take more than `limits` allow: `needed` bytes of the decoded file.
pub(crate) fn check_budget(path: &Path, needed: u128, limits: &ReadLimits) -> Result<()> {
    if needed > limits.max_decoded_bytes as u128 {
        return Err(Error::Budget {
            path: path.to_owned(),
            what: "data",
            needed_bytes: u64::try_from(needed).unwrap_or(u64::MAX),
            budget_bytes: limits.max_decoded_bytes,
        });
    }
    Ok(())
}

/// Reads the whole file at `path` after checking that its length fits `limits`.
pub(crate) fn read_file(path: &Path, limits: &ReadLimits) -> Result<Vec<u8>> {
    let len = std::fs::metadata(path)
        .map_err(|e| Error::io(path, e))?
        .len();
    check_budget(path, len as u128, limits)?;
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// The format error of `path`.
pub(crate) fn format_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Format {
        path: path.to_owned(),
        message: message.into(),
    }
}

/// The budget check of a grid of `width × height` f64 heights decoded from a file already in
/// memory, with the grid's dimensions checked to be at least 1 and their product to fit.
pub(crate) fn check_grid(
    path: &Path,
    width: u64,
    height: u64,
    fields: (&str, &str),
    file_bytes: usize,
    limits: &ReadLimits,
) -> Result<(usize, usize)> {
    for (value, field) in [(width, fields.0), (height, fields.1)] {
        if value == 0 {
            return Err(format_error(
                path,
                format!("`{field}` is 0; a topography has at least one point along each axis"),
            ));
        }
    }
    let points = width as u128 * height as u128;
    check_budget(path, points * 8 + file_bytes as u128, limits)?;
    let (width, height) = (
        usize::try_from(width)
            .map_err(|_| format_error(path, format!("`{}` is too large", fields.0)))?,
        usize::try_from(height)
            .map_err(|_| format_error(path, format!("`{}` is too large", fields.1)))?,
    );
    Ok((width, height))
}

/// A length unit's size in metres: `m`, `mm`, `µm` (also `um` and the MS-DOS and Latin-1
/// spellings of µ), `nm`, `pm`, `Å`, and `km`, `cm`, `dm`; `None` for anything else.
pub(crate) fn metres_per_unit(unit: &str) -> Option<f64> {
    let unit = unit.trim().trim_matches('\0').trim();
    let factor = match unit {
        "m" => 1.0,
        "km" => 1e3,
        "dm" => 1e-1,
        "cm" => 1e-2,
        "mm" => 1e-3,
        "µm" | "μm" | "um" | "\u{e6}m" | "micron" | "Micrometer" => 1e-6,
        "nm" => 1e-9,
        "pm" => 1e-12,
        "Å" | "A" => 1e-10,
        _ => return None,
    };
    Some(factor)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_are_metres_and_unknown_units_are_none() {
        assert_eq!(metres_per_unit("µm"), Some(1e-6));
        assert_eq!(metres_per_unit(" nm\0\0"), Some(1e-9));
        assert_eq!(metres_per_unit("\u{e6}m"), Some(1e-6));
        assert_eq!(metres_per_unit("furlong"), None);
    }

    #[test]
    fn an_instrument_is_described_from_the_parts_given() {
        let mut instrument = Instrument::default();
        assert_eq!(instrument.describe(), None);
        instrument.manufacturer = Some("Sensofar".into());
        instrument.model = Some("Sneox1".into());
        assert_eq!(instrument.describe().unwrap(), "Sensofar Sneox1");
        instrument.serial = Some("35".into());
        assert_eq!(
            instrument.describe().unwrap(),
            "Sensofar Sneox1 (serial 35)"
        );
    }

    #[test]
    fn statistics_skip_the_non_measured_points() {
        let topography = Topography {
            heights_m: Grid::from_vec(2, 2, vec![1.0, f64::NAN, 3.0, f64::NAN]).unwrap(),
            dx_m: 1e-6,
            dy_m: 2e-6,
            metadata: Metadata::new(InstrumentFormat::X3p),
            warnings: Vec::new(),
        };
        assert_eq!(topography.non_measured(), 2);
        assert_eq!(topography.non_measured_share(), 0.5);
        assert_eq!(topography.rms_m(), 1.0);
        assert!(topography.check(Path::new("t")).is_ok());
    }
}
