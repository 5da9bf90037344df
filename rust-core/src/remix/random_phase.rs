//! Random-phase noise (B. Galerne, Y. Gousseau and J.-M. Morel, "Random phase textures: theory
//! and synthesis", IEEE Trans. Image Process. 20(1), 2011): a stochastic texture (sandpaper,
//! leather, bead-blasted metal) is, to the eye and to its spectrum, a Gaussian field with the
//! source's power spectrum; keeping the DFT modulus and replacing the phase by a random one
//! synthesises a new sample of it, of any size.
//!
//! **Spot** (§4 of the paper, "asymptotic discrete spot noise"): per channel (height —
//! levelled first — and each albedo channel), the source minus its mean `m` (a source side
//! longer than the output's cropped to it, centred), tapered to zero at its borders (a Hann
//! taper over [`TAPER_FRACTION`] of each side at each end) and zero-padded to the output's FFT
//! size. The taper is what keeps the border cross out of the spectrum here: a spot cut off
//! sharply has a jump at its edge, which adds slope energy (5 % more Sdq on a rendered twill).
//! The paper's periodic component ([`crate::periodic`]) would do the same at no padding, but it
//! changes the autocorrelation by as much (Sal +5 % on rendered sandpaper), which a taper of
//! this width does not (its own autocorrelation is ~1 at the lags of Sal). The spot is scaled
//! so that the output has the source's own variance — by Parseval the output's mean square is
//! `Σ spot² / N_out`.
//!
//! **Synthesis**: `u = m + F⁻¹(|t̂| · e^{iθ})` with `e^{iθ}` a uniform random phase —
//! Hermitian-symmetric, so `u` is real — the same phase for the height and every albedo channel
//! (the paper's colour RPN, which keeps the channels' cross-correlation: grooves stay dark). The
//! phase is drawn in the frequency domain ([`random_phase_field`]): it has the law of the phase
//! of the DFT of Gaussian white noise (independent and uniform on the half plane; ±1 where a
//! bin is its own conjugate), without transforming a noise field. The autocorrelation of `u` is
//! that of the spot for lags within the source; `u` repeats only with the FFT size, the smallest
//! length ≥ the requested one with prime factors 2, 3, 5, 7 (the output is its top-left window).
//!
//! **Precision**: the transforms run in f32, on every core (the heights' and the albedo's own
//! precision; the spot's energy and the variance gain in f64).
//!
//! Structure (the phase of a weave) is not kept: quilting ([`super::quilting`]) is for that.

use rayon::prelude::*;
use realfft::num_complex::Complex;
use serde_json::json;

use super::{check_output_pixels, check_source, mean_variance, provenance, Planes};
use crate::error::Result;
use crate::heightfield::Edges;
use crate::rng::Rng;
use crate::texture::Texture;
use crate::transform::{smooth_length, RealFft2d};

/// Share of each side over which the spot is tapered at each end.
pub const TAPER_FRACTION: f64 = 0.1;

/// The FFT size that synthesises an output of `size` (module doc).
pub(crate) fn fft_size((w, h): (usize, usize)) -> (usize, usize) {
    (smooth_length(w), smooth_length(h))
}

/// A half-plane spectrum in f32 ([`RealFft2d::forward`]'s layout: column-major, `fft.0 / 2 + 1`
/// columns of `fft.1` bins).
pub(crate) type Spectrum = Vec<Complex<f32>>;

/// The spot spectrum and mean of every channel of `planes` at FFT size `fft` (module doc).
pub(crate) fn spot_spectra(planes: &Planes, fft: (usize, usize)) -> [(Spectrum, f64); 4] {
    let spot_size = (planes.width.min(fft.0), planes.height.min(fft.1));
    let spot = planes.centred_crop(spot_size);
    let transform = RealFft2d::<f32>::new(spot_size, fft);
    let taper = |n: usize| -> Vec<f64> {
        let ramp = (TAPER_FRACTION * n as f64).round() as usize;
        (0..n)
            .map(|i| {
                let from_edge = i.min(n - 1 - i);
                if from_edge < ramp {
                    let t = (from_edge as f64 + 0.5) / ramp as f64;
                    0.5 * (1.0 - (std::f64::consts::PI * t).cos())
                } else {
                    1.0
                }
            })
            .collect()
    };
    let (taper_x, taper_y) = (taper(spot_size.0), taper(spot_size.1));
    std::array::from_fn(|c| {
        let (mean, source_variance) = mean_variance(&spot.channels[c]);
        let centred: Vec<f64> = spot.channels[c]
            .iter()
            .enumerate()
            .map(|(i, v)| (v - mean) * taper_x[i % spot_size.0] * taper_y[i / spot_size.0])
            .collect();
        // Parseval: the output's mean square is Σ spot² / N_out.
        let energy = centred.iter().map(|v| v * v).sum::<f64>();
        let gain =
            (source_variance * (fft.0 * fft.1) as f64 / energy.max(f64::MIN_POSITIVE)).sqrt();
        let scaled: Vec<f32> = centred.iter().map(|v| (v * gain) as f32).collect();
        (transform.forward(&scaled), mean)
    })
}

/// A uniform random phase at FFT size `fft` (half plane, as [`RealFft2d::forward`]), the law of
/// the phase of white noise's DFT (module doc), deterministic in `seed`: each column of bins
/// has its own generator, so the columns are drawn in parallel.
pub(crate) fn random_phase_field((width, height): (usize, usize), seed: u64) -> Spectrum {
    let columns = width / 2 + 1;
    let mut phase = vec![Complex::new(1.0f32, 0.0); columns * height];
    phase
        .par_chunks_mut(height)
        .enumerate()
        .for_each(|(kx, column)| {
            // One stream per column from a hash of (seed, column): seeds a constant apart would
            // draw the same SplitMix64 stream shifted.
            let mut rng = Rng::new(crate::rng::hash(&[seed, kx as u64]));
            let mut angle = || (rng.next_f64() * std::f64::consts::TAU) as f32;
            // Columns 0 and width/2 (even width) are their own conjugates along ky.
            let self_conjugate = kx == 0 || (width % 2 == 0 && kx == width / 2);
            if !self_conjugate {
                for bin in column.iter_mut() {
                    let (sin, cos) = angle().sin_cos();
                    *bin = Complex::new(cos, sin);
                }
                return;
            }
            for ky in 0..height {
                let mirror = (height - ky) % height;
                if mirror == ky {
                    // A real bin: ±1.
                    column[ky] = Complex::new(
                        if angle() < std::f32::consts::PI {
                            1.0
                        } else {
                            -1.0
                        },
                        0.0,
                    );
                } else if ky < mirror {
                    let (sin, cos) = angle().sin_cos();
                    column[ky] = Complex::new(cos, sin);
                    column[mirror] = Complex::new(cos, -sin);
                }
            }
        });
    phase
}

/// `mean + F⁻¹(spectrum)` at FFT size `fft`, cropped to `size` (top-left).
pub(crate) fn synthesise(
    spectrum: Spectrum,
    mean: f64,
    fft: (usize, usize),
    size: (usize, usize),
) -> Vec<f64> {
    let field = RealFft2d::<f32>::new(fft, fft).inverse(spectrum);
    let mut out = vec![0.0; size.0 * size.1];
    out.par_chunks_mut(size.0)
        .zip(field.par_chunks(fft.0))
        .for_each(|(out, row)| {
            for (o, v) in out.iter_mut().zip(row) {
                *o = *v as f64 + mean;
            }
        });
    out
}

/// A random-phase sample of `texture` of `size` pixels (module doc), deterministic in `seed`.
pub fn random_phase(texture: &Texture, size: (usize, usize), seed: u64) -> Result<Texture> {
    check_source("source", texture)?;
    check_output_pixels("size_mm", size)?;
    let fft = fft_size(size);
    let planes = Planes::levelled(texture)?;
    let phase = random_phase_field(fft, seed);
    let mut out = Planes::zeroed(size, planes.pixel_size_mm);
    for (c, (mut spectrum, mean)) in spot_spectra(&planes, fft).into_iter().enumerate() {
        spectrum
            .par_iter_mut()
            .zip(phase.par_iter())
            .for_each(|(s, p)| *s = p * s.norm());
        out.channels[c] = synthesise(spectrum, mean, fft, size);
    }
    let d = planes.pixel_size_mm;
    let provenance = provenance(
        "remix grow",
        &[texture],
        json!({
            "method": "random-phase",
            "seed": seed,
            "width_mm": size.0 as f64 * d,
            "height_mm": size.1 as f64 * d,
            "repeat_px": [fft.0, fft.1],
        }),
    );
    let edges = if fft == size {
        Edges::Periodic
    } else {
        Edges::OneSided
    };
    out.into_texture(edges, provenance)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_random_phase_is_hermitian_so_its_field_transforms_back_to_it() {
        // Odd and even sides, both self-conjugate columns (0 and w/2) and rows (0 and h/2).
        for fft in [(12, 10), (15, 9), (8, 7), (9, 16)] {
            let phase = random_phase_field(fft, 7);
            assert!(phase.iter().all(|p| (p.norm() - 1.0).abs() < 1e-6));
            let field = RealFft2d::<f32>::new(fft, fft).inverse(phase.clone());
            let again = RealFft2d::<f32>::new(fft, fft).forward(&field);
            let worst = phase
                .iter()
                .zip(&again)
                .fold(0.0f32, |m, (a, b)| m.max((a - b).norm()));
            assert!(worst < 1e-4, "{fft:?}: {worst}");
            // Deterministic in the seed, and another seed draws another phase.
            assert_eq!(random_phase_field(fft, 7), phase);
            assert_ne!(random_phase_field(fft, 8), phase);
        }
    }

    #[test]
    fn the_phases_are_uniform() {
        // Eight sectors of the circle: Pearson's χ² of their counts against an eighth each
        // stays below 24.32, its 99.9th percentile for 7 degrees of freedom (the mirrored bins
        // of the self-conjugate columns, under 1 % of them, barely change that law). Columns
        // seeded a constant apart once drew one SplitMix64 stream shifted, and failed this.
        for seed in [3, 4] {
            let phase = random_phase_field((256, 256), seed);
            let mut sectors = [0usize; 8];
            for p in &phase {
                let angle = p.im.atan2(p.re).rem_euclid(std::f32::consts::TAU);
                sectors[((angle / std::f32::consts::TAU * 8.0) as usize).min(7)] += 1;
            }
            let expected = phase.len() as f64 / 8.0;
            let chi2: f64 = sectors
                .iter()
                .map(|&count| (count as f64 - expected).powi(2) / expected)
                .sum();
            assert!(chi2 < 24.32, "seed {seed}: χ² {chi2:.1}, {sectors:?}");
        }
    }
}
