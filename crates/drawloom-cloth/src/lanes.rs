//! Eight close-up thread points at once: [`crate::VertexBatch`]'s lanes (x86-64 with AVX2
//! and FMA).
//!
//! A bundle's first vertices are eight points of one pixel's cloth, each asking the close-up
//! model ([`crate::closeup`], paper §4.2, eqs. 4–7) for its value and density towards a
//! light and for a draw. In the lanes, eight points at a time:
//!
//! - what `wo` gives ([`outgoing8`]): `wo` in the thread's tilted frame, the lobe's bound
//!   and own albedo from its albedo table, the slant, the three lobe weights, and where the
//!   raised picks hide a warp point, the share seen and the flat weft's table for `wo`. The
//!   same operations in the same order as `CloseUp::outgoing` (the slant's exponential is the
//!   library's, lane by lane), so the lobe weights, which decide the draw, are the same bits;
//! - the lobe's and the body's draws ([`draw8`]: half vectors from the fibres seen from `wo`,
//!   reflected; the concentric cosine map), with a lane sine and cosine within 2e-7 of the
//!   library's;
//! - the values of the reflection towards the light and towards the drawn direction, and the
//!   drawn reflection's density ([`reflect8`]): the tilted Cook–Torrance lobe of the fibres
//!   (eq. 5) with its `D` table, Schlick's Fresnel, the lobe's bound, the coupled body (eqs.
//!   6–7) and its slant (a lane exponential, [`exp8`], within 2 ulp down to `e^−87`), the
//!   flat weft where the picks hide the point, and `pdf_h_seen` with the lanes' `asin`.
//!
//! - before all of that, the yarn's shape at each point the batch was given unshaped
//!   ([`points8`]: `YarnShape::point`'s tilted frame, shadow mask and transmittance, eqs.
//!   2–3 and 6, with the lanes' `asin`, sine and cosine, and exponential, and the helix's
//!   cosine reduced in whole turns first), and the stray fibres' cover there ([`covers8`],
//!   the same bits as one at a time; a point a fibre covers whole is answered alone).
//!   `ClothMaterial::bsdf_for_batch` leaves a close-up thread point so for the batch;
//!   anything else asked of it shapes it first.
//!
//! One by one stay the lobe pick and `β` (a search of the cumulative masses), light through
//! the thread (the phase function's draw, value and density), the light's density where it is
//! asked for, and every point that is not a close-up thread point seen from above.
//!
//! Table lookups load each lane's neighbouring nodes in one go and transpose them
//! (`load4_t`): gathers, a load for every float, took 40 ns an evaluation against 23 ns on
//! the bench machine (AMD EPYC). Values lie within 1e-5 of the scalar model's, directions
//! within 2e-6 (a draw on the very edge of what the lobe reaches may fall the other side);
//! the tests hold each kernel to the scalar code it stands for.
//!
//! On the bench close-up this took a sample from 5,749 to 5,162 instructions (callgrind,
//! 360 × 288, 8 spp, one thread); the drape, whose bundles meet blends and the distant model
//! too, from 4,856 to 4,610. The shapes in lanes took them from 5,079 to 4,971 and from 4,578
//! to 4,524 (`benches/instructions.sh`), and the close-up to 0.966 of its time
//! (`benches/ab.sh closeup 32 3`); the fibre covers in lanes to 4,883 and 4,493.
#![cfg(target_arch = "x86_64")]
// The intrinsics need `unsafe` under the crate's minimum Rust (1.85), though not inside a
// function with their features enabled under newer ones.
#![allow(unused_unsafe)]

use std::arch::x86_64::*;
use std::f32::consts::FRAC_1_PI;
use std::ops::{Add, Mul, Sub};

// The kernels spell out the tables' shapes (a lookup's grid and offsets as constants): they
// hold only while these do.
const _: () = {
    use crate::microfacet::{BETA_BINS, D_TABLE, TAB_COS, TAB_PHI};
    assert!(TAB_COS == 24 && TAB_PHI == 9, "lobe_table8's 24 × 9 grid");
    assert!(D_TABLE == 1024, "reflect8's D table of 1025 values");
    assert!(BETA_BINS == 256, "reflect8's 256 β bins");
    assert!(
        crate::yarn::GROUPS == 1,
        "the flat weft's one group of body coupling"
    );
};

#[derive(Clone, Copy)]
pub(crate) struct F8(pub __m256);

impl Add for F8 {
    type Output = F8;
    #[inline(always)]
    fn add(self, o: F8) -> F8 {
        F8(unsafe { _mm256_add_ps(self.0, o.0) })
    }
}
impl Sub for F8 {
    type Output = F8;
    #[inline(always)]
    fn sub(self, o: F8) -> F8 {
        F8(unsafe { _mm256_sub_ps(self.0, o.0) })
    }
}
impl Mul for F8 {
    type Output = F8;
    #[inline(always)]
    fn mul(self, o: F8) -> F8 {
        F8(unsafe { _mm256_mul_ps(self.0, o.0) })
    }
}

impl F8 {
    #[inline(always)]
    pub fn splat(x: f32) -> F8 {
        F8(unsafe { _mm256_set1_ps(x) })
    }
    #[inline(always)]
    pub fn load(a: &[f32; 8]) -> F8 {
        F8(unsafe { _mm256_loadu_ps(a.as_ptr()) })
    }
    #[inline(always)]
    pub fn store(self) -> [f32; 8] {
        let mut a = [0.0; 8];
        unsafe { _mm256_storeu_ps(a.as_mut_ptr(), self.0) };
        a
    }
    #[inline(always)]
    fn div(self, o: F8) -> F8 {
        F8(unsafe { _mm256_div_ps(self.0, o.0) })
    }
    #[inline(always)]
    fn min(self, o: F8) -> F8 {
        F8(unsafe { _mm256_min_ps(self.0, o.0) })
    }
    #[inline(always)]
    fn max(self, o: F8) -> F8 {
        F8(unsafe { _mm256_max_ps(self.0, o.0) })
    }
    #[inline(always)]
    fn sqrt(self) -> F8 {
        F8(unsafe { _mm256_sqrt_ps(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> F8 {
        F8(unsafe { _mm256_andnot_ps(_mm256_set1_ps(-0.0), self.0) })
    }
    #[inline(always)]
    fn gt(self, o: F8) -> F8 {
        F8(unsafe { _mm256_cmp_ps::<_CMP_GT_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn neg(self) -> F8 {
        F8(unsafe { _mm256_xor_ps(self.0, _mm256_set1_ps(-0.0)) })
    }
    #[inline(always)]
    fn and(self, o: F8) -> F8 {
        F8(unsafe { _mm256_and_ps(self.0, o.0) })
    }
    /// `mask ? a : b`.
    #[inline(always)]
    fn select(mask: F8, a: F8, b: F8) -> F8 {
        F8(unsafe { _mm256_blendv_ps(b.0, a.0, mask.0) })
    }
    #[inline(always)]
    fn fma(a: F8, b: F8, c: F8) -> F8 {
        F8(unsafe { _mm256_fmadd_ps(a.0, b.0, c.0) })
    }
}

/// `e^x`, within a few ulp over the range a slant takes (Cody–Waite reduction and a degree-6
/// polynomial).
#[inline(always)]
fn exp8(x: F8) -> F8 {
    unsafe {
        let x = x.max(F8::splat(-87.0)).min(F8::splat(88.0));
        let n = _mm256_round_ps::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(
            (x * F8::splat(std::f32::consts::LOG2_E)).0,
        );
        let n = F8(n);
        let r = F8::fma(n, F8::splat(-0.693_145_75), x);
        let r = F8::fma(n, F8::splat(-1.428_606_8e-6), r);
        let mut p = F8::splat(1.987_569_1e-4);
        p = F8::fma(p, r, F8::splat(1.398_199_9e-3));
        p = F8::fma(p, r, F8::splat(8.333_452e-3));
        p = F8::fma(p, r, F8::splat(4.166_579_6e-2));
        p = F8::fma(p, r, F8::splat(1.666_666_5e-1));
        p = F8::fma(p, r, F8::splat(0.5));
        p = F8::fma(p * r, r, r + F8::splat(1.0));
        let e = _mm256_slli_epi32::<23>(_mm256_add_epi32(
            _mm256_cvtps_epi32(n.0),
            _mm256_set1_epi32(127),
        ));
        p * F8(_mm256_castsi256_ps(e))
    }
}

/// `a b c d` interpolated bilinearly: `a`–`b` and `c`–`d` by `fp`, then the two by `fc`.
/// (The lanes' helpers are functions, not closures: a closure is compiled without the
/// kernel's AVX2, and one the compiler did not inline called every product out of line.)
#[inline(always)]
fn lerp2(a: F8, b: F8, c: F8, d: F8, fp: F8, fc: F8) -> F8 {
    let one = F8::splat(1.0);
    let lo = a * (one - fp) + b * fp;
    let hi = c * (one - fp) + d * fp;
    lo * (one - fc) + hi * fc
}

/// `drawloom_cloth::luminance`, lane by lane.
#[inline(always)]
fn lum8(c: [F8; 3]) -> F8 {
    F8::splat(0.2126) * c[0] + F8::splat(0.7152) * c[1] + F8::splat(0.0722) * c[2]
}

/// Three rows of lanes.
#[inline(always)]
fn load3(a: &[[f32; 8]; 3]) -> [F8; 3] {
    [F8::load(&a[0]), F8::load(&a[1]), F8::load(&a[2])]
}

/// `v` in the frame whose rows are `frame[3 r ..]`, lane by lane (`yarn::to_frame`).
#[inline(always)]
fn to_frame8(frame: &[[f32; 8]; 9], v: [F8; 3]) -> [F8; 3] {
    let f = |k: usize| F8::load(&frame[k]);
    [
        v[0] * f(0) + v[1] * f(1) + v[2] * f(2),
        v[0] * f(3) + v[1] * f(4) + v[2] * f(5),
        v[0] * f(6) + v[1] * f(7) + v[2] * f(8),
    ]
}

/// `fastmath::asin` in lanes, the same operations in the same order (so the same bits).
#[inline(always)]
fn asin8(x: F8) -> F8 {
    unsafe {
        let one = F8::splat(1.0);
        let ax = x.abs();
        // Not `min`, which would take 1 for a NaN.
        let a = F8::select(ax.gt(one), one, ax);
        let far = a.gt(F8::splat(0.5));
        let zf = F8::splat(0.5) * (one - a);
        let z = F8::select(far, zf, a * a);
        let sq = F8::select(far, zf.sqrt(), a);
        let mut p = F8::splat(4.216_32e-2) * z + F8::splat(2.418_131e-2);
        p = p * z + F8::splat(4.547_002_6e-2);
        p = p * z + F8::splat(7.495_300_3e-2);
        p = p * z + F8::splat(1.666_675_2e-1);
        let p = p * z * sq + sq;
        let p = F8::select(
            far,
            F8::splat(std::f32::consts::FRAC_PI_2) - F8::splat(2.0) * p,
            p,
        );
        // copysign
        let sign = _mm256_and_ps(x.0, _mm256_set1_ps(-0.0));
        F8(_mm256_or_ps(p.abs().0, sign))
    }
}

/// Cell and fraction of `v` as `yarn::cell_of` finds them, lane by lane, with the very
/// operations (so the same bits): `v − ½ + 1.5 · 2²³` rounds to a whole number whose low
/// mantissa bits count from the offset.
#[inline(always)]
fn cell_of8(v: F8) -> (__m256i, F8) {
    const OFFSET: f32 = 12_582_912.0;
    unsafe {
        let r = (v - F8::splat(0.5)) + F8::splat(OFFSET);
        let i = _mm256_sub_epi32(
            _mm256_castps_si256(r.0),
            _mm256_set1_epi32(OFFSET.to_bits() as i32),
        );
        (i, v - (r - F8::splat(OFFSET)))
    }
}

/// `microfacet::split`: the cell of `x ∈ [0, n − 1]` on a grid of `n` points, the last cell's
/// far end as `(n − 2, 1)`.
#[inline(always)]
fn split8(x: F8, n: usize) -> (__m256i, F8) {
    let (i, t) = cell_of8(x.max(F8::splat(0.0)).min(F8::splat((n - 1) as f32)));
    unsafe {
        let last = _mm256_set1_epi32(n as i32 - 2);
        let over = _mm256_cmpgt_epi32(i, last);
        let i = _mm256_blendv_epi8(i, last, over);
        let t = F8::select(F8(_mm256_castsi256_ps(over)), F8::splat(1.0), t);
        (i, t)
    }
}

/// Everything an evaluation at one point reads, eight points side by side (slot by slot; a
/// slot is one point and one incoming direction).
#[derive(Clone)]
pub(crate) struct EvalLanes {
    /// Frame rows (fibre, across, normal), `[row * 3 + axis][slot]`.
    pub frame: [[f32; 8]; 9],
    pub f0: [[f32; 8]; 3],
    pub f0_bound: [f32; 8],
    pub body_r: [[f32; 8]; 3],
    pub body_t: [[f32; 8]; 3],
    pub mask: [f32; 8],
    pub inv_rest: [f32; 8],
    pub fibre: [f32; 8],
    pub fibre_albedo: [[f32; 8]; 3],
    /// The point's population's tables: `D` over `|h·axis|`, the lobe-albedo table (`[e1,
    /// e5]` per node), and `1 / ⟨h·n⟩`; the slant's `ln t` and `1 / (1 − S̄)`.
    pub d_tab: [*const f32; 8],
    pub ct_tab: [*const f32; 8],
    pub inv_mean_cos: [f32; 8],
    pub ln_t: [f32; 8],
    pub slant_inv_rest: [f32; 8],
    /// The draw's lobe weights over their sum (`w[0]`, `w[1]` of `Outgoing`, times
    /// `inv_total`), and the `β` bins' cumulative masses: the density of a reflection.
    pub w0: [f32; 8],
    pub w1: [f32; 8],
    pub inv_total: [f32; 8],
    pub cdf_tab: [*const f32; 8],
    /// What `wo` gave: `wo` in the thread's frame, `wo.z`, the lobe's bound and the slant.
    pub lo: [[f32; 8]; 3],
    pub wo_z: [f32; 8],
    pub e_o: [f32; 8],
    pub s_o: [f32; 8],
    /// The picks that hide a warp point: `δ` (0 where none hide it), the share seen from
    /// `wo` (1 where all is), the weft's table side (±1), colour, base reflectance and
    /// crossing colour, and what the weft's tables gave for `wo`.
    pub depth: [f32; 8],
    pub seen: [f32; 8],
    pub side: [f32; 8],
    pub w_color: [[f32; 8]; 3],
    pub w_f0: [[f32; 8]; 3],
    pub w_cross: [[f32; 8]; 3],
    pub ot: [[f32; 8]; 3],
    pub o: [[f32; 8]; 2],
    /// The incoming direction (cloth frame, `z > 0`).
    pub wi: [[f32; 8]; 3],
    /// The outgoing direction (cloth frame, `z > 0`).
    pub wo: [[f32; 8]; 3],
}

impl Default for EvalLanes {
    #[inline(always)]
    fn default() -> Self {
        let z = [0.0; 8];
        let z3 = [z; 3];
        EvalLanes {
            frame: [z; 9],
            f0: z3,
            f0_bound: z,
            body_r: z3,
            body_t: z3,
            mask: z,
            inv_rest: z,
            fibre: z,
            fibre_albedo: z3,
            d_tab: [std::ptr::null(); 8],
            ct_tab: [std::ptr::null(); 8],
            inv_mean_cos: z,
            ln_t: z,
            slant_inv_rest: z,
            w0: z,
            w1: z,
            inv_total: z,
            cdf_tab: [std::ptr::null(); 8],
            lo: z3,
            wo_z: z,
            e_o: z,
            s_o: z,
            depth: z,
            seen: [1.0; 8],
            side: [1.0; 8],
            w_color: z3,
            w_f0: z3,
            w_cross: z3,
            ot: z3,
            o: [z; 2],
            wi: z3,
            wo: z3,
        }
    }
}

impl EvalLanes {
    /// Slot `k`: the thread point `c` (its `Surface::Thread`), what `wo` gave it (`out`,
    /// worked out one by one), `wo`, and the direction `wi` to evaluate.
    #[cfg(test)]
    pub(crate) fn set(
        &mut self,
        k: usize,
        c: &crate::closeup::CloseUp<'_>,
        out: &crate::closeup::Outgoing,
        wo: glam::Vec3,
        wi: glam::Vec3,
    ) {
        self.set_static(k, c, wo);
        for r in 0..3 {
            self.lo[r][k] = out.lo[r];
            self.wi[r][k] = wi[r];
        }
        self.e_o[k] = out.e_o;
        self.s_o[k] = out.s_o;
        self.w0[k] = out.w[0];
        self.w1[k] = out.w[1];
        self.inv_total[k] = out.inv_total;
        self.seen[k] = 1.0;
        if let Some(hidden) = &out.hidden {
            self.seen[k] = hidden.seen;
            for r in 0..3 {
                self.ot[r][k] = hidden.weft.ot[r];
            }
            self.o[0][k] = hidden.weft.o[0];
            self.o[1][k] = hidden.weft.o[1];
        }
    }

    /// Slot `k`'s point before `wo`'s work: the thread point `c` (its `Surface::Thread`) and
    /// `wo`.
    #[inline(always)]
    pub(crate) fn set_static(&mut self, k: usize, c: &crate::closeup::CloseUp<'_>, wo: glam::Vec3) {
        let crate::closeup::Surface::Thread {
            frame,
            f0,
            f0_bound,
            body_r,
            body_t,
            mask,
            inv_rest,
            fibre,
            fibre_albedo,
        } = c.surface
        else {
            unreachable!("a thread point")
        };
        for (r, row) in frame.iter().enumerate() {
            for (a, &v) in row.to_array().iter().enumerate() {
                self.frame[3 * r + a][k] = v;
            }
        }
        for r in 0..3 {
            self.f0[r][k] = f0[r];
            self.body_r[r][k] = body_r[r];
            self.body_t[r][k] = body_t[r];
            self.fibre_albedo[r][k] = fibre_albedo[r];
            self.wo[r][k] = wo[r];
        }
        self.f0_bound[k] = f0_bound;
        self.mask[k] = mask;
        self.inv_rest[k] = inv_rest;
        self.fibre[k] = fibre;
        let (d, ct, imc, cdf) = c.fibre_pop.lane_tables();
        self.d_tab[k] = d.as_ptr();
        self.ct_tab[k] = ct.as_ptr();
        self.cdf_tab[k] = cdf.as_ptr();
        self.inv_mean_cos[k] = imc;
        self.ln_t[k] = c.slant.ln_t;
        self.slant_inv_rest[k] = c.slant.inv_rest;
        self.wo_z[k] = wo.z;
        self.depth[k] = c.hiding.as_ref().map_or(0.0, |h| h.depth);
        if let Some(hide) = &c.hiding {
            self.side[k] = if hide.weft.side == drawloom_weave::Side::Front {
                1.0
            } else {
                -1.0
            };
            for r in 0..3 {
                self.w_color[r][k] = hide.weft.color[r];
                self.w_f0[r][k] = hide.weft.f0[r];
                self.w_cross[r][k] = hide.weft.cross[r];
            }
        }
    }
}

/// Four floats from each of eight addresses, turned into four vectors (float `c` of every
/// address in vector `c`): a table's node or two nodes side by side, eight lanes at a time,
/// in eight loads and eight shuffles where gathers took a load per float.
///
/// # Safety
/// Each address must have four floats readable from it.
#[inline(always)]
unsafe fn load4_t(p: [*const f32; 8]) -> [F8; 4] {
    unsafe {
        let row = |a: *const f32, b: *const f32| {
            _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(_mm_loadu_ps(a)), _mm_loadu_ps(b))
        };
        let (r0, r1, r2, r3) = (
            row(p[0], p[4]),
            row(p[1], p[5]),
            row(p[2], p[6]),
            row(p[3], p[7]),
        );
        let t0 = _mm256_unpacklo_ps(r0, r1);
        let t1 = _mm256_unpacklo_ps(r2, r3);
        let t2 = _mm256_unpackhi_ps(r0, r1);
        let t3 = _mm256_unpackhi_ps(r2, r3);
        [
            F8(_mm256_shuffle_ps::<0x44>(t0, t1)),
            F8(_mm256_shuffle_ps::<0xEE>(t0, t1)),
            F8(_mm256_shuffle_ps::<0x44>(t2, t3)),
            F8(_mm256_shuffle_ps::<0xEE>(t2, t3)),
        ]
    }
}

/// [`load4_t`] for two floats an address.
///
/// # Safety
/// Each address must have two floats readable from it.
#[inline(always)]
unsafe fn load2_t(p: [*const f32; 8]) -> [F8; 2] {
    unsafe {
        let row = |a: *const f32, b: *const f32| {
            let lo = _mm_castpd_ps(_mm_load_sd(a as *const f64));
            let hi = _mm_castpd_ps(_mm_load_sd(b as *const f64));
            _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(lo), hi)
        };
        let (r0, r1, r2, r3) = (
            row(p[0], p[4]),
            row(p[1], p[5]),
            row(p[2], p[6]),
            row(p[3], p[7]),
        );
        let t0 = _mm256_unpacklo_ps(r0, r1);
        let t1 = _mm256_unpacklo_ps(r2, r3);
        [
            F8(_mm256_shuffle_ps::<0x44>(t0, t1)),
            F8(_mm256_shuffle_ps::<0xEE>(t0, t1)),
        ]
    }
}

/// The eight lanes of an index vector.
#[inline(always)]
fn lanes_of_index(i: __m256i) -> [i32; 8] {
    let mut a = [0i32; 8];
    unsafe { _mm256_storeu_si256(a.as_mut_ptr() as *mut __m256i, i) };
    a
}

/// Channel `k` of a disk table's bilinear lookup at `w`, for every `k < N`.
#[inline(always)]
unsafe fn disk8<const N: usize>(t: &crate::yarn::DiskTable<N>, w: [F8; 3]) -> [F8; N] {
    let one = F8::splat(1.0);
    let k = one.div((one + w[2].max(F8::splat(0.0)).min(one)).sqrt());
    let (x, y) = (w[0] * k, w[1] * k);
    let s = F8::splat(t.half_span);
    let top = F8::splat(t.top);
    let (i, tx) = cell_of8(((x + one) * s).max(F8::splat(0.0)).min(top));
    let (j, ty) = cell_of8(((y + one) * s).max(F8::splat(0.0)).min(top));
    let flat = t.v.as_ptr() as *const f32;
    let node = unsafe { _mm256_add_epi32(_mm256_mullo_epi32(j, _mm256_set1_epi32(t.g as i32)), i) };
    let node = lanes_of_index(node);
    let (w00, w10) = ((one - tx) * (one - ty), tx * (one - ty));
    let (w01, w11) = ((one - tx) * ty, tx * ty);
    // Each lane's corner nodes `k`, `k + 1` lie side by side, and `k + g`, `k + g + 1`.
    let at = |row: usize, col: usize| -> [*const f32; 8] {
        node.map(|k| unsafe { flat.add((k as usize + row * t.g + col) * N) })
    };
    let mut out = [F8::splat(0.0); N];
    unsafe {
        match N {
            2 => {
                let [a0, a1, b0, b1] = load4_t(at(0, 0));
                let [c0, c1, d0, d1] = load4_t(at(1, 0));
                out[0] = a0 * w00 + b0 * w10 + c0 * w01 + d0 * w11;
                out[1] = a1 * w00 + b1 * w10 + c1 * w01 + d1 * w11;
            }
            4 => {
                let a = load4_t(at(0, 0));
                let b = load4_t(at(0, 1));
                let c = load4_t(at(1, 0));
                let d = load4_t(at(1, 1));
                for n in 0..4 {
                    out[n] = a[n] * w00 + b[n] * w10 + c[n] * w01 + d[n] * w11;
                }
            }
            _ => unreachable!("tables of two or four channels"),
        }
    }
    out
}

/// `FlatWeft::reflect` in eight slots: the flat weft seen in the share the picks hide.
#[inline(always)]
unsafe fn weft8(wt: &crate::yarn::ClassTable, t: &EvalLanes, w: [F8; 3], back: F8) -> [F8; 3] {
    let one = F8::splat(1.0);
    let zero = F8::splat(0.0);
    let sx = F8::load(&t.side);
    let it = [sx * w[1], zero - sx * w[0], w[2]];
    let ot = [F8::load(&t.ot[0]), F8::load(&t.ot[1]), F8::load(&t.ot[2])];
    let hw = [ot[0] + it[0], ot[1] + it[1], ot[2] + it[2]];
    let hl2 = hw[0] * hw[0] + hw[1] * hw[1] + hw[2] * hw[2];
    let hinv = F8::select(hl2.gt(zero), one.div(hl2.sqrt()), zero);
    let hw = [hw[0] * hinv, hw[1] * hinv, hw[2] * hinv];
    let woh = ot[0] * hw[0] + ot[1] * hw[1] + ot[2] * hw[2];
    let iv = unsafe { disk8(&wt.dir, it) };
    let dv = unsafe { disk8(&wt.d, hw) };
    // `mean_facet_lobe`.
    let nl2 = dv[1] * dv[1] + dv[2] * dv[2] + dv[3] * dv[3];
    let ninv = F8::select(nl2.gt(zero), one.div(nl2.sqrt()), zero);
    let n = [dv[1] * ninv, dv[2] * ninv, dv[3] * ninv];
    let no = n[0] * ot[0] + n[1] * ot[1] + n[2] * ot[2];
    let ni = n[0] * it[0] + n[1] * it[1] + n[2] * it[2];
    let nh = n[0] * hw[0] + n[1] * hw[1] + n[2] * hw[2];
    let inv_oh = one.div(woh.max(F8::splat(1e-6)));
    let gl = (F8::splat(2.0) * nh * inv_oh * no.min(ni)).min(one);
    let lobe = gl.div(F8::splat(4.0) * no.max(ot[2]) * ni.max(it[2]));
    let lobe = F8::select(no.gt(zero).and(ni.gt(zero)).and(nh.gt(zero)), lobe, zero);
    let o1 = F8::load(&t.o[1]);
    let wspec = F8::select(
        woh.gt(zero).and(dv[0].gt(zero)),
        dv[0] * lobe * o1.min(iv[1]),
        zero,
    );
    let wcoup = (one - F8::load(&t.o[0])) * (one - iv[0]) * F8::splat(wt.inv_rest);
    let xm = wt.x_mean[0];
    let wc = wcoup * (F8::splat(xm[0]) + F8::splat(xm[1]) * back);
    let wx = wcoup * (F8::splat(xm[2]) + F8::splat(xm[3]) * back);
    let c = (one - woh).max(zero).min(one);
    let c2 = c * c;
    let sw = c2 * c2 * c;
    let pi = F8::splat(std::f32::consts::PI);
    let mut out = [zero; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let f0 = F8::load(&t.w_f0[k]);
        *o = wspec * (f0 + (one - f0) * sw)
            + wc.div(pi) * F8::load(&t.w_color[k])
            + wx.div(pi) * F8::load(&t.w_cross[k]);
    }
    out
}

/// `[e1, e5]` of each slot's lobe-albedo table (`Population::ct_albedo`'s `HemiTable`, at
/// `ct[k]`) at the direction `l` in the thread's frame, bilinear as `HemiTable::at` is, the
/// same operations: the elevation cell by `l.z`, the azimuth by `|l.y| / |l_xy|`.
///
/// # Safety
/// Each `ct[k]` must be such a table (24 × 9 nodes of two floats).
#[inline(always)]
unsafe fn lobe_table8(ct: &[*const f32; 8], l: [F8; 3]) -> [F8; 2] {
    let (one, zero) = (F8::splat(1.0), F8::splat(0.0));
    let (c0, fc) = split8(l[2].max(zero).min(one) * F8::splat(23.0), 24);
    let h2 = l[0] * l[0] + l[1] * l[1];
    let sin_y = F8::select(h2.gt(F8::splat(1e-24)), l[1].abs().div(h2.sqrt()), zero);
    let (p0, fp) = split8(sin_y * F8::splat(8.0), 9);
    let base = unsafe {
        _mm256_slli_epi32::<1>(_mm256_add_epi32(
            _mm256_mullo_epi32(c0, _mm256_set1_epi32(9)),
            p0,
        ))
    };
    let bi = lanes_of_index(base);
    // Corners (c0, p0) and (c0, p0 + 1) side by side, `[e1, e5]` each; the next row 18 on.
    // SAFETY: `c0 ≤ 22` and `p0 ≤ 7`, so both pairs of nodes lie in the table.
    let [a1, a5, b1, b5] = unsafe { load4_t(std::array::from_fn(|k| ct[k].add(bi[k] as usize))) };
    let [c1, c5, d1, d5] =
        unsafe { load4_t(std::array::from_fn(|k| ct[k].add(bi[k] as usize + 18))) };
    [lerp2(a1, b1, c1, d1, fp, fc), lerp2(a5, b5, c5, d5, fp, fc)]
}

/// What `wo` gives eight thread points (`CloseUp::outgoing`), the same operations in the
/// same order, so the same bits (the slant's exponential is the library's, lane by lane: the
/// lobe weights decide the draw): `wo` in the thread's frame, the lobe's bound and own
/// albedo (its albedo table), the slant, the three lobe weights and their inverse sum, and
/// where the picks hide a warp point, the share seen and the flat weft's table for `wo`.
/// Written into `t`; the third weight is returned.
#[inline(always)]
unsafe fn outgoing8(t: &mut EvalLanes, weft: Option<&crate::yarn::ClassTable>) -> [f32; 8] {
    let one = F8::splat(1.0);
    let zero = F8::splat(0.0);
    let w = [F8::load(&t.wo[0]), F8::load(&t.wo[1]), F8::load(&t.wo[2])];
    let lo = to_frame8(&t.frame, w);
    // The lobe's albedo table at `lo` (`lobe_albedos`).
    let [e1, e5] = unsafe { lobe_table8(&t.ct_tab, lo) };
    let f0 = load3(&t.f0);
    let lum_f0 = lum8(f0);
    let up = lo[2].gt(zero);
    let m = (lo[2].div(w[2])).min(one);
    let e_bound = (F8::load(&t.f0_bound) * (e1 - e5) + e5).min(one);
    let e_own = (lum_f0 * (e1 - e5) + e5).min(one);
    let e_o = F8::select(up, m * e_bound, zero);
    let e_lobe = F8::select(up, m * e_own, zero);
    // The slant, `T̄^(1/|cos| − 1)`: the library's exponential, lane by lane.
    let s_o: [f32; 8] =
        std::array::from_fn(|k| (t.ln_t[k] * (1.0 / t.wo[2][k].abs().max(1e-3) - 1.0)).exp());
    let s_o8 = F8::load(&s_o);
    let fibre = F8::load(&t.fibre);
    let thread = one - fibre;
    let body_r = load3(&t.body_r);
    let body_t = load3(&t.body_t);
    let rest = one - s_o8;
    let w0 = thread * F8::load(&t.mask) * e_lobe + F8::splat(1e-3);
    let w1 = thread
        * (one - e_o)
        * lum8([
            body_r[0] + body_t[0] * rest,
            body_r[1] + body_t[1] * rest,
            body_r[2] + body_t[2] * rest,
        ])
        + fibre * lum8(load3(&t.fibre_albedo))
        + F8::splat(1e-3);
    let w2 = thread * (one - e_o) * lum8(body_t) * s_o8 + F8::splat(1e-3);
    let total = w0 + w1 + w2;
    let inv_total = F8::select(total.gt(zero), one.div(total), zero);
    // The picks' hiding (`warp_seen`), and the flat weft's table at `wo` in its frame.
    let depth = F8::load(&t.depth);
    let seen = F8::select(
        depth.gt(zero),
        one - (depth * w[0].abs()).div(w[2].max(F8::splat(1e-6))).min(one),
        one,
    );
    let seen_a = seen.store();
    if let Some(wt) = weft
        && seen_a.iter().any(|&s| s < 1.0)
    {
        let sx = F8::load(&t.side);
        let ot = [sx * w[1], (sx * w[0]).neg(), w[2]];
        let o = unsafe { disk8(&wt.dir, ot) };
        t.ot = ot.map(F8::store);
        t.o = [o[0].store(), o[1].store()];
    }
    t.lo = lo.map(F8::store);
    t.e_o = e_o.store();
    t.s_o = s_o;
    t.w0 = w0.store();
    t.w1 = w1.store();
    t.inv_total = inv_total.store();
    t.seen = seen_a;
    w2.store()
}

/// `(sin x, cos x)` for `|x| ≤ π/2`: Cephes's polynomials on `[0, π/4]`, and beyond, the
/// other's at `π/2 − |x|` (split in two parts, so that near `π/2` it keeps its digits).
/// Within 2e-7 of the library's (tested).
#[inline(always)]
fn sin_cos8(x: F8) -> (F8, F8) {
    let ax = x.abs();
    let big = ax.gt(F8::splat(std::f32::consts::FRAC_PI_4));
    let rest = (F8::splat(1.570_796_4) - ax) + F8::splat(-4.371_139e-8);
    let y = F8::select(big, rest, ax);
    let z = y * y;
    let s = y + y
        * z
        * (F8::splat(-1.666_665_5e-1)
            + z * (F8::splat(8.332_161e-3) + z * F8::splat(-1.951_529_6e-4)));
    let c = F8::splat(1.0) - F8::splat(0.5) * z
        + z * z
            * (F8::splat(4.166_664_6e-2)
                + z * (F8::splat(-1.388_731_6e-3) + z * F8::splat(2.443_315_7e-5)));
    let (sin_a, cos_a) = (F8::select(big, c, s), F8::select(big, s, c));
    let sign = F8(unsafe { _mm256_and_ps(x.0, _mm256_set1_ps(-0.0)) });
    (F8(unsafe { _mm256_or_ps(sin_a.0, sign.0) }), cos_a)
}

/// The lobe's and the body's draws (`Population::sample_h_seen` reflected about the half
/// vector, in the thread's frame, and `sample_cosine`) for the eight slots of `t`, with `beta`
/// each slot's `β` (`Population::sample_beta` of `u[0]`): `(lobe direction, whether it is
/// one, body direction)`, each in the cloth's frame.
#[inline(always)]
fn draw8(t: &EvalLanes, beta: &[f32; 8], u: &[[f32; 8]; 2]) -> ([F8; 3], F8, [F8; 3]) {
    use std::f32::consts::{FRAC_PI_2, FRAC_PI_4};
    let one = F8::splat(1.0);
    let zero = F8::splat(0.0);
    let half = F8::splat(0.5);
    let lo = load3(&t.lo);
    let (u0, u1) = (F8::load(&u[0]), F8::load(&u[1]));
    // The lobe: half vectors from the fibres seen from `wo`.
    let p = (lo[1] * lo[1] + lo[2] * lo[2]).sqrt().max(F8::splat(1e-12));
    let c = lo[2].div(p).max(F8::splat(-1.0)).min(one);
    let cos_half = ((one + c) * half).sqrt();
    let sin_half = ((one - c) * half).sqrt().abs();
    let sin_half =
        F8(unsafe { _mm256_or_ps(sin_half.0, _mm256_and_ps(lo[1].0, _mm256_set1_ps(-0.0))) });
    let (sd, cd) = sin_cos8((u1 - half) * F8::splat(FRAC_PI_2));
    let sin_g = sin_half * cd + cos_half * sd;
    let cos_g = cos_half * cd - sin_half * sd;
    let (sb, cb) = sin_cos8(F8::load(beta));
    let h = [sb, cb * sin_g, cb * cos_g];
    let oh = lo[0] * h[0] + lo[1] * h[1] + lo[2] * h[2];
    let two_oh = F8::splat(2.0) * oh;
    let li = [
        two_oh * h[0] - lo[0],
        two_oh * h[1] - lo[1],
        two_oh * h[2] - lo[2],
    ];
    let f = |k: usize| F8::load(&t.frame[k]);
    let wi = [
        f(0) * li[0] + f(3) * li[1] + f(6) * li[2],
        f(1) * li[0] + f(4) * li[1] + f(7) * li[2],
        f(2) * li[0] + f(5) * li[1] + f(8) * li[2],
    ];
    let ok = lo[2]
        .gt(zero)
        .and(oh.gt(zero))
        .and(wi[2].gt(zero))
        .and(li[2].gt(zero));
    // The body: the concentric map of the square onto the disk, lifted to the hemisphere.
    let (a, b) = (F8::splat(2.0) * u0 - one, F8::splat(2.0) * u1 - one);
    let wide = a.abs().gt(b.abs());
    let r = F8::select(wide, a, b);
    let ratio = F8::select(wide, b.div(a), a.div(b));
    let (st, ct) = sin_cos8(F8::splat(FRAC_PI_4) * ratio);
    let centre = F8(unsafe {
        _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_EQ_OQ>(a.0, zero.0),
            _mm256_cmp_ps::<_CMP_EQ_OQ>(b.0, zero.0),
        )
    });
    let x = F8::select(centre, zero, r * F8::select(wide, ct, st));
    let y = F8::select(centre, zero, r * F8::select(wide, st, ct));
    let z = (one - x * x - y * y).max(zero).sqrt();
    (wi, ok, [x, y, z])
}

/// The reflection (`wi.z > 0`) of eight thread points towards their `wi`: what
/// `CloseUp::eval_from` gives each, the picks' hiding and the flat weft included; and where
/// `PDF`, the density of drawing each `wi`, zeros otherwise (towards a light sample the
/// lanes' density is never read: the β bins' arcsine, two roots and two divisions saved).
///
/// # Safety
/// The processor must have AVX2 and FMA.
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn reflect8<const PDF: bool>(
    weft: Option<&crate::yarn::ClassTable>,
    t: &EvalLanes,
) -> ([[f32; 8]; 3], [f32; 8]) {
    let inv_mean_cos = F8::load(&t.inv_mean_cos);
    let one = F8::splat(1.0);
    let zero = F8::splat(0.0);
    let w = [F8::load(&t.wi[0]), F8::load(&t.wi[1]), F8::load(&t.wi[2])];
    let li = to_frame8(&t.frame, w);
    let lo = [F8::load(&t.lo[0]), F8::load(&t.lo[1]), F8::load(&t.lo[2])];
    let wo_z = F8::load(&t.wo_z);
    // The lobe, in the tilted frame: half vector, the tilt's share, D from its table.
    let hs = [lo[0] + li[0], lo[1] + li[1], lo[2] + li[2]];
    let inv = one.div((hs[0] * hs[0] + hs[1] * hs[1] + hs[2] * hs[2]).sqrt());
    let h = [hs[0] * inv, hs[1] * inv, hs[2] * inv];
    let m = (lo[2].div(wo_z)).min(one) * (li[2].div(w[2])).min(one);
    let x = (h[0].abs().min(F8::splat(1.0 - 1e-7)) * F8::splat(1024.0))
        .max(zero)
        .min(F8::splat(1023.0));
    let i = unsafe { _mm256_cvttps_epi32(x.0) };
    let f = x - F8(unsafe { _mm256_cvtepi32_ps(i) });
    let di = lanes_of_index(i);
    // SAFETY: `i ≤ 1023` in a table of 1025.
    let [dl, dh] = unsafe { load2_t(std::array::from_fn(|k| t.d_tab[k].add(di[k] as usize))) };
    let d = dl * (one - f) + dh * f;
    let d = F8::select(h[2].gt(zero), d, zero);
    let oh_raw = lo[0] * h[0] + lo[1] * h[1] + lo[2] * h[2];
    let ih_raw = li[0] * h[0] + li[1] * h[1] + li[2] * h[2];
    let (oh, ih) = (oh_raw.max(F8::splat(1e-6)), ih_raw.max(F8::splat(1e-6)));
    let g = (F8::splat(2.0) * h[2] * (lo[2] * ih).min(li[2] * oh).div(oh * ih)).min(one);
    let ct_v = d * inv_mean_cos * g.div(F8::splat(4.0) * li[2] * lo[2]);
    let both_up = lo[2].gt(zero).and(li[2].gt(zero));
    let c = (one - ih_raw).max(zero).min(one);
    let c2 = c * c;
    let sw = c2 * c2 * c;
    let spec_w = F8::select(both_up, m * ct_v, zero);
    // The lobe's bound towards `wi`: the Cook–Torrance albedo table at `li`.
    let [e1, e5] = unsafe { lobe_table8(&t.ct_tab, li) };
    let f0b = F8::load(&t.f0_bound);
    let e = (f0b * (e1 - e5) + e5).min(one);
    let mi = (li[2].div(w[2])).min(one);
    let e_i = F8::select(li[2].gt(zero), mi * e, zero);
    let coupling = (one - F8::load(&t.e_o)) * (one - e_i) * F8::load(&t.inv_rest);
    // The slant.
    let cosw = w[2].abs().max(F8::splat(1e-3));
    let s_i = exp8(F8::load(&t.ln_t) * (one.div(cosw) - one));
    let s_o = F8::load(&t.s_o);
    let back = (one - s_o) * (one - s_i) * F8::load(&t.slant_inv_rest);
    // The flat weft where the picks hide the point from `wo` (none do in a slot whose seen
    // share is 1: its weft part has weight 0, and is not worked out where no slot needs it).
    let depth = F8::load(&t.depth);
    let si = F8::select(
        depth.gt(zero),
        one - (depth * w[0].abs()).div(w[2].max(F8::splat(1e-6))).min(one),
        one,
    );
    let hseen = F8::load(&t.seen);
    let hidden_part = (one - hseen) * (one - si);
    let weft = match weft {
        Some(wt) if t.seen.iter().any(|&s| s < 1.0) => unsafe { weft8(wt, t, w, back) },
        _ => [zero; 3],
    };
    let mask = F8::load(&t.mask);
    let fibre = F8::load(&t.fibre);
    let thread = one - fibre;
    let kb = coupling * F8::splat(FRAC_1_PI);
    let pdf = if PDF {
        // SAFETY: as for the function.
        unsafe { reflect_pdf8(t, lo, w, h, oh_raw, both_up) }
    } else {
        [0.0; 8]
    };
    let mut out = [[0.0; 8]; 3];
    for k in 0..3 {
        let f0 = F8::load(&t.f0[k]);
        let spec = spec_w * (f0 + (one - f0) * sw);
        let body = (F8::load(&t.body_r[k]) + F8::load(&t.body_t[k]) * back) * kb;
        let own = mask * spec + body;
        let seen = hseen * si * own + hidden_part * weft[k];
        let v = thread * seen + fibre * F8::splat(FRAC_1_PI) * F8::load(&t.fibre_albedo[k]);
        out[k] = v.store();
    }
    (out, pdf)
}

/// [`reflect8`]'s density of drawing `wi` (a reflection, `CloseUp::pdf_from`), given the
/// outgoing and incoming directions in the tilted frame (`lo`; `w` in the cloth's), the half
/// vector, `lo · h` before its floor, and where both are above the thread: the lobe's half
/// vectors from the fibres seen from `wo` (`Population::pdf_h_seen`), and the cosine.
///
/// # Safety
/// The processor must have AVX2 and FMA.
#[inline(always)]
unsafe fn reflect_pdf8(
    t: &EvalLanes,
    lo: [F8; 3],
    w: [F8; 3],
    h: [F8; 3],
    oh_raw: F8,
    both_up: F8,
) -> [f32; 8] {
    let one = F8::splat(1.0);
    let zero = F8::splat(0.0);
    let qq = h[1] * h[1] + h[2] * h[2];
    let pq = lo[1] * h[1] + lo[2] * h[2];
    let in_window = h[2]
        .gt(zero)
        .and((F8::splat(2.0) * pq * h[2]).gt(lo[2] * qq));
    let sin_b = h[0].max(F8::splat(-1.0)).min(one);
    let bx = (asin8(sin_b) + F8::splat(std::f32::consts::FRAC_PI_2))
        * F8::splat(256.0 / std::f32::consts::PI);
    let bin = unsafe { _mm256_cvttps_epi32(bx.max(zero).min(F8::splat(255.0)).0) };
    let bins = lanes_of_index(bin);
    // SAFETY: `bin ≤ 255` in 257 cumulative masses.
    let [c_lo, c_hi] =
        unsafe { load2_t(std::array::from_fn(|k| t.cdf_tab[k].add(bins[k] as usize))) };
    let cos_b = (one - sin_b * sin_b).max(zero).sqrt().max(F8::splat(1e-6));
    let pdf_h = ((c_hi - c_lo) * F8::splat(256.0 / (std::f32::consts::PI * std::f32::consts::PI)))
        .div(cos_b);
    let seen = F8::select(in_window, F8::splat(2.0) * pdf_h, zero);
    let spec_ok = oh_raw.gt(zero).and(both_up);
    let spec_pdf = F8::select(
        spec_ok,
        (F8::load(&t.w0) * seen).div(F8::splat(4.0) * oh_raw),
        zero,
    );
    let inv_total = F8::load(&t.inv_total);
    let pdf = (spec_pdf + F8::load(&t.w1) * w[2] * F8::splat(FRAC_1_PI)) * inv_total;
    F8::select(inv_total.gt(zero), pdf, zero).store()
}

/// Slot `to` a copy of slot `from`, every field.
#[inline(always)]
fn copy_slot(t: &mut EvalLanes, from: usize, to: usize) {
    macro_rules! each {
        ($($f:ident),*) => {$(
            for row in t.$f.iter_mut() {
                row[to] = row[from];
            }
        )*};
    }
    macro_rules! flat {
        ($($f:ident),*) => {$( t.$f[to] = t.$f[from]; )*};
    }
    each!(
        frame,
        f0,
        body_r,
        body_t,
        fibre_albedo,
        lo,
        w_color,
        w_f0,
        w_cross,
        ot,
        o,
        wi
    );
    flat!(
        f0_bound,
        mask,
        inv_rest,
        fibre,
        d_tab,
        ct_tab,
        inv_mean_cos,
        ln_t,
        slant_inv_rest,
        w0,
        w1,
        inv_total,
        cdf_tab,
        wo_z,
        e_o,
        s_o,
        depth,
        seen,
        side
    );
}

/// A drawn direction, its lobe, and its value and density where the lanes do not give them.
pub(crate) type Drawn = (glam::Vec3, crate::Lobe, Option<(crate::Rgb, f32)>);

/// A path vertex in a [`crate::VertexBatch`]: answered whole, or a close-up thread point
/// with its densities (and the values that are not reflections) worked out, the reflections
/// waiting for the lanes.
#[derive(Clone, Copy)]
pub(crate) enum Part {
    Done(crate::VertexScatter),
    /// Pushed, waiting for what `wo` gives.
    Pending,
    Lanes {
        /// Towards the light: the density, and the value where it is not a reflection.
        light: Option<(f32, Option<crate::Rgb>)>,
        /// The drawn direction: it and its lobe, and its value and density where it is not
        /// a reflection (the lanes give a reflection's).
        sample: Option<Drawn>,
    },
}

/// The lanes of a [`crate::VertexBatch`].
pub(crate) struct Lanes<'a> {
    /// The close-up points pushed, with their questions (`wo`, the light, the numbers).
    pub points: [Option<Question<'a>>; 8],
    pub t: EvalLanes,
    pub wi_light: [[f32; 8]; 3],
    pub wi_drawn: [[f32; 8]; 3],
    pub weft: Option<&'a crate::yarn::ClassTable>,
}

/// A close-up point's question: [`crate::Bsdf::vertex`]'s arguments.
#[derive(Clone)]
pub(crate) struct Question<'a> {
    c: crate::closeup::CloseUp<'a>,
    wo: glam::Vec3,
    light: Option<(glam::Vec3, bool)>,
    u_lobe: f32,
    u: [f32; 2],
}

impl<'a> Lanes<'a> {
    #[inline(always)]
    pub(crate) fn new() -> Self {
        Lanes {
            points: Default::default(),
            t: EvalLanes::default(),
            wi_light: [[0.0; 8], [0.0; 8], [1.0; 8]],
            wi_drawn: [[0.0; 8], [0.0; 8], [1.0; 8]],
            weft: None,
        }
    }

    /// No points pushed, the lanes kept ([`crate::VertexBatch::clear`]).
    #[inline(always)]
    pub(crate) fn clear(&mut self) {
        for point in &mut self.points {
            *point = None;
        }
        self.weft = None;
    }

    /// Vertex `k`: [`crate::Bsdf::vertex`]'s question, answered whole where the lanes do not
    /// take it.
    ///
    /// # Safety
    /// The processor must have AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn push(
        &mut self,
        k: usize,
        bsdf: &crate::Bsdf<'a>,
        wo: glam::Vec3,
        light: Option<(glam::Vec3, bool)>,
        u_lobe: f32,
        u: [f32; 2],
    ) -> Part {
        use drawloom_weave::Segment;
        let crate::Bsdf::CloseUp(c) = bsdf else {
            return Part::Done(bsdf.vertex(wo, light, u_lobe, u));
        };
        use crate::closeup::Surface;
        if wo.z <= 0.0 || !matches!(c.surface, Surface::Thread { .. } | Surface::Unshaped { .. }) {
            return Part::Done(bsdf.vertex(wo, light, u_lobe, u));
        }
        // The lanes share one flat weft's tables.
        if let Some(hide) = &c.hiding {
            let t = &hide.weft.tables.classes[1][Segment::Flat as usize];
            if self.weft.is_some_and(|w| !std::ptr::eq(w, t)) {
                return Part::Done(bsdf.vertex(wo, light, u_lobe, u));
            }
            self.weft = Some(t);
        }
        // A point still to shape is set in the lanes once `finish` has shaped it.
        if c.yarn_at().is_none() {
            self.t.set_static(k, c, wo);
        }
        self.points[k] = Some(Question {
            c: c.clone(),
            wo,
            light,
            u_lobe,
            u,
        });
        Part::Pending
    }

    /// Point `k`'s answers but its reflections' values (and the drawn reflection's density),
    /// once `t` holds what its `wo` gives (with `w2` the third lobe weight).
    #[inline(always)]
    fn answer(&mut self, k: usize, w2: f32, drawn: Option<(glam::Vec3, crate::Lobe)>) -> Part {
        use crate::closeup::{Hidden, Outgoing};
        use crate::distant::WeftFrom;
        // The draw is `finish`'s (in the lanes), from the question's numbers.
        // Read where it lies: taking the question out moved its close-up point, 290 bytes.
        let Question { c, wo, light, .. } = self.points[k].as_ref().expect("a point pushed");
        let (wo, light) = (*wo, *light);
        let t = &self.t;
        let out = Outgoing {
            lo: glam::Vec3::new(t.lo[0][k], t.lo[1][k], t.lo[2][k]),
            e_o: t.e_o[k],
            s_o: t.s_o[k],
            w: [t.w0[k], t.w1[k], w2],
            inv_total: t.inv_total[k],
            hidden: (t.seen[k] < 1.0).then(|| Hidden {
                seen: t.seen[k],
                weft: WeftFrom {
                    ot: glam::Vec3::new(t.ot[0][k], t.ot[1][k], t.ot[2][k]),
                    o: [t.o[0][k], t.o[1][k]],
                },
            }),
        };
        let light = light.map(|(wl, with_pdf)| {
            let pdf = if with_pdf {
                c.pdf_from(&out, wo, wl)
            } else {
                0.0
            };
            if wl.z > 0.0 {
                for r in 0..3 {
                    self.wi_light[r][k] = wl[r];
                }
                (pdf, None)
            } else {
                (pdf, Some(c.eval_from(&out, wo, wl)))
            }
        });
        let sample = drawn.and_then(|(wi, lobe)| {
            if wi.z > 0.0 {
                for r in 0..3 {
                    self.wi_drawn[r][k] = wi[r];
                }
                return Some((wi, lobe, None));
            }
            let pdf = c.pdf_from(&out, wo, wi);
            (pdf > 0.0).then(|| (wi, lobe, Some((c.eval_from(&out, wo, wi), pdf))))
        });
        Part::Lanes { light, sample }
    }

    /// The yarn shapes and stray-fibre covers of the points pushed unshaped
    /// ([`crate::closeup::Surface::Unshaped`]), eight at a time ([`points8`], [`covers8`])
    /// where they share the first one's yarn and mask, one by one otherwise; each thread
    /// point is then set in the lanes. A point a fibre covers whole is a fibre, answered
    /// whole here: its answer is returned in its slot.
    #[inline(always)]
    fn shape_points(&mut self) -> [Option<crate::VertexScatter>; 8] {
        let mut done = [None; 8];
        let mut ats = [None; 8];
        let mut first = None;
        let (mut on_mask, mut mask, mut covered) = (
            [(drawloom_weave::Side::Front, 0.0f32, 0.0f32); 8],
            None,
            0u32,
        );
        for (k, q) in self.points.iter().enumerate() {
            let Some((shape, here)) = q.as_ref().and_then(|q| q.c.yarn_at()) else {
                continue;
            };
            if std::ptr::eq(shape, *first.get_or_insert(shape)) {
                ats[k] = Some(here);
            }
            let fibres = q.as_ref().and_then(|q| q.c.fibres_at());
            if let Some((m, side, x, y)) = fibres
                && std::ptr::eq(m, *mask.get_or_insert(m))
            {
                on_mask[k] = (side, x, y);
                covered |= 1 << k;
            }
        }
        let Some(shape) = first else {
            return done;
        };
        // SAFETY: `finish`, the caller's caller, runs only with AVX2 and FMA.
        let shaped = unsafe { points8(shape, &ats) };
        let covers = match mask {
            // SAFETY: as above.
            Some(m) => unsafe { covers8(m, &on_mask, covered) },
            None => [0.0; 8],
        };
        for k in 0..8 {
            let Some(q) = &mut self.points[k] else {
                continue;
            };
            let Some((own, at)) = q.c.yarn_at() else {
                continue;
            };
            let pt = if ats[k].is_some() {
                shaped[k]
            } else {
                own.point_at(&at)
            };
            let fibre = if covered >> k & 1 != 0 {
                covers[k]
            } else {
                q.c.fibre_cover()
            };
            q.c.shape_with(&pt, fibre);
            if matches!(q.c.surface, crate::closeup::Surface::Fibre { .. }) {
                done[k] = Some(q.c.vertex(q.wo, q.light, q.u_lobe, q.u));
                self.points[k] = None;
                continue;
            }
            self.t.set_static(k, &q.c, q.wo);
        }
        done
    }

    /// The answers to the `n` vertices `parts` pushed.
    ///
    /// # Safety
    /// The processor must have AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn finish(&mut self, parts: &mut [Part]) -> [crate::VertexScatter; 8] {
        use crate::{BsdfSample, Rgb, VertexScatter};
        let mut result = [VertexScatter {
            light: None,
            sample: None,
        }; 8];
        // Points a stray fibre turned out to cover whole are answered already. (In place:
        // a copy of the parts was 480 bytes a bundle.)
        let shaped = self.shape_points();
        for (part, done) in parts.iter_mut().zip(shaped) {
            if let Some(v) = done {
                *part = Part::Done(v);
            }
        }
        let parts = &*parts;
        // A slot holding a point, to fill the others from.
        let Some(filled) = self.points.iter().position(Option::is_some) else {
            for (k, p) in parts.iter().enumerate() {
                if let Part::Done(v) = p {
                    result[k] = *v;
                }
            }
            return result;
        };
        // Slots no point filled take one that did (their answers are not read).
        for (k, p) in parts.iter().enumerate() {
            if matches!(p, Part::Done(_)) {
                copy_slot(&mut self.t, filled, k);
            }
        }
        for k in parts.len()..8 {
            copy_slot(&mut self.t, filled, k);
        }
        let w2 = unsafe { outgoing8(&mut self.t, self.weft) };
        // The draws: the lobe picked one by one (and `β`, and light through the thread),
        // the lobe's and the body's directions in the lanes.
        let mut beta = [0.0f32; 8];
        let mut us = [[0.5f32; 8]; 2];
        let mut picks = [None; 8];
        for (k, p) in parts.iter().enumerate() {
            let (Part::Pending, Some(q)) = (p, &self.points[k]) else {
                continue;
            };
            let t = &self.t;
            let w = [t.w0[k], t.w1[k], w2[k]];
            let Some((lobe, u_within)) = crate::pick(&w, q.u_lobe) else {
                continue;
            };
            (us[0][k], us[1][k]) = (q.u[0], q.u[1]);
            picks[k] = Some((lobe, u_within));
            if lobe == 0 {
                beta[k] = q.c.fibre_pop.sample_beta(q.u[0]);
            }
        }
        let (spec, spec_ok, body) = draw8(&self.t, &beta, &us);
        let (spec, spec_ok, body) = (spec.map(F8::store), spec_ok.store(), body.map(F8::store));
        let at3 = |v: &[[f32; 8]; 3], k: usize| glam::Vec3::new(v[0][k], v[1][k], v[2][k]);
        let mut answered = [Part::Pending; 8];
        for (k, p) in parts.iter().enumerate() {
            answered[k] = match p {
                Part::Pending => {
                    let drawn = picks[k].and_then(|(lobe, u_within)| match lobe {
                        0 => (spec_ok[k].to_bits() != 0)
                            .then(|| (at3(&spec, k), crate::Lobe::GlossyReflection)),
                        1 => Some((at3(&body, k), crate::Lobe::DiffuseReflection)),
                        _ => {
                            let q = self.points[k].as_ref().expect("a point pushed");
                            q.c.hg
                                .sample_transmission(q.wo, u_within, q.u)
                                .map(|wi| (wi, crate::Lobe::DiffuseTransmission))
                        }
                    });
                    self.answer(k, w2[k], drawn)
                }
                other => *other,
            };
        }
        let parts = &answered[..parts.len()];
        let wants = |light: bool| {
            parts.iter().any(|p| match p {
                Part::Lanes {
                    light: Some((_, None)),
                    ..
                } if light => true,
                Part::Lanes {
                    sample: Some((_, _, None)),
                    ..
                } if !light => true,
                _ => false,
            })
        };
        let none = ([[0.0; 8]; 3], [0.0; 8]);
        self.t.wi = self.wi_light;
        let (fl, _) = if wants(true) {
            unsafe { reflect8::<false>(self.weft, &self.t) }
        } else {
            none
        };
        self.t.wi = self.wi_drawn;
        let (fd, pd) = if wants(false) {
            unsafe { reflect8::<true>(self.weft, &self.t) }
        } else {
            none
        };
        let at = |v: &[[f32; 8]; 3], k: usize| Rgb::new(v[0][k], v[1][k], v[2][k]);
        for (k, p) in parts.iter().enumerate() {
            result[k] = match *p {
                Part::Done(v) => v,
                Part::Pending => unreachable!("answered above"),
                Part::Lanes { light, sample } => VertexScatter {
                    light: light.map(|(pdf, f)| (f.unwrap_or_else(|| at(&fl, k)), pdf)),
                    sample: sample.and_then(|(wi, lobe, scalar)| {
                        let (f, pdf) = scalar.unwrap_or_else(|| (at(&fd, k), pd[k]));
                        (pdf > 0.0).then_some(BsdfSample { wi, f, pdf, lobe })
                    }),
                },
            };
        }
        result
    }
}

/// `a × b`, lane by lane, as `glam::Vec3::cross` forms it.
#[inline(always)]
fn cross8(a: [F8; 3], b: [F8; 3]) -> [F8; 3] {
    [
        a[1] * b[2] - b[1] * a[2],
        a[2] * b[0] - b[2] * a[0],
        a[0] * b[1] - b[0] * a[1],
    ]
}

/// `cos 2πt`, within 3·10⁻⁷ for `|t| < 2²²` (beyond, a float has no fraction left to turn
/// by): the whole turns taken away first, exactly (`t − round t`, rounding by adding and
/// taking away `1.5 · 2²³`), then `cos 2πr = sin 2π(¼ − |r|)`, an angle within `±π/2` for
/// [`sin_cos8`]. (`cos(2π · t)` loses the digits `2πt` rounds away: 3·10⁻⁵ at the 64 turns a
/// helix may take.)
#[inline(always)]
fn cos_turns8(t: F8) -> F8 {
    const ROUND: f32 = 12_582_912.0;
    let whole = (t + F8::splat(ROUND)) - F8::splat(ROUND);
    let small = F8::splat(4_194_304.0).gt(t.abs());
    let r = F8::select(small, t - whole, F8::splat(0.0));
    sin_cos8(F8::splat(std::f32::consts::TAU) * (F8::splat(0.25) - r.abs())).0
}

/// `(sum of [a, b][pop])`: each lane's yarn's own value of a `[warp, weft]` pair.
#[inline(always)]
fn of_pop(weft: F8, pair: [f32; 2]) -> F8 {
    F8::select(weft, F8::splat(pair[1]), F8::splat(pair[0]))
}

/// `FibreMask::cover` at each slot of `active`'s point `(side, x, y)` (mm) on `mask`,
/// eight at a time, the same bits: the cells and their fractions, and each axis's wrapping
/// round the period, in lanes (the wrap as `FibreMask::wrap` takes it below 2²³, a slot
/// beyond taken one by one); the cells' bits read lane by lane (`FibreMask::corners`); the
/// bilinear blend in lanes. Other slots give 0.
///
/// # Safety
/// The processor must have AVX2 and FMA.
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn covers8(
    mask: &crate::material::FibreMask,
    points: &[(drawloom_weave::Side, f32, f32); 8],
    active: u32,
) -> [f32; 8] {
    let (xs, ys): ([f32; 8], [f32; 8]) = (
        std::array::from_fn(|k| points[k].1),
        std::array::from_fn(|k| points[k].2),
    );
    let one = F8::splat(1.0);
    let scale = F8::splat(mask.cells_per_mm);
    let fx = F8::load(&xs) * scale - F8::splat(0.5);
    let fy = F8::load(&ys) * scale - F8::splat(0.5);
    let floor = |v: F8| F8(unsafe { _mm256_floor_ps(v.0) });
    let (x0, y0) = (floor(fx), floor(fy));
    let (tx, ty) = (fx - x0, fy - y0);
    let n = F8::splat(mask.res_f32);
    let wrap = |c: F8| {
        let r = c - floor(c * F8::splat(mask.inv_res)) * n;
        let r = F8::select(F8::splat(0.0).gt(r), r + n, F8::select(n.gt(r), r, r - n));
        let mut out = [0i32; 8];
        unsafe { _mm256_storeu_si256(out.as_mut_ptr().cast(), _mm256_cvttps_epi32(r.0)) };
        out
    };
    let (cx, cy) = (wrap(x0), wrap(y0));
    // Where the wrap in floats is not exact (a coordinate of 2²³ cells or more, or NaN),
    // the slot is taken one point at a time.
    let big = F8::splat(8_388_608.0);
    let exact = big.gt(x0.abs()).and(big.gt(y0.abs())).store();
    let small_mask = mask.res_f32 < 8_388_608.0;
    let mut bits = [[0.0f32; 8]; 4];
    let mut alone = [None; 8];
    for k in 0..8 {
        if active >> k & 1 == 0 {
            continue;
        }
        let (side, x, y) = points[k];
        if !small_mask || exact[k].to_bits() == 0 {
            alone[k] = Some(mask.cover(side, x, y));
            continue;
        }
        let corners = mask.corners(side, cx[k] as usize, cy[k] as usize);
        for (b, c) in bits.iter_mut().zip(corners) {
            b[k] = c;
        }
    }
    let b = |i: usize| F8::load(&bits[i]);
    let lo = b(0) * (one - tx) + b(1) * tx;
    let hi = b(2) * (one - tx) + b(3) * tx;
    let mut out = (lo * (one - ty) + hi * ty).store();
    for k in 0..8 {
        if let Some(c) = alone[k] {
            out[k] = c;
        }
        if active >> k & 1 == 0 {
            out[k] = 0.0;
        }
    }
    out
}

/// [`crate::yarn::YarnShape::point`] at each slot's `at`, eight at a time: the same
/// operations in the same order, but for the sines and cosines ([`sin_cos8`], within 2·10⁻⁷
/// of the library's) and the exponential ([`exp8`], within 2 ulp). An empty slot's point is
/// the flat yarn's middle, not to be read.
///
/// # Safety
/// The processor must have AVX2 and FMA.
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn points8(
    shape: &crate::yarn::YarnShape,
    at: &[Option<crate::yarn::YarnAt>; 8],
) -> [crate::yarn::YarnPoint; 8] {
    use drawloom_weave::Segment;
    let flag = |b: bool| if b { 1.0f32 } else { 0.0 };
    let (mut u, mut c) = ([0.0f32; 8], [0.0f32; 8]);
    let (mut weft, mut slope, mut dip, mut single) = ([0.0f32; 8], [0.0; 8], [0.0; 8], [0.0; 8]);
    let (mut axis, mut across) = (
        [[0.0f32; 8], [0.0; 8], [0.0; 8]],
        [[0.0f32; 8], [1.0; 8], [0.0; 8]],
    );
    axis[0] = [1.0; 8];
    for (k, a) in at.iter().enumerate() {
        let Some(a) = a else { continue };
        (u[k], c[k]) = (a.u, a.c);
        weft[k] = flag(a.pop == 1);
        slope[k] = flag(matches!(a.segment, Segment::Rise | Segment::Dive));
        dip[k] = flag(a.segment == Segment::Dip);
        single[k] = flag(a.single);
        for r in 0..3 {
            axis[r][k] = a.axes[0][r];
            across[r][k] = a.axes[1][r];
        }
    }
    let half = F8::splat(0.5);
    let (zero, one) = (F8::splat(0.0), F8::splat(1.0));
    let is = |v: &[f32; 8]| F8::load(v).gt(half);
    let (weft, slope, dip, single) = (is(&weft), is(&slope), is(&dip), is(&single));
    let (axis, across) = (load3(&axis), load3(&across));
    let u = F8::load(&u).max(F8::splat(-1.0)).min(one);
    let c = F8::load(&c).max(F8::splat(-1.0)).min(one);
    let e = c.abs();
    let alpha = of_pop(weft, shape.flatness) * asin8(u);
    let (sa, ca) = sin_cos8(alpha);
    let crimp = F8::splat(shape.crimp);
    let tilt = F8::select(slope, crimp * c, F8::select(dip, crimp.neg() * c, zero));
    let (sb, cb) = sin_cos8(tilt);
    // As `YarnShape::point`: unit lengths by construction, so only `a_t` is normalised.
    let up = ca * cb;
    let lean = ca * sb;
    let n_t = [
        zero * up + across[0] * sa + axis[0] * lean,
        zero * up + across[1] * sa + axis[1] * lean,
        up + across[2] * sa + axis[2] * lean,
    ];
    let d = axis[0] * n_t[0] + axis[1] * n_t[1] + axis[2] * n_t[2];
    let v = [
        axis[0] - d * n_t[0],
        axis[1] - d * n_t[1],
        axis[2] - d * n_t[2],
    ];
    let inv = one.div((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt());
    let a_t = [v[0] * inv, v[1] * inv, v[2] * inv];
    let right = cross8(a_t, n_t);
    let (cos_psi, sin_psi) = (
        of_pop(weft, shape.cos_psi),
        of_pop(weft, shape.lean_sin_psi),
    );
    let fibre: [F8; 3] = std::array::from_fn(|r| a_t[r] * cos_psi + right[r] * sin_psi);
    let across_fibre = cross8(n_t, fibre);
    let shadow = F8::splat(shape.shadow);
    let rim = (one - e).max(zero).min(one);
    let smooth = rim * rim * (F8::splat(3.0) - F8::splat(2.0) * rim);
    let ends = F8::select(
        slope,
        one - shadow * (one - smooth),
        F8::select(dip, one - F8::splat(0.8) * shadow, one),
    );
    let beside_gap = F8::select(single, one - F8::splat(0.3) * shadow, one);
    let u2 = u * u;
    let edges = one - half * shadow * u2 * u2;
    let phase = of_pop(weft, shape.turns) * e + half * u;
    let mask = (ends * beside_gap * edges).max(zero).min(one);
    let path = (one - u * u).max(zero).sqrt();
    let density = of_pop(weft, shape.density)
        * (F8::splat(0.35) + F8::splat(0.65) * path)
        * (one + F8::splat(0.25) * cos_turns8(phase));
    let t = exp8(of_pop(weft, shape.tau).neg() * density);
    let (fibre, across_fibre, n_t) = (
        fibre.map(F8::store),
        across_fibre.map(F8::store),
        n_t.map(F8::store),
    );
    let (mask, t) = (mask.store(), t.store());
    let row = |v: &[[f32; 8]; 3], k: usize| glam::Vec3::new(v[0][k], v[1][k], v[2][k]);
    std::array::from_fn(|k| crate::yarn::YarnPoint {
        frame: [row(&fibre, k), row(&across_fibre, k), row(&n_t, k)],
        mask: mask[k],
        t: t[k],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closeup::Surface;
    use crate::testing::Pcg;
    use crate::{Bsdf, ClothMaterial, ClothParams, Footprint};
    use drawloom_weave::{Segment, Side, Weave};
    use drawloom_wif::Rgb8;
    use glam::Vec3;

    /// A point (side and place) with a `wo` and a `wi`.
    type Case = (Side, f32, f32, Vec3, Vec3);

    /// Thread points of the bench's twill, both sides, with a `wo` and a `wi` each.
    /// The tests' cloth: the twill, red warp and blue weft, with the default parameters.
    fn twill_material() -> ClothMaterial {
        let twill = crate::testing::drawdown(&crate::testing::TWILL);
        let weave =
            Weave::from_drawdown(&twill, Rgb8([200, 40, 50]), Rgb8([40, 60, 200]), 0.5, 0.85);
        ClothMaterial::new(&weave, ClothParams::default()).unwrap()
    }

    /// Either side, evenly.
    fn random_side(rng: &mut Pcg) -> Side {
        if rng.unit() < 0.5 {
            Side::Front
        } else {
            Side::Back
        }
    }

    /// A direction uniform over the sphere.
    fn sphere_dir(rng: &mut Pcg) -> Vec3 {
        let z = rng.unit() * 2.0 - 1.0;
        let phi = rng.unit() * std::f32::consts::TAU;
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }

    fn cases() -> (ClothMaterial, Vec<Case>) {
        let m = twill_material();
        let mut rng = Pcg::new(7);
        let mut out = Vec::new();
        while out.len() < 8 * 1024 {
            let side = random_side(&mut rng);
            let (x, y) = (rng.unit() * 4.0, rng.unit() * 4.0);
            let Bsdf::CloseUp(c) = m.bsdf(side, x, y, Footprint::round(0.001)) else {
                continue;
            };
            let Surface::Thread { .. } = c.surface else {
                continue;
            };
            let dir = |rng: &mut Pcg| {
                let z = rng.unit() * 0.97 + 0.03;
                let phi = rng.unit() * std::f32::consts::TAU;
                let r = (1.0 - z * z).sqrt();
                Vec3::new(r * phi.cos(), r * phi.sin(), z)
            };
            out.push((side, x, y, dir(&mut rng), dir(&mut rng)));
        }
        (m, out)
    }

    fn lanes_of(m: &ClothMaterial, group: &[Case]) -> EvalLanes {
        let mut t = EvalLanes::default();
        for (k, &(side, x, y, wo, wi)) in group.iter().enumerate() {
            let Bsdf::CloseUp(c) = m.bsdf(side, x, y, Footprint::round(0.001)) else {
                unreachable!()
            };
            t.set(k, &c, &c.outgoing(wo), wo, wi);
        }
        t
    }

    fn weft(m: &ClothMaterial) -> Option<&crate::yarn::ClassTable> {
        Some(&m.tables.classes[1][Segment::Flat as usize])
    }

    /// The lanes' exponential is the library's to within 2 ulp over what a slant takes
    /// (`ln t · (1/cos − 1)`, from 0 down to −87, near where `e^x` turns subnormal), and
    /// below that `e^−87` (1.6e−38), where the library's falls to 0.
    #[test]
    fn the_lanes_exponential_is_within_two_ulp() {
        if !crate::simd::avx2() {
            return;
        }
        #[target_feature(enable = "avx2,fma")]
        unsafe fn exps(x: &[f32; 8]) -> [f32; 8] {
            exp8(F8::load(x)).store()
        }
        let mut worst = 0u32;
        let mut x = 0.0f32;
        while x > -87.0 {
            let xs: [f32; 8] = std::array::from_fn(|k| (x - k as f32 * 1.37e-4).max(-87.0));
            let got = unsafe { exps(&xs) };
            for (g, &x) in got.iter().zip(&xs) {
                let want = x.exp();
                worst = worst.max(g.to_bits().abs_diff(want.to_bits()));
            }
            x -= 8.0 * 1.37e-4;
        }
        assert!(worst <= 2, "{worst} ulp");
        let below = unsafe {
            exps(&[
                -88.0,
                -100.0,
                -1e4,
                -1e30,
                f32::NEG_INFINITY,
                -87.0,
                -90.0,
                -200.0,
            ])
        };
        assert!(below.iter().all(|&e| e > 0.0 && e <= 1.7e-38), "{below:?}");
    }

    /// The lanes' sine and cosine are the library's to within 2e-7 over `|x| ≤ π/2`.
    #[test]
    fn the_lanes_sine_and_cosine_are_within_2e_7() {
        if !crate::simd::avx2() {
            return;
        }
        #[target_feature(enable = "avx2,fma")]
        unsafe fn both(x: &[f32; 8]) -> ([f32; 8], [f32; 8]) {
            let (s, c) = sin_cos8(F8::load(x));
            (s.store(), c.store())
        }
        let mut worst = 0.0f32;
        let n = 200_000;
        for i in 0..n / 8 {
            let xs: [f32; 8] = std::array::from_fn(|k| {
                (((8 * i + k) as f32 / n as f32) * 2.0 - 1.0) * std::f32::consts::FRAC_PI_2
            });
            let (s, c) = unsafe { both(&xs) };
            for k in 0..8 {
                let (ws, wc) = xs[k].sin_cos();
                worst = worst.max((s[k] - ws).abs()).max((c[k] - wc).abs());
            }
        }
        assert!(worst <= 2e-7, "{worst}");
    }

    /// The eight lanes give what the scalar model gives, point by point: both populations,
    /// warp points the picks hide and weft points, front and back.
    #[test]
    fn eight_lanes_reflect_as_one_point_does() {
        if !crate::simd::avx2() {
            return;
        }
        let (m, cases) = cases();
        let weft = weft(&m);
        let (mut worst, mut hidden) = (0.0f32, 0);
        for group in cases.chunks(8) {
            let t = lanes_of(&m, group);
            let (got, pdf) = unsafe { reflect8::<true>(weft, &t) };
            for (l, &(side, x, y, wo, wi)) in group.iter().enumerate() {
                let Bsdf::CloseUp(c) = m.bsdf(side, x, y, Footprint::round(0.001)) else {
                    unreachable!()
                };
                let out = c.outgoing(wo);
                hidden += usize::from(out.hidden.is_some());
                let want = c.eval_from(&out, wo, wi);
                let want_pdf = c.pdf_from(&out, wo, wi);
                assert!(
                    (pdf[l] - want_pdf).abs() <= 1e-5 * want_pdf.abs().max(1e-3),
                    "slot {l} density {} against {want_pdf}",
                    pdf[l]
                );
                for k in 0..3 {
                    let err = (got[k][l] - want[k]).abs() / want[k].abs().max(1e-3);
                    worst = worst.max(err);
                    assert!(
                        err < 1e-4,
                        "slot {l} channel {k}: {} against {}",
                        got[k][l],
                        want[k]
                    );
                }
            }
        }
        assert!(hidden > 500, "{hidden} hidden");
        eprintln!(
            "worst relative error {worst:e}, {hidden} hidden of {}",
            cases.len()
        );
    }

    /// A batch answers every vertex as `Bsdf::vertex` does: the same draws, densities and
    /// lobes, bit for bit, and the same values to within rounding; over the distant model,
    /// blends, gaps, stray fibres and thread points (hidden or not, both sides), lights
    /// above, below and absent, with and without their density, and batches of one to eight.
    #[test]
    fn a_batch_answers_as_one_vertex_at_a_time_does() {
        let m = twill_material();
        let mut rng = Pcg::new(11);
        let close = |a: crate::Rgb, b: crate::Rgb| {
            (a - b).abs().max_element() <= 1e-4 * b.abs().max_element().max(1e-3)
        };
        let (mut lanes, mut total, mut edge) = (0, 0, 0);
        for round in 0..600 {
            let n = 1 + round % 8;
            let bsdfs: Vec<Bsdf<'_>> = (0..n)
                .map(|_| {
                    let side = random_side(&mut rng);
                    let fp = [0.001, 0.001, 0.001, 0.05, 3.0][(rng.unit() * 5.0) as usize % 5];
                    m.bsdf(
                        side,
                        rng.unit() * 4.0,
                        rng.unit() * 4.0,
                        Footprint::round(fp),
                    )
                })
                .collect();
            let asks: Vec<_> = (0..n)
                .map(|_| {
                    let mut wo = sphere_dir(&mut rng);
                    if rng.unit() < 0.9 {
                        wo.z = wo.z.abs();
                    }
                    let light = (rng.unit() < 0.9).then(|| {
                        let mut wl = sphere_dir(&mut rng);
                        if rng.unit() < 0.8 {
                            wl.z = wl.z.abs();
                        }
                        (wl, rng.unit() < 0.5)
                    });
                    (wo, light, rng.unit(), [rng.unit(), rng.unit()])
                })
                .collect();
            let mut batch = crate::VertexBatch::new();
            for (b, &(wo, light, ul, u)) in bsdfs.iter().zip(&asks) {
                batch.push(b, wo, light, ul, u);
            }
            let got = batch.finish();
            for (k, (b, &(wo, light, ul, u))) in bsdfs.iter().zip(&asks).enumerate() {
                let want = b.vertex(wo, light, ul, u);
                total += 1;
                lanes += usize::from(
                    matches!(b, Bsdf::CloseUp(c) if matches!(c.surface, Surface::Thread { .. }) && wo.z > 0.0),
                );
                match (got[k].light, want.light) {
                    (None, None) => {}
                    (Some((f, p)), Some((g, q))) => {
                        assert_eq!(p.to_bits(), q.to_bits(), "light density, vertex {k}");
                        assert!(close(f, g), "light value {f} against {g}, vertex {k}");
                    }
                    other => panic!("light {other:?}, vertex {k}"),
                }
                match (got[k].sample, want.sample) {
                    (None, None) => {}
                    (Some(a), Some(b)) => {
                        let off = (a.wi - b.wi).abs().max_element();
                        assert!(off <= 2e-6, "drawn {} against {}", a.wi, b.wi);
                        assert_eq!(a.lobe, b.lobe);
                        // A direction a few ulp off moves a density or a value as much as
                        // its slope there: near the lobe's peak, by up to 1e-4 of it.
                        let near = |x: f32, y: f32| (x - y).abs() <= 2e-4 * y.abs().max(1e-3);
                        assert!(
                            near(a.pdf, b.pdf),
                            "sample density {} against {}",
                            a.pdf,
                            b.pdf
                        );
                        assert!(
                            (a.f - b.f).abs().max_element()
                                <= 2e-4 * b.f.abs().max_element().max(1e-3),
                            "sample value {} against {}",
                            a.f,
                            b.f
                        );
                    }
                    // A draw on the edge of what the lobe gives (its half vector at the
                    // horizon of `wo`, or its direction at the cloth's) may fall either side.
                    _ => edge += 1,
                }
            }
        }
        assert!(
            edge * 500 <= total,
            "{edge} draws of {total} fell the other side"
        );
        assert!(
            lanes > total / 3 && lanes < total,
            "{lanes} of {total} in lanes"
        );
    }

    /// A batch cleared and used again answers bit for bit as a new one does: what lanes a
    /// bundle leaves behind (hidden warp points' weft, directions below the cloth, fibres)
    /// reach nothing the next one reads.
    #[test]
    fn a_cleared_batch_answers_as_a_new_one_does() {
        let m = twill_material();
        let mut rng = Pcg::new(23);
        let mut kept = crate::VertexBatch::new();
        let bits = |v: &crate::VertexScatter| {
            let f = |c: crate::Rgb| c.to_array().map(f32::to_bits);
            (
                v.light.map(|(c, p)| (f(c), p.to_bits())),
                v.sample.map(|s| {
                    (
                        s.wi.to_array().map(f32::to_bits),
                        f(s.f),
                        s.pdf.to_bits(),
                        s.lobe,
                    )
                }),
            )
        };
        let (mut unshaped, mut hidden) = (0, 0);
        for round in 0..400 {
            let n = 1 + (round * 5) % 8;
            let points: Vec<_> = (0..n)
                .map(|_| {
                    let side = random_side(&mut rng);
                    let fp = Footprint::round(
                        [0.001, 0.001, 0.05, 3.0][(rng.unit() * 4.0) as usize % 4],
                    );
                    let (x, y) = (rng.unit() * 4.0, rng.unit() * 4.0);
                    let bsdf = if rng.unit() < 0.7 {
                        m.bsdf_for_batch(side, x, y, fp)
                    } else {
                        m.bsdf(side, x, y, fp)
                    };
                    let mut wo = sphere_dir(&mut rng);
                    if rng.unit() < 0.9 {
                        wo.z = wo.z.abs();
                    }
                    let light =
                        (rng.unit() < 0.9).then(|| (sphere_dir(&mut rng), rng.unit() < 0.5));
                    (bsdf, wo, light, rng.unit(), [rng.unit(), rng.unit()])
                })
                .collect();
            for (b, wo, ..) in &points {
                if let Bsdf::CloseUp(c) = b
                    && matches!(c.surface, Surface::Unshaped { .. })
                    && wo.z > 0.0
                {
                    unshaped += 1;
                    hidden += usize::from(c.hiding.is_some());
                }
            }
            let mut fresh = crate::VertexBatch::new();
            kept.clear();
            for (b, wo, light, ul, u) in &points {
                fresh.push(b, *wo, *light, *ul, *u);
                kept.push(b, *wo, *light, *ul, *u);
            }
            let (want, got) = (fresh.finish(), kept.finish());
            for k in 0..n {
                assert_eq!(bits(&got[k]), bits(&want[k]), "round {round}, vertex {k}");
            }
        }
        // Points in the lanes, hidden warp points among them.
        assert!(
            unshaped > 400 && hidden > 40,
            "{unshaped} unshaped, {hidden} hidden"
        );
    }

    /// The lanes' `cos 2πt` is within 3e-7 of the exact one over many turns of both signs
    /// (every 10⁻⁴ turn to ±70, and the quarters and halves and their neighbours).
    #[test]
    fn the_lanes_cosine_in_turns_is_within_3e_7() {
        if !crate::simd::avx2() {
            return;
        }
        #[target_feature(enable = "avx2,fma")]
        unsafe fn cos8(t: &[f32; 8]) -> [f32; 8] {
            cos_turns8(F8::load(t)).store()
        }
        let mut ts: Vec<f32> = (-700_000..=700_000).map(|k| k as f32 * 1e-4).collect();
        for k in -280..=280 {
            let t = k as f32 * 0.25;
            ts.extend([t, t.next_up(), t.next_down()]);
        }
        let mut worst = 0.0f64;
        for chunk in ts.chunks_exact(8) {
            let t: [f32; 8] = chunk.try_into().unwrap();
            for (got, &t) in unsafe { cos8(&t) }.iter().zip(&t) {
                let exact = (std::f64::consts::TAU * f64::from(t)).cos();
                worst = worst.max((f64::from(*got) - exact).abs());
            }
        }
        assert!(worst <= 3e-7, "{worst}");
    }

    /// The lanes' stray-fibre covers are the mask's, bit for bit: both sides, points over
    /// many periods of both signs, far past where the wrap in floats is exact, NaN, and
    /// slots left out.
    #[test]
    fn eight_lanes_cover_as_one_point_does() {
        if !crate::simd::avx2() {
            return;
        }
        let m = twill_material();
        let mask = (*m.fibres)
            .as_ref()
            .expect("the default cloth has stray fibres");
        let mut rng = Pcg::new(8);
        let (mut partial, mut whole) = (0, 0);
        for round in 0..20_000 {
            let reach = [4.0, 40.0, 4e3, 1e6, 3e9][round % 5];
            let points: [(Side, f32, f32); 8] = std::array::from_fn(|k| {
                let x = (rng.unit() * 2.0 - 1.0) * reach;
                let y = if round % 997 == 0 && k == 3 {
                    f32::NAN
                } else {
                    (rng.unit() * 2.0 - 1.0) * reach
                };
                let side = if rng.unit() < 0.5 {
                    Side::Back
                } else {
                    Side::Front
                };
                (side, x, y)
            });
            let active = if round % 3 == 0 { 0b1011_0111 } else { 0xff };
            let got = unsafe { covers8(mask, &points, active) };
            for (k, &(side, x, y)) in points.iter().enumerate() {
                let want = if active >> k & 1 != 0 {
                    mask.cover(side, x, y)
                } else {
                    0.0
                };
                assert_eq!(got[k].to_bits(), want.to_bits(), "({x}, {y}) on {side:?}");
                partial += usize::from(want > 0.0 && want < 1.0);
                whole += usize::from(want >= 1.0);
            }
        }
        assert!(
            partial > 100 && whole > 100,
            "{partial} partly covered, {whole} whole"
        );
    }

    /// The lanes' yarn points are the scalar ones to within rounding: both populations,
    /// every segment, beside a gap or over a crossing, both sides' axes, across and along
    /// the cell to past its edges, and slots left empty.
    #[test]
    fn eight_lanes_shape_as_one_point_does() {
        if !crate::simd::avx2() {
            return;
        }
        use crate::yarn::YarnAt;
        use drawloom_weave::Segment;
        let m = twill_material();
        let shape = &m.shape;
        let mut rng = Pcg::new(5);
        let segments = [Segment::Rise, Segment::Flat, Segment::Dive, Segment::Dip];
        let axes = [
            [Vec3::X, Vec3::Y],
            [Vec3::X, -Vec3::Y],
            [Vec3::Y, Vec3::X],
            [-Vec3::Y, Vec3::X],
        ];
        let (mut worst_frame, mut worst_t) = (0.0f32, 0.0f32);
        for round in 0..4000 {
            let ats: [Option<YarnAt>; 8] = std::array::from_fn(|k| {
                (round % 7 != k).then(|| YarnAt {
                    segment: segments[(rng.unit() * 4.0) as usize % 4],
                    pop: u8::from(rng.unit() < 0.5),
                    single: rng.unit() < 0.3,
                    u: rng.unit() * 2.4 - 1.2,
                    c: rng.unit() * 2.4 - 1.2,
                    axes: axes[(rng.unit() * 4.0) as usize % 4],
                })
            });
            let got = unsafe { points8(shape, &ats) };
            for (g, at) in got.iter().zip(&ats) {
                let Some(at) = at else { continue };
                let want = shape.point_at(at);
                for r in 0..3 {
                    worst_frame = worst_frame.max((g.frame[r] - want.frame[r]).abs().max_element());
                }
                assert!(
                    (g.mask - want.mask).abs() <= 1e-6,
                    "{at:?}: {} {}",
                    g.mask,
                    want.mask
                );
                worst_t = worst_t.max((g.t - want.t).abs() / want.t.max(1e-6));
            }
        }
        assert!(worst_frame <= 1e-6, "frame off by {worst_frame}");
        assert!(worst_t <= 1e-4, "transmittance off by {worst_t} of itself");
    }

    /// Close-up points left to take their yarn shape in the batch
    /// (`ClothMaterial::bsdf_for_batch`) are answered as the shaped ones are one at a time:
    /// the same lobes, and densities, values and directions within what the lanes' shape
    /// moves them; asked anything outside a batch, such a point is the shaped one, bit for
    /// bit.
    #[test]
    fn a_batch_shapes_its_points_as_close_up_does() {
        let m = twill_material();
        let mut rng = Pcg::new(21);
        let near = |x: f32, y: f32| (x - y).abs() <= 1e-3 * y.abs().max(1e-3);
        let close = |a: crate::Rgb, b: crate::Rgb| {
            (a - b).abs().max_element() <= 1e-3 * b.abs().max_element().max(1e-3)
        };
        let (mut unshaped, mut total, mut edge) = (0, 0, 0);
        for round in 0..600 {
            let n = 1 + round % 8;
            let points: Vec<_> = (0..n)
                .map(|_| {
                    let side = random_side(&mut rng);
                    (
                        side,
                        rng.unit() * 4.0,
                        rng.unit() * 4.0,
                        Footprint::round(0.001),
                    )
                })
                .collect();
            let asks: Vec<_> = (0..n)
                .map(|_| {
                    let mut wo = sphere_dir(&mut rng);
                    wo.z = wo.z.abs();
                    let light =
                        (rng.unit() < 0.9).then(|| (sphere_dir(&mut rng), rng.unit() < 0.5));
                    (wo, light, rng.unit(), [rng.unit(), rng.unit()])
                })
                .collect();
            let mut batch = crate::VertexBatch::new();
            for (&(side, x, y, fp), &(wo, light, ul, u)) in points.iter().zip(&asks) {
                let b = m.bsdf_for_batch(side, x, y, fp);
                let shaped = m.bsdf(side, x, y, fp);
                // Outside a batch: the shaped point's answers, bit for bit.
                let (alone, want) = (b.vertex(wo, light, ul, u), shaped.vertex(wo, light, ul, u));
                assert_eq!(format!("{alone:?}"), format!("{want:?}"));
                unshaped += usize::from(matches!(&b, Bsdf::CloseUp(c) if c.yarn_at().is_some()));
                batch.push(&b, wo, light, ul, u);
            }
            let got = batch.finish();
            for (k, (&(side, x, y, fp), &(wo, light, ul, u))) in
                points.iter().zip(&asks).enumerate()
            {
                let want = m.bsdf(side, x, y, fp).vertex(wo, light, ul, u);
                total += 1;
                match (got[k].light, want.light) {
                    (None, None) => {}
                    (Some((f, p)), Some((g, q))) => {
                        assert!(near(p, q), "light density {p} against {q}");
                        assert!(close(f, g), "light value {f} against {g}");
                    }
                    other => panic!("light {other:?}, vertex {k}"),
                }
                match (got[k].sample, want.sample) {
                    (None, None) => {}
                    (Some(a), Some(b)) if a.lobe == b.lobe => {
                        assert!(
                            (a.wi - b.wi).abs().max_element() <= 1e-4,
                            "{} {}",
                            a.wi,
                            b.wi
                        );
                        // Near the edge of what the lobe reaches, its density and value
                        // move steeply with the frame.
                        edge += usize::from(!near(a.pdf, b.pdf) || !close(a.f, b.f));
                    }
                    // The lobe weights move with the shape: a pick on the edge between two
                    // lobes may fall the other side.
                    _ => edge += 1,
                }
            }
        }
        assert!(edge * 100 <= total, "{edge} of {total} draws moved");
        assert!(
            unshaped > total / 3,
            "{unshaped} of {total} points unshaped"
        );
    }
}
