//! Cameras as the scan sees them: a source of 8-bit RGB frames ([`Camera`]), implemented for
//! the USB microscope through nokhwa (cargo feature `camera`: [`native::NativeCamera`], V4L2 /
//! Media Foundation / AVFoundation) and by the simulation ([`crate::sim::camera`]).

use crate::capture::Frame;
use crate::error::Result;

/// A source of frames.
pub trait Camera {
    /// A name for messages.
    fn name(&self) -> String;
    /// Fixes exposure, gain and white balance at their current values where the camera allows;
    /// returns what could not be locked (photometric stereo needs the same response in every
    /// image).
    fn lock_settings(&mut self) -> Vec<String>;
    /// The next frame: 8-bit RGB.
    fn grab(&mut self) -> Result<Frame>;
}

/// Opens camera `selector` (an index, or a part of its name) at about `resolution` (`None`: its
/// highest); an error naming the missing feature in a build without `camera`.
pub fn open(selector: &str, resolution: Option<(u32, u32)>) -> Result<Box<dyn Camera>> {
    #[cfg(feature = "camera")]
    {
        Ok(Box::new(native::NativeCamera::open(selector, resolution)?))
    }
    #[cfg(not(feature = "camera"))]
    {
        let _ = resolution;
        Err(crate::error::Error::Device {
            device: format!("camera {selector}"),
            message: "this build has no camera support: rebuild with the cargo feature `camera` (see docs/guide/hardware.md for its system packages), or scan simulated devices".into(),
        })
    }
}

/// Cameras this build can open, as `(index, name, modes)`; empty without the `camera` feature.
pub fn list_cameras() -> Result<Vec<(usize, String, Vec<String>)>> {
    #[cfg(feature = "camera")]
    {
        native::list()
    }
    #[cfg(not(feature = "camera"))]
    {
        Ok(Vec::new())
    }
}

/// The USB camera through nokhwa.
#[cfg(feature = "camera")]
pub mod native {
    use nokhwa::pixel_format::RgbFormat;
    use nokhwa::utils::{
        ApiBackend, CameraIndex, KnownCameraControl, KnownCameraControlFlag, RequestedFormat,
        RequestedFormatType, Resolution,
    };

    use super::Camera;
    use crate::capture::{Frame, Samples};
    use crate::error::{Error, Result};

    /// An opened camera streaming RGB frames.
    pub struct NativeCamera {
        camera: nokhwa::Camera,
        name: String,
    }

    fn error(device: &str, e: impl std::fmt::Display) -> Error {
        Error::Device {
            device: device.to_owned(),
            message: e.to_string(),
        }
    }

    impl NativeCamera {
        /// Opens camera `selector` (an index, or a name it contains) at the highest frame rate
        /// of the resolution closest to `resolution`, or the highest resolution.
        pub fn open(selector: &str, resolution: Option<(u32, u32)>) -> Result<NativeCamera> {
            let index = match selector.parse::<u32>() {
                Ok(i) => CameraIndex::Index(i),
                Err(_) => {
                    let cameras =
                        nokhwa::query(ApiBackend::Auto).map_err(|e| error("cameras", e))?;
                    cameras
                        .iter()
                        .find(|c| c.human_name().contains(selector))
                        .map(|c| c.index().clone())
                        .ok_or_else(|| error(selector, "no camera with this name"))?
                }
            };
            let requested = match resolution {
                Some((w, h)) => RequestedFormatType::HighestResolution(Resolution::new(w, h)),
                None => RequestedFormatType::AbsoluteHighestResolution,
            };
            let mut camera =
                nokhwa::Camera::new(index, RequestedFormat::new::<RgbFormat>(requested))
                    .map_err(|e| error(selector, e))?;
            camera.open_stream().map_err(|e| error(selector, e))?;
            let name = camera.info().human_name();
            Ok(NativeCamera { camera, name })
        }
    }

    impl Camera for NativeCamera {
        fn name(&self) -> String {
            self.name.clone()
        }

        fn lock_settings(&mut self) -> Vec<String> {
            let mut unlocked = Vec::new();
            for control in [
                KnownCameraControl::Exposure,
                KnownCameraControl::Gain,
                KnownCameraControl::WhiteBalance,
            ] {
                let locked = self.camera.camera_control(control).and_then(|current| {
                    if current.flag().contains(&KnownCameraControlFlag::Automatic) {
                        self.camera.set_camera_control(control, current.value())?;
                    }
                    self.camera.camera_control(control)
                });
                match locked {
                    Ok(c) if c.flag().contains(&KnownCameraControlFlag::Automatic) => {
                        unlocked.push(format!("{control:?} stays automatic"))
                    }
                    Ok(_) => {}
                    Err(e) => unlocked.push(format!("{control:?}: {e}")),
                }
            }
            unlocked
        }

        fn grab(&mut self) -> Result<Frame> {
            let buffer = self.camera.frame().map_err(|e| error(&self.name, e))?;
            let image = buffer
                .decode_image::<RgbFormat>()
                .map_err(|e| error(&self.name, e))?;
            Ok(Frame {
                width: image.width() as usize,
                height: image.height() as usize,
                channels: 3,
                samples: Samples::U8(image.into_raw()),
            })
        }
    }

    pub(super) fn list() -> Result<Vec<(usize, String, Vec<String>)>> {
        let cameras = nokhwa::query(ApiBackend::Auto).map_err(|e| error("cameras", e))?;
        Ok(cameras
            .iter()
            .enumerate()
            .map(|(i, info)| {
                let modes = nokhwa::Camera::new(
                    info.index().clone(),
                    RequestedFormat::new::<RgbFormat>(RequestedFormatType::None),
                )
                .and_then(|mut c| c.compatible_camera_formats())
                .map(|formats| formats.iter().map(|f| f.to_string()).collect())
                .unwrap_or_default();
                (i, info.human_name(), modes)
            })
            .collect())
    }
}
