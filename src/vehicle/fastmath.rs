//! `atan` and `sin_cos` for the Magic-Formula hot path.
//!
//! Why not `f64::atan` / `f64::sin_cos`: a lap evaluates the lateral curve
//! of four tyres tens of thousands of times, each with one arctangent and
//! one sine/cosine pair (two arctangents when `E != 0`); glibc's versions
//! cost about 17 and 20 ns here because they handle every input with
//! correct rounding. These are the Cephes double-precision minimax
//! approximations (S. L. Moshier, *Methods and Programs for Mathematical
//! Functions*, 1989; `atan.c`, `sin.c`): a rational approximation of `atan`
//! on `|x| <= 0.66` after the reductions `atan x = pi/2 - atan(1/x)` and
//! `atan x = pi/4 + atan((x-1)/(x+1))`, and degree-13 polynomials for sine
//! and cosine on `|z| <= pi/4` after reduction by multiples of `pi/4` with a
//! three-part `pi/4` (Cody-Waite). Both agree with the standard library to
//! a few units in the last place (tested below over the Magic Formula's
//! whole range); arguments beyond `1e6` go to the standard library.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

const T3P8: f64 = 2.414_213_562_373_095; // tan(3 pi / 8)
const MOREBITS: f64 = 6.123_233_995_736_766e-17; // pi/2 - fl(pi/2)

const ATAN_P: [f64; 5] = [
    -8.750_608_600_031_904e-1,
    -1.615_753_718_733_365e1,
    -7.500_855_792_314_705e1,
    -1.228_866_684_490_136e2,
    -6.485_021_904_942_025e1,
];
const ATAN_Q: [f64; 5] = [
    2.485_846_490_142_306e1,
    1.650_270_098_316_988_5e2,
    4.328_810_604_912_903e2,
    4.853_903_996_359_137e2,
    1.945_506_571_482_614e2,
];

/// Arctangent, accurate to about 2e-16 relative (Cephes `atan`).
#[inline]
pub fn atan(x: f64) -> f64 {
    let a = x.abs();
    if !a.is_finite() {
        return x.atan();
    }
    let (base, t, extra) = if a > T3P8 {
        (FRAC_PI_2, -1.0 / a, MOREBITS)
    } else if a <= 0.66 {
        (0.0, a, 0.0)
    } else {
        (FRAC_PI_4, (a - 1.0) / (a + 1.0), 0.5 * MOREBITS)
    };
    let z = t * t;
    let p = (((ATAN_P[0] * z + ATAN_P[1]) * z + ATAN_P[2]) * z + ATAN_P[3]) * z + ATAN_P[4];
    let q = ((((z + ATAN_Q[0]) * z + ATAN_Q[1]) * z + ATAN_Q[2]) * z + ATAN_Q[3]) * z + ATAN_Q[4];
    let r = base + (t * (z * p / q) + t + extra);
    if x < 0.0 { -r } else { r }
}

const SIN_C: [f64; 6] = [
    1.589_623_015_765_465_7e-10,
    -2.505_074_776_285_780_7e-8,
    2.755_731_362_138_572_5e-6,
    -1.984_126_982_958_954e-4,
    8.333_333_333_322_118e-3,
    -1.666_666_666_666_663e-1,
];
const COS_C: [f64; 6] = [
    -1.135_853_652_138_768_2e-11,
    2.087_570_084_197_473e-9,
    -2.755_731_417_929_674e-7,
    2.480_158_728_885_170_5e-5,
    -1.388_888_888_887_305_6e-3,
    4.166_666_666_666_659e-2,
];
const DP1: f64 = 7.853_981_256_484_985e-1;
const DP2: f64 = 3.774_894_707_930_798e-8;
const DP3: f64 = 2.695_151_429_079_059_5e-15;
const FOUR_OVER_PI: f64 = 1.273_239_544_735_162_7;

/// `(sin x, cos x)`, accurate to about 2e-16 (Cephes `sin`/`cos`).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let a = x.abs();
    // Written so that NaN also takes the library path.
    if a.is_nan() || a >= 1e6 {
        return x.sin_cos();
    }
    let mut j = (a * FOUR_OVER_PI) as u64;
    let mut y = j as f64;
    if j & 1 == 1 {
        j += 1;
        y += 1.0;
    }
    let z = ((a - y * DP1) - y * DP2) - y * DP3;
    let zz = z * z;
    let ps = ((((SIN_C[0] * zz + SIN_C[1]) * zz + SIN_C[2]) * zz + SIN_C[3]) * zz + SIN_C[4]) * zz
        + SIN_C[5];
    let pc = ((((COS_C[0] * zz + COS_C[1]) * zz + COS_C[2]) * zz + COS_C[3]) * zz + COS_C[4]) * zz
        + COS_C[5];
    let s = z + z * zz * ps;
    let c = 1.0 - 0.5 * zz + zz * zz * pc;
    let (sin_a, cos_a) = match j & 7 {
        0 => (s, c),
        2 => (c, -s),
        4 => (-s, -c),
        _ => (-c, s),
    };
    (if x < 0.0 { -sin_a } else { sin_a }, cos_a)
}

/// [`atan`] of two arguments at once, lane by lane the same operations
/// (so the same bits: see the tests): the Magic Formula's two tyres of an
/// axle at one slip angle. The three reductions are computed in both lanes
/// and selected, so the pair has no branch; a non-finite argument sends
/// both lanes to the scalar path.
#[inline(always)]
pub fn atan2x(x: [f64; 2]) -> [f64; 2] {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE2 is part of the x86-64 baseline: every processor this
    // build runs on has it.
    unsafe {
        sse2::atan(x)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        x.map(atan)
    }
}

/// [`sin_cos`] of two arguments at once, the same bits lane by lane;
/// `([sin], [cos])`. Arguments beyond `1e6` or NaN send both lanes to the
/// scalar path.
#[inline(always)]
pub fn sin_cos2x(x: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: as in `atan2x`.
    unsafe {
        sse2::sin_cos(x)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        sin_cos_each(x)
    }
}

/// [`sin_cos`] of each argument in turn, as `sin_cos2x` returns them:
/// the path without the vector unit, or for arguments it does not take.
#[inline]
fn sin_cos_each(x: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    let (a, b) = (sin_cos(x[0]), sin_cos(x[1]));
    ([a.0, b.0], [a.1, b.1])
}

/// The two-lane versions on SSE2, which every x86-64 processor has (part
/// of the target's baseline, so no runtime detection). Each step is the
/// scalar code's IEEE operation in both lanes, nothing fused or
/// reordered; branches become selects of values computed in both lanes.
#[cfg(target_arch = "x86_64")]
mod sse2 {
    use super::*;
    use std::arch::x86_64::*;

    #[inline]
    #[target_feature(enable = "sse2")]
    fn pd(x: [f64; 2]) -> __m128d {
        _mm_set_pd(x[1], x[0])
    }

    #[inline]
    #[target_feature(enable = "sse2")]
    fn arr(v: __m128d) -> [f64; 2] {
        [_mm_cvtsd_f64(v), _mm_cvtsd_f64(_mm_unpackhi_pd(v, v))]
    }

    #[inline]
    #[target_feature(enable = "sse2")]
    fn splat(x: f64) -> __m128d {
        _mm_set1_pd(x)
    }

    /// `mask ? a : b` lane by lane (`mask` all ones or all zeros).
    #[inline]
    #[target_feature(enable = "sse2")]
    fn select(mask: __m128d, a: __m128d, b: __m128d) -> __m128d {
        _mm_or_pd(_mm_and_pd(mask, a), _mm_andnot_pd(mask, b))
    }

    #[inline]
    #[target_feature(enable = "sse2")]
    fn neg_where(mask: __m128d, v: __m128d) -> __m128d {
        _mm_xor_pd(v, _mm_and_pd(mask, splat(-0.0)))
    }

    #[inline]
    #[target_feature(enable = "sse2")]
    pub fn atan(x: [f64; 2]) -> [f64; 2] {
        if !(x[0].is_finite() && x[1].is_finite()) {
            return x.map(super::atan);
        }
        let xv = pd(x);
        let a = _mm_andnot_pd(splat(-0.0), xv);
        let big = _mm_cmpgt_pd(a, splat(T3P8));
        let small = _mm_cmple_pd(a, splat(0.66));
        let one = splat(1.0);
        let t_big = _mm_div_pd(splat(-1.0), a);
        let t_mid = _mm_div_pd(_mm_sub_pd(a, one), _mm_add_pd(a, one));
        let t = select(big, t_big, select(small, a, t_mid));
        let base = select(
            big,
            splat(FRAC_PI_2),
            select(small, splat(0.0), splat(FRAC_PI_4)),
        );
        let extra = select(
            big,
            splat(MOREBITS),
            select(small, splat(0.0), splat(0.5 * MOREBITS)),
        );
        let z = _mm_mul_pd(t, t);
        let mut p = _mm_mul_pd(splat(ATAN_P[0]), z);
        for c in &ATAN_P[1..4] {
            p = _mm_mul_pd(_mm_add_pd(p, splat(*c)), z);
        }
        p = _mm_add_pd(p, splat(ATAN_P[4]));
        let mut q = _mm_add_pd(z, splat(ATAN_Q[0]));
        for c in &ATAN_Q[1..5] {
            q = _mm_add_pd(_mm_mul_pd(q, z), splat(*c));
        }
        let zpq = _mm_div_pd(_mm_mul_pd(z, p), q);
        let r = _mm_add_pd(base, _mm_add_pd(_mm_add_pd(_mm_mul_pd(t, zpq), t), extra));
        arr(neg_where(_mm_cmplt_pd(xv, splat(0.0)), r))
    }

    #[inline]
    #[target_feature(enable = "sse2")]
    pub fn sin_cos(x: [f64; 2]) -> ([f64; 2], [f64; 2]) {
        let ok = |v: f64| v.abs() < 1e6;
        if !(ok(x[0]) && ok(x[1])) {
            return sin_cos_each(x);
        }
        let xv = pd(x);
        let a = _mm_andnot_pd(splat(-0.0), xv);
        // The octant index, truncated as the scalar `as u64` (a < 1e6: it
        // fits an i32), made even.
        let scaled = arr(_mm_mul_pd(a, splat(FOUR_OVER_PI)));
        let j = scaled.map(|s| {
            let j = s as u64;
            j + (j & 1)
        });
        let y = pd(j.map(|j| j as f64));
        let z = _mm_sub_pd(
            _mm_sub_pd(
                _mm_sub_pd(a, _mm_mul_pd(y, splat(DP1))),
                _mm_mul_pd(y, splat(DP2)),
            ),
            _mm_mul_pd(y, splat(DP3)),
        );
        let zz = _mm_mul_pd(z, z);
        let horner = |c: &[f64; 6]| {
            let mut r = _mm_mul_pd(splat(c[0]), zz);
            for k in &c[1..5] {
                r = _mm_mul_pd(_mm_add_pd(r, splat(*k)), zz);
            }
            _mm_add_pd(r, splat(c[5]))
        };
        let (ps, pc) = (horner(&SIN_C), horner(&COS_C));
        let s = _mm_add_pd(z, _mm_mul_pd(_mm_mul_pd(z, zz), ps));
        let c = _mm_add_pd(
            _mm_sub_pd(splat(1.0), _mm_mul_pd(splat(0.5), zz)),
            _mm_mul_pd(_mm_mul_pd(zz, zz), pc),
        );
        // Octant 0: (s, c); 2: (c, -s); 4: (-s, -c); 6: (-c, s).
        let mask = |f: fn(u64) -> bool| {
            _mm_castsi128_pd(_mm_set_epi64x(-(f(j[1]) as i64), -(f(j[0]) as i64)))
        };
        let swap = mask(|j| j & 2 != 0);
        let neg_sin = mask(|j| j & 4 != 0);
        let neg_cos = mask(|j| ((j >> 1) ^ (j >> 2)) & 1 != 0);
        let sin_a = neg_where(neg_sin, select(swap, c, s));
        let cos_a = neg_where(neg_cos, select(swap, s, c));
        (
            arr(neg_where(_mm_cmplt_pd(xv, splat(0.0)), sin_a)),
            arr(cos_a),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atan_matches_the_standard_library() {
        let mut worst = 0.0f64;
        for i in 0..200_001 {
            // -100 .. 100, dense near 0 and at the reduction boundaries.
            let u = (i as f64 - 100_000.0) / 1000.0;
            for x in [u, u * 1e-3, 0.66 + u * 1e-6, T3P8 + u * 1e-6] {
                let e = (atan(x) - x.atan()).abs() / x.atan().abs().max(1e-300);
                worst = worst.max(e);
            }
        }
        assert!(worst < 5e-16, "worst relative error {worst:e}");
        assert_eq!(atan(0.0), 0.0);
        assert_eq!(atan(f64::INFINITY), FRAC_PI_2);
    }

    #[test]
    fn sin_cos_match_the_standard_library() {
        let mut worst = 0.0f64;
        for i in 0..400_001 {
            // The Magic Formula's phase C atan(.) stays in (-pi, pi); test to +-20.
            let x = (i as f64 - 200_000.0) / 10_000.0;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        }
        assert!(worst < 5e-16, "worst absolute error {worst:e}");
        assert_eq!(sin_cos(1e7), 1e7f64.sin_cos());
    }

    /// The pairs give the scalar functions' bits in each lane, over the
    /// Magic Formula's range, the reduction boundaries, signed zeros,
    /// infinities and NaN.
    #[test]
    fn the_pairs_are_the_scalar_functions_bit_for_bit() {
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        let mut xs = vec![
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1e6,
            -1e6,
            2e7,
        ];
        for i in 0..100_001 {
            let u = (i as f64 - 50_000.0) / 500.0;
            xs.extend([
                u,
                u * 1e-3,
                0.66 + u * 1e-7,
                T3P8 + u * 1e-7,
                FRAC_PI_4 * (u * 10.0).round() + u * 1e-9,
            ]);
        }
        for w in xs.windows(2) {
            let pair = [w[0], w[1]];
            let at = atan2x(pair);
            let (s, c) = sin_cos2x(pair);
            for k in 0..2 {
                let x = pair[k];
                assert!(
                    same(at[k], atan(x)),
                    "atan({x:e}): {:e} vs {:e}",
                    at[k],
                    atan(x)
                );
                let (s0, c0) = sin_cos(x);
                assert!(same(s[k], s0) && same(c[k], c0), "sin_cos({x:e})");
            }
        }
    }
}
