//! The capture contract's schema: `capture.json` (format `microtexture-capture/1`) and the
//! device profile `profile.json` (format `microtexture-profile/1`, the same fields), read, checked
//! and written in one place.
//!
//! Fields: `format`, `pixel_size_mm` (> 0), `encoding` (`"srgb"` or `"linear"`), exactly one of
//! `lights` (distant: `[{"image", "direction": [x, y, z]}]`, unit within [`UNIT_TOLERANCE`],
//! renormalised, z > 0), `ring` (`{"count", "radius_mm", "height_mm", "first_azimuth_deg",
//! "images"}`, see [`Ring`]), `rings` (an array of such rings, e.g. one high and one low: LEDs
//! at two elevations, numbered ring after ring) or `point_lights` (calibrated LEDs:
//! `[{"image", "position_mm": [x, y, z], "intensity"}]`, z > 0, intensity > 0, default 1), an
//! optional `dark` image and an optional `flat_field` ([`FlatField`]).
//!
//! Reading is two steps: the JSON reader checks the *shape* of each field (a number, an array of
//! three numbers, a string) and [`Manifest::new`] — the one validator, used as well by callers
//! that build a manifest in memory (the C ABI, simulation, calibration) — checks what the values
//! mean. Both name the field at fault by its dotted path (`ring.radius_mm`,
//! `lights[2].direction`) and say what was expected. Unknown fields produce warnings.

use std::ops::Deref;
use std::path::Path;

use nalgebra::Vector3;
use serde_json::{json, Map, Value};

use crate::capture::flat_field::FlatField;
use crate::capture::strict_json::StrictJson;
use crate::color::Encoding;
use crate::error::{Error, Result};
use crate::heightfield::check_pixel_size_mm;
use crate::lights::{LightModel, Ring};

/// The `format` value of every manifest this version reads and writes.
pub const CAPTURE_FORMAT: &str = "microtexture-capture/1";
/// The manifest's file name inside a capture folder.
pub const MANIFEST_FILE: &str = "capture.json";
/// The `format` of a device profile: a manifest's fields for captures that carry only images.
pub const PROFILE_FORMAT: &str = "microtexture-profile/1";
/// The usual file name of a device profile.
pub const PROFILE_FILE: &str = "profile.json";
/// Largest accepted relative LED intensity: LEDs of one ring differ by tens of percent; beyond
/// this the light matrix loses all precision.
pub const MAX_RELATIVE_INTENSITY: f64 = 1000.0;
/// How far from unit length a manifest direction may be before it is rejected.
pub const UNIT_TOLERANCE: f64 = 1e-3;

/// What a manifest states, before [`Manifest::new`] has checked it.
#[derive(Debug, Clone, PartialEq)]
pub struct ManifestFields {
    /// Object-space size of one pixel, mm.
    pub pixel_size_mm: f64,
    /// How the stored samples relate to radiance.
    pub encoding: Encoding,
    /// The light model; light `k` lit `images[k]`.
    pub lights: LightModel,
    /// Image file names, one per light, relative to the capture folder.
    pub images: Vec<String>,
    /// Image with all LEDs off, relative to the capture folder.
    pub dark: Option<String>,
    /// Per-LED gains (brightness, emission lobe, vignetting) divided out of the images after
    /// dark subtraction.
    pub flat_field: Option<FlatField>,
}

impl ManifestFields {
    /// The manifest field that names image `k` (e.g. `ring.images[3]`), for messages.
    pub fn image_field(&self, k: usize) -> String {
        match &self.lights {
            LightModel::Distant { .. } => format!("lights[{k}].image"),
            LightModel::Ring(_) => format!("ring.images[{k}]"),
            LightModel::Rings(rings) => {
                let (ring, i) = crate::lights::ring_and_index(rings, k);
                format!("rings[{ring}].images[{i}]")
            }
            LightModel::Points { .. } => format!("point_lights[{k}].image"),
        }
    }
}

/// Whether `name` names a file directly in a folder: not empty, no separator, not `.` or `..`,
/// no control character — so joining it to the folder can never leave it.
fn is_plain_file_name(name: &str) -> bool {
    !name.is_empty()
        && name != "."
        && name != ".."
        && !name.contains(['/', '\\'])
        && !name.chars().any(char::is_control)
        && !Path::new(name).has_root()
}

/// A validated manifest: [`ManifestFields`] that passed [`Manifest::new`], read through `Deref`.
/// It cannot be changed into an invalid one: [`Manifest::into_fields`] and `new` again.
#[derive(Debug, Clone, PartialEq)]
pub struct Manifest(ManifestFields);

impl Deref for Manifest {
    type Target = ManifestFields;
    fn deref(&self) -> &ManifestFields {
        &self.0
    }
}

impl Manifest {
    /// Checks `fields` — the one validator of the contract — and normalises distant directions
    /// to unit length. `origin` names the manifest in messages (a file, or e.g. "capture
    /// description" for one built in memory).
    pub fn new(origin: &Path, mut fields: ManifestFields) -> Result<Manifest> {
        let check = Check { origin };
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if check_pixel_size_mm(fields.pixel_size_mm).is_err() {
            return Err(check.error(
                "pixel_size_mm",
                "a positive number in mm (at most 1000)",
                Some(&json!(fields.pixel_size_mm)),
            ));
        }
        let count = fields.lights.len();
        match &mut fields.lights {
            LightModel::Distant { directions } => {
                for (k, direction) in directions.iter_mut().enumerate() {
                    *direction =
                        check.unit_direction(&format!("lights[{k}].direction"), direction)?;
                }
            }
            LightModel::Ring(ring) => check.ring("ring", ring, &fields.images)?,
            LightModel::Rings(rings) => {
                if rings.is_empty() {
                    return Err(check.error(
                        "rings",
                        "an array of one or more rings",
                        Some(&json!([])),
                    ));
                }
                let mut first = 0;
                for (r, ring) in rings.iter().enumerate() {
                    let end = (first + ring.count).min(fields.images.len());
                    let images = &fields.images[first.min(end)..end];
                    check.ring(&format!("rings[{r}]"), ring, images)?;
                    first += ring.count;
                }
            }
            LightModel::Points {
                positions_mm,
                intensities,
            } => {
                if intensities.len() != positions_mm.len() {
                    return Err(check.error(
                        "point_lights",
                        &format!("one intensity per LED ({})", positions_mm.len()),
                        Some(&json!(format!("{} intensities", intensities.len()))),
                    ));
                }
                for (k, (position, &intensity)) in
                    positions_mm.iter().zip(&*intensities).enumerate()
                {
                    check.above(
                        &format!("point_lights[{k}].position_mm"),
                        "the LED position [x, y, z] in mm from the optical axis at the sample plane",
                        position,
                    )?;
                    if !(positive(intensity) && intensity <= MAX_RELATIVE_INTENSITY) {
                        return Err(check.error(
                            &format!("point_lights[{k}].intensity"),
                            "a positive number in relative units (1 = nominal, at most 1000)",
                            Some(&json!(intensity)),
                        ));
                    }
                }
            }
        }
        if fields.images.len() != count {
            return Err(check.error(
                "images",
                &format!("one image per light ({count})"),
                Some(&json!(format!("{} images", fields.images.len()))),
            ));
        }
        let named = fields
            .images
            .iter()
            .enumerate()
            .map(|(k, name)| (fields.image_field(k), name))
            .chain(fields.dark.iter().map(|name| ("dark".to_string(), name)));
        for (field, name) in named {
            if !is_plain_file_name(name) {
                return Err(check.error(
                    &field,
                    "the name of an image file in the capture folder (no folders, no `..`)",
                    Some(&json!(name)),
                ));
            }
        }
        if let Some(field) = &fields.flat_field {
            if field.coefficients.len() != count {
                return Err(check.error(
                    "flat_field.coefficients",
                    &format!("one coefficient list per light ({count})"),
                    Some(&json!(format!("{} lists", field.coefficients.len()))),
                ));
            }
        }
        Ok(Manifest(fields))
    }

    /// The fields, to change and validate again.
    pub fn into_fields(self) -> ManifestFields {
        self.0
    }

    /// Re-interprets the samples with another encoding (always valid).
    pub fn set_encoding(&mut self, encoding: Encoding) {
        self.0.encoding = encoding;
    }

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
        Manifest::parse_profile(&read_manifest_text(path)?, path)
    }

    /// Reads `dir/capture.json`.
    pub fn read(dir: &Path) -> Result<(Manifest, Vec<String>)> {
        let path = dir.join(MANIFEST_FILE);
        Manifest::parse(&read_manifest_text(&path)?, &path)
    }

    fn parse_tagged(
        text: &str,
        path: &Path,
        format: &'static str,
    ) -> Result<(Manifest, Vec<String>)> {
        let manifest_error = |message: String| Error::Manifest {
            path: path.to_owned(),
            message,
        };
        if text.starts_with('\u{feff}') {
            return Err(manifest_error(
                "starts with a byte-order mark: save it as UTF-8 without BOM".into(),
            ));
        }
        let StrictJson(root) = serde_json::from_str(text)
            .map_err(|e| manifest_error(format!("not valid JSON: {e}")))?;
        let mut reader = FieldReader {
            check: Check { origin: path },
            format,
            warnings: Vec::new(),
        };
        let fields = reader.manifest(&root)?;
        Ok((Manifest::new(path, fields)?, reader.warnings))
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
        let (key, lights) = lights_json(&self.lights, &self.images);
        root.insert(key.into(), lights);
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
}

/// Most bytes a manifest or profile may have: far above any real one, and a bound on what a
/// path to a device file or a huge file makes the reader take.
pub const MAX_MANIFEST_BYTES: u64 = 1 << 20;

/// The text of a manifest or profile: a regular file (never a device or a pipe, which could
/// block or never end) of at most [`MAX_MANIFEST_BYTES`], in UTF-8.
fn read_manifest_text(path: &Path) -> Result<String> {
    let metadata = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    let refuse = |message: String| Error::Manifest {
        path: path.to_owned(),
        message,
    };
    if !metadata.is_file() {
        return Err(refuse("is not a regular file".into()));
    }
    if metadata.len() > MAX_MANIFEST_BYTES {
        return Err(refuse(format!(
            "is {} bytes; a manifest has at most {MAX_MANIFEST_BYTES}",
            metadata.len()
        )));
    }
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(
        &mut std::io::Read::take(
            crate::input::open(path).map_err(|e| Error::io(path, e))?,
            MAX_MANIFEST_BYTES + 1,
        ),
        &mut bytes,
    )
    .map_err(|e| Error::io(path, e))?;
    String::from_utf8(bytes).map_err(|e| refuse(format!("is not UTF-8 text ({e})")))
}

/// The manifest field of a light model — `lights`, `ring`, `rings` or `point_lights` — and its value,
/// naming `images[k]` as the image of light `k`: the one writer of the contract's light arrays.
pub fn lights_json(lights: &LightModel, images: &[String]) -> (&'static str, Value) {
    match lights {
        LightModel::Distant { directions } => (
            "lights",
            images
                .iter()
                .zip(directions)
                .map(|(image, d)| json!({"image": image, "direction": [d.x, d.y, d.z]}))
                .collect(),
        ),
        LightModel::Ring(ring) => ("ring", ring_json(ring, images)),
        LightModel::Rings(rings) => {
            let mut first = 0;
            let rings = rings.iter().map(|ring| {
                let own = &images[first..first + ring.count];
                first += ring.count;
                ring_json(ring, own)
            });
            ("rings", rings.collect())
        }
        LightModel::Points {
            positions_mm,
            intensities,
        } => (
            "point_lights",
            images
                .iter()
                .zip(positions_mm)
                .zip(intensities)
                .map(|((image, p), intensity)| {
                    json!({"image": image, "position_mm": [p.x, p.y, p.z], "intensity": intensity})
                })
                .collect(),
        ),
    }
}

/// One ring's object in `ring` or `rings`, naming `images` as its LEDs' images.
fn ring_json(ring: &Ring, images: &[String]) -> Value {
    json!({
        "count": ring.count,
        "radius_mm": ring.radius_mm,
        "height_mm": ring.height_mm,
        "first_azimuth_deg": ring.first_azimuth_deg,
        "images": images,
    })
}

/// A summary of the light model for reports: its type and count, the ring's parameters or the
/// LED positions (no image names).
pub fn lights_summary_json(lights: &LightModel) -> Value {
    match lights {
        LightModel::Distant { directions } => {
            json!({"type": "distant", "count": directions.len()})
        }
        LightModel::Ring(ring) => json!({
            "type": "ring", "count": ring.count, "radius_mm": ring.radius_mm,
            "height_mm": ring.height_mm, "first_azimuth_deg": ring.first_azimuth_deg,
        }),
        LightModel::Rings(rings) => json!({
            "type": "rings", "count": lights.len(),
            "rings": rings.iter().map(|ring| json!({
                "count": ring.count, "radius_mm": ring.radius_mm,
                "height_mm": ring.height_mm, "first_azimuth_deg": ring.first_azimuth_deg,
            })).collect::<Vec<_>>(),
        }),
        LightModel::Points {
            positions_mm,
            intensities,
        } => json!({
            "type": "point_lights", "count": positions_mm.len(),
            "positions_mm": positions_mm.iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>(),
            "intensities": intensities,
        }),
    }
}

/// Messages naming a field of the manifest `origin`.
struct Check<'a> {
    origin: &'a Path,
}

impl Check<'_> {
    fn error(&self, field: &str, expected: &str, found: Option<&Value>) -> Error {
        let message = match found {
            None => format!("missing field `{field}`: expected {expected}"),
            Some(v) => format!("field `{field}`: expected {expected}, found {v}"),
        };
        Error::Manifest {
            path: self.origin.to_owned(),
            message,
        }
    }

    /// A finite `[x, y, z]` with z > 0 (above the sample plane).
    fn above(&self, field: &str, expected: &str, v: &Vector3<f64>) -> Result<()> {
        if !v.iter().all(|c| c.is_finite()) || v.z <= 0.0 {
            return Err(self.error(
                field,
                &format!("{expected} with z > 0 (the lights are above the sample; z points toward the camera)"),
                Some(&json!([v.x, v.y, v.z])),
            ));
        }
        Ok(())
    }

    fn unit_direction(&self, field: &str, direction: &Vector3<f64>) -> Result<Vector3<f64>> {
        let expected = "a unit vector [x, y, z] from the surface toward the light";
        self.above(field, expected, direction)?;
        let norm = direction.norm();
        if !norm.is_finite() || (1.0 - norm).abs() > UNIT_TOLERANCE {
            return Err(self.error(
                field,
                &format!("{expected} (length within {UNIT_TOLERANCE} of 1; this one has length {norm:.6})"),
                Some(&json!([direction.x, direction.y, direction.z])),
            ));
        }
        Ok(direction / norm)
    }

    /// One ring, named `field` (`ring` or `rings[1]`), and its LEDs' `images`.
    fn ring(&self, field: &str, ring: &Ring, images: &[String]) -> Result<()> {
        if ring.count == 0 {
            return Err(self.error(
                &format!("{field}.count"),
                "a positive whole number of LEDs",
                Some(&json!(0)),
            ));
        }
        for (name, value) in [("radius_mm", ring.radius_mm), ("height_mm", ring.height_mm)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(self.error(
                    &format!("{field}.{name}"),
                    "a positive number in mm",
                    Some(&json!(value)),
                ));
            }
        }
        if !ring.first_azimuth_deg.is_finite() {
            return Err(self.error(
                &format!("{field}.first_azimuth_deg"),
                "an angle in degrees",
                Some(&json!(ring.first_azimuth_deg)),
            ));
        }
        if images.len() != ring.count {
            return Err(self.error(
                &format!("{field}.images"),
                &format!("an array of {} image file names (one per LED)", ring.count),
                Some(&json!(images)),
            ));
        }
        Ok(())
    }
}

/// Checks the shape of each JSON field (the meaning is [`Manifest::new`]'s), naming each by
/// its dotted path.
struct FieldReader<'a> {
    check: Check<'a>,
    /// The expected `format` tag.
    format: &'static str,
    warnings: Vec<String>,
}

impl FieldReader<'_> {
    fn error(&self, field: &str, expected: &str, found: Option<&Value>) -> Error {
        self.check.error(field, expected, found)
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
                self.check.origin.display()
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
            .ok_or_else(|| self.error(field, expected, value))
    }

    fn string(&self, value: Option<&Value>, field: &str, expected: &str) -> Result<String> {
        value
            .and_then(Value::as_str)
            .filter(|s| !s.is_empty())
            .map(str::to_owned)
            .ok_or_else(|| self.error(field, expected, value))
    }

    fn image(&self, value: Option<&Value>, field: &str) -> Result<String> {
        self.string(value, field, "an image file name")
    }

    /// Three numbers `[x, y, z]`, or an error naming `field`.
    fn vector(&self, value: Option<&Value>, field: &str, expected: &str) -> Result<Vector3<f64>> {
        let components: Option<Vec<f64>> = value
            .and_then(Value::as_array)
            .and_then(|a| a.iter().map(Value::as_f64).collect());
        components
            .as_deref()
            .and_then(|c| <[f64; 3]>::try_from(c).ok())
            .map(Vector3::from)
            .ok_or_else(|| self.error(field, expected, value))
    }

    fn manifest(&mut self, root: &Value) -> Result<ManifestFields> {
        let object = self.object(
            root,
            "",
            &[
                "format",
                "pixel_size_mm",
                "encoding",
                "lights",
                "ring",
                "rings",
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
        let pixel_size_mm = self.number(
            object,
            "pixel_size_mm",
            "pixel_size_mm",
            "a positive number in mm",
        )?;
        let encoding = object
            .get("encoding")
            .and_then(Value::as_str)
            .and_then(|s| s.parse::<Encoding>().ok())
            .ok_or_else(|| {
                self.error("encoding", "\"srgb\" or \"linear\"", object.get("encoding"))
            })?;
        let models: Vec<&str> = ["lights", "ring", "rings", "point_lights"]
            .into_iter()
            .filter(|key| object.contains_key(*key))
            .collect();
        let (lights, images) = match models[..] {
            ["lights"] => self.distant_lights(&object["lights"])?,
            ["ring"] => {
                let (ring, images) = self.ring(&object["ring"], "ring")?;
                (LightModel::Ring(ring), images)
            }
            ["rings"] => self.rings(&object["rings"])?,
            ["point_lights"] => self.point_lights(&object["point_lights"])?,
            [] => return Err(self.error(
                "lights",
                "a light model: `lights` (distant), `ring`, `rings` or `point_lights` (near-field)",
                None,
            )),
            _ => {
                return Err(Error::Manifest {
                    path: self.check.origin.to_owned(),
                    message: format!(
                        "`{}` given: exactly one light model is allowed",
                        models.join("` and `")
                    ),
                })
            }
        };
        let dark = match object.get("dark") {
            None | Some(Value::Null) => None,
            found => Some(self.image(found, "dark")?),
        };
        let flat_field = match object.get("flat_field") {
            None | Some(Value::Null) => None,
            Some(value) => {
                Some(
                    FlatField::from_json(value).map_err(|message| Error::Manifest {
                        path: self.check.origin.to_owned(),
                        message: format!("field `flat_field`: {message}"),
                    })?,
                )
            }
        };
        Ok(ManifestFields {
            pixel_size_mm,
            encoding,
            lights,
            images,
            dark,
            flat_field,
        })
    }

    fn entries<'v>(&self, value: &'v Value, field: &str, shape: &str) -> Result<&'v Vec<Value>> {
        value
            .as_array()
            .ok_or_else(|| self.error(field, &format!("an array of {shape}"), Some(value)))
    }

    fn distant_lights(&mut self, value: &Value) -> Result<(LightModel, Vec<String>)> {
        let entries = self.entries(value, "lights", "{\"image\", \"direction\"}")?;
        let mut images = Vec::with_capacity(entries.len());
        let mut directions = Vec::with_capacity(entries.len());
        for (i, entry) in entries.iter().enumerate() {
            let field = format!("lights[{i}]");
            let light = self.object(entry, &field, &["image", "direction"])?;
            images.push(self.image(light.get("image"), &format!("{field}.image"))?);
            directions.push(self.vector(
                light.get("direction"),
                &format!("{field}.direction"),
                "a unit vector [x, y, z] from the surface toward the light",
            )?);
        }
        Ok((LightModel::Distant { directions }, images))
    }

    fn point_lights(&mut self, value: &Value) -> Result<(LightModel, Vec<String>)> {
        let shape = "{\"image\", \"position_mm\", \"intensity\"}";
        let entries = self.entries(value, "point_lights", shape)?;
        let (mut images, mut positions_mm, mut intensities) = (Vec::new(), Vec::new(), Vec::new());
        for (i, entry) in entries.iter().enumerate() {
            let field = format!("point_lights[{i}]");
            let light = self.object(entry, &field, &["image", "position_mm", "intensity"])?;
            images.push(self.image(light.get("image"), &format!("{field}.image"))?);
            positions_mm.push(self.vector(
                light.get("position_mm"),
                &format!("{field}.position_mm"),
                "the LED position [x, y, z] in mm from the optical axis at the sample plane",
            )?);
            intensities.push(match light.get("intensity") {
                None => 1.0,
                Some(_) => self.number(
                    light,
                    "intensity",
                    &format!("{field}.intensity"),
                    "a positive number in relative units (1 = nominal)",
                )?,
            });
        }
        let lights = LightModel::Points {
            positions_mm,
            intensities,
        };
        Ok((lights, images))
    }

    /// One ring object, named `field` (`ring` or `rings[1]`) in messages.
    fn ring(&mut self, value: &Value, field: &str) -> Result<(Ring, Vec<String>)> {
        let ring = self.object(
            value,
            field,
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
                    &format!("{field}.count"),
                    "a positive whole number of LEDs",
                    ring.get("count"),
                )
            })? as usize;
        let mm = "a positive number in mm";
        let radius_mm = self.number(ring, "radius_mm", &format!("{field}.radius_mm"), mm)?;
        let height_mm = self.number(ring, "height_mm", &format!("{field}.height_mm"), mm)?;
        let first_azimuth_deg = match ring.get("first_azimuth_deg") {
            None => 0.0,
            Some(_) => self.number(
                ring,
                "first_azimuth_deg",
                &format!("{field}.first_azimuth_deg"),
                "an angle in degrees",
            )?,
        };
        let found = ring.get("images");
        let expected = format!("an array of {count} image file names (one per LED)");
        let list = found
            .and_then(Value::as_array)
            .ok_or_else(|| self.error(&format!("{field}.images"), &expected, found))?;
        let images = list
            .iter()
            .enumerate()
            .map(|(i, v)| self.image(Some(v), &format!("{field}.images[{i}]")))
            .collect::<Result<Vec<_>>>()?;
        let ring = Ring {
            count,
            radius_mm,
            height_mm,
            first_azimuth_deg,
        };
        Ok((ring, images))
    }

    /// `rings`: an array of ring objects, LEDs (and images) numbered ring after ring.
    fn rings(&mut self, value: &Value) -> Result<(LightModel, Vec<String>)> {
        let shape = "{\"count\", \"radius_mm\", \"height_mm\", \"first_azimuth_deg\", \"images\"}";
        let entries = self.entries(value, "rings", shape)?;
        let (mut rings, mut images) = (Vec::new(), Vec::new());
        for (r, entry) in entries.iter().enumerate() {
            let (ring, own) = self.ring(entry, &format!("rings[{r}]"))?;
            rings.push(ring);
            images.extend(own);
        }
        Ok((LightModel::Rings(rings), images))
    }
}

#[cfg(test)]
mod tests {
    //! Bounded fuzzing (proptest, a fixed number of cases so CI's time is bounded) of the
    //! reader of untrusted text: whatever a file holds, the answer is a manifest or an error
    //! naming the file — never a panic.
    use proptest::prelude::*;

    use super::*;

    const VALID: &str = r#"{"format": "microtexture-capture/1", "pixel_size_mm": 0.015,
        "encoding": "srgb", "ring": {"count": 3, "radius_mm": 10.25, "height_mm": 20,
        "first_azimuth_deg": 0, "images": ["a.png", "b.png", "c.png"]}, "dark": "d.png"}"#;

    /// JSON values of every kind, nested a little.
    fn json_value() -> impl Strategy<Value = Value> {
        let leaf = prop_oneof![
            Just(Value::Null),
            any::<bool>().prop_map(Value::Bool),
            any::<f64>().prop_map(|v| json!(v)),
            any::<i64>().prop_map(|v| json!(v)),
            "[ -~]{0,12}".prop_map(Value::String),
        ];
        leaf.prop_recursive(3, 24, 4, |inner| {
            prop_oneof![
                prop::collection::vec(inner.clone(), 0..4).prop_map(Value::Array),
                prop::collection::btree_map("[a-z_\\[\\]0-9.]{1,12}", inner, 0..4)
                    .prop_map(|m| Value::Object(m.into_iter().collect())),
            ]
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(1000))]

        #[test]
        fn arbitrary_text_is_a_manifest_or_an_error_naming_the_file(text in "\\PC{0,200}") {
            let path = Path::new("fuzz/capture.json");
            if let Err(e) = Manifest::parse(&text, path) {
                prop_assert!(e.to_string().starts_with("fuzz/capture.json"));
            }
        }

        #[test]
        fn a_valid_manifest_with_any_field_replaced_reads_or_names_the_field(
            key in prop_oneof![
                Just("format"), Just("pixel_size_mm"), Just("encoding"), Just("ring"),
                Just("dark"), Just("lights"), Just("point_lights"), Just("flat_field"),
                Just("rings"),
            ],
            inner in prop_oneof![
                Just(None), Just(Some("count")), Just(Some("radius_mm")),
                Just(Some("height_mm")), Just(Some("images")), Just(Some("first_azimuth_deg")),
            ],
            value in json_value(),
        ) {
            let mut root: Value = serde_json::from_str(VALID).unwrap();
            match inner {
                Some(field) if key == "ring" => root["ring"][field] = value,
                _ => root[key] = value,
            }
            let path = Path::new("capture.json");
            match Manifest::parse(&root.to_string(), path) {
                Ok((manifest, _)) => {
                    // What reads back writes back to the same manifest.
                    let (again, _) = Manifest::parse(&manifest.to_json(), path).unwrap();
                    prop_assert_eq!(again, manifest);
                }
                Err(e) => prop_assert!(matches!(e, Error::Manifest { .. }), "{e}"),
            }
        }
    }

    const TWO_RINGS: &str = r#"{"format": "microtexture-profile/1", "pixel_size_mm": 0.015,
        "encoding": "srgb", "rings": [
          {"count": 3, "radius_mm": 10.25, "height_mm": 20, "images": ["a.png", "b.png", "c.png"]},
          {"count": 2, "radius_mm": 12, "height_mm": 10, "first_azimuth_deg": 22.5,
           "images": ["d.png", "e.png"]}]}"#;

    #[test]
    fn a_profile_with_two_rings_reads_its_leds_ring_after_ring_and_writes_back_the_same() {
        let path = Path::new("profile.json");
        let (profile, warnings) = Manifest::parse_profile(TWO_RINGS, path).unwrap();
        assert!(warnings.is_empty(), "{warnings:?}");
        assert_eq!(profile.lights.len(), 5);
        assert_eq!(
            profile.images,
            ["a.png", "b.png", "c.png", "d.png", "e.png"]
        );
        let leds = profile.lights.point_leds().unwrap().positions_mm;
        // LED 3 is the low ring's first, at 22.5° counter-clockwise from +x, 10 mm up.
        let (sin, cos) = 22.5f64.to_radians().sin_cos();
        assert!((leds[3] - Vector3::new(12.0 * cos, 12.0 * sin, 10.0)).norm() < 1e-12);
        assert!(
            (leds[1] - Vector3::new(-10.25 / 2.0, 10.25 * 3f64.sqrt() / 2.0, 20.0)).norm() < 1e-9
        );
        assert_eq!(profile.image_field(4), "rings[1].images[1]");
        let (again, _) = Manifest::parse_profile(&profile.to_profile_json(), path).unwrap();
        assert_eq!(again, profile);
    }

    #[test]
    fn a_wrong_field_of_the_second_ring_is_named_with_its_index() {
        let path = Path::new("profile.json");
        let cases = [
            (
                r#""height_mm": 10"#,
                r#""height_mm": -1"#,
                "`rings[1].height_mm`",
            ),
            (
                r#""radius_mm": 12"#,
                r#""radius_mm": "wide""#,
                "`rings[1].radius_mm`",
            ),
            (r#""count": 2"#, r#""count": 3"#, "`rings[1].images`"),
            (r#""count": 2"#, r#""count": 0"#, "`rings[1].count`"),
            (r#""e.png""#, r#""../e.png""#, "`rings[1].images[1]`"),
            (
                r#""first_azimuth_deg": 22.5"#,
                r#""first_azimuth_deg": null"#,
                "`rings[1].first_azimuth_deg`",
            ),
        ];
        for (from, to, field) in cases {
            let text = TWO_RINGS.replace(from, to);
            assert_ne!(text, TWO_RINGS);
            let e = Manifest::parse_profile(&text, path)
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("profile.json") && e.contains(field),
                "{to}: {e}"
            );
        }
        let e = Manifest::parse_profile(
            &TWO_RINGS.replace("\"rings\": [", "\"rings\": [] , \"x\": ["),
            path,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("`rings`") && e.contains("one or more rings"),
            "{e}"
        );
        let both = VALID.replace("\"dark\"", "\"rings\": [], \"dark\"");
        let e = Manifest::parse(&both, path).unwrap_err().to_string();
        assert!(e.contains("`ring` and `rings`"), "{e}");
    }
}
