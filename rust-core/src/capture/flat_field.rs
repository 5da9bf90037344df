//! The flat-field model: per-LED smooth gains that a capture's images are divided by.
//!
//! The light model ([`crate::lights`]) predicts how a flat white Lambertian target of albedo ρ
//! is lit: under LED k its image is `I_k(x, y) = ρ · s_k(x, y)·ẑ`, with `s_k` the irradiance
//! vector (direction and inverse-square falloff, 1 at the image centre). The flat field carries
//! only what the model leaves out — LED brightness differences, the emission lobe (anisotropy)
//! and vignetting — as a smooth gain `g_k(x, y)` per LED, and a capture image is corrected by
//! `I'_k = I_k / g_k` right after dark subtraction ([`crate::capture::Capture`]). The fit to a
//! white card is [`crate::calibrate::flat_field`].
//!
//! **Basis.** `g_k(u, v) = Σ c_ij P_i(u) P_j(v)` over `i + j ≤ degree` (Legendre polynomials
//! `P_n`, degree 0..=8), with `u = 2·(col + 0.5)/W − 1`, `v = 1 − 2·(row + 0.5)/H` (y up), both in
//! `[−1, 1]`. Coefficients are stored in the order `i` outer ascending, `j` inner ascending:
//! `(0,0), (0,1), …, (0,d), (1,0), …, (1,d−1), …, (d,0)` — `(d+1)(d+2)/2` per LED.
//!
//! **Where it lives.** The coefficients (not images) are stored as `flat_field` in
//! `capture.json` or the device profile (format [`FORMAT`], see [`FlatField::to_json`]).

use std::ops::Range;

use serde_json::{json, Value};

/// Format tag of [`FlatField::to_json`].
pub const FORMAT: &str = "microtexture-flatfield/1";

/// Highest accepted polynomial degree.
pub const MAX_DEGREE: usize = 8;

/// Per-LED smooth gains in a Legendre basis (see the module doc for order and normalisation).
#[derive(Debug, Clone, PartialEq)]
pub struct FlatField {
    /// Total degree of the Legendre basis, 0..=[`MAX_DEGREE`].
    pub degree: usize,
    /// Image size the `u, v` coordinates are scaled to.
    pub width: usize,
    /// Image height (rows) the `v` coordinate is scaled to.
    pub height: usize,
    /// Per LED, `(degree+1)(degree+2)/2` coefficients.
    pub coefficients: Vec<Vec<f64>>,
    /// The LEDs' colour as the camera sees it: the white card's mean linear RGB scaled to unit
    /// luminance (optional `illuminant_rgb` in the JSON; absent in flat fields written before
    /// it, and then the solvers take white). Used by the dichromatic solvers
    /// ([`crate::solve::dichromatic`]).
    pub illuminant_rgb: Option<[f64; 3]>,
}

/// Number of coefficients of a total-degree-`degree` basis.
pub fn coefficient_count(degree: usize) -> usize {
    (degree + 1) * (degree + 2) / 2
}

/// `P_0(t) … P_degree(t)` by Bonnet's recurrence.
fn legendre(t: f64, degree: usize, out: &mut [f64]) {
    out[0] = 1.0;
    if degree >= 1 {
        out[1] = t;
    }
    for n in 1..degree {
        let nf = n as f64;
        out[n + 1] = ((2.0 * nf + 1.0) * t * out[n] - nf * out[n - 1]) / (nf + 1.0);
    }
}

pub(crate) fn u_of(col: usize, width: usize) -> f64 {
    2.0 * (col as f64 + 0.5) / width as f64 - 1.0
}

pub(crate) fn v_of(row: usize, height: usize) -> f64 {
    1.0 - 2.0 * (row as f64 + 0.5) / height as f64
}

/// The basis row at `(u, v)` in coefficient order.
pub(crate) fn basis(u: f64, v: f64, degree: usize, out: &mut Vec<f64>) {
    let mut pu = [0.0; MAX_DEGREE + 1];
    let mut pv = [0.0; MAX_DEGREE + 1];
    legendre(u, degree, &mut pu);
    legendre(v, degree, &mut pv);
    out.clear();
    for (i, a) in pu[..=degree].iter().enumerate() {
        out.extend(pv[..=degree - i].iter().map(|b| a * b));
    }
}

impl FlatField {
    /// `Σ_j c_ij P_j(v)` for each `i`: a row's gain is then a 1-D polynomial in `u`.
    fn row_polynomial(&self, k: usize, row: usize) -> [f64; MAX_DEGREE + 1] {
        let d = self.degree;
        let mut pv = [0.0; MAX_DEGREE + 1];
        legendre(v_of(row, self.height), d, &mut pv);
        let mut out = [0.0; MAX_DEGREE + 1];
        let mut coefficients = self.coefficients[k].iter();
        for (i, o) in out.iter_mut().enumerate().take(d + 1) {
            *o = pv[..=d - i]
                .iter()
                .zip(coefficients.by_ref())
                .map(|(p, c)| p * c)
                .sum();
        }
        out
    }

    /// Gain of LED `k` at pixel `(col, row)`.
    pub fn gain(&self, k: usize, col: usize, row: usize) -> f64 {
        let mut pu = [0.0; MAX_DEGREE + 1];
        legendre(u_of(col, self.width), self.degree, &mut pu);
        let poly = self.row_polynomial(k, row);
        pu[..=self.degree]
            .iter()
            .zip(&poly)
            .map(|(p, c)| p * c)
            .sum()
    }

    /// The coefficients as the `flat_field` object of a manifest (format [`FORMAT`]).
    pub fn to_json(&self) -> Value {
        let mut value = json!({
            "format": FORMAT,
            "degree": self.degree,
            "width": self.width,
            "height": self.height,
            "coefficients": self.coefficients,
        });
        if let Some(rgb) = self.illuminant_rgb {
            value["illuminant_rgb"] = json!(rgb);
        }
        value
    }

    /// Reads a `flat_field` object; the message says which part is malformed.
    pub fn from_json(value: &Value) -> Result<FlatField, String> {
        let format = value.get("format").and_then(Value::as_str);
        if format != Some(FORMAT) {
            return Err(format!(
                "flat field: format {format:?}, expected \"{FORMAT}\""
            ));
        }
        let size = |name: &str| -> Result<usize, String> {
            value
                .get(name)
                .and_then(Value::as_u64)
                .map(|n| n as usize)
                .ok_or_else(|| format!("flat field: \"{name}\" must be a non-negative integer"))
        };
        let degree = size("degree")?;
        let width = size("width")?;
        let height = size("height")?;
        if degree > MAX_DEGREE {
            return Err(format!("flat field: degree {degree} (0..={MAX_DEGREE})"));
        }
        if width == 0 || height == 0 {
            return Err(format!("flat field: image size {width} × {height}"));
        }
        let leds = value
            .get("coefficients")
            .and_then(Value::as_array)
            .ok_or("flat field: \"coefficients\" must be an array per LED")?;
        let n = coefficient_count(degree);
        let coefficients = leds
            .iter()
            .enumerate()
            .map(|(k, led)| {
                let c: Option<Vec<f64>> = led
                    .as_array()
                    .map(|a| a.iter().map(Value::as_f64).collect())
                    .unwrap_or(None);
                match c {
                    Some(c) if c.len() == n => Ok(c),
                    _ => Err(format!(
                        "flat field: coefficients of LED {k} must be {n} numbers for degree {degree}"
                    )),
                }
            })
            .collect::<Result<Vec<_>, String>>()?;
        let illuminant_rgb = match value.get("illuminant_rgb") {
            None => None,
            Some(rgb) => {
                let values: Option<Vec<f64>> = rgb
                    .as_array()
                    .map(|a| a.iter().map(Value::as_f64).collect())
                    .unwrap_or(None);
                match values.as_deref() {
                    Some(&[r, g, b]) if [r, g, b].iter().all(|c| c.is_finite() && *c > 0.0) => {
                        Some([r, g, b])
                    }
                    _ => return Err(
                        "flat field: \"illuminant_rgb\" must be 3 positive numbers (linear RGB)"
                            .into(),
                    ),
                }
            }
        };
        Ok(FlatField {
            degree,
            width,
            height,
            coefficients,
            illuminant_rgb,
        })
    }
}

/// A [`FlatField`] ready to divide image spans: the Legendre basis of every column is
/// evaluated once, so a pixel costs `degree + 1` multiply-adds.
#[derive(Debug, Clone)]
pub struct Correction {
    field: FlatField,
    /// `P_i(u(col))` at `[col·(degree + 1) + i]`.
    column_basis: Vec<f64>,
}

impl Correction {
    /// Evaluates the column basis of `field` once.
    pub fn new(field: FlatField) -> Correction {
        let terms = field.degree + 1;
        let mut column_basis = vec![0.0; field.width * terms];
        for (col, basis) in column_basis.chunks_exact_mut(terms).enumerate() {
            legendre(u_of(col, field.width), field.degree, basis);
        }
        Correction {
            field,
            column_basis,
        }
    }

    /// The flat field being applied.
    pub fn field(&self) -> &FlatField {
        &self.field
    }

    /// Writes `1 / gain` of LED `k` at the columns `columns` of image row `row` into `out`.
    pub fn inverse_gains(&self, k: usize, row: usize, columns: Range<usize>, out: &mut [f32]) {
        let terms = self.field.degree + 1;
        let poly = self.field.row_polynomial(k, row);
        let basis = &self.column_basis[columns.start * terms..columns.end * terms];
        for (v, pu) in out.iter_mut().zip(basis.chunks_exact(terms)) {
            let gain: f64 = pu.iter().zip(&poly).map(|(p, c)| p * c).sum();
            *v = (1.0 / gain) as f32;
        }
    }
}
