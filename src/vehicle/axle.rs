//! One axle's lateral force: the two tyres' Magic-Formula curves at their
//! own loads, cambers and friction-ellipse derates, the peak of their sum
//! (the axle's capacity) and the slip angle that gives a required force.

use super::fastmath;
use crate::car::Tyre;

/// Magic-Formula coefficients of one tyre at one load case, with the
/// friction-ellipse derate and the surface grip folded into the peak `d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LateralCurve {
    pub b: f64,
    pub c: f64,
    pub d: f64,
    pub e: f64,
    /// `B x` at the peak (depends on `C` and `E` only).
    pub peak_bx: f64,
}

impl LateralCurve {
    /// The curve of tyre `t` at load `fz` and camber, scaled by `scale`
    /// (derate times grip); `None` for an unloaded or fully derated tyre.
    #[inline]
    pub fn new(t: &Tyre, fz: f64, camber: f64, scale: f64) -> Option<LateralCurve> {
        Self::with_camber_factor(t, fz, t.camber_factor_y(camber), scale)
    }

    /// [`LateralCurve::new`] with the tyre's lateral camber factor evaluated.
    #[inline]
    pub fn with_camber_factor(t: &Tyre, fz: f64, cf_y: f64, scale: f64) -> Option<LateralCurve> {
        if fz <= 0.0 || scale <= 0.0 {
            return None;
        }
        let (b, c, d, e) = t.lateral_coefficients_with(fz, cf_y);
        Some(LateralCurve {
            b,
            c,
            d: d * scale,
            e,
            peak_bx: t.peak_bx,
        })
    }

    /// Slip angle of the peak [rad].
    #[inline]
    pub fn peak_rad(&self) -> f64 {
        self.peak_bx / self.b
    }

    /// The same curve scaled by `k` (a friction-ellipse derate).
    #[inline]
    pub fn scaled(&self, k: f64) -> Option<LateralCurve> {
        (k > 0.0).then_some(LateralCurve {
            d: self.d * k,
            ..*self
        })
    }

    /// Force `F = D sin(C atan(Bx - E(Bx - atan Bx)))` (Pacejka, *Tyre and
    /// Vehicle Dynamics*, eq. 4.49) at slip angle `alpha`.
    #[inline]
    pub fn force(&self, alpha: f64) -> f64 {
        self.phase(alpha).0
    }

    /// `(psi, psi', psi'')` at `u = B alpha`, with `psi = u - E(u - atan u)`:
    /// `psi' = B(1 - E + E/(1+u^2))`, `psi'' = -2 B^2 E u/(1+u^2)^2`
    /// (`atan_u` is read only when `E != 0`).
    #[inline(always)]
    fn psi_terms(&self, u: f64, atan_u: f64) -> (f64, f64, f64) {
        if self.e == 0.0 {
            (u, self.b, 0.0)
        } else {
            let iu = 1.0 / (1.0 + u * u);
            (
                u - self.e * (u - atan_u),
                self.b * (1.0 - self.e + self.e * iu),
                -2.0 * self.b * self.b * self.e * u * iu * iu,
            )
        }
    }

    /// `(F, D cos phi, phi', phi'')` from `psi` with its derivatives and
    /// `(sin phi, cos phi)`, `phi = C atan(psi)`:
    /// `phi' = C psi'/(1+psi^2)`, `phi'' = C (psi''/(1+psi^2) - 2 psi psi'^2/(1+psi^2)^2)`.
    #[inline(always)]
    fn phase_from_psi(
        &self,
        (psi, dpsi, d2psi): (f64, f64, f64),
        (s, c): (f64, f64),
    ) -> (f64, f64, f64, f64) {
        let inv = 1.0 / (1.0 + psi * psi);
        let dphi = self.c * dpsi * inv;
        let d2phi = self.c * inv * (d2psi - 2.0 * psi * dpsi * dpsi * inv);
        (self.d * s, self.d * c, dphi, d2phi)
    }

    /// `(F, D cos phi, dphi/dalpha, d2phi/dalpha2)` at `alpha`
    /// ([`LateralCurve::psi_terms`], [`LateralCurve::phase_from_psi`]).
    // Always inlined: called out of line, its results went through
    // memory at every one of the searches' evaluations.
    #[inline(always)]
    fn phase(&self, alpha: f64) -> (f64, f64, f64, f64) {
        let u = self.b * alpha;
        let atan_u = if self.e == 0.0 {
            0.0
        } else {
            fastmath::atan(u)
        };
        let terms = self.psi_terms(u, atan_u);
        let phi = self.c * fastmath::atan(terms.0);
        self.phase_from_psi(terms, fastmath::sin_cos(phi))
    }

    /// `(F, F', F'')` from a phase: `F' = D cos(phi) phi'`,
    /// `F'' = D (cos(phi) phi'' - sin(phi) phi'^2)`.
    #[inline(always)]
    fn derivatives((f, dc, dphi, d2phi): (f64, f64, f64, f64)) -> (f64, f64, f64) {
        (f, dc * dphi, dc * d2phi - f * dphi * dphi)
    }

    /// Force and slope `(F, dF/dalpha)` at slip angle `alpha`.
    #[inline]
    pub fn eval(&self, alpha: f64) -> (f64, f64) {
        let (f, dc, dphi, _) = self.phase(alpha);
        (f, dc * dphi)
    }

    /// Force, slope and curvature `(F, F', F'')` at `alpha`
    /// ([`LateralCurve::derivatives`]).
    #[inline]
    pub fn eval2(&self, alpha: f64) -> (f64, f64, f64) {
        Self::derivatives(self.phase(alpha))
    }
}

/// [`LateralCurve::eval2`] of an axle's two curves at one slip angle, the
/// arctangents and sines of both computed as pairs
/// ([`fastmath::atan2x`], [`fastmath::sin_cos2x`]) and the rest by the
/// scalar code's own pieces: the same bits as two scalar evaluations, for
/// fewer instructions (the searches spend most of a lap here).
#[inline(always)]
fn eval2_pair(c: [&LateralCurve; 2], alpha: f64) -> [(f64, f64, f64); 2] {
    let u = [c[0].b * alpha, c[1].b * alpha];
    let atan_u = if c[0].e != 0.0 || c[1].e != 0.0 {
        fastmath::atan2x(u)
    } else {
        [0.0; 2]
    };
    let terms = [
        c[0].psi_terms(u[0], atan_u[0]),
        c[1].psi_terms(u[1], atan_u[1]),
    ];
    let atan_psi = fastmath::atan2x([terms[0].0, terms[1].0]);
    let (sin, cos) = fastmath::sin_cos2x([c[0].c * atan_psi[0], c[1].c * atan_psi[1]]);
    let lane =
        |k: usize| LateralCurve::derivatives(c[k].phase_from_psi(terms[k], (sin[k], cos[k])));
    [lane(0), lane(1)]
}

/// The two curves' sum `(F, F', F'')` at `alpha`, added from 0 in order
/// (what [`AxleCurves::sum2`] gives).
#[inline(always)]
fn sum2_pair(c: [&LateralCurve; 2], alpha: f64) -> (f64, f64, f64) {
    let [(f0, g0, h0), (f1, g1, h1)] = eval2_pair(c, alpha);
    (0.0 + f0 + f1, 0.0 + g0 + g1, 0.0 + h0 + h1)
}

/// The peak of an axle's lateral force: force [N], slip angle [rad], and
/// the curvature `-d2F/dalpha2` there [N/rad^2] (0 when not known).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Capacity {
    pub force_n: f64,
    pub alpha_rad: f64,
    pub curvature: f64,
}

/// Halley step of the slip-angle solve, relative to the distance to the
/// capacity's slip angle `delta = alpha_cap - alpha`, below which it
/// stops (never below 1e-7 of `alpha_cap`, the bisection's and the old
/// stop). Halley's error after a step `s` is about `K s^3` with
/// `K = |F''^2/(4F'^2) - F'''/(6F')|`: of order `1/alpha_cap^2` on the
/// curve's straight part and `1/(4 delta^2)` near the peak (`F'` falls
/// as `delta`), so a step of `1e-5 delta` leaves an error near
/// `1e-16 delta`. With [`AxleCurves::slip_warm`]'s start this took the
/// channels' slip solves on Spa from 3.9 M to 2.5 M instructions a lap
/// (with the old stop, `1e-7 alpha_cap`, they averaged 2.7 evaluations).
const SLIP_TOL: f64 = 1e-5;

/// Where a slip-angle solve ended, in units of its capacity: slip angle
/// `t = alpha / alpha_cap`, force `r = F / F_cap` and the slope `dr/dt`
/// there; the warm start of the next ([`AxleCurves::slip_warm`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipWarm {
    t: f64,
    r: f64,
    slope: f64,
}

/// The two tyres of an axle at one load case.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AxleCurves(pub [Option<LateralCurve>; 2]);

/// Relative Newton step at which the capacity search stops. The force is
/// then taken as `F(a) - F'(a)^2 / (2 F''(a))`, whose error is of third
/// order in the distance to the peak: at most 7.6e-11 of the force for a
/// start within 5e-4 of the peak on the shipped tyres (see the test
/// `capacity_from_a_near_hint_is_the_peak_to_1e9`). It was 1e-4 (below
/// 1e-11); 5e-4 lets a search started at the last station's peak stop
/// after one step more often: 6.6 % fewer instructions a Spa lap.
const PEAK_TOL: f64 = 5e-4;

impl AxleCurves {
    pub fn new(t: &Tyre, fz: [f64; 2], camber: [f64; 2], scale: [f64; 2]) -> AxleCurves {
        AxleCurves([
            LateralCurve::new(t, fz[0], camber[0], scale[0]),
            LateralCurve::new(t, fz[1], camber[1], scale[1]),
        ])
    }

    /// The curves scaled by per-tyre derates.
    #[inline]
    pub fn scaled(&self, k: [f64; 2]) -> AxleCurves {
        AxleCurves([
            self.0[0].and_then(|c| c.scaled(k[0])),
            self.0[1].and_then(|c| c.scaled(k[1])),
        ])
    }

    #[inline]
    pub fn sum(&self, alpha: f64) -> f64 {
        self.0.iter().flatten().map(|c| c.force(alpha)).sum()
    }

    /// The two curves' force at `alpha` through the paired evaluation:
    /// a lower bound of the capacity (the maximum over `alpha`).
    #[inline]
    pub fn force_at(&self, alpha: f64) -> f64 {
        self.sum2(alpha).0
    }

    #[inline]
    fn sum2(&self, alpha: f64) -> (f64, f64, f64) {
        if let [Some(c0), Some(c1)] = &self.0 {
            return sum2_pair([c0, c1], alpha);
        }
        let mut out = (0.0, 0.0, 0.0);
        for c in self.0.iter().flatten() {
            let (f, d1, d2) = c.eval2(alpha);
            out = (out.0 + f, out.1 + d1, out.2 + d2);
        }
        out
    }

    /// Highest lateral force the two tyres give at a common slip angle, and
    /// that slip angle: see [`AxleCurves::capacity_from`].
    pub fn capacity(&self) -> (f64, f64) {
        let c = self.capacity_from(None);
        (c.force_n, c.alpha_rad)
    }

    /// The maximum of `F_in(alpha) + F_out(alpha)`. Each Magic-Formula
    /// curve (`C < 2`, `E < 1`) rises to its own peak and falls after it, so
    /// the maximum of the sum lies between the two peak slip angles. It is
    /// found by Newton's method on `F' = 0` (with `F''`), kept inside that
    /// bracket by bisection, until a Newton step is below [`PEAK_TOL`] of
    /// the slip angle (force relative error below 1e-10). The start is `hint` (the peak of a
    /// nearby load case) or the peak of the two curves' quadratic models
    /// about their own peaks, weighted by `D B^2` (their curvature there).
    pub fn capacity_from(&self, hint: Option<f64>) -> Capacity {
        let (c0, c1) = match self.0 {
            [None, None] => return Capacity::default(),
            [Some(c), None] | [None, Some(c)] => {
                let peak = c.peak_rad();
                let (_, _, d2) = c.eval2(peak);
                return Capacity {
                    force_n: c.d,
                    alpha_rad: peak,
                    curvature: -d2,
                };
            }
            [Some(a), Some(b)] => (a, b),
        };
        let (p0, p1) = (c0.peak_rad(), c1.peak_rad());
        let (mut lo, mut hi) = (p0.min(p1), p0.max(p1));
        if hi - lo <= PEAK_TOL * hi {
            let (f, _, d2) = self.sum2(lo);
            return Capacity {
                force_n: f,
                alpha_rad: lo,
                curvature: -d2,
            };
        }
        let mut a = match hint {
            Some(h) if h > lo && h < hi => h,
            _ => {
                let (w0, w1) = (c0.d * c0.b * c0.b, c1.d * c1.b * c1.b);
                (w0 * p0 + w1 * p1) / (w0 + w1)
            }
        };
        // The sum of the two curves as `sum2` gives it, without going
        // through the options at every step.
        let sum2 = |a: f64| sum2_pair([&c0, &c1], a);
        let mut best = Capacity::default();
        for _ in 0..60 {
            let (f, d1, d2) = sum2(a);
            best = Capacity {
                force_n: f,
                alpha_rad: a,
                curvature: -d2,
            };
            if d1 > 0.0 {
                lo = a;
            } else {
                hi = a;
            }
            let newton = if d2 < 0.0 { a - d1 / d2 } else { f64::NAN };
            let next = if newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            let step = (next - a).abs();
            if next == newton && step <= PEAK_TOL * a {
                // The last Newton step's force gain, to second order.
                best.force_n -= 0.5 * d1 * d1 / d2;
                best.alpha_rad = next;
                break;
            }
            if hi - lo <= 1e-9 * a {
                break;
            }
            a = next;
        }
        best
    }

    /// Slip angle at which the axle gives `fy` on the rising branch of its
    /// curve: see [`AxleCurves::slip_from`].
    pub fn slip_for(&self, fy: f64, cap: &Capacity) -> f64 {
        self.slip_from(fy, cap, None)
    }

    /// Slip angle at which the axle gives `fy` on the rising branch of its
    /// curve: Halley's method on `F_in + F_out - fy`, kept inside
    /// `[0, alpha_cap]` by bisection, until a Halley step is below
    /// [`SLIP_TOL`] of the distance to `alpha_cap` (a bisection step: below
    /// 1e-7 of `alpha_cap`). It starts from `hint` (a neighbouring
    /// station's slip angle) when that lies inside, else near the peak from
    /// the quadratic model `F = F_cap - k (alpha_cap - alpha)^2 / 2` (`k`
    /// from the capacity search), lower down from the slope at zero slip
    /// (`sum D B C`). At or above capacity it returns `alpha_cap` (the axle
    /// slides at its peak).
    pub fn slip_from(&self, fy: f64, cap: &Capacity, hint: Option<f64>) -> f64 {
        self.slip_search(fy, cap, hint).0
    }

    /// [`AxleCurves::slip_from`] started from the last solve's end `warm`
    /// (a neighbouring station's), moved along its slope to this force, and
    /// updating it. In units of the capacity (`t = alpha / alpha_cap`,
    /// `r = F / F_cap`), the start is one Newton step from there:
    /// `t = t_w + (r - r_w) / (dr/dt)_w`. From one station to the next the
    /// force ratio moves far more than the curve's shape does, so this
    /// start is one to two decades nearer than the last slip angle itself.
    pub fn slip_warm(&self, fy: f64, cap: &Capacity, warm: &mut Option<SlipWarm>) -> f64 {
        let (fy_cap, alpha_cap) = (cap.force_n, cap.alpha_rad);
        let r = fy / fy_cap;
        let hint = warm.map(|w| (w.t + (r - w.r) / w.slope) * alpha_cap);
        let (alpha, slope) = self.slip_search(fy, cap, hint);
        let slope_t = slope * alpha_cap / fy_cap;
        if alpha > 0.0 && alpha < alpha_cap && slope_t > 0.0 && slope_t.is_finite() {
            *warm = Some(SlipWarm {
                t: alpha / alpha_cap,
                r,
                slope: slope_t,
            });
        }
        alpha
    }

    /// The slip-angle solve of [`AxleCurves::slip_from`], and the slope
    /// `dF/dalpha` at its last evaluation (NaN when none was needed).
    fn slip_search(&self, fy: f64, cap: &Capacity, hint: Option<f64>) -> (f64, f64) {
        let (fy_cap, alpha_cap) = (cap.force_n, cap.alpha_rad);
        if fy <= 0.0 {
            return (0.0, f64::NAN);
        }
        if fy >= fy_cap {
            return (alpha_cap, f64::NAN);
        }
        let r = fy / fy_cap;
        let mut a = match hint {
            Some(h) if h > 0.0 && h < alpha_cap => h,
            _ if r > 0.7 && cap.curvature > 0.0 => {
                alpha_cap - (2.0 * (fy_cap - fy) / cap.curvature).sqrt()
            }
            _ => {
                let slope0: f64 = self.0.iter().flatten().map(|c| c.d * c.b * c.c).sum();
                fy / slope0
            }
        };
        if !(a > 0.0 && a < alpha_cap) {
            a = r * alpha_cap;
        }
        let (mut lo, mut hi) = (0.0, alpha_cap);
        for _ in 0..60 {
            let (mut f, mut d, mut d2) = (-fy, 0.0, 0.0);
            if let [Some(c0), Some(c1)] = &self.0 {
                let [(f0, g0, h0), (f1, g1, h1)] = eval2_pair([c0, c1], a);
                (f, d, d2) = (f + f0 + f1, d + g0 + g1, d2 + h0 + h1);
            } else {
                for c in self.0.iter().flatten() {
                    let (fi, di, d2i) = c.eval2(a);
                    f += fi;
                    d += di;
                    d2 += d2i;
                }
            }
            if f > 0.0 {
                hi = a;
            } else {
                lo = a;
            }
            // Halley's step `a - 2 f f' / (2 f'^2 - f f'')` (cubic
            // convergence; `F''` costs a few products more than `F'`), which
            // from a neighbouring station's slip angle settles in about two
            // evaluations where Newton's needs three.
            let den = 2.0 * d * d - f * d2;
            let mut next = if d > 0.0 && den > 0.0 {
                a - 2.0 * f * d / den
            } else {
                f64::NAN
            };
            // A Halley step's own size bounds the error after it (see
            // `SLIP_TOL`); a bisection step's error is its size, so a
            // bisection stops at 1e-7 of alpha_cap.
            let tol = if next > lo && next < hi {
                (SLIP_TOL * (alpha_cap - a)).max(1e-7 * alpha_cap)
            } else {
                next = 0.5 * (lo + hi);
                1e-7 * alpha_cap
            };
            // Take the last step unevaluated. No stop on a
            // small force residual: near the peak the slope is small and a
            // small residual can still be a large slip-angle error, which
            // would make the answer depend on the starting point (a warm
            // start from the neighbouring station).
            if f == 0.0 || (next - a).abs() <= tol {
                return (if f == 0.0 { a } else { next }, d);
            }
            a = next;
        }
        (a, f64::NAN)
    }

    /// [`AxleCurves::slip_for`] from a capacity given as `(force, alpha)`.
    pub fn slip_for_force(&self, fy: f64, cap: (f64, f64)) -> f64 {
        self.slip_for(
            fy,
            &Capacity {
                force_n: cap.0,
                alpha_rad: cap.1,
                curvature: 0.0,
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::car::CarSpec;

    /// The maximum of the sum by golden-section search to machine precision.
    fn dense_peak(c: &AxleCurves) -> (f64, f64) {
        let (mut a, mut b) = (0.0f64, 1.5f64);
        // Coarse scan first: the sum may be flat over a wide range.
        let n = 20_000;
        let mut best = (0.0, 0.0);
        for i in 0..=n {
            let x = b * i as f64 / n as f64;
            let f = c.sum(x);
            if f > best.0 {
                best = (f, x);
            }
        }
        a = a.max(best.1 - b / n as f64);
        b = best.1 + b / n as f64;
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..200 {
            let x1 = b - g * (b - a);
            let x2 = a + g * (b - a);
            if c.sum(x1) >= c.sum(x2) {
                b = x2;
            } else {
                a = x1;
            }
        }
        let x = 0.5 * (a + b);
        (c.sum(x), x)
    }

    /// The front axle of each embedded car from equal loads to an inner
    /// wheel nearly lifting, with camber and unequal derates (a limited-slip
    /// axle under drive): `f(name, split, scale, curves)`.
    fn for_each_test_axle(mut f: impl FnMut(&str, f64, [f64; 2], AxleCurves)) {
        for name in ["gt3", "roadster", "formula-student", "single-seater"] {
            let car = CarSpec::embedded(name).unwrap().build().unwrap();
            let t = car
                .tyre_front
                .at_pressure(car.setup.tyre_pressure_front_bar);
            let fz0 = car.mass.total_kg * 9.80665 / 4.0;
            for (k, &split) in [0.0, 0.3, 0.6, 0.9, 0.98].iter().enumerate() {
                for scale in [[1.0, 1.0], [0.6, 0.95], [0.2, 1.0]] {
                    let fz = [fz0 * (1.0 - split), fz0 * (1.0 + split)];
                    let cam = [-3.0 + k as f64, -1.0 - k as f64];
                    f(name, split, scale, AxleCurves::new(&t, fz, cam, scale));
                }
            }
        }
    }

    #[test]
    fn capacity_is_the_peak_of_the_sum_to_1e9() {
        for_each_test_axle(|name, split, scale, c| {
            let got = c.capacity_from(None);
            let (f, _) = dense_peak(&c);
            assert!(
                (got.force_n - f).abs() <= 1e-9 * f,
                "{name} split {split} scale {scale:?}: {} vs {f} ({:e})",
                got.force_n,
                (got.force_n - f) / f
            );
            assert!((c.sum(got.alpha_rad) - f).abs() <= 1e-9 * f);
            // A hint anywhere gives the same peak.
            let h = c.capacity_from(Some(got.alpha_rad * 1.3));
            assert!((h.force_n - f).abs() <= 1e-9 * f);
        });
    }

    /// A lap's searches start at the last station's peak, so most stop
    /// after one Newton step of up to [`PEAK_TOL`]: from hints off the peak
    /// by up to four times that, on both sides, the force is still within
    /// 1e-9 of the peak (measured worst 7.6e-11 at 5e-4, 6e-10 at 1e-3 with a
    /// stop of 1e-3, which is why the stop is 5e-4).
    #[test]
    fn capacity_from_a_near_hint_is_the_peak_to_1e9() {
        for_each_test_axle(|name, split, scale, c| {
            // The peak to rounding: Newton steps from the search's answer.
            let mut a = c.capacity_from(None).alpha_rad;
            for _ in 0..20 {
                let (_, d1, d2) = c.sum2(a);
                if d2 < 0.0 {
                    a -= d1 / d2;
                }
            }
            let f = c.sum(a);
            for r in [0.1, 0.3, 0.6, 1.0, 2.0, 4.0] {
                for side in [-1.0, 1.0] {
                    let h = c.capacity_from(Some(a * (1.0 + side * r * PEAK_TOL)));
                    assert!(
                        (h.force_n - f).abs() <= 1e-9 * f,
                        "{name} split {split} scale {scale:?} hint {}: {:e}",
                        side * r,
                        (h.force_n - f) / f
                    );
                }
            }
        });
    }

    #[test]
    fn slip_for_force_inverts_the_sum() {
        let car = CarSpec::default_car().build().unwrap();
        let t = car.tyre_rear.at_pressure(car.setup.tyre_pressure_rear_bar);
        let c = AxleCurves::new(&t, [2000.0, 6000.0], [-2.0, -3.5], [1.0, 0.8]);
        let cap = c.capacity_from(None);
        for r in [0.01, 0.2, 0.5, 0.8, 0.95, 0.999, 0.999_999] {
            let fy = r * cap.force_n;
            let a = c.slip_for(fy, &cap);
            assert!(a >= 0.0 && a <= cap.alpha_rad);
            assert!((c.sum(a) - fy).abs() <= 1e-8 * fy, "r {r}");
        }
        assert_eq!(c.slip_for(2.0 * cap.force_n, &cap), cap.alpha_rad);
    }
}
