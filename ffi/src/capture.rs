//! Captures: opened from a folder (`capture.json`) or described in caller memory. A memory
//! capture is turned into the same contract — a `microtexture-capture/1` manifest validated by
//! the library's own reader — so both paths accept and refuse exactly the same inputs.

use std::ffi::{c_char, c_void};
use std::path::Path;
use std::sync::Arc;

use microtexture_core::capture::{Capture, Frame, Manifest, ManifestFields, ReadLimits, Samples};
use microtexture_core::lights::{LightModel, Ring};
use microtexture_core::nalgebra::Vector3;

use crate::c_enum::{checked_c_enum, CEnum};
use crate::handle::{self, Handle, Out};
use crate::shared::mt_encoding;
use crate::status::{boundary, mt_status, Failure, FfiResult};

/// A loaded capture: validated manifest and decoded images. Immutable; free with
/// `mt_capture_free`.
pub struct mt_capture {
    _private: [u8; 0],
}

impl Handle for mt_capture {
    /// Shared, so that a reconstruction keeps its capture alive for writing outputs.
    type Rust = Arc<Capture>;
}

/// Sample type of an `mt_image`.
#[repr(u32)]
#[derive(Clone, Copy)]
pub enum mt_pixel_type {
    /// 8-bit unsigned, 0..255.
    U8 = 0,
    /// 16-bit unsigned in native byte order, 0..65535.
    U16 = 1,
    /// 32-bit float in native byte order, 0..1 (finite).
    F32 = 2,
}
checked_c_enum!(mt_pixel_type, [U8, U16, F32]);

/// Which light model an `mt_lights` describes (`lights`, `ring`, `point_lights` or `rings` of
/// `capture.json`).
#[repr(u32)]
#[derive(Clone, Copy)]
pub enum mt_light_model {
    /// Distant lights: `directions`.
    Distant = 0,
    /// The parametric LED ring: `ring`.
    Ring = 1,
    /// Calibrated point LEDs: `positions_mm` and `intensities`.
    PointLights = 2,
    /// LEDs on one or more parametric rings (e.g. two at two elevations): `rings`, `ring_count`.
    Rings = 3,
}
checked_c_enum!(mt_light_model, [Distant, Ring, PointLights, Rings]);

/// One image in caller memory: `height` rows of `width` pixels of `channels` interleaved
/// samples, top row first, each row starting `stride_bytes` after the previous one. Copied by
/// `mt_capture_from_memory`; the caller keeps ownership.
#[repr(C)]
pub struct mt_image {
    /// The first sample of the top row.
    pub pixels: *const c_void,
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Bytes from one row's start to the next's: at least width × channels × sample size.
    pub stride_bytes: usize,
    /// An `mt_pixel_type`.
    pub pixel_type: u32,
    /// 1 (grey) or 3 (RGB).
    pub channels: usize,
}

/// The parametric LED ring: `count` LEDs at azimuth `first_azimuth_deg + 360·k/count`
/// (counter-clockwise from +x), `radius_mm` from the optical axis, `height_mm` above the
/// sample plane; image k is lit by LED k.
#[repr(C)]
pub struct mt_ring {
    /// Number of LEDs.
    pub count: usize,
    /// Distance of the LEDs from the optical axis, mm.
    pub radius_mm: f64,
    /// Height of the LEDs above the sample plane, mm.
    pub height_mm: f64,
    /// Azimuth of LED 0, degrees counter-clockwise from +x.
    pub first_azimuth_deg: f64,
}

/// The light model of a memory capture; only the fields of `model` are read. Frame: x = image
/// columns (right), y = image up, z = toward the camera.
#[repr(C)]
pub struct mt_lights {
    /// An `mt_light_model`.
    pub model: u32,
    /// `MT_LIGHT_MODEL_DISTANT`: `image_count` unit vectors [x, y, z] from the surface toward
    /// the light (3 doubles each, z > 0).
    pub directions: *const f64,
    /// `MT_LIGHT_MODEL_POINT_LIGHTS`: `image_count` LED positions [x, y, z] in mm from the
    /// optical axis at the sample plane (3 doubles each, z > 0).
    pub positions_mm: *const f64,
    /// `MT_LIGHT_MODEL_POINT_LIGHTS`: `image_count` relative intensities (> 0, 1 = nominal), or
    /// NULL for all 1.
    pub intensities: *const f64,
    /// `MT_LIGHT_MODEL_RING`: the ring; `ring.count` must equal `image_count`.
    pub ring: mt_ring,
    /// `MT_LIGHT_MODEL_RINGS`: `ring_count` rings; images are numbered ring after ring, each
    /// ring's from its `first_azimuth_deg`, and the counts must add up to `image_count`.
    pub rings: *const mt_ring,
    /// `MT_LIGHT_MODEL_RINGS`: the number of `rings`.
    pub ring_count: usize,
}

/// A capture held in caller memory: the fields of `capture.json` with images instead of file
/// names. Image `k` is lit by light `k`.
#[repr(C)]
pub struct mt_capture_desc {
    /// `image_count` images, all of one size, all grey or all RGB.
    pub images: *const mt_image,
    /// Number of images (= lights).
    pub image_count: usize,
    /// An image with all LEDs off, subtracted from every image, or NULL.
    pub dark: *const mt_image,
    /// Object-space size of one pixel, mm (> 0).
    pub pixel_size_mm: f64,
    /// `MT_ENCODING_SRGB` or `MT_ENCODING_LINEAR`.
    pub encoding: u32,
    /// Where the lights are.
    pub lights: mt_lights,
}

/// Sizes of a capture.
#[repr(C)]
pub struct mt_capture_info {
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// Number of light images (= lights).
    pub image_count: usize,
    /// Object-space size of one pixel, mm.
    pub pixel_size_mm: f64,
    /// Bytes of the decoded images the handle holds: what to report to a garbage collector
    /// (e.g. .NET's `GC.AddMemoryPressure`) for a handle owned by a managed object.
    pub memory_bytes: usize,
}

/// Opens a capture folder: reads `capture.json` (format `microtexture-capture/1`) and decodes
/// its images. `folder` is a NUL-terminated UTF-8 path. On success `*out_capture` receives a new
/// handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_capture_open(
    folder: *const c_char,
    out_capture: *mut *mut mt_capture,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_capture, "out_capture")?;
        let folder = handle::path(folder, "folder")?;
        let capture = Capture::open(&folder)?;
        out.write(handle::into_raw(Arc::new(capture)));
        Ok(())
    })
}

/// Opens a folder that holds only images, described by a device profile (`profile.json`,
/// format `microtexture-profile/1`: the fields of `capture.json`) instead of its own
/// `capture.json`. Both paths are NUL-terminated UTF-8. On success `*out_capture` receives a
/// new handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_capture_open_with_profile(
    folder: *const c_char,
    profile: *const c_char,
    out_capture: *mut *mut mt_capture,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_capture, "out_capture")?;
        let folder = handle::path(folder, "folder")?;
        let profile = handle::path(profile, "profile")?;
        let capture = Capture::open_with_profile(&folder, &profile)?;
        out.write(handle::into_raw(Arc::new(capture)));
        Ok(())
    })
}

/// Opens `folder` like `mt_capture_open` — or, with a non-NULL `profile`, like
/// `mt_capture_open_with_profile` — with the images' decoded size limited to
/// `max_decoded_mib` MiB (`mt_capture_open` allows 1024): it is read from the image headers
/// before anything is decoded, and a capture over it fails at once with `MT_STATUS_BUDGET`.
/// 0 is an invalid argument. On success `*out_capture` receives a new handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_capture_open_limited(
    folder: *const c_char,
    profile: *const c_char,
    max_decoded_mib: u64,
    out_capture: *mut *mut mt_capture,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_capture, "out_capture")?;
        let folder = handle::path(folder, "folder")?;
        let profile = match profile.is_null() {
            true => None,
            false => Some(handle::path(profile, "profile")?),
        };
        let max_decoded_bytes = max_decoded_mib
            .checked_mul(1 << 20)
            .filter(|&bytes| bytes > 0)
            .ok_or_else(|| {
                Failure::invalid(format!(
                    "`max_decoded_mib` is {max_decoded_mib}: expected 1 to {} MiB",
                    u64::MAX >> 20
                ))
            })?;
        let limits = ReadLimits { max_decoded_bytes };
        let capture = Capture::open_limited(&folder, profile.as_deref(), &limits)?;
        out.write(handle::into_raw(Arc::new(capture)));
        Ok(())
    })
}

/// Builds a capture from images in caller memory (copied; `desc` and its arrays may be freed
/// afterwards). Validated like a `capture.json`: messages name the field, e.g.
/// `ring.radius_mm`. On success `*out_capture` receives a new handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_capture_from_memory(
    desc: *const mt_capture_desc,
    out_capture: *mut *mut mt_capture,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_capture, "out_capture")?;
        let desc = handle::input(desc, "desc")?;
        let manifest = manifest(desc)?;
        let images = array(desc.images, desc.image_count, "desc.images")?;
        let frames = images
            .iter()
            .enumerate()
            .map(|(i, image)| frame(image, &format!("desc.images[{i}]")))
            .collect::<FfiResult<Vec<_>>>()?;
        let dark = match unsafe { desc.dark.as_ref() } {
            None => None,
            Some(image) => Some(frame(image, "desc.dark")?),
        };
        let capture = Capture::new(manifest, frames, dark)?;
        out.write(handle::into_raw(Arc::new(capture)));
        Ok(())
    })
}

/// Writes the sizes of `capture` into `*out_info`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_capture_get_info(
    capture: *const mt_capture,
    out_info: *mut mt_capture_info,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_info, "out_info")?;
        let capture = handle::borrow(capture, "capture")?;
        out.write(mt_capture_info {
            width: capture.width(),
            height: capture.height(),
            image_count: capture.frames().len(),
            pixel_size_mm: capture.manifest().pixel_size_mm,
            memory_bytes: capture
                .frames()
                .iter()
                .chain(capture.dark())
                .map(|frame| match &frame.samples {
                    Samples::U8(samples) => size_of_val(samples.as_slice()),
                    Samples::U16(samples) => size_of_val(samples.as_slice()),
                    Samples::F32(samples) => size_of_val(samples.as_slice()),
                })
                .sum(),
        });
        Ok(())
    })
}

/// Releases a capture (NULL is ignored). Reconstructions made from it stay valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_capture_free(capture: *mut mt_capture) {
    crate::status::guard((), || handle::free(capture))
}

/// `count` elements from a caller pointer; NULL is an error unless `count` is 0.
unsafe fn array<'a, T>(pointer: *const T, count: usize, name: &str) -> FfiResult<&'a [T]> {
    match count {
        0 => Ok(&[]),
        _ if pointer.is_null() => Err(handle::null(name)),
        // SAFETY: the caller gives `count` readable elements.
        _ => Ok(unsafe { std::slice::from_raw_parts(pointer, count) }),
    }
}

/// The description's manifest, checked by the library's one validator (the messages name the
/// same fields as for a `capture.json`).
fn manifest(desc: &mt_capture_desc) -> FfiResult<Manifest> {
    let count = desc.image_count;
    // A description states its encoding: FROM_CAPTURE would have none to keep.
    let encoding = mt_encoding::from_raw_among(
        desc.encoding,
        "desc.encoding",
        &[mt_encoding::Srgb, mt_encoding::Linear],
    )?;
    let encoding = encoding.to_encoding().expect("FROM_CAPTURE is not allowed");
    let lights = &desc.lights;
    let vectors = |pointer, name| -> FfiResult<Vec<Vector3<f64>>> {
        Ok(unsafe { array(pointer, 3 * count, name) }?
            .chunks(3)
            .map(Vector3::from_column_slice)
            .collect())
    };
    let model = match mt_light_model::from_raw(lights.model, "desc.lights.model")? {
        mt_light_model::Distant => LightModel::Distant {
            directions: vectors(lights.directions, "desc.lights.directions")?,
        },
        // A ring count that differs from image_count is the validator's to report, as from a
        // file (MT_STATUS_MANIFEST, naming `ring.images`).
        mt_light_model::Ring => LightModel::Ring(to_ring(&lights.ring)),
        // Too few rings or counts that do not add up are the validator's to report, as from a
        // file (naming `rings`).
        mt_light_model::Rings => LightModel::Rings(
            unsafe { array(lights.rings, lights.ring_count, "desc.lights.rings") }?
                .iter()
                .map(to_ring)
                .collect(),
        ),
        mt_light_model::PointLights => LightModel::Points {
            positions_mm: vectors(lights.positions_mm, "desc.lights.positions_mm")?,
            intensities: if lights.intensities.is_null() {
                vec![1.0; count]
            } else {
                unsafe { array(lights.intensities, count, "desc.lights.intensities") }?.to_vec()
            },
        },
    };
    let fields = ManifestFields {
        pixel_size_mm: desc.pixel_size_mm,
        encoding,
        lights: model,
        images: (0..count).map(|i| format!("images[{i}]")).collect(),
        dark: (!desc.dark.is_null()).then(|| "dark".to_string()),
        flat_field: None,
    };
    Ok(Manifest::new(Path::new("capture description"), fields)?)
}

fn to_ring(ring: &mt_ring) -> Ring {
    Ring {
        count: ring.count,
        radius_mm: ring.radius_mm,
        height_mm: ring.height_mm,
        first_azimuth_deg: ring.first_azimuth_deg,
    }
}

/// Copies one caller image into a frame, row by row (honouring the stride).
fn frame(image: &mt_image, name: &str) -> FfiResult<Frame> {
    let pixel_type = mt_pixel_type::from_raw(image.pixel_type, &format!("{name}.pixel_type"))?;
    let sample_bytes = match pixel_type {
        mt_pixel_type::U8 => 1,
        mt_pixel_type::U16 => 2,
        mt_pixel_type::F32 => 4,
    };
    let (width, height, channels) = (image.width, image.height, image.channels);
    if channels != 1 && channels != 3 {
        return Err(Failure::invalid(format!(
            "`{name}.channels` is {channels}: expected 1 (grey) or 3 (RGB)"
        )));
    }
    if width == 0 || height == 0 {
        return Err(Failure::invalid(format!(
            "`{name}` is {width}×{height} pixels: an image needs at least one pixel"
        )));
    }
    let too_large = || {
        Failure::invalid(format!(
            "`{name}`: {width}×{height} pixels overflow the address space"
        ))
    };
    let row_bytes = width
        .checked_mul(channels * sample_bytes)
        .ok_or_else(too_large)?;
    if image.stride_bytes < row_bytes {
        return Err(Failure::invalid(format!(
            "`{name}.stride_bytes` is {}: a row of {width} pixels × {channels} channel(s) × {sample_bytes} byte(s) needs at least {row_bytes}",
            image.stride_bytes
        )));
    }
    let total = image
        .stride_bytes
        .checked_mul(height - 1)
        .and_then(|b| b.checked_add(row_bytes))
        .ok_or_else(too_large)?;
    let bytes = unsafe { array(image.pixels.cast::<u8>(), total, &format!("{name}.pixels")) }?;
    let rows = || {
        bytes
            .chunks(image.stride_bytes)
            .map(|row| &row[..row_bytes])
            .flat_map(move |row| row.chunks_exact(sample_bytes))
    };
    let samples = match pixel_type {
        mt_pixel_type::U8 => Samples::U8(rows().map(|s| s[0]).collect()),
        mt_pixel_type::U16 => {
            Samples::U16(rows().map(|s| u16::from_ne_bytes([s[0], s[1]])).collect())
        }
        mt_pixel_type::F32 => Samples::F32(
            rows()
                .map(|s| f32::from_ne_bytes([s[0], s[1], s[2], s[3]]))
                .collect(),
        ),
    };
    Ok(Frame {
        width,
        height,
        channels,
        samples,
    })
}
