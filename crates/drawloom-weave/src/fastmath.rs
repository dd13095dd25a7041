//! Elementary functions a sample takes, without library calls.
//!
//! The crates are built for baseline x86-64, where `floor`, `asin` and `acos` are calls into
//! the C library, and those are slow ones: the baseline has no rounding instruction, and
//! glibc's `asinf` goes through a wrapper. Here each is a few inlined operations:
//!
//! - [`floor`] is `f32::floor` bit for bit;
//! - [`asin`] is Cephes's single-precision fit (Moshier, *Methods and Programs for
//!   Mathematical Functions*, 1989, whose published coefficients are used here), within 3 ulp;
//! - [`acos`] is Abramowitz and Stegun's 4.4.46, within 10⁻⁶.
//!
//! - [`sin_cos_small`] is Cephes's `sinf` and `cosf` polynomials for `|x| ≤ π/2`, with no
//!   range reduction, within 2·10⁻⁷;
//! - [`cos_turns`] is `cos 2πt` for any `t`, reduced in turns (exactly) before it takes
//!   [`sin_cos_small`]: the library's `cos` of `2πt` loses the digits `2πt` rounds away
//!   (3·10⁻⁵ at 64 turns) and then reduces by `π/2`, a slow path past a few turns.
//!
//! `sin`, `cos`, `exp` and `log2` of general arguments stay the library's. Cephes's fits for them, inlined, made a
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

/// `(sin x, cos x)` for `|x| ≤ π/2` (beyond, the error grows): Cephes's polynomials on
/// `[0, π/4]`, and beyond, the other's at `π/2 − |x|`, split in two parts so that near `π/2`
/// it keeps its digits. Within 2·10⁻⁷ of the exact values (tested). The operations are those
/// of the AVX2 kernel that stands for it lane by lane (`drawloom_cloth`'s lanes), in the same
/// order, so the two give the same bits.
#[inline(always)]
pub fn sin_cos_small(x: f32) -> (f32, f32) {
    let ax = x.abs();
    let big = ax > std::f32::consts::FRAC_PI_4;
    let y = if big {
        (1.570_796_4 - ax) + -4.371_139e-8
    } else {
        ax
    };
    let z = y * y;
    let s = y + y * z * (-1.666_665_5e-1 + z * (8.332_161e-3 + z * -1.951_529_6e-4));
    let c = 1.0 - 0.5 * z + z * z * (4.166_664_6e-2 + z * (-1.388_731_6e-3 + z * 2.443_315_7e-5));
    let (sin_a, cos_a) = if big { (c, s) } else { (s, c) };
    (sin_a.copysign(x), cos_a)
}

/// `cos 2πt`, within 3·10⁻⁷ for `|t| < 2²²` (beyond, `t`'s own float has no fraction left to
/// turn by, and the result is 1 or that of a half turn). The whole turns go first, exactly
/// (`t − round t`, rounding by adding and taking away `1.5 · 2²³`), and `cos 2πr =
/// sin 2π(¼ − |r|)` leaves an angle within `±π/2` for [`sin_cos_small`].
#[inline(always)]
pub fn cos_turns(t: f32) -> f32 {
    const ROUND: f32 = 12_582_912.0;
    let r = if t.abs() < 4_194_304.0 {
        t - ((t + ROUND) - ROUND)
    } else {
        0.0
    };
    sin_cos_small(std::f32::consts::TAU * (0.25 - r.abs())).0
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

    /// The small-angle sine and cosine within 2·10⁻⁷ of the exact ones over `[−π/2, π/2]`
    /// (every 10⁻⁵, the ends and the switch at π/4), the sine odd and the cosine even.
    #[test]
    fn the_small_angle_sine_and_cosine_are_within_2e_7() {
        let half_pi = std::f64::consts::FRAC_PI_2;
        let mut xs: Vec<f32> = (0..=157_080).map(|k| k as f32 * 1e-5).collect();
        let q = std::f32::consts::FRAC_PI_4;
        xs.extend([
            q.next_down(),
            q,
            q.next_up(),
            FRAC_PI_2,
            FRAC_PI_2.next_down(),
            1e-30,
        ]);
        let mut worst = 0.0f64;
        for x in xs {
            if f64::from(x) > half_pi + 1e-7 {
                continue;
            }
            let (s, c) = sin_cos_small(x);
            let (ws, wc) = f64::from(x).sin_cos();
            worst = worst
                .max((f64::from(s) - ws).abs())
                .max((f64::from(c) - wc).abs());
            let (ns, nc) = sin_cos_small(-x);
            assert_eq!((ns, nc), (-s, c), "{x}");
        }
        assert!(worst <= 2e-7, "{worst}");
        assert_eq!(sin_cos_small(0.0), (0.0, 1.0));
    }

    /// `cos 2πt` within 3·10⁻⁷ of the exact one over many turns of both signs (every 10⁻⁴ turn
    /// to ±70, with the quarters and halves and their neighbours), taking `t` as the float it
    /// is.
    #[test]
    fn cosine_in_turns_is_within_3e_7() {
        let mut ts: Vec<f32> = (-700_000..=700_000).map(|k| k as f32 * 1e-4).collect();
        for k in -280..=280 {
            let t = k as f32 * 0.25;
            ts.extend([t, t.next_up(), t.next_down()]);
        }
        let mut worst = 0.0f64;
        for t in ts {
            let exact = (std::f64::consts::TAU * f64::from(t)).cos();
            worst = worst.max((f64::from(cos_turns(t)) - exact).abs());
        }
        assert!(worst <= 3e-7, "{worst}");
        assert_eq!(cos_turns(0.0), 1.0);
        assert_eq!(cos_turns(1e9), 1.0);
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
