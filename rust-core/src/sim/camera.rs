//! A simulated camera: its frame is the rendering ([`crate::sim::render`]) of a known surface
//! under whichever LEDs a simulated ring ([`crate::sim::ring::SimulatedRing`]) has on — with
//! sensor noise, an exposure lag (frames right after an LED change still show the old
//! lighting, as a rolling exposure does) and faults — so a whole scan is checked against ground
//! truth without hardware.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::capture::flat_field::FlatField;
use crate::capture::{Frame, Samples};
use crate::color::Encoding;
use crate::device::camera::Camera;
use crate::device::ring::Rgb;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::lights::LightModel;
use crate::rng::Rng;
use crate::sim::render::{self, RenderOptions};
use crate::texture::Texture;

/// Linear levels of the sRGB encoding table: fine enough that the steepest part of the curve
/// (near black) moves less than 0.1 of an 8-bit code per level.
const SRGB_LEVELS: usize = 1 << 15;

/// How a [`SimulatedCamera`] misbehaves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CameraFault {
    /// Delivers every frame.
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
    /// Standard deviation of sensor noise, linear units.
    pub noise_sigma: f32,
    /// Frames after an LED change that still show the previous lighting.
    pub lag_frames: usize,
    /// Time one frame takes.
    pub exposure: Duration,
    /// How the camera misbehaves.
    pub fault: CameraFault,
    /// Seed of the noise.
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
    /// rendered with `render`'s effects but without its noise), each image multiplied by its
    /// LED's gain in `led_gains` (a device whose brightness, lobe and vignetting are those a
    /// flat field states), whose states `leds` holds.
    pub fn new(
        sample: &Texture,
        lights: &LightModel,
        led_gains: Option<&FlatField>,
        render: &RenderOptions,
        leds: Arc<Mutex<Vec<Rgb>>>,
        options: SimulatedCameraOptions,
    ) -> SimulatedCamera {
        let quiet = RenderOptions {
            noise_sigma: 0.0,
            ambient: 0.0,
            ..*render
        };
        let mut lit = render::render(sample, lights, &quiet);
        if let Some(gains) = led_gains {
            for (k, image) in lit.iter_mut().enumerate() {
                let width = image.width();
                for (i, pixel) in image.as_mut_slice().iter_mut().enumerate() {
                    let gain = gains.gain(k, i % width, i / width) as f32;
                    pixel.iter_mut().for_each(|c| *c *= gain);
                }
            }
        }
        SimulatedCamera {
            leds,
            lit,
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
                    Encoding::Srgb.encode_u8(linear)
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
