//! Height parameters of ISO 25178-2:2021 §4.1 on the scale-limited surface `z` (mm), returned in
//! µm: `Sa = mean|z − z̄|`, `Sq = √mean (z − z̄)²`, `Ssk = mean (z − z̄)³ / Sq³`,
//! `Sku = mean (z − z̄)⁴ / Sq⁴` (the kurtosis itself, 3 for a Gaussian surface — Gwyddion
//! reports the *excess* kurtosis Sku − 3), `Sp = max (z − z̄)`, `Sv = −min (z − z̄)` (positive),
//! `Sz = Sp + Sv`. Means are over all pixels (the discrete form of the areal integrals, each
//! pixel one sample); heights are positive toward the camera, so peaks are up.

use serde_json::{json, Value};

/// µm per mm.
pub(crate) const UM_PER_MM: f64 = 1e3;

#[derive(Debug, Clone, Copy, PartialEq)]
/// The height parameters of ISO 25178-2.
pub struct HeightParameters {
    /// Arithmetic mean height, µm.
    pub sa_um: f64,
    /// Root-mean-square height, µm.
    pub sq_um: f64,
    /// Skewness (third standardised moment).
    pub ssk: f64,
    /// Kurtosis (fourth standardised moment; 3 for a Gaussian — Gwyddion reports Sku − 3).
    pub sku: f64,
    /// Maximum peak height, µm.
    pub sp_um: f64,
    /// Maximum pit depth, µm.
    pub sv_um: f64,
    /// Maximum height Sp + Sv, µm.
    pub sz_um: f64,
}

/// The height parameters of `z` (mm).
pub fn height_parameters(z: &[f64]) -> HeightParameters {
    let n = z.len().max(1) as f64;
    let mean = super::mean(z);
    let (abs, m2, m3, m4, lo, hi) = crate::stats::in_blocks(z, |block| {
        block.iter().fold(
            (0.0, 0.0, 0.0, 0.0, f64::INFINITY, f64::NEG_INFINITY),
            |(a, m2, m3, m4, lo, hi), &v| {
                let d = v - mean;
                let d2 = d * d;
                (
                    a + d.abs(),
                    m2 + d2,
                    m3 + d2 * d,
                    m4 + d2 * d2,
                    lo.min(d),
                    hi.max(d),
                )
            },
        )
    })
    .into_iter()
    .fold(
        (0.0, 0.0, 0.0, 0.0, f64::INFINITY, f64::NEG_INFINITY),
        |a, b| {
            (
                a.0 + b.0,
                a.1 + b.1,
                a.2 + b.2,
                a.3 + b.3,
                a.4.min(b.4),
                a.5.max(b.5),
            )
        },
    );
    let sq = (m2 / n).sqrt();
    let moment = |m: f64, power: i32| {
        if sq > 0.0 {
            m / n / sq.powi(power)
        } else {
            0.0
        }
    };
    HeightParameters {
        sa_um: abs / n * UM_PER_MM,
        sq_um: sq * UM_PER_MM,
        ssk: moment(m3, 3),
        sku: moment(m4, 4),
        sp_um: hi * UM_PER_MM,
        sv_um: -lo * UM_PER_MM,
        sz_um: (hi - lo) * UM_PER_MM,
    }
}

impl HeightParameters {
    pub(crate) fn write_json(&self, out: &mut serde_json::Map<String, Value>) {
        for (name, value) in [
            ("Sa_um", self.sa_um),
            ("Sq_um", self.sq_um),
            ("Ssk", self.ssk),
            ("Sku", self.sku),
            ("Sp_um", self.sp_um),
            ("Sv_um", self.sv_um),
            ("Sz_um", self.sz_um),
        ] {
            out.insert(name.into(), json!(value));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sinusoid_has_the_moments_of_the_arcsine_distribution() {
        // A sine of amplitude A over whole periods: Sa = 2A/π, Sq = A/√2, Ssk = 0, Sku = 1.5.
        let a = 0.002;
        let z: Vec<f64> = (0..4000)
            .map(|i| a * (std::f64::consts::TAU * i as f64 / 400.0 + 0.1).sin())
            .collect();
        let p = height_parameters(&z);
        assert!((p.sa_um / (2.0 * a / std::f64::consts::PI * 1e3) - 1.0).abs() < 1e-4);
        assert!((p.sq_um - a / 2f64.sqrt() * 1e3).abs() < 1e-9);
        assert!(p.ssk.abs() < 1e-9 && (p.sku - 1.5).abs() < 1e-9);
        assert!((p.sz_um - 4.0).abs() < 1e-3 && (p.sp_um - p.sv_um).abs() < 1e-3);
    }

    #[test]
    fn a_single_spike_is_a_peak_with_positive_skewness() {
        let mut z = vec![0.0; 100];
        z[7] = 0.001;
        let p = height_parameters(&z);
        assert!(p.ssk > 9.0 && p.sp_um > p.sv_um);
        assert!((p.sz_um - 1.0).abs() < 1e-12);
    }
}
