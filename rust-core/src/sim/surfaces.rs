//! Analytic micro-textures with exact gradients: woven twill, jacquard, sandpaper (non-periodic,
//! non-symmetric), FDM layer lines and a white card. Each gives a height `h(x, y)` in mm, so the
//! ground-truth normal `n = (−∂h/∂x, −∂h/∂y, 1)/‖·‖` carries no discretisation error, and a
//! linear RGB albedo.

use std::f64::consts::{PI, TAU};
use std::fmt;
use std::str::FromStr;

use rayon::prelude::*;
use serde_json::json;

use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::heightfield::HeightField;
use crate::lights::SamplePlane;
use crate::rng::{hash, hash_signed, Rng};
use crate::texture::{Provenance, Texture};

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
    /// Every surface, the white card included.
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
    /// `s` of [`AnalyticSurface::scaled`] (1: as drawn).
    feature_scale: f64,
    /// Where the sample was moved on the stage ([`AnalyticSurface::moved`]), mm.
    moved_mm: [f64; 2],
    /// `(sin, cos)` of its turn about the optical axis ([`AnalyticSurface::turned`]).
    turn: (f64, f64),
    /// Dents pressed into it ([`AnalyticSurface::with_dent`]).
    dents: Vec<Dent>,
}

/// A round dent pressed into a surface: `−depth·(1 − q)²` with `q = r²/R²` for `r < R` (C¹ at
/// its rim, so the normals stay continuous), in the sample's own coordinates (it moves with
/// the sample). Its volume is `depth·πR²/3`; its depth is half the full depth at
/// `r = R·√(1 − 1/√2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dent {
    /// Centre, mm (x right, y up, in the unmoved sample's frame).
    pub centre_mm: [f64; 2],
    /// Radius R, mm.
    pub radius_mm: f64,
    /// Depth at the centre, mm (positive: into the surface).
    pub depth_mm: f64,
}

impl Dent {
    /// The dent's height (≤ 0 for a positive depth) at `(x_mm, y_mm)` and its gradient.
    pub fn height_gradient(&self, x_mm: f64, y_mm: f64) -> (f64, [f64; 2]) {
        let (dx, dy) = (x_mm - self.centre_mm[0], y_mm - self.centre_mm[1]);
        let r2 = self.radius_mm * self.radius_mm;
        let q = (dx * dx + dy * dy) / r2;
        if q >= 1.0 {
            return (0.0, [0.0, 0.0]);
        }
        // d/dx of −d(1 − q)² = 2d(1 − q)·∂q/∂x, ∂q/∂x = 2dx/R².
        let slope = 4.0 * self.depth_mm * (1.0 - q) / r2;
        (
            -self.depth_mm * (1.0 - q) * (1.0 - q),
            [slope * dx, slope * dy],
        )
    }

    fn check(&self) -> Result<()> {
        let fine = self.centre_mm.iter().all(|c| c.is_finite())
            && self.radius_mm.is_finite()
            && self.radius_mm > 0.0
            && self.depth_mm.is_finite();
        if fine {
            Ok(())
        } else {
            Err(Error::parameter(
                "dent",
                format!("{self:?}: expected a finite centre and depth and a radius > 0, mm"),
            ))
        }
    }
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
        AnalyticSurface {
            surface,
            model,
            feature_scale: 1.0,
            moved_mm: [0.0, 0.0],
            turn: (0.0, 1.0),
            dents: Vec::new(),
        }
    }

    /// The same sample turned by `angle_deg` counter-clockwise (x right, y up) about the
    /// optical axis, after any earlier move or turn: `h'(p) = h(R⁻¹p)` — geometry, albedo and
    /// dents together, the normals turning with it.
    pub fn turned(mut self, angle_deg: f64) -> AnalyticSurface {
        let (sin, cos) = angle_deg.to_radians().sin_cos();
        let (s0, c0) = self.turn;
        self.turn = (sin * c0 + cos * s0, cos * c0 - sin * s0);
        let [x, y] = self.moved_mm;
        self.moved_mm = [cos * x - sin * y, sin * x + cos * y];
        self
    }

    /// The point of the unmoved, unturned sample under frame position `(x, y)`: `R⁻¹(p − m)`.
    fn placed(&self, x_mm: f64, y_mm: f64) -> (f64, f64) {
        let (dx, dy) = (x_mm - self.moved_mm[0], y_mm - self.moved_mm[1]);
        let (sin, cos) = self.turn;
        (cos * dx + sin * dy, -sin * dx + cos * dy)
    }

    /// The same sample moved on the stage by `offset_mm` (x right, y up), after any earlier
    /// move or turn: `h'(p) = h(p − offset)`, albedo and dents alike — a later scan of one
    /// sample put back a little displaced.
    pub fn moved(mut self, offset_mm: [f64; 2]) -> AnalyticSurface {
        self.moved_mm = [0, 1].map(|i| self.moved_mm[i] + offset_mm[i]);
        self
    }

    /// The sample with `dent` pressed into it (adds to the height; the albedo is unchanged).
    pub fn with_dent(mut self, dent: Dent) -> Result<AnalyticSurface> {
        dent.check()?;
        self.dents.push(dent);
        Ok(self)
    }

    /// The instance of `surface` for `seed` with every length scaled by `feature_scale` (> 0):
    /// `h_s(x, y) = s·h(x/s, y/s)` and the albedo `a(x/s, y/s)` — the same texture seen at a
    /// finer or coarser size, with the same slopes. For the weaves `s` scales the yarn pitch
    /// (a twill of `0.5·s` mm), for the FDM print the layer pitch (`0.2·s` mm) and bead height,
    /// for sandpaper the grains ([`AnalyticSurface::sandpaper`]).
    pub fn scaled(surface: Surface, seed: u64, feature_scale: f64) -> Result<AnalyticSurface> {
        if !(feature_scale.is_finite() && feature_scale > 0.0) {
            return Err(Error::parameter(
                "feature_scale",
                format!("{feature_scale}; must be a finite number > 0"),
            ));
        }
        Ok(AnalyticSurface {
            feature_scale,
            ..AnalyticSurface::new(surface, seed)
        })
    }

    /// Sandpaper of a finer or coarser grit: every grain's cell, size and height scaled by
    /// `grain_scale` (> 0; 1 is [`Surface::Sandpaper`] itself, 0.5 grains half as large — a
    /// grit number about twice as high). The layout of grains per cell depends only on `seed`.
    pub fn sandpaper(seed: u64, grain_scale: f64) -> Result<AnalyticSurface> {
        AnalyticSurface::scaled(Surface::Sandpaper, seed, grain_scale)
    }

    /// `s` of [`AnalyticSurface::scaled`].
    pub fn feature_scale(&self) -> f64 {
        self.feature_scale
    }

    /// Which surface this is.
    pub fn surface(&self) -> Surface {
        self.surface
    }

    /// Height in mm at `(x_mm, y_mm)` and its exact gradient `[∂h/∂x, ∂h/∂y]`.
    pub fn height_gradient(&self, x_mm: f64, y_mm: f64) -> (f64, [f64; 2]) {
        let (h, [gx, gy]) = self.height_gradient_placed(x_mm, y_mm);
        // ∇(h∘R⁻¹) = R·∇h.
        let (sin, cos) = self.turn;
        (h, [cos * gx - sin * gy, sin * gx + cos * gy])
    }

    /// Height and gradient in the sample's own (unturned) axes at frame position `(x, y)`.
    fn height_gradient_placed(&self, x_mm: f64, y_mm: f64) -> (f64, [f64; 2]) {
        let (x_mm, y_mm) = self.placed(x_mm, y_mm);
        let (mut dented, mut slope) = (0.0, [0.0, 0.0]);
        for dent in &self.dents {
            let (h, [gx, gy]) = dent.height_gradient(x_mm, y_mm);
            dented += h;
            slope = [slope[0] + gx, slope[1] + gy];
        }
        // h_s(x) = s·h(x/s) has the gradient of h at x/s.
        let s = self.feature_scale;
        let (x_mm, y_mm) = (x_mm / s, y_mm / s);
        let (h, gradient) = match &self.model {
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
        };
        (
            s * h + dented,
            [gradient[0] + slope[0], gradient[1] + slope[1]],
        )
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
        let (x_mm, y_mm) = self.placed(x_mm, y_mm);
        let (x_mm, y_mm) = (x_mm / self.feature_scale, y_mm / self.feature_scale);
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

pub(crate) const GRAIN_CELL_MM: f64 = 0.45;
const SANDPAPER_BASE: [f64; 3] = [0.30, 0.21, 0.13];

impl Sandpaper {
    fn evaluate(&self, x: f64, y: f64) -> (f64, [f64; 2], [f64; 3]) {
        let cell = GRAIN_CELL_MM;
        let cx = (x / cell).floor() as i64;
        let cy = (y / cell).floor() as i64;
        let (mut h, mut gx, mut gy, mut tint) = (0.0, 0.0, 0.0, 0.0);
        // Grains reach at most one cell from their centre, so the 3 × 3 block covers all.
        for ix in cx - 1..=cx + 1 {
            for iy in cy - 1..=cy + 1 {
                let mut rng = Rng::new(hash(&[self.seed, ix as u64, iy as u64]));
                let grains = 1 + (rng.next_f64() < 0.5) as usize;
                for _ in 0..grains {
                    let centre_x = (ix as f64 + rng.next_f64()) * cell;
                    let centre_y = (iy as f64 + rng.next_f64()) * cell;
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

/// Evaluates `surface` (instance `seed`) at the centres of a `width × height` grid of
/// `pixel_size_mm` pixels, centred on the optical axis as in [`SamplePlane`]: the ground truth
/// of a capture, as a [`Texture`] (exact normals from the analytic gradient, linear albedo).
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
) -> Result<Texture> {
    let provenance = Provenance {
        method: "synth".into(),
        sources: Vec::new(),
        parameters: json!({"surface": surface.as_str(), "seed": seed}),
    };
    sample_analytic(
        &AnalyticSurface::new(surface, seed),
        (width, height),
        pixel_size_mm,
        provenance,
    )
}

/// [`sample_surface`] of any analytic surface instance (e.g. [`AnalyticSurface::sandpaper`]).
pub fn sample_analytic(
    analytic: &AnalyticSurface,
    (width, height): (usize, usize),
    pixel_size_mm: f64,
    provenance: Provenance,
) -> Result<Texture> {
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
    let height_field = HeightField::square(grid(width, height, heights), pixel_size_mm);
    Texture::new(
        height_field,
        grid(width, height, normals),
        grid(width, height, albedo),
        provenance,
    )
}
