//! Cameras as the scan sees them: a source of 8-bit RGB frames ([`Camera`]). Two
//! implementations: the USB microscope through nokhwa (cargo feature `camera`:
//! [`native::NativeCamera`], V4L2 / Media Foundation / AVFoundation), and
//! [`SimulatedCamera`], whose frame is the [`crate::synth`] rendering of a known surface under
//! whichever LEDs a [`crate::device::SimulatedRing`] has on — with sensor noise, an exposure
//! lag (frames right after an LED change still show the old lighting, as a rolling exposure
//! does) and faults — so a whole scan is checked against ground truth without hardware.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::capture::{linear_to_srgb, Frame, Samples};
use crate::device::Rgb;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::lights::LightModel;
use crate::synth::{self, Rng, SurfaceSample};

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

/// Linear levels of the sRGB encoding table: fine enough that the steepest part of the curve
/// (near black) moves less than 0.1 of an 8-bit code per level.
const SRGB_LEVELS: usize = 1 << 15;

/// How a [`SimulatedCamera`] misbehaves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CameraFault {
    None,
    /// Frames stop coming after this many.
    TimeoutAfter(usize),
    /// The resolution halves after this many frames (a driver renegotiating).
    ResolutionChangeAfter(usize),
}

/// The simulated microscope: see the module doc.
pub struct SimulatedCamera {
    leds: Arc<Mutex<Vec<Rgb>>>,
    /// Linear RGB image of each LED at full brightness, without noise.
    lit: Vec<Grid<[f32; 3]>>,
    ambient: f32,
    noise_sigma: f32,
    rng: Rng,
    /// LED states at the last grabs; a frame shows the state `lag_frames` grabs ago.
    history: VecDeque<Vec<Rgb>>,
    lag_frames: usize,
    /// Time each frame takes to expose (slept), like a real camera's frame interval.
    exposure: Duration,
    fault: CameraFault,
    frames: usize,
    /// 8-bit sRGB code of linear level `i / (SRGB_LEVELS − 1)`.
    srgb8: Vec<u8>,
    /// Time spent inside [`Camera::grab`] (exposure waits and rendering): the camera's share of
    /// a scan.
    pub busy: Duration,
}

/// Settings of a [`SimulatedCamera`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulatedCameraOptions {
    /// Constant stray light, linear units.
    pub ambient: f32,
    pub noise_sigma: f32,
    pub lag_frames: usize,
    pub exposure: Duration,
    pub fault: CameraFault,
    pub seed: u64,
}

impl Default for SimulatedCameraOptions {
    /// Ambient 0.01, noise σ 0.002, one frame of lag, no exposure wait, no fault.
    fn default() -> Self {
        SimulatedCameraOptions {
            ambient: 0.01,
            noise_sigma: 0.002,
            lag_frames: 1,
            exposure: Duration::ZERO,
            fault: CameraFault::None,
            seed: 1,
        }
    }
}

impl SimulatedCamera {
    /// A camera looking at `sample` lit by the LEDs of `lights` (the device's true LEDs,
    /// rendered with `render`'s effects but without its noise), whose states `leds` holds.
    pub fn new(
        sample: &SurfaceSample,
        lights: &LightModel,
        render: &synth::RenderOptions,
        leds: Arc<Mutex<Vec<Rgb>>>,
        options: SimulatedCameraOptions,
    ) -> SimulatedCamera {
        let quiet = synth::RenderOptions {
            noise_sigma: 0.0,
            ambient: 0.0,
            ..*render
        };
        SimulatedCamera {
            leds,
            lit: synth::render(sample, lights, &quiet),
            ambient: options.ambient,
            noise_sigma: options.noise_sigma,
            rng: Rng::new(options.seed),
            history: VecDeque::new(),
            lag_frames: options.lag_frames,
            exposure: options.exposure,
            fault: options.fault,
            frames: 0,
            srgb8: (0..SRGB_LEVELS)
                .map(|i| {
                    let linear = i as f32 / (SRGB_LEVELS - 1) as f32;
                    (linear_to_srgb(linear) * 255.0).round() as u8
                })
                .collect(),
            busy: Duration::ZERO,
        }
    }

    fn render(&mut self, state: &[Rgb], halve: bool) -> Frame {
        let (width, height) = (self.lit[0].width(), self.lit[0].height());
        let step = if halve { 2 } else { 1 };
        let (w, h) = (width / step, height / step);
        let on: Vec<(&Grid<[f32; 3]>, [f32; 3])> = self
            .lit
            .iter()
            .zip(state)
            .filter(|(_, colour)| **colour != [0; 3])
            .map(|(image, colour)| (image, colour.map(|c| f32::from(c) / 255.0)))
            .collect();
        let mut samples = Vec::with_capacity(w * h * 3);
        for row in 0..h {
            for col in 0..w {
                let mut pixel = [self.ambient; 3];
                for (image, scale) in &on {
                    let value = image.get(col * step, row * step);
                    for c in 0..3 {
                        pixel[c] += value[c] * scale[c];
                    }
                }
                for v in pixel {
                    let noisy = v + self.noise_sigma * self.rng.normal() as f32;
                    let level = (noisy.clamp(0.0, 1.0) * (SRGB_LEVELS - 1) as f32).round();
                    samples.push(self.srgb8[level as usize]);
                }
            }
        }
        Frame {
            width: w,
            height: h,
            channels: 3,
            samples: Samples::U8(samples),
        }
    }
}

impl SimulatedCamera {
    /// Frames delivered so far.
    pub fn frames_delivered(&self) -> usize {
        self.frames
    }
}

impl Camera for SimulatedCamera {
    fn name(&self) -> String {
        "simulated camera".into()
    }

    fn lock_settings(&mut self) -> Vec<String> {
        Vec::new()
    }

    fn grab(&mut self) -> Result<Frame> {
        let start = Instant::now();
        self.frames += 1;
        if let CameraFault::TimeoutAfter(n) = self.fault {
            if self.frames > n {
                self.busy += start.elapsed();
                return Err(Error::Device {
                    device: self.name(),
                    message: "no frame within the timeout".into(),
                });
            }
        }
        std::thread::sleep(self.exposure);
        self.history
            .push_back(self.leds.lock().expect("LED state").clone());
        while self.history.len() > self.lag_frames + 1 {
            self.history.pop_front();
        }
        let state = self.history.front().expect("one state").clone();
        let halve = matches!(self.fault, CameraFault::ResolutionChangeAfter(n) if self.frames > n);
        let frame = self.render(&state, halve);
        self.busy += start.elapsed();
        Ok(frame)
    }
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
        Err(Error::Device {
            device: format!("camera {selector}"),
            message: "this build has no camera support: rebuild with the cargo feature `camera` (see the README for its system packages), or scan simulated devices".into(),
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
