//! The time loop: a plan, a car and its options in, a time history and
//! its metrics out.
//!
//! Each step of `h` (1 ms by default): the controllers sample the state
//! when their period is due (every 10 ms); the model is evaluated at the
//! step's start (that evaluation is the recorded sample); then one CNAB2
//! step ([`super::state::cnab2_step`], which needs no other evaluation),
//! or, where it restarts or with [`super::Integrator::Rk4`], one RK4 step
//! (the evaluation is its first stage), or `n` RK4 steps of `h/n` when the
//! wheel-spin mode is too fast for `h` (`h lambda > 2`, see
//! [`super::two_track::wheel_mode_rate`]). The run ends at the plan's
//! duration or earlier when the car spins (|beta| > 45 deg, or a yaw rate
//! above 5 rad/s), stops, leaves the path, passes the course end or the
//! state stops being finite.

use super::control::{CONTROL_PERIOD_S, Controller, Held};
#[cfg(target_arch = "x86_64")]
use super::lanes::Avx2;
use super::lanes::{Four, Lanes, Portable};
use super::manoeuvre::{Manoeuvre, Plan, Start, SteerSource};
use super::metrics::Metrics;
use super::params::Params;
use super::state::{State, cnab2_step, rk4_step};
use super::{
    Eval, Inputs, Integrator, MIN_SPEED_MPS, ModelKind, Trig, driver, reference, single_track,
    two_track,
};
use crate::InputError;

/// One recorded instant: the channels the metrics, the summary and the
/// trainer's screen read (one per step of every run). The per-tyre
/// channels are in [`Detail`], recorded only when asked for.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    pub t_s: f64,
    pub x_m: f64,
    pub y_m: f64,
    pub psi_rad: f64,
    /// Road-wheel steer [rad].
    pub steer_rad: f64,
    pub vx_mps: f64,
    pub vy_mps: f64,
    pub beta_rad: f64,
    pub yaw_rate_rad_s: f64,
    /// The reference car's yaw rate, bounded by the friction limit [rad/s].
    pub yaw_rate_ref_rad_s: f64,
    pub ax_mps2: f64,
    pub ay_mps2: f64,
    pub alpha_axle_rad: [f64; 2],
    /// Deviation from the plan's path [m].
    pub path_deviation_m: f64,
    /// Where the reference car is [m].
    pub ref_x_m: f64,
    pub ref_y_m: f64,
    pub tyre_power_w: f64,
    pub esp_active: bool,
}

/// The rest of a recorded instant (per tyre FL, FR, RL, RR; the drive,
/// the energies), for the channels CSV and the energy checks: recorded by
/// [`run_plan_detailed`] only, since a run's metrics do not read it and
/// writing it at every step would cost more than the metrics themselves.
/// The model computes these at every step either way; only the copy is saved.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Detail {
    pub alpha_rad: [f64; 4],
    pub kappa: [f64; 4],
    pub fz_n: [f64; 4],
    pub fx_n: [f64; 4],
    pub fy_n: [f64; 4],
    pub brake_nm: [f64; 4],
    pub drive_n: f64,
    pub drive_front_share: f64,
    /// Distance along the plan's path [m].
    pub path_s_m: f64,
    pub resistance_power_w: f64,
    /// Kinetic energy of the body and the wheels [J].
    pub energy_j: f64,
    pub roll_deg: f64,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Outcome {
    /// The plan's duration or the course end was reached.
    Completed,
    /// The car spun (|beta| > 45 deg or yaw rate > 5 rad/s).
    Spun,
    /// The speed fell below [`MIN_SPEED_MPS`].
    Stopped,
    /// The car left the path by more than the plan allows.
    LeftPath,
    /// The state stopped being finite.
    Diverged,
}

impl Outcome {
    pub fn as_str(&self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::Spun => "spun",
            Outcome::Stopped => "stopped",
            Outcome::LeftPath => "left-path",
            Outcome::Diverged => "diverged",
        }
    }
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct Run {
    pub plan: Plan,
    pub samples: Vec<Sample>,
    /// One per sample from [`run_plan_detailed`], empty otherwise.
    pub detail: Vec<Detail>,
    pub outcome: Outcome,
    pub metrics: Metrics,
    pub step_s: f64,
    /// Steps that were subdivided for the wheel-spin mode.
    pub substepped_steps: usize,
}

/// Simulate manoeuvre `m` on the car of `p`.
pub fn simulate(p: &Params, m: &Manoeuvre) -> Result<Run, InputError> {
    let plan = Plan::new(p, m)?;
    Ok(run_plan(p, &plan))
}

/// [`simulate`] with the per-tyre [`Detail`] of every sample.
pub fn simulate_detailed(p: &Params, m: &Manoeuvre) -> Result<Run, InputError> {
    let plan = Plan::new(p, m)?;
    Ok(run_plan_detailed(p, &plan))
}

/// Sine and cosine of an angle from those of a nearby angle: within
/// 0.01 rad the rotation by the difference `d` uses its Taylor series to
/// `d^6` (the next term is below 2e-18), otherwise both are computed and
/// remembered. The steer and heading move little within a step, so the
/// four RK4 stages need one `sin_cos` each instead of four.
#[derive(Debug)]
pub struct SinCosCache(std::cell::Cell<(f64, f64, f64)>);

impl Default for SinCosCache {
    /// Remembering angle 0: sine 0, cosine 1.
    fn default() -> Self {
        SinCosCache(std::cell::Cell::new((0.0, 0.0, 1.0)))
    }
}

impl SinCosCache {
    /// `(sin a, cos a)`.
    #[inline(always)]
    pub fn sin_cos(&self, a: f64) -> (f64, f64) {
        let (a0, s0, c0) = self.0.get();
        let d = a - a0;
        if d.abs() < 0.01 {
            // Multiplications by the reciprocals (a division each would
            // cost more than the rest of the rotation).
            let d2 = d * d;
            let sd = d
                * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0) * (1.0 - d2 * (1.0 / 42.0))));
            let cd = 1.0 - d2 * 0.5 * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0)));
            (s0 * cd + c0 * sd, c0 * cd - s0 * sd)
        } else {
            self.refresh(a)
        }
    }

    /// Compute and remember `(sin a, cos a)`: marked cold (taken about
    /// every other step by a 1 Hz phase), but inlined into the time loop,
    /// where a call would make every live vector register be saved
    /// around it.
    #[cold]
    #[inline(always)]
    fn refresh(&self, a: f64) -> (f64, f64) {
        let (s, c) = crate::vehicle::fastmath::sin_cos(a);
        self.0.set((a, s, c));
        (s, c)
    }
}

impl super::manoeuvre::Sine for SinCosCache {
    #[inline(always)]
    fn sin(&self, x: f64) -> f64 {
        self.sin_cos(x).0
    }
}

/// Three [`SinCosCache`]s in the lanes of one vector (the fourth lane
/// idle at angle 0): each lane remembers its own angle and takes the
/// same branch on its own difference as a cache of its own would, so the
/// results are those of three caches to the bit (tested), for one
/// rotation of four lanes instead of three scalar ones.
#[derive(Debug)]
pub struct SinCosCache3(std::cell::Cell<[[f64; 4]; 3]>);

impl Default for SinCosCache3 {
    /// Remembering angle 0 in every lane.
    fn default() -> Self {
        SinCosCache3(std::cell::Cell::new([[0.0; 4], [0.0; 4], [1.0; 4]]))
    }
}

impl SinCosCache3 {
    /// `(sin a_i, cos a_i)` for the three angles.
    #[inline(always)]
    pub fn sin_cos(&self, a: [f64; 3]) -> [(f64, f64); 3] {
        self.sin_cos_with(Portable, a)
    }

    /// [`SinCosCache3::sin_cos`] with the rotation in the lanes of `l`
    /// (the same operations per lane for any backend).
    #[inline(always)]
    pub fn sin_cos_with<L: Lanes>(&self, l: L, a: [f64; 3]) -> [(f64, f64); 3] {
        let [a0, s0, c0] = self.0.get();
        let a = [a[0], a[1], a[2], 0.0];
        let dv = l.load(a) - l.load(a0);
        let d2 = dv * dv;
        let one = l.splat(1.0);
        let k = |x: f64| l.splat(x);
        let sd = dv
            * (one - d2 * k(1.0 / 6.0) * (one - d2 * k(1.0 / 20.0) * (one - d2 * k(1.0 / 42.0))));
        let cd = one - d2 * k(0.5) * (one - d2 * k(1.0 / 12.0) * (one - d2 * k(1.0 / 30.0)));
        let (sv, cv) = (l.load(s0), l.load(c0));
        let (mut s, mut c, d) = (
            (sv * cd + cv * sd).to_array(),
            (cv * cd - sv * sd).to_array(),
            dv.to_array(),
        );
        let near = |x: f64| x.abs() < 0.01;
        if !(near(d[0]) && near(d[1]) && near(d[2])) {
            let (mut a0, mut s0, mut c0) = (a0, s0, c0);
            for i in 0..3 {
                if !near(d[i]) {
                    (s[i], c[i]) = crate::vehicle::fastmath::sin_cos(a[i]);
                    (a0[i], s0[i], c0[i]) = (a[i], s[i], c[i]);
                }
            }
            self.0.set([a0, s0, c0]);
        }
        [(s[0], c[0]), (s[1], c[1]), (s[2], c[2])]
    }
}

/// The model evaluated at `(t, s)` with the controllers' held outputs.
struct Evaluator<'a, L: Lanes> {
    p: &'a Params,
    /// The backend of the two-track model's per-wheel lanes.
    lanes: L,
    plan: &'a Plan,
    /// Of the road-wheel steer, the heading and the reference car's heading.
    trig: SinCosCache3,
    /// Of an open-loop sine's phase.
    phase: SinCosCache,
}

impl<L: Lanes> Evaluator<'_, L> {
    /// Inputs at `(t, s)`, and the derivatives of the speed integrator and
    /// the driver's steer.
    #[inline(always)]
    fn inputs(&self, t: f64, s: &State, held: &Held) -> (Inputs, f64, f64) {
        let (p, plan) = (self.p, self.plan);
        let (steer, steer_rate) = match &plan.steer {
            SteerSource::Open(profile) => (profile.at_by(t, &self.phase), 0.0),
            SteerSource::Driver {
                driver,
                freeze_at_s,
            } => {
                let frozen = freeze_at_s.is_some_and(|f| t >= f);
                let rate = if frozen {
                    0.0
                } else {
                    driver.steer_rate(p, s, &plan.path)
                };
                (s.steer_d, rate)
            }
        };
        let throttle_closed = plan.throttle_off_at_s.is_some_and(|t0| t >= t0);
        let (drive, dint) = if throttle_closed {
            (0.0, 0.0)
        } else {
            let (f, dint) = driver::speed_hold(p, s, plan.speed_mps + plan.accel_mps2 * t);
            // The integral rests while the engine is held back.
            let dint = if held.drive_scale < 1.0 { 0.0 } else { dint };
            (f * held.drive_scale, dint)
        };
        let (brake_n, brake_front) = match &plan.brake {
            Some(b) => (b.at(t), b.front),
            None => (0.0, p.brake_front_default),
        };
        let u = Inputs {
            steer_rad: steer,
            drive_n: drive,
            drive_front_share: held.drive_front_share,
            brake_n,
            brake_front,
            esp_nm: held.esp_nm,
        };
        (u, dint, steer_rate)
    }

    /// The derivative at `(t, s)`, with the outputs and inputs when
    /// `OUTPUTS` (all of them with `FULL`, see [`two_track::derivative_with`]).
    #[inline(always)]
    fn eval<const OUTPUTS: bool, const FULL: bool>(
        &self,
        t: f64,
        s: &State,
        held: &Held,
        out: &mut Eval,
    ) -> (State, Inputs) {
        let (u, dint, steer_rate) = self.inputs(t, s, held);
        let [steer, heading, ref_heading] = self
            .trig
            .sin_cos_with(self.lanes, [u.steer_rad, s.psi, s.ref_psi]);
        let trig = Trig { steer, heading };
        let mut ds = match self.p.options.model {
            ModelKind::SingleTrack => {
                let (ds, e) = single_track::derivative_with(self.p, s, &u, &trig);
                if OUTPUTS {
                    *out = e;
                }
                ds
            }
            ModelKind::TwoTrack => two_track::derivative_with::<OUTPUTS, FULL, L>(
                self.p, s, &u, &trig, out, self.lanes,
            ),
        };
        ds.speed_int = dint;
        ds.steer_d = steer_rate;
        reference::derivative(self.p, s, u.steer_rad, ref_heading, &mut ds);
        (ds, u)
    }

    /// The derivative alone (RK4's inner stages).
    #[inline]
    fn deriv(&self, t: f64, s: &State, held: &Held) -> State {
        let mut unused = Eval::default();
        self.eval::<false, false>(t, s, held, &mut unused).0
    }
}
/// The initial state of `plan`: straight ahead or in the linear steady
/// state on its circle, wheels rolling freely, the reference car alongside.
pub fn initial_state(p: &Params, plan: &Plan) -> State {
    let v = plan.speed_mps;
    let mut s = State {
        vx: v,
        ..Default::default()
    };
    if let (Start::OnCircle, Some(r)) = (plan.start, plan.radius_m) {
        let steer = p.linear_steer_for_ay(v, v * v / r);
        let (vy, yaw) = reference::steady_state(p, v, steer);
        s.vy = vy;
        s.vx = (v * v - vy * vy).max(0.0).sqrt();
        s.r = yaw;
        s.psi = -s.beta();
        s.steer_d = steer;
        s.ay_f = v * v / r;
        s.ref_vy = vy;
        s.ref_r = yaw;
        s.ref_psi = s.psi;
    } else if let Start::Straight { x_m } = plan.start {
        s.x = x_m;
        s.ref_x = x_m;
    }
    if let SteerSource::Open(profile) = &plan.steer {
        s.steer_d = profile.at(0.0);
    }
    for i in 0..4 {
        let xi = p.wheel_x_m[i];
        let yi = p.wheel_y_m[i];
        let steer = super::two_track::wheel_steer(p, s.steer_d)[i];
        let u = (s.vx - s.r * yi) * steer.cos() + (s.vy + s.r * xi) * steer.sin();
        s.omega[i] = u / p.radius_m[i / 2];
    }
    s
}

/// Kinetic energy `m (v_x^2 + v_y^2)/2 + I_z r^2/2 (+ sum I_w w^2/2)` [J].
pub fn kinetic_energy(p: &Params, s: &State) -> f64 {
    let body =
        0.5 * p.vm.mass_kg * (s.vx * s.vx + s.vy * s.vy) + 0.5 * p.yaw_inertia_kg_m2 * s.r * s.r;
    if p.options.model == ModelKind::TwoTrack {
        body + (0..4)
            .map(|i| 0.5 * p.wheel_inertia_kg_m2[i / 2] * s.omega[i] * s.omega[i])
            .sum::<f64>()
    } else {
        body
    }
}

/// Fastest limited-slip clutch rate the CNAB2 step takes explicitly:
/// `h lambda` within half of Adams-Bashforth 2's interval; beyond it (high
/// drive torque at a low step rate) the step falls back to RK4.
const CNAB2_MAX_H_LSD: f64 = 0.5;
/// Tyre stiffness rate beyond which the trapezoidal wheel-spin step would
/// ring (its factor `(1 - h lambda/2)/(1 + h lambda/2)` near -1): RK4 with
/// substeps instead. Reached only below walking pace at 1 ms.
const CNAB2_MAX_H_TYRE: f64 = 8.0;

/// Run a resolved plan.
///
/// With [`Integrator::Cnab2`] (the default) a step costs the one
/// evaluation its sample records ([`cnab2_step`]); a step restarts with
/// RK4 (which needs no history) at the start, after a controller sample
/// that changed the held outputs, where the throttle closes or the
/// steering wheel is frozen (an input that jumps would otherwise be
/// extrapolated across), and where the wheel modes are too fast for the
/// step.
///
/// On an x86-64 CPU with AVX2 the loop runs in a copy compiled for it
/// ([`run_plan_avx2`]), with the two-track model's per-wheel arithmetic
/// in explicit four-lane vectors ([`super::lanes::Avx2`]: one register
/// per four-wheel quantity) and the metrics compiled into it. The
/// arithmetic is the same IEEE operations in the same order (no fused
/// multiply-adds: Rust never contracts `a * b + c`, and the lanes do
/// per lane what the portable code does), so both copies give the same
/// bits; only the instruction count differs.
pub fn run_plan(p: &Params, plan: &Plan) -> Run {
    run_plan_dispatch::<false>(p, plan)
}

/// [`run_plan`] recording the [`Detail`] of every sample as well (the
/// same run: the same steps, samples and metrics).
pub fn run_plan_detailed(p: &Params, plan: &Plan) -> Run {
    run_plan_dispatch::<true>(p, plan)
}

/// A run without controllers or detail reads only the lean outputs of
/// each evaluation (`FULL = false`): the loop is compiled for that case
/// apart, with the controllers' branch and the other outputs left out.
fn run_plan_dispatch<const DETAIL: bool>(p: &Params, plan: &Plan) -> Run {
    if !DETAIL && plan.control == super::Control::None {
        run_plan_vector::<false, false>(p, plan)
    } else {
        run_plan_vector::<DETAIL, true>(p, plan)
    }
}

fn run_plan_vector<const DETAIL: bool, const FULL: bool>(p: &Params, plan: &Plan) -> Run {
    #[cfg(target_arch = "x86_64")]
    if let Some(lanes) = Avx2::detect() {
        // SAFETY: the CPU has AVX2 (`detect` checked it), the one
        // requirement of calling a `target_feature(enable = "avx2")` function.
        return unsafe { run_plan_avx2::<DETAIL, FULL>(p, plan, lanes) };
    }
    run_plan_body::<DETAIL, FULL, Portable>(p, plan, Portable)
}

/// [`run_plan_body`] compiled with AVX2; the hot callees are
/// `inline(always)` so that they are compiled into it with the feature.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn run_plan_avx2<const DETAIL: bool, const FULL: bool>(
    p: &Params,
    plan: &Plan,
    lanes: Avx2,
) -> Run {
    run_plan_body::<DETAIL, FULL, Avx2>(p, plan, lanes)
}

/// The time loop itself (see [`run_plan`]); `FULL` is false only for a
/// run without controllers or detail (see [`run_plan_dispatch`]).
#[inline(always)]
fn run_plan_body<const DETAIL: bool, const FULL: bool, L: Lanes>(
    p: &Params,
    plan: &Plan,
    lanes: L,
) -> Run {
    let h = p.options.step_s;
    let ev = Evaluator {
        p,
        lanes,
        plan,
        trig: SinCosCache3::default(),
        phase: SinCosCache::default(),
    };
    let mut ctrl = Controller::new(p, plan.control);
    let mut s = initial_state(p, plan);
    let n = (plan.duration_s / h).round().max(1.0) as usize;
    let mut samples = Vec::with_capacity(n + 1);
    let mut detail = Vec::with_capacity(if DETAIL { n + 1 } else { 0 });
    let mut next_ctrl = 0.0;
    let mut outcome = Outcome::Completed;
    let mut substepped = 0;
    let multistep = p.options.integrator == Integrator::Cnab2;
    // The previous step's derivative and wheel spins (CNAB2's history).
    let mut history: Option<(State, [f64; 4])> = None;
    let mut regime = input_regime(plan, 0.0);
    // Without a throttle lift or a freeze the regime never changes: the
    // test per step is skipped.
    let switches = plan.throttle_off_at_s.is_some()
        || matches!(
            plan.steer,
            SteerSource::Driver {
                freeze_at_s: Some(_),
                ..
            }
        );
    // The step's evaluation, written in place (no copies of the outputs).
    let mut e = Eval::default();
    for k in 0..=n {
        let t = k as f64 * h;
        let (mut k1, mut u) = ev.eval::<true, FULL>(t, &s, &ctrl.held, &mut e);
        if FULL && plan.control != super::Control::None && t >= next_ctrl - 1e-9 {
            let before = ctrl.held;
            ctrl.update(p, &s, &e);
            next_ctrl += CONTROL_PERIOD_S;
            if ctrl.held != before {
                (k1, u) = ev.eval::<true, FULL>(t, &s, &ctrl.held, &mut e);
                history = None;
            }
        }
        if switches {
            let now = input_regime(plan, t);
            if now != regime {
                regime = now;
                history = None;
            }
        }
        samples.push(sample(p, plan, t, &s, &e, &u, ctrl.held.esp_braking));
        if DETAIL {
            detail.push(sample_detail(p, plan, &s, &e, &u));
        }
        if let Some(o) = stop(p, plan, &s, samples.last().expect("pushed")) {
            outcome = o;
            break;
        }
        if k == n {
            break;
        }
        let (rates, lsd) = two_track::wheel_rates_with(p, &s, &u, &e, lanes);
        let fast = h * lsd > CNAB2_MAX_H_LSD || rates.iter().any(|&l| h * l > CNAB2_MAX_H_TYRE);
        let omega = s.omega;
        match &history {
            Some((f_prev, omega_prev)) if multistep && !fast => {
                s = cnab2_step(&s, &k1, f_prev, omega_prev, &rates, h);
            }
            _ => {
                let held = ctrl.held;
                let lambda = two_track::wheel_mode_rate(p, &s, &u, &e);
                let sub = ((h * lambda / 2.0).ceil() as usize).clamp(1, 64);
                if sub == 1 {
                    s = rk4_step(t, &s, &k1, h, |t, x| ev.deriv(t, x, &held));
                } else {
                    substepped += 1;
                    let hs = h / sub as f64;
                    for j in 0..sub {
                        let tj = t + j as f64 * hs;
                        let kj = if j == 0 { k1 } else { ev.deriv(tj, &s, &held) };
                        s = rk4_step(tj, &s, &kj, hs, |t, x| ev.deriv(t, x, &held));
                        clamp_wheels(&mut s);
                    }
                }
            }
        }
        if multistep {
            history = Some((k1, omega));
        }
        clamp_wheels(&mut s);
    }
    let metrics = super::metrics::compute_inline(lanes, p, plan, &samples);
    Run {
        plan: plan.clone(),
        samples,
        detail,
        outcome,
        metrics,
        step_s: h,
        substepped_steps: substepped,
    }
}

/// The inputs' discrete regime at `t`: whether the throttle is closed and
/// whether the driver's steering wheel is frozen (each switches a term of
/// the derivative off at once).
fn input_regime(plan: &Plan, t: f64) -> (bool, bool) {
    let closed = plan.throttle_off_at_s.is_some_and(|t0| t >= t0);
    let frozen = match &plan.steer {
        SteerSource::Driver { freeze_at_s, .. } => freeze_at_s.is_some_and(|f| t >= f),
        SteerSource::Open(_) => false,
    };
    (closed, frozen)
}

/// Wheels do not spin backwards under a brake.
#[inline]
fn clamp_wheels(s: &mut State) {
    for w in s.omega.iter_mut() {
        *w = w.max(0.0);
    }
}

fn stop(p: &Params, plan: &Plan, s: &State, last: &Sample) -> Option<Outcome> {
    if !s.is_finite() {
        return Some(Outcome::Diverged);
    }
    if last.beta_rad.abs() > 45f64.to_radians() || s.r.abs() > 5.0 {
        return Some(Outcome::Spun);
    }
    if s.vx < MIN_SPEED_MPS {
        return Some(Outcome::Stopped);
    }
    if plan
        .max_deviation_m
        .is_some_and(|d| last.path_deviation_m.abs() > d)
    {
        return Some(Outcome::LeftPath);
    }
    if plan.end_x_m.is_some_and(|x| s.x > x) {
        return Some(Outcome::Completed);
    }
    let _ = p;
    None
}

#[inline(always)]
fn sample(
    p: &Params,
    plan: &Plan,
    t: f64,
    s: &State,
    e: &Eval,
    u: &Inputs,
    esp_active: bool,
) -> Sample {
    let at = plan.path.locate(s.x, s.y, s.psi);
    Sample {
        t_s: t,
        x_m: s.x,
        y_m: s.y,
        psi_rad: s.psi,
        steer_rad: u.steer_rad,
        vx_mps: s.vx,
        vy_mps: s.vy,
        beta_rad: s.beta(),
        yaw_rate_rad_s: s.r,
        yaw_rate_ref_rad_s: reference::bounded_yaw_rate(p, s),
        ax_mps2: e.ax_mps2,
        ay_mps2: e.ay_mps2,
        alpha_axle_rad: e.alpha_axle_rad,
        path_deviation_m: at.deviation_m,
        ref_x_m: s.ref_x,
        ref_y_m: s.ref_y,
        tyre_power_w: e.tyre_power_w,
        esp_active,
    }
}

fn sample_detail(p: &Params, plan: &Plan, s: &State, e: &Eval, u: &Inputs) -> Detail {
    Detail {
        alpha_rad: e.alpha_rad,
        kappa: e.kappa,
        fz_n: e.fz_n,
        fx_n: e.fx_n,
        fy_n: e.fy_n,
        brake_nm: e.brake_nm,
        drive_n: u.drive_n,
        drive_front_share: u.drive_front_share,
        path_s_m: plan.path.locate(s.x, s.y, s.psi).s_m,
        resistance_power_w: e.resistance_power_w,
        energy_j: kinetic_energy(p, s),
        roll_deg: e.roll_deg,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX2 copy of the loop and the portable one give the same bits.
    #[test]
    fn the_vector_copy_of_the_loop_gives_the_portable_results() {
        use super::super::{Control, Kind, ModelOptions};
        #[cfg(target_arch = "x86_64")]
        let vector = std::arch::is_x86_feature_detected!("avx2");
        #[cfg(not(target_arch = "x86_64"))]
        let vector = false;
        if !vector {
            eprintln!(
                "no AVX2 here: both copies are the portable one (only lean = detailed is checked)"
            );
        }
        let car = crate::car::CarSpec::default_car().build().unwrap();
        let p = Params::new(&car, ModelOptions::default());
        for (kind, control) in [
            (Kind::Sine, Control::None),
            (Kind::DoubleLaneChange, Control::Esp),
            (Kind::BrakeInTurn, Control::None),
        ] {
            let mut m = Manoeuvre::new(kind, 100.0 / 3.6);
            m.control = control;
            m.duration_s = Some(3.0);
            let plan = Plan::new(&p, &m).unwrap();
            let (a, b) = (
                run_plan_detailed(&p, &plan),
                run_plan_body::<true, true, Portable>(&p, &plan, Portable),
            );
            assert!(a.samples.len() > 1000, "{kind:?}");
            assert_eq!(a.samples.len(), b.samples.len(), "{kind:?}");
            for (x, y) in a.samples.iter().zip(&b.samples) {
                assert_eq!(format!("{x:?}"), format!("{y:?}"), "{kind:?}");
            }
            assert_eq!(a.detail.len(), a.samples.len());
            for (x, y) in a.detail.iter().zip(&b.detail) {
                // Bitwise (NaN slip ratios compare by their bits).
                assert_eq!(format!("{x:?}"), format!("{y:?}"), "{kind:?}");
            }
            // The lean run is the same run.
            let lean = run_plan(&p, &plan);
            assert!(lean.detail.is_empty());
            assert_eq!(format!("{:?}", lean.samples), format!("{:?}", a.samples));
            assert_eq!(
                format!("{:?}", a.metrics),
                format!("{:?}", b.metrics),
                "{kind:?}"
            );
        }
    }

    /// The three-lane cache gives three scalar caches' results to the bit,
    /// through small steps, jumps and NaN, in either backend's lanes.
    #[test]
    fn the_three_lane_cache_is_three_caches() {
        let lanes = SinCosCache3::default();
        #[cfg(target_arch = "x86_64")]
        let vector = (SinCosCache3::default(), Avx2::detect());
        let single = [(); 3].map(|_| SinCosCache::default());
        let mut a = [0.0f64, 1.0, -2.0];
        for k in 0..20_000 {
            let kf = k as f64;
            a[0] += 0.004 * (0.01 * kf).sin();
            a[1] += if k % 997 == 0 { 0.5 } else { 0.0031 };
            a[2] = -2.0 + 0.3 * (0.002 * kf).sin() + if k % 1500 < 3 { 0.02 } else { 0.0 };
            let x = if k == 5000 { [f64::NAN, a[1], a[2]] } else { a };
            let got = lanes.sin_cos(x);
            #[cfg(target_arch = "x86_64")]
            if let (cache, Some(v)) = &vector {
                let bits = |r: [(f64, f64); 3]| r.map(|(s, c)| (s.to_bits(), c.to_bits()));
                assert_eq!(
                    bits(cache.sin_cos_with(*v, x)),
                    bits(got),
                    "AVX2 at step {k}"
                );
            }
            for i in 0..3 {
                let want = single[i].sin_cos(x[i]);
                assert_eq!(
                    (got[i].0.to_bits(), got[i].1.to_bits()),
                    (want.0.to_bits(), want.1.to_bits()),
                    "lane {i} at step {k}"
                );
            }
        }
    }

    #[test]
    fn the_sin_cos_cache_agrees_with_sin_cos() {
        let c = SinCosCache::default();
        let mut a: f64 = -0.3;
        while a < 7.0 {
            let (s, k) = c.sin_cos(a);
            assert!(
                (s - a.sin()).abs() < 1e-15 && (k - a.cos()).abs() < 1e-15,
                "{a}"
            );
            a += 0.0037;
        }
        // Steps that use the whole radius, both directions.
        for step in [0.0071, 0.0099, -0.0093] {
            let mut a: f64 = 1.3;
            for _ in 0..2000 {
                let (s, k) = c.sin_cos(a);
                assert!(
                    (s - a.sin()).abs() < 1e-15 && (k - a.cos()).abs() < 1e-15,
                    "{a}"
                );
                a += step;
            }
        }
    }
}
