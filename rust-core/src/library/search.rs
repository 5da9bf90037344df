//! k-nearest-neighbour search over a library's descriptors ([`super::descriptor`]), and the
//! reasons of each match.
//!
//! **Distance.** With `Δ` the differences of query and record over the values both define:
//!
//! ```text
//! geometry² = w_p · mean_i (Δz_i)²                      parameters, z-scored (below)
//!           + w_s · var_b (Δ log10 PSD_b / 0.25)        fixed PSD bins: a quarter decade = 1
//!           + w_l · mean_θ (Δ a_θ / 0.25)²              lay-aligned angular spectrum (mean 1)
//! colour²   = w_c · (ΔE76² + (100·Δcontrast)²) / 10²    ΔE 10 = 1
//! distance  = √(geometry² + colour²)
//! ```
//!
//! The spectra are compared by the variance of their differences over the bins both define
//! (the mean square with the mean difference removed): their shapes, whatever their levels —
//! the level is the amplitude, a parameter already, and a near-flat scan's level is set by its
//! longest, least reliable waves.
//!
//! `z_i` is parameter `i` (its logarithm for the scale parameters) minus the library's mean over
//! its spread, both over the library's records when the index is built — at search time — so a
//! parameter counts by how much it varies in this library. The spread is the standard deviation
//! floored at [`MIN_SPREAD`] (a library of one record, or of one material, would otherwise
//! divide by zero). Default weights ([`DistanceWeights::default`]): 1 for each geometry term and
//! 0.1 for colour — the same weave in another colour stays a close match, and colour breaks
//! ties between equal geometries.
//!
//! **Index.** The descriptors are one in-memory f32 matrix, each value already centred and
//! scaled, NaN where missing, and a query is brute force over it in
//! parallel followed by a partial selection of the k best: O(N·D) with D = 64 values per record
//! (53 and the padding that aligns each group to 8 SIMD lanes), a few milliseconds at 100 000
//! records (`microtexture bench --library`).

use rayon::prelude::*;

use super::descriptor::{
    psd_bin_centre_per_mm, Descriptor, ANGLE_BINS, MIN_SLOPE_SNR, PARAMETERS, PSD_BINS,
};

/// Smallest spread of a z-scored parameter (in its compared form: a logarithm is then 5 %).
pub const MIN_SPREAD: f64 = 0.05;
/// Log10 PSD difference counted as 1, decades.
pub const PSD_SCALE_DECADES: f64 = 0.25;
/// Angular-spectrum difference counted as 1 (the spectrum has mean 1).
pub const LAY_SCALE: f64 = 0.25;
/// Colour difference counted as 1, ΔE76.
pub const COLOUR_SCALE_DELTA_E: f64 = 10.0;

const P: usize = PARAMETERS.len();
/// SIMD lanes: each group of a row starts at a multiple of this (padded with masked zeros), so
/// its sums run in [`LANES`] independent accumulators, which the compiler vectorises.
const LANES: usize = 8;
const fn padded(n: usize) -> usize {
    n.div_ceil(LANES) * LANES
}
const PSD_AT: usize = padded(P);
const LAY_AT: usize = PSD_AT + padded(PSD_BINS);
const COLOUR_AT: usize = LAY_AT + padded(ANGLE_BINS);
/// f32 values per record in the index.
const ROW: usize = COLOUR_AT + LANES;
/// The colour values: L*, a*, b*, contrast.
const COLOUR_VALUES: usize = 4;
/// Blocks of [`LANES`] values per record.
const BLOCKS: usize = ROW / LANES;
type Block = [f32; LANES];

/// The weights of the distance (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DistanceWeights {
    /// The z-scored parameters.
    pub parameters: f64,
    /// The radial PSD.
    pub spectrum: f64,
    /// The lay-aligned angular spectrum.
    pub lay: f64,
    /// The albedo's colour and contrast.
    pub colour: f64,
}

impl Default for DistanceWeights {
    fn default() -> Self {
        DistanceWeights {
            parameters: 1.0,
            spectrum: 1.0,
            lay: 1.0,
            colour: 0.1,
        }
    }
}

impl DistanceWeights {
    /// Checks that every weight is finite and ≥ 0, and not all 0; errors name the field.
    pub fn check(&self) -> crate::error::Result<()> {
        for (name, weight) in [
            ("weights.parameters", self.parameters),
            ("weights.spectrum", self.spectrum),
            ("weights.lay", self.lay),
            ("weights.colour", self.colour),
        ] {
            if !(weight.is_finite() && weight >= 0.0) {
                return Err(crate::error::Error::parameter(
                    name,
                    format!("{weight}: expected a finite number ≥ 0"),
                ));
            }
        }
        if self.parameters + self.spectrum + self.lay + self.colour <= 0.0 {
            return Err(crate::error::Error::parameter(
                "weights",
                "all four are 0: nothing would be compared",
            ));
        }
        Ok(())
    }
}

/// One record of an index.
#[derive(Debug, Clone, PartialEq)]
pub struct IndexEntry {
    /// The record's id in its library.
    pub id: i64,
    /// The record's name.
    pub name: String,
    /// Its material.
    pub material: String,
    /// Its descriptor.
    pub descriptor: Descriptor,
}

/// A match of [`SearchIndex::search`].
#[derive(Debug, Clone, PartialEq)]
pub struct Match {
    /// The record's id.
    pub id: i64,
    /// The record's name.
    pub name: String,
    /// Its material.
    pub material: String,
    /// The distance (module doc).
    pub distance: f64,
    /// Its geometry part.
    pub geometry_distance: f64,
    /// Its colour part.
    pub colour_distance: f64,
    /// What agrees and differs most, in words with units.
    pub reasons: Vec<String>,
}

/// The descriptors of a library as one matrix (module doc).
#[derive(Debug, Clone)]
pub struct SearchIndex {
    entries: Vec<IndexEntry>,
    /// [`BLOCKS`] blocks of [`LANES`] values per record; NaN where missing (and in padding).
    values: Vec<Block>,
    centre: [f64; P],
    spread: [f64; P],
}

/// Parameter `i` in its compared form (module doc of [`super::descriptor`]).
fn compared(i: usize, value: f64) -> f64 {
    if PARAMETERS[i].logarithmic {
        if value > 0.0 {
            value.ln()
        } else {
            f64::NAN
        }
    } else {
        value
    }
}

impl SearchIndex {
    /// The index of `entries`, z-scoring the parameters over them.
    pub fn new(entries: Vec<IndexEntry>) -> SearchIndex {
        let mut centre = [0.0; P];
        let mut spread = [MIN_SPREAD; P];
        for i in 0..P {
            let values: Vec<f64> = entries
                .iter()
                .map(|e| compared(i, e.descriptor.parameters[i]))
                .filter(|v| v.is_finite())
                .collect();
            if values.is_empty() {
                continue;
            }
            let n = values.len() as f64;
            centre[i] = values.iter().sum::<f64>() / n;
            let variance = values.iter().map(|v| (v - centre[i]).powi(2)).sum::<f64>() / n;
            spread[i] = variance.sqrt().max(MIN_SPREAD);
        }
        let mut index = SearchIndex {
            values: Vec::with_capacity(entries.len() * BLOCKS),
            entries: Vec::new(),
            centre,
            spread,
        };
        for entry in &entries {
            let row = index.row(&entry.descriptor);
            index.values.extend(row);
        }
        index.entries = entries;
        index
    }

    /// The records indexed.
    pub fn entries(&self) -> &[IndexEntry] {
        &self.entries
    }

    /// The scaled values of a descriptor, NaN where missing.
    fn row(&self, d: &Descriptor) -> [Block; BLOCKS] {
        // Padding is NaN, so it is masked like a missing value.
        let mut values = [f64::NAN; ROW];
        for (i, value) in values[..P].iter_mut().enumerate() {
            *value = (compared(i, d.parameters[i]) - self.centre[i]) / self.spread[i];
        }
        let scaled = |at: usize, group: &[f64], scale: f64, values: &mut [f64; ROW]| {
            for (value, v) in values[at..at + group.len()].iter_mut().zip(group) {
                *value = v / scale;
            }
        };
        scaled(PSD_AT, &d.psd_log10, PSD_SCALE_DECADES, &mut values);
        scaled(LAY_AT, &d.angular, LAY_SCALE, &mut values);
        scaled(COLOUR_AT, &d.colour_lab, COLOUR_SCALE_DELTA_E, &mut values);
        values[COLOUR_AT + COLOUR_VALUES - 1] = 100.0 * d.albedo_contrast / COLOUR_SCALE_DELTA_E;
        std::array::from_fn(|b| {
            std::array::from_fn(|l| {
                let v = values[b * LANES + l];
                if v.is_finite() {
                    v as f32
                } else {
                    f32::NAN
                }
            })
        })
    }

    /// The `k` records nearest to `query` (nearest first), leaving out the record `exclude`;
    /// each with its reasons.
    pub fn search(
        &self,
        query: &Descriptor,
        k: usize,
        weights: &DistanceWeights,
        exclude: Option<i64>,
    ) -> Vec<Match> {
        let q = self.row(query);
        let w = [weights.parameters, weights.spectrum, weights.lay].map(|w| w as f32);
        let wc = weights.colour as f32;
        // Sum of squared differences over blocks `range` where both values are present (a
        // difference with a NaN is NaN), and their count, lane by lane: selects
        // the compiler vectorises, on one stream of memory.
        // The sums of squared differences, of differences and their count.
        let group = |v: &[Block], range: std::ops::Range<usize>| {
            let (mut squares, mut sum, mut count) = ([0f32; LANES], [0f32; LANES], [0f32; LANES]);
            for (v, q) in v[range.clone()].iter().zip(&q[range]) {
                for lane in 0..LANES {
                    let d = v[lane] - q[lane];
                    let present = !d.is_nan();
                    squares[lane] += if present { d * d } else { 0.0 };
                    sum[lane] += if present { d } else { 0.0 };
                    count[lane] += if present { 1.0 } else { 0.0 };
                }
            }
            let total = |a: [f32; LANES]| a.iter().sum::<f32>();
            (total(squares), total(sum), total(count))
        };
        let mean = |(squares, _, count): (f32, f32, f32)| {
            if count > 0.0 {
                squares / count
            } else {
                0.0
            }
        };
        // The spectra's difference with its mean removed: their shapes, not their levels.
        let variance = |(squares, sum, count): (f32, f32, f32)| {
            if count > 0.0 {
                (squares / count - (sum / count).powi(2)).max(0.0)
            } else {
                0.0
            }
        };
        let blocks = |at: usize| at / LANES;
        let parts = |row: usize| -> (f32, f32) {
            let v = &self.values[row * BLOCKS..(row + 1) * BLOCKS];
            let geometry = w[0] * mean(group(v, 0..blocks(PSD_AT)))
                + w[1] * variance(group(v, blocks(PSD_AT)..blocks(LAY_AT)))
                + w[2] * mean(group(v, blocks(LAY_AT)..blocks(COLOUR_AT)));
            (geometry, wc * group(v, blocks(COLOUR_AT)..BLOCKS).0)
        };
        let mut distances: Vec<(f32, u32)> = (0..self.entries.len())
            .into_par_iter()
            .with_min_len(1024)
            .map(|row| {
                let (g, c) = parts(row);
                (g + c, row as u32)
            })
            .filter(|&(_, row)| Some(self.entries[row as usize].id) != exclude)
            .collect();
        let k = k.min(distances.len());
        if k == 0 {
            return Vec::new();
        }
        if k < distances.len() {
            distances.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
            distances.truncate(k);
        }
        distances.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        distances
            .into_iter()
            .map(|(_, row)| {
                let entry = &self.entries[row as usize];
                let (g, c) = parts(row as usize);
                Match {
                    id: entry.id,
                    name: entry.name.clone(),
                    material: entry.material.clone(),
                    distance: ((g + c) as f64).sqrt(),
                    geometry_distance: (g as f64).sqrt(),
                    colour_distance: (c as f64).sqrt(),
                    reasons: self.reasons(query, &entry.descriptor),
                }
            })
            .collect()
    }

    /// The distance of `a` and `b` (module doc) computed directly in f64 from the descriptors,
    /// with this index's z-scoring: the reference [`SearchIndex::search`]'s f32 matrix is
    /// tested against, and the per-record baseline of `microtexture bench --library`.
    pub fn distance(&self, a: &Descriptor, b: &Descriptor, weights: &DistanceWeights) -> f64 {
        let differences = |pairs: &mut dyn Iterator<Item = (f64, f64)>| -> Vec<f64> {
            pairs
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|(x, y)| x - y)
                .collect()
        };
        let mean_square = |pairs: &mut dyn Iterator<Item = (f64, f64)>| {
            let d = differences(pairs);
            d.iter().map(|d| d * d).sum::<f64>() / d.len().max(1) as f64
        };
        let centred_mean_square = |pairs: &mut dyn Iterator<Item = (f64, f64)>| {
            let d = differences(pairs);
            let n = d.len().max(1) as f64;
            let mean = d.iter().sum::<f64>() / n;
            d.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / n
        };
        let parameters = mean_square(&mut (0..P).map(|i| {
            let z =
                |d: &Descriptor| (compared(i, d.parameters[i]) - self.centre[i]) / self.spread[i];
            (z(a), z(b))
        }));
        let spectrum = centred_mean_square(
            &mut a
                .psd_log10
                .iter()
                .zip(&b.psd_log10)
                .map(|(x, y)| (x / PSD_SCALE_DECADES, y / PSD_SCALE_DECADES)),
        );
        let lay = mean_square(
            &mut a
                .angular
                .iter()
                .zip(&b.angular)
                .map(|(x, y)| (x / LAY_SCALE, y / LAY_SCALE)),
        );
        let delta_e_squared: f64 = a
            .colour_lab
            .iter()
            .zip(&b.colour_lab)
            .map(|(x, y)| (x - y).powi(2))
            .sum();
        let contrast = 100.0 * (a.albedo_contrast - b.albedo_contrast);
        let colour = (delta_e_squared + contrast * contrast) / COLOUR_SCALE_DELTA_E.powi(2);
        (weights.parameters * parameters
            + weights.spectrum * spectrum
            + weights.lay * lay
            + weights.colour * colour)
            .sqrt()
    }

    /// What agrees and differs most between `query` and `record`, in words with units, the
    /// record's values against the query's: the two parameters that differ most and the one
    /// that agrees best (by their z-scored difference), the lay, the dominant period of
    /// anisotropic textures, the PSD bin that differs most and the colour.
    pub fn reasons(&self, query: &Descriptor, record: &Descriptor) -> Vec<String> {
        let mut by_difference: Vec<(f64, usize)> = (0..P)
            .filter_map(|i| {
                let (q, r) = (
                    compared(i, query.parameters[i]),
                    compared(i, record.parameters[i]),
                );
                let z = (r - q).abs() / self.spread[i];
                z.is_finite().then_some((z, i))
            })
            .collect();
        by_difference.sort_by(|a, b| b.0.total_cmp(&a.0));
        let mut reasons: Vec<String> = by_difference
            .iter()
            .take(2)
            .chain(by_difference.last().filter(|_| by_difference.len() > 2))
            .map(|&(_, i)| parameter_reason(i, query.parameters[i], record.parameters[i]))
            .collect();
        let lay_rms = (query
            .angular
            .iter()
            .zip(&record.angular)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            / ANGLE_BINS as f64)
            .sqrt();
        let near_flat = |d: &Descriptor| d.slope_snr < MIN_SLOPE_SNR;
        reasons.push(match (near_flat(query), near_flat(record)) {
            (true, true) => "both near flat (slopes at the noise floor)".to_string(),
            (false, true) => format!(
                "near flat (slope SNR {:.1} vs {:.1})",
                record.slope_snr, query.slope_snr
            ),
            (true, false) => format!(
                "not flat (slope SNR {:.1} vs {:.1})",
                record.slope_snr, query.slope_snr
            ),
            _ if lay_rms <= LAY_SCALE => "same lay".to_string(),
            _ if lay_rms.is_finite() => {
                format!("different lay (angular spectra differ by {lay_rms:.2} RMS of their mean)")
            }
            _ => "lay not compared".to_string(),
        });
        // A dominant period means something where the spectrum has a direction.
        let anisotropic = |d: &Descriptor| d.angular[0] >= 1.5;
        if anisotropic(query) && anisotropic(record) {
            reasons.push(format!(
                "period {} vs {} mm",
                significant(record.dominant_period_mm),
                significant(query.dominant_period_mm)
            ));
        }
        let shared: Vec<(f64, usize)> = (0..PSD_BINS)
            .map(|b| (record.psd_log10[b] - query.psd_log10[b], b))
            .filter(|(d, _)| d.is_finite())
            .collect();
        let level = shared.iter().map(|(d, _)| d).sum::<f64>() / shared.len().max(1) as f64;
        let worst_bin = shared
            .iter()
            .map(|&(d, b)| (d - level, b))
            .max_by(|a, b| a.0.abs().total_cmp(&b.0.abs()));
        if let Some((difference, bin)) = worst_bin {
            reasons.push(if difference.abs() < 0.1 {
                "same spectrum shape (within 0.1 decade at every period)".to_string()
            } else {
                format!(
                    "{}× {} relative power at {} mm period",
                    significant(10f64.powf(difference.abs())),
                    if difference > 0.0 { "more" } else { "less" },
                    significant(1.0 / psd_bin_centre_per_mm(bin))
                )
            });
        }
        let delta_e = query
            .colour_lab
            .iter()
            .zip(&record.colour_lab)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        reasons.push(if delta_e < 2.0 {
            format!("same colour (ΔE {delta_e:.1})")
        } else {
            format!(
                "colour ΔE {delta_e:.1}, {} (L* {:.0} vs {:.0})",
                if record.colour_lab[0] > query.colour_lab[0] {
                    "lighter"
                } else {
                    "darker"
                },
                record.colour_lab[0],
                query.colour_lab[0]
            )
        });
        reasons
    }
}

/// Parameter `i` of a record (`r`) against the query's (`q`), in words.
fn parameter_reason(i: usize, q: f64, r: f64) -> String {
    let parameter = &PARAMETERS[i];
    let unit = if parameter.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", parameter.unit)
    };
    let values = format!("{} vs {}{unit}", significant(r), significant(q));
    if parameter.logarithmic {
        let percent = (r / q - 1.0) * 100.0;
        if percent.abs() < 5.0 {
            format!("same {} ({values})", parameter.name)
        } else {
            format!(
                "{} {:.0} % {} ({values})",
                parameter.name,
                percent.abs(),
                if percent > 0.0 { "higher" } else { "lower" }
            )
        }
    } else if (r - q).abs() < 0.05 * q.abs().max(1.0) {
        format!("same {} ({values})", parameter.name)
    } else {
        format!("{} {values}", parameter.name)
    }
}

/// `v` with three significant digits.
fn significant(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let decimals = (2 - v.abs().log10().floor() as i64).clamp(0, 6) as usize;
    format!("{v:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn descriptor(sq_um: f64, colour_l: f64) -> Descriptor {
        Descriptor {
            parameters: [sq_um, 0.3, 0.2, 3.0, 0.1, 0.5, -3.0],
            psd_log10: [0.0; PSD_BINS],
            angular: [1.0; ANGLE_BINS],
            dominant_period_mm: 0.5,
            colour_lab: [colour_l, 0.0, 0.0],
            albedo_contrast: 0.1,
            slope_noise: 0.01,
            slope_snr: 10.0,
        }
    }

    fn index(descriptors: &[Descriptor]) -> SearchIndex {
        SearchIndex::new(
            descriptors
                .iter()
                .enumerate()
                .map(|(i, d)| IndexEntry {
                    id: i as i64,
                    name: format!("r{i}"),
                    material: "m".into(),
                    descriptor: d.clone(),
                })
                .collect(),
        )
    }

    #[test]
    fn the_nearest_record_comes_first_and_the_excluded_one_not_at_all() {
        let records: Vec<Descriptor> = [1.0, 2.0, 4.0, 8.0]
            .iter()
            .map(|&sq| descriptor(sq, 50.0))
            .collect();
        let index = index(&records);
        let found = index.search(&descriptor(2.1, 50.0), 4, &DistanceWeights::default(), None);
        let names: Vec<&str> = found.iter().map(|m| m.name.as_str()).collect();
        // Sq is compared by ratios: 2.1 µm is nearer 4 µm (×1.9) than 1 µm (×2.1).
        assert_eq!(names, ["r1", "r2", "r0", "r3"]);
        assert!(found.windows(2).all(|w| w[0].distance <= w[1].distance));
        let without = index.search(&records[1], 2, &DistanceWeights::default(), Some(1));
        assert_eq!(without.len(), 2);
        assert!(without.iter().all(|m| m.id != 1));
    }

    #[test]
    fn reasons_name_the_parameter_that_differs_with_its_unit_and_percentage() {
        let index = index(&[descriptor(1.0, 50.0), descriptor(4.0, 50.0)]);
        let reasons = index.reasons(&descriptor(5.0, 50.0), &descriptor(5.6, 60.0));
        assert!(
            reasons.contains(&"Sq (robust) 12 % higher (5.60 vs 5.00 µm)".to_string()),
            "{reasons:?}"
        );
        assert!(reasons.contains(&"same lay".to_string()), "{reasons:?}");
        assert!(
            reasons
                .iter()
                .any(|r| r.starts_with("colour ΔE 10.0, lighter")),
            "{reasons:?}"
        );
    }

    #[test]
    fn the_f32_matrix_gives_the_direct_f64_distance() {
        let mut records: Vec<Descriptor> = Vec::new();
        for i in 0..40 {
            let mut d = descriptor(1.0 + 0.37 * i as f64, 40.0 + (i % 7) as f64);
            d.parameters[4] = (i as f64 * 0.7).sin();
            d.psd_log10 = std::array::from_fn(|b| -0.1 * b as f64 + 0.05 * ((i * b) as f64).cos());
            d.psd_log10[i % PSD_BINS] = f64::NAN;
            d.angular = std::array::from_fn(|a| 1.0 + 0.5 * ((a + i) as f64 * 0.3).cos());
            d.albedo_contrast = 0.05 + 0.003 * i as f64;
            records.push(d);
        }
        let index = index(&records);
        let weights = DistanceWeights {
            colour: 0.3,
            ..DistanceWeights::default()
        };
        let query = &records[17];
        for found in index.search(query, 40, &weights, None) {
            let direct = index.distance(query, &records[found.id as usize], &weights);
            assert!(
                (found.distance - direct).abs() <= 1e-4 * direct.max(1.0),
                "{} vs {direct}",
                found.distance
            );
        }
    }

    #[test]
    fn missing_values_are_skipped_not_counted_as_zero() {
        let mut with_gap = descriptor(2.0, 50.0);
        with_gap.psd_log10[3] = f64::NAN;
        with_gap.parameters[5] = f64::NAN;
        let index = index(&[with_gap.clone(), descriptor(2.0, 50.0)]);
        let found = index.search(&descriptor(2.0, 50.0), 2, &DistanceWeights::default(), None);
        assert!(found.iter().all(|m| m.distance < 1e-6), "{found:?}");
    }
}
