//! microtexture: photometric-stereo scanning of surface micro-texture.
//!
//! A capture (one image per LED, see [`capture`]) is solved for per-pixel normals and albedo
//! ([`solve`]), the normal field is integrated into a height field in millimetres
//! ([`integrate`], [`heightfield`]), and the results become maps, meshes ([`mesh`]) and texture
//! statistics ([`analyze`]). [`synth`] renders captures of known surfaces for tests and samples;
//! [`pipeline`] runs the whole chain with progress reporting and cancellation.
//!
//! Frame everywhere: x = image columns (right), y = image up, z = toward the camera; light
//! directions point from the surface to the light; heights are positive toward the camera, in mm.

#![deny(unreachable_pub)]

pub mod analyze;
pub mod atomic;
pub mod calibrate;
pub mod camera;
pub mod capture;
pub mod device;
pub mod error;
pub mod export;
pub mod flatfield;
pub mod grid;
pub mod heightfield;
pub mod integrate;
pub mod lights;
pub mod maps;
pub mod matfile;
pub mod mesh;
pub mod npy;
pub mod pipeline;
pub mod reference;
mod robust;
pub mod scan;
pub mod solve;
pub mod synth;
mod transform;

pub use error::{Error, Result};
pub use grid::Grid;
