//! Numeric inner loops of amsim's metrics, compiled for the widest vector unit the CPU running
//! the program has, chosen at run time; the same bits on every CPU.
//!
//! [`lagged_square_sums`] is the estimation-delay fit's work (controller's `delay_fit`): for a
//! block of lags and a batch of rows, add (est − truth(t − τ))² to each lag's running sum. The
//! product build targets plain x86-64 (SSE2, two lanes); on a CPU with AVX (four lanes) or
//! AVX-512 (eight lanes) the same source is compiled a second and third time with those units
//! enabled and picked by `is_x86_feature_detected!`. Every variant performs, per lag, the same
//! IEEE operations in the same order (one subtraction, one multiplication, one addition per
//! term, never fused: Rust does not contract `a * b + c`), so the sums are bit for bit the
//! same whichever runs (tests below compare every variant the CPU has with the definition; a
//! sum that is NaN is NaN in every variant, though not always the same NaN).
//!
//! This crate holds the only `unsafe` of the metrics: the call of a `#[target_feature]`
//! function after the feature was detected. `plant` and `controller` stay
//! `#![forbid(unsafe_code)]`.

#![warn(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn, clippy::undocumented_unsafe_blocks)]

/// Lags updated together by the portable and AVX variants (sums held in registers over a batch).
const BLOCK: usize = 16;
/// Lags updated together by the AVX-512 variant.
#[cfg(target_arch = "x86_64")]
const BLOCK_512: usize = 32;

/// Which variant [`lagged_square_sums`] uses on this CPU: `"avx512f"`, `"avx"` or
/// `"portable"`.
pub fn variant() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return "avx512f";
        }
        if std::arch::is_x86_feature_detected!("avx") {
            return "avx";
        }
    }
    "portable"
}

/// Add to every `sums[m]` the terms (est[j] − truth[m + j])², j = 0, 1, … in order.
///
/// `sums[m]` is the running sum of one lag; `truth` must hold at least
/// `sums.len() + est.len() − 1` values (shorter: a panic naming the lengths).
#[inline]
pub fn lagged_square_sums(sums: &mut [f64], truth: &[f64], est: &[f64]) {
    if est.is_empty() || sums.is_empty() {
        return;
    }
    let need = sums.len() + est.len() - 1;
    assert!(
        truth.len() >= need,
        "lagged_square_sums: {} truth values for {} sums and {} rows (need {need})",
        truth.len(),
        sums.len(),
        est.len()
    );
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F (detected just above).
            unsafe { x86::avx512(sums, truth, est) };
            return;
        }
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX (detected just above).
            unsafe { x86::avx(sums, truth, est) };
            return;
        }
    }
    blocks::<BLOCK>(sums, truth, est);
}

/// The portable variant (what the product build runs without AVX); public for the tests and
/// benchmarks that compare the variants.
pub fn lagged_square_sums_portable(sums: &mut [f64], truth: &[f64], est: &[f64]) {
    if est.is_empty() || sums.is_empty() {
        return;
    }
    assert!(truth.len() >= sums.len() + est.len() - 1, "truth too short");
    blocks::<BLOCK>(sums, truth, est);
}

/// The loop itself, for `B` lags at a time: the block's sums stay in registers while the
/// batch's rows are added one after another, each row reading `truth` as one contiguous
/// window (no branch, no store per row and lag), then the remaining lags one at a time.
#[inline(always)]
fn blocks<const B: usize>(sums: &mut [f64], truth: &[f64], est: &[f64]) {
    let n = est.len();
    let mut chunks = sums.chunks_exact_mut(B);
    let mut m0 = 0;
    for block in &mut chunks {
        let mut acc: [f64; B] = block.try_into().expect("a block");
        let window = &truth[m0..m0 + n + B - 1];
        for (j, &e) in est.iter().enumerate() {
            let w: &[f64; B] = window[j..j + B].try_into().expect("a block");
            for k in 0..B {
                let d = e - w[k];
                acc[k] += d * d;
            }
        }
        block.copy_from_slice(&acc);
        m0 += B;
    }
    for (i, s) in chunks.into_remainder().iter_mut().enumerate() {
        for (&e, &tr) in est.iter().zip(&truth[m0 + i..m0 + i + n]) {
            let d = e - tr;
            *s += d * d;
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    //! The loop compiled with AVX and with AVX-512F enabled.

    /// [`super::blocks`] with AVX (four lanes).
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[target_feature(enable = "avx")]
    pub(super) unsafe fn avx(sums: &mut [f64], truth: &[f64], est: &[f64]) {
        super::blocks::<{ super::BLOCK }>(sums, truth, est);
    }

    /// [`super::blocks`] with AVX-512F (eight lanes).
    ///
    /// # Safety
    /// The CPU must have AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn avx512(sums: &mut [f64], truth: &[f64], est: &[f64]) {
        super::blocks::<{ super::BLOCK_512 }>(sums, truth, est);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic values in [−1, 1) from a small LCG, with some NaN, infinities, signed
    /// zeros and subnormals mixed in.
    fn values(n: usize, seed: u64, special: bool) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|i| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let v = (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0;
                match (special, i % 97) {
                    (true, 5) => f64::NAN,
                    (true, 17) => f64::INFINITY,
                    (true, 29) => -0.0,
                    (true, 41) => 1e-310,
                    _ => v * [1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0, 1e3][i % 7],
                }
            })
            .collect()
    }

    /// The definition: each sum gets its terms one at a time, in row order.
    fn direct(sums: &mut [f64], truth: &[f64], est: &[f64]) {
        for (m, s) in sums.iter_mut().enumerate() {
            for (j, &e) in est.iter().enumerate() {
                let d = e - truth[m + j];
                *s += d * d;
            }
        }
    }

    /// Equal bits, or both NaN (which NaN an operation returns when an operand is NaN depends
    /// on the operand order the compiler picked; a NaN sum is never a fit's minimum anyway).
    fn same_bits(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
    }

    #[test]
    fn every_variant_gives_the_sums_of_the_definition_bit_for_bit() {
        for (lags, rows, special) in [
            (1, 1, false),
            (5, 64, false),
            (16, 3, false),
            (31, 64, true),
            (33, 17, false),
            (501, 64, false),
            (501, 64, true),
            (1000, 7, true),
        ] {
            let truth = values(lags + rows, 3 + lags as u64, special);
            let est = values(rows, 5 + rows as u64, special);
            let start = values(lags, 7, false)
                .iter()
                .map(|v| v.abs())
                .collect::<Vec<_>>();
            let mut want = start.clone();
            direct(&mut want, &truth, &est);
            let mut got = start.clone();
            lagged_square_sums(&mut got, &truth, &est);
            assert!(
                same_bits(&got, &want),
                "{} at {lags} lags, {rows} rows",
                variant()
            );
            let mut portable = start.clone();
            lagged_square_sums_portable(&mut portable, &truth, &est);
            assert!(
                same_bits(&portable, &want),
                "portable at {lags} lags, {rows} rows"
            );
            #[cfg(target_arch = "x86_64")]
            for (name, detected, f) in [
                (
                    "avx",
                    std::arch::is_x86_feature_detected!("avx"),
                    x86::avx as unsafe fn(&mut [f64], &[f64], &[f64]),
                ),
                (
                    "avx512f",
                    std::arch::is_x86_feature_detected!("avx512f"),
                    x86::avx512,
                ),
            ] {
                if detected {
                    let mut v = start.clone();
                    // SAFETY: the feature was detected.
                    unsafe { f(&mut v, &truth, &est) };
                    assert!(same_bits(&v, &want), "{name} at {lags} lags, {rows} rows");
                }
            }
        }
    }

    #[test]
    fn nothing_to_add_leaves_the_sums() {
        let mut s = vec![1.5, -0.0];
        lagged_square_sums(&mut s, &[], &[]);
        assert!(same_bits(&s, &[1.5, -0.0]));
    }

    #[test]
    #[should_panic(expected = "lagged_square_sums: 3 truth values for 2 sums and 4 rows (need 5)")]
    fn a_short_history_is_refused_with_the_lengths() {
        lagged_square_sums(&mut [0.0; 2], &[0.0; 3], &[0.0; 4]);
    }

    #[test]
    fn the_variant_is_one_of_three() {
        assert!(["avx512f", "avx", "portable"].contains(&variant()));
    }
}
