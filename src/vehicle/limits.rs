//! The car's limits at one road state, searched over the staged model:
//! the cornering speed (coasting), the lateral limit at a speed, and the
//! traction and braking edges at a speed and lateral acceleration.
//!
//! Each limit is the edge of a feasible interval of one variable (speed,
//! lateral or longitudinal acceleration), found by the Anderson-Björck
//! variant of regula falsi ([`edge_search`]), superlinear on a smooth
//! margin. The margins are written so that they are smooth where the
//! edge is:
//! - braking: the longitudinal force each axle can still give while it
//!   carries its lateral demand, `Fx_max (1 - (Fy/Fy_cap)^n)^(1/n)` (the
//!   axle's friction ellipse: both tyres of an axle brake at the same
//!   utilisation), against the force it must give; the tyre-level form
//!   `Fy_cap(1 - u^n)^(1/n) - Fy` has a square-root singularity at `u = 1`
//!   that stalls root finders on a straight;
//! - traction: the pure-longitudinal edge of the driven tyres first
//!   (`u = 1`, a smooth equation in `ax`), then, if the lateral demand
//!   binds before it, the lateral margin in the variable
//!   `t = sqrt((ax_u - ax)/(ax_u - ax_coast))`, in which the square root
//!   of the friction ellipse at `u = 1` becomes smooth.

use super::axle::SlipWarm;
use super::{Axle, AxleCurves, Capacity, Conditions, Stage, VehicleModel, longitudinal_available};
use crate::G_MPS2;

/// Warm starts for the searches of one solve (the peak slip angle of each
/// axle's last capacity search, the last traction and braking edges) and
/// an evaluation counter.
#[derive(Debug, Clone, Copy, Default)]
pub struct Hints {
    pub alpha: [Option<f64>; 2],
    /// Last traction and braking edges [m/s^2] and the margin's slope there [N s^2/m].
    pub traction: Option<(f64, f64)>,
    pub braking: Option<(f64, f64)>,
    /// The speeds and edges of the last two braking edges, for the next
    /// search's start ([`EdgeTrail::start`]).
    pub braking_trail: EdgeTrail,
    /// The coasting margin's slope in speed at the last cornering limit [N s/m].
    pub corner_slope: Option<f64>,
    /// Where each axle's last slip-angle solve ended (for the channels' slip solve).
    pub slip: [Option<SlipWarm>; 2],
    /// Stage-3 evaluations (loads, curves and at least one capacity
    /// search) since creation.
    pub evaluations: u64,
}

impl Hints {
    /// The capacity of axle `i`'s curves, started from its last peak.
    #[inline]
    pub fn capacity(&mut self, i: usize, curves: &AxleCurves) -> Capacity {
        let c = curves.capacity_from(self.alpha[i]);
        if c.alpha_rad > 0.0 {
            self.alpha[i] = Some(c.alpha_rad);
        }
        c
    }
}

/// The last two edges of one kind as (speed, edge) [m/s, m/s^2].
#[derive(Debug, Clone, Copy, Default)]
pub struct EdgeTrail {
    last: Option<(f64, f64)>,
    before: Option<(f64, f64)>,
}

impl EdgeTrail {
    /// Record the edge `ax` found at speed `v`.
    #[inline]
    fn push(&mut self, v: f64, ax: f64) {
        if let Some(l) = self.last
            && l.0 != v
        {
            self.before = Some(l);
        }
        self.last = Some((v, ax));
    }

    /// A start for the search at `v`: the last two edges extrapolated
    /// linearly in speed (along a braking zone or a corner exit the edge
    /// moves mostly with the speed: downforce, lateral demand), `last`
    /// alone where the speed is beyond twice their spacing.
    #[inline]
    fn start(&self, v: f64, last: f64) -> f64 {
        match (self.before, self.last) {
            (Some((v0, a0)), Some((v1, a1))) if a1 == last => {
                let dv = v1 - v0;
                if dv.abs() > 1e-9 && (v - v1).abs() <= 2.0 * dv.abs() {
                    a1 + (a1 - a0) / dv * (v - v1)
                } else {
                    a1
                }
            }
            _ => last,
        }
    }
}

/// A longitudinal limit: the road acceleration and the axle that reaches
/// its limit there (`None`: both together, as under ideal braking).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    pub ax: f64,
    pub axle: Option<Axle>,
}

/// Whether an axle whose tyres' lateral peaks are `d` can give `fy`:
/// decided from the bounds `max(D_in, D_out) <= capacity <= D_in + D_out`
/// (each curve is positive for positive slip) where they suffice, else by
/// the capacity search of the curves `curves()` builds (only then: most
/// checks need no curve).
#[inline]
fn lateral_ok(
    d: [f64; 2],
    fy: f64,
    i: usize,
    hints: &mut Hints,
    curves: impl FnOnce() -> AxleCurves,
) -> bool {
    let (lo, hi) = peak_bounds(d);
    if fy <= lo {
        return true;
    }
    if fy > hi {
        return false;
    }
    hints.evaluations += 1;
    let curves = curves();
    // The sum at the last peak's slip angle is below the capacity: where it
    // already gives `fy`, no search is needed.
    if let Some(a) = hints.alpha[i]
        && curves.force_at(a) >= fy
    {
        return true;
    }
    hints.capacity(i, &curves).force_n >= fy
}

/// Most iterations of any search (the ITP bound for the widest bracket is
/// about 40; the searches take 2-8).
const MAX_ITER: usize = 80;

/// The feasible end of a sign change: `f(good) >= 0 > f(bad)`, `f`
/// continuous, to within `tol`. The ITP method (Oliveira & Takahashi,
/// *ACM TOMS* 47(1), 2020): regula falsi truncated towards the midpoint by
/// `0.2 |b-a|^2 / |b0-a0|` and projected into the interval that keeps
/// bisection's worst case, so the bracket always shrinks, never slower
/// than bisection, and superlinearly on a smooth margin. Returns the
/// feasible end and the final bracket's slope.
pub fn edge_search(
    mut good: f64,
    mut f_good: f64,
    mut bad: f64,
    mut f_bad: f64,
    tol: f64,
    mut f: impl FnMut(f64) -> f64,
) -> (f64, f64) {
    let width0 = (bad - good).abs();
    let slope = |g: f64, fg: f64, b: f64, fb: f64| (fg - fb) / (g - b);
    if width0.is_nan() || width0 <= tol {
        return (good, slope(good, f_good, bad, f_bad));
    }
    let eps = 0.5 * tol;
    let n_half = (width0 / (2.0 * eps)).log2().ceil().max(0.0);
    let n_max = n_half + 1.0;
    let k1 = 0.2 / width0;
    for j in 0..MAX_ITER {
        let width = (bad - good).abs();
        if width <= tol {
            break;
        }
        // Work on [a, b] with a < b whatever the direction.
        let (a, fa, b, fb) = if good < bad {
            (good, f_good, bad, f_bad)
        } else {
            (bad, f_bad, good, f_good)
        };
        let mid = 0.5 * (a + b);
        let r = (eps * 2f64.powf(n_max - j as f64) - 0.5 * width).max(0.0);
        let delta = k1 * width * width;
        let xf = (b * fa - a * fb) / (fa - fb);
        let xf = if xf.is_finite() { xf } else { mid };
        let sigma = (mid - xf).signum();
        let xt = if delta <= (mid - xf).abs() {
            xf + sigma * delta
        } else {
            mid
        };
        let x = if (xt - mid).abs() <= r {
            xt
        } else {
            mid - sigma * r
        };
        let fx = f(x);
        if fx >= 0.0 {
            good = x;
            f_good = fx;
        } else {
            bad = x;
            f_bad = fx;
        }
    }
    (good, slope(good, f_good, bad, f_bad))
}

/// The edge near `x0`: secant steps started with the slope `slope` of a
/// neighbouring search (the margin changes little from one station to the
/// next, so two or three evaluations usually settle it), then, once the
/// iterates straddle the edge, [`edge_search`] inside that bracket if the
/// secant stalls. `f` returns the margin and whether it is smooth there
/// (a point past a tyre's longitudinal peak brackets but gives no slope).
/// Stops when the next step would be within `tol`, without evaluating it.
/// `None` when no sign change lies in `[lo, hi]` in the search's direction
/// within 12 steps; the caller then brackets from scratch. Returns the edge
/// and the last slope.
fn secant_edge(
    x0: f64,
    slope: f64,
    lo: f64,
    hi: f64,
    tol: f64,
    f: &mut impl FnMut(f64) -> (f64, bool),
) -> Option<(f64, f64)> {
    if lo.is_nan() || hi.is_nan() || lo >= hi || !x0.is_finite() {
        return None;
    }
    let x0 = x0.clamp(lo, hi);
    let (mut xa, (mut fa, mut smooth_a)) = (x0, f(x0));
    let mut s = slope;
    if !s.is_finite() || s == 0.0 || !smooth_a {
        // No usable slope: a second point 1e-4 of the range away.
        let dx = 1e-4
            * (hi - lo)
            * if x0 + 1e-4 * (hi - lo) <= hi {
                1.0
            } else {
                -1.0
            };
        let (f1, smooth1) = f(x0 + dx);
        s = (f1 - fa) / dx;
        if !(smooth1 && smooth_a && s.is_finite() && s != 0.0) {
            return None;
        }
    }
    let mut good = (fa >= 0.0).then_some((xa, fa));
    let mut bad = (fa < 0.0).then_some((xa, fa));
    for _ in 0..12 {
        let mut xb = xa - fa / s;
        if let (Some(g), Some(b)) = (good, bad) {
            let (l, h) = (g.0.min(b.0), g.0.max(b.0));
            if !(smooth_a && xb > l && xb < h) {
                // The secant leaves the bracket (or has no slope): bracket search.
                return Some((edge_search(g.0, g.1, b.0, b.1, tol, |x| f(x).0).0, s));
            }
        } else {
            xb = xb.clamp(lo, hi);
            if xb == xa {
                return None;
            }
        }
        if (xb - xa).abs() <= tol {
            return Some((xb, s));
        }
        let (fb, smooth_b) = f(xb);
        if smooth_a && smooth_b {
            let sb = (fb - fa) / (xb - xa);
            if sb.is_finite() && sb != 0.0 {
                s = sb;
            }
        }
        if fb >= 0.0 {
            good = Some((xb, fb));
        } else {
            bad = Some((xb, fb));
        }
        (xa, fa, smooth_a) = (xb, fb, smooth_b);
    }
    match (good, bad) {
        (Some(g), Some(b)) => Some((edge_search(g.0, g.1, b.0, b.1, tol, |x| f(x).0).0, s)),
        _ => None,
    }
}

/// A point between `coast` and `limit` at which the margin `f` is `>= 0`,
/// when coasting is infeasible (`m_c = f(coast) < 0`) but more braking
/// (`limit < coast`) or more drive (`limit > coast`) moves load onto the
/// axle that binds: secant steps from coasting towards `limit` while the
/// margin rises, at most eight evaluations. `None` when that does not help
/// (the margin falls or stops rising before it reaches 0).
fn feasible_opening(
    coast: f64,
    m_c: f64,
    limit: f64,
    f: &mut impl FnMut(f64) -> f64,
) -> Option<(f64, f64)> {
    let h = 1e-3 * (limit - coast);
    let (mut xa, mut fa) = (coast, m_c);
    let mut xb = coast + h;
    for _ in 0..8 {
        let fb = f(xb);
        if fb >= 0.0 {
            return Some((xb, fb));
        }
        if fb <= fa {
            return None;
        }
        // Secant to the zero, at least `h` further and not past `limit`.
        let next = xb - fb * (xb - xa) / (fb - fa);
        (xa, fa) = (xb, fb);
        xb = if h > 0.0 {
            next.max(xb + h).min(limit)
        } else {
            next.min(xb + h).max(limit)
        };
        if xb == xa {
            return None;
        }
    }
    None
}

impl VehicleModel {
    /// Upper bound of any acceleration the tyres can give at `v` [m/s^2]:
    /// 4 g plus the downforce's share, scaled by the grip.
    #[inline]
    fn accel_bound(&self, v: f64, grip: f64) -> f64 {
        4.0 * G_MPS2
            * (1.0 + self.downforce_n(v) / (self.mass_kg * G_MPS2)).max(0.05)
            * grip.max(0.05)
    }

    /// Lateral margins of both axles [N] when coasting (no tyre
    /// longitudinal force: the derates are 1) at `v`, path lateral
    /// acceleration `ay` and `cond`: `Fy_cap - Fy` per axle, only the
    /// smaller one exact (see [`smaller_margin`]).
    fn coast_margin(&self, v: f64, ay: f64, cond: &Conditions, hints: &mut Hints) -> (f64, Axle) {
        let st = self.stage(v, ay, cond);
        let axles = self.axles(&st, -st.resistance_n / st.meff_kg);
        smaller_margin(
            [&axles.axle[0].pure, &axles.axle[1].pure],
            [[1.0; 2]; 2],
            axles.fy,
            hints,
        )
    }

    /// Largest lateral acceleration the car can hold at speed `v` without
    /// tyre longitudinal force (coasting: `ax = -R/m_eff`), and the axle
    /// that limits it. Steady turning: the path curvature is `ay / v^2`.
    pub fn max_lateral(&self, v: f64, cond: &Conditions) -> (f64, Axle) {
        let sign = if cond.curvature_per_m >= 0.0 {
            1.0
        } else {
            -1.0
        };
        let mut hints = Hints::default();
        let mut last = Axle::Front;
        let mut margin = |ay: f64| {
            let c = cond.with_curvature(sign * ay / (v * v).max(1e-6));
            let (m, axle) = self.coast_margin(v, sign * ay, &c, &mut hints);
            last = axle;
            m
        };
        let upper = 1.5
            * self.accel_bound(v, cond.grip)
            * self.tyre_front.mu_y.max(self.tyre_rear.mu_y).max(0.1);
        let m0 = margin(0.0);
        if m0 < 0.0 {
            return (0.0, last);
        }
        let mu = margin(upper);
        if mu >= 0.0 {
            return (upper, last);
        }
        let (ay, _) = edge_search(0.0, m0, upper, mu, 1e-9 * upper, &mut margin);
        (ay, last)
    }

    /// Each tyre's longitudinal force on axle `i` under drive force `f`
    /// through the differential, and the excess over its peak (`<= 0` when
    /// both tyres can give it).
    #[inline]
    fn drive_forces(&self, i: usize, f: f64, fx_max: [f64; 2]) -> ([f64; 2], f64) {
        let fx = Self::tyre_forces(f * self.drive_share(i), fx_max, Some(self.locking));
        let excess = (0..2)
            .filter(|&k| fx[k].abs() > 1e-6)
            .map(|k| fx[k].abs() - fx_max[k] * (1.0 + 1e-9))
            .fold(f64::NEG_INFINITY, f64::max);
        (fx, excess)
    }

    /// Margin of the traction side at `ax` [N] (the smaller axle's): a
    /// driven axle splits its drive force between its tyres through the
    /// differential ([`VehicleModel::tyre_forces`]), each tyre's lateral
    /// peak derated by the friction ellipse; `Fy_cap - Fy`, or `-Fy` less
    /// the excess where a tyre's force is beyond its peak.
    fn traction_margin(&self, st: &Stage, ax: f64, hints: &mut Hints) -> (f64, Axle) {
        let (m, axle, _) = self.traction_margin_slip(st, ax, hints);
        (m, axle)
    }

    /// [`VehicleModel::traction_margin`], and whether a driven tyre is
    /// asked for more than its longitudinal peak (the margin is then
    /// `-Fy` less the excess, discontinuous at the peak).
    fn traction_margin_slip(&self, st: &Stage, ax: f64, hints: &mut Hints) -> (f64, Axle, bool) {
        let axles = self.axles(st, ax);
        let f = axles.fx_total_n.max(0.0);
        let mut scale = [[1.0; 2]; 2];
        for (i, k) in scale.iter_mut().enumerate() {
            if self.drive_share(i) <= 0.0 || f <= 0.0 {
                continue;
            }
            let load = &axles.axle[i];
            let (fx, excess) = self.drive_forces(i, f, load.fx_max);
            if excess > 0.0 {
                hints.evaluations += 1;
                return (-axles.fy[i] - excess, Axle::from_index(i), true);
            }
            let t = self.tyre(Axle::from_index(i));
            *k = pair(|j| t.ellipse_derate(fx[j], load.fx_max[j]));
        }
        let (m, axle) = smaller_margin(
            [&axles.axle[0].pure, &axles.axle[1].pure],
            scale,
            axles.fy,
            hints,
        );
        (m, axle, false)
    }

    /// Largest `ax` in `[coast, far]` at which no driven tyre is asked for
    /// more than its longitudinal peak (`|Fx_i| <= Fx_max,i`), and the axle
    /// of the tyre that reaches it first (`None` when none does by `far`).
    /// Loads and longitudinal peaks only: no lateral curve is needed.
    fn drive_slip_edge(&self, st: &Stage, coast: f64, far: f64) -> (f64, Option<Axle>) {
        let mut axle = None;
        let mut room = |ax: f64| {
            let peaks = self.fx_max_at(st, ax);
            let f = (st.meff_kg * ax + st.resistance_n).max(0.0);
            let mut worst = f64::INFINITY;
            for (i, fx_max) in peaks.iter().enumerate() {
                if self.drive_share(i) <= 0.0 {
                    continue;
                }
                let (_, excess) = self.drive_forces(i, f, *fx_max);
                let r = -excess / (fx_max[0] + fx_max[1]).max(1.0);
                if r < worst {
                    worst = r;
                    axle = Some(Axle::from_index(i));
                }
            }
            worst
        };
        let r_far = room(far);
        if r_far >= 0.0 {
            return (far, None);
        }
        let r_coast = room(coast);
        let (ax, _) = edge_search(
            coast,
            r_coast.max(0.0),
            far,
            r_far,
            EDGE_TOL_MPS2,
            &mut room,
        );
        (ax, axle)
    }

    /// The traction edge: most positive road acceleration the tyres allow
    /// at `v` and path lateral acceleration `ay` (ignoring engine power),
    /// and the axle that limits it. The coasting acceleration when no drive
    /// holds the lateral demand. As for braking
    /// ([`VehicleModel::braking_edge`]), the feasible interval need not
    /// include coasting: drive moves load to the rear, which can open a
    /// rear-limited axle's lateral margin.
    pub fn traction_edge(&self, v: f64, ay: f64, cond: &Conditions, hints: &mut Hints) -> Edge {
        self.traction_edge_staged(&self.stage(v, ay, cond), hints)
    }

    /// [`VehicleModel::traction_edge`] at a built stage.
    pub fn traction_edge_staged(&self, st: &Stage, hints: &mut Hints) -> Edge {
        let st = *st;
        let coast = -st.resistance_n / st.meff_kg;
        let far = coast + self.accel_bound(st.v, st.grip);
        // Near the last edge, where the lateral demand bound it: secant
        // steps on the smooth lateral margin, abandoned as soon as a driven
        // tyre would pass its longitudinal peak.
        if let Some((g, slope)) = hints.traction {
            let mut last = (f64::NAN, Axle::Rear);
            let found = secant_edge(g, slope, coast, far, EDGE_TOL_MPS2, &mut |x| {
                let (m, axle, slipping) = self.traction_margin_slip(&st, x, hints);
                last = (x, axle);
                (m, !slipping)
            });
            // An edge is where the margin falls with `ax` (see
            // [`VehicleModel::braking_edge`] for the other kind of root).
            let span = far - coast;
            if let Some((ax, slope)) = found
                && slope < 0.0
                && (ax - coast > NEAR_COAST * span
                    || self
                        .traction_margin(&st, ax + 0.1 * NEAR_COAST * span, hints)
                        .0
                        < 0.0)
            {
                hints.traction = Some((ax, slope));
                return Edge {
                    ax,
                    axle: Some(last.1),
                };
            }
        }
        let keep_slope = hints.traction.map(|h| h.1).unwrap_or(f64::NAN);
        let (m_c, axle_c) = self.traction_margin(&st, coast, hints);
        // The least drive the lateral demand allows: coasting, or where
        // drive (moving load to the rear) opens the lateral margin.
        let (low, m_low) = if m_c >= 0.0 {
            (coast, m_c)
        } else {
            // Drive takes load off the front: a front axle that binds at
            // coasting binds harder under drive, so only a binding rear is
            // looked at.
            let opening = |hints: &mut Hints| {
                if axle_c == Axle::Front {
                    return None;
                }
                let mut margin = |x: f64| self.traction_margin(&st, x, hints).0;
                feasible_opening(coast, m_c, far, &mut margin)
            };
            match opening(hints) {
                Some(p) => p,
                None => {
                    // No drive holds the lateral demand (a cornering-limited station).
                    hints.traction = Some((coast, keep_slope));
                    return Edge {
                        ax: coast,
                        axle: Some(axle_c),
                    };
                }
            }
        };
        let (ax_u, slip_axle) = self.drive_slip_edge(&st, coast, far);
        // Just inside the slip edge, where the saturating tyre's derate is
        // (nearly) zero: if the lateral demand still holds, that is the edge.
        let inside = ax_u - 1e-9 * (ax_u - coast);
        let (m_u, axle_u) = self.traction_margin(&st, inside, hints);
        if m_u >= 0.0 {
            hints.traction = Some((inside, keep_slope));
            return Edge {
                ax: inside,
                axle: Some(slip_axle.unwrap_or(axle_u)),
            };
        }
        // The lateral demand binds first: search in t, ax = inside - span t^2,
        // in which the friction ellipse's square root at the slip edge is smooth.
        let span = (inside - coast).max(1e-12);
        let at = |t: f64| inside - span * t * t;
        let mut last = (1.0, axle_c);
        let mut margin = |t: f64| {
            let (m, axle) = self.traction_margin(&st, at(t), hints);
            last = (t, axle);
            m
        };
        // `low` in t (1 at coasting).
        let t_low = ((inside - low) / span).clamp(0.0, 1.0).sqrt();
        let (t, slope_t) = edge_search(t_low, m_low, 0.0, m_u, 1e-7, &mut margin);
        let ax = at(t);
        // The margin's slope in ax for the next search's secant start:
        // dax/dt = -2 span t.
        let slope = slope_t / (-2.0 * span * t.max(1e-6));
        hints.traction = Some((ax, slope));
        Edge {
            ax,
            axle: Some(last.1),
        }
    }

    /// Margin of the braking side at `ax` [N] and the axle that binds:
    /// each axle can brake with `Fx_avail = Fx_max (1 - (Fy/Fy_cap)^n)^(1/n)`
    /// ([`longitudinal_available`]); with a fixed bias `b` the margin is
    /// `min(Fx_avail,f - b B, Fx_avail,r - (1-b) B)` for the braking force
    /// `B = -(m_eff ax + R)`; with ideal distribution it is
    /// `Fx_avail,f + Fx_avail,r - B` (and neither axle past its lateral
    /// capacity).
    fn braking_margin(&self, st: &Stage, ax: f64, hints: &mut Hints) -> (f64, Option<Axle>) {
        let axles = self.axles(st, ax);
        let b = -axles.fx_total_n;
        let avail = |i: usize, cap: f64| {
            longitudinal_available(
                axles.fy[i],
                cap,
                axles.axle[i].fx_max_sum(),
                self.tyre(Axle::from_index(i)).ellipse_n,
            )
        };
        hints.evaluations += 1;
        match self.brake_bias_front {
            Some(bias) => {
                let share = [bias, 1.0 - bias];
                // Bounds of each axle's margin from the bounds of its
                // capacity; search only the axle that can bind.
                let range = pair(|i| {
                    let (lo, hi) = capacity_bounds(&axles.axle[i].pure);
                    (avail(i, lo) - share[i] * b, avail(i, hi) - share[i] * b)
                });
                let exact = |i: usize, hints: &mut Hints| {
                    avail(i, hints.capacity(i, &axles.axle[i].pure).force_n) - share[i] * b
                };
                let (mf, mr) = if range[0].1 < range[1].0 {
                    (exact(0, hints), f64::INFINITY)
                } else if range[1].1 < range[0].0 {
                    (f64::INFINITY, exact(1, hints))
                } else {
                    (exact(0, hints), exact(1, hints))
                };
                if mf <= mr {
                    (mf, Some(Axle::Front))
                } else {
                    (mr, Some(Axle::Rear))
                }
            }
            None => {
                let a = pair(|i| avail(i, hints.capacity(i, &axles.axle[i].pure).force_n));
                let both = a[0] + a[1] - b;
                let lateral = a[0].min(a[1]);
                if both <= lateral {
                    (both, None)
                } else {
                    (
                        lateral,
                        Some(if a[0] <= a[1] {
                            Axle::Front
                        } else {
                            Axle::Rear
                        }),
                    )
                }
            }
        }
    }

    /// The braking edge: most negative road acceleration the tyres allow at
    /// `v` and `ay`, and the axle that saturates first (`None`: both at
    /// once, the ideal distribution). The coasting acceleration when the
    /// axles cannot hold the lateral demand at any braking.
    ///
    /// The feasible accelerations need not include coasting: braking moves
    /// load to the front, so a front-limited axle that cannot hold its
    /// lateral demand coasting can hold it under light braking (a station
    /// at its cornering limit, which is where coasting only just holds). The
    /// edge is then the lower end of that interval, `[a_lo, a_hi]` with
    /// `a_hi < coast`: the root at which the margin rises with `ax`. A root
    /// where it falls (`a_hi`) is not an edge. Before, a search could end at
    /// either end or at coasting, depending on where it started; at such a
    /// station (roadster, autocross, 2 m, 803 m) the lap moved by 2.6e-4 of
    /// its time with the capacity search's tolerance.
    pub fn braking_edge(&self, v: f64, ay: f64, cond: &Conditions, hints: &mut Hints) -> Edge {
        let st = self.stage(v, ay, cond);
        let coast = -st.resistance_n / st.meff_kg;
        let far = coast - self.accel_bound(v, cond.grip);
        let guess = hints
            .braking
            .map(|(g, slope)| (hints.braking_trail.start(v, g), slope));
        let mut last = (f64::NAN, None);
        let mut margin = |x: f64| {
            let (m, axle) = self.braking_margin(&st, x, hints);
            last = (x, axle);
            m
        };
        let found = guess.and_then(|(g, slope)| {
            secant_edge(g, slope, far, coast, EDGE_TOL_MPS2, &mut |x| {
                (margin(x), true)
            })
        });
        let span = coast - far;
        if let Some((ax, slope)) = found
            && slope > 0.0
            && (coast - ax > NEAR_COAST * span
                || self
                    .braking_margin(&st, ax - 0.1 * NEAR_COAST * span, hints)
                    .0
                    < 0.0)
        {
            hints.braking = Some((ax, slope));
            hints.braking_trail.push(v, ax);
            return Edge { ax, axle: last.1 };
        }
        let (m_c, axle_c) = self.braking_margin(&st, coast, hints);
        let mut good = (coast, axle_c);
        let mut margin = |x: f64| {
            let (m, axle) = self.braking_margin(&st, x, hints);
            good = (x, axle);
            m
        };
        // A feasible point of the interval, with its margin: just below
        // coasting where the margin rises there (at a cornering limit, where
        // coasting's margin is rounding and the interval's upper end is
        // within rounding of it), else coasting, or where braking opens the
        // interval when coasting is infeasible.
        let (near, m_near) = if m_c >= 0.0 {
            let x1 = coast - NEAR_COAST * (coast - far);
            let m1 = margin(x1);
            if m1 > m_c { (x1, m1) } else { (coast, m_c) }
        } else {
            // Braking takes load off the rear: only a binding front (or
            // both, under ideal distribution) can gain.
            let opening = if axle_c == Some(Axle::Rear) {
                None
            } else {
                feasible_opening(coast, m_c, far, &mut margin)
            };
            match opening {
                Some(p) => p,
                None => {
                    return Edge {
                        ax: coast,
                        axle: axle_c,
                    };
                }
            }
        };
        // No neighbouring edge: start from the friction circle's estimate,
        // `ax = coast - mu_x (g + DF/m)`, whose margin falls by about the
        // effective mass per m/s^2.
        let mu = self.tyre_front.mu_x.min(self.tyre_rear.mu_x) * cond.grip;
        let guess = coast - mu * (G_MPS2 + self.downforce_n(v) / self.mass_kg);
        let (ax, slope) = match secant_edge(
            guess.max(far).min(near),
            st.meff_kg,
            far,
            near,
            EDGE_TOL_MPS2,
            &mut |x| (margin(x), true),
        ) {
            Some(found) if found.1 > 0.0 => found,
            _ => {
                let m_f = margin(far);
                if m_f >= 0.0 {
                    (far, st.meff_kg)
                } else {
                    edge_search(near, m_near, far, m_f, EDGE_TOL_MPS2, &mut margin)
                }
            }
        };
        hints.braking = Some((ax, slope));
        hints.braking_trail.push(v, ax);
        Edge { ax, axle: good.1 }
    }

    /// Most positive road acceleration the tyres allow at `v` and `ay`
    /// (ignoring engine power), and the axle that limits it.
    pub fn max_accel_tyres(&self, v: f64, ay: f64, cond: &Conditions) -> (f64, Axle) {
        let e = self.traction_edge(v, ay, cond, &mut Hints::default());
        (e.ax, e.axle.unwrap_or(Axle::Rear))
    }

    /// Most negative road acceleration (hardest braking) the tyres allow at
    /// `v` and `ay`, and the axle that saturates first (the front when both
    /// do, under ideal distribution).
    pub fn max_decel_tyres(&self, v: f64, ay: f64, cond: &Conditions) -> (f64, Axle) {
        let e = self.braking_edge(v, ay, cond, &mut Hints::default());
        (e.ax, e.axle.unwrap_or(Axle::Front))
    }

    /// True when the car can coast through `cond` at `v` (path lateral
    /// acceleration `v^2 kappa`).
    pub fn coasting_feasible(&self, v: f64, cond: &Conditions, hints: &mut Hints) -> bool {
        let st = self.stage(v, v * v * cond.curvature_per_m, cond);
        // No tyre force: the longitudinal peaks are not needed.
        let lc = self.load_case_inlined(&st, -st.resistance_n / st.meff_kg, [false; 2]);
        (0..2).all(|i| {
            let d = self.lateral_peaks(&st, i, lc.fz[i], [1.0; 2]);
            lateral_ok(d, lc.fy[i], i, hints, || self.pure_curves(&st, i, lc.fz[i]))
        })
    }

    /// True when the tyres can give road acceleration `ax` at `v` and path
    /// lateral acceleration `ay` (the traction side, as
    /// [`VehicleModel::traction_edge`] judges it).
    pub fn traction_feasible(
        &self,
        v: f64,
        ay: f64,
        ax: f64,
        cond: &Conditions,
        hints: &mut Hints,
    ) -> bool {
        self.traction_feasible_staged(&self.stage(v, ay, cond), ax, hints)
    }

    /// [`VehicleModel::traction_feasible`] at a built stage.
    pub fn traction_feasible_staged(&self, st: &Stage, ax: f64, hints: &mut Hints) -> bool {
        // The longitudinal peaks only of the axles that drive.
        let drives = (st.meff_kg * ax + st.resistance_n) > 0.0;
        let lc = self.load_case_inlined(st, ax, pair(|i| drives && self.drive_share(i) > 0.0));
        let f = lc.fx_total_n.max(0.0);
        (0..2).all(|i| {
            let (fz, fx_max) = (lc.fz[i], lc.fx_max[i]);
            let k = if self.drive_share(i) <= 0.0 || f <= 0.0 {
                [1.0; 2]
            } else {
                let (fx, excess) = self.drive_forces(i, f, fx_max);
                if excess > 0.0 {
                    return false;
                }
                let t = self.tyre(Axle::from_index(i));
                pair(|j| t.ellipse_derate(fx[j], fx_max[j]))
            };
            let d = self.lateral_peaks(st, i, fz, k);
            lateral_ok(d, lc.fy[i], i, hints, || {
                let pure = self.pure_curves(st, i, fz);
                if k == [1.0; 2] { pure } else { pure.scaled(k) }
            })
        })
    }

    /// Highest speed at which the car can coast through `cond` (path
    /// curvature `kappa`, lateral acceleration `v^2 kappa`), up to `top`,
    /// and the axle that limits it (`None` when `top` is feasible). The
    /// search starts from `guess` (a speed near the answer) when given.
    pub fn corner_speed(
        &self,
        cond: &Conditions,
        top: f64,
        guess: Option<f64>,
        hints: &mut Hints,
    ) -> (f64, Option<Axle>) {
        let k = cond.curvature_per_m;
        let slope = hints.corner_slope.unwrap_or(f64::NAN);
        let mut last = None;
        let mut margin = |v: f64| {
            let (m, axle) = self.coast_margin(v, v * v * k, cond, hints);
            last = Some(axle);
            m
        };
        let m_top = margin(top);
        if m_top >= 0.0 {
            return (top, None);
        }
        let tol = 1e-7 * top;
        let found = guess.and_then(|g| {
            secant_edge(g.min(top), slope, 0.0, top, tol, &mut |v| (margin(v), true))
        });
        let v = match found {
            Some((v, s)) => {
                hints.corner_slope = Some(s);
                v
            }
            None => {
                let m0 = margin(0.0);
                if m0 < 0.0 {
                    return (0.0, last.or(Some(Axle::Front)));
                }
                edge_search(0.0, m0, top, m_top, tol, &mut margin).0
            }
        };
        (v, last.or(Some(Axle::Front)))
    }
}

/// `[f(0), f(1)]`, in that order. `[0, 1].map(f)` does the same, but
/// its generic `try_map` stayed out of line in the hot paths (a call and
/// the results through memory at every load case).
#[inline(always)]
fn pair<T>(mut f: impl FnMut(usize) -> T) -> [T; 2] {
    [f(0), f(1)]
}

/// Fraction of the search range next to coasting in which a warm-started
/// edge is checked: at a cornering limit the margin there is rounding, and
/// a root within it may be the upper end of the interval that braking (or
/// drive) opens rather than the edge. It is the edge if the margin a tenth
/// of that further on is negative; else the search starts again from a
/// point of the interval ([`VehicleModel::braking_edge`]).
const NEAR_COAST: f64 = 1e-3;

/// Tolerance of the longitudinal edges [m/s^2].
const EDGE_TOL_MPS2: f64 = 1e-6;

/// Bounds of an axle's capacity from its curves' peaks:
/// `max(D_in, D_out) <= capacity <= D_in + D_out`.
#[inline]
fn capacity_bounds(curves: &AxleCurves) -> (f64, f64) {
    peak_bounds(curves.0.map(|c| c.map(|c| c.d).unwrap_or(0.0)))
}

/// Bounds of an axle's capacity from its two tyres' lateral peaks `d`
/// (each curve is positive for positive slip, and peaks once):
/// `(max(d_in, d_out), d_in + d_out)`.
#[inline(always)]
fn peak_bounds(d: [f64; 2]) -> (f64, f64) {
    (d[0].max(d[1]), d[0] + d[1])
}

/// The smaller of two axles' lateral margins `k Fy_cap - Fy` [N] (curves
/// scaled per tyre by `scale`), and its axle. Only the axle that can be
/// the smaller one is searched: the other's capacity bounds settle it.
fn smaller_margin(
    curves: [&AxleCurves; 2],
    scale: [[f64; 2]; 2],
    fy: [f64; 2],
    hints: &mut Hints,
) -> (f64, Axle) {
    hints.evaluations += 1;
    // The bounds need only the scaled peaks (`d k`, 0 for a curve that
    // `scaled` drops); the scaled curves are built for the axle searched.
    let range = pair(|i| {
        let d = pair(|j| match curves[i].0[j] {
            Some(c) if scale[i][j] > 0.0 => c.d * scale[i][j],
            _ => 0.0,
        });
        let (lo, hi) = peak_bounds(d);
        (lo - fy[i], hi - fy[i])
    });
    // A function rather than a closure: the closure stayed out of line.
    #[inline(always)]
    fn exact(curves: &AxleCurves, k: [f64; 2], fy: f64, i: usize, hints: &mut Hints) -> f64 {
        let cap = if k == [1.0, 1.0] {
            hints.capacity(i, curves)
        } else {
            hints.capacity(i, &curves.scaled(k))
        };
        cap.force_n - fy
    }
    let exact = |i: usize, hints: &mut Hints| exact(curves[i], scale[i], fy[i], i, hints);
    let (mf, mr) = if range[0].1 < range[1].0 {
        (exact(0, hints), f64::INFINITY)
    } else if range[1].1 < range[0].0 {
        (f64::INFINITY, exact(1, hints))
    } else {
        (exact(0, hints), exact(1, hints))
    };
    if mf <= mr {
        (mf, Axle::Front)
    } else {
        (mr, Axle::Rear)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::car::{CarSpec, EMBEDDED_CARS};

    /// At a cornering limit (the highest speed coasting holds) the
    /// margin at coasting is rounding, and braking or drive moves load onto
    /// the axle that binds, so the feasible accelerations can be an interval
    /// off coasting. Its edge must not depend on where the search starts:
    /// the warm starts of a lap's neighbouring stations, a start at coasting
    /// itself and a cold search all agree, and the edge is the end of the
    /// interval (the margin is negative just beyond it). Before the edges
    /// were checked, a start next to coasting could end at the interval's
    /// near end, and a lap moved by up to 2.6e-4 of its time when a
    /// tolerance changed (roadster, autocross, 2 m).
    #[test]
    fn edges_at_a_cornering_limit_do_not_depend_on_the_start() {
        let mut islands = 0;
        for (name, _) in EMBEDDED_CARS {
            let car = CarSpec::embedded(name).unwrap().build().unwrap();
            let m = VehicleModel::new(&car);
            for radius_m in [12.0, 25.0, 50.0, 100.0, 200.0] {
                let cond = Conditions::flat(1.0 / radius_m);
                let (v, _) = m.corner_speed(&cond, 120.0, None, &mut Hints::default());
                let ay = v * v * cond.curvature_per_m;
                let st = m.stage(v, ay, &cond);
                let coast = -st.resistance_n / st.meff_kg;
                let span = m.accel_bound(v, cond.grip);
                let cold_b = m.braking_edge(v, ay, &cond, &mut Hints::default()).ax;
                let cold_t = m.traction_edge(v, ay, &cond, &mut Hints::default()).ax;
                if coast - cold_b > 0.05 * span || cold_t - coast > 0.05 * span {
                    islands += 1;
                }
                for (start, slope) in [
                    (coast - 1e-9, st.meff_kg),
                    (coast - 1e-9, -st.meff_kg),
                    (coast - 1e-3, st.meff_kg),
                    (coast - 0.3 * span, st.meff_kg),
                    (cold_b + 0.5, 0.3 * st.meff_kg),
                ] {
                    let mut h = Hints {
                        braking: Some((start, slope)),
                        ..Hints::default()
                    };
                    let b = m.braking_edge(v, ay, &cond, &mut h).ax;
                    assert!(
                        (b - cold_b).abs() <= 1e-4,
                        "{name} R {radius_m} m: braking edge {b} from {start}, {cold_b} cold"
                    );
                    let mut h = Hints {
                        traction: Some((2.0 * coast - start, -slope)),
                        ..Hints::default()
                    };
                    let t = m.traction_edge(v, ay, &cond, &mut h).ax;
                    assert!(
                        (t - cold_t).abs() <= 1e-4,
                        "{name} R {radius_m} m: traction edge {t} from {}, {cold_t} cold",
                        2.0 * coast - start
                    );
                }
                // Beyond the braking edge the margin is negative; at it, not.
                let mut h = Hints::default();
                if cold_b > coast - span + 1e-3 {
                    assert!(m.braking_margin(&st, cold_b - 1e-3, &mut h).0 < 0.0);
                }
                assert!(m.braking_margin(&st, cold_b, &mut h).0 >= -1e-6 * st.meff_kg);
            }
        }
        // The case this test is about occurs among the cars and radii.
        assert!(islands > 0, "no edge off coasting at a cornering limit");
    }
}
