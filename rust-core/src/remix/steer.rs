//! Textures steered by metrology: the spectrum reshaped (lateral scale, stretch along the lay,
//! rotation; a target PSD slope) and the heights remapped to target ISO 25178 values of Sq, Ssk
//! and Sku; the result's own analysis ([`crate::analysis`]) reports the achieved values next to
//! the requested ones.
//!
//! Steps, in this order, each on the plane-levelled height (the default F-operator of the
//! analysis, so requested and achieved values are the same parameters):
//! 1. **Geometry**: features move by `A = s·R(φ)·(I + (k − 1)ℓℓᵀ)` — `s` the scale, `k` the
//!    stretch along the lay direction `ℓ` (from [`crate::analysis::spectrum`]), `φ` the
//!    rotation, counter-clockwise with y up — about the field's centre: the output at `x` is the
//!    periodic component ([`crate::periodic`]) of every channel at `A⁻¹x`, by Keys' bicubic
//!    convolution with wrap-around (seamless, since the periodic component repeats). Heights
//!    are unchanged, so slopes (Sdq) scale by `1/s`.
//! 2. **PSD slope**: the height's periodic component filtered by `(|f|/f₀)^{Δ/2}` in amplitude,
//!    `f₀` the geometric centre of the fitted band, `Δ` the target slope minus the measured
//!    one; repeated with the remaining difference (at most [`SLOPE_ITERATIONS`] passes) until
//!    within [`TOLERANCE`].
//! 3. **Ssk, Sku**: the standardised heights `x` remapped by the cubic `x + c·x² + d·x³`
//!    (Fleishman's power transformation, Psychometrika 43, 1978, started from the identity so
//!    the source's own shape is kept as far as the targets allow), `c`, `d` by Newton's method
//!    on the sample's own moments (an unspecified one of the two held at its current value);
//!    refused when the cubic would not be monotone over the heights (it would fold the surface)
//!    or Newton does not converge — Sku ≥ Ssk² + 1 for any distribution. Should the cubic of
//!    the heights themselves not reach the targets, the cubic of their Gaussian scores
//!    ([`super::histogram`]) does (Fleishman's method proper, with a wide reach). A remap can
//!    tilt the surface (deepening valleys that lie to one side), which levelling then takes
//!    out with part of the skew, so remap and level repeat until the levelled moments agree
//!    (at most [`MOMENT_ITERATIONS`] passes).
//! 4. **Sq**: the deviations from the mean scaled to the target.

use rayon::prelude::*;
use serde_json::{json, Map, Value};

use super::histogram::GaussianTransform;
use super::{check_source, mean_variance, provenance, Planes};
use crate::analysis::filter::{remove_form, Form};
use crate::analysis::spatial::keys_weights;
use crate::analysis::spectrum::Spectra;
use crate::analysis::{analyze, analyze_height, AnalysisOptions};
use crate::error::{Error, Result};
use crate::heightfield::Edges;
use crate::periodic::periodic_component;
use crate::texture::Texture;
use crate::transform::{signed_frequency_index, RealFft2d};

/// Relative accuracy the iterated steps aim for.
pub const TOLERANCE: f64 = 0.005;
/// Most filter passes of the PSD-slope step.
pub const SLOPE_ITERATIONS: usize = 4;
/// Most remap-and-level passes of the Ssk/Sku step.
pub const MOMENT_ITERATIONS: usize = 8;

/// What to steer towards; `None` leaves a value as it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Targets {
    /// RMS height, µm.
    pub sq_um: Option<f64>,
    /// Skewness.
    pub ssk: Option<f64>,
    /// Kurtosis (3 for a Gaussian).
    pub sku: Option<f64>,
    /// Slope of log PSD against log |f| over the analysis' fitted band.
    pub psd_slope: Option<f64>,
    /// Lateral scale of the features (2: twice as large).
    pub scale: f64,
    /// Stretch along the lay direction (2: twice as long along the lay).
    pub stretch: f64,
    /// Rotation of the features, degrees counter-clockwise.
    pub rotate_deg: f64,
}

impl Default for Targets {
    fn default() -> Targets {
        Targets {
            sq_um: None,
            ssk: None,
            sku: None,
            psd_slope: None,
            scale: 1.0,
            stretch: 1.0,
            rotate_deg: 0.0,
        }
    }
}

/// `texture` steered to `targets` (module doc). The result's provenance holds the requested and
/// the achieved values.
pub fn steer(texture: &Texture, targets: &Targets) -> Result<Texture> {
    check_source("source", texture)?;
    check_targets(targets)?;
    let mut planes = Planes::levelled(texture)?;
    let geometric = targets.scale != 1.0 || targets.stretch != 1.0 || targets.rotate_deg != 0.0;
    if geometric {
        let before = analyze(texture, &AnalysisOptions::default())?;
        let lay = before.spectrum.summary.lay_direction_deg.to_radians();
        planes = transform(&planes, targets, lay);
    }
    if let Some(slope) = targets.psd_slope {
        planes.channels[0] = steer_slope(&planes, slope)?;
    }
    let size = planes.size();
    let level = |planes: &mut Planes| -> Result<()> {
        planes.channels[0] = remove_form(&planes.height_field(), Form::Plane)?;
        Ok(())
    };
    level(&mut planes)?;
    if targets.ssk.is_some() || targets.sku.is_some() {
        // A remap can tilt the surface (deepening valleys that lie to one side), and levelling
        // then changes the moments: remap the levelled result again until both agree.
        let target_of = |current: f64, target: Option<f64>| target.map(|t| (current, t));
        for _ in 0..MOMENT_ITERATIONS {
            planes.channels[0] = remap_moments(&planes.channels[0], targets.ssk, targets.sku)?;
            level(&mut planes)?;
            let (ssk, sku) = standard_moments(&planes.channels[0]);
            let close = [target_of(ssk, targets.ssk), target_of(sku, targets.sku)]
                .into_iter()
                .flatten()
                .all(|(have, want)| (have - want).abs() <= TOLERANCE * want.abs().max(0.1));
            if close {
                break;
            }
        }
    }
    if let Some(sq_um) = targets.sq_um {
        let (mean, variance) = mean_variance(&planes.channels[0]);
        let gain = sq_um / 1000.0 / variance.sqrt().max(f64::MIN_POSITIVE);
        planes.channels[0]
            .iter_mut()
            .for_each(|z| *z = mean + (*z - mean) * gain);
    }
    let edges = if geometric || targets.psd_slope.is_some() {
        Edges::Periodic
    } else {
        Edges::OneSided
    };
    // The achieved values are those of the result's own analysis: its height, as stored.
    let achieved = analyze_height(&planes.height_field(), &AnalysisOptions::default())?;
    let height = achieved.parameters.height;
    let parameters = json!({
        "requested": requested_json(targets),
        "achieved": {
            "Sq_um": height.sq_um,
            "Ssk": height.ssk,
            "Sku": height.sku,
            "psd_slope": achieved.spectrum.summary.psd_slope,
            "Sdq": achieved.parameters.hybrid.sdq,
            "lay_direction_deg": achieved.spectrum.summary.lay_direction_deg,
        },
        "size_px": [size.0, size.1],
    });
    planes.into_texture(edges, provenance("remix match", &[texture], parameters))
}

fn check_targets(t: &Targets) -> Result<()> {
    let positive = |name: &'static str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(Error::parameter(name, format!("{v}; must be a number > 0")))
        }
    };
    positive("scale", t.scale)?;
    positive("stretch", t.stretch)?;
    if let Some(sq) = t.sq_um {
        positive("sq_um", sq)?;
    }
    if !t.rotate_deg.is_finite() {
        return Err(Error::parameter(
            "rotate_deg",
            "must be a number of degrees",
        ));
    }
    if let Some(sku) = t.sku.filter(|s| !(s.is_finite() && *s > 1.0)) {
        return Err(Error::parameter(
            "sku",
            format!("{sku}; must be > 1 (3 for a Gaussian)"),
        ));
    }
    if let (Some(ssk), Some(sku)) = (t.ssk, t.sku) {
        if sku < ssk * ssk + 1.0 {
            return Err(Error::parameter(
                "sku",
                format!("{sku} with Ssk {ssk}: no distribution has Sku < Ssk² + 1"),
            ));
        }
    }
    if let Some(s) = t.psd_slope.filter(|s| !(s.is_finite() && *s < 0.0)) {
        return Err(Error::parameter(
            "psd_slope",
            format!("{s}; must be a negative number"),
        ));
    }
    Ok(())
}

fn requested_json(t: &Targets) -> Value {
    let mut out = Map::new();
    let mut put = |k: &str, v: Option<f64>| {
        if let Some(v) = v {
            out.insert(k.into(), json!(v));
        }
    };
    put("Sq_um", t.sq_um);
    put("Ssk", t.ssk);
    put("Sku", t.sku);
    put("psd_slope", t.psd_slope);
    put("scale", Some(t.scale));
    put("stretch", Some(t.stretch));
    put("rotate_deg", Some(t.rotate_deg));
    Value::Object(out)
}

/// Step 1 of the module doc: every channel's periodic component resampled at `A⁻¹x`.
fn transform(planes: &Planes, t: &Targets, lay_rad: f64) -> Planes {
    let (w, h) = planes.size();
    // A⁻¹ = (I + (1/k − 1)ℓℓᵀ)·R(−φ)/s, in (x, y) with y up.
    let (l, phi) = ((lay_rad.cos(), lay_rad.sin()), t.rotate_deg.to_radians());
    let shrink = 1.0 / t.stretch - 1.0;
    let stretch_inverse = [
        [1.0 + shrink * l.0 * l.0, shrink * l.0 * l.1],
        [shrink * l.0 * l.1, 1.0 + shrink * l.1 * l.1],
    ];
    let (cos, sin) = (phi.cos(), phi.sin());
    let rotate_inverse = [[cos, sin], [-sin, cos]];
    let mut inverse = [[0.0; 2]; 2];
    for (i, row) in inverse.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..2)
                .map(|k| stretch_inverse[i][k] * rotate_inverse[k][j])
                .sum::<f64>()
                / t.scale;
        }
    }
    let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
    let mut out = Planes::zeroed((w, h), planes.pixel_size_mm);
    for (c, channel) in planes.channels.iter().enumerate() {
        let periodic = periodic_component(channel, (w, h));
        out.channels[c] = (0..w * h)
            .into_par_iter()
            .map(|i| {
                // Pixel offsets from the centre, y up.
                let (x, y) = ((i % w) as f64 - cx, cy - (i / w) as f64);
                let xs = inverse[0][0] * x + inverse[0][1] * y;
                let ys = inverse[1][0] * x + inverse[1][1] * y;
                bicubic_wrapped(&periodic, (w, h), xs + cx, cy - ys)
            })
            .collect();
    }
    out
}

/// Keys' bicubic convolution of a periodic field at (column, row) `(x, y)`.
fn bicubic_wrapped(field: &[f64], (w, h): (usize, usize), x: f64, y: f64) -> f64 {
    let (x0, y0) = (x.floor(), y.floor());
    let (wx, wy) = (keys_weights(x - x0), keys_weights(y - y0));
    let (x0, y0) = (x0 as i64, y0 as i64);
    let mut sum = 0.0;
    for (j, wy) in wy.iter().enumerate() {
        let row = (y0 - 1 + j as i64).rem_euclid(h as i64) as usize;
        for (i, wx) in wx.iter().enumerate() {
            let col = (x0 - 1 + i as i64).rem_euclid(w as i64) as usize;
            sum += wy * wx * field[row * w + col];
        }
    }
    sum
}

/// The measured PSD slope and fitted band of a height plane.
fn psd_slope(planes: &Planes, z: &[f64]) -> Result<(f64, (f64, f64))> {
    let spectra = Spectra::new(
        z,
        planes.size(),
        (planes.pixel_size_mm, planes.pixel_size_mm),
    );
    let summary = spectra.summary(&spectra.radial_psd());
    let slope = summary.psd_slope.ok_or_else(|| {
        Error::parameter(
            "psd_slope",
            "the texture's PSD has fewer than 3 bins in the fitted band; it is too small to steer",
        )
    })?;
    Ok((slope, summary.fit_band_per_mm))
}

/// Step 2 of the module doc.
fn steer_slope(planes: &Planes, target: f64) -> Result<Vec<f64>> {
    let (w, h) = planes.size();
    let d = planes.pixel_size_mm;
    let mut z = periodic_component(&planes.channels[0], (w, h));
    let fft = RealFft2d::new((w, h), (w, h));
    for _ in 0..SLOPE_ITERATIONS {
        let (slope, band) = psd_slope(planes, &z)?;
        let delta = target - slope;
        if delta.abs() <= TOLERANCE * target.abs() {
            break;
        }
        let f0 = (band.0 * band.1).sqrt();
        let mut spectrum = fft.forward(&z);
        spectrum
            .par_chunks_mut(h)
            .enumerate()
            .for_each(|(kx, column)| {
                for (ky, v) in column.iter_mut().enumerate() {
                    let fx = kx as f64 / (w as f64 * d);
                    let fy = signed_frequency_index(ky, h) / (h as f64 * d);
                    let f = fx.hypot(fy);
                    if f > 0.0 {
                        *v *= (f / f0).powf(delta / 2.0);
                    }
                }
            });
        z = fft.inverse(spectrum);
    }
    Ok(z)
}

/// Step 3 of the module doc: heights with the target skewness and kurtosis — the cubic of the
/// standardised heights, or, when that cannot reach the targets, of their Gaussian scores
/// ([`super::histogram`]; Fleishman's method proper, whose reach from a Gaussian is wide).
fn remap_moments(z: &[f64], ssk: Option<f64>, sku: Option<f64>) -> Result<Vec<f64>> {
    let (mean, variance) = mean_variance(z);
    let sigma = variance.sqrt().max(f64::MIN_POSITIVE);
    let x: Vec<f64> = z.iter().map(|v| (v - mean) / sigma).collect();
    let (current_ssk, current_sku) = standard_moments(&x);
    let target = (ssk.unwrap_or(current_ssk), sku.unwrap_or(current_sku));
    let remapped =
        fit_cubic(&x, target).or_else(|| fit_cubic(&GaussianTransform::gaussianise(&x), target));
    let Some(y) = remapped else {
        return Err(Error::parameter(
            if ssk.is_some() { "ssk" } else { "sku" },
            format!(
                "Ssk {:.3}, Sku {:.3} from this texture's Ssk {current_ssk:.3}, Sku \
                 {current_sku:.3}: no monotone height remap reaches them (it would fold the \
                 surface)",
                target.0, target.1
            ),
        ));
    };
    let (y_mean, y_variance) = mean_variance(&y);
    let y_sigma = y_variance.sqrt().max(f64::MIN_POSITIVE);
    Ok(y.into_iter()
        .map(|v| mean + sigma * (v - y_mean) / y_sigma)
        .collect())
}

/// `x + c·x² + d·x³` with the target (skewness, kurtosis), `c` and `d` by damped Newton steps
/// from the identity; `None` if they are not reached or the cubic is not monotone over `x`.
fn fit_cubic(x: &[f64], target: (f64, f64)) -> Option<Vec<f64>> {
    let remapped = |(c, d): (f64, f64)| -> Vec<f64> {
        x.par_iter()
            .map(|x| x + c * x * x + d * x * x * x)
            .collect()
    };
    let residual = |p: (f64, f64)| {
        let (s, k) = standard_moments(&remapped(p));
        (s - target.0, k - target.1)
    };
    let reached = |r: (f64, f64)| {
        r.0.abs() <= TOLERANCE * target.0.abs().max(0.1) && r.1.abs() <= TOLERANCE * target.1
    };
    let mut p = (0.0, 0.0);
    let mut r = residual(p);
    for _ in 0..60 {
        if reached(r) {
            break;
        }
        let step = 1e-6;
        let rc = residual((p.0 + step, p.1));
        let rd = residual((p.0, p.1 + step));
        let jacobian = [
            [(rc.0 - r.0) / step, (rd.0 - r.0) / step],
            [(rc.1 - r.1) / step, (rd.1 - r.1) / step],
        ];
        let det = jacobian[0][0] * jacobian[1][1] - jacobian[0][1] * jacobian[1][0];
        if det.is_nan() || det.abs() <= 1e-14 {
            return None;
        }
        let dc = (jacobian[1][1] * r.0 - jacobian[0][1] * r.1) / det;
        let dd = (jacobian[0][0] * r.1 - jacobian[1][0] * r.0) / det;
        // Damped, so one step cannot jump past a fold of the cubic.
        let damping = (0.2 / dc.hypot(dd)).min(1.0);
        p = (p.0 - damping * dc, p.1 - damping * dd);
        r = residual(p);
    }
    if !reached(r) {
        return None;
    }
    // The cubic's slope 1 + 2c·x + 3d·x² must stay positive over the heights.
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let slope = |x: f64| 1.0 + 2.0 * p.0 * x + 3.0 * p.1 * x * x;
    let vertex = if p.1 != 0.0 { -p.0 / (3.0 * p.1) } else { lo };
    let monotone = [lo, hi, vertex.clamp(lo, hi)]
        .into_iter()
        .all(|x| slope(x) > 0.0);
    monotone.then(|| remapped(p))
}

/// Skewness and kurtosis of `x`.
fn standard_moments(x: &[f64]) -> (f64, f64) {
    let (mean, variance) = mean_variance(x);
    let n = x.len() as f64;
    let (m3, m4) = x.iter().fold((0.0, 0.0), |(a, b), v| {
        let d = v - mean;
        (a + d * d * d, b + d * d * d * d)
    });
    (m3 / n / variance.powf(1.5), m4 / n / (variance * variance))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bicubic_sampling_of_a_periodic_field_wraps_without_a_seam() {
        // A wave that repeats over the field: sampled half a pixel outside the border, the
        // wrapped interpolation equals the wave there (to Keys' cubic accuracy).
        let (w, h) = (32, 8);
        let k = std::f64::consts::TAU / w as f64;
        let field: Vec<f64> = (0..w * h).map(|i| (k * (i % w) as f64).sin()).collect();
        for x in [-0.5, 31.5, 12.25] {
            let got = bicubic_wrapped(&field, (w, h), x, 3.0);
            assert!((got - (k * x).sin()).abs() < 2e-3, "{x}: {got}");
        }
    }

    #[test]
    fn the_moment_remap_reaches_reachable_targets_and_refuses_a_fold() {
        // A skewed, non-symmetric sample.
        let z: Vec<f64> = (0..5000)
            .map(|i| {
                let u = ((i * 7919) % 5000) as f64 / 5000.0 + 1e-4;
                -u.ln() + 0.1 * (i as f64 * 0.37).sin()
            })
            .collect();
        let out = remap_moments(&z, Some(0.3), Some(3.2)).unwrap();
        let (mean, variance) = mean_variance(&out);
        let x: Vec<f64> = out.iter().map(|v| (v - mean) / variance.sqrt()).collect();
        let (s, k) = standard_moments(&x);
        assert!((s - 0.3).abs() < 0.01 && (k - 3.2).abs() < 0.02, "{s} {k}");
        assert!(remap_moments(&z, Some(-3.0), Some(40.0)).is_err());
    }
}
