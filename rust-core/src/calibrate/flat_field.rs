//! Fitting the flat field ([`crate::capture::flat_field`]) to images of a flat white target.
//!
//! For each LED the gain `g_k(x, y) = I_k(x, y) / (s_k(x, y)·ẑ)` — the white card's image over
//! what the light model predicts for it — is fitted in the Legendre basis of
//! [`FlatField`]. For distant lights `s_k·ẑ` is constant and this is the classic flat field of
//! the thesis (W. W. Chi, M.S. thesis, Carnegie Mellon University, 2019;
//! `docs/methods/references.md`), `I'_k = I_k / f_k · mean(f_k)`, up to the normalisation
//! below. Legendre polynomials are near-orthogonal on the pixel grid, so the normal equations stay well conditioned up to
//! degree 8.
//!
//! **Normalisation.** All LEDs jointly: the mean of `g` over the field and over the LEDs is 1.
//! The field mean of a Legendre expansion is its `c_00` (every `P_n`, n ≥ 1, averages to zero
//! on `[−1, 1]`), so the mean of the LEDs' `c_00` is 1. Joint rather than per-LED normalisation
//! keeps the relative LED brightnesses in `g_k` — so correcting them out is the point — and
//! keeps the corrected intensities on the scale of the white target, so albedo stays meaningful.
//! A white card fitted with the dark frame of its own capture corrects LED brightness and lobe
//! but not ambient light: the dark frame removes that.
//!
//! **Robustness.** The fit uses every 4th pixel in each direction (the gain is smooth) and three
//! rounds of reweighting that drop points whose residual exceeds 3 robust sigmas
//! (1.4826 · median absolute deviation), so paper texture and dust do not pull the fit.

use nalgebra::{DMatrix, DVector};

use crate::capture::flat_field::{basis, coefficient_count, u_of, v_of, FlatField, MAX_DEGREE};
use crate::capture::Capture;
use crate::color::luminance;
use crate::error::{Error, Result};
use crate::heightfield::check_pixel_size_mm;
use crate::lights::{LightModel, SamplePlane};
use crate::stats::inlier_band;

/// The total degree of the gain polynomials unless another is asked for: the thesis' degree 5.
pub const DEFAULT_DEGREE: usize = 5;

/// Subsampling step of the fit, in pixels per direction.
const STEP: usize = 4;

/// Reweighting rounds after the first least-squares fit.
const ROBUST_ROUNDS: usize = 3;

/// Weighted least squares of `ratios ≈ rows·c` over the points with `keep`, by normal equations.
fn solve(rows: &DMatrix<f64>, ratios: &DVector<f64>, keep: &[bool]) -> Option<DVector<f64>> {
    let n = rows.ncols();
    let mut ata = DMatrix::<f64>::zeros(n, n);
    let mut atb = DVector::<f64>::zeros(n);
    for (p, _) in keep.iter().enumerate().filter(|(_, &k)| k) {
        let a = rows.row(p);
        for r in 0..n {
            atb[r] += a[r] * ratios[p];
            for c in r..n {
                ata[(r, c)] += a[r] * a[c];
            }
        }
    }
    for r in 0..n {
        for c in 0..r {
            ata[(r, c)] = ata[(c, r)];
        }
    }
    ata.cholesky().map(|ch| ch.solve(&atb))
}

/// Largest accepted RMS residual of a white image from its fitted smooth gain, relative to the
/// gain: paper texture and dust stay near 1–3 % (and are rejected as outliers), while a target
/// that is not a uniform white card — noise, a printed pattern, a textured sample — is far above.
pub const MAX_RESIDUAL_PERCENT: f64 = 10.0;

/// Largest accepted share of a white image that the robust fit rejects (dust, scratches): a
/// patterned target loses far more.
pub const MAX_REJECTED_PERCENT: f64 = 20.0;

/// Largest accepted fraction of saturated samples in a white image: a clipped card has no gain
/// to measure.
pub const MAX_SATURATED_PERCENT: f64 = 0.5;

/// A fitted flat field and how well each LED's smooth gain explains its white image.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatFieldFit {
    /// The gains.
    pub field: FlatField,
    /// Per LED, the RMS residual of the kept points relative to the mean gain, percent.
    pub residual_percent: Vec<f64>,
}

/// Fits the flat field to white-target images: `white[k]` is the grey linear image under LED k,
/// row-major `width × height`, dark frame already subtracted. Refused when an image is not a
/// uniform white target (residual above [`MAX_RESIDUAL_PERCENT`]).
pub fn fit(
    white: &[Vec<f32>],
    width: usize,
    height: usize,
    model: &LightModel,
    pixel_size_mm: f64,
    degree: usize,
) -> Result<FlatFieldFit> {
    if degree > MAX_DEGREE {
        return Err(Error::parameter(
            "flat-field degree",
            format!("{degree} given; 0..={MAX_DEGREE} is accepted"),
        ));
    }
    if white.len() != model.len() {
        return Err(Error::parameter(
            "white images",
            format!("{} given for {} lights", white.len(), model.len()),
        ));
    }
    if width == 0 || height == 0 {
        return Err(Error::parameter(
            "image size",
            format!("{width} × {height}"),
        ));
    }
    check_pixel_size_mm(pixel_size_mm)?;
    if let Some((k, image)) = white
        .iter()
        .enumerate()
        .find(|(_, im)| im.len() != width * height)
    {
        return Err(Error::parameter(
            "white images",
            format!(
                "image {k} has {} values, expected {width} × {height} = {}",
                image.len(),
                width * height
            ),
        ));
    }
    let plane = SamplePlane {
        width,
        height,
        pixel_size_mm,
    };
    // Sample at the centre of each STEP × STEP block so the grid is symmetric about the image.
    let cols: Vec<usize> = (STEP / 2..width).step_by(STEP).collect();
    let rows_idx: Vec<usize> = (STEP / 2..height).step_by(STEP).collect();
    let (cols, rows_idx) = if cols.is_empty() || rows_idx.is_empty() {
        ((0..width).collect(), (0..height).collect())
    } else {
        (cols, rows_idx)
    };
    let points: Vec<(usize, usize)> = rows_idx
        .iter()
        .flat_map(|&r| cols.iter().map(move |&c| (c, r)))
        .collect();
    let n = coefficient_count(degree);
    if points.len() < 2 * n {
        return Err(Error::parameter(
            "image size",
            format!("{width} × {height} is too small for a degree-{degree} flat field"),
        ));
    }
    let mut design = DMatrix::<f64>::zeros(points.len(), n);
    let mut row = Vec::with_capacity(n);
    for (p, &(c, r)) in points.iter().enumerate() {
        basis(u_of(c, width), v_of(r, height), degree, &mut row);
        for (q, b) in row.iter().enumerate() {
            design[(p, q)] = *b;
        }
    }
    let mut coefficients = Vec::with_capacity(white.len());
    let mut residual_percent = Vec::with_capacity(white.len());
    for (k, image) in white.iter().enumerate() {
        let mut ratios = DVector::<f64>::zeros(points.len());
        for (p, &(c, r)) in points.iter().enumerate() {
            let (x, y) = plane.position_mm(c, r);
            let predicted = model.irradiance(k, x, y).z;
            if predicted.is_nan() || predicted <= 0.0 {
                return Err(Error::parameter(
                    "light model",
                    format!("light {k} predicts irradiance {predicted} at pixel ({c}, {r}); a flat field needs every LED to light the whole target"),
                ));
            }
            ratios[p] = f64::from(image[r * width + c]) / predicted;
        }
        let singular = || {
            Error::parameter(
                "white images",
                format!("image {k}: the flat-field fit is singular (too many rejected points)"),
            )
        };
        let mut keep: Vec<bool> = ratios.iter().map(|r| r.is_finite()).collect();
        let mut c = solve(&design, &ratios, &keep).ok_or_else(singular)?;
        for _ in 0..ROBUST_ROUNDS {
            // Residuals of every point against the current fit, so a wrongly dropped point can
            // come back; the scale is from the kept points.
            let residual = &ratios - &design * &c;
            let residuals: Vec<f64> = residual.iter().copied().collect();
            let (mid, limit) = inlier_band(&residuals, &keep);
            if limit.is_nan() || limit <= 0.0 {
                break; // exact fit: nothing to reject
            }
            keep = residual
                .iter()
                .map(|r| r.is_finite() && (r - mid).abs() <= limit)
                .collect();
            c = solve(&design, &ratios, &keep).ok_or_else(singular)?;
        }
        let residual = &ratios - &design * &c;
        let kept: Vec<f64> = residual
            .iter()
            .zip(&keep)
            .filter(|(_, &k)| k)
            .map(|(r, _)| r * r)
            .collect();
        let rms = (kept.iter().sum::<f64>() / kept.len().max(1) as f64).sqrt();
        let percent = 100.0 * rms / c[0].abs();
        let rejected_percent =
            100.0 * keep.iter().filter(|&&k| !k).count() as f64 / keep.len() as f64;
        if percent.is_nan()
            || percent > MAX_RESIDUAL_PERCENT
            || rejected_percent > MAX_REJECTED_PERCENT
        {
            return Err(Error::parameter(
                "white images",
                format!(
                    "image {k} is not a uniform white target: {rejected_percent:.0} % of it departs from a smooth gain (at most {MAX_REJECTED_PERCENT} %) and the rest by {percent:.1} % RMS (at most {MAX_RESIDUAL_PERCENT} %); photograph a clean, matte white card"
                ),
            ));
        }
        residual_percent.push(percent);
        coefficients.push(c.iter().copied().collect::<Vec<f64>>());
    }
    let mean_c00 = coefficients.iter().map(|c| c[0]).sum::<f64>() / coefficients.len() as f64;
    if !(mean_c00 > 0.0 && mean_c00.is_finite()) {
        return Err(Error::parameter(
            "white images",
            format!("mean flat-field gain {mean_c00}; the white images must be lit"),
        ));
    }
    for c in &mut coefficients {
        c.iter_mut().for_each(|x| *x /= mean_c00);
    }
    Ok(FlatFieldFit {
        field: FlatField {
            degree,
            width,
            height,
            coefficients,
            illuminant_rgb: None,
        },
        residual_percent,
    })
}

/// Fits the flat field to a capture of a white card under the capture's own light model: the
/// Rec. 709 luminance of its linear, dark-subtracted images (any `flat_field` the capture
/// carries is applied first, so pass one without). Images saturated at more than
/// [`MAX_SATURATED_PERCENT`] of their samples are refused, named.
pub fn fit_capture(capture: &Capture, degree: usize) -> Result<FlatFieldFit> {
    let (width, height) = (capture.width(), capture.height());
    for (frame, name) in capture.frames().iter().zip(&capture.manifest().images) {
        let saturated = frame.saturated_samples();
        let percent = 100.0 * saturated as f64 / frame.samples_len().max(1) as f64;
        if percent > MAX_SATURATED_PERCENT {
            return Err(Error::Image {
                path: capture
                    .source()
                    .map_or_else(|| name.into(), |dir| dir.join(name)),
                message: format!(
                    "is saturated in {percent:.1} % of its samples (at most {MAX_SATURATED_PERCENT} %): lower the exposure or the LED brightness for the white card"
                ),
            });
        }
    }
    let mut white = vec![vec![0f32; width * height]; capture.frames().len()];
    let mut colour_sum = [0f64; 3];
    for row in 0..height {
        for (k, rgb) in capture.linear_row_rgb(row).chunks_exact(width).enumerate() {
            for (out, &pixel) in white[k][row * width..(row + 1) * width].iter_mut().zip(rgb) {
                *out = luminance(pixel);
                for (sum, c) in colour_sum.iter_mut().zip(pixel) {
                    *sum += f64::from(c);
                }
            }
        }
    }
    let model = capture.manifest().lights.clone();
    let mut fitted = fit(
        &white,
        width,
        height,
        &model,
        capture.manifest().pixel_size_mm,
        degree,
    )?;
    // The white card's mean colour is the LEDs' as this camera sees it (the card is neutral):
    // the illuminant of the dichromatic solvers, scaled to unit luminance.
    let grey = f64::from(luminance(colour_sum.map(|c| c as f32)));
    if grey > 0.0 && colour_sum.iter().all(|&c| c > 0.0) {
        fitted.field.illuminant_rgb = Some(colour_sum.map(|c| c / grey));
    }
    Ok(fitted)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    use crate::capture::flat_field::Correction;
    use crate::lights::Ring;
    use crate::sim::Rng;

    const W: usize = 320;
    const H: usize = 240;
    const PIXEL_MM: f64 = 0.03;
    const GAINS: [f64; 8] = [1.2, 0.85, 1.0, 0.8, 1.15, 0.95, 1.05, 0.9];

    fn model() -> LightModel {
        LightModel::Ring(Ring {
            count: 8,
            radius_mm: 10.25,
            height_mm: 20.0,
            first_azimuth_deg: 0.0,
        })
    }

    /// What the light model does not know: LED gain, a lobe brighter toward the LED's side,
    /// vignetting. Unnormalised.
    fn true_gain(k: usize, col: usize, row: usize) -> f64 {
        let (u, v) = (u_of(col, W), v_of(row, H));
        let azimuth = (45.0 * k as f64).to_radians();
        GAINS[k]
            * (1.0 + 0.1 * (u * azimuth.cos() + v * azimuth.sin()))
            * (1.0 - 0.15 * (u * u + v * v))
    }

    /// White target images: ρ = 0.8, optional 2 % multiplicative texture and dust specks.
    fn render(model: &LightModel, texture: bool, dust: bool) -> Vec<Vec<f32>> {
        let plane = SamplePlane {
            width: W,
            height: H,
            pixel_size_mm: PIXEL_MM,
        };
        // One texture shared by all LEDs: it is the paper's, not the light's.
        let mut rng = Rng::new(7);
        let paper: Vec<f64> = (0..W * H)
            .map(|_| {
                if texture {
                    1.0 + 0.02 * rng.normal()
                } else {
                    1.0
                }
            })
            .collect();
        let specks = [
            (40, 30),
            (200, 100),
            (150, 200),
            (290, 60),
            (10, 220),
            (160, 120),
        ];
        (0..model.len())
            .map(|k| {
                let mut image = vec![0f32; W * H];
                for row in 0..H {
                    for col in 0..W {
                        let (x, y) = plane.position_mm(col, row);
                        let mut rho = 0.8 * paper[row * W + col];
                        if dust
                            && specks
                                .iter()
                                .any(|&(c, r)| col.abs_diff(c) <= 2 && row.abs_diff(r) <= 2)
                        {
                            rho *= 0.2;
                        }
                        image[row * W + col] =
                            (rho * model.irradiance(k, x, y).z * true_gain(k, col, row)) as f32;
                    }
                }
                image
            })
            .collect()
    }

    #[test]
    fn fit_recovers_led_gain_lobe_and_vignetting_and_ignores_dust() {
        let model = model();
        let dusty = fit(&render(&model, true, true), W, H, &model, PIXEL_MM, 5)
            .unwrap()
            .field;
        let clean = fit(&render(&model, true, false), W, H, &model, PIXEL_MM, 5)
            .unwrap()
            .field;
        let mean_truth = (0..8)
            .flat_map(|k| (0..H).flat_map(move |r| (0..W).map(move |c| true_gain(k, c, r))))
            .sum::<f64>()
            / (8 * W * H) as f64;
        let (mut sum_sq, mut worst, mut worst_dust) = (0.0, 0f64, 0f64);
        for k in 0..8 {
            for row in 0..H {
                for col in 0..W {
                    let g = dusty.gain(k, col, row);
                    let truth = true_gain(k, col, row) / mean_truth;
                    let e = g / truth - 1.0;
                    sum_sq += e * e;
                    worst = worst.max(e.abs());
                    worst_dust = worst_dust.max((g / clean.gain(k, col, row) - 1.0).abs());
                }
            }
        }
        let rms = (sum_sq / (8 * W * H) as f64).sqrt();
        eprintln!("flat field: rms {rms:.2e}, max {worst:.2e}, dust effect max {worst_dust:.2e}");
        assert!(rms < 0.005, "rms {rms}");
        assert!(worst < 0.02, "max {worst}");
        assert!(worst_dust < 0.003, "dust moved the fit by {worst_dust}");
    }

    #[test]
    fn corrected_white_matches_the_light_model_up_to_a_constant() {
        let model = model();
        let white = render(&model, false, false);
        let correction = Correction::new(fit(&white, W, H, &model, PIXEL_MM, 5).unwrap().field);
        let plane = SamplePlane {
            width: W,
            height: H,
            pixel_size_mm: PIXEL_MM,
        };
        let mut ratios = Vec::new();
        for (k, image) in white.iter().enumerate() {
            let mut inverse = vec![0f32; W];
            for row in 0..H {
                let mut values = image[row * W..(row + 1) * W].to_vec();
                correction.inverse_gains(k, row, 0..W, &mut inverse);
                values.iter_mut().zip(&inverse).for_each(|(v, g)| *v *= g);
                for (col, v) in values.iter().enumerate() {
                    let (x, y) = plane.position_mm(col, row);
                    ratios.push(f64::from(*v) / model.irradiance(k, x, y).z);
                }
            }
        }
        let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
        let worst = ratios
            .iter()
            .map(|r| (r / mean - 1.0).abs())
            .fold(0.0, f64::max);
        eprintln!("corrected ratio: mean {mean:.4}, max deviation {worst:.2e}");
        assert!(worst < 0.01, "{worst}");
        // Joint normalisation keeps the albedo scale: ρ times the mean true gain.
        assert!((mean - 0.8).abs() < 0.1, "{mean}");
    }

    #[test]
    fn json_round_trip_and_parameter_errors() {
        let model = model();
        let white = render(&model, true, false);
        let field = fit(&white, W, H, &model, PIXEL_MM, 3).unwrap().field;
        let text = serde_json::to_string(&field.to_json()).unwrap();
        let back = FlatField::from_json(&serde_json::from_str(&text).unwrap()).unwrap();
        // Exact through text (serde_json's float_roundtrip).
        assert_eq!(back, field);
        assert!(FlatField::from_json(&json!({"format": "other"})).is_err());
        let mut bad = field.to_json();
        bad["coefficients"][0] = json!([1.0]);
        assert!(FlatField::from_json(&bad).is_err());
        // The white card's colour travels with the gains, and must be 3 positive numbers.
        let tinted = FlatField {
            illuminant_rgb: Some([1.1, 1.0, 0.8]),
            ..field.clone()
        };
        let back = FlatField::from_json(&tinted.to_json()).unwrap();
        assert_eq!(back.illuminant_rgb, Some([1.1, 1.0, 0.8]));
        for wrong in [json!([1.0, 1.0]), json!([1.0, 0.0, 1.0]), json!("white")] {
            let mut bad = tinted.to_json();
            bad["illuminant_rgb"] = wrong;
            let message = FlatField::from_json(&bad).unwrap_err();
            assert!(message.contains("illuminant_rgb"), "{message}");
        }

        assert!(fit(&white, W, H, &model, PIXEL_MM, 9).is_err());
        assert!(fit(&white[..7], W, H, &model, PIXEL_MM, 3).is_err());
        let mut short = white.clone();
        short[2].pop();
        assert!(fit(&short, W, H, &model, PIXEL_MM, 3).is_err());
        let below = LightModel::Points {
            positions_mm: vec![nalgebra::Vector3::new(0.0, 0.0, -5.0); 8],
            intensities: vec![1.0; 8],
        };
        assert!(fit(&white, W, H, &below, PIXEL_MM, 3).is_err());
    }

    #[test]
    fn a_target_that_is_not_a_uniform_card_is_refused_and_a_clean_one_reports_its_residual() {
        let model = model();
        let clean = fit(&render(&model, true, true), W, H, &model, PIXEL_MM, 5).unwrap();
        assert!(
            clean.residual_percent.iter().all(|&r| r < 3.0),
            "{:?}",
            clean.residual_percent
        );
        let mut rng = Rng::new(9);
        let noise: Vec<Vec<f32>> = (0..8)
            .map(|_| (0..W * H).map(|_| rng.uniform(0.0, 1.0) as f32).collect())
            .collect();
        let refused = fit(&noise, W, H, &model, PIXEL_MM, 5)
            .unwrap_err()
            .to_string();
        assert!(refused.contains("not a uniform white target"), "{refused}");
    }
}
