//! The capture folder contract (`capture.json`, format `microtexture-capture/1`) and the loading
//! of its images into linear intensities.
//!
//! A capture is a folder with one image per light and a manifest:
//! `format`, `pixel_size_mm` (> 0), `encoding` (`"srgb"` or `"linear"`), exactly one of `lights`
//! (distant: `[{"image", "direction": [x, y, z]}]`, unit within 1e-3, renormalised, z > 0),
//! `ring` (`{"count", "radius_mm", "height_mm", "first_azimuth_deg", "images"}`, see
//! [`crate::lights::Ring`]) or `point_lights` (calibrated LEDs:
//! `[{"image", "position_mm": [x, y, z], "intensity"}]`, z > 0, intensity > 0, default 1), an
//! optional `dark` image subtracted from every image, and an optional `flat_field`
//! ([`crate::flatfield`]) dividing each image by its LED's gain after that. A device profile
//! (`profile.json`, [`PROFILE_FORMAT`]) has the same fields and describes folders that hold
//! only images ([`Capture::open_with_profile`]). Images are
//! PNG, TIFF or JPEG, 8- or 16-bit (or 32-bit float RGB TIFF), grey or RGB (alpha is ignored),
//! all of one size. Unknown fields produce warnings; wrong or missing ones produce an error naming the
//! field and what was expected.
//!
//! sRGB samples are linearised with the IEC 61966-2-1 transfer function. Intensities are scaled
//! to [0, 1] by the sample type's maximum; the dark frame is subtracted without clamping, so sensor
//! noise stays zero-mean for the least-squares solve.

use std::ops::Range;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde_json::{json, Map, Value};

use crate::error::{Error, Result};
use crate::flatfield::{Correction, FlatField};
use crate::lights::{LightModel, Ring, SamplePlane};

/// The `format` value of every manifest this version reads and writes.
pub const CAPTURE_FORMAT: &str = "microtexture-capture/1";
/// The manifest's file name inside a capture folder.
pub const MANIFEST_FILE: &str = "capture.json";
/// The `format` of a device profile: a manifest's fields for captures that carry only images.
pub const PROFILE_FORMAT: &str = "microtexture-profile/1";
/// The usual file name of a device profile.
pub const PROFILE_FILE: &str = "profile.json";

/// How the stored samples relate to scene radiance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// Camera output with the sRGB transfer curve; linearised before solving.
    Srgb,
    /// Samples proportional to radiance.
    Linear,
}

impl Encoding {
    pub fn as_str(self) -> &'static str {
        match self {
            Encoding::Srgb => "srgb",
            Encoding::Linear => "linear",
        }
    }
}

/// The light model as the manifest states it, with the image of each light.
#[derive(Debug, Clone, PartialEq)]
pub enum ManifestLights {
    /// `lights`: one unit direction per image.
    Distant {
        images: Vec<String>,
        directions: Vec<[f64; 3]>,
    },
    /// `ring`: the parametric near-field LED ring; image k is lit by LED k.
    Ring { ring: Ring, images: Vec<String> },
    /// `point_lights`: calibrated LED positions (mm) with relative intensities (1 = nominal).
    Points {
        images: Vec<String>,
        positions_mm: Vec<[f64; 3]>,
        intensities: Vec<f64>,
    },
}

/// A parsed and validated `capture.json`.
#[derive(Debug, Clone, PartialEq)]
pub struct Manifest {
    pub pixel_size_mm: f64,
    pub encoding: Encoding,
    pub lights: ManifestLights,
    /// Image with all LEDs off, relative to the capture folder.
    pub dark: Option<String>,
    /// Per-LED gains (brightness, emission lobe, vignetting) divided out of the images after
    /// dark subtraction; see [`crate::flatfield`].
    pub flat_field: Option<FlatField>,
}

impl Manifest {
    /// Parses and validates manifest text; `path` names the file in messages. Returns the
    /// manifest and warnings about ignored fields.
    pub fn parse(text: &str, path: &Path) -> Result<(Manifest, Vec<String>)> {
        Manifest::parse_tagged(text, path, CAPTURE_FORMAT)
    }

    /// Parses a device profile (`profile.json`, format [`PROFILE_FORMAT`]): the fields of a
    /// manifest, naming the images the device writes.
    pub fn parse_profile(text: &str, path: &Path) -> Result<(Manifest, Vec<String>)> {
        Manifest::parse_tagged(text, path, PROFILE_FORMAT)
    }

    /// Reads a device profile file.
    pub fn read_profile(path: &Path) -> Result<(Manifest, Vec<String>)> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Manifest::parse_profile(&text, path)
    }

    fn parse_tagged(
        text: &str,
        path: &Path,
        format: &'static str,
    ) -> Result<(Manifest, Vec<String>)> {
        let root: Value = serde_json::from_str(text).map_err(|e| Error::Manifest {
            path: path.to_owned(),
            message: format!("not valid JSON: {e}"),
        })?;
        let mut reader = FieldReader {
            path,
            format,
            warnings: Vec::new(),
        };
        let manifest = reader.manifest(&root)?;
        Ok((manifest, reader.warnings))
    }

    /// Reads `dir/capture.json`.
    pub fn read(dir: &Path) -> Result<(Manifest, Vec<String>)> {
        let path = dir.join(MANIFEST_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        Manifest::parse(&text, &path)
    }

    /// The manifest as pretty-printed JSON in the contract's field order.
    pub fn to_json(&self) -> String {
        self.to_json_tagged(CAPTURE_FORMAT)
    }

    /// The manifest as a device profile ([`PROFILE_FORMAT`]).
    pub fn to_profile_json(&self) -> String {
        self.to_json_tagged(PROFILE_FORMAT)
    }

    fn to_json_tagged(&self, format: &str) -> String {
        let mut root = Map::new();
        root.insert("format".into(), json!(format));
        root.insert("pixel_size_mm".into(), json!(self.pixel_size_mm));
        root.insert("encoding".into(), json!(self.encoding.as_str()));
        match &self.lights {
            ManifestLights::Distant { images, directions } => {
                let lights: Vec<Value> = images
                    .iter()
                    .zip(directions)
                    .map(|(image, direction)| json!({"image": image, "direction": direction}))
                    .collect();
                root.insert("lights".into(), Value::Array(lights));
            }
            ManifestLights::Points {
                images,
                positions_mm,
                intensities,
            } => {
                let lights: Vec<Value> = images
                    .iter()
                    .zip(positions_mm)
                    .zip(intensities)
                    .map(|((image, position), intensity)| {
                        json!({"image": image, "position_mm": position, "intensity": intensity})
                    })
                    .collect();
                root.insert("point_lights".into(), Value::Array(lights));
            }
            ManifestLights::Ring { ring, images } => {
                root.insert(
                    "ring".into(),
                    json!({
                        "count": ring.count,
                        "radius_mm": ring.radius_mm,
                        "height_mm": ring.height_mm,
                        "first_azimuth_deg": ring.first_azimuth_deg,
                        "images": images,
                    }),
                );
            }
        }
        if let Some(dark) = &self.dark {
            root.insert("dark".into(), json!(dark));
        }
        if let Some(field) = &self.flat_field {
            root.insert("flat_field".into(), field.to_json());
        }
        let mut text = serde_json::to_string_pretty(&Value::Object(root)).expect("JSON value");
        text.push('\n');
        text
    }

    /// Image file names, one per light, in light order.
    pub fn images(&self) -> &[String] {
        self.lights.images()
    }

    /// The physical light model.
    pub fn light_model(&self) -> LightModel {
        match &self.lights {
            ManifestLights::Distant { directions, .. } => LightModel::Distant {
                directions: directions.iter().map(|d| (*d).into()).collect(),
            },
            ManifestLights::Ring { ring, .. } => LightModel::ring(ring),
            ManifestLights::Points {
                positions_mm,
                intensities,
                ..
            } => LightModel::Point {
                positions_mm: positions_mm.iter().map(|p| (*p).into()).collect(),
                intensities: intensities.clone(),
            },
        }
    }
}

/// Validates JSON fields, naming each by its dotted path.
struct FieldReader<'a> {
    path: &'a Path,
    /// The expected `format` tag.
    format: &'static str,
    warnings: Vec<String>,
}

impl FieldReader<'_> {
    fn error(&self, field: &str, expected: &str, found: Option<&Value>) -> Error {
        let message = match found {
            None => format!("missing field `{field}`: expected {expected}"),
            Some(v) => format!("field `{field}`: expected {expected}, found {v}"),
        };
        Error::Manifest {
            path: self.path.to_owned(),
            message,
        }
    }

    fn object<'v>(
        &mut self,
        value: &'v Value,
        field: &str,
        known: &[&str],
    ) -> Result<&'v Map<String, Value>> {
        let object = value
            .as_object()
            .ok_or_else(|| self.error(field, "an object", Some(value)))?;
        for key in object.keys().filter(|k| !known.contains(&k.as_str())) {
            let at = if field.is_empty() {
                key.clone()
            } else {
                format!("{field}.{key}")
            };
            self.warnings.push(format!(
                "{}: unknown field `{at}` ignored",
                self.path.display()
            ));
        }
        Ok(object)
    }

    fn number(
        &self,
        object: &Map<String, Value>,
        key: &str,
        field: &str,
        expected: &str,
    ) -> Result<f64> {
        let value = object.get(key);
        value
            .and_then(Value::as_f64)
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.error(field, expected, value))
    }

    fn positive(
        &self,
        object: &Map<String, Value>,
        key: &str,
        field: &str,
        unit: &str,
    ) -> Result<f64> {
        let expected = format!("a positive number in {unit}");
        let v = self.number(object, key, field, &expected)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.error(field, &expected, object.get(key)))
        }
    }

    fn string(&self, value: Option<&Value>, field: &str, expected: &str) -> Result<String> {
        value
            .and_then(Value::as_str)
            .filter(|s| !s.is_empty())
            .map(str::to_owned)
            .ok_or_else(|| self.error(field, expected, value))
    }

    fn manifest(&mut self, root: &Value) -> Result<Manifest> {
        let object = self.object(
            root,
            "",
            &[
                "format",
                "pixel_size_mm",
                "encoding",
                "lights",
                "ring",
                "point_lights",
                "dark",
                "flat_field",
            ],
        )?;
        let expected_format = format!("\"{}\"", self.format);
        let format = self.string(object.get("format"), "format", &expected_format)?;
        if format != self.format {
            return Err(self.error("format", &expected_format, object.get("format")));
        }
        let pixel_size_mm = self.positive(object, "pixel_size_mm", "pixel_size_mm", "mm")?;
        let encoding = match object.get("encoding").and_then(Value::as_str) {
            Some("srgb") => Encoding::Srgb,
            Some("linear") => Encoding::Linear,
            _ => {
                return Err(self.error(
                    "encoding",
                    "\"srgb\" or \"linear\"",
                    object.get("encoding"),
                ))
            }
        };
        let models: Vec<&str> = ["lights", "ring", "point_lights"]
            .into_iter()
            .filter(|key| object.contains_key(*key))
            .collect();
        let lights = match models[..] {
            ["lights"] => self.distant_lights(&object["lights"])?,
            ["ring"] => self.ring(&object["ring"])?,
            ["point_lights"] => self.point_lights(&object["point_lights"])?,
            [] => {
                return Err(self.error(
                    "lights",
                    "a light model: `lights` (distant), `ring` or `point_lights` (near-field)",
                    None,
                ))
            }
            _ => {
                return Err(Error::Manifest {
                    path: self.path.to_owned(),
                    message: format!(
                        "`{}` given: exactly one light model is allowed",
                        models.join("` and `")
                    ),
                })
            }
        };
        let dark = match object.get("dark") {
            None | Some(Value::Null) => None,
            found => Some(self.string(found, "dark", "an image file name")?),
        };
        let flat_field = match object.get("flat_field") {
            None | Some(Value::Null) => None,
            Some(value) => Some(self.flat_field(value, lights.images().len())?),
        };
        Ok(Manifest {
            pixel_size_mm,
            encoding,
            lights,
            dark,
            flat_field,
        })
    }

    fn flat_field(&self, value: &Value, lights: usize) -> Result<FlatField> {
        let field = FlatField::from_json(value).map_err(|message| Error::Manifest {
            path: self.path.to_owned(),
            message: format!("field `flat_field`: {message}"),
        })?;
        if field.coefficients.len() != lights {
            return Err(self.error(
                "flat_field.coefficients",
                &format!("one coefficient list per light ({lights})"),
                Some(&json!(format!("{} lists", field.coefficients.len()))),
            ));
        }
        Ok(field)
    }

    fn distant_lights(&mut self, value: &Value) -> Result<ManifestLights> {
        let entries = value.as_array().ok_or_else(|| {
            self.error(
                "lights",
                "an array of {\"image\", \"direction\"}",
                Some(value),
            )
        })?;
        let mut images = Vec::with_capacity(entries.len());
        let mut directions = Vec::with_capacity(entries.len());
        for (i, entry) in entries.iter().enumerate() {
            let field = format!("lights[{i}]");
            let light = self.object(entry, &field, &["image", "direction"])?;
            images.push(self.string(
                light.get("image"),
                &format!("{field}.image"),
                "an image file name",
            )?);
            let direction_field = format!("{field}.direction");
            let expected = "a unit vector [x, y, z] from the surface toward the light";
            let found = light.get("direction");
            let [x, y, z] = self.vector_above(found, &direction_field, expected)?;
            let norm = (x * x + y * y + z * z).sqrt();
            if !norm.is_finite() || (1.0 - norm).abs() > UNIT_TOLERANCE {
                return Err(self.error(
                    &direction_field,
                    &format!("{expected} (length within {UNIT_TOLERANCE} of 1; this one has length {norm:.6})"),
                    found,
                ));
            }
            directions.push([x / norm, y / norm, z / norm]);
        }
        Ok(ManifestLights::Distant { images, directions })
    }

    /// Three numbers `[x, y, z]` with z > 0, or an error naming `field`.
    fn vector_above(&self, value: Option<&Value>, field: &str, expected: &str) -> Result<[f64; 3]> {
        let components: Option<Vec<f64>> = value
            .and_then(Value::as_array)
            .and_then(|a| a.iter().map(Value::as_f64).collect());
        let Some([x, y, z]) = components
            .as_deref()
            .and_then(|c| <[f64; 3]>::try_from(c).ok())
        else {
            return Err(self.error(field, expected, value));
        };
        if z.is_nan() || z <= 0.0 {
            return Err(self.error(
                field,
                &format!("{expected} with z > 0 (the lights are above the sample; z points toward the camera)"),
                value,
            ));
        }
        Ok([x, y, z])
    }

    fn point_lights(&mut self, value: &Value) -> Result<ManifestLights> {
        let entries = value.as_array().ok_or_else(|| {
            self.error(
                "point_lights",
                "an array of {\"image\", \"position_mm\", \"intensity\"}",
                Some(value),
            )
        })?;
        let (mut images, mut positions_mm, mut intensities) = (Vec::new(), Vec::new(), Vec::new());
        for (i, entry) in entries.iter().enumerate() {
            let field = format!("point_lights[{i}]");
            let light = self.object(entry, &field, &["image", "position_mm", "intensity"])?;
            images.push(self.string(
                light.get("image"),
                &format!("{field}.image"),
                "an image file name",
            )?);
            positions_mm.push(self.vector_above(
                light.get("position_mm"),
                &format!("{field}.position_mm"),
                "the LED position [x, y, z] in mm from the optical axis at the sample plane",
            )?);
            intensities.push(match light.get("intensity") {
                None => 1.0,
                Some(_) => self.positive(
                    light,
                    "intensity",
                    &format!("{field}.intensity"),
                    "relative units (1 = nominal)",
                )?,
            });
        }
        Ok(ManifestLights::Points {
            images,
            positions_mm,
            intensities,
        })
    }

    fn ring(&mut self, value: &Value) -> Result<ManifestLights> {
        let ring = self.object(
            value,
            "ring",
            &[
                "count",
                "radius_mm",
                "height_mm",
                "first_azimuth_deg",
                "images",
            ],
        )?;
        let count = ring
            .get("count")
            .and_then(Value::as_u64)
            .filter(|&c| c > 0)
            .ok_or_else(|| {
                self.error(
                    "ring.count",
                    "a positive whole number of LEDs",
                    ring.get("count"),
                )
            })? as usize;
        let radius_mm = self.positive(ring, "radius_mm", "ring.radius_mm", "mm")?;
        let height_mm = self.positive(ring, "height_mm", "ring.height_mm", "mm")?;
        let first_azimuth_deg = match ring.get("first_azimuth_deg") {
            None => 0.0,
            Some(_) => self.number(
                ring,
                "first_azimuth_deg",
                "ring.first_azimuth_deg",
                "an angle in degrees",
            )?,
        };
        let found = ring.get("images");
        let expected = format!("an array of {count} image file names (one per LED)");
        let list = found
            .and_then(Value::as_array)
            .ok_or_else(|| self.error("ring.images", &expected, found))?;
        if list.len() != count {
            return Err(self.error("ring.images", &expected, found));
        }
        let images = list
            .iter()
            .enumerate()
            .map(|(i, v)| self.string(Some(v), &format!("ring.images[{i}]"), "an image file name"))
            .collect::<Result<Vec<_>>>()?;
        Ok(ManifestLights::Ring {
            ring: Ring {
                count,
                radius_mm,
                height_mm,
                first_azimuth_deg,
            },
            images,
        })
    }
}

impl ManifestLights {
    /// Image file names, one per light, in light order.
    pub fn images(&self) -> &[String] {
        match self {
            ManifestLights::Distant { images, .. }
            | ManifestLights::Ring { images, .. }
            | ManifestLights::Points { images, .. } => images,
        }
    }
}

/// How far from unit length a manifest direction may be before it is rejected.
pub const UNIT_TOLERANCE: f64 = 1e-3;

/// Stored samples of one image, in their native type.
#[derive(Debug, Clone, PartialEq)]
pub enum Samples {
    U8(Vec<u8>),
    U16(Vec<u16>),
    F32(Vec<f32>),
}

/// One decoded image: `channels` (1 or 3) interleaved samples per pixel, row-major, top row first.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub width: usize,
    pub height: usize,
    pub channels: usize,
    pub samples: Samples,
}

impl Frame {
    /// Decodes an image file (PNG, TIFF, JPEG), dropping alpha.
    pub fn read(path: &Path) -> Result<Frame> {
        let image_error = |message: String| Error::Image {
            path: path.to_owned(),
            message,
        };
        let reader = image::ImageReader::open(path).map_err(|e| Error::io(path, e))?;
        let reader = reader
            .with_guessed_format()
            .map_err(|e| image_error(format!("cannot read: {e}")))?;
        let decoded = reader
            .decode()
            .map_err(|e| image_error(format!("cannot decode image: {e}")))?;
        Ok(Frame::from_dynamic(decoded))
    }

    fn from_dynamic(image: image::DynamicImage) -> Frame {
        use image::DynamicImage as D;
        let (width, height) = (image.width() as usize, image.height() as usize);
        let (channels, samples) = match image {
            D::ImageLuma8(i) => (1, Samples::U8(i.into_raw())),
            D::ImageLuma16(i) => (1, Samples::U16(i.into_raw())),
            D::ImageLumaA8(_) => (1, Samples::U8(image.to_luma8().into_raw())),
            D::ImageLumaA16(_) => (1, Samples::U16(image.to_luma16().into_raw())),
            D::ImageRgb8(i) => (3, Samples::U8(i.into_raw())),
            D::ImageRgb16(i) => (3, Samples::U16(i.into_raw())),
            D::ImageRgba8(_) => (3, Samples::U8(image.to_rgb8().into_raw())),
            D::ImageRgba16(_) => (3, Samples::U16(image.to_rgb16().into_raw())),
            D::ImageRgb32F(i) => (3, Samples::F32(i.into_raw())),
            other => (3, Samples::F32(other.to_rgb32f().into_raw())),
        };
        Frame {
            width,
            height,
            channels,
            samples,
        }
    }
}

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
        check_folder(dir)?;
        let (manifest, warnings) = Manifest::read(dir)?;
        Capture::open_with(dir, manifest, warnings)
    }

    /// Opens a folder of images described by the device profile at `profile` instead of a
    /// `capture.json` (one in the folder is ignored, with a warning).
    pub fn open_with_profile(dir: &Path, profile: &Path) -> Result<Capture> {
        check_folder(dir)?;
        let (manifest, mut warnings) = Manifest::read_profile(profile)?;
        if dir.join(MANIFEST_FILE).exists() {
            warnings.push(format!(
                "{}: ignored, the profile {} describes the images",
                dir.join(MANIFEST_FILE).display(),
                profile.display()
            ));
        }
        Capture::open_with(dir, manifest, warnings)
    }

    /// Decodes the images `manifest` names in `dir` (in parallel).
    pub fn open_with(dir: &Path, manifest: Manifest, warnings: Vec<String>) -> Result<Capture> {
        let mut names: Vec<&String> = manifest.images().iter().collect();
        names.extend(manifest.dark.as_ref());
        let mut frames = names
            .par_iter()
            .map(|name| Frame::read(&dir.join(name)))
            .collect::<Result<Vec<_>>>()?;
        let dark = manifest
            .dark
            .is_some()
            .then(|| frames.pop().expect("dark frame"));
        let mut capture = Capture::new(manifest, frames, dark)?;
        capture.source = Some(dir.to_owned());
        capture.warnings.extend(warnings);
        Ok(capture)
    }

    /// Builds a capture from decoded frames (for callers holding images in memory). Checks that
    /// there is one frame per light (and a dark frame exactly when the manifest names one), all
    /// of one size of at least 2 × 2 pixels, light frames all grey or all RGB, float samples
    /// finite, and that the lights are well conditioned.
    pub fn new(manifest: Manifest, frames: Vec<Frame>, dark: Option<Frame>) -> Result<Capture> {
        let names = manifest.images();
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
                if let Some(index) = values.iter().position(|v| !v.is_finite()) {
                    let pixel = index / frame.channels;
                    return Err(image_error(format!(
                        "pixel (column {}, row {}) is not a finite number",
                        pixel % width,
                        pixel / width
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
            field => field.clone().map(Correction::new),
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

    /// Records the folder the capture was written to.
    pub(crate) fn set_source(&mut self, dir: &Path) {
        self.source = Some(dir.to_owned());
    }

    /// Folder the capture was read from, if any.
    pub fn source(&self) -> Option<&Path> {
        self.source.as_deref()
    }

    /// Non-fatal findings (ignored manifest fields).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    pub fn width(&self) -> usize {
        self.width
    }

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
        self.manifest.encoding = encoding;
        self.linearizer = Linearizer::new(encoding, &self.frames, self.dark.as_ref());
    }

    /// Refuses light sets that cannot determine a normal. Near-field lights are checked at the
    /// image centre and the four corners, where their geometry is most different.
    fn check_lights(&self) -> Result<()> {
        let model = self.manifest.light_model();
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

impl Frame {
    pub(crate) fn samples_len(&self) -> usize {
        match &self.samples {
            Samples::U8(s) => s.len(),
            Samples::U16(s) => s.len(),
            Samples::F32(s) => s.len(),
        }
    }
}

/// Maps stored samples to linear intensities in [0, 1] through lookup tables.
#[derive(Debug, Clone)]
struct Linearizer {
    encoding: Encoding,
    /// Tables of fixed length: indexing by a u8/u16 sample needs no bounds check.
    lut8: Option<Box<[f32; 256]>>,
    lut16: Option<Box<[f32; 65536]>>,
}

impl Linearizer {
    fn new(encoding: Encoding, frames: &[Frame], dark: Option<&Frame>) -> Linearizer {
        let all = || frames.iter().chain(dark);
        let decode = |v: usize, max: usize| decode_sample(encoding, v as f32 / max as f32);
        let needs = |f: fn(&Samples) -> bool| all().any(|frame| f(&frame.samples));
        Linearizer {
            encoding,
            lut8: needs(|s| matches!(s, Samples::U8(_)))
                .then(|| Box::new(std::array::from_fn(|v| decode(v, 255)))),
            lut16: needs(|s| matches!(s, Samples::U16(_))).then(|| {
                let table: Box<[f32]> = (0..65536).map(|v| decode(v, 65535)).collect();
                table.try_into().expect("65536 entries")
            }),
        }
    }

    fn row(&self, frame: &Frame, row: usize, columns: Range<usize>, out: [&mut [f32]; 3]) {
        let start = (row * frame.width + columns.start) * frame.channels;
        let end = start + columns.len() * frame.channels;
        match &frame.samples {
            Samples::U8(s) => {
                let lut = self.lut8.as_deref().expect("built for 8-bit frames");
                spread(&s[start..end], frame.channels, out, |v| lut[v as usize])
            }
            Samples::U16(s) => {
                let lut = self.lut16.as_deref().expect("built for 16-bit frames");
                spread(&s[start..end], frame.channels, out, |v| lut[v as usize])
            }
            Samples::F32(s) => spread(&s[start..end], frame.channels, out, |v| {
                decode_sample(self.encoding, v)
            }),
        }
    }
}

fn spread<S: Copy>(
    samples: &[S],
    channels: usize,
    out: [&mut [f32]; 3],
    linear: impl Fn(S) -> f32,
) {
    let [red, green, blue] = out;
    if channels == 3 {
        for (((r, g), b), px) in red
            .iter_mut()
            .zip(green.iter_mut())
            .zip(blue.iter_mut())
            .zip(samples.chunks_exact(3))
        {
            (*r, *g, *b) = (linear(px[0]), linear(px[1]), linear(px[2]));
        }
    } else {
        for (((r, g), b), &v) in red
            .iter_mut()
            .zip(green.iter_mut())
            .zip(blue.iter_mut())
            .zip(samples)
        {
            let l = linear(v);
            (*r, *g, *b) = (l, l, l);
        }
    }
}

fn decode_sample(encoding: Encoding, v: f32) -> f32 {
    match encoding {
        Encoding::Linear => v,
        Encoding::Srgb => srgb_to_linear(v),
    }
}

/// The sRGB electro-optical transfer function (IEC 61966-2-1), for values in [0, 1].
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// The inverse of [`srgb_to_linear`]; clamps to [0, 1].
pub fn linear_to_srgb(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// Rec. 709 luminance of linear RGB.
#[inline]
pub fn luminance(rgb: [f32; 3]) -> f32 {
    0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]
}
