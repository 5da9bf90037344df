//! Functional parameters of ISO 25178-2:2021 §4.4 from the areal material ratio curve (the
//! Abbott–Firestone curve), constructed as ISO 13565-2 / ISO 25178-2 Annex B and surfalize do:
//!
//! - **Curve**: the height `c(mr)` at [`CURVE_SAMPLES`] material ratios equally spaced over
//!   0..100 % — the `(1 − mr)` quantile of the heights, linearly interpolated between order
//!   statistics (numpy's default quantile) — so classes adapt to the data density.
//! - **Core** (`Sk`): the 40 % wide window of the curve whose secant has the smallest gradient
//!   (the first such window, sliding its start over the samples up to 60 %) locates the central
//!   region; the equivalent straight line is the least-squares line of the curve samples inside
//!   it. Its heights at 0 % and 100 % bound the core: `Sk` is their difference, `Smr1` and
//!   `Smr2` the material ratios where the curve crosses them.
//! - **Reduced peaks and dales**: `Spk = 2·A1/Smr1` and `Svk = 2·A2/(100 − Smr2)`, `A1` the area
//!   between the curve and the upper core height from 0 to `Smr1`, `A2` the one below the lower
//!   core height from `Smr2` to 100 % (trapezoidal rule over the samples, the integration limit
//!   at the sample closest in height); 0 when the zone is empty.
//! - **Volumes** at `p` = [`P_PERCENT`] and `q` = [`Q_PERCENT`] (ISO 25178-3 defaults): the
//!   material volume `Vm(mr)` above height `c(mr)` and the void volume `Vv(mr)` below it, per
//!   unit area, by the same trapezoidal rule: `Vmp = Vm(p)`, `Vmc = Vm(q) − Vm(p)`,
//!   `Vvv = Vv(q)`, `Vvc = Vv(p) − Vv(q)`. A volume per area in µm³/µm² is a height in µm, and
//!   1 ml/m² = 10⁻⁶ m³/m² = 1 µm, so the values in µm are the values in ml/m².

use serde_json::{json, Value};

use super::height::UM_PER_MM;
use crate::radix;

/// Samples of the material ratio curve (surfalize's default).
pub const CURVE_SAMPLES: usize = 10_000;
/// Width of the equivalent straight line's window, % (ISO 13565-2).
pub const CORE_WINDOW_PERCENT: f64 = 40.0;
/// Material ratio `p` of the volume parameters, %.
pub const P_PERCENT: f64 = 10.0;
/// Material ratio `q` of the volume parameters, %.
pub const Q_PERCENT: f64 = 80.0;

#[derive(Debug, Clone, Copy, PartialEq)]
/// The functional parameters of ISO 25178-2 (material ratio curve, p = 10 %, q = 80 %).
pub struct FunctionalParameters {
    /// Core height, µm.
    pub sk_um: f64,
    /// Reduced peak height, µm.
    pub spk_um: f64,
    /// Reduced dale height, µm.
    pub svk_um: f64,
    /// Material ratio at the top of the core, %.
    pub smr1_percent: f64,
    /// Material ratio at the bottom of the core, %.
    pub smr2_percent: f64,
    /// Peak material volume at p = 10 %, ml/m².
    pub vmp_ml_m2: f64,
    /// Core material volume between p = 10 % and q = 80 %, ml/m².
    pub vmc_ml_m2: f64,
    /// Core void volume between p = 10 % and q = 80 %, ml/m².
    pub vvc_ml_m2: f64,
    /// Dale void volume at q = 80 %, ml/m².
    pub vvv_ml_m2: f64,
}

/// The material ratio curve and its core line, for plots.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialRatioCurve {
    /// Material ratios, % (0..=100, equally spaced).
    pub material_ratio_percent: Vec<f64>,
    /// Heights at those ratios, µm (descending).
    pub height_um: Vec<f64>,
    /// The equivalent straight line `height = slope · mr + intercept` (µm, %).
    pub core_line: (f64, f64),
}

impl MaterialRatioCurve {
    /// The curve of heights `z` (mm).
    pub fn new(z: &[f64]) -> MaterialRatioCurve {
        let sorted = radix::sorted_by_total_order(z.iter().map(|v| v * UM_PER_MM));
        let last = (sorted.len() - 1) as f64;
        let material_ratio_percent: Vec<f64> = (0..CURVE_SAMPLES)
            .map(|k| 100.0 * k as f64 / (CURVE_SAMPLES - 1) as f64)
            .collect();
        let height_um = material_ratio_percent
            .iter()
            .map(|mr| {
                let position = (1.0 - mr / 100.0) * last;
                let below = position.floor() as usize;
                let above = (below + 1).min(sorted.len() - 1);
                let t = position - below as f64;
                sorted[below] + t * (sorted[above] - sorted[below])
            })
            .collect();
        let mut curve = MaterialRatioCurve {
            material_ratio_percent,
            height_um,
            core_line: (0.0, 0.0),
        };
        curve.core_line = curve.equivalent_line();
        curve
    }

    /// Height at material ratio `mr` %, linear between samples.
    pub fn height_at(&self, mr: f64) -> f64 {
        let step = 100.0 / (CURVE_SAMPLES - 1) as f64;
        let position = (mr / step).clamp(0.0, (CURVE_SAMPLES - 1) as f64);
        let below = (position.floor() as usize).min(CURVE_SAMPLES - 2);
        let t = position - below as f64;
        self.height_um[below] + t * (self.height_um[below + 1] - self.height_um[below])
    }

    /// Material ratio % at height `c` µm, linear between samples, clamped to 0..100.
    pub fn ratio_at(&self, c: f64) -> f64 {
        let h = &self.height_um;
        // Heights descend: the first sample at or below c.
        let after = h.partition_point(|&v| v > c);
        if after == 0 {
            return self.material_ratio_percent[0];
        }
        if after == h.len() {
            return self.material_ratio_percent[h.len() - 1];
        }
        let (h0, h1) = (h[after - 1], h[after]);
        let (m0, m1) = (
            self.material_ratio_percent[after - 1],
            self.material_ratio_percent[after],
        );
        if h0 == h1 {
            m0
        } else {
            m0 + (c - h0) / (h1 - h0) * (m1 - m0)
        }
    }

    /// Module doc, "Core".
    fn equivalent_line(&self) -> (f64, f64) {
        let mr = &self.material_ratio_percent;
        let mut best = (f64::NEG_INFINITY, 0usize);
        for (start, &m) in mr.iter().enumerate() {
            if m > 100.0 - CORE_WINDOW_PERCENT {
                break;
            }
            let secant = (self.height_at(m + CORE_WINDOW_PERCENT) - self.height_um[start])
                / CORE_WINDOW_PERCENT;
            // The curve descends: the smallest gradient is the largest (least negative) secant.
            if secant > best.0 {
                best = (secant, start);
            }
        }
        let start = best.1;
        let end = mr.partition_point(|&m| m <= mr[start] + CORE_WINDOW_PERCENT);
        let (xs, ys) = (&mr[start..end], &self.height_um[start..end]);
        let n = xs.len() as f64;
        let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
        let (sxy, sxx) = xs.iter().zip(ys).fold((0.0, 0.0), |(sxy, sxx), (x, y)| {
            (sxy + (x - mx) * (y - my), sxx + (x - mx) * (x - mx))
        });
        let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
        (slope, my - slope * mx)
    }

    /// Upper and lower core heights, µm.
    pub fn core_limits_um(&self) -> (f64, f64) {
        let (slope, intercept) = self.core_line;
        (intercept, slope * 100.0 + intercept)
    }

    /// Index of the sample closest in height to `c`.
    fn closest(&self, c: f64) -> usize {
        self.height_um
            .iter()
            .enumerate()
            .fold((0, f64::INFINITY), |best, (i, h)| {
                let d = (h - c).abs();
                if d < best.1 {
                    (i, d)
                } else {
                    best
                }
            })
            .0
    }

    /// `|∫ f(mr) dc|` over samples `range` by the trapezoidal rule.
    fn area(&self, range: std::ops::Range<usize>, f: impl Fn(f64) -> f64) -> f64 {
        let (m, h) = (&self.material_ratio_percent, &self.height_um);
        range
            .clone()
            .zip(range.skip(1))
            .map(|(i, j)| (h[j] - h[i]) * (f(m[i]) + f(m[j])) / 2.0)
            .sum::<f64>()
            .abs()
    }

    /// Material volume above the height at ratio `mr` %, per area (µm = ml/m²).
    pub fn material_volume(&self, mr: f64) -> f64 {
        self.area(0..self.closest(self.height_at(mr)), |m| m) / 100.0
    }

    /// Void volume below the height at ratio `mr` %, per area (µm = ml/m²).
    pub fn void_volume(&self, mr: f64) -> f64 {
        self.area(self.closest(self.height_at(mr))..CURVE_SAMPLES, |m| {
            100.0 - m
        }) / 100.0
    }

    /// Sk, Spk, Svk, Smr1, Smr2 and the volume parameters of this curve.
    pub fn parameters(&self) -> FunctionalParameters {
        let (upper, lower) = self.core_limits_um();
        let (smr1, smr2) = (self.ratio_at(upper), self.ratio_at(lower));
        let peak_area = self.area(0..self.closest(upper), |m| m);
        let dale_area = self.area(self.closest(lower)..CURVE_SAMPLES, |m| 100.0 - m);
        let reduced = |area: f64, base: f64| if area > 0.0 { 2.0 * area / base } else { 0.0 };
        FunctionalParameters {
            sk_um: upper - lower,
            spk_um: reduced(peak_area, smr1),
            svk_um: reduced(dale_area, 100.0 - smr2),
            smr1_percent: smr1,
            smr2_percent: smr2,
            vmp_ml_m2: self.material_volume(P_PERCENT),
            vmc_ml_m2: self.material_volume(Q_PERCENT) - self.material_volume(P_PERCENT),
            vvc_ml_m2: self.void_volume(P_PERCENT) - self.void_volume(Q_PERCENT),
            vvv_ml_m2: self.void_volume(Q_PERCENT),
        }
    }
}

impl FunctionalParameters {
    pub(crate) fn write_json(&self, out: &mut serde_json::Map<String, Value>) {
        for (name, value) in [
            ("Sk_um", self.sk_um),
            ("Spk_um", self.spk_um),
            ("Svk_um", self.svk_um),
            ("Smr1_percent", self.smr1_percent),
            ("Smr2_percent", self.smr2_percent),
            ("Vmp_ml_m2", self.vmp_ml_m2),
            ("Vmc_ml_m2", self.vmc_ml_m2),
            ("Vvc_ml_m2", self.vvc_ml_m2),
            ("Vvv_ml_m2", self.vvv_ml_m2),
        ] {
            out.insert(name.into(), json!(value));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_heights_are_all_core_with_volumes_of_triangles() {
        // Heights uniform on 0..1 µm: the curve is the straight line 1 − mr/100, the whole
        // curve is core (Sk = 1 µm, Smr1 = 0, Smr2 = 100, no reduced peaks or dales), and
        // Vm(p) = ∫₀^p (1 − …) is the triangle p²/2 (in units of µm·100 %).
        let z: Vec<f64> = (0..100_001).map(|i| i as f64 * 1e-8).collect();
        let curve = MaterialRatioCurve::new(&z);
        let p = curve.parameters();
        assert!((p.sk_um - 1.0).abs() < 1e-6, "{p:?}");
        assert!(p.smr1_percent < 0.02 && p.smr2_percent > 99.98, "{p:?}");
        assert!(p.spk_um < 1e-3 && p.svk_um < 1e-3, "{p:?}");
        assert!((p.vmp_ml_m2 - 0.1 * 0.1 / 2.0).abs() < 1e-4, "{p:?}");
        assert!((p.vvv_ml_m2 - 0.2 * 0.2 / 2.0).abs() < 1e-4, "{p:?}");
        // At 35 %: the material triangle above c = 0.65 µm and the void triangle below it.
        assert!((curve.material_volume(35.0) - 0.35 * 0.35 / 2.0).abs() < 1e-4);
        assert!((curve.void_volume(35.0) - 0.65 * 0.65 / 2.0).abs() < 1e-4);
    }

    #[test]
    fn ratio_and_height_are_inverse() {
        let z: Vec<f64> = (0..5000)
            .map(|i| ((i * 7919) % 5000) as f64 * 1e-7)
            .collect();
        let curve = MaterialRatioCurve::new(&z);
        for mr in [0.0, 3.3, 50.0, 97.1, 100.0] {
            assert!(
                (curve.ratio_at(curve.height_at(mr)) - mr).abs() < 0.02,
                "{mr}"
            );
        }
    }
}
