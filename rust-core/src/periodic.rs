//! The periodic + smooth decomposition (L. Moisan, "Periodic plus smooth image decomposition",
//! J. Math. Imaging Vis. 39, 2011): a field `u` that does not tile has jumps across opposite
//! borders, which a DFT sees as edges (a cross along the frequency axes) and a tiling sees as
//! seams. Writing `u = p + s`, with `s` smooth (its discrete 5-point Laplacian is zero inside and
//! it carries the border jumps) and `p` periodic, `ŝ(kx, ky) = v̂(kx, ky) / (2cos(2πkx/W) +
//! 2cos(2πky/H) − 4)` with `ŝ(0, 0) = 0` (so `p` keeps the mean of `u`), where `v` is zero except
//! on the border: `v = u(opposite) − u` across the first and last row and column. `v̂` needs only
//! two 1D FFTs (of the row and of the column jumps), so the decomposition costs the 2D FFTs of
//! `u` alone. Used by the spectra of [`crate::analysis`] and the seamless tiles of
//! [`crate::remix`].

use rayon::prelude::*;
use realfft::num_complex::Complex;
use realfft::RealFftPlanner;

use crate::transform::RealFft2d;

/// The periodic component `p` of the row-major `width × height` array `u`: same size, same
/// mean, and tiled with itself it has no jump across its borders beyond those inside it.
pub fn periodic_component(u: &[f64], (width, height): (usize, usize)) -> Vec<f64> {
    assert_eq!(u.len(), width * height, "array size");
    let fft = RealFft2d::new((width, height), (width, height));
    let smooth = smooth_component_spectrum(u, width, height);
    let mut spectrum = fft.forward(u);
    spectrum
        .par_iter_mut()
        .zip(&smooth)
        .for_each(|(u, s)| *u -= s);
    fft.inverse(spectrum)
}

/// `ŝ` of the decomposition (module doc) of the row-major `w × h` array `u`, on the half plane
/// of [`RealFft2d`], column-major.
pub(crate) fn smooth_component_spectrum(u: &[f64], w: usize, h: usize) -> Vec<Complex<f64>> {
    // Row jumps a(col) = u(last row) − u(first row) sit at rows 0 (+a) and H−1 (−a); column
    // jumps b(row) = u(row, last col) − u(row, first col) at columns 0 (+b) and W−1 (−b).
    let row_jump: Vec<f64> = (0..w).map(|c| u[(h - 1) * w + c] - u[c]).collect();
    let column_jump: Vec<f64> = (0..h).map(|r| u[r * w + w - 1] - u[r * w]).collect();
    let mut planner = RealFftPlanner::<f64>::new();
    let spectrum_of = |data: &[f64], planner: &mut RealFftPlanner<f64>| {
        let fft = planner.plan_fft_forward(data.len());
        let mut input = data.to_vec();
        let mut out = fft.make_output_vec();
        fft.process(&mut input, &mut out).expect("planned sizes");
        out
    };
    let a_hat = spectrum_of(&row_jump, &mut planner);
    // The column jumps need every row frequency, not only half: mirror by conjugation.
    let b_half = spectrum_of(&column_jump, &mut planner);
    let b_hat = |ky: usize| {
        if ky < b_half.len() {
            b_half[ky]
        } else {
            b_half[h - ky].conj()
        }
    };
    // Per-row and per-column factors, computed once (the trigonometry dominated the loop).
    let tau = std::f64::consts::TAU;
    let one = Complex::new(1.0, 0.0);
    let row_factors: Vec<(Complex<f64>, Complex<f64>, f64)> = (0..h)
        .map(|ky| {
            let angle = tau * ky as f64 / h as f64;
            (
                one - Complex::from_polar(1.0, angle),
                b_hat(ky),
                2.0 * angle.cos(),
            )
        })
        .collect();
    let mut s = vec![Complex::default(); (w / 2 + 1) * h];
    s.par_chunks_mut(h).enumerate().for_each(|(kx, column)| {
        let angle = tau * kx as f64 / w as f64;
        let (one_minus_ex, a, cos_x) = (
            one - Complex::from_polar(1.0, angle),
            a_hat[kx],
            2.0 * angle.cos(),
        );
        for (ky, (out, &(one_minus_ey, b, cos_y))) in
            column.iter_mut().zip(&row_factors).enumerate()
        {
            if kx == 0 && ky == 0 {
                continue;
            }
            // v̂ = a(kx)·(1 − e^{2πi ky/H}) + b(ky)·(1 − e^{2πi kx/W}): a row at H−1 carries the
            // phase e^{−2πi ky (H−1)/H} = e^{2πi ky/H}.
            *out = (a * one_minus_ey + b * one_minus_ex) / (cos_x + cos_y - 4.0);
        }
    });
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_smooth_component_from_two_1d_ffts_equals_the_2d_fft_of_the_border_image() {
        let (w, h) = (9, 6);
        let u: Vec<f64> = (0..w * h)
            .map(|i| ((i * 31 % 17) as f64).cos() + 0.05 * i as f64)
            .collect();
        let fast = smooth_component_spectrum(&u, w, h);
        // v: zero except the border jumps; ŝ = v̂ / (2cos + 2cos − 4).
        let mut v = vec![0.0; w * h];
        for c in 0..w {
            let jump = u[(h - 1) * w + c] - u[c];
            v[c] += jump;
            v[(h - 1) * w + c] -= jump;
        }
        for r in 0..h {
            let jump = u[r * w + w - 1] - u[r * w];
            v[r * w] += jump;
            v[r * w + w - 1] -= jump;
        }
        let v_hat = RealFft2d::new((w, h), (w, h)).forward(&v);
        let tau = std::f64::consts::TAU;
        for kx in 0..w / 2 + 1 {
            for ky in 0..h {
                let d = 2.0 * (tau * kx as f64 / w as f64).cos()
                    + 2.0 * (tau * ky as f64 / h as f64).cos()
                    - 4.0;
                let slow = if kx == 0 && ky == 0 {
                    Complex::default()
                } else {
                    v_hat[kx * h + ky] / d
                };
                assert!((fast[kx * h + ky] - slow).norm() < 1e-12, "({kx},{ky})");
            }
        }
    }

    #[test]
    fn the_periodic_component_tiles_and_differs_from_u_by_a_harmonic_field() {
        // A tilted, curved, non-symmetric field: p must keep the mean, have its 5-point
        // Laplacian equal to u's inside (s is harmonic there) and wrap without a jump larger
        // than its interior steps.
        let (w, h) = (23, 17);
        let u: Vec<f64> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f64, (i / w) as f64);
                0.3 * x - 0.1 * y + 0.02 * x * y + (0.7 * x).sin() * (0.4 * y + 1.0).cos()
            })
            .collect();
        let p = periodic_component(&u, (w, h));
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        assert!((mean(&p) - mean(&u)).abs() < 1e-12);
        let at = |v: &[f64], c: usize, r: usize| v[r * w + c];
        for r in 1..h - 1 {
            for c in 1..w - 1 {
                let laplacian = |v: &[f64]| {
                    at(v, c - 1, r) + at(v, c + 1, r) + at(v, c, r - 1) + at(v, c, r + 1)
                        - 4.0 * at(v, c, r)
                };
                assert!((laplacian(&p) - laplacian(&u)).abs() < 1e-9, "({c},{r})");
            }
        }
        let wrap_jump = (0..h).map(|r| (at(&p, w - 1, r) - at(&p, 0, r)).abs());
        let raw_jump = (0..h).map(|r| (at(&u, w - 1, r) - at(&u, 0, r)).abs());
        assert!(wrap_jump.fold(0.0, f64::max) < 0.2 * raw_jump.fold(0.0, f64::max));
    }
}
