//! Calibrations: `microtexture::calibrate::calibrate_{lights,ring,flat}_into`, the same folders
//! in, files out and refusals as `microtexture calibrate lights | ring | flat`.

use std::ffi::c_char;
use std::path::PathBuf;

use microtexture_core::calibrate::flat_field::DEFAULT_DEGREE;
use microtexture_core::calibrate::{
    calibrate_flat_into, calibrate_lights_into, calibrate_ring_into, DeviceDescription,
    ProfileDestination, ProfileOutput,
};

use crate::c_enum::CEnum;
use crate::handle;
use crate::shared::mt_encoding;
use crate::status::{boundary, mt_status, Failure, FfiResult};

/// The flat field's total polynomial degree of `microtexture calibrate flat` (0–8 are accepted).
pub const MT_FLAT_FIELD_DEFAULT_DEGREE: u32 = 5;
const _: () = assert!(MT_FLAT_FIELD_DEFAULT_DEGREE as usize == DEFAULT_DEGREE);

/// What a device profile states beyond its lights (`pixel_size_mm`, `encoding` and `dark` of
/// `profile.json`); start from `mt_device_description_default()`.
#[repr(C)]
pub struct mt_device_description {
    /// Object-space size of one pixel, mm (> 0, at most 1000). The default, 0, must be set.
    pub pixel_size_mm: f64,
    /// How the device's images relate to radiance: `MT_ENCODING_SRGB` (the default) or
    /// `MT_ENCODING_LINEAR`.
    pub encoding: u32,
    /// File name of the dark frame (all LEDs off) in the device's captures (NUL-terminated
    /// UTF-8), or NULL (the default) for a device without one.
    pub dark: *const c_char,
}

/// The defaults of the command line: sRGB images, no dark frame, and no pixel size (0: set it).
#[unsafe(no_mangle)]
pub extern "C" fn mt_device_description_default() -> mt_device_description {
    mt_device_description {
        pixel_size_mm: 0.0,
        encoding: mt_encoding::Srgb as u32,
        dark: std::ptr::null(),
    }
}

/// The library's device description from a caller's.
unsafe fn device(device: *const mt_device_description) -> FfiResult<DeviceDescription> {
    let device = unsafe { handle::input(device, "device") }?;
    let encoding = mt_encoding::from_raw_among(
        device.encoding,
        "device.encoding",
        &[mt_encoding::Srgb, mt_encoding::Linear],
    )?;
    Ok(DeviceDescription {
        pixel_size_mm: device.pixel_size_mm,
        encoding: encoding
            .to_encoding()
            .expect("from_raw_among admits SRGB and LINEAR only"),
        dark: unsafe { handle::optional_text(device.dark, "device.dark") }?,
    })
}

/// An optional NUL-terminated UTF-8 path argument (NULL: `None`).
unsafe fn optional_path(path: *const c_char, name: &str) -> FfiResult<Option<PathBuf>> {
    Ok(unsafe { handle::optional_text(path, name) }?.map(PathBuf::from))
}

/// Calibrates distant lights from the chrome-ball images of `sphere_folder`, as `microtexture
/// calibrate lights`: the images its `capture.json` names, or else every PNG, TIFF or JPEG in it
/// but masks and dark frames, in natural file-name order. Writes the calibration
/// (`microtexture-calibration/1`: the `lights` array for `capture.json`, the ball's circle, each
/// highlight and its confidence) to `out_calibration`, or with NULL to `calibration.json` in
/// `sphere_folder`; and, unless `out_profile` is NULL, a device profile of those lights that
/// `device` describes (`device` may be NULL only without a profile). `mask` (NULL: the ball is
/// found in the images) is a 0/255 silhouette of the ball. All paths are NUL-terminated UTF-8.
/// Existing outputs are replaced only when `replace` is 1. Only the named files are written,
/// each atomically, and only after every check and the calibration succeeded: a failure leaves
/// them as they were.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_calibrate_lights(
    sphere_folder: *const c_char,
    mask: *const c_char,
    out_calibration: *const c_char,
    out_profile: *const c_char,
    device: *const mt_device_description,
    replace: u8,
) -> mt_status {
    boundary(|| {
        let sphere_folder = unsafe { handle::path(sphere_folder, "sphere_folder") }?;
        let mask = unsafe { optional_path(mask, "mask") }?;
        let out_calibration = unsafe { optional_path(out_calibration, "out_calibration") }?;
        let out_profile = unsafe { optional_path(out_profile, "out_profile") }?;
        let replace = handle::flag(replace, "replace")?;
        let device = match &out_profile {
            Some(_) => Some(unsafe { self::device(device) }?),
            None => None,
        };
        let profile = out_profile
            .as_deref()
            .zip(device.as_ref())
            .map(|(path, device)| ProfileOutput { path, device });
        calibrate_lights_into(
            &sphere_folder,
            mask.as_deref(),
            out_calibration.as_deref(),
            profile,
            replace,
        )?;
        Ok(())
    })
}

/// Calibrates the near-field LED positions, as `microtexture calibrate ring`, from
/// `sphere_folder_count` (2 or more) chrome-ball folders `sphere_folders` — the ball of diameter
/// `ball_diameter_mm` resting on the sample plane at a different place in each, the same image
/// names (one per LED) in every folder. Writes the device profile `out_profile` (`point_lights`,
/// described by `device`) and the details (per LED its rays' distance and spread, per ball its
/// centre) to `out_calibration`, or with NULL to `calibration.json` beside the profile. Paths
/// are NUL-terminated UTF-8; `replace`, and what is written when, as in `mt_calibrate_lights`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_calibrate_ring(
    sphere_folders: *const *const c_char,
    sphere_folder_count: usize,
    ball_diameter_mm: f64,
    out_profile: *const c_char,
    device: *const mt_device_description,
    out_calibration: *const c_char,
    replace: u8,
) -> mt_status {
    boundary(|| {
        let folders: &[*const c_char] = match sphere_folder_count {
            0 => &[],
            count if sphere_folders.is_null() => {
                return Err(Failure::new(
                    mt_status::NullArgument,
                    format!("`sphere_folders` is NULL (with `sphere_folder_count` {count})"),
                ))
            }
            // SAFETY: the caller gives `sphere_folder_count` pointers.
            count => unsafe { std::slice::from_raw_parts(sphere_folders, count) },
        };
        let folders = folders
            .iter()
            .enumerate()
            .map(|(k, &folder)| unsafe { handle::path(folder, &format!("sphere_folders[{k}]")) })
            .collect::<FfiResult<Vec<PathBuf>>>()?;
        let out_profile = unsafe { handle::path(out_profile, "out_profile") }?;
        let device = unsafe { self::device(device) }?;
        let out_calibration = unsafe { optional_path(out_calibration, "out_calibration") }?;
        let replace = handle::flag(replace, "replace")?;
        let folders: Vec<&std::path::Path> = folders.iter().map(PathBuf::as_path).collect();
        calibrate_ring_into(
            &folders,
            ball_diameter_mm,
            ProfileOutput {
                path: &out_profile,
                device: &device,
            },
            out_calibration.as_deref(),
            replace,
        )?;
        Ok(())
    })
}

/// Fits the flat field, as `microtexture calibrate flat`: per-LED gain polynomials of total
/// degree `degree` (0–8; `MT_FLAT_FIELD_DEFAULT_DEGREE` is the command line's) to the images of
/// a white card in `white_folder`, named as in the device profile `profile` and taken with its
/// device (with its dark frame, if it names one). Clipped images and targets that are not a
/// uniform white card are refused (`MT_STATUS_IMAGE`, `MT_STATUS_PARAMETER`). The profile with
/// its flat field is written to `out_profile` (an existing file is replaced only when `replace`
/// is 1), or — only with `in_place` 1 and `out_profile` NULL — over `profile` itself; exactly one
/// of the two must be given. Paths are NUL-terminated UTF-8; a failure leaves every file as it
/// was.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_calibrate_flat(
    white_folder: *const c_char,
    profile: *const c_char,
    degree: u32,
    out_profile: *const c_char,
    in_place: u8,
    replace: u8,
) -> mt_status {
    boundary(|| {
        let white_folder = unsafe { handle::path(white_folder, "white_folder") }?;
        let profile = unsafe { handle::path(profile, "profile") }?;
        let out_profile = unsafe { optional_path(out_profile, "out_profile") }?;
        let in_place = handle::flag(in_place, "in_place")?;
        let replace = handle::flag(replace, "replace")?;
        let destination =
            match (&out_profile, in_place) {
                (Some(out), false) => ProfileDestination::File(out),
                (None, true) => ProfileDestination::InPlace,
                (Some(_), true) => return Err(Failure::invalid(
                    "`out_profile` is given and `in_place` is 1: give one of them (a new profile \
                     file, or in_place 1 to rewrite `profile`)",
                )),
                (None, false) => return Err(Failure::invalid(
                    "`out_profile` is NULL and `in_place` is 0: name the profile to write, or set \
                     in_place to 1 to rewrite `profile`",
                )),
            };
        calibrate_flat_into(
            &white_folder,
            &profile,
            degree as usize,
            destination,
            replace,
        )?;
        Ok(())
    })
}
