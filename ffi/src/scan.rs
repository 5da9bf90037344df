//! Scanning: `microtexture::scan::scan_devices` with C options — the LED ring and camera, or
//! simulated ones (with faults, for tests) — a progress callback and a cancel flag.

use std::ffi::{c_char, c_void};
use std::str::FromStr;
use std::sync::Arc;

use microtexture_core::capture::Manifest;
use microtexture_core::scan::{scan_devices, Devices, ScanSettings};
use microtexture_core::sim::camera::CameraFault;
use microtexture_core::sim::ring::RingFault;
use microtexture_core::sim::Surface;

use crate::c_enum::{checked_c_enum, CEnum};
use crate::capture::mt_capture;
use crate::handle::{self, Out};
use crate::shared::{caller_progress, mt_progress_callback};
use crate::status::{boundary, mt_status, Failure};

/// A fault of the simulated LED ring.
#[repr(u32)]
#[derive(Clone, Copy)]
pub enum mt_ring_fault {
    /// Speaks the protocol correctly.
    None = 0,
    /// Never answers.
    Silent = 1,
    /// Answers like another device (a GPS receiver).
    Foreign = 2,
    /// Answers with line noise.
    Garbled = 3,
    /// Answers `ERR` to every LED command.
    ErrorOnLed = 4,
    /// Disconnects after `simulated_fault_after` commands.
    VanishAfter = 5,
}
checked_c_enum!(
    mt_ring_fault,
    [None, Silent, Foreign, Garbled, ErrorOnLed, VanishAfter]
);

/// A fault of the simulated camera.
#[repr(u32)]
#[derive(Clone, Copy)]
pub enum mt_camera_fault {
    /// Delivers every frame.
    None = 0,
    /// Stops delivering after `simulated_fault_after` frames.
    TimeoutAfter = 1,
    /// Halves its resolution after `simulated_fault_after` frames.
    ResolutionChangeAfter = 2,
}
checked_c_enum!(mt_camera_fault, [None, TimeoutAfter, ResolutionChangeAfter]);

/// How and with what to scan; start from `mt_scan_options_default()`.
#[repr(C)]
pub struct mt_scan_options {
    /// Serial port of the LED ring (NUL-terminated UTF-8); NULL finds the port that answers the
    /// ring's handshake.
    pub ring_port: *const c_char,
    /// Camera index or a part of its name; NULL is camera 0. Real cameras need a library built
    /// with the cargo feature `camera`.
    pub camera: *const c_char,
    /// Requested camera resolution in pixels; 0 × 0 is the camera's highest.
    pub camera_width: u32,
    /// See `camera_width`.
    pub camera_height: u32,
    /// Frames always discarded after each LED change.
    pub settle_frames: u32,
    /// Further frames discarded at most while the image still changes (0: no check); a scan
    /// whose image does not settle fails with `MT_STATUS_DEVICE`.
    pub max_settle_frames: u32,
    /// Frames averaged into each image (1–257).
    pub average_frames: u32,
    /// Brightness of the lit LED, 1–255 (white).
    pub brightness: u32,
    /// 1: replace files of an existing capture folder; 0: fail with `MT_STATUS_OUTPUT_EXISTS`.
    pub replace: u8,
    /// NULL scans with the real devices. A synthetic surface name (`twill`, `sandpaper`, `fdm`,
    /// `jacquard`, `white-card`) scans simulated devices instead: a ring on a pseudo-terminal
    /// and a camera rendering that surface under the profile's lights (Unix only).
    pub simulate_surface: *const c_char,
    /// Image size of the simulated camera, pixels.
    pub simulated_width: u32,
    /// See `simulated_width`.
    pub simulated_height: u32,
    /// An `mt_ring_fault` of the simulated ring.
    pub simulated_ring_fault: u32,
    /// An `mt_camera_fault` of the simulated camera.
    pub simulated_camera_fault: u32,
    /// When the simulated fault strikes (commands or frames, see the faults).
    pub simulated_fault_after: u32,
}

/// The defaults: auto-detected ring, camera 0 at its highest resolution, 1 frame discarded and
/// up to 8 more until the image settles, 2 averaged frames, full white, no replacing, real devices (simulated: 640 × 480, no faults).
#[unsafe(no_mangle)]
pub extern "C" fn mt_scan_options_default() -> mt_scan_options {
    let settings = ScanSettings::default();
    mt_scan_options {
        ring_port: std::ptr::null(),
        camera: std::ptr::null(),
        camera_width: 0,
        camera_height: 0,
        settle_frames: settings.settle_frames as u32,
        max_settle_frames: settings.max_settle_frames as u32,
        average_frames: settings.average_frames as u32,
        brightness: 255,
        replace: 0,
        simulate_surface: std::ptr::null(),
        simulated_width: 640,
        simulated_height: 480,
        simulated_ring_fault: mt_ring_fault::None as u32,
        simulated_camera_fault: mt_camera_fault::None as u32,
        simulated_fault_after: 0,
    }
}

/// Scans a sample into the capture folder `out_folder` with the device profile `profile`
/// (`profile.json`, format `microtexture-profile/1`; both NUL-terminated UTF-8 paths): the dark
/// frame if the profile names one, then one image per LED, written atomically with its
/// `capture.json`. `progress` (may be NULL) is called before each image; `cancel` (may be NULL)
/// is polled between frames and stops the scan with `MT_STATUS_CANCELLED`. On any failure the
/// LEDs are switched off and no partial folder is left; `MT_STATUS_DEVICE` reports the ring or
/// camera at fault. On success `*out_capture` receives the scanned capture (ready for
/// `mt_reconstruct`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_scan(
    profile: *const c_char,
    out_folder: *const c_char,
    options: *const mt_scan_options,
    progress: mt_progress_callback,
    user_data: *mut c_void,
    cancel: *const i32,
    out_capture: *mut *mut mt_capture,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_capture, "out_capture")?;
        let profile = unsafe { handle::path(profile, "profile") }?;
        let folder = unsafe { handle::path(out_folder, "out_folder") }?;
        let options = unsafe { handle::input(options, "options") }?;
        let brightness = u8::try_from(options.brightness)
            .ok()
            .filter(|&b| b > 0)
            .ok_or_else(|| {
                Failure::invalid(format!(
                    "`options.brightness` is {}: expected 1 to 255",
                    options.brightness
                ))
            })?;
        let settings = ScanSettings {
            settle_frames: options.settle_frames as usize,
            max_settle_frames: options.max_settle_frames as usize,
            average_frames: options.average_frames as usize,
            colour: [brightness; 3],
            replace: handle::flag(options.replace, "options.replace")?,
        };
        let devices = match unsafe {
            handle::optional_text(options.simulate_surface, "options.simulate_surface")
        }? {
            Some(name) => {
                let after = options.simulated_fault_after as usize;
                Devices::Simulated {
                    surface: Surface::from_str(&name)?,
                    width: options.simulated_width as usize,
                    height: options.simulated_height as usize,
                    ring_fault: match mt_ring_fault::from_raw(
                        options.simulated_ring_fault,
                        "options.simulated_ring_fault",
                    )? {
                        mt_ring_fault::None => RingFault::None,
                        mt_ring_fault::Silent => RingFault::Silent,
                        mt_ring_fault::Foreign => RingFault::Foreign,
                        mt_ring_fault::Garbled => RingFault::Garbled,
                        mt_ring_fault::ErrorOnLed => RingFault::ErrorOnLed,
                        mt_ring_fault::VanishAfter => RingFault::VanishAfter(after),
                    },
                    camera_fault: match mt_camera_fault::from_raw(
                        options.simulated_camera_fault,
                        "options.simulated_camera_fault",
                    )? {
                        mt_camera_fault::None => CameraFault::None,
                        mt_camera_fault::TimeoutAfter => CameraFault::TimeoutAfter(after),
                        mt_camera_fault::ResolutionChangeAfter => {
                            CameraFault::ResolutionChangeAfter(after)
                        }
                    },
                }
            }
            None => Devices::Hardware {
                ring_port: unsafe {
                    handle::optional_text(options.ring_port, "options.ring_port")
                }?,
                camera: unsafe { handle::optional_text(options.camera, "options.camera") }?
                    .unwrap_or_else(|| "0".into()),
                resolution: (options.camera_width > 0 && options.camera_height > 0)
                    .then_some((options.camera_width, options.camera_height)),
            },
        };
        let mut report = caller_progress(progress, user_data, cancel)?;
        let (manifest, _) = Manifest::read_profile(&profile)?;
        let scan = scan_devices(&devices, &manifest, &settings, &folder, &mut report)?;
        out.write(handle::into_raw(Arc::new(scan.capture)));
        Ok(())
    })
}
