//! The three calibrations of `microtexture calibrate` from folders into files — one
//! implementation for the command line and the C ABI, so both check, refuse and write alike.
//!
//! Rules:
//! - **Only the files named.** Each calibration writes exactly the files its caller names (or
//!   their documented defaults: `calibration.json` in the chrome-ball folder, or beside the
//!   profile), each atomically through a temporary file beside it; nothing else is created.
//! - **Checked first.** Every output is checked before any work: an existing one is replaced only
//!   with `replace`, and the device's pixel size is checked before the images are read.
//! - **All or nothing.** The profile is built and validated before anything is written, so a
//!   failed calibration leaves every file as it was.
//! - **A profile is rewritten only when asked.** The flat field goes into a new profile file, or
//!   into the profile it was fitted with only as [`ProfileDestination::InPlace`].

use std::path::{Path, PathBuf};

use crate::calibrate::folder::{
    calibrate_lights_in_folder, calibrate_ring_in_folders, RingFolders,
};
use crate::calibrate::ring::RingCalibration;
use crate::calibrate::{profile_with_flat_field, DeviceDescription, LightCalibration};
use crate::capture::Manifest;
use crate::error::Result;
use crate::heightfield::check_pixel_size_mm;
use crate::staging::{refuse_existing, write_bytes, write_json};

/// The name of a calibration's details when no other is given.
pub const CALIBRATION_FILE: &str = "calibration.json";

/// A device profile a calibration writes: where, and what it states beyond the lights.
#[derive(Debug, Clone, Copy)]
pub struct ProfileOutput<'a> {
    /// The profile file to write (`profile.json`, format `microtexture-profile/1`).
    pub path: &'a Path,
    /// The device's pixel size, encoding and dark frame.
    pub device: &'a DeviceDescription,
}

/// What [`calibrate_lights_into`] found and wrote.
#[derive(Debug, Clone)]
pub struct LightsWritten {
    /// The chrome-ball images, one per light, in the order calibrated.
    pub images: Vec<String>,
    /// The calibration.
    pub calibration: LightCalibration,
    /// The `calibration.json` written.
    pub calibration_file: PathBuf,
}

/// Distant lights from the chrome-ball images of `sphere_dir`
/// ([`calibrate_lights_in_folder`], with the silhouette `mask` if given) into `calibration_file`
/// (default: `calibration.json` in `sphere_dir`) and, if asked, a device profile of those lights.
pub fn calibrate_lights_into(
    sphere_dir: &Path,
    mask: Option<&Path>,
    calibration_file: Option<&Path>,
    profile: Option<ProfileOutput<'_>>,
    replace: bool,
) -> Result<LightsWritten> {
    let calibration_file =
        calibration_file.map_or_else(|| sphere_dir.join(CALIBRATION_FILE), Path::to_owned);
    refuse_existing(&calibration_file, replace)?;
    if let Some(profile) = profile {
        refuse_existing(profile.path, replace)?;
        check_pixel_size_mm(profile.device.pixel_size_mm)?;
    }
    let (images, calibration) = calibrate_lights_in_folder(sphere_dir, mask)?;
    let manifest = profile
        .map(|p| {
            p.device
                .profile(p.path, calibration.light_model(), images.clone())
        })
        .transpose()?;
    write_json(&calibration_file, &calibration.to_json(&images))?;
    if let (Some(profile), Some(manifest)) = (profile, &manifest) {
        write_profile(profile.path, manifest)?;
    }
    Ok(LightsWritten {
        images,
        calibration,
        calibration_file,
    })
}

/// What [`calibrate_ring_into`] found and wrote.
#[derive(Debug, Clone)]
pub struct RingWritten {
    /// The LED images, one per LED, as named in every chrome-ball folder.
    pub images: Vec<String>,
    /// The light calibration of each chrome-ball folder.
    pub balls: Vec<LightCalibration>,
    /// Each chrome-ball folder's silhouette mask, where it has one.
    pub masks: Vec<Option<PathBuf>>,
    /// The LED positions.
    pub ring: RingCalibration,
    /// The `calibration.json` written.
    pub calibration_file: PathBuf,
}

/// Near-field LED positions from chrome balls of diameter `ball_diameter_mm` at two or more
/// places ([`calibrate_ring_in_folders`]) into the device profile `profile` (`point_lights`) and
/// the details into `calibration_file` (default: `calibration.json` beside the profile).
pub fn calibrate_ring_into(
    sphere_dirs: &[&Path],
    ball_diameter_mm: f64,
    profile: ProfileOutput<'_>,
    calibration_file: Option<&Path>,
    replace: bool,
) -> Result<RingWritten> {
    let calibration_file = calibration_file.map_or_else(
        || {
            profile
                .path
                .parent()
                .unwrap_or(Path::new("."))
                .join(CALIBRATION_FILE)
        },
        Path::to_owned,
    );
    refuse_existing(profile.path, replace)?;
    refuse_existing(&calibration_file, replace)?;
    let pixel_size_mm = check_pixel_size_mm(profile.device.pixel_size_mm)?;
    let RingFolders {
        images,
        masks,
        balls,
        ring,
    } = calibrate_ring_in_folders(sphere_dirs, pixel_size_mm, ball_diameter_mm)?;
    let manifest = profile
        .device
        .profile(profile.path, ring.light_model(), images.clone())?;
    write_json(&calibration_file, &ring.to_json(&images, &balls, &masks))?;
    write_profile(profile.path, &manifest)?;
    Ok(RingWritten {
        images,
        balls,
        masks,
        ring,
        calibration_file,
    })
}

/// Where [`calibrate_flat_into`] writes the profile with its flat field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProfileDestination<'a> {
    /// Rewrite the profile the flat field was fitted with.
    InPlace,
    /// A new profile file (an existing one is replaced only with `replace`).
    File(&'a Path),
}

/// What [`calibrate_flat_into`] fitted and wrote.
#[derive(Debug, Clone)]
pub struct FlatWritten {
    /// The profile with its flat field.
    pub profile: Manifest,
    /// Per LED, the RMS residual of the fit relative to the gain, percent.
    pub residual_percent: Vec<f64>,
    /// Non-fatal findings about the profile read (ignored fields).
    pub warnings: Vec<String>,
    /// The profile file written.
    pub profile_file: PathBuf,
}

/// The flat field of total degree `degree` ([`profile_with_flat_field`]) fitted to the white-card
/// images in `white_dir`, taken with the device of the profile `profile`, written to
/// `destination`.
pub fn calibrate_flat_into(
    white_dir: &Path,
    profile: &Path,
    degree: usize,
    destination: ProfileDestination<'_>,
    replace: bool,
) -> Result<FlatWritten> {
    let profile_file = match destination {
        ProfileDestination::InPlace => profile.to_owned(),
        ProfileDestination::File(path) => {
            refuse_existing(path, replace)?;
            path.to_owned()
        }
    };
    let (manifest, warnings) = Manifest::read_profile(profile)?;
    let (manifest, residual_percent) = profile_with_flat_field(&manifest, white_dir, degree)?;
    write_profile(&profile_file, &manifest)?;
    Ok(FlatWritten {
        profile: manifest,
        residual_percent,
        warnings,
        profile_file,
    })
}

fn write_profile(path: &Path, profile: &Manifest) -> Result<()> {
    write_bytes(path, profile.to_profile_json().as_bytes())
}
