//! Parametric remixing: new [`Texture`]s made from scanned ones — seamless tiles ([`tile`]),
//! synthesis to any size by random-phase noise ([`random_phase`], Galerne, Gousseau & Morel
//! 2011), image quilting ([`quilting`], Efros & Freeman 2001) and by-example noise
//! ([`by_example`], Heitz & Neyret 2018), blends of two scans ([`blend`]) and textures steered to
//! target ISO 25178 values ([`steer`]).
//!
//! Every method works on height (mm) and linear RGB albedo together, on the source's pixel grid
//! (the output has the source's pixel size); the output's normals are recomputed from its
//! height at that pixel size ([`crate::heightfield::HeightField::normals`]), so height, normals
//! and albedo stay one surface. Randomised methods are deterministic in their seed
//! ([`crate::rng`]). Each result's [`crate::texture::Provenance`] names the method, the source
//! folders, the seed and the parameters (units in the names), and every exporter, mesher and
//! analyser accepts the result as it accepts a scan.

pub mod blend;
pub mod by_example;
pub mod histogram;
pub mod quilting;
pub mod random_phase;
pub mod steer;
pub mod structure;
pub mod tile;

use std::str::FromStr;

use serde_json::Value;

use crate::analysis::filter::{remove_form, Form};
use crate::error::{reserve_working_memory, Error, Result};
use crate::grid::Grid;
use crate::heightfield::{Edges, HeightField};
use crate::texture::{Provenance, Texture};

use by_example::ByExampleNoise;
use quilting::{quilt, QuiltOptions};
use random_phase::random_phase;

/// Most pixels of one remixed texture held whole (64 Mpx: 1.1 GB of f64 working planes); larger
/// by-example fields are evaluated by region ([`by_example::ByExampleNoise::evaluate`]).
pub const MAX_OUTPUT_PIXELS: usize = 64 << 20;

/// Fewest pixels per side of a source or an output (the spectra and the normals need a few).
pub const MIN_SIDE_PX: usize = 8;

/// A texture's height (mm) and linear RGB albedo as f64 planes, row-major: the working form of
/// every method. Channel 0 is the height, 1..=3 the albedo's red, green and blue.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Planes {
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) pixel_size_mm: f64,
    pub(crate) channels: [Vec<f64>; 4],
}

impl Planes {
    pub(crate) fn of(texture: &Texture) -> Planes {
        let (width, height) = texture.size();
        let albedo = texture.albedo().as_slice();
        let colour = |c: usize| albedo.iter().map(|a| a[c] as f64).collect();
        Planes {
            width,
            height,
            pixel_size_mm: texture.pixel_size_mm(),
            channels: [
                texture
                    .height_field()
                    .heights_mm
                    .as_slice()
                    .iter()
                    .map(|&z| z as f64)
                    .collect(),
                colour(0),
                colour(1),
                colour(2),
            ],
        }
    }

    /// [`Planes::of`] with the height levelled (the least-squares plane removed, the default
    /// F-operator of [`crate::analysis`]): a synthesis repeats the texture, not its tilt.
    pub(crate) fn levelled(texture: &Texture) -> Result<Planes> {
        let mut planes = Planes::of(texture);
        planes.channels[0] = remove_form(texture.height_field(), Form::Plane)?;
        Ok(planes)
    }

    /// Zeroed planes of `(width, height)`.
    pub(crate) fn zeroed((width, height): (usize, usize), pixel_size_mm: f64) -> Planes {
        Planes {
            width,
            height,
            pixel_size_mm,
            channels: std::array::from_fn(|_| vec![0.0; width * height]),
        }
    }

    pub(crate) fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// The `size` window whose top-left pixel is `origin`.
    pub(crate) fn crop(&self, (col0, row0): (usize, usize), (w, h): (usize, usize)) -> Planes {
        assert!(
            col0 + w <= self.width && row0 + h <= self.height,
            "crop inside"
        );
        let channels = std::array::from_fn(|c| {
            (row0..row0 + h)
                .flat_map(|r| {
                    let start = r * self.width + col0;
                    self.channels[c][start..start + w].iter().copied()
                })
                .collect()
        });
        Planes {
            width: w,
            height: h,
            pixel_size_mm: self.pixel_size_mm,
            channels,
        }
    }

    /// The centred window of `size`.
    pub(crate) fn centred_crop(&self, size: (usize, usize)) -> Planes {
        self.crop(
            ((self.width - size.0) / 2, (self.height - size.1) / 2),
            size,
        )
    }

    /// The texture of these planes: albedo clamped at 0 (a reflectance), normals from the
    /// height with `edges`.
    pub(crate) fn into_texture(self, edges: Edges, provenance: Provenance) -> Result<Texture> {
        let normals = self.height_field().normals(edges);
        self.into_texture_with_normals(normals, provenance)
    }

    /// The height channel as a height field.
    pub(crate) fn height_field(&self) -> HeightField {
        let (w, h) = self.size();
        HeightField::square(
            Grid::from_vec(w, h, self.channels[0].iter().map(|&z| z as f32).collect())
                .expect("one height per pixel"),
            self.pixel_size_mm,
        )
    }

    /// [`Planes::into_texture`] with normals computed elsewhere.
    pub(crate) fn into_texture_with_normals(
        self,
        normals: Grid<[f32; 3]>,
        provenance: Provenance,
    ) -> Result<Texture> {
        let (w, h) = self.size();
        let height = self.height_field();
        let [_, red, green, blue] = self.channels;
        let albedo = (0..w * h)
            .map(|i| [red[i], green[i], blue[i]].map(|v| v.max(0.0) as f32))
            .collect();
        Texture::new(
            height,
            normals,
            Grid::from_vec(w, h, albedo).expect("one albedo per pixel"),
            provenance,
        )
    }
}

/// How [`grow`] synthesises a larger texture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GrowMethod {
    /// Chosen by the source's measured structure ([`structure::choose_grow_method`]): quilting
    /// for a repeat or cells that random phase would lose, random phase for a Gaussian-like
    /// source. The default.
    #[default]
    Auto,
    /// [`random_phase`]: keeps the spectrum (and so the autocorrelation), seamless, but makes
    /// the heights Gaussian: right for fine stochastic finishes (bead-blasted, sanded), wrong
    /// for grains, pebbles and cells, which it turns into noise.
    RandomPhase,
    /// [`quilting`]: copies blocks of the source along minimum-error cuts: keeps cells, yarns
    /// and repeats whole; seams are cut where the blocks agree.
    Quilting,
    /// [`by_example`]: blends jittered cells of the source, evaluated pixel by pixel at any
    /// size (by region beyond what a texture holds whole); keeps local structure, softens it
    /// where cells overlap.
    ByExample,
}

impl GrowMethod {
    /// The name in options and reports (`auto`, `random-phase`, `quilting`, `by-example`).
    pub fn as_str(self) -> &'static str {
        match self {
            GrowMethod::Auto => "auto",
            GrowMethod::RandomPhase => "random-phase",
            GrowMethod::Quilting => "quilting",
            GrowMethod::ByExample => "by-example",
        }
    }
}

/// A texture of `size_mm` grown from `texture` by `method` ([`GrowMethod::Auto`] resolved by
/// [`structure::choose_grow_method`], its choice and numbers in the provenance's `auto`),
/// deterministic in `seed`. `patch_mm` is the quilting block's or the by-example cell's side
/// (default: each method's own, from the source's size; random-phase has none and refuses one).
/// Errors name `size_mm` or `patch_mm`.
pub fn grow(
    texture: &Texture,
    size_mm: SizeMm,
    method: GrowMethod,
    seed: u64,
    patch_mm: Option<f64>,
) -> Result<Texture> {
    let d = texture.pixel_size_mm();
    let size = size_mm.pixels(d)?;
    let (method, auto) = match method {
        GrowMethod::Auto => {
            check_source("source", texture)?;
            let (chosen, why) = structure::choose_grow_method(texture, seed)?;
            (chosen, Some(why))
        }
        method => (method, None),
    };
    if let Some(mm) = patch_mm {
        if method == GrowMethod::RandomPhase {
            let why = match auto {
                Some(_) => " (the automatic choice for this Gaussian-like source); name quilting or by-example to use a patch",
                None => "",
            };
            return Err(Error::parameter(
                "patch_mm",
                format!("random-phase synthesis has no patch: it uses the whole source{why}"),
            ));
        }
        if !(mm.is_finite() && mm > 0.0) {
            return Err(Error::parameter(
                "patch_mm",
                format!("{mm} mm; expected a positive side in mm"),
            ));
        }
    }
    let mut grown = match method {
        GrowMethod::Auto => unreachable!("auto is resolved above"),
        GrowMethod::RandomPhase => random_phase(texture, size, seed),
        GrowMethod::Quilting => {
            let options = match patch_mm {
                Some(mm) => QuiltOptions::with_block((mm / d).round() as usize),
                None => QuiltOptions::for_source(texture),
            };
            quilt(texture, size, options, seed)
        }
        GrowMethod::ByExample => {
            ByExampleNoise::new(texture, patch_mm, seed)?.evaluate((0, 0), size)
        }
    }?;
    if let (Some(why), Value::Object(parameters)) = (auto, &mut grown.provenance_mut().parameters) {
        parameters.insert("auto".into(), why);
    }
    Ok(grown)
}

/// An output size in mm, written `WIDTHxHEIGHT` (e.g. `20x20`, `12.5x8`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SizeMm {
    /// Along x (columns), mm.
    pub width_mm: f64,
    /// Along y (rows), mm.
    pub height_mm: f64,
}

impl FromStr for SizeMm {
    type Err = String;

    fn from_str(text: &str) -> std::result::Result<SizeMm, String> {
        let expected = || format!("`{text}`: expected WIDTHxHEIGHT in mm, e.g. 20x20");
        let (w, h) = text.split_once(['x', 'X']).ok_or_else(expected)?;
        let parse = |v: &str| v.trim().parse::<f64>().map_err(|_| expected());
        Ok(SizeMm {
            width_mm: parse(w)?,
            height_mm: parse(h)?,
        })
    }
}

impl SizeMm {
    /// Pixels of this size at `pixel_size_mm` (rounded), checked against [`MIN_SIDE_PX`] and
    /// [`MAX_OUTPUT_PIXELS`]; errors name `size_mm`.
    pub fn pixels(&self, pixel_size_mm: f64) -> Result<(usize, usize)> {
        let side = |mm: f64| -> Result<usize> {
            let px = (mm / pixel_size_mm).round();
            if !(mm.is_finite() && px >= MIN_SIDE_PX as f64) {
                return Err(Error::parameter(
                    "size_mm",
                    format!(
                        "{}×{} mm is under {MIN_SIDE_PX} pixels of {pixel_size_mm} mm on a side",
                        self.width_mm, self.height_mm
                    ),
                ));
            }
            Ok(px.min(usize::MAX as f64 / 2.0) as usize)
        };
        let size = (side(self.width_mm)?, side(self.height_mm)?);
        check_output_pixels("size_mm", size)?;
        Ok(size)
    }
}

/// Refuses an output of more than [`MAX_OUTPUT_PIXELS`] and reserves its working planes.
pub(crate) fn check_output_pixels(name: &'static str, (w, h): (usize, usize)) -> Result<()> {
    let pixels = w.saturating_mul(h);
    if pixels > MAX_OUTPUT_PIXELS {
        return Err(Error::parameter(
            name,
            format!(
                "{w}×{h} px is over the {} Mpx a texture holds whole; evaluate a larger \
                 by-example field by region",
                MAX_OUTPUT_PIXELS >> 20
            ),
        ));
    }
    // Four f64 planes and two f64 spectra of the output at once, about.
    reserve_working_memory("remix working planes", pixels.saturating_mul(6 * 8))
}

/// Refuses a source smaller than [`MIN_SIDE_PX`] on a side, with non-square pixels or with
/// non-measured points (another instrument's file: the syntheses work on square pixels of one
/// size and need every height; [`Texture::filled`] fills the points first); `name` says which
/// input.
pub(crate) fn check_source(name: &'static str, texture: &Texture) -> Result<()> {
    texture.require_square("remixing")?;
    texture.require_measured("remixing")?;
    let (w, h) = texture.size();
    if w < MIN_SIDE_PX || h < MIN_SIDE_PX {
        return Err(Error::parameter(
            name,
            format!("is {w}×{h} px; a source needs at least {MIN_SIDE_PX} px on a side"),
        ));
    }
    Ok(())
}

/// The provenance of a texture remixed from `sources` by `method` with `parameters`.
pub(crate) fn provenance(method: &str, sources: &[&Texture], parameters: Value) -> Provenance {
    let mut provenance = Provenance::new(method);
    provenance.sources = sources
        .iter()
        .flat_map(|t| t.provenance().sources.iter().cloned())
        .collect();
    provenance.parameters = parameters;
    provenance
}

/// Mean and variance of `values`.
pub(crate) fn mean_variance(values: &[f64]) -> (f64, f64) {
    let n = values.len().max(1) as f64;
    let mean = values.iter().sum::<f64>() / n;
    let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    (mean, variance)
}
