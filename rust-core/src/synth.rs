//! Synthetic captures of known surfaces, for tests and samples.
//!
//! Four analytic micro-textures ([`Surface`]) give a height `h(x, y)` in mm with its exact
//! gradient, so the ground-truth normal `n = (−∂h/∂x, −∂h/∂y, 1)/‖·‖` carries no discretisation
//! error, and a linear RGB albedo. [`sample_surface`] evaluates them at the pixel centres of
//! [`crate::lights::SamplePlane`]; [`render`] lights the sample with the models the solver
//! assumes, plus optional effects it does not model:
//!
//! * diffuse: Lambert, `ρ · max(0, s·n)` with the irradiance vector `s = E·l` of
//!   [`crate::lights`] — distant lights, or isotropic point LEDs with inverse-square falloff
//!   normalised to 1 at the image centre, here evaluated at the true 3D surface point
//!   `(x, y, h)` rather than on the plane `z = 0`;
//! * specular (optional): Blinn–Phong (Blinn 1977), white, `k_s · E · max(0, n·ĥ)^α` with the
//!   half vector `ĥ` of the light direction and the orthographic view direction `(0, 0, 1)`;
//! * cast shadows (optional): a ray marched over the sampled height field toward the light;
//! * constant ambient and additive Gaussian noise, in linear units.
//!
//! [`write_capture`] quantises the images (sRGB per IEC 61966-2-1, or linear; 8 or 16 bit) into a
//! capture folder of the [`crate::capture`] contract, with the ground truth as float TIFFs in
//! `ground_truth/`. Everything is deterministic in its seeds (SplitMix64, Box–Muller).

use std::f64::consts::{PI, TAU};
use std::fmt;
use std::fs;
use std::io::{self, Write};
use std::path::Path;
use std::str::FromStr;

use nalgebra::Vector3;
use rayon::prelude::*;

use crate::atomic::{self, Staging};
use crate::capture::{self, Encoding, Manifest, ManifestLights, MANIFEST_FILE};
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::heightfield::HeightField;
use crate::lights::{point_irradiance_at, LightModel, Ring, SamplePlane};
use crate::maps;

// ---------------------------------------------------------------------------------------------
// Randomness

const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 output function: a bijective 64-bit mix.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Hashes a sequence of words, order-sensitively.
fn hash(words: &[u64]) -> u64 {
    words
        .iter()
        .fold(GOLDEN, |h, &w| mix(h ^ mix(w.wrapping_add(GOLDEN))))
}

/// A hash mapped to `[-1, 1)`.
fn hash_signed(words: &[u64]) -> f64 {
    unit(hash(words)) * 2.0 - 1.0
}

fn unit(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A small deterministic generator (SplitMix64) with Box–Muller normal deviates.
#[derive(Debug, Clone)]
pub struct Rng {
    state: u64,
    spare_normal: Option<f64>,
}

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng {
            state: seed,
            spare_normal: None,
        }
    }

    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN);
        mix(self.state)
    }

    /// Uniform in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        unit(self.next_u64())
    }

    /// Uniform in `[low, high)`.
    pub fn uniform(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.next_f64()
    }

    /// Standard normal deviate (Box–Muller; the second deviate of each pair is kept).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        let radius = (-2.0 * (1.0 - self.next_f64()).ln()).sqrt(); // 1 − u ∈ (0, 1]
        let angle = TAU * self.next_f64();
        self.spare_normal = Some(radius * angle.sin());
        radius * angle.cos()
    }
}

// ---------------------------------------------------------------------------------------------
// Surfaces

/// A known micro-texture. Scales suit a ~9.6 × 7.2 mm field at 0.015 mm/px: heights of a few
/// hundredths of a mm, features of 0.2–1.5 mm, slopes below ~35°.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Surface {
    /// Woven 2/2 twill: rounded yarns of 0.5 mm pitch passing over two and under two, shifted
    /// by one yarn per row, so floats form diagonals. Khaki, warp and weft slightly different.
    Twill,
    /// Abrasive paper: a few hundred smooth elliptical grains of random size, height and
    /// orientation, jittered per 0.45 mm cell; non-periodic and without symmetry.
    Sandpaper,
    /// FDM print: rounded layer beads of 0.2 mm pitch with narrow grooves, tilted by ~2° and
    /// wobbling slowly across the part, bead height varying along the layer.
    FdmLayers,
    /// Jacquard: a fine plain weave (0.36 × 0.45 mm pitch) whose two yarn colours follow a
    /// figured lozenge motif unrelated to the relief.
    Jacquard,
    /// White card for flat-field calibration: flat, grey albedo 0.85 with ±2 % paper-fibre
    /// texture on a 0.04 mm scale.
    WhiteCard,
}

impl Surface {
    /// The micro-textures (every surface but the flat [`Surface::WhiteCard`]).
    pub const TEXTURES: [Surface; 4] = [
        Surface::Twill,
        Surface::Sandpaper,
        Surface::FdmLayers,
        Surface::Jacquard,
    ];
    pub const ALL: [Surface; 5] = [
        Surface::Twill,
        Surface::Sandpaper,
        Surface::FdmLayers,
        Surface::Jacquard,
        Surface::WhiteCard,
    ];

    /// The name used on command lines and in file names.
    pub fn as_str(self) -> &'static str {
        match self {
            Surface::Twill => "twill",
            Surface::Sandpaper => "sandpaper",
            Surface::FdmLayers => "fdm",
            Surface::Jacquard => "jacquard",
            Surface::WhiteCard => "white-card",
        }
    }
}

impl fmt::Display for Surface {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Surface {
    type Err = Error;

    fn from_str(s: &str) -> Result<Surface> {
        Surface::ALL
            .into_iter()
            .find(|surface| surface.as_str() == s)
            .ok_or_else(|| {
                Error::parameter(
                    "surface",
                    format!(
                        "unknown surface `{s}`: expected twill, sandpaper, fdm, jacquard or white-card"
                    ),
                )
            })
    }
}

/// One surface instance: the analytic height, gradient and albedo of a [`Surface`] for a seed.
#[derive(Debug, Clone)]
pub struct AnalyticSurface {
    surface: Surface,
    model: Model,
}

#[derive(Debug, Clone)]
enum Model {
    Weave(Weave),
    Sandpaper(Sandpaper),
    Fdm(Fdm),
    WhiteCard { seed: u64 },
}

impl AnalyticSurface {
    /// The instance of `surface` for `seed` (phases, offsets and grain layout depend on it).
    pub fn new(surface: Surface, seed: u64) -> AnalyticSurface {
        let mut rng = Rng::new(hash(&[seed, surface as u64]));
        let model = match surface {
            Surface::Twill => Model::Weave(Weave::twill(&mut rng)),
            Surface::Jacquard => Model::Weave(Weave::jacquard(&mut rng)),
            Surface::Sandpaper => Model::Sandpaper(Sandpaper {
                seed: rng.next_u64(),
            }),
            Surface::FdmLayers => Model::Fdm(Fdm::new(&mut rng)),
            Surface::WhiteCard => Model::WhiteCard {
                seed: rng.next_u64(),
            },
        };
        AnalyticSurface { surface, model }
    }

    pub fn surface(&self) -> Surface {
        self.surface
    }

    /// Height in mm at `(x_mm, y_mm)` and its exact gradient `[∂h/∂x, ∂h/∂y]`.
    pub fn height_gradient(&self, x_mm: f64, y_mm: f64) -> (f64, [f64; 2]) {
        match &self.model {
            Model::Weave(w) => {
                let (h, g, _) = w.evaluate(x_mm, y_mm, false);
                (h, g)
            }
            Model::Sandpaper(s) => {
                let (h, g, _) = s.evaluate(x_mm, y_mm);
                (h, g)
            }
            Model::Fdm(f) => f.height_gradient(x_mm, y_mm),
            Model::WhiteCard { .. } => (0.0, [0.0, 0.0]),
        }
    }

    /// Height in mm at `(x_mm, y_mm)`.
    pub fn height(&self, x_mm: f64, y_mm: f64) -> f64 {
        self.height_gradient(x_mm, y_mm).0
    }

    /// Unit normal at `(x_mm, y_mm)`.
    pub fn normal(&self, x_mm: f64, y_mm: f64) -> [f64; 3] {
        let (_, [hx, hy]) = self.height_gradient(x_mm, y_mm);
        let norm = (hx * hx + hy * hy + 1.0).sqrt();
        [-hx / norm, -hy / norm, 1.0 / norm]
    }

    /// Linear RGB albedo in [0, 1] at `(x_mm, y_mm)`.
    pub fn albedo(&self, x_mm: f64, y_mm: f64) -> [f64; 3] {
        match &self.model {
            Model::Weave(w) => w.evaluate(x_mm, y_mm, true).2,
            Model::Sandpaper(s) => s.evaluate(x_mm, y_mm).2,
            Model::Fdm(f) => f.albedo(x_mm, y_mm),
            Model::WhiteCard { seed } => {
                [WHITE_CARD_ALBEDO * (1.0 + 0.02 * value_noise(*seed, x_mm / 0.04, y_mm / 0.04)); 3]
            }
        }
    }
}

/// Woven cloth: every yarn is a parabolic ridge whose centreline undulates sinusoidally over and
/// under the crossing yarns; the cloth surface is a soft maximum (log-sum-exp) of the nearby
/// yarns, which is C∞, keeps the gradient analytic and rounds the valleys between yarns over a
/// few pixels. Warp yarns run along y (indexed by `u = x/pitch`), weft yarns along x.
#[derive(Debug, Clone)]
struct Weave {
    /// Warp spacing along x and weft spacing along y, mm.
    pitch_mm: [f64; 2],
    /// Warp `i` passes over weft `j` when `(j − i) mod repeat < float`.
    repeat: f64,
    float: f64,
    /// Height of the yarn crown above its centreline, warp and weft, mm.
    crown_mm: [f64; 2],
    /// Amplitude of the over/under undulation, mm.
    undulation_mm: f64,
    /// Log-sum-exp temperature, mm: the height scale over which yarns blend.
    softness_mm: f64,
    /// Relative per-yarn variation of crown height and colour.
    variation: f64,
    origin_mm: [f64; 2],
    seed: u64,
    colours: WeaveColours,
}

#[derive(Debug, Clone)]
enum WeaveColours {
    /// Warp and weft colours, varied per yarn.
    Yarns([[f64; 3]; 2]),
    /// Jacquard figure: ground and figure colours in lozenges of `period_mm`, independent of the
    /// relief.
    Motif {
        ground: [f64; 3],
        figure: [f64; 3],
        period_mm: f64,
        origin_mm: [f64; 2],
    },
}

impl Weave {
    fn twill(rng: &mut Rng) -> Weave {
        let pitch = 0.5;
        Weave {
            pitch_mm: [pitch, pitch],
            repeat: 4.0,
            float: 2.0,
            crown_mm: [0.030, 0.030],
            undulation_mm: 0.018,
            softness_mm: 0.006,
            variation: 0.08,
            origin_mm: [rng.uniform(0.0, 4.0 * pitch), rng.uniform(0.0, 4.0 * pitch)],
            seed: rng.next_u64(),
            colours: WeaveColours::Yarns([[0.42, 0.34, 0.20], [0.50, 0.43, 0.28]]),
        }
    }

    fn jacquard(rng: &mut Rng) -> Weave {
        let pitch = [0.36, 0.45];
        Weave {
            pitch_mm: pitch,
            repeat: 2.0,
            float: 1.0,
            crown_mm: [0.020, 0.026],
            undulation_mm: 0.012,
            softness_mm: 0.005,
            variation: 0.05,
            origin_mm: [
                rng.uniform(0.0, 2.0 * pitch[0]),
                rng.uniform(0.0, 2.0 * pitch[1]),
            ],
            seed: rng.next_u64(),
            colours: WeaveColours::Motif {
                ground: [0.45, 0.05, 0.06],
                figure: [0.70, 0.52, 0.16],
                period_mm: 2.2,
                origin_mm: [rng.uniform(0.0, 2.2), rng.uniform(0.0, 2.2)],
            },
        }
    }

    /// Height, gradient and (if `with_albedo`) albedo at `(x, y)`.
    fn evaluate(&self, x: f64, y: f64, with_albedo: bool) -> (f64, [f64; 2], [f64; 3]) {
        let [pu, pv] = self.pitch_mm;
        let u = (x - self.origin_mm[0]) / pu;
        let v = (y - self.origin_mm[1]) / pv;
        let wave = TAU / self.repeat;
        let a = self.undulation_mm;
        // Three nearest yarns of each family; farther ones lie ≥ 8 crowns lower, so their
        // weight e^(−ΔH/τ) is below 1e-15 and dropping them leaves no visible seam.
        let mut candidates = [(0.0, [0.0; 2], 0usize, 0i64); 6];
        for (slot, offset) in (-1i64..=1).enumerate() {
            let i = u.floor() as i64 + offset;
            let crown = self.crown_mm[0] * (1.0 + self.variation * self.yarn_noise(0, i));
            let d = u - i as f64 - 0.5;
            let phase = wave * (v - i as f64 - self.float / 2.0);
            let h = a * phase.cos() + crown * (1.0 - 4.0 * d * d);
            let gu = -8.0 * crown * d;
            let gv = -a * wave * phase.sin();
            candidates[slot] = (h, [gu / pu, gv / pv], 0, i);

            let j = v.floor() as i64 + offset;
            let crown = self.crown_mm[1] * (1.0 + self.variation * self.yarn_noise(1, j));
            let d = v - j as f64 - 0.5;
            // Weft j is over warp i exactly where warp i is under weft j.
            let phase = wave * (u - j as f64 - 1.0 + self.float / 2.0);
            let h = -a * phase.cos() + crown * (1.0 - 4.0 * d * d);
            let gu = a * wave * phase.sin();
            let gv = -8.0 * crown * d;
            candidates[3 + slot] = (h, [gu / pu, gv / pv], 1, j);
        }
        let top = candidates
            .iter()
            .map(|c| c.0)
            .fold(f64::NEG_INFINITY, f64::max);
        let tau = self.softness_mm;
        let (mut total, mut gx, mut gy) = (0.0, 0.0, 0.0);
        let mut yarn_albedo = [0.0; 3];
        for &(h, g, family, index) in &candidates {
            let weight = ((h - top) / tau).exp();
            total += weight;
            gx += weight * g[0];
            gy += weight * g[1];
            if with_albedo {
                if let WeaveColours::Yarns(colours) = &self.colours {
                    let shade =
                        1.0 + 0.75 * self.variation * self.yarn_noise(2 + family as u64, index);
                    for (c, out) in yarn_albedo.iter_mut().enumerate() {
                        *out += weight * colours[family][c] * shade;
                    }
                }
            }
        }
        let height = top + tau * total.ln();
        let albedo = match &self.colours {
            WeaveColours::Yarns(_) => yarn_albedo.map(|c| (c / total).clamp(0.0, 1.0)),
            WeaveColours::Motif {
                ground,
                figure,
                period_mm,
                origin_mm,
            } if with_albedo => {
                // Medallions on a 45° lattice: cos·cos of the diagonal coordinates.
                let p = (x - origin_mm[0]) / period_mm;
                let q = (y - origin_mm[1]) / period_mm;
                let m = (TAU * (p + q) / 2f64.sqrt()).cos() * (TAU * (p - q) / 2f64.sqrt()).cos();
                let t = smoothstep(0.21, 0.29, m);
                [0, 1, 2].map(|c| ground[c] + t * (figure[c] - ground[c]))
            }
            WeaveColours::Motif { .. } => [0.0; 3],
        };
        (height, [gx / total, gy / total], albedo)
    }

    fn yarn_noise(&self, family: u64, index: i64) -> f64 {
        hash_signed(&[self.seed, family, index as u64])
    }
}

const WHITE_CARD_ALBEDO: f64 = 0.85;

/// Bilinearly interpolated lattice noise in [−1, 1], lattice spacing 1.
fn value_noise(seed: u64, x: f64, y: f64) -> f64 {
    let (i, j) = (x.floor(), y.floor());
    let (fx, fy) = (x - i, y - j);
    let at =
        |di: f64, dj: f64| hash_signed(&[seed, (i + di) as i64 as u64, (j + dj) as i64 as u64]);
    let top = at(0.0, 0.0) + fx * (at(1.0, 0.0) - at(0.0, 0.0));
    let bottom = at(0.0, 1.0) + fx * (at(1.0, 1.0) - at(0.0, 1.0));
    top + fy * (bottom - top)
}

fn smoothstep(low: f64, high: f64, v: f64) -> f64 {
    let t = ((v - low) / (high - low)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Abrasive grains on a jittered grid: each 0.45 mm cell holds one or two elliptical bumps
/// `a·(1 − q)³` (q the squared elliptical radius, support ≤ one cell, C² at the rim), drawn from a
/// generator seeded by the cell, so the field is infinite, non-periodic and evaluated locally.
#[derive(Debug, Clone)]
struct Sandpaper {
    seed: u64,
}

const GRAIN_CELL_MM: f64 = 0.45;
const SANDPAPER_BASE: [f64; 3] = [0.30, 0.21, 0.13];

impl Sandpaper {
    fn evaluate(&self, x: f64, y: f64) -> (f64, [f64; 2], [f64; 3]) {
        let cx = (x / GRAIN_CELL_MM).floor() as i64;
        let cy = (y / GRAIN_CELL_MM).floor() as i64;
        let (mut h, mut gx, mut gy, mut tint) = (0.0, 0.0, 0.0, 0.0);
        // Grains reach at most one cell from their centre, so the 3 × 3 block covers all.
        for ix in cx - 1..=cx + 1 {
            for iy in cy - 1..=cy + 1 {
                let mut rng = Rng::new(hash(&[self.seed, ix as u64, iy as u64]));
                let grains = 1 + (rng.next_f64() < 0.5) as usize;
                for _ in 0..grains {
                    let centre_x = (ix as f64 + rng.next_f64()) * GRAIN_CELL_MM;
                    let centre_y = (iy as f64 + rng.next_f64()) * GRAIN_CELL_MM;
                    let major = rng.uniform(0.10, 0.35);
                    let minor = major * rng.uniform(0.55, 1.0);
                    let peak = major * rng.uniform(0.06, 0.20);
                    let (sin, cos) = rng.uniform(0.0, PI).sin_cos();
                    let grain_tint = rng.uniform(-0.2, 0.2);
                    let (dx, dy) = (x - centre_x, y - centre_y);
                    let along = (cos * dx + sin * dy) / major;
                    let across = (-sin * dx + cos * dy) / minor;
                    let q = along * along + across * across;
                    if q >= 1.0 {
                        continue;
                    }
                    let rim = 1.0 - q;
                    h += peak * rim * rim * rim;
                    tint += grain_tint * rim * rim * rim;
                    // ∇q = 2·(along/major·e₁ + across/minor·e₂)
                    let (qa, qc) = (2.0 * along / major, 2.0 * across / minor);
                    let slope = -3.0 * peak * rim * rim;
                    gx += slope * (qa * cos - qc * sin);
                    gy += slope * (qa * sin + qc * cos);
                }
            }
        }
        let albedo = SANDPAPER_BASE.map(|c| (c * (1.0 + tint)).clamp(0.0, 1.0));
        (h, [gx, gy], albedo)
    }
}

/// FDM layer lines: `h = a(s)·√(ε² + sin²(πφ))`, rounded beads with narrow grooves at integer
/// `φ = (t + w(s))/pitch + φ₀`, where `(s, t)` are coordinates along and across the layers (tilted
/// by `tilt`), `w` a slow two-tone wobble and `a` a slowly varying bead height.
#[derive(Debug, Clone)]
struct Fdm {
    pitch_mm: f64,
    /// `(sin, cos)` of the layer tilt.
    tilt: (f64, f64),
    bead_mm: f64,
    groove: f64,
    phase: f64,
    /// `(amplitude mm, wavenumber rad/mm, phase)` of the wobble terms and the bead-height
    /// modulation (relative amplitude).
    wobble: [(f64, f64, f64); 2],
    modulation: (f64, f64, f64),
    shade_phase: f64,
}

const FDM_BASE: [f64; 3] = [0.55, 0.10, 0.04];

impl Fdm {
    fn new(rng: &mut Rng) -> Fdm {
        Fdm {
            pitch_mm: 0.2,
            tilt: rng.uniform(1.5, 3.0).to_radians().sin_cos(),
            bead_mm: 0.03,
            groove: 0.3,
            phase: rng.next_f64(),
            wobble: [
                (0.025, TAU / 3.7, rng.uniform(0.0, TAU)),
                (0.010, TAU / 1.3, rng.uniform(0.0, TAU)),
            ],
            modulation: (0.15, TAU / 5.3, rng.uniform(0.0, TAU)),
            shade_phase: rng.uniform(0.0, TAU),
        }
    }

    /// Along- and across-layer coordinates.
    fn rotate(&self, x: f64, y: f64) -> (f64, f64) {
        let (sin, cos) = self.tilt;
        (cos * x + sin * y, -sin * x + cos * y)
    }

    /// Layer phase φ and ∂φ/∂s, ∂φ/∂t.
    fn layer_phase(&self, s: f64, t: f64) -> (f64, f64, f64) {
        let (mut w, mut dw) = (0.0, 0.0);
        for &(amplitude, k, phase) in &self.wobble {
            w += amplitude * (k * s + phase).sin();
            dw += amplitude * k * (k * s + phase).cos();
        }
        let p = self.pitch_mm;
        ((t + w) / p + self.phase, dw / p, 1.0 / p)
    }

    fn height_gradient(&self, x: f64, y: f64) -> (f64, [f64; 2]) {
        let (s, t) = self.rotate(x, y);
        let (phi, dphi_ds, dphi_dt) = self.layer_phase(s, t);
        let (m, k, phase) = self.modulation;
        let bead = self.bead_mm * (1.0 + m * (k * s + phase).sin());
        let dbead_ds = self.bead_mm * m * k * (k * s + phase).cos();
        let sin = (PI * phi).sin();
        let root = (self.groove * self.groove + sin * sin).sqrt();
        // d√(ε² + sin²πφ)/dφ = π·sin(2πφ) / (2√…)
        let droot = PI * (TAU * phi).sin() / (2.0 * root);
        let hs = dbead_ds * root + bead * droot * dphi_ds;
        let ht = bead * droot * dphi_dt;
        let (sn, cs) = self.tilt;
        (bead * root, [cs * hs - sn * ht, sn * hs + cs * ht])
    }

    fn albedo(&self, x: f64, y: f64) -> [f64; 3] {
        let (s, t) = self.rotate(x, y);
        let (phi, _, _) = self.layer_phase(s, t);
        let shade =
            1.0 + 0.05 * (TAU * phi / 6.3 + self.shade_phase).sin() + 0.03 * (TAU * s / 2.3).sin();
        FDM_BASE.map(|c| (c * shade).clamp(0.0, 1.0))
    }
}

/// A surface sampled at the pixel centres: ground truth for a capture.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceSample {
    /// Analytic heights in mm, shifted so their mean over the grid is 0: the surface rests on
    /// the sample plane z = 0 that the near-field light model assumes (see [`sample_surface`]).
    pub height: HeightField,
    /// Exact unit normals from the analytic gradient.
    pub normals: Grid<[f32; 3]>,
    /// Linear RGB albedo in [0, 1].
    pub albedo: Grid<[f32; 3]>,
}

impl SurfaceSample {
    pub fn width(&self) -> usize {
        self.height.width()
    }

    pub fn height(&self) -> usize {
        self.height.height()
    }

    /// The sample plane of the pixel grid.
    pub fn plane(&self) -> SamplePlane {
        SamplePlane {
            width: self.width(),
            height: self.height(),
            pixel_size_mm: self.height.pixel_size_mm,
        }
    }
}

/// Evaluates `surface` (instance `seed`) at the centres of a `width × height` grid of
/// `pixel_size_mm` pixels, centred on the optical axis as in [`SamplePlane`].
///
/// The heights are shifted to mean zero: a real sample sits on the plane its LEDs were
/// calibrated for. An offset δ from that plane is a model error of its own — with the 20 mm ring,
/// δ = 0.03 mm tilts the recovered normals radially by ≈ 0.07° at the field's corners, which
/// integrates to a dome of ≈ 5 µm over 9.6 mm.
pub fn sample_surface(
    surface: Surface,
    width: usize,
    height: usize,
    pixel_size_mm: f64,
    seed: u64,
) -> SurfaceSample {
    let analytic = AnalyticSurface::new(surface, seed);
    let plane = SamplePlane {
        width,
        height,
        pixel_size_mm,
    };
    type Truth = (f32, [f32; 3], [f32; 3]);
    let rows: Vec<Vec<Truth>> = (0..height)
        .into_par_iter()
        .map(|row| {
            (0..width)
                .map(|col| {
                    let (x, y) = plane.position_mm(col, row);
                    let (h, [hx, hy]) = analytic.height_gradient(x, y);
                    let norm = (hx * hx + hy * hy + 1.0).sqrt();
                    let normal = [-hx / norm, -hy / norm, 1.0 / norm].map(|c| c as f32);
                    (h as f32, normal, analytic.albedo(x, y).map(|c| c as f32))
                })
                .collect()
        })
        .collect();
    let cells = width * height;
    let (mut heights, mut normals, mut albedo) = (
        Vec::with_capacity(cells),
        Vec::with_capacity(cells),
        Vec::with_capacity(cells),
    );
    for (h, n, a) in rows.into_iter().flatten() {
        heights.push(h);
        normals.push(n);
        albedo.push(a);
    }
    fn grid<T>(width: usize, height: usize, data: Vec<T>) -> Grid<T> {
        Grid::from_vec(width, height, data).expect("one value per pixel")
    }
    let mean = heights.iter().map(|&h| h as f64).sum::<f64>() / cells.max(1) as f64;
    heights.iter_mut().for_each(|h| *h -= mean as f32);
    SurfaceSample {
        height: HeightField {
            heights_mm: grid(width, height, heights),
            pixel_size_mm,
        },
        normals: grid(width, height, normals),
        albedo: grid(width, height, albedo),
    }
}

// ---------------------------------------------------------------------------------------------
// Rendering

/// Blinn–Phong specular lobe: `strength · E · max(0, n·ĥ)^shininess`, white.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Specular {
    pub strength: f32,
    pub shininess: f32,
}

/// What [`render`] adds to the Lambertian image. The default is pure Lambert, noiseless.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RenderOptions {
    /// Zero the direct light where the surface hides the light (see [`render`]).
    pub cast_shadows: bool,
    pub specular: Option<Specular>,
    /// Standard deviation of additive Gaussian noise, linear units, per channel and pixel.
    pub noise_sigma: f32,
    /// Constant added to every image (and to the dark frame): stray light / black level.
    pub ambient: f32,
    /// Seed of the noise.
    pub seed: u64,
    /// LED brightness differences, emission lobe and vignetting (none by default).
    pub led_response: LedResponse,
}

/// What real LEDs and optics add to the light model — what a flat field
/// ([`crate::flatfield`]) corrects. The default adds nothing.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LedResponse {
    /// LED `k` shines `1 + gain_spread·u_k` times its nominal intensity, `u_k` uniform in
    /// `[−1, 1)` from `seed` and `k`.
    pub gain_spread: f64,
    /// Point LEDs emit `∝ cos^m θ`, θ from their axis (straight down, −z); 0 = isotropic.
    pub lobe_exponent: f64,
    /// The lens passes `1 − vignetting·(r / r_corner)²` of the light at distance r from the
    /// optical axis: `vignetting` is the loss at the image corners.
    pub vignetting: f64,
    pub seed: u64,
}

impl LedResponse {
    /// Brightness factor of LED `k`.
    pub fn gain(&self, k: usize) -> f64 {
        1.0 + self.gain_spread * hash_signed(&[self.seed, k as u64, 0x006C_6564])
    }

    /// Emission factor of a point LED at `position` toward `point`.
    fn lobe(&self, position: &Vector3<f64>, point: &Vector3<f64>) -> f64 {
        if self.lobe_exponent == 0.0 {
            return 1.0;
        }
        let to_point = point - position;
        (-to_point.z / to_point.norm())
            .max(0.0)
            .powf(self.lobe_exponent)
    }

    fn vignette(&self, plane: &SamplePlane, x: f64, y: f64) -> f64 {
        let corner = 0.5 * plane.pixel_size_mm * (plane.width as f64).hypot(plane.height as f64);
        1.0 - self.vignetting * (x * x + y * y) / (corner * corner)
    }

    fn validate(&self) -> Result<()> {
        let ok = (0.0..1.0).contains(&self.gain_spread)
            && self.lobe_exponent.is_finite()
            && self.lobe_exponent >= 0.0
            && (0.0..1.0).contains(&self.vignetting);
        if ok {
            Ok(())
        } else {
            Err(Error::parameter(
                "led response",
                format!(
                    "{self:?}: expected gain spread and vignetting in [0, 1), lobe exponent ≥ 0"
                ),
            ))
        }
    }
}

/// A mirror (chrome) ball resting on the sample plane, for light calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChromeBall {
    /// Where the ball touches the plane (its centre's x, y), mm.
    pub centre_mm: [f64; 2],
    pub diameter_mm: f64,
}

/// Radius of the emitting sphere a point LED is rendered as on a chrome ball, mm.
pub const LED_RADIUS_MM: f64 = 1.0;
/// Angular radius of a distant light seen in a chrome ball, degrees.
pub const DISTANT_LIGHT_RADIUS_DEG: f64 = 2.0;
/// Radiance of an LED seen in the mirror, before [`LedResponse::gain`]: near full scale, as a
/// calibration exposure should be (the brightest LEDs of a ±20 % spread clip a little).
const LED_RADIANCE: f64 = 0.9;
/// Mirror reflection of the dark surroundings.
const CHROME_DARK: f64 = 0.03;
/// Subsamples per pixel side on the ball (its rim and highlights are sharp).
const BALL_SUPERSAMPLING: usize = 4;

/// Renders one linear RGB image per light:
/// `I = ρ·max(0, s·n) + k_s·E·max(0, n·ĥ)^α + ambient + noise`, with `s = E·l` the irradiance
/// vector of [`crate::lights`] evaluated at the surface point `(x, y, h)`, the specular term only
/// where `n·l > 0`, and, with `cast_shadows`, both direct terms zero where a ray from the surface
/// point toward the light (the LED position, for point lights) passes under the bilinearly
/// interpolated height field. Rays leaving the field are taken as unoccluded. Values are not
/// clamped. Noise is deterministic in `options.seed`, independent of thread scheduling.
pub fn render(
    sample: &SurfaceSample,
    lights: &LightModel,
    options: &RenderOptions,
) -> Vec<Grid<[f32; 3]>> {
    render_scene(sample, None, lights, options)
}

/// [`render`] with a mirror ball resting on the sample. On the ball (supersampled
/// [`BALL_SUPERSAMPLING`]² per pixel) the orthographic view ray `(0, 0, −1)` reflects about the
/// sphere normal; it sees the LED when it passes within [`LED_RADIUS_MM`] of a point LED (or
/// within [`DISTANT_LIGHT_RADIUS_DEG`] of a distant light's direction), with radiance
/// `LED_RADIANCE · gain · lobe`, and dark surroundings otherwise. The ball's shadow on the
/// sample is not rendered.
pub fn render_chrome_ball(
    sample: &SurfaceSample,
    ball: &ChromeBall,
    lights: &LightModel,
    options: &RenderOptions,
) -> Vec<Grid<[f32; 3]>> {
    render_scene(sample, Some(ball), lights, options)
}

fn render_scene(
    sample: &SurfaceSample,
    ball: Option<&ChromeBall>,
    lights: &LightModel,
    options: &RenderOptions,
) -> Vec<Grid<[f32; 3]>> {
    let emitters: Vec<Emitter> = match lights {
        LightModel::Distant { directions } => {
            directions.iter().copied().map(Emitter::Distant).collect()
        }
        LightModel::Point {
            positions_mm,
            intensities,
        } => positions_mm
            .iter()
            .zip(intensities)
            .map(|(&position, &intensity)| Emitter::Point(position, intensity))
            .collect(),
    };
    let max_height = sample.height.range_mm().1 as f64;
    let response = &options.led_response;
    emitters
        .iter()
        .enumerate()
        .map(|(k, emitter)| {
            let gain = response.gain(k);
            render_image(sample, options, k as u64, |col, row, x, y| {
                let (diffuse, specular) =
                    direct_light(sample, emitter, options, max_height, col, row, x, y);
                let lobe = match emitter {
                    Emitter::Distant(_) => 1.0,
                    Emitter::Point(position, _) => {
                        let z = *sample.height.heights_mm.get(col, row) as f64;
                        response.lobe(position, &Vector3::new(x, y, z))
                    }
                };
                let (diffuse, specular) = (gain * lobe * diffuse, gain * lobe * specular);
                match ball {
                    None => (diffuse, specular),
                    Some(ball) => {
                        let pixel = sample.height.pixel_size_mm;
                        let (cover, mirror) = ball_pixel(ball, emitter, response, pixel, x, y);
                        (
                            (1.0 - cover) * diffuse,
                            (1.0 - cover) * specular + gain * mirror,
                        )
                    }
                }
            })
        })
        .collect()
}

/// The fraction of the pixel centred at `(x, y)` (side `pixel_mm`) covered by the ball, and the
/// mean mirror radiance over the pixel (zero off the ball), before the LED gain.
fn ball_pixel(
    ball: &ChromeBall,
    emitter: &Emitter,
    response: &LedResponse,
    pixel_mm: f64,
    x: f64,
    y: f64,
) -> (f64, f64) {
    let r = 0.5 * ball.diameter_mm;
    let [cx, cy] = ball.centre_mm;
    if (x - cx).hypot(y - cy) > r + pixel_mm {
        return (0.0, 0.0);
    }
    let n_sub = BALL_SUPERSAMPLING;
    let (mut covered, mut radiance) = (0usize, 0.0);
    for i in 0..n_sub {
        for j in 0..n_sub {
            let sx = x + pixel_mm * ((i as f64 + 0.5) / n_sub as f64 - 0.5);
            let sy = y + pixel_mm * ((j as f64 + 0.5) / n_sub as f64 - 0.5);
            let (dx, dy) = (sx - cx, sy - cy);
            let rho2 = dx * dx + dy * dy;
            if rho2 >= r * r {
                continue;
            }
            covered += 1;
            let normal = Vector3::new(dx, dy, (r * r - rho2).sqrt()) / r;
            let point = Vector3::new(cx, cy, r) + r * normal;
            let reflected = 2.0 * normal.z * normal - Vector3::z();
            radiance += match emitter {
                Emitter::Distant(direction) => {
                    let cos = reflected.dot(direction) / direction.norm();
                    if cos >= DISTANT_LIGHT_RADIUS_DEG.to_radians().cos() {
                        LED_RADIANCE
                    } else {
                        CHROME_DARK
                    }
                }
                Emitter::Point(position, intensity) => {
                    let to_led = position - point;
                    let along = to_led.dot(&reflected);
                    if along > 0.0 && (to_led - along * reflected).norm() < LED_RADIUS_MM {
                        LED_RADIANCE * intensity * response.lobe(position, &point)
                    } else {
                        CHROME_DARK
                    }
                }
            };
        }
    }
    let subsamples = (n_sub * n_sub) as f64;
    (covered as f64 / subsamples, radiance / subsamples)
}

/// The frame with every LED off: `ambient + noise` (noise independent of the lit images').
pub fn render_dark(sample: &SurfaceSample, options: &RenderOptions) -> Grid<[f32; 3]> {
    render_image(sample, options, u64::MAX, |_, _, _, _| (0.0, 0.0))
}

#[derive(Debug, Clone, Copy)]
enum Emitter {
    Distant(Vector3<f64>),
    /// Position (mm) and relative intensity.
    Point(Vector3<f64>, f64),
}

/// Fills an image from `direct(col, row, x, y) -> (diffuse irradiance, specular)`, adding
/// ambient and noise; rows in parallel, each with its own noise stream.
fn render_image(
    sample: &SurfaceSample,
    options: &RenderOptions,
    stream: u64,
    direct: impl Fn(usize, usize, f64, f64) -> (f64, f64) + Sync,
) -> Grid<[f32; 3]> {
    let (width, height) = (sample.width(), sample.height());
    let plane = sample.plane();
    let mut data = vec![[0f32; 3]; width * height];
    let response = &options.led_response;
    data.par_chunks_mut(width.max(1))
        .enumerate()
        .for_each(|(row, out)| {
            let mut rng = Rng::new(hash(&[options.seed, stream, row as u64]));
            let sigma = options.noise_sigma as f64;
            for (col, pixel) in out.iter_mut().enumerate() {
                let (x, y) = plane.position_mm(col, row);
                let (diffuse, specular) = direct(col, row, x, y);
                let vignette = response.vignette(&plane, x, y);
                let albedo = sample.albedo.get(col, row);
                for (value, &rho) in pixel.iter_mut().zip(albedo) {
                    let noise = if sigma > 0.0 {
                        sigma * rng.normal()
                    } else {
                        0.0
                    };
                    let radiance = rho as f64 * diffuse + specular + options.ambient as f64;
                    *value = (vignette * radiance + noise) as f32;
                }
            }
        });
    Grid::from_vec(width, height, data).expect("one value per pixel")
}

/// Diffuse irradiance `E·max(0, n·l)` and specular term at one pixel.
#[allow(clippy::too_many_arguments)]
fn direct_light(
    sample: &SurfaceSample,
    emitter: &Emitter,
    options: &RenderOptions,
    max_height: f64,
    col: usize,
    row: usize,
    x: f64,
    y: f64,
) -> (f64, f64) {
    let z = *sample.height.heights_mm.get(col, row) as f64;
    let point = Vector3::new(x, y, z);
    let s = match emitter {
        Emitter::Distant(direction) => *direction,
        Emitter::Point(position, intensity) => point_irradiance_at(position, &point) * *intensity,
    };
    let irradiance = s.norm();
    if irradiance == 0.0 {
        return (0.0, 0.0);
    }
    let l = s / irradiance;
    let n = Vector3::from(sample.normals.get(col, row).map(|c| c as f64));
    let n_dot_l = n.dot(&l);
    if n_dot_l <= 0.0 {
        return (0.0, 0.0);
    }
    if options.cast_shadows {
        let (horizontal, rise, reach) = match emitter {
            Emitter::Distant(_) => (l.xy(), l.z, f64::INFINITY),
            Emitter::Point(position, _) => {
                let to_light = position - point;
                (to_light.xy(), to_light.z, to_light.xy().norm())
            }
        };
        if shadowed(sample, max_height, col, row, z, horizontal, rise, reach) {
            return (0.0, 0.0);
        }
    }
    let specular = options.specular.map_or(0.0, |lobe| {
        let half = (l + Vector3::z()).normalize();
        lobe.strength as f64 * irradiance * n.dot(&half).max(0.0).powf(lobe.shininess as f64)
    });
    (irradiance * n_dot_l, specular)
}

/// Step of the shadow ray, in pixels of horizontal travel.
const SHADOW_STEP_PX: f64 = 0.5;

/// Whether the ray from pixel `(col, row)` at height `z0`, heading along `horizontal` (any
/// length) while rising `rise` per `|horizontal|`, dips under the height field within `reach_mm`
/// of horizontal travel. It stops once above the highest point or outside the field.
#[allow(clippy::too_many_arguments)]
fn shadowed(
    sample: &SurfaceSample,
    max_height: f64,
    col: usize,
    row: usize,
    z0: f64,
    horizontal: nalgebra::Vector2<f64>,
    rise: f64,
    reach_mm: f64,
) -> bool {
    let length = horizontal.norm();
    if length < 1e-12 {
        return false; // light straight above: nothing can hide it
    }
    let pixel = sample.height.pixel_size_mm;
    let heights = &sample.height.heights_mm;
    let (last_col, last_row) = ((heights.width() - 1) as f64, (heights.height() - 1) as f64);
    // Image rows grow downward, against y.
    let (dc, dr) = (horizontal.x / length, -horizontal.y / length);
    let rise_per_px = rise / length * pixel;
    // Bilinear interpolation cuts below convex and above concave surfaces by ~h''Δ²/8; the
    // tolerance keeps that from shadowing points lit at grazing angles.
    let tolerance = 0.01 * pixel;
    let reach_px = reach_mm / pixel;
    let mut t = SHADOW_STEP_PX;
    while t <= reach_px {
        let (c, r) = (col as f64 + dc * t, row as f64 + dr * t);
        let z = z0 + rise_per_px * t;
        if !(0.0..=last_col).contains(&c)
            || !(0.0..=last_row).contains(&r)
            || (rise_per_px > 0.0 && z > max_height)
        {
            return false;
        }
        if bilinear(heights, c, r) > z + tolerance {
            return true;
        }
        t += SHADOW_STEP_PX;
    }
    false
}

fn bilinear(grid: &Grid<f32>, c: f64, r: f64) -> f64 {
    let (c0, r0) = (c.floor() as usize, r.floor() as usize);
    let (c1, r1) = (
        (c0 + 1).min(grid.width() - 1),
        (r0 + 1).min(grid.height() - 1),
    );
    let (fc, fr) = (c - c0 as f64, r - r0 as f64);
    let at = |c, r| *grid.get(c, r) as f64;
    let top = at(c0, r0) + fc * (at(c1, r0) - at(c0, r0));
    let bottom = at(c0, r1) + fc * (at(c1, r1) - at(c0, r1));
    top + fr * (bottom - top)
}

// ---------------------------------------------------------------------------------------------
// Capture folders

/// Sample depth of the written PNGs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BitDepth {
    Eight,
    Sixteen,
}

/// Lights of a synthetic capture, as they will be stated in `capture.json`.
#[derive(Debug, Clone, PartialEq)]
pub enum SynthLights {
    /// Distant lights: directions from surface to light (normalised when used).
    Distant { directions: Vec<[f64; 3]> },
    /// The parametric near-field LED ring.
    Ring(Ring),
    /// Point LEDs at explicit positions (mm) with relative intensities, stated as
    /// `point_lights`.
    Points {
        positions_mm: Vec<[f64; 3]>,
        intensities: Vec<f64>,
    },
}

impl SynthLights {
    pub fn len(&self) -> usize {
        match self {
            SynthLights::Distant { directions } => directions.len(),
            SynthLights::Ring(ring) => ring.count,
            SynthLights::Points { positions_mm, .. } => positions_mm.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The physical model, as [`Manifest::light_model`] will read it back.
    pub fn light_model(&self) -> LightModel {
        match self {
            SynthLights::Distant { directions } => LightModel::Distant {
                directions: self
                    .unit_directions(directions)
                    .into_iter()
                    .map(Vector3::from)
                    .collect(),
            },
            SynthLights::Ring(ring) => LightModel::ring(ring),
            SynthLights::Points {
                positions_mm,
                intensities,
            } => LightModel::Point {
                positions_mm: positions_mm.iter().copied().map(Vector3::from).collect(),
                intensities: intensities.clone(),
            },
        }
    }

    /// The LEDs of `ring`, each moved by a Gaussian offset of `sigma_mm` per axis (seeded): a
    /// ring as built, not as drawn.
    pub fn jittered_ring(ring: &Ring, sigma_mm: f64, seed: u64) -> SynthLights {
        let mut rng = Rng::new(hash(&[seed, 0x6A69_7474]));
        SynthLights::Points {
            positions_mm: ring
                .positions_mm()
                .iter()
                .map(|p| [p.x, p.y, p.z].map(|c| c + sigma_mm * rng.normal()))
                .collect(),
            intensities: vec![1.0; ring.count],
        }
    }

    fn unit_directions(&self, directions: &[[f64; 3]]) -> Vec<[f64; 3]> {
        directions
            .iter()
            .map(|d| {
                let norm = Vector3::from(*d).norm();
                d.map(|c| c / norm)
            })
            .collect()
    }

    fn manifest_lights(&self, images: Vec<String>) -> ManifestLights {
        match self {
            SynthLights::Distant { directions } => ManifestLights::Distant {
                images,
                directions: self.unit_directions(directions),
            },
            SynthLights::Ring(ring) => ManifestLights::Ring {
                ring: *ring,
                images,
            },
            SynthLights::Points {
                positions_mm,
                intensities,
            } => ManifestLights::Points {
                images,
                positions_mm: positions_mm.clone(),
                intensities: intensities.clone(),
            },
        }
    }

    fn validate(&self) -> Result<()> {
        match self {
            SynthLights::Distant { directions } => {
                if directions.is_empty() {
                    return Err(Error::parameter("lights", "no light directions given"));
                }
                for d in directions {
                    let norm = Vector3::from(*d).norm();
                    if !(norm.is_finite() && norm > 0.0) {
                        return Err(Error::parameter(
                            "lights",
                            format!("direction {d:?} is not a finite non-zero vector"),
                        ));
                    }
                }
            }
            SynthLights::Ring(ring) => {
                let positive = |v: f64| v.is_finite() && v > 0.0;
                if ring.count == 0
                    || !positive(ring.radius_mm)
                    || !positive(ring.height_mm)
                    || !ring.first_azimuth_deg.is_finite()
                {
                    return Err(Error::parameter(
                        "ring",
                        format!(
                            "expected at least one LED and positive radius and height, got {ring:?}"
                        ),
                    ));
                }
            }
            SynthLights::Points {
                positions_mm,
                intensities,
            } => {
                let above = positions_mm
                    .iter()
                    .all(|p| p.iter().all(|c| c.is_finite()) && p[2] > 0.0);
                let bright = intensities.iter().all(|i| i.is_finite() && *i > 0.0);
                if positions_mm.is_empty()
                    || positions_mm.len() != intensities.len()
                    || !above
                    || !bright
                {
                    return Err(Error::parameter(
                        "point lights",
                        "expected one positive intensity per LED and every LED above the sample (z > 0)",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// `count` distant unit directions at `elevation_deg` above the sample plane, at azimuths
/// `360°·k/count` counter-clockwise from +x (the distant analogue of a [`Ring`]).
pub fn ring_like_distant_directions(count: usize, elevation_deg: f64) -> Vec<[f64; 3]> {
    let (sin_e, cos_e) = elevation_deg.to_radians().sin_cos();
    (0..count)
        .map(|k| {
            let (sin_a, cos_a) = (TAU * k as f64 / count as f64).sin_cos();
            [cos_e * cos_a, cos_e * sin_a, sin_e]
        })
        .collect()
}

/// Everything that defines a synthetic capture folder.
#[derive(Debug, Clone, PartialEq)]
pub struct CaptureSpec {
    pub surface: Surface,
    /// Seed of the surface instance ([`AnalyticSurface::new`]); the noise has `render.seed`.
    pub surface_seed: u64,
    pub width: usize,
    pub height: usize,
    pub pixel_size_mm: f64,
    pub lights: SynthLights,
    pub render: RenderOptions,
    pub encoding: Encoding,
    pub bit_depth: BitDepth,
    /// Also write `dark.png` (ambient + noise) and name it in the manifest.
    pub dark_frame: bool,
    /// Render a mirror ball resting on the surface ([`render_chrome_ball`]); no ground truth
    /// is written then.
    pub chrome_ball: Option<ChromeBall>,
}

impl Default for CaptureSpec {
    /// The shipped sample: twill, 640 × 480 at 0.015 mm/px, an 8-LED ring of radius 10.25 mm at
    /// 20 mm, 8-bit sRGB with noise σ = 0.002, no shadows, specular or dark frame.
    fn default() -> CaptureSpec {
        CaptureSpec {
            surface: Surface::Twill,
            surface_seed: 0,
            width: 640,
            height: 480,
            pixel_size_mm: 0.015,
            lights: SynthLights::Ring(Ring {
                count: 8,
                radius_mm: 10.25,
                height_mm: 20.0,
                first_azimuth_deg: 0.0,
            }),
            render: RenderOptions {
                noise_sigma: 0.002,
                ..RenderOptions::default()
            },
            encoding: Encoding::Srgb,
            bit_depth: BitDepth::Eight,
            dark_frame: false,
            chrome_ball: None,
        }
    }
}

impl CaptureSpec {
    fn validate(&self) -> Result<()> {
        if self.width == 0 || self.height == 0 {
            return Err(Error::parameter(
                "size",
                format!(
                    "{}×{} pixels: both must be positive",
                    self.width, self.height
                ),
            ));
        }
        if !(self.pixel_size_mm.is_finite() && self.pixel_size_mm > 0.0) {
            return Err(Error::parameter(
                "pixel_size_mm",
                format!("{}: expected a positive size in mm", self.pixel_size_mm),
            ));
        }
        let options = &self.render;
        let noise_ok = options.noise_sigma.is_finite() && options.noise_sigma >= 0.0;
        if !(noise_ok && options.ambient.is_finite()) {
            return Err(Error::parameter(
                "render",
                "noise_sigma must be finite and ≥ 0, ambient finite",
            ));
        }
        if let Some(lobe) = options.specular {
            if !(lobe.strength.is_finite()
                && lobe.strength >= 0.0
                && lobe.shininess.is_finite()
                && lobe.shininess > 0.0)
            {
                return Err(Error::parameter(
                    "specular",
                    format!("{lobe:?}: expected strength ≥ 0 and shininess > 0"),
                ));
            }
        }
        if let Some(ball) = &self.chrome_ball {
            let fits = ball.diameter_mm.is_finite()
                && ball.diameter_mm > 0.0
                && ball.centre_mm.iter().all(|c| c.is_finite());
            if !fits {
                return Err(Error::parameter(
                    "chrome ball",
                    format!("{ball:?}: expected a positive diameter and a finite centre, mm"),
                ));
            }
        }
        options.led_response.validate()?;
        self.lights.validate()
    }
}

/// File name of the dark frame in a synthetic capture.
pub const DARK_FILE: &str = "dark.png";
/// Subfolder of a synthetic capture holding `height.tiff`, `normals.tiff` and `albedo.tiff`.
pub const GROUND_TRUTH_DIR: &str = "ground_truth";

/// Name of the image lit by light `k`.
pub fn led_image_name(k: usize) -> String {
    format!("led_{k}.png")
}

/// Renders `spec` into the capture folder `dir`: `led_0.png …`, optionally `dark.png`,
/// `capture.json`, and `ground_truth/{height,normals,albedo}.tiff` (f32: mm, unit normals,
/// linear albedo) — except with a chrome ball, whose `capture.json` (the true lights) is the
/// ground truth of a light calibration. Everything is staged and moved in only when all of it is written; existing
/// outputs are refused unless `replace`. Light conditioning is not checked (a degenerate set is
/// a valid test input; [`capture::Capture::open`] rejects it). Returns the ground truth.
pub fn write_capture(spec: &CaptureSpec, dir: &Path, replace: bool) -> Result<SurfaceSample> {
    spec.validate()?;
    let images: Vec<String> = (0..spec.lights.len()).map(led_image_name).collect();
    let mut names: Vec<&str> = images.iter().map(String::as_str).collect();
    if spec.dark_frame {
        names.push(DARK_FILE);
    }
    names.push(MANIFEST_FILE);
    if spec.chrome_ball.is_none() {
        names.push(GROUND_TRUTH_DIR);
    }
    let staging = Staging::new(dir, &names, replace)?;

    let sample = sample_surface(
        spec.surface,
        spec.width,
        spec.height,
        spec.pixel_size_mm,
        spec.surface_seed,
    );
    let model = spec.lights.light_model();
    let frames = render_scene(&sample, spec.chrome_ball.as_ref(), &model, &spec.render);
    let dark = spec.dark_frame.then(|| render_dark(&sample, &spec.render));
    let mut outputs: Vec<(&Grid<[f32; 3]>, &str)> = frames
        .iter()
        .zip(images.iter().map(String::as_str))
        .collect();
    if let Some(dark) = &dark {
        outputs.push((dark, DARK_FILE));
    }
    outputs.par_iter().try_for_each(|(image, name)| {
        write_png(&staging.path(name), image, spec.encoding, spec.bit_depth)
    })?;

    if spec.chrome_ball.is_none() {
        let truth = staging.path(GROUND_TRUTH_DIR);
        fs::create_dir(&truth).map_err(|e| Error::io(&truth, e))?;
        maps::write_tiff_f32(&truth.join("height.tiff"), &sample.height.heights_mm)?;
        maps::write_tiff_rgb_f32(&truth.join("normals.tiff"), &sample.normals)?;
        maps::write_tiff_rgb_f32(&truth.join("albedo.tiff"), &sample.albedo)?;
    }

    let manifest = Manifest {
        pixel_size_mm: spec.pixel_size_mm,
        encoding: spec.encoding,
        lights: spec.lights.manifest_lights(images),
        dark: spec.dark_frame.then(|| DARK_FILE.to_string()),
        flat_field: None,
    };
    atomic::write_bytes(&staging.path(MANIFEST_FILE), manifest.to_json().as_bytes())?;

    staging.commit()?;
    Ok(sample)
}

/// Encodes linear intensities as an RGB PNG: transfer curve, clamp to [0, 1], round.
fn write_png(
    path: &Path,
    image: &Grid<[f32; 3]>,
    encoding: Encoding,
    depth: BitDepth,
) -> Result<()> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::{DynamicImage, ImageBuffer};

    let encode = |v: f32| match encoding {
        Encoding::Srgb => capture::linear_to_srgb(v),
        Encoding::Linear => v.clamp(0.0, 1.0),
    };
    let samples = image.as_slice().iter().flatten().map(|&v| encode(v));
    let (w, h) = (image.width() as u32, image.height() as u32);
    let dynamic = match depth {
        BitDepth::Eight => {
            let raw = samples.map(|v| (v * 255.0).round() as u8).collect();
            DynamicImage::ImageRgb8(ImageBuffer::from_raw(w, h, raw).expect("RGB buffer size"))
        }
        BitDepth::Sixteen => {
            let raw = samples.map(|v| (v * 65535.0).round() as u16).collect();
            DynamicImage::ImageRgb16(ImageBuffer::from_raw(w, h, raw).expect("RGB buffer size"))
        }
    };
    atomic::write_file(path, |out: &mut dyn Write| {
        let encoder =
            PngEncoder::new_with_quality(out, CompressionType::Fast, FilterType::Adaptive);
        dynamic
            .write_with_encoder(encoder)
            .map_err(io::Error::other)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capture::Capture;

    fn field_points(count: usize, seed: u64) -> Vec<(f64, f64)> {
        let mut rng = Rng::new(seed);
        (0..count)
            .map(|_| (rng.uniform(-5.0, 5.0), rng.uniform(-4.0, 4.0)))
            .collect()
    }

    #[test]
    fn analytic_gradients_match_finite_differences() {
        let step = 1e-5;
        for surface in Surface::ALL {
            let analytic = AnalyticSurface::new(surface, 11);
            let mut worst: f64 = 0.0;
            for (x, y) in field_points(4000, 3) {
                let (_, [hx, hy]) = analytic.height_gradient(x, y);
                let fx =
                    (analytic.height(x + step, y) - analytic.height(x - step, y)) / (2.0 * step);
                let fy =
                    (analytic.height(x, y + step) - analytic.height(x, y - step)) / (2.0 * step);
                worst = worst.max((fx - hx).abs()).max((fy - hy).abs());
            }
            assert!(worst < 1e-6, "{surface}: gradient off by {worst:e}");
        }
    }

    #[test]
    fn scales_are_those_of_micro_texture() {
        for surface in Surface::TEXTURES {
            let sample = sample_surface(surface, 640, 480, 0.015, 5);
            let (low, high) = sample.height.range_mm();
            let relief = (high - low) as f64;
            assert!(
                (0.02..=0.2).contains(&relief),
                "{surface}: relief {relief} mm"
            );
            let steepest = sample
                .normals
                .as_slice()
                .iter()
                .map(|n| n[2])
                .fold(1.0, f32::min);
            assert!(steepest > 0.5, "{surface}: normal z down to {steepest}");
            for a in sample.albedo.as_slice() {
                assert!(
                    a.iter().all(|c| (0.0..=1.0).contains(c)),
                    "{surface}: albedo {a:?}"
                );
            }
        }
    }

    #[test]
    fn surfaces_are_deterministic_in_the_seed() {
        for surface in Surface::TEXTURES {
            let a = sample_surface(surface, 64, 48, 0.015, 9);
            assert_eq!(a, sample_surface(surface, 64, 48, 0.015, 9), "{surface}");
            assert_ne!(
                a.height,
                sample_surface(surface, 64, 48, 0.015, 10).height,
                "{surface}"
            );
        }
        let sample = sample_surface(Surface::Twill, 32, 24, 0.015, 1);
        let lights = LightModel::Distant {
            directions: vec![Vector3::z()],
        };
        let options = RenderOptions {
            noise_sigma: 0.01,
            seed: 4,
            ..RenderOptions::default()
        };
        assert_eq!(
            render(&sample, &lights, &options),
            render(&sample, &lights, &options)
        );
    }

    #[test]
    fn names_round_trip() {
        for surface in Surface::ALL {
            assert_eq!(surface.as_str().parse::<Surface>().unwrap(), surface);
        }
        assert!("felt".parse::<Surface>().is_err());
    }

    type Transform = fn(f64, f64) -> (f64, f64);

    /// RMS of `h(p) − h(transform(p))` relative to the RMS relief.
    fn asymmetry(analytic: &AnalyticSurface, transform: impl Fn(f64, f64) -> (f64, f64)) -> f64 {
        let points = field_points(3000, 8);
        let heights: Vec<f64> = points.iter().map(|&(x, y)| analytic.height(x, y)).collect();
        let mean = heights.iter().sum::<f64>() / heights.len() as f64;
        let spread = heights.iter().map(|h| (h - mean).powi(2)).sum::<f64>();
        let difference: f64 = points
            .iter()
            .zip(&heights)
            .map(|(&(x, y), h)| {
                let (u, v) = transform(x, y);
                (h - analytic.height(u, v)).powi(2)
            })
            .sum();
        (difference / spread).sqrt()
    }

    #[test]
    fn sandpaper_has_no_symmetry_or_period() {
        let sandpaper = AnalyticSurface::new(Surface::Sandpaper, 2);
        let transforms: [(&str, Transform); 6] = [
            ("point", |x, y| (-x, -y)),
            ("mirror x", |x, y| (-x, y)),
            ("mirror y", |x, y| (x, -y)),
            ("transpose", |x, y| (y, x)),
            ("shift 1 cell", |x, y| (x + GRAIN_CELL_MM, y)),
            ("shift 4 cells", |x, y| (x, y + 4.0 * GRAIN_CELL_MM)),
        ];
        for (name, transform) in transforms {
            let a = asymmetry(&sandpaper, transform);
            assert!(a > 0.8, "sandpaper is nearly invariant under {name}: {a}");
        }
        let fdm = AnalyticSurface::new(Surface::FdmLayers, 2);
        assert!(asymmetry(&fdm, |x, y| (-x, -y)) > 0.5);
        assert!(asymmetry(&fdm, |x, y| (-x, y)) > 0.5);
    }

    #[test]
    fn distant_lambertian_pixels_are_albedo_times_cosine() {
        let sample = sample_surface(Surface::Jacquard, 80, 60, 0.015, 3);
        let l = Vector3::new(0.3, -0.2, 0.9).normalize();
        let images = render(
            &sample,
            &LightModel::Distant {
                directions: vec![l],
            },
            &RenderOptions::default(),
        );
        for ((pixel, n), albedo) in images[0]
            .as_slice()
            .iter()
            .zip(sample.normals.as_slice())
            .zip(sample.albedo.as_slice())
        {
            let cosine = Vector3::from(n.map(|c| c as f64)).dot(&l).max(0.0);
            for c in 0..3 {
                assert!((pixel[c] as f64 - albedo[c] as f64 * cosine).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn flat_level_sample_under_a_ring_renders_albedo_times_irradiance_z() {
        let ring = Ring {
            count: 8,
            radius_mm: 10.25,
            height_mm: 20.0,
            first_azimuth_deg: 10.0,
        };
        // A flat, level, grey sample renders exactly ρ·s_z.
        let (w, h) = (40, 30);
        let flat = SurfaceSample {
            height: HeightField {
                heights_mm: Grid::filled(w, h, 0.0),
                pixel_size_mm: 0.015,
            },
            normals: Grid::filled(w, h, [0.0, 0.0, 1.0]),
            albedo: Grid::filled(w, h, [0.5; 3]),
        };
        let model = LightModel::ring(&ring);
        let images = render(&flat, &model, &RenderOptions::default());
        let plane = flat.plane();
        for (k, image) in images.iter().enumerate() {
            for (col, row) in [(0, 0), (w - 1, 7), (20, h - 1)] {
                let (x, y) = plane.position_mm(col, row);
                let expected = 0.5 * model.irradiance(k, x, y).z;
                assert!((image.get(col, row)[0] as f64 - expected).abs() < 1e-7);
            }
        }
    }

    #[test]
    fn shadows_and_highlights_change_only_what_they_should() {
        let sample = sample_surface(Surface::Sandpaper, 120, 90, 0.015, 4);
        let low = LightModel::Distant {
            directions: vec![Vector3::new(1.0, 0.3, 0.2).normalize()],
        };
        let plain = render(&sample, &low, &RenderOptions::default());
        let options = RenderOptions {
            cast_shadows: true,
            ..RenderOptions::default()
        };
        let shadowed = render(&sample, &low, &options);
        let (mut dark, mut changed_lit) = (0, 0);
        for (p, s) in plain[0].as_slice().iter().zip(shadowed[0].as_slice()) {
            if s[0] == 0.0 && p[0] > 0.0 {
                dark += 1;
            } else if s != p {
                changed_lit += 1;
            }
        }
        assert!(dark > 50, "only {dark} pixels in cast shadow");
        assert_eq!(changed_lit, 0);
        // Overhead light casts nothing.
        let top = LightModel::Distant {
            directions: vec![Vector3::z()],
        };
        assert_eq!(
            render(&sample, &top, &options),
            render(&sample, &top, &RenderOptions::default())
        );
        // Specular only adds, most where n is near the half vector.
        let shiny = RenderOptions {
            specular: Some(Specular {
                strength: 0.5,
                shininess: 40.0,
            }),
            ..RenderOptions::default()
        };
        let glossy = render(&sample, &top, &shiny);
        let matte = render(&sample, &top, &RenderOptions::default());
        for ((g, m), n) in glossy[0]
            .as_slice()
            .iter()
            .zip(matte[0].as_slice())
            .zip(sample.normals.as_slice())
        {
            let expected = 0.5 * (n[2] as f64).powf(40.0); // ĥ = z for an overhead light
            assert!((g[1] as f64 - m[1] as f64 - expected).abs() < 1e-6);
        }
    }

    #[test]
    fn dark_frame_is_ambient_plus_noise() {
        let sample = sample_surface(Surface::FdmLayers, 200, 150, 0.015, 1);
        let options = RenderOptions {
            ambient: 0.05,
            noise_sigma: 0.01,
            seed: 3,
            ..RenderOptions::default()
        };
        let dark = render_dark(&sample, &options);
        let values: Vec<f64> = dark
            .as_slice()
            .iter()
            .flatten()
            .map(|&v| v as f64)
            .collect();
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let sd =
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64).sqrt();
        assert!(
            (mean - 0.05).abs() < 3e-4 && (sd - 0.01).abs() < 3e-4,
            "{mean} ± {sd}"
        );
    }

    fn small_spec() -> CaptureSpec {
        CaptureSpec {
            width: 96,
            height: 72,
            ..CaptureSpec::default()
        }
    }

    #[test]
    fn written_ring_capture_opens_with_its_ground_truth() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("twill");
        let spec = small_spec();
        let sample = write_capture(&spec, &out, false).unwrap();
        let capture = Capture::open(&out).unwrap();
        assert_eq!((capture.width(), capture.height()), (96, 72));
        assert_eq!(capture.manifest().light_model(), spec.lights.light_model());
        assert_eq!(capture.manifest().pixel_size_mm, 0.015);
        assert!(capture.dark().is_none() && capture.warnings().is_empty());

        // Decoded intensities match the render within 8-bit sRGB quantisation and the noise.
        let clean = RenderOptions::default();
        let rendered = render(&sample, &spec.lights.light_model(), &clean);
        let row = capture.linear_row_rgb(36);
        for (k, image) in rendered.iter().enumerate() {
            for col in 0..96 {
                let (got, want) = (row[k * 96 + col], image.get(col, 36));
                for c in 0..3 {
                    assert!(
                        (got[c] - want[c]).abs() < 0.012,
                        "led {k} col {col}: {got:?} vs {want:?}"
                    );
                }
            }
        }

        let truth = out.join(GROUND_TRUTH_DIR);
        assert_eq!(
            maps::read_tiff_grid(&truth.join("height.tiff")).unwrap(),
            sample.height.heights_mm
        );
        assert_eq!(
            maps::read_tiff_rgb_grid(&truth.join("normals.tiff")).unwrap(),
            sample.normals
        );
        assert_eq!(
            maps::read_tiff_rgb_grid(&truth.join("albedo.tiff")).unwrap(),
            sample.albedo
        );
        let hidden: Vec<_> = fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with('.'))
            .collect();
        assert!(hidden.is_empty(), "left behind: {hidden:?}");

        let again = write_capture(&spec, &out, false);
        assert!(
            matches!(again, Err(Error::OutputExists { .. })),
            "{again:?}"
        );
        let other = CaptureSpec {
            surface: Surface::Sandpaper,
            ..small_spec()
        };
        let replaced = write_capture(&other, &out, true).unwrap();
        assert_eq!(
            maps::read_tiff_grid(&truth.join("height.tiff")).unwrap(),
            replaced.height.heights_mm
        );
        assert_eq!(fs::read_dir(&out).unwrap().count(), 8 + 2);
    }

    #[test]
    fn written_distant_capture_has_dark_frame_and_16_bit_linear_images() {
        let dir = tempfile::tempdir().unwrap();
        let spec = CaptureSpec {
            surface: Surface::Jacquard,
            lights: SynthLights::Distant {
                directions: ring_like_distant_directions(6, 50.0),
            },
            render: RenderOptions {
                ambient: 0.02,
                ..RenderOptions::default()
            },
            encoding: Encoding::Linear,
            bit_depth: BitDepth::Sixteen,
            dark_frame: true,
            ..small_spec()
        };
        let sample = write_capture(&spec, dir.path(), false).unwrap();
        let capture = Capture::open(dir.path()).unwrap();
        let LightModel::Distant { directions } = capture.manifest().light_model() else {
            panic!("expected distant lights");
        };
        let LightModel::Distant { directions: sent } = spec.lights.light_model() else {
            unreachable!()
        };
        assert_eq!(directions.len(), 6);
        for (got, want) in directions.iter().zip(&sent) {
            assert!((got - want).norm() < 1e-12);
        }
        assert!(matches!(
            capture.frames()[0].samples,
            capture::Samples::U16(_)
        ));
        // Ambient cancels against the dark frame, leaving the Lambertian term.
        let row = capture.linear_row_rgb(10);
        let clean = render(
            &sample,
            &spec.lights.light_model(),
            &RenderOptions::default(),
        );
        for (k, image) in clean.iter().enumerate() {
            for col in 0..96 {
                let (got, want) = (row[k * 96 + col][2], image.get(col, 10)[2]);
                assert!((got - want).abs() < 2e-5, "{got} vs {want}");
            }
        }
    }
}
