//! Running a hot kernel compiled for the processor it runs on.
//!
//! The crate is built for baseline x86-64 (SSE2), so that one binary runs everywhere. The
//! distant model's kernel works on eight classes at a time and on tables of 16 and 32 channels:
//! with AVX2 its 8-wide loops take one instruction where SSE2 takes two, and the three-operand
//! forms spill fewer registers. The close-up model gains the three-operand forms and the
//! inlined lobe bound and flat weft. Callgrind, per call, on the bench's twill, before and
//! after (with the lookup changes beside it): distant `eval` 1176 → 745, `sample` 2430 → 1835;
//! close-up `eval` 1012 → 708, `sample` 1152 → 932. The dispatching method is inlined into its
//! caller, so a call through [`crate::Bsdf`] makes one call, to the twin.
//!
//! [`twin!`] writes a method twice: once compiled with AVX2 and FMA, called when the processor
//! has them (checked by [`avx2`], a cached flag), and once as the baseline processor runs it.
//! Both call the same `#[inline(always)]` body, so everything it inlines is compiled in both.
//! The two do the same floating-point operations in the same order (no contraction into FMA is
//! made without asking for it), so they give the same bits; `tests` below checks that they
//! do. A closure handed to one generic dispatcher would do as well only where the compiler chose
//! to inline it, and for `sample` it did not.

/// Whether this processor has AVX2 and FMA (read from the standard library's cached flags).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn avx2() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

/// `pub fn name(&self, args) -> R = fast / portable;` writes `name`, which calls `fast` (the
/// body compiled with AVX2 and FMA) where the processor has them and `portable` (an
/// `#[inline(always)]` method the caller writes) elsewhere.
macro_rules! twin {
    ($(#[$meta:meta])* $vis:vis fn $name:ident(&self $(, $arg:ident: $ty:ty)*) -> $ret:ty
        = $fast:ident / $portable:ident;) => {
        $(#[$meta])*
        #[inline]
        $vis fn $name(&self $(, $arg: $ty)*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            if $crate::simd::avx2() {
                // SAFETY: the processor has AVX2 and FMA, checked just above.
                return unsafe { self.$fast($($arg),*) };
            }
            self.$portable($($arg),*)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        fn $fast(&self $(, $arg: $ty)*) -> $ret {
            self.$portable($($arg),*)
        }
    };
}
pub(crate) use twin;

/// `x` clamped to `[0, last]` and truncated: the cell of a table a coordinate falls in, the
/// same index as `(x as usize).min(last)` (a NaN gives 0), without the dozen instructions the
/// saturating conversion to `usize` takes on a processor without AVX-512.
#[inline(always)]
pub(crate) fn table_index(x: f32, last: usize) -> usize {
    debug_assert!(last < 1 << 24, "an index a float holds exactly");
    // `max` takes the number where one side is NaN.
    let x = x.max(0.0).min(last as f32);
    // SAFETY: `x` is finite and within [0, last], which a u32 holds.
    unsafe { x.to_int_unchecked::<u32>() as usize }
}

#[cfg(test)]
mod tests {
    use crate::testing::Pcg;
    use crate::{Bsdf, ClothMaterial, ClothParams, Footprint, Rgb};
    use drawloom_weave::{Side, Weave};
    use drawloom_wif::Rgb8;
    use glam::Vec3;

    /// Each twin compiled for AVX2 (where this processor has it) and as the baseline processor
    /// runs it give the same bits: `eval`, `eval_pdf` and `sample` of the distant and the
    /// close-up model, both sides, reflection and transmission, on a twill whose raised picks
    /// hide the warp.
    #[test]
    fn the_fast_kernels_give_the_portable_bits() {
        let twill = crate::testing::drawdown(&crate::testing::TWILL);
        let weave =
            Weave::from_drawdown(&twill, Rgb8([200, 40, 50]), Rgb8([40, 60, 200]), 0.5, 0.85);
        let m = ClothMaterial::new(&weave, ClothParams::default()).unwrap();
        let mut rng = Pcg::new(5);
        let dir = |rng: &mut Pcg| {
            let z = rng.unit() * 2.0 - 1.0;
            let phi = rng.unit() * std::f32::consts::TAU;
            let r = (1.0 - z * z).max(0.0).sqrt();
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        };
        let bits = |c: Rgb| c.to_array().map(f32::to_bits);
        let sample_bits = |s: Option<crate::BsdfSample>| {
            s.map(|s| {
                (
                    s.wi.to_array().map(f32::to_bits),
                    bits(s.f),
                    s.pdf.to_bits(),
                )
            })
        };
        let (mut distant, mut close) = (0, 0);
        for side in [Side::Front, Side::Back] {
            for footprint in [5.0, 0.01] {
                for k in 0..64 {
                    let (x, y) = (k as f32 * 0.37 % 2.0, k as f32 * 0.61 % 2.0);
                    let bsdf = m.bsdf(side, x, y, Footprint::round(footprint));
                    for _ in 0..64 {
                        let (mut wo, wi) = (dir(&mut rng), dir(&mut rng));
                        wo.z = wo.z.abs();
                        let u = [rng.unit(), rng.unit(), rng.unit()];
                        // The same checks on either model (their twins are methods of
                        // two types).
                        macro_rules! same_bits {
                            ($model:expr) => {{
                                let m = $model;
                                assert_eq!(bits(m.eval(wo, wi)), bits(m.eval_portable(wo, wi)));
                                let ((f, p), (g, q)) =
                                    (m.eval_pdf(wo, wi), m.eval_pdf_portable(wo, wi));
                                assert_eq!((bits(f), p.to_bits()), (bits(g), q.to_bits()));
                                assert_eq!(
                                    sample_bits(m.sample(wo, u[0], [u[1], u[2]])),
                                    sample_bits(m.sample_portable(wo, u[0], [u[1], u[2]]))
                                );
                                // One vertex's calls at once: the same bits as one by one,
                                // in either build.
                                for with_pdf in [false, true] {
                                    let light = Some((wi, with_pdf));
                                    let v = m.vertex(wo, light, u[0], [u[1], u[2]]);
                                    let w = m.vertex_portable(wo, light, u[0], [u[1], u[2]]);
                                    let (f, p) = v.light.unwrap();
                                    let want = if with_pdf { q } else { 0.0 };
                                    assert_eq!((bits(f), p.to_bits()), (bits(g), want.to_bits()));
                                    assert_eq!(sample_bits(v.sample), sample_bits(w.sample));
                                    assert_eq!(w.light, v.light);
                                    assert_eq!(
                                        sample_bits(v.sample),
                                        sample_bits(m.sample_portable(wo, u[0], [u[1], u[2]]))
                                    );
                                }
                                assert_eq!(m.vertex(wo, None, u[0], [u[1], u[2]]).light, None);
                                // A blend's questions to the model it did not draw from.
                                for answers in [
                                    m.answers(wo, Some((wi, true)), Some(wi)),
                                    m.answers_portable(wo, Some((wi, true)), Some(wi)),
                                ] {
                                    let both = |a: Option<(Rgb, f32)>| {
                                        a.map(|(f, p)| (bits(f), p.to_bits()))
                                    };
                                    let want = Some((bits(g), q.to_bits()));
                                    assert_eq!((both(answers.0), both(answers.1)), (want, want));
                                }
                            }};
                        }
                        match &bsdf {
                            Bsdf::Distant(d) => {
                                distant += 1;
                                same_bits!(d);
                            }
                            Bsdf::CloseUp(c) => {
                                close += 1;
                                same_bits!(c);
                            }
                            _ => {}
                        }
                    }
                }
            }
        }
        assert!(
            distant > 4000 && close > 4000,
            "{distant} distant, {close} close-up"
        );
    }
}
