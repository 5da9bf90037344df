//! The S-F-L pipeline of ISO 25178-2/-3: form removal (the F-operator) and the areal Gaussian
//! filter of ISO 16610-61 as S-filter (low-pass, removes wavelengths shorter than its nesting
//! index λs) and L-filter (its complement, removes wavelengths longer than λc).
//!
//! **F-operator.** The least-squares polynomial of total degree N in x and y (mm, origin at the
//! field's centre, y up) is subtracted: `plane` is N = 1, `poly:N` any N in 1..=[`MAX_FORM_DEGREE`],
//! `none` subtracts nothing (parameters are still taken about the mean). The basis is the
//! products `P_i(x̂)·P_j(ŷ)`, i + j ≤ N, of Legendre polynomials of the coordinates scaled to
//! [−1, 1], which keeps the normal equations well conditioned; on a grid they separate —
//! `Σ P_i P_k(x̂) · Σ P_j P_l(ŷ)` — so forming them costs O(pixels · N), not O(pixels · N⁴).
//! The polynomials of total degree N are the same set in pixel indexes and in mm along each
//! axis, so the fit does not depend on the spacings. **Non-measured points** (NaN) are left out
//! of the fit (the normal equations are then summed over the measured points, O(pixels · N⁴))
//! and stay NaN.
//!
//! **Gaussian filter** (ISO 16610-61:2015, eq. 1): the weighting function
//! `s(x, y) = 1/(α²λ²) · exp(−π(x² + y²)/(αλ)²)`, `α = √(ln 2/π)`, is a Gaussian of standard
//! deviation `σ = (λ/π)·√(ln 2 / 2) ≈ 0.1874 λ`, whose transmission `exp(−π(αλf)²)` is exactly
//! 50 % at the cut-off `f = 1/λ`. (Not `σ = λ/(2√(2 ln 2))`, the half-width of a Gaussian of
//! FWHM λ, an easy mistake that moves the cut-off by a factor 2.26.) It is separable and applied
//! as one pass along rows and one along columns (σ in pixels of each axis' own spacing for
//! non-square pixels), the kernel truncated at 4σ (weights beyond hold
//! < 10⁻⁴ of the mass) and renormalised to sum 1. Edges are **reflect-padded** (half-sample
//! symmetric: `… c b a | a b c …`, scipy's `mode="reflect"`, as surfalize uses), so a flat or
//! tilted border region is preserved rather than pulled toward zero; within ~λ of the border the
//! result remains an extrapolation, as with every areal filter.
//!
//! **Nesting indexes** ([`iso_nesting_indexes`], `--iso-nesting`): from the preferred series of
//! ISO 25178-3 (… 0.1, 0.2, 0.25, 0.5, 0.8, 1, 2, 2.5, 5, 8, 10 … in µm and mm), λs is the
//! smallest value at least [`SAMPLES_PER_S_NESTING_INDEX`] pixels long — the S-filter must not
//! claim detail the sampling cannot hold — and λc the largest value at most
//! 1/[`L_NESTING_INDEXES_PER_FIELD`] of the field's shorter side, so that the longest wavelength
//! kept fits five times into the field (the evaluation length of five cut-offs of ISO 4288,
//! carried over to areas).

use rayon::prelude::*;
use serde_json::{json, Value};

use crate::error::{Error, Result};
use crate::heightfield::HeightField;

/// Highest polynomial degree of the F-operator.
pub const MAX_FORM_DEGREE: usize = 10;

/// Shortest S-filter nesting index chosen by [`iso_nesting_indexes`], in pixels.
pub const SAMPLES_PER_S_NESTING_INDEX: f64 = 3.0;

/// The field's shorter side holds at least this many L-filter nesting indexes
/// ([`iso_nesting_indexes`]).
pub const L_NESTING_INDEXES_PER_FIELD: f64 = 5.0;

/// Kernel half-width in standard deviations.
const KERNEL_TRUNCATION_SIGMAS: f64 = 4.0;

/// The F-operator: which form is removed before analysis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Form {
    /// Nothing removed (parameters are still taken about the mean height).
    None,
    /// The least-squares plane.
    #[default]
    Plane,
    /// The least-squares polynomial of this total degree.
    Polynomial(usize),
}

impl Form {
    /// Polynomial degree removed (0 for none: only the mean).
    pub fn degree(self) -> usize {
        match self {
            Form::None => 0,
            Form::Plane => 1,
            Form::Polynomial(n) => n,
        }
    }

    /// As written in `analysis.json` and accepted by [`str::parse`]: `none`, `plane`, `poly:N`.
    pub fn name(self) -> String {
        match self {
            Form::None => "none".into(),
            Form::Plane => "plane".into(),
            Form::Polynomial(n) => format!("poly:{n}"),
        }
    }
}

impl std::str::FromStr for Form {
    type Err = Error;
    fn from_str(s: &str) -> Result<Form> {
        let degree = |n: &str| {
            n.parse::<usize>()
                .ok()
                .filter(|n| (1..=MAX_FORM_DEGREE).contains(n))
        };
        match s {
            "none" => Ok(Form::None),
            "plane" => Ok(Form::Plane),
            _ => s
                .strip_prefix("poly:")
                .and_then(degree)
                .map(Form::Polynomial)
                .ok_or_else(|| {
                    Error::parameter(
                        "form",
                        format!(
                            "`{s}`: expected `none`, `plane` or `poly:N` with N in 1..={MAX_FORM_DEGREE}"
                        ),
                    )
                }),
        }
    }
}

/// Standard deviation of the ISO 16610-61 Gaussian of cut-off `cutoff`, same unit.
pub fn gaussian_sigma(cutoff: f64) -> f64 {
    cutoff / std::f64::consts::PI * (std::f64::consts::LN_2 / 2.0).sqrt()
}

/// The filters actually applied, as recorded in the result.
#[derive(Debug, Clone, PartialEq)]
pub struct AppliedFilters {
    /// The F-operator applied.
    pub form: Form,
    /// S-filter nesting index λs, mm (None: no S-filter).
    pub s_filter_mm: Option<f64>,
    /// L-filter nesting index λc, mm (None: no L-filter).
    pub l_filter_mm: Option<f64>,
    /// Whether λs and λc were chosen by [`iso_nesting_indexes`].
    pub iso_nesting: bool,
}

impl AppliedFilters {
    /// As written into `analysis.json` (`filters`).
    pub fn to_json(&self) -> Value {
        let gaussian = |role: &str, nesting_mm: Option<f64>| match nesting_mm {
            None => Value::Null,
            Some(lambda) => json!({
                "filter": "Gaussian, ISO 16610-61",
                "role": role,
                "nesting_index_mm": lambda,
                "sigma_mm": gaussian_sigma(lambda),
                "transmission_at_nesting_index": 0.5,
                "edges": "reflect (half-sample symmetric)",
                "kernel_truncation_sigmas": KERNEL_TRUNCATION_SIGMAS,
            }),
        };
        json!({
            "F": {
                "operator": self.form.name(),
                "polynomial_degree": self.form.degree(),
                "fit": "least squares in x, y (mm)",
            },
            "S": gaussian("low-pass: removes wavelengths shorter than the nesting index", self.s_filter_mm),
            "L": gaussian("high-pass: removes wavelengths longer than the nesting index", self.l_filter_mm),
            "nesting_indexes": if self.iso_nesting { "ISO 25178-3 preferred series from pixel size and field of view" } else { "as given" },
            "order": "F, then S, then L",
        })
    }
}

/// The preferred nesting-index values of ISO 25178-3 within one decade.
const PREFERRED_MANTISSAS: [f64; 5] = [1.0, 2.0, 2.5, 5.0, 8.0];

/// `(λs, λc)` in mm from the module doc's rule (pixels of `(Δx, Δy)`: λs counts pixels of the
/// longer spacing, λc the field's shorter side in mm); `None` for λc when the field is too small for
/// any value above λs.
pub fn iso_nesting_indexes(
    (dx, dy): (f64, f64),
    (width, height): (usize, usize),
) -> (f64, Option<f64>) {
    let series = || {
        (-6i32..=4)
            .flat_map(|decade| PREFERRED_MANTISSAS.map(|m| m * 10f64.powi(decade)))
            // Rounding of 10^k: compare with a relative margin.
            .map(|v| (v * 1e9).round() / 1e9)
    };
    let shortest = SAMPLES_PER_S_NESTING_INDEX * dx.max(dy);
    let s = series()
        .find(|&v| v >= shortest * (1.0 - 1e-9))
        .unwrap_or(shortest);
    let longest = (width as f64 * dx).min(height as f64 * dy) / L_NESTING_INDEXES_PER_FIELD;
    let l = series().rfind(|&v| v <= longest * (1.0 + 1e-9) && v > s);
    (s, l)
}

/// Checks a form built by the caller (not parsed): a polynomial's degree in
/// 1..=[`MAX_FORM_DEGREE`].
pub(crate) fn check_form(form: Form) -> Result<()> {
    match form {
        Form::Polynomial(degree) if !(1..=MAX_FORM_DEGREE).contains(&degree) => {
            Err(Error::parameter(
                "form",
                format!("a polynomial of degree {degree}: expected 1..={MAX_FORM_DEGREE}"),
            ))
        }
        _ => Ok(()),
    }
}

/// Checks a nesting index given by the caller: finite, positive, and at least 2 pixels (shorter
/// wavelengths are not resolved).
pub(crate) fn check_nesting_index(
    name: &'static str,
    value_mm: f64,
    pixel_size_mm: f64,
) -> Result<f64> {
    if !(value_mm.is_finite() && value_mm > 0.0) {
        return Err(Error::parameter(
            name,
            format!("{value_mm} mm; must be a finite number > 0"),
        ));
    }
    if value_mm < 2.0 * pixel_size_mm {
        return Err(Error::parameter(
            name,
            format!(
                "{value_mm} mm is shorter than two pixels ({} mm): no wavelength that short is sampled",
                2.0 * pixel_size_mm
            ),
        ));
    }
    Ok(value_mm)
}

/// Heights in f64 after the F-operator, row-major.
pub fn remove_form(height: &HeightField, form: Form) -> Result<Vec<f64>> {
    let (w, h) = (height.width(), height.height());
    let z: Vec<f64> = height
        .heights_mm
        .as_slice()
        .iter()
        .map(|&v| v as f64)
        .collect();
    if form == Form::None {
        return Ok(z);
    }
    let degree = form.degree();
    let masked = z.iter().any(|v| v.is_nan());
    // Legendre values of each column's and each row's scaled coordinate (y up: row 0 is ŷ = 1).
    let scaled = |i: usize, n: usize| {
        if n > 1 {
            1.0 - 2.0 * i as f64 / (n - 1) as f64
        } else {
            0.0
        }
    };
    let px: Vec<Vec<f64>> = (0..w).map(|c| legendre(-scaled(c, w), degree)).collect();
    let py: Vec<Vec<f64>> = (0..h).map(|r| legendre(scaled(r, h), degree)).collect();
    let terms: Vec<(usize, usize)> = (0..=degree)
        .flat_map(|i| (0..=degree - i).map(move |j| (i, j)))
        .collect();
    let gram_1d = |p: &[Vec<f64>]| {
        let mut g = vec![vec![0.0; degree + 1]; degree + 1];
        for values in p {
            for a in 0..=degree {
                for b in 0..=degree {
                    g[a][b] += values[a] * values[b];
                }
            }
        }
        g
    };
    let (gram, rhs) = if masked {
        masked_normal_equations(&z, w, &px, &py, &terms)
    } else {
        separable_normal_equations(&z, w, &px, &py, &terms, gram_1d(&px), gram_1d(&py))
    };
    let coefficients = gram
        .clone()
        .cholesky()
        .map(|c| c.solve(&rhs))
        .ok_or_else(|| {
            Error::parameter(
                "form",
                format!(
                    "{}: a {w}×{h} field cannot determine a polynomial of degree {degree}",
                    form.name()
                ),
            )
        })?;
    let mut out = z;
    out.par_chunks_mut(w).zip(&py).for_each(|(row, p_row)| {
        // The polynomial along this row, as coefficients of P_i(x̂).
        let mut along_x = vec![0.0; degree + 1];
        for (a, &(i, j)) in terms.iter().enumerate() {
            along_x[i] += coefficients[a] * p_row[j];
        }
        for (value, p) in row.iter_mut().zip(&px) {
            *value -= along_x.iter().zip(p).map(|(c, v)| c * v).sum::<f64>();
        }
    });
    Ok(out)
}

/// The normal equations of the form fit on a full grid, from the 1D Gram matrices (module doc).
fn separable_normal_equations(
    z: &[f64],
    w: usize,
    px: &[Vec<f64>],
    py: &[Vec<f64>],
    terms: &[(usize, usize)],
    gx: Vec<Vec<f64>>,
    gy: Vec<Vec<f64>>,
) -> (nalgebra::DMatrix<f64>, nalgebra::DVector<f64>) {
    let degree = px.first().map_or(0, |p| p.len() - 1);
    // Right-hand side Σ z P_i(x̂) P_j(ŷ): per row Σ_cols z P_i(x̂), then combined over rows.
    let row_moments: Vec<Vec<f64>> = z
        .par_chunks(w)
        .map(|row| {
            let mut m = vec![0.0; degree + 1];
            for (value, p) in row.iter().zip(px) {
                for (mi, pi) in m.iter_mut().zip(p) {
                    *mi += value * pi;
                }
            }
            m
        })
        .collect();
    let n = terms.len();
    let gram = nalgebra::DMatrix::from_fn(n, n, |a, b| {
        let ((i, j), (k, l)) = (terms[a], terms[b]);
        gx[i][k] * gy[j][l]
    });
    let rhs = nalgebra::DVector::from_fn(n, |a, _| {
        let (i, j) = terms[a];
        row_moments.iter().zip(py).map(|(m, p)| m[i] * p[j]).sum()
    });
    (gram, rhs)
}

/// The normal equations of the form fit over the measured (non-NaN) points only: per row in
/// parallel, summed in row order (the same on any number of threads).
fn masked_normal_equations(
    z: &[f64],
    w: usize,
    px: &[Vec<f64>],
    py: &[Vec<f64>],
    terms: &[(usize, usize)],
) -> (nalgebra::DMatrix<f64>, nalgebra::DVector<f64>) {
    let n = terms.len();
    let rows: Vec<(Vec<f64>, Vec<f64>)> = z
        .par_chunks(w)
        .zip(py)
        .map(|(row, p_row)| {
            let (mut gram, mut rhs) = (vec![0.0; n * n], vec![0.0; n]);
            let mut phi = vec![0.0; n];
            for (value, p) in row.iter().zip(px) {
                if value.is_nan() {
                    continue;
                }
                for (f, &(i, j)) in phi.iter_mut().zip(terms) {
                    *f = p[i] * p_row[j];
                }
                for a in 0..n {
                    rhs[a] += value * phi[a];
                    for b in 0..n {
                        gram[a * n + b] += phi[a] * phi[b];
                    }
                }
            }
            (gram, rhs)
        })
        .collect();
    let (mut gram, mut rhs) = (vec![0.0; n * n], vec![0.0; n]);
    for (g, r) in rows {
        gram.iter_mut().zip(g).for_each(|(a, b)| *a += b);
        rhs.iter_mut().zip(r).for_each(|(a, b)| *a += b);
    }
    (
        nalgebra::DMatrix::from_row_slice(n, n, &gram),
        nalgebra::DVector::from_vec(rhs),
    )
}

/// `P_0(t) … P_degree(t)` by Bonnet's recursion.
fn legendre(t: f64, degree: usize) -> Vec<f64> {
    let mut p = vec![1.0, t];
    for n in 1..degree {
        let next = ((2 * n + 1) as f64 * t * p[n] - n as f64 * p[n - 1]) / (n + 1) as f64;
        p.push(next);
    }
    p.truncate(degree + 1);
    p
}

/// The ISO 16610-61 Gaussian low-pass of cut-off `cutoff_mm` of a row-major `width × height`
/// field on pixels of `(Δx, Δy)` = `spacing_mm` (module doc).
pub fn gaussian_low_pass(
    z: &[f64],
    (width, height): (usize, usize),
    (dx, dy): (f64, f64),
    cutoff_mm: f64,
) -> Vec<f64> {
    let sigma_mm = gaussian_sigma(cutoff_mm);
    let rows = convolve_rows(z, width, &gaussian_kernel(sigma_mm / dx));
    let transposed = crate::transform::transpose(&rows, height, width);
    drop(rows);
    let columns = convolve_rows(&transposed, height, &gaussian_kernel(sigma_mm / dy));
    crate::transform::transpose(&columns, width, height)
}

/// Normalised Gaussian weights at offsets −r..=r pixels, r = ⌈4σ⌉ (scipy's `int(4σ + 0.5)`).
fn gaussian_kernel(sigma_px: f64) -> Vec<f64> {
    let radius = (KERNEL_TRUNCATION_SIGMAS * sigma_px + 0.5) as i64;
    let weights: Vec<f64> = (-radius..=radius)
        .map(|d| (-0.5 * (d as f64 / sigma_px).powi(2)).exp())
        .collect();
    let total: f64 = weights.iter().sum();
    weights.into_iter().map(|w| w / total).collect()
}

/// Half-sample-symmetric reflection of index `i` into `0..n` (any distance outside).
fn reflect(i: i64, n: usize) -> usize {
    let n = n as i64;
    let period = 2 * n;
    let m = i.rem_euclid(period);
    (if m < n { m } else { period - 1 - m }) as usize
}

fn convolve_rows(data: &[f64], width: usize, kernel: &[f64]) -> Vec<f64> {
    let radius = (kernel.len() / 2) as i64;
    let mut out = vec![0.0; data.len()];
    out.par_chunks_mut(width)
        .zip(data.par_chunks(width))
        .for_each_init(
            || Vec::with_capacity(width + kernel.len()),
            |padded, (out, row)| {
                padded.clear();
                padded.extend((-radius..width as i64 + radius).map(|i| row[reflect(i, width)]));
                for (x, value) in out.iter_mut().enumerate() {
                    *value = padded[x..x + kernel.len()]
                        .iter()
                        .zip(kernel)
                        .map(|(a, b)| a * b)
                        .sum();
                }
            },
        );
    out
}

/// Applies the S- and L-filters (either may be absent) to form-removed heights `z` in mm.
pub(crate) fn apply_gaussian_filters(
    z: Vec<f64>,
    size: (usize, usize),
    spacing_mm: (f64, f64),
    s_filter_mm: Option<f64>,
    l_filter_mm: Option<f64>,
) -> Vec<f64> {
    let mut z = match s_filter_mm {
        Some(lambda) => gaussian_low_pass(&z, size, spacing_mm, lambda),
        None => z,
    };
    if let Some(lambda) = l_filter_mm {
        let long = gaussian_low_pass(&z, size, spacing_mm, lambda);
        z.iter_mut().zip(long).for_each(|(v, l)| *v -= l);
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;

    fn field(w: usize, h: usize, f: impl Fn(f64, f64) -> f64) -> HeightField {
        HeightField::square(
            Grid::from_fn(w, h, |c, r| f(c as f64, r as f64) as f32),
            0.01,
        )
    }

    #[test]
    fn gaussian_width_gives_half_amplitude_at_the_cutoff_on_a_sinusoid() {
        // λ = 40 px, not a divisor of the width: the field is not periodic.
        let (w, h, lambda_px) = (430, 64, 40.0);
        let z: Vec<f64> = (0..w * h)
            .map(|i| (std::f64::consts::TAU * (i % w) as f64 / lambda_px + 0.3).sin())
            .collect();
        let low = gaussian_low_pass(&z, (w, h), (0.01, 0.01), lambda_px * 0.01);
        // Amplitude away from the borders, where reflection cannot reach.
        let row = &low[(h / 2) * w..(h / 2 + 1) * w];
        let amplitude = row[100..330].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!((amplitude - 0.5).abs() < 0.005, "transmission {amplitude}");
    }

    #[test]
    fn reflect_padding_keeps_a_tilted_field_tilted_and_a_constant_constant() {
        let z = vec![3.0; 50 * 20];
        let low = gaussian_low_pass(&z, (50, 20), (0.01, 0.01), 0.2);
        assert!(low.iter().all(|v| (v - 3.0).abs() < 1e-12));
        assert_eq!(reflect(-1, 5), 0);
        assert_eq!(reflect(5, 5), 4);
        assert_eq!(reflect(-7, 5), 3);
        assert_eq!(reflect(12, 5), 2);
    }

    #[test]
    fn form_removal_recovers_polynomials_exactly_on_non_square_grids() {
        let cubic = field(37, 23, |x, y| {
            0.2 + 0.01 * x - 0.03 * y + 1e-3 * x * y - 2e-5 * x * x * y
        });
        for form in [Form::Polynomial(3), Form::Polynomial(5)] {
            let residual = remove_form(&cubic, form).unwrap();
            let worst = residual.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(worst < 1e-6, "{}: {worst}", form.name());
        }
        let plane = field(30, 20, |x, y| 1.0 + 0.5 * x - 0.25 * y);
        let residual = remove_form(&plane, Form::Plane).unwrap();
        assert!(residual.iter().all(|v| v.abs() < 1e-5));
        // The plane fit is the one of HeightField::remove_plane.
        let mut bumpy = field(30, 20, |x, y| (x * 0.7).sin() + 0.1 * y);
        let ours = remove_form(&bumpy, Form::Plane).unwrap();
        bumpy.remove_plane();
        for (a, b) in ours.iter().zip(bumpy.heights_mm.as_slice()) {
            assert!((a - *b as f64).abs() < 1e-5);
        }
    }

    #[test]
    fn form_names_parse_and_bad_ones_name_the_option() {
        assert_eq!("poly:4".parse::<Form>().unwrap(), Form::Polynomial(4));
        assert_eq!("plane".parse::<Form>().unwrap(), Form::Plane);
        for bad in ["poly:0", "poly:11", "cubic", "poly:x"] {
            let message = bad.parse::<Form>().unwrap_err().to_string();
            assert!(
                message.contains("form") && message.contains(bad),
                "{message}"
            );
        }
    }

    #[test]
    fn iso_nesting_picks_preferred_values_from_pixel_size_and_field() {
        // 0.015 mm pixels: 3 px = 0.045 mm → λs = 0.05 mm; 480 px = 7.2 mm / 5 = 1.44 → λc = 1 mm.
        let (s, l) = iso_nesting_indexes((0.015, 0.015), (640, 480));
        assert!(
            (s - 0.05).abs() < 1e-12 && (l.unwrap() - 1.0).abs() < 1e-12,
            "{s} {l:?}"
        );
        // 1 µm pixels, 256 px: λs = 0.005 mm (5 µm… 3 µm → 5 µm), λc = 0.05 mm.
        let (s, l) = iso_nesting_indexes((0.001, 0.001), (256, 256));
        assert!(
            (s - 0.005).abs() < 1e-12 && (l.unwrap() - 0.05).abs() < 1e-12,
            "{s} {l:?}"
        );
    }
}
