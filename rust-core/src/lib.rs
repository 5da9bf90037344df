//! microtexture: photometric-stereo scanning of surface micro-texture.
//!
//! A capture (one image per LED) is solved for per-pixel normals and albedo, the normal field is
//! integrated into a height field in millimetres, and the result — a [`Texture`] — becomes maps,
//! meshes and texture statistics.
//!
//! # Layers
//! Each module imports only from its own layer and the layers above it in this list (checked by
//! `tests/layers.rs`).
//! - **Foundation**: [`error`], [`grid`], [`color`] (sRGB, luminance, quantisation),
//!   [`progress`] (progress, cancellation, timings), [`staging`] (all-or-nothing output),
//!   [`input`] (regular files only), [`budget`] (the memory budget and estimates),
//!   [`stats`] (median, MAD), [`rng`] (seeded randomness), [`memory`] (the huge-page allocator), `rounding` (libm-free exact rounding), `radix` (linear-time f64 sorting), [`lights`] (the light model),
//!   [`transform`] (DCT, 2D FFT), [`periodic`] (periodic + smooth decomposition),
//!   [`heightfield`], [`fill`] (non-measured points filled by Laplace interpolation).
//! - **Texture**: [`texture`] — the currency every later stage consumes — with its specular
//!   maps ([`texture::reflectance`]) and [`texture::statistics`].
//! - **Capture contract**: [`capture`] — the manifest and its one validator
//!   ([`capture::manifest`]), image decoding ([`capture::frame`]), linearisation, the flat-field
//!   model.
//! - **Science**: [`calibrate`] (chrome ball, LED ring, flat-field fit), [`solve`] (photometric
//!   stereo, [`solve::robust`]), [`plausibility`] (impossible observations and normals),
//!   [`integrate`] (normal integration), [`analysis`] (ISO 25178 areal parameters, spectra, the
//!   haptic card and the thesis' statistics of a texture), [`remix`] (seamless tiles,
//!   synthesis, blending and metrology-steered textures, from Textures to Textures),
//!   [`registration`] (sub-pixel phase correlation of two height fields of one sample and the
//!   map of their difference), [`characteristics`] (the instrument's metrological
//!   characteristics of ISO 25178-600 and a scan's trusted waveband),
//!   [`reflectance`] (per-pixel diffuse colour, `F₀` and GGX
//!   roughness fitted after the solve, and their renderer).
//! - **Orchestration**: [`pipeline`] (capture → [`pipeline::Reconstruction`]).
//! - **Outputs**: [`formats`] (other instruments' topographies in and out: X3P, SDF, SUR, PLU,
//!   OPD), [`mesh`] (grid and adaptive meshes; OBJ, PLY, STL, 3MF), [`formats::maps`] (the one
//!   PNG/TIFF encoder), [`preview`], [`plots`] (an analysis's plots and haptic card, drawn with
//!   `plotters`), [`print`] (printable solids and their report), [`outputs`] (which files a run
//!   writes), [`export`] (any texture, with a
//!   reconstruction's diagnostics when it has them; an analysis with its plots), [`displace`] (a
//!   texture's relief on a design's mesh: OBJ, PLY and STL in and out).
//! - **Catalogue**: [`library`] (a material library of scans in SQLite: records, descriptors,
//!   similarity search with reasons, comparisons of scans of one sample over time and its
//!   parameter trend — over the analysis, the registration and the texture folders of export).
//! - **Devices**: [`device`] (the LED ring's protocol and driver, cameras), and [`scan`]
//!   (devices → capture folder) above them.
//! - Apart: [`sim`] (known surfaces, rendering, simulated devices — imported by production
//!   code only where [`scan`] opens simulated devices) and, behind the cargo feature
//!   `reference`, [`reference`] (DiLiGenT and bunny loaders, MAT and npy readers).
//!
//! Frame everywhere: x = image columns (right), y = image up, z = toward the camera; light
//! directions point from the surface to the light; heights are positive toward the camera, in mm.

#![deny(unreachable_pub)]
#![deny(missing_docs)]

pub mod analysis;
pub mod budget;
pub mod calibrate;
pub mod capture;
pub mod characteristics;
pub mod color;
pub mod device;
pub mod displace;
pub mod error;
pub mod export;
pub mod fill;
pub mod formats;
pub mod grid;
pub mod heightfield;
pub mod input;
pub mod integrate;
pub mod library;
pub mod lights;
pub mod memory;
pub mod mesh;
pub mod outputs;
pub mod periodic;
pub mod pipeline;
pub mod plausibility;
pub mod plots;
pub mod preview;
pub mod print;
pub mod progress;
pub(crate) mod radix;
#[cfg(feature = "reference")]
pub mod reference;
pub mod reflectance;
pub mod registration;
pub mod remix;
pub mod rng;
pub(crate) mod rounding;
pub mod scan;
pub mod sim;
pub mod solve;
pub mod staging;
pub(crate) mod stats;
pub mod texture;
mod transform;

/// The linear algebra of the public API (light directions and positions are `Vector3<f64>`).
pub use nalgebra;

pub use capture::{Capture, Manifest, ManifestFields};
pub use color::Encoding;
pub use error::{Error, Result};
pub use grid::Grid;
pub use heightfield::HeightField;
pub use lights::LightModel;
pub use pipeline::{reconstruct, ReconstructOptions, Reconstruction};
pub use progress::{NoProgress, Progress, Timings};
pub use texture::{Provenance, Texture};
