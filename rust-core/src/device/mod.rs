//! The scanner's devices: the LED ring over a serial port ([`ring`]) and the camera
//! ([`camera`]). Their simulated counterparts live in [`crate::sim`].

pub mod camera;
pub mod ring;

pub use camera::Camera;
pub use ring::{LedRing, PortInfo, Rgb};
