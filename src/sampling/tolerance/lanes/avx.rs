//! The walk's lanes in AVX registers (two of four f64 each), where the processor has
//! AVX2. `wide` chooses its instructions when the crate is compiled, so in a function
//! compiled for AVX2 only at run time it still takes SSE2's, two f64 at a time; here each
//! operation is one AVX instruction a register, rounding as the scalar operation does (no
//! fused multiply-add), so the walk places what the others place, bit for bit.

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

use super::super::{AIM_ROOT, GROWTH, Local, SHRINK};
use super::{Buffers, LANES, Vector, Walked, walk_lanes};

/// A walk of `lanes::walk`'s signature.
type Walk = fn(&[Local<2>], f64, &mut Buffers) -> Vec<Walked>;

/// The walk in AVX registers, where the processor has AVX2.
pub(super) fn walk() -> Option<Walk> {
    if !std::is_x86_feature_detected!("avx2") {
        return None;
    }
    Some(|segments, tolerance, buffers| {
        #[allow(unsafe_code)]
        // SAFETY: the processor has AVX2, the one feature `walk_avx2` is compiled for.
        unsafe {
            walk_avx2(segments, tolerance, buffers)
        }
    })
}

#[target_feature(enable = "avx2")]
fn walk_avx2(segments: &[Local<2>], tolerance: f64, buffers: &mut Buffers) -> Vec<Walked> {
    walk_lanes::<Avx>(segments, tolerance, buffers)
}

/// Eight f64 lanes in two AVX registers. Private to this file and used only by
/// `walk_avx2`'s walk, which runs only where AVX2 was detected: that is what makes each
/// operation's intrinsic sound to run.
#[derive(Clone, Copy)]
struct Avx([__m256d; 2]);

impl Default for Avx {
    fn default() -> Self {
        Avx(bytemuck::Zeroable::zeroed())
    }
}

/// Each intrinsic applied to both registers.
macro_rules! both {
    ($intrinsic:expr, $($v:expr),+) => {
        #[allow(unsafe_code)]
        // SAFETY: an `Avx` is operated on only inside `walk_avx2`, on a processor with AVX2.
        unsafe {
            Avx([$intrinsic($($v.0[0]),+), $intrinsic($($v.0[1]),+)])
        }
    };
}

macro_rules! binary {
    ($($trait:ident $method:ident $intrinsic:ident),*) => {$(
        impl $trait for Avx {
            type Output = Self;
            #[inline(always)]
            fn $method(self, o: Self) -> Self {
                both!($intrinsic, self, o)
            }
        }
    )*};
}
binary!(
    Add add _mm256_add_pd,
    Sub sub _mm256_sub_pd,
    Mul mul _mm256_mul_pd,
    Div div _mm256_div_pd,
    BitAnd bitand _mm256_and_pd,
    BitOr bitor _mm256_or_pd
);

impl Not for Avx {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        self ^ Avx::bits(-1)
    }
}

impl std::ops::BitXor for Avx {
    type Output = Self;
    #[inline(always)]
    fn bitxor(self, o: Self) -> Self {
        both!(_mm256_xor_pd, self, o)
    }
}

impl Avx {
    /// Every lane the bits of `bits`.
    #[inline(always)]
    fn bits(bits: i64) -> Self {
        Avx(bytemuck::cast([bits; LANES]))
    }
}

/// The comparison `$predicate` (ordered, quiet: false where either is NaN, as Rust's).
macro_rules! compare {
    ($self:expr, $o:expr, $predicate:ident) => {
        both!(_mm256_cmp_pd::<$predicate>, $self, $o)
    };
}

impl Vector for Avx {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Avx(bytemuck::cast([v; LANES]))
    }
    #[inline(always)]
    fn lanes_mut(&mut self) -> &mut [f64; LANES] {
        bytemuck::cast_mut(&mut self.0)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; LANES] {
        bytemuck::cast(self.0)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self & Avx::bits(i64::MAX)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        both!(_mm256_sqrt_pd, self)
    }
    #[inline(always)]
    fn is_nan(self) -> Self {
        compare!(self, self, _CMP_UNORD_Q)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> Self {
        compare!(self, o, _CMP_LT_OQ)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> Self {
        compare!(self, o, _CMP_GT_OQ)
    }
    #[inline(always)]
    fn le(self, o: Self) -> Self {
        compare!(self, o, _CMP_LE_OQ)
    }
    #[inline(always)]
    fn ge(self, o: Self) -> Self {
        compare!(self, o, _CMP_GE_OQ)
    }
    #[inline(always)]
    fn eq(self, o: Self) -> Self {
        compare!(self, o, _CMP_EQ_OQ)
    }
    #[inline(always)]
    fn select(self, a: Self, b: Self) -> Self {
        both!(_mm256_blendv_pd, b, a, self)
    }
    #[inline(always)]
    fn to_bitmask(self) -> u32 {
        #[allow(unsafe_code)]
        // SAFETY: as in `both!`.
        let [lo, hi] = unsafe { self.0.map(|v| _mm256_movemask_pd(v) as u32) };
        lo | hi << 4
    }
    #[inline(always)]
    fn next_step(self) -> Self {
        #[allow(unsafe_code)]
        // SAFETY: as in `both!`.
        unsafe {
            let [lo, hi] = self.0.map(|v| _mm256_cvtpd_ps(v));
            let r = _mm256_set_m128(hi, lo);
            let f = _mm256_div_ps(_mm256_set1_ps(AIM_ROOT), _mm256_sqrt_ps(_mm256_sqrt_ps(r)));
            let (shrink, growth) = (_mm256_set1_ps(SHRINK), _mm256_set1_ps(GROWTH));
            // f >= SHRINK ? f : SHRINK (SHRINK where f is NaN), then at most GROWTH.
            let f = _mm256_blendv_ps(shrink, f, _mm256_cmp_ps::<_CMP_GE_OQ>(f, shrink));
            let f = _mm256_blendv_ps(f, growth, _mm256_cmp_ps::<_CMP_GE_OQ>(f, growth));
            Avx([
                _mm256_cvtps_pd(_mm256_castps256_ps128(f)),
                _mm256_cvtps_pd(_mm256_extractf128_ps::<1>(f)),
            ])
        }
    }
}
