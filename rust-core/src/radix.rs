//! Sorting f64 values in `f64::total_cmp` order by least-significant-digit radix sort (Knuth,
//! TAOCP vol. 3, §5.2.5), for the analysis' full-field sorts: 11-bit digits of the high 32 bits
//! of 64-bit keys, so 3 counting passes (every pass skipped whose digit is the same for all
//! values), then each run of keys with equal high halves sorted by the whole key. A height
//! field's values share a high half only within about 10⁻⁶ of their magnitude, so the runs are
//! short and the second step nearly free; the three passes are half the six that covering the
//! whole key took, each moving every key through memory once (a 5 MP field's keys are 40 MB).
//! On the 640×480 sample the material-ratio curve's comparison sort was 5 % of a `reconstruct`
//! run's instructions.
//!
//! Order: each value's bits become an unsigned key that orders as `total_cmp` does — negative
//! values have every bit flipped, the others only the sign bit (the transformation
//! `total_cmp` itself applies, written for unsigned keys) — so the result equals any sort by
//! `total_cmp`, bit for bit: −0 before +0, NaNs by sign and payload at the ends.

/// Bits per digit, and the digit values.
const DIGIT_BITS: u32 = 11;
const DIGITS: usize = 1 << DIGIT_BITS;
/// The radix passes sort by the key's high half, from this bit up.
const HIGH_HALF: u32 = 32;
/// Passes that cover the high half.
const PASSES: usize = (64 - HIGH_HALF as usize).div_ceil(DIGIT_BITS as usize);

/// The unsigned key of `v` that orders as `f64::total_cmp` orders the values.
fn key(v: f64) -> u64 {
    let bits = v.to_bits();
    // All ones for a set sign bit (negative: flip everything), else only the sign bit.
    bits ^ (((bits as i64 >> 63) as u64) | (1 << 63))
}

/// The value whose [`key`] is `k`.
fn value(k: u64) -> f64 {
    let sign_set_in_value = k >> 63 == 0;
    f64::from_bits(if sign_set_in_value { !k } else { k ^ (1 << 63) })
}

/// `values` sorted by `f64::total_cmp` (see the module doc), in a new vector.
pub(crate) fn sorted_by_total_order(values: impl ExactSizeIterator<Item = f64>) -> Vec<f64> {
    let mut keys: Vec<u64> = values.map(key).collect();
    let n = keys.len();
    let mut counts = vec![[0usize; DIGITS]; PASSES];
    for &k in &keys {
        for (pass, count) in counts.iter_mut().enumerate() {
            count[digit(k, pass)] += 1;
        }
    }
    let mut spare = vec![0u64; n];
    for (pass, count) in counts.iter_mut().enumerate() {
        // Every key has the same digit here: this pass would not move anything.
        if count.contains(&n) {
            continue;
        }
        let mut next = 0;
        for slot in count.iter_mut() {
            (*slot, next) = (next, next + *slot);
        }
        for &k in &keys {
            let slot = &mut count[digit(k, pass)];
            spare[*slot] = k;
            *slot += 1;
        }
        std::mem::swap(&mut keys, &mut spare);
    }
    // Ordered by the high half, so only keys that share it can still be out of order.
    for run in keys.chunk_by_mut(|a, b| a >> HIGH_HALF == b >> HIGH_HALF) {
        if run.len() > 1 {
            run.sort_unstable();
        }
    }
    keys.into_iter().map(value).collect()
}

/// Digit `pass` of key `k`'s high half (pass 0 the least significant).
fn digit(k: u64, pass: usize) -> usize {
    ((k >> (HIGH_HALF + pass as u32 * DIGIT_BITS)) as usize) & (DIGITS - 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn assert_sorts_like_total_cmp(values: Vec<f64>) {
        let mut expected = values.clone();
        expected.sort_by(f64::total_cmp);
        let sorted = sorted_by_total_order(values.iter().copied());
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&sorted), bits(&expected));
    }

    #[test]
    fn keys_order_as_total_cmp_and_map_back_to_the_same_bits() {
        let specials = [
            f64::NEG_INFINITY,
            -f64::MAX,
            -1.5,
            -f64::MIN_POSITIVE,
            -5e-324,
            -0.0,
            0.0,
            5e-324,
            f64::MIN_POSITIVE,
            1.0,
            f64::MAX,
            f64::INFINITY,
            f64::NAN,
            -f64::NAN,
        ];
        for &a in &specials {
            assert_eq!(value(key(a)).to_bits(), a.to_bits());
            for &b in &specials {
                assert_eq!(key(a).cmp(&key(b)), a.total_cmp(&b), "{a} vs {b}");
            }
        }
    }

    #[test]
    fn sorting_equals_a_total_cmp_sort_bit_for_bit() {
        let mut rng = Rng::new(7);
        // A height-like field (every pass but the low ones skipped), mixed signs and
        // magnitudes (every pass used), ties, specials, and the empty and single cases.
        assert_sorts_like_total_cmp((0..5000).map(|_| 0.01 * rng.uniform(-0.3, 0.7)).collect());
        assert_sorts_like_total_cmp(
            (0..5000)
                .map(|_| rng.uniform(-0.5, 0.5) * 10f64.powi(rng.uniform(-300.0, 300.0) as i32))
                .collect(),
        );
        assert_sorts_like_total_cmp((0..999).map(|i| ((i * 37) % 11) as f64 - 5.0).collect());
        // A texture on a large offset: every value shares the keys' high half (one run).
        assert_sorts_like_total_cmp(
            (0..5000)
                .map(|_| 1000.0 + rng.uniform(-1e-9, 1e-9))
                .collect(),
        );
        // Values a few ulps apart: long runs beside short ones.
        assert_sorts_like_total_cmp(
            (0..5000)
                .map(|i| f64::from_bits(1.0f64.to_bits() + (i * 7919) % 3001) - (i % 3) as f64)
                .collect(),
        );
        assert_sorts_like_total_cmp(vec![
            f64::NAN,
            0.0,
            -0.0,
            f64::INFINITY,
            -f64::NAN,
            -1.0,
            f64::NEG_INFINITY,
            0.0,
        ]);
        assert_sorts_like_total_cmp(Vec::new());
        assert_sorts_like_total_cmp(vec![3.0]);
    }
}
