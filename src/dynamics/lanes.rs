//! Four `f64` lanes, one per wheel (FL, FR, RL, RR), for the two-track
//! model's per-wheel arithmetic, written once over the [`Lanes`] trait and
//! compiled twice: [`Portable`] (four-element arrays, lane by lane, what
//! the compiler makes of them anywhere) and, on x86-64, [`Avx2`] (one
//! `__m256d` register per quantity, so that the model's two dozen
//! four-wheel quantities live in registers instead of being spilled to
//! the stack lane by lane).
//!
//! Both do the same IEEE operation per lane for every operator (`+ - * /`,
//! `sqrt`, negation and `abs` as sign-bit operations, [`Four::fmax`] and
//! [`Four::fmin`] as the comparisons they are named after, which are
//! exactly `MAXPD`/`MINPD`), and nothing is fused or reordered, so both
//! give the same bits (tested here, and by the time loop's own test, which
//! runs the two copies of the loop and compares every sample).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A backend: how four lanes are made. A value of the backend type is the
/// permission to use it (see [`Avx2::detect`]).
pub trait Lanes: Copy {
    type F: Four;
    /// All four lanes `x`.
    fn splat(self, x: f64) -> Self::F;
    /// The four lanes of `a`.
    fn load(self, a: [f64; 4]) -> Self::F;
    /// Lane `k` of output `j` is `rows[k][j]`: eight coefficients of each
    /// lane's own table row, transposed into eight vectors.
    fn rows(self, rows: [&[f64; 8]; 4]) -> [Self::F; 8];
    /// The 4 x 4 transpose: lane `k` of output `j` is lane `j` of `v[k]`.
    fn transpose(self, v: [Self::F; 4]) -> [Self::F; 4];
}

/// Four lanes of `f64` with lane-wise arithmetic.
pub trait Four:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    fn to_array(self) -> [f64; 4];
    /// `sqrt` per lane (correctly rounded, as [`f64::sqrt`]).
    fn sqrt(self) -> Self;
    /// `|x|` per lane (the sign bit cleared, as [`f64::abs`]).
    fn abs(self) -> Self;
    /// `if self > b { self } else { b }` per lane (not [`f64::max`]: a NaN
    /// in `self` gives `b`).
    fn fmax(self, b: Self) -> Self;
    /// `if self < b { self } else { b }` per lane.
    fn fmin(self, b: Self) -> Self;
    /// Whether `|x| > limit` in any lane.
    fn any_abs_gt(self, limit: f64) -> bool;
    /// Per lane `if self <= b { then } else { otherwise }` (false on NaN).
    fn select_le(self, b: Self, then: Self, otherwise: Self) -> Self;
    /// Per lane `if self < b { then } else { otherwise }` (false on NaN).
    fn select_lt(self, b: Self, then: Self, otherwise: Self) -> Self;
    /// For lanes holding whole numbers in `[0, 2^31)`: those numbers as
    /// indices, and the lanes truncated toward zero (for other values in
    /// `[0, 2^31)` the indices and lanes are their truncations; the caller
    /// keeps the lanes in range).
    fn trunc_index(self) -> ([usize; 4], Self);
}

/// The portable backend: arrays, lane by lane.
#[derive(Debug, Clone, Copy, Default)]
pub struct Portable;

/// [`Portable`]'s four lanes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct P4(pub [f64; 4]);

impl Lanes for Portable {
    type F = P4;
    #[inline(always)]
    fn splat(self, x: f64) -> P4 {
        P4([x; 4])
    }
    #[inline(always)]
    fn load(self, a: [f64; 4]) -> P4 {
        P4(a)
    }
    #[inline(always)]
    fn rows(self, rows: [&[f64; 8]; 4]) -> [P4; 8] {
        std::array::from_fn(|j| P4(rows.map(|r| r[j])))
    }
    #[inline(always)]
    fn transpose(self, v: [P4; 4]) -> [P4; 4] {
        std::array::from_fn(|j| P4(v.map(|r| r.0[j])))
    }
}

macro_rules! p4_binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for P4 {
            type Output = P4;
            #[inline(always)]
            fn $f(self, b: P4) -> P4 {
                let (a, b) = (self.0, b.0);
                P4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
    };
}
p4_binop!(Add, add, +);
p4_binop!(Sub, sub, -);
p4_binop!(Mul, mul, *);
p4_binop!(Div, div, /);

impl Neg for P4 {
    type Output = P4;
    #[inline(always)]
    fn neg(self) -> P4 {
        P4(self.0.map(|x| -x))
    }
}

impl Four for P4 {
    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
        self.0
    }
    #[inline(always)]
    fn sqrt(self) -> P4 {
        P4(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn abs(self) -> P4 {
        P4(self.0.map(f64::abs))
    }
    #[inline(always)]
    fn fmax(self, b: P4) -> P4 {
        let (a, b) = (self.0, b.0);
        P4(std::array::from_fn(
            |i| if a[i] > b[i] { a[i] } else { b[i] },
        ))
    }
    #[inline(always)]
    fn fmin(self, b: P4) -> P4 {
        let (a, b) = (self.0, b.0);
        P4(std::array::from_fn(
            |i| if a[i] < b[i] { a[i] } else { b[i] },
        ))
    }
    #[inline(always)]
    fn any_abs_gt(self, limit: f64) -> bool {
        self.0.iter().any(|x| x.abs() > limit)
    }
    #[inline(always)]
    fn select_le(self, b: P4, then: P4, otherwise: P4) -> P4 {
        P4(std::array::from_fn(|i| {
            if self.0[i] <= b.0[i] {
                then.0[i]
            } else {
                otherwise.0[i]
            }
        }))
    }
    #[inline(always)]
    fn select_lt(self, b: P4, then: P4, otherwise: P4) -> P4 {
        P4(std::array::from_fn(|i| {
            if self.0[i] < b.0[i] {
                then.0[i]
            } else {
                otherwise.0[i]
            }
        }))
    }
    #[inline(always)]
    fn trunc_index(self) -> ([usize; 4], P4) {
        let i = self.0.map(|x| x as u32);
        (i.map(|i| i as usize), P4(i.map(f64::from)))
    }
}

#[cfg(target_arch = "x86_64")]
pub use avx2::{A4, Avx2};

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{Four, Lanes};
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Neg, Sub};

    /// The AVX2 backend. Only [`Avx2::detect`] makes one, and only on a
    /// CPU with AVX2, so holding one (or an [`A4`], which only an `Avx2`
    /// makes) proves the instructions below may run: that is the safety
    /// argument of every `unsafe` block in this module.
    #[derive(Debug, Clone, Copy)]
    pub struct Avx2(());

    impl Avx2 {
        /// The backend, if this CPU has AVX2.
        #[inline]
        pub fn detect() -> Option<Avx2> {
            std::arch::is_x86_feature_detected!("avx2").then_some(Avx2(()))
        }
    }

    /// [`Avx2`]'s four lanes: one 256-bit register (no public constructor).
    #[derive(Debug, Clone, Copy)]
    pub struct A4(__m256d);

    impl Lanes for Avx2 {
        type F = A4;
        #[inline(always)]
        fn splat(self, x: f64) -> A4 {
            // SAFETY: `self` exists, so the CPU has AVX2 (see `Avx2`).
            A4(unsafe { _mm256_set1_pd(x) })
        }
        #[inline(always)]
        fn load(self, a: [f64; 4]) -> A4 {
            // SAFETY: AVX2 as above; the load reads the four elements of `a`.
            A4(unsafe { _mm256_loadu_pd(a.as_ptr()) })
        }
        #[inline(always)]
        fn rows(self, rows: [&[f64; 8]; 4]) -> [A4; 8] {
            // SAFETY: AVX2 as above; each load reads four elements of an
            // eight-element row (offsets 0 and 4).
            unsafe {
                let half = |k: usize, h: usize| _mm256_loadu_pd(rows[k].as_ptr().add(4 * h));
                let mut out = [A4(_mm256_setzero_pd()); 8];
                for h in 0..2 {
                    let (r0, r1, r2, r3) = (half(0, h), half(1, h), half(2, h), half(3, h));
                    // A 4 x 4 transpose: pairs within the 128-bit halves,
                    // then the halves across.
                    let t0 = _mm256_unpacklo_pd(r0, r1);
                    let t1 = _mm256_unpackhi_pd(r0, r1);
                    let t2 = _mm256_unpacklo_pd(r2, r3);
                    let t3 = _mm256_unpackhi_pd(r2, r3);
                    out[4 * h] = A4(_mm256_permute2f128_pd::<0x20>(t0, t2));
                    out[4 * h + 1] = A4(_mm256_permute2f128_pd::<0x20>(t1, t3));
                    out[4 * h + 2] = A4(_mm256_permute2f128_pd::<0x31>(t0, t2));
                    out[4 * h + 3] = A4(_mm256_permute2f128_pd::<0x31>(t1, t3));
                }
                out
            }
        }
        #[inline(always)]
        fn transpose(self, v: [A4; 4]) -> [A4; 4] {
            // SAFETY: AVX2 present (register shuffles only).
            unsafe {
                let t0 = _mm256_unpacklo_pd(v[0].0, v[1].0);
                let t1 = _mm256_unpackhi_pd(v[0].0, v[1].0);
                let t2 = _mm256_unpacklo_pd(v[2].0, v[3].0);
                let t3 = _mm256_unpackhi_pd(v[2].0, v[3].0);
                [
                    A4(_mm256_permute2f128_pd::<0x20>(t0, t2)),
                    A4(_mm256_permute2f128_pd::<0x20>(t1, t3)),
                    A4(_mm256_permute2f128_pd::<0x31>(t0, t2)),
                    A4(_mm256_permute2f128_pd::<0x31>(t1, t3)),
                ]
            }
        }
    }

    /// `then` in the lanes where `a CMP b` (an `_CMP_*` predicate), else
    /// `otherwise`.
    #[inline(always)]
    fn select_cmp<const CMP: i32>(a: A4, b: A4, then: A4, otherwise: A4) -> A4 {
        // SAFETY: an `A4` exists only where an `Avx2` did (AVX2 present).
        // The blend takes `then` where the mask is set.
        A4(unsafe { _mm256_blendv_pd(otherwise.0, then.0, _mm256_cmp_pd::<CMP>(a.0, b.0)) })
    }

    macro_rules! a4_binop {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl $tr for A4 {
                type Output = A4;
                #[inline(always)]
                fn $f(self, b: A4) -> A4 {
                    // SAFETY: an `A4` exists only where an `Avx2` did (AVX2 present).
                    A4(unsafe { $intr(self.0, b.0) })
                }
            }
        };
    }
    a4_binop!(Add, add, _mm256_add_pd);
    a4_binop!(Sub, sub, _mm256_sub_pd);
    a4_binop!(Mul, mul, _mm256_mul_pd);
    a4_binop!(Div, div, _mm256_div_pd);

    impl Neg for A4 {
        type Output = A4;
        #[inline(always)]
        fn neg(self) -> A4 {
            // SAFETY: AVX2 present (see `a4_binop`); flips the sign bits.
            A4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }

    impl Four for A4 {
        #[inline(always)]
        fn to_array(self) -> [f64; 4] {
            let mut out = [0.0; 4];
            // SAFETY: AVX2 present; the store writes the four elements of `out`.
            unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) };
            out
        }
        #[inline(always)]
        fn sqrt(self) -> A4 {
            // SAFETY: AVX2 present.
            A4(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn abs(self) -> A4 {
            // SAFETY: AVX2 present; clears the sign bits.
            A4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }
        #[inline(always)]
        fn fmax(self, b: A4) -> A4 {
            // SAFETY: AVX2 present. MAXPD gives its first operand where it
            // is greater, else the second: `if a > b { a } else { b }`.
            A4(unsafe { _mm256_max_pd(self.0, b.0) })
        }
        #[inline(always)]
        fn fmin(self, b: A4) -> A4 {
            // SAFETY: AVX2 present. MINPD: `if a < b { a } else { b }`.
            A4(unsafe { _mm256_min_pd(self.0, b.0) })
        }
        #[inline(always)]
        fn any_abs_gt(self, limit: f64) -> bool {
            // SAFETY: AVX2 present.
            unsafe {
                let gt = _mm256_cmp_pd::<_CMP_GT_OQ>(self.abs().0, _mm256_set1_pd(limit));
                _mm256_movemask_pd(gt) != 0
            }
        }
        #[inline(always)]
        fn select_le(self, b: A4, then: A4, otherwise: A4) -> A4 {
            select_cmp::<_CMP_LE_OQ>(self, b, then, otherwise)
        }
        #[inline(always)]
        fn select_lt(self, b: A4, then: A4, otherwise: A4) -> A4 {
            select_cmp::<_CMP_LT_OQ>(self, b, then, otherwise)
        }
        #[inline(always)]
        fn trunc_index(self) -> ([usize; 4], A4) {
            let mut i = [0i32; 4];
            // SAFETY: AVX2 present; the store writes the four elements of `i`.
            let whole = unsafe {
                let iv = _mm256_cvttpd_epi32(self.0);
                _mm_storeu_si128(i.as_mut_ptr().cast(), iv);
                _mm256_cvtepi32_pd(iv)
            };
            // In range the lanes are non-negative (see the trait).
            (i.map(|k| k as u32 as usize), A4(whole))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX2 lanes to compare with the portable ones, or `None` (and a
    /// line saying the test skipped) on a processor without AVX2.
    #[cfg(target_arch = "x86_64")]
    fn avx2_or_skip() -> Option<Avx2> {
        let v = Avx2::detect();
        if v.is_none() {
            eprintln!("no AVX2 here: nothing to compare");
        }
        v
    }

    /// The AVX2 row transpose and truncation are the portable ones.
    #[test]
    fn the_vector_rows_and_indices_are_the_portable_ones() {
        #[cfg(target_arch = "x86_64")]
        {
            let Some(v) = avx2_or_skip() else {
                return;
            };
            let table: Vec<[f64; 8]> = (0..16)
                .map(|r| std::array::from_fn(|j| (r * 8 + j) as f64 + 0.5))
                .collect();
            let rows = [&table[3], &table[0], &table[15], &table[3]];
            let four = rows.map(|r| [r[0], r[1], r[2], r[3]]);
            let (pt, vt) = (
                Portable.transpose(four.map(|r| Portable.load(r))),
                v.transpose(four.map(|r| v.load(r))),
            );
            for j in 0..4 {
                assert_eq!(pt[j].to_array(), vt[j].to_array(), "transposed {j}");
                assert_eq!(pt[j].to_array(), four.map(|r| r[j]));
            }
            let (pr, vr) = (Portable.rows(rows), v.rows(rows));
            for j in 0..8 {
                assert_eq!(pr[j].to_array(), vr[j].to_array(), "coefficient {j}");
                assert_eq!(pr[j].to_array(), rows.map(|r| r[j]));
            }
            for x in [[0.0, 1.0, 1023.0, 5.5], [0.999, 1022.9999, -0.0, 3.0]] {
                let (pi, pf) = Portable.load(x).trunc_index();
                let (vi, vf) = v.load(x).trunc_index();
                assert_eq!(pi, vi, "{x:?}");
                assert_eq!(
                    pf.to_array().map(f64::to_bits),
                    vf.to_array().map(f64::to_bits)
                );
            }
        }
    }

    /// Every operation of the AVX2 lanes gives the portable lanes' bits,
    /// over ordinary values, signed zeros, infinities and NaN (inputs
    /// through `black_box`, so that the portable side is not folded at
    /// compile time).
    #[test]
    fn the_vector_lanes_are_the_portable_lanes() {
        #[cfg(target_arch = "x86_64")]
        {
            let Some(v) = avx2_or_skip() else {
                return;
            };
            let specials = [
                0.0,
                -0.0,
                1.0,
                -1.5,
                1e-300,
                -3e300,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NAN,
                0.125,
                -0.125000001,
                7.25,
            ];
            let p = Portable;
            // Bit for bit, except that any NaN equals any NaN (its sign and
            // payload are not specified; the outputs print "NaN" alike).
            let bits = |a: [f64; 4]| a.map(|x| if x.is_nan() { 0 } else { x.to_bits() });
            for (k, &x0) in specials.iter().enumerate() {
                let a = [x0, specials[(k + 1) % 12], specials[(k + 5) % 12], -x0];
                for &y0 in &specials {
                    let b = [y0, x0, specials[(k + 3) % 12], 2.0 * y0];
                    let (a, b) = (std::hint::black_box(a), std::hint::black_box(b));
                    let (pa, pb, va, vb) = (p.load(a), p.load(b), v.load(a), v.load(b));
                    let cases: [(P4, A4); 10] = [
                        (pa + pb, va + vb),
                        (pa - pb, va - vb),
                        (pa * pb, va * vb),
                        (pa / pb, va / vb),
                        (-pa, -va),
                        (pa.sqrt(), va.sqrt()),
                        (pa.abs(), va.abs()),
                        (pa.fmax(pb), va.fmax(vb)),
                        (pa.fmin(pb), va.fmin(vb)),
                        (p.splat(y0), v.splat(y0)),
                    ];
                    for (i, (x, y)) in cases.iter().enumerate() {
                        assert_eq!(
                            bits(x.to_array()),
                            bits(y.to_array()),
                            "op {i}: {a:?} {b:?}"
                        );
                    }
                    assert_eq!(pa.any_abs_gt(y0), va.any_abs_gt(y0), "{a:?} {y0}");
                    let (pc, vc) = (p.splat(7.0), v.splat(7.0));
                    for (x, y) in [
                        (pa.select_le(pb, pc, -pb), va.select_le(vb, vc, -vb)),
                        (pa.select_lt(pb, pc, -pb), va.select_lt(vb, vc, -vb)),
                    ] {
                        assert_eq!(bits(x.to_array()), bits(y.to_array()), "select {a:?} {b:?}");
                    }
                }
            }
        }
    }
}
