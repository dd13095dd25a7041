//! Elementary functions a sample takes, without library calls.
//!
//! The crates are built for baseline x86-64, where `floor`, `asin` and `acos` are calls into
//! the C library, and those are slow ones: the baseline has no rounding instruction, and
//! glibc's `asinf` goes through a wrapper. Here each is a few inlined operations:
//!
//! - [`floor`] is `f32::floor` bit for bit;
//! - [`asin`] is Cephes's single-precision fit (Moshier, *Methods and Programs for
//!   Mathematical Functions*, 1989, whose published coefficients are used here), within 3 ulp;
//! - [`acos`] is Abramowitz and Stegun's 4.4.46, within 10⁻⁶;
//! - [`index`] is `as usize` for a float, without its range checks.
//!
//! `sin`, `cos`, `exp` and `log2` stay the library's. Cephes's fits for them, inlined, made a
//! close-up sample 3 % slower (5,960 → 6,086 instructions, and alternating runs at 16 spp
//! 1.03 in time): glibc's versions for processors with FMA do better than a polynomial
//! written without it.
//!
//! Every function is plain `f32` arithmetic, the same operations in the same order on every
//! build, so the kernels compiled for AVX2 and for the baseline give the same bits.

use std::f32::consts::{FRAC_PI_2, PI};

/// `x.floor()`, bit for bit (the sign of a zero, infinities and NaN included), without a call:
/// the baseline x86-64 has no rounding instruction, so `f32::floor` is a library call, four of
/// them a close-up sample. A float of magnitude 2²³ or more is an integer, and a NaN fails the
/// comparison: both are their own floor; below, truncation is exact.
#[inline(always)]
pub fn floor(x: f32) -> f32 {
    if x.abs() < 8_388_608.0 {
        // SAFETY: `|x| < 2²³`, so `x` is finite and its truncation fits an `i32`. (Rust's
        // `as`, which saturates, took six instructions where truncation is one.)
        let t = unsafe { x.to_int_unchecked::<i32>() } as f32;
        (if t > x { t - 1.0 } else { t }).copysign(x)
    } else {
        x
    }
}

/// `v as usize`, the same value (NaN and what lies below 0 give 0, what lies beyond `usize`
/// its largest), in a truncation and two comparisons for the indices a sample takes:
/// the baseline x86-64 has no conversion to an unsigned integer, and `as usize` is sixteen
/// instructions of range checks.
#[inline(always)]
pub fn index(v: f32) -> usize {
    // Two comparisons, not `Range::contains`, which took 28 instructions more a close-up
    // sample.
    #[allow(clippy::manual_range_contains)]
    if v >= 0.0 && v < 2_147_483_648.0 {
        // SAFETY: `0 ≤ v < 2³¹`: finite, and its truncation fits an `i32`.
        unsafe { v.to_int_unchecked::<i32>() as usize }
    } else {
        v as usize
    }
}

/// `asin x` for `x ∈ [−1, 1]` (clamped into it; NaN stays NaN).
#[inline(always)]
pub fn asin(x: f32) -> f32 {
    // Not `min`, which would take 1 for a NaN.
    let a = if x.abs() > 1.0 { 1.0 } else { x.abs() };
    // Beyond ½, asin a = π/2 − 2 asin √((1 − a)/2), which keeps the polynomial's argument small.
    let far = a > 0.5;
    let (z, s) = if far {
        let z = 0.5 * (1.0 - a);
        (z, z.sqrt())
    } else {
        (a * a, a)
    };
    let p = (((4.216_32e-2 * z + 2.418_131e-2) * z + 4.547_002_6e-2) * z + 7.495_300_3e-2) * z
        + 1.666_675_2e-1;
    let p = p * z * s + s;
    let p = if far { FRAC_PI_2 - 2.0 * p } else { p };
    p.copysign(x)
}

/// `acos x` for `x ∈ [−1, 1]`: Abramowitz and Stegun's 4.4.46, `√(1 − |x|)` times a
/// polynomial of degree 7 (within 2·10⁻⁸ of `acos` in exact arithmetic), reflected for
/// `x < 0`. A rectangular light seen from a point takes four of these (its corners' angles):
/// the library's took 7 % of a sample on the gaps lit from behind, a rectangle under the cloth.
#[inline(always)]
pub fn acos(x: f32) -> f32 {
    let a = x.abs().min(1.0);
    // The fit's own constant term, 1.5707963050 (this `f32`), not π/2.
    let p = 1.570_796_2
        + a * (-0.214_598_8
            + a * (0.088_978_99
                + a * (-0.050_174_3
                    + a * (0.030_891_88
                        + a * (-0.017_088_126 + a * (0.006_670_09 + a * -0.001_262_491))))));
    let r = (1.0 - a).sqrt() * p;
    if x < 0.0 { PI - r } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Units in the last place of `want` (an `f32` rounded from the exact value) by which
    /// `got` misses, with an absolute floor `abs` for values near zero.
    fn miss(got: f32, want: f64, abs: f64) -> f64 {
        let err = (f64::from(got) - want).abs();
        let ulp = f64::from((want as f32).abs().next_up() - (want as f32).abs()).max(abs);
        err / ulp
    }

    /// The fast floor is `f32::floor`, bit for bit, over ranges of both signs, the integers
    /// and their neighbours, zeros, the large, the infinite and NaN.
    #[test]
    fn the_fast_floor_is_floor() {
        let mut xs = vec![
            0.0f32,
            -0.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MAX,
            f32::MIN,
        ];
        for k in -300_000..300_000 {
            let x = k as f32 * 0.001_7;
            xs.extend([x, x.next_up(), x.next_down()]);
        }
        for e in 0..40 {
            let x = 2f32.powi(e);
            xs.extend([
                x,
                -x,
                x.next_up(),
                x.next_down(),
                -x.next_up(),
                -x.next_down(),
            ]);
        }
        for x in xs {
            assert_eq!(floor(x).to_bits(), x.floor().to_bits(), "{x:e}");
        }
    }

    /// `asin` within 3 ulp (Cephes's fit is good to 2.5·10⁻⁷) over [−1, 1] (every 10⁻⁶, the
    /// ends and the switch at ½), odd, and clamped past the ends.
    #[test]
    fn asin_is_within_three_ulp() {
        let mut worst: f64 = 0.0;
        let mut xs: Vec<f32> = (0..=1_000_000).map(|k| k as f32 * 1e-6).collect();
        xs.extend([
            0.5f32.next_down(),
            0.5,
            0.5f32.next_up(),
            1.0f32.next_down(),
            1e-30,
        ]);
        for x in xs {
            let want = f64::from(x).asin();
            worst = worst.max(miss(asin(x), want, 0.0));
            assert_eq!(asin(-x), -asin(x));
        }
        assert!(worst <= 3.0, "{worst} ulp");
        assert_eq!(asin(1.5), asin(1.0));
        assert!((asin(1.0) - FRAC_PI_2).abs() <= 1e-7);
        assert!(asin(f32::NAN).is_nan());
    }

    /// The fast index is `as usize`, over zeros, negatives, fractions, the edges of `i32`
    /// and `u32`, the large, the infinite and NaN.
    #[test]
    fn the_fast_index_is_as_usize() {
        let mut vs = vec![
            0.0f32,
            -0.0,
            -0.5,
            -1.0,
            0.999_999_9,
            1.0,
            2_147_483_520.0,
            2_147_483_648.0,
            4_294_967_040.0,
            4_294_967_296.0,
            1e20,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        vs.extend((0..200_000).map(|k| k as f32 * 0.37 - 1000.0));
        for v in vs {
            assert_eq!(index(v), v as usize, "{v:e}");
            assert_eq!(index(v.next_up()), v.next_up() as usize, "{v:e}");
        }
    }

    /// The polynomial `acos` is the library's to a few `f32` ulps of π.
    #[test]
    fn the_fast_acos_is_acos() {
        let n = 100_000;
        let worst = (0..=n)
            .map(|k| {
                let x = (-1.0 + 2.0 * k as f64 / n as f64) as f32;
                (f64::from(acos(x)) - f64::from(x).acos()).abs()
            })
            .fold(0.0f64, f64::max);
        assert!(worst < 1e-6, "{worst}");
    }
}
