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
//! **Synthesis**: `u = m + F⁻¹(|t̂| · e^{iθ})` with `e^{iθ} = ŵ/|ŵ|` the phase of the DFT of
//! Gaussian white noise `w` — uniform and Hermitian-symmetric, so `u` is real — the same phase
//! for the height and every albedo channel (the paper's colour RPN, which keeps the channels'
//! cross-correlation: grooves stay dark). The autocorrelation of `u` is that of the spot for
//! lags within the source; `u` repeats only with the FFT size, the smallest length ≥ the
//! requested one with prime factors 2, 3, 5, 7 (the output is its top-left window).
//!
//! Structure (the phase of a weave) is not kept: quilting ([`super::quilting`]) is for that.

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

/// The spot spectrum and mean of every channel of `planes` at FFT size `fft` (module doc).
pub(crate) fn spot_spectra(planes: &Planes, fft: (usize, usize)) -> [(Vec<Complex<f64>>, f64); 4] {
    let spot_size = (planes.width.min(fft.0), planes.height.min(fft.1));
    let spot = planes.centred_crop(spot_size);
    let transform = RealFft2d::new(spot_size, fft);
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
        let mut centred: Vec<f64> = spot.channels[c]
            .iter()
            .enumerate()
            .map(|(i, v)| (v - mean) * taper_x[i % spot_size.0] * taper_y[i / spot_size.0])
            .collect();
        // Parseval: the output's mean square is Σ spot² / N_out.
        let energy = centred.iter().map(|v| v * v).sum::<f64>();
        let gain =
            (source_variance * (fft.0 * fft.1) as f64 / energy.max(f64::MIN_POSITIVE)).sqrt();
        centred.iter_mut().for_each(|v| *v *= gain);
        (transform.forward(&centred), mean)
    })
}

/// The unit-modulus phase `ŵ/|ŵ|` of seeded white noise at FFT size `fft` (half plane, as
/// [`RealFft2d::forward`]).
pub(crate) fn random_phase_field(fft: (usize, usize), seed: u64) -> Vec<Complex<f64>> {
    let mut rng = Rng::new(seed);
    let noise: Vec<f64> = (0..fft.0 * fft.1).map(|_| rng.normal()).collect();
    let mut phase = RealFft2d::new(fft, fft).forward(&noise);
    for v in &mut phase {
        let modulus = v.norm();
        *v = if modulus > 0.0 {
            *v / modulus
        } else {
            Complex::new(1.0, 0.0)
        };
    }
    phase
}

/// `mean + F⁻¹(spectrum)` at FFT size `fft`, cropped to `size` (top-left).
pub(crate) fn synthesise(
    spectrum: Vec<Complex<f64>>,
    mean: f64,
    fft: (usize, usize),
    size: (usize, usize),
) -> Vec<f64> {
    let field = RealFft2d::new(fft, fft).inverse(spectrum);
    (0..size.1)
        .flat_map(|r| {
            field[r * fft.0..r * fft.0 + size.0]
                .iter()
                .map(|v| v + mean)
        })
        .collect()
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
            .iter_mut()
            .zip(&phase)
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
