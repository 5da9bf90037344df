//! A capture: the folder contract's manifest ([`manifest`]) with its decoded images
//! ([`frame`]), turned into the linear, dark-subtracted, flat-fielded intensities the solvers
//! read ([`Capture::linear_rows`]).
//!
//! A capture is a folder with one image per light and `capture.json`; a device profile
//! (`profile.json`) has the same fields and describes folders that hold only images
//! ([`Capture::open_with_profile`]). Images are all of one size. Intensities are scaled to
//! [0, 1] by the sample type's maximum and linearised ([`linearize`]); the dark frame is
//! subtracted without clamping, so sensor noise stays zero-mean for the least-squares solve;
//! then each image is divided by its LED's flat-field gain ([`flat_field`]).

pub mod flat_field;
pub mod frame;
pub mod linearize;
pub mod manifest;
mod strict_json;

use std::fs;
use std::ops::Range;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::color::Encoding;
use crate::error::{Error, Result};
use crate::lights::SamplePlane;
use flat_field::{Correction, FlatField};
pub use frame::{Frame, Samples};
use linearize::Linearizer;
pub use manifest::{
    Manifest, ManifestFields, CAPTURE_FORMAT, MANIFEST_FILE, PROFILE_FILE, PROFILE_FORMAT,
};

/// A loaded capture: validated manifest, decoded images, and the linearisation to apply.
#[derive(Debug, Clone)]
pub struct Capture {
    manifest: Manifest,
    frames: Vec<Frame>,
    dark: Option<Frame>,
    source: Option<PathBuf>,
    warnings: Vec<String>,
    width: usize,
    height: usize,
    linearizer: Linearizer,
    flat_field: Option<Correction>,
}

impl Capture {
    /// Opens a capture folder: reads `capture.json` and decodes its images (in parallel).
    pub fn open(dir: &Path) -> Result<Capture> {
        Capture::open_limited(dir, None, &ReadLimits::default())
    }

    /// Opens a folder of images described by the device profile at `profile` instead of a
    /// `capture.json` (one in the folder is ignored, with a warning).
    pub fn open_with_profile(dir: &Path, profile: &Path) -> Result<Capture> {
        Capture::open_limited(dir, Some(profile), &ReadLimits::default())
    }

    /// [`Capture::open`] or, with `profile`, [`Capture::open_with_profile`], within `limits`.
    /// An interrupted commit into the folder (a scan killed mid-way) is completed first.
    pub fn open_limited(
        dir: &Path,
        profile: Option<&Path>,
        limits: &ReadLimits,
    ) -> Result<Capture> {
        check_folder(dir)?;
        crate::staging::recover(dir)?;
        let Some(profile) = profile else {
            let (manifest, warnings) = Manifest::read(dir)?;
            return Capture::open_with(dir, manifest, warnings, limits);
        };
        let (manifest, mut warnings) = Manifest::read_profile(profile)?;
        if dir.join(MANIFEST_FILE).exists() {
            warnings.push(format!(
                "{}: ignored, the profile {} describes the images",
                dir.join(MANIFEST_FILE).display(),
                profile.display()
            ));
        }
        Capture::open_with(dir, manifest, warnings, limits)
    }

    /// What the capture folder `dir` (with `profile`, a folder of images it describes) holds,
    /// from the manifest and the images' headers alone: nothing is decoded. An interrupted
    /// commit into the folder is completed first, as [`Capture::open_limited`] does.
    pub fn size_of(dir: &Path, profile: Option<&Path>) -> Result<CaptureSize> {
        check_folder(dir)?;
        crate::staging::recover(dir)?;
        let manifest = match profile {
            Some(profile) => Manifest::read_profile(profile)?.0,
            None => Manifest::read(dir)?.0,
        };
        let folder = fs::canonicalize(dir).map_err(|e| Error::io(dir, e))?;
        let paths = image_paths(&folder, dir, &manifest)?;
        // One after the other: no worker thread is started before the work is admitted.
        let headers = paths
            .iter()
            .map(|path| Frame::header(path))
            .collect::<Result<Vec<_>>>()?;
        let &(width, height, _) = headers.first().ok_or_else(no_images)?;
        Ok(CaptureSize {
            width,
            height,
            lights: manifest.images.len(),
            dark: manifest.dark.is_some(),
            pixel_size_mm: manifest.pixel_size_mm,
            decoded_bytes: headers.iter().map(|h| h.2).sum(),
            largest_image_bytes: headers.iter().map(|h| h.2).max().unwrap_or(0),
        })
    }

    /// Decodes the images `manifest` names in `dir` (in parallel), within `limits`: each must
    /// be a regular file that stays inside `dir` once links are resolved, and their decoded
    /// size, read from the headers before anything is decoded, must fit the budget — the decode
    /// budget of `limits` and the memory budget ([`crate::budget`], with
    /// [`CaptureSize::decode_memory`]).
    pub fn open_with(
        dir: &Path,
        manifest: Manifest,
        warnings: Vec<String>,
        limits: &ReadLimits,
    ) -> Result<Capture> {
        let folder = fs::canonicalize(dir).map_err(|e| Error::io(dir, e))?;
        let paths = image_paths(&folder, dir, &manifest)?;
        let headers = paths
            .par_iter()
            .map(|path| Frame::header(path))
            .collect::<Result<Vec<_>>>()?;
        let needed: u64 = headers.iter().map(|h| h.2).sum();
        if needed > limits.max_decoded_bytes {
            return Err(Error::Budget {
                path: dir.to_owned(),
                what: "images",
                needed_bytes: needed,
                budget_bytes: limits.max_decoded_bytes,
            });
        }
        let &(width, height, _) = headers.first().ok_or_else(no_images)?;
        let size = CaptureSize {
            width,
            height,
            lights: manifest.images.len(),
            dark: manifest.dark.is_some(),
            pixel_size_mm: manifest.pixel_size_mm,
            decoded_bytes: needed,
            largest_image_bytes: headers.iter().map(|h| h.2).max().unwrap_or(0),
        };
        crate::budget::admit(&size.decode_memory())?;
        let mut frames = paths
            .par_iter()
            .map(|path| Frame::read(path))
            .collect::<Result<Vec<_>>>()?;
        let dark = manifest
            .dark
            .is_some()
            .then(|| frames.pop().expect("dark frame"));
        // `new` names images as the manifest does; a folder's errors give their full path.
        let mut capture = Capture::new(manifest, frames, dark).map_err(|e| match e {
            Error::Image { path, message } if path.is_relative() => Error::Image {
                path: dir.join(path),
                message,
            },
            other => other,
        })?;
        capture.source = Some(dir.to_owned());
        capture.warnings.extend(warnings);
        Ok(capture)
    }

    /// Builds a capture from decoded frames (for callers holding images in memory). Checks that
    /// there is one frame per light (and a dark frame exactly when the manifest names one), all
    /// of one size of at least 2 × 2 pixels, light frames all grey or all RGB, float samples
    /// finite, and that the lights are well conditioned.
    pub fn new(manifest: Manifest, frames: Vec<Frame>, dark: Option<Frame>) -> Result<Capture> {
        let names = &manifest.images;
        if frames.len() != names.len() {
            return Err(Error::parameter(
                "frames",
                format!("{} images for {} lights", frames.len(), names.len()),
            ));
        }
        if manifest.dark.is_some() != dark.is_some() {
            return Err(Error::parameter(
                "dark",
                "a dark frame must be given exactly when the manifest names one",
            ));
        }
        let first = frames.first().ok_or_else(|| {
            Error::DegenerateLights("no lights given; photometric stereo needs at least 3".into())
        })?;
        let (width, height, channels) = (first.width, first.height, first.channels);
        if width < 2 || height < 2 {
            return Err(Error::Image {
                path: names[0].clone().into(),
                message: format!(
                    "is {width}×{height} pixels: at least 2×2 are needed for a height field"
                ),
            });
        }
        let named = names
            .iter()
            .zip(&frames)
            .chain(manifest.dark.iter().zip(dark.iter()));
        for (name, frame) in named {
            let image_error = |message: String| Error::Image {
                path: name.into(),
                message,
            };
            if frame.width != width || frame.height != height {
                return Err(image_error(format!(
                    "is {}×{} pixels, but {} is {width}×{height}: all images of a capture must have one size",
                    frame.width, frame.height, names[0]
                )));
            }
            let samples = frame.samples_len();
            if !(frame.channels == 1 || frame.channels == 3)
                || samples != width * height * frame.channels
            {
                return Err(image_error(format!(
                    "holds {samples} samples, not {width}×{height}×{} (1 or 3 channels)",
                    frame.channels
                )));
            }
            if let Samples::F32(values) = &frame.samples {
                if let Some(index) = values
                    .iter()
                    .position(|v| v.is_nan() || v.abs() > MAX_FLOAT_SAMPLE)
                {
                    let pixel = index / frame.channels;
                    return Err(image_error(format!(
                        "pixel (column {}, row {}) is {}, not a linear intensity (float samples are 0..1, at most {MAX_FLOAT_SAMPLE} in magnitude)",
                        pixel % width,
                        pixel / width,
                        values[index]
                    )));
                }
            }
        }
        if let Some((name, frame)) = names
            .iter()
            .zip(&frames)
            .find(|(_, f)| f.channels != channels)
        {
            return Err(Error::Image {
                path: name.into(),
                message: format!(
                    "has {} channel(s) but {} has {channels}: light images must be all grey or all RGB",
                    frame.channels, names[0]
                ),
            });
        }
        let flat_field = match &manifest.flat_field {
            Some(field) if (field.width, field.height) != (width, height) => {
                return Err(Error::parameter(
                    "flat_field",
                    format!(
                        "fitted to {}×{} images, but these are {width}×{height}",
                        field.width, field.height
                    ),
                ))
            }
            Some(field) if field.coefficients.len() != frames.len() => {
                return Err(Error::parameter(
                    "flat_field",
                    format!(
                        "has gains for {} lights, but there are {}",
                        field.coefficients.len(),
                        frames.len()
                    ),
                ))
            }
            Some(field) => {
                check_gains(field)?;
                Some(Correction::new(field.clone()))
            }
            None => None,
        };
        let capture = Capture {
            linearizer: Linearizer::new(manifest.encoding, &frames, dark.as_ref()),
            flat_field,
            manifest,
            frames,
            dark,
            source: None,
            warnings: Vec::new(),
            width,
            height,
        };
        capture.check_lights()?;
        Ok(capture)
    }

    /// The validated manifest.
    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// One frame per light, in light order.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// The frame with all LEDs off, if any.
    pub fn dark(&self) -> Option<&Frame> {
        self.dark.as_ref()
    }

    /// Whether a linear intensity of this capture can be negative: after dark subtraction,
    /// through a flat field's fitted gains, or from float samples. Integer samples alone decode
    /// through tables of non-negative values.
    pub(crate) fn can_be_negative(&self) -> bool {
        self.dark.is_some()
            || self.flat_field.is_some()
            || self
                .frames
                .iter()
                .any(|frame| matches!(frame.samples, Samples::F32(_)))
    }

    /// Records the folder the capture was written to.
    pub(crate) fn set_source(&mut self, dir: &Path) {
        self.source = Some(dir.to_owned());
    }

    /// Folder the capture was read from, if any.
    pub fn source(&self) -> Option<&Path> {
        self.source.as_deref()
    }

    /// The files this capture was read from (images and dark frame); empty for one built in
    /// memory.
    pub fn input_files(&self) -> Vec<PathBuf> {
        let Some(source) = &self.source else {
            return Vec::new();
        };
        self.manifest
            .images
            .iter()
            .chain(&self.manifest.dark)
            .map(|name| source.join(name))
            .collect()
    }

    /// Non-fatal findings (ignored manifest fields).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Image width, pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Image height, pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The sample plane seen by the camera.
    pub fn plane(&self) -> SamplePlane {
        SamplePlane {
            width: self.width,
            height: self.height,
            pixel_size_mm: self.manifest.pixel_size_mm,
        }
    }

    /// Re-interprets the samples with another encoding (e.g. a caller's override).
    pub fn set_encoding(&mut self, encoding: Encoding) {
        self.manifest.set_encoding(encoding);
        self.linearizer = Linearizer::new(encoding, &self.frames, self.dark.as_ref());
    }

    /// Refuses light sets that cannot determine a normal. Near-field lights are checked at the
    /// image centre and the four corners, where their geometry is most different.
    fn check_lights(&self) -> Result<()> {
        let model = &self.manifest.lights;
        let plane = self.plane();
        let probes = [
            (self.width / 2, self.height / 2),
            (0, 0),
            (self.width - 1, 0),
            (0, self.height - 1),
            (self.width - 1, self.height - 1),
        ];
        let probes = if model.is_near_field() {
            &probes[..]
        } else {
            &probes[..1]
        };
        for &(col, row) in probes {
            let (x, y) = plane.position_mm(col, row);
            model
                .check_conditioning(x, y)
                .map_err(Error::DegenerateLights)?;
        }
        Ok(())
    }

    /// [`Capture::linear_rows`] of a whole row as RGB triples: light `k` at `[k·width + col]`.
    pub fn linear_row_rgb(&self, row: usize) -> Vec<[f32; 3]> {
        let cells = self.frames.len() * self.width;
        let mut channels = [(); 3].map(|_| vec![0f32; cells]);
        let [r, g, b] = &mut channels;
        self.linear_rows(row, 0..self.width, [r, g, b]);
        (0..cells)
            .map(|i| [channels[0][i], channels[1][i], channels[2][i]])
            .collect()
    }

    /// Linear, dark-subtracted and flat-fielded intensities of columns `columns` of image row
    /// `row` for every light, one slice per colour channel (grey images repeat their value in all
    /// three): light `k` fills `out[c][k·n .. (k+1)·n]` with `n = columns.len()`.
    pub fn linear_rows(&self, row: usize, columns: Range<usize>, out: [&mut [f32]; 3]) {
        // Dark and flat-field corrections work on pieces of this many columns (stack buffers).
        const PIECE: usize = 64;
        let n = columns.len();
        let [red, green, blue] = out;
        let lights = red
            .chunks_exact_mut(n)
            .zip(green.chunks_exact_mut(n))
            .zip(blue.chunks_exact_mut(n));
        for (frame, ((r, g), b)) in self.frames.iter().zip(lights) {
            self.linearizer.row(frame, row, columns.clone(), [r, g, b]);
        }
        if let Some(dark) = &self.dark {
            let mut dark_piece = [[0f32; PIECE]; 3];
            for start in (0..n).step_by(PIECE) {
                let len = PIECE.min(n - start);
                let first = columns.start + start;
                let [dr, dg, db] = &mut dark_piece;
                self.linearizer.row(
                    dark,
                    row,
                    first..first + len,
                    [&mut dr[..len], &mut dg[..len], &mut db[..len]],
                );
                for (channel, dark_channel) in [&mut *red, &mut *green, &mut *blue]
                    .into_iter()
                    .zip(&dark_piece)
                {
                    for light in channel.chunks_exact_mut(n) {
                        for (v, d) in light[start..start + len].iter_mut().zip(dark_channel) {
                            *v -= d;
                        }
                    }
                }
            }
        }
        if let Some(correction) = &self.flat_field {
            let mut inverse = [0f32; PIECE];
            for start in (0..n).step_by(PIECE) {
                let len = PIECE.min(n - start);
                let first = columns.start + start;
                for k in 0..self.frames.len() {
                    correction.inverse_gains(k, row, first..first + len, &mut inverse[..len]);
                    let span = k * n + start..k * n + start + len;
                    for channel in [&mut *red, &mut *green, &mut *blue] {
                        for (v, g) in channel[span.clone()].iter_mut().zip(&inverse) {
                            *v *= g;
                        }
                    }
                }
            }
        }
    }
}

/// Largest accepted magnitude of a float sample (full scale is 1): a float image holding far more
/// is not a linear image of this scene, and its squares would overflow the solver's f32.
pub const MAX_FLOAT_SAMPLE: f32 = 1000.0;

/// What reading a capture may take.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadLimits {
    /// Most bytes the images may decode to together (default [`DEFAULT_DECODE_BUDGET_BYTES`]).
    pub max_decoded_bytes: u64,
}

/// The default decode budget: 1 GiB, about 8 RGB 16-bit images of 20 MP — far above the
/// scanner's captures, far below what takes a machine down.
pub const DEFAULT_DECODE_BUDGET_BYTES: u64 = 1 << 30;

impl Default for ReadLimits {
    fn default() -> ReadLimits {
        ReadLimits {
            max_decoded_bytes: DEFAULT_DECODE_BUDGET_BYTES,
        }
    }
}

fn no_images() -> Error {
    Error::DegenerateLights("no lights given; photometric stereo needs at least 3".into())
}

/// The image files `manifest` names in `dir` (canonically `folder`), lights then the dark
/// frame, each checked by [`contained_file`].
fn image_paths(folder: &Path, dir: &Path, manifest: &Manifest) -> Result<Vec<PathBuf>> {
    let mut named: Vec<(String, &String)> = manifest
        .images
        .iter()
        .enumerate()
        .map(|(k, name)| (manifest.image_field(k), name))
        .collect();
    named.extend(manifest.dark.iter().map(|name| ("dark".to_string(), name)));
    named
        .iter()
        .map(|(field, name)| contained_file(folder, dir, name, field))
        .collect()
}

/// What a capture holds, from its manifest and image headers ([`Capture::size_of`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaptureSize {
    /// Columns of the first image.
    pub width: usize,
    /// Rows of the first image.
    pub height: usize,
    /// Light images.
    pub lights: usize,
    /// Whether a dark frame is named.
    pub dark: bool,
    /// Object-space pixel size, mm.
    pub pixel_size_mm: f64,
    /// Bytes the images (lights and dark frame) decode to together.
    pub decoded_bytes: u64,
    /// Bytes the largest image decodes to.
    pub largest_image_bytes: u64,
}

impl CaptureSize {
    /// Pixels of one image.
    pub fn pixels(&self) -> usize {
        self.width.saturating_mul(self.height)
    }

    /// The peak of decoding the capture ([`crate::budget`]): the decoded images, and for every
    /// image decoded at once (one per thread) a decoder's copy of one image, the most any of the
    /// decoders here holds beside its output (alpha dropped from RGBA, YCbCr planes).
    pub fn decode_memory(&self) -> crate::budget::Estimate {
        let in_flight = (crate::budget::threads() as u64)
            .min(self.lights as u64 + u64::from(self.dark))
            .saturating_mul(self.largest_image_bytes);
        crate::budget::Estimate::new(
            format!(
                "decoding {} images of {}×{} px",
                self.lights + usize::from(self.dark),
                self.width,
                self.height
            ),
            self.decoded_bytes.saturating_add(in_flight),
        )
    }
}

/// `dir/name` of a file a manifest names in `field`, refused unless it is a regular file inside
/// the folder whose canonical path is `folder`, once links are resolved.
fn contained_file(folder: &Path, dir: &Path, name: &str, field: &str) -> Result<PathBuf> {
    let path = dir.join(name);
    // A missing or unreadable image is the image's fault, whatever the path it came by.
    let resolved = fs::canonicalize(&path).map_err(|e| Error::Image {
        path: path.clone(),
        message: format!("(field `{field}`) cannot be read: {e}"),
    })?;
    if !resolved.starts_with(folder) {
        return Err(Error::Image {
            path,
            message: format!(
                "(field `{field}`) resolves to {}, outside the capture folder: a capture reads only its own files",
                resolved.display()
            ),
        });
    }
    let metadata = fs::metadata(&resolved).map_err(|e| Error::io(&path, e))?;
    if !metadata.is_file() {
        return Err(Error::Image {
            path,
            message: format!("(field `{field}`) is not a regular file"),
        });
    }
    Ok(path)
}

/// Smallest accepted flat-field gain: the images are divided by it, so a gain near zero or
/// below it would turn noise into huge or negative intensities.
const MIN_FLAT_FIELD_GAIN: f64 = 0.05;

/// Refuses a flat field whose gain is not a positive finite number somewhere in the field
/// (checked on a 16-pixel grid and the last row and column; the gains are smooth).
fn check_gains(field: &FlatField) -> Result<()> {
    let grid = |n: usize| (0..n).step_by(16).chain(std::iter::once(n - 1));
    for k in 0..field.coefficients.len() {
        for row in grid(field.height) {
            for col in grid(field.width) {
                let gain = field.gain(k, col, row);
                if !(gain.is_finite() && gain >= MIN_FLAT_FIELD_GAIN) {
                    return Err(Error::parameter(
                        "flat_field",
                        format!(
                            "the gain of light {k} at pixel ({col}, {row}) is {gain}: the images are divided by it, so it must be at least {MIN_FLAT_FIELD_GAIN}"
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

fn check_folder(dir: &Path) -> Result<()> {
    if dir.is_dir() {
        Ok(())
    } else {
        Err(Error::io(
            dir,
            std::io::Error::new(std::io::ErrorKind::NotFound, "capture folder not found"),
        ))
    }
}
