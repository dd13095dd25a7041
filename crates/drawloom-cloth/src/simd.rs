//! Running a hot kernel compiled for the processor it runs on.
//!
//! The crate is built for baseline x86-64 (SSE2), so that one binary runs everywhere. The
//! distant model's kernel works on eight classes at a time and on tables of 16 and 32 channels:
//! with AVX2 its 8-wide loops take one instruction where SSE2 takes two, and the three-operand
//! forms spill fewer registers.
//!
//! [`twin!`] writes a method twice: once compiled with AVX2 and FMA, called when the processor
//! has them (checked by [`avx2`], a cached flag), and once as the baseline processor runs it.
//! Both call the same `#[inline(always)]` body, so everything it inlines is compiled in both.
//! The two do the same floating-point operations in the same order (no contraction into FMA is
//! made without asking for it), so they give the same bits; `distant::tests` checks that they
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
