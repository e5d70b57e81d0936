//! The quasi-steady lap solver: a forward pass (traction and power
//! limited, capped by the cornering limit) and a backward pass (braking
//! limited) with the full vehicle model at every station, producing a
//! [`Lap`].
//!
//! Method (Brayshaw & Harrison 2005; TUM laptime-simulation; OpenLAP):
//! 1. forward: `v_{i+1}^2 = v_i^2 + 2 a_max ds` with `a_max` the lesser of
//!    the engine's and the tyres' limit given the lateral acceleration
//!    (Heun's method over the step, never beyond the limit at the segment's
//!    start), capped by the cornering limit: the highest speed at which the
//!    car can hold the station's curvature coasting, `v^2 |kappa| <=
//!    ay_max(v)`. The cap is solved for (root finding on speed) only where
//!    the forward speed is not feasible there;
//! 2. backward likewise with the braking limit, never above the forward
//!    speed; where the backward speed already exceeds the forward speed of
//!    the station before, braking cannot lower it and the search is skipped;
//! 3. a closed circuit is periodic (both passes go round until they meet
//!    their own first-lap values); an open course starts at its start speed
//!    and may finish at any speed.
//!
//! A car whose acceleration changes a lot with speed (a very light car with
//! drag and downforce) takes sub-steps so that the explicit step stays
//! stable (see [`Simulator::substeps`]).

pub mod channels;
mod course;
pub mod lap;

pub use course::{Course, CourseCache};

pub use lap::{
    Corner, Direction, Handling, Lap, LapSource, Limit, PhaseBalance, Sample,
    normalised_balance_deg,
};

use crate::Error;
use crate::car::Car;
use crate::track::Track;
use crate::vehicle::{Axle, Conditions, Edge, Envelope, Hints, VehicleModel};

/// How the solver evaluates the vehicle model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SolveMode {
    /// Evaluate the full model at every station (the default).
    #[default]
    Exact,
    /// Interpolate a g-g-V envelope tabulated from the full model once per
    /// car, for many laps of one car on different tracks.
    Envelope,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimOptions {
    /// Station spacing [m].
    pub step_m: f64,
    pub mode: SolveMode,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            step_m: 5.0,
            mode: SolveMode::Exact,
        }
    }
}

/// What one solve cost: full-model (stage 3) evaluations and stations.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SolveStats {
    pub stations: usize,
    pub evaluations: u64,
}

impl SolveStats {
    pub fn evaluations_per_station(&self) -> f64 {
        self.evaluations as f64 / self.stations.max(1) as f64
    }
}

/// A car ready to drive laps: its model and (in envelope mode) its g-g-V
/// envelope, built once and reused for any number of tracks.
#[derive(Debug, Clone)]
pub struct Simulator {
    pub model: VehicleModel,
    pub envelope: Option<Envelope>,
    car_name: String,
    mode: SolveMode,
    top_speed_mps: f64,
}

/// Largest `2 |da/d(v^2)| ds` of one (sub-)step: an explicit step is
/// stable and accurate only while the acceleration changes little with the
/// speed over it, which fails for a car of a few kilograms whose drag and
/// downforce act on a tiny mass. See [`Simulator::substeps`].
const SUBSTEP_CHANGE: f64 = 0.2;
const MAX_SUBSTEPS: u32 = 512;

/// Tyre force [in g of the car's weight] below which a station's
/// longitudinal need counts as none, so that rounding at the coasting limit
/// (need and braking capacity both ~0) does not read as full brake.
const NEED_TOL_G: f64 = 1e-6;

/// Most laps a periodic pass goes round before it must repeat itself.
const PERIODIC_LAPS: usize = 10;

/// Limits at one road state.
trait LimitSource {
    /// Highest speed at which `cond` can be taken coasting, and what limits it.
    fn corner_speed(&self, cond: &Conditions, guess: Option<f64>, h: &mut Hints) -> (f64, Limit);
    /// Whether `v` can be held through `cond` coasting.
    fn coast_ok(&self, v: f64, cond: &Conditions, h: &mut Hints) -> bool;
    /// Highest road acceleration at `v` (engine and tyres).
    fn accel(&self, v: f64, cond: &Conditions, h: &mut Hints) -> (f64, Limit);
    /// Most negative road acceleration at `v` (braking).
    fn decel(&self, v: f64, cond: &Conditions, h: &mut Hints) -> (f64, Limit);
}

fn axle_limit(a: Axle) -> Limit {
    match a {
        Axle::Front => Limit::Front,
        Axle::Rear => Limit::Rear,
    }
}

fn braking_limit(a: Option<Axle>) -> Limit {
    match a {
        Some(Axle::Front) => Limit::BrakingFront,
        Some(Axle::Rear) => Limit::BrakingRear,
        None => Limit::Braking,
    }
}

/// The engine's limit: top speed when it cannot beat the resistance.
fn power_limit(power: f64) -> Limit {
    if power <= 0.02 {
        Limit::TopSpeed
    } else {
        Limit::Power
    }
}

struct Exact<'a> {
    model: &'a VehicleModel,
    top: f64,
}

impl LimitSource for Exact<'_> {
    fn corner_speed(&self, cond: &Conditions, guess: Option<f64>, h: &mut Hints) -> (f64, Limit) {
        if cond.curvature_per_m == 0.0 && cond.banking_rad == 0.0 {
            return (self.top, Limit::TopSpeed);
        }
        match self.model.corner_speed(cond, self.top, guess, h) {
            (v, Some(a)) => (v, axle_limit(a)),
            (v, None) => (v, Limit::TopSpeed),
        }
    }

    fn coast_ok(&self, v: f64, cond: &Conditions, h: &mut Hints) -> bool {
        v <= self.top && self.model.coasting_feasible(v, cond, h)
    }

    fn accel(&self, v: f64, cond: &Conditions, h: &mut Hints) -> (f64, Limit) {
        let m = self.model;
        // One stage (gear, resistance, loads' lateral part) for the engine
        // limit, the feasibility check and the edge search.
        let st = m.stage(v, v * v * cond.curvature_per_m, cond);
        let power = (st.drive.force_n - st.resistance_n) / st.meff_kg;
        if m.traction_feasible_staged(&st, power, h) {
            return (power, power_limit(power));
        }
        let Edge { ax, axle } = m.traction_edge_staged(&st, h);
        if power < ax {
            (power, power_limit(power))
        } else {
            (ax, axle_limit(axle.unwrap_or(Axle::Rear)))
        }
    }

    fn decel(&self, v: f64, cond: &Conditions, h: &mut Hints) -> (f64, Limit) {
        let ay = v * v * cond.curvature_per_m;
        let e = self.model.braking_edge(v, ay, cond, h);
        (e.ax, braking_limit(e.axle))
    }
}

/// The last answer of each of a source's `accel` and `decel`, for the same
/// speed and road asked again. The passes ask that often: a Heun step's
/// predictor speed is the step's result wherever the acceleration does not
/// fall along it (traction out of a corner, braking into one), and the next
/// step starts at that speed; the backward pass's own-limit check asks for
/// the braking limit at the speed the step just found. The repeated search
/// would start from the first one's result and find the same edge to
/// within its tolerance, so the cached answer is that edge.
struct Memo<'a> {
    inner: &'a dyn LimitSource,
    accel: std::cell::Cell<Option<Asked>>,
    decel: std::cell::Cell<Option<Asked>>,
}

/// A question to a limit source (speed, road) and its answer.
type Asked = (f64, Conditions, (f64, Limit));

impl<'a> Memo<'a> {
    fn new(inner: &'a dyn LimitSource) -> Memo<'a> {
        Memo {
            inner,
            accel: std::cell::Cell::new(None),
            decel: std::cell::Cell::new(None),
        }
    }

    #[inline]
    fn cached(
        slot: &std::cell::Cell<Option<Asked>>,
        v: f64,
        cond: &Conditions,
        f: impl FnOnce() -> (f64, Limit),
    ) -> (f64, Limit) {
        if let Some((v0, c0, r)) = slot.get()
            && v0.to_bits() == v.to_bits()
            && c0 == *cond
        {
            return r;
        }
        let r = f();
        slot.set(Some((v, *cond, r)));
        r
    }
}

impl LimitSource for Memo<'_> {
    fn corner_speed(&self, cond: &Conditions, guess: Option<f64>, h: &mut Hints) -> (f64, Limit) {
        self.inner.corner_speed(cond, guess, h)
    }

    fn coast_ok(&self, v: f64, cond: &Conditions, h: &mut Hints) -> bool {
        self.inner.coast_ok(v, cond, h)
    }

    fn accel(&self, v: f64, cond: &Conditions, h: &mut Hints) -> (f64, Limit) {
        Self::cached(&self.accel, v, cond, || self.inner.accel(v, cond, h))
    }

    fn decel(&self, v: f64, cond: &Conditions, h: &mut Hints) -> (f64, Limit) {
        Self::cached(&self.decel, v, cond, || self.inner.decel(v, cond, h))
    }
}

/// The g-g-V table as a limit source. The table is made on a flat, level
/// road of unit grip; a station whose grip or normal load differs from
/// that by more than [`TABLE_SCALE_TOL`] asks the full model instead.
/// Scaling the table's forces in proportion to grip and normal load
/// ([`Envelope::scale`]) ignores the tyres' load sensitivity and the
/// extra load transfer a higher lateral acceleration brings: measured on
/// an arc of R 133 m, the scaled table's lateral limit was 4 % high at
/// grip 1.1, 8.7 % high with 5 deg of banking, 6 % low with -5 deg
/// (single-seater), 18 % high at grip 1.38 and -5 deg (hardening round).
struct Table<'a> {
    model: &'a VehicleModel,
    env: &'a Envelope,
    top: f64,
    exact: Exact<'a>,
}

/// Largest departure of a station's grip scale or normal load from the
/// table's flat road for which the table is used: 1e-3 admits grades up
/// to about 4.5 % (`cos` 0.999), where the scaling's error is below
/// 0.05 % of the limit (measured: +0.7 % at a grip of 1.02).
const TABLE_SCALE_TOL: f64 = 1e-3;

impl Table<'_> {
    /// Whether the table holds for `cond` (see [`Table`]).
    #[inline]
    fn holds(cond: &Conditions) -> bool {
        cond.banking_rad == 0.0
            && (cond.grip - 1.0).abs() <= TABLE_SCALE_TOL
            && (cond.gravity_normal_mps2 / crate::G_MPS2 - 1.0).abs() <= TABLE_SCALE_TOL
    }

    /// Road-plane lateral demand and the grip scale at `v`.
    #[inline]
    fn demand(&self, v: f64, cond: &Conditions) -> (f64, f64) {
        let (ay_road, an) = cond.road_plane(v * v * cond.curvature_per_m);
        (ay_road.abs(), Envelope::scale(self.model, v, an, cond.grip))
    }

    /// The tyre-limited road acceleration from a table value `a_table`
    /// (made on a flat road, resistance included): only the tyre part
    /// `a_table - coast` scales with the station's grip, and the grade adds
    /// `-g sin(theta) m / m_eff`. Also returns the drive state and the
    /// effective mass, so the engine limit needs no second gear search.
    #[inline]
    fn tyre_accel(&self, v: f64, cond: &Conditions, a_table: f64, scale: f64) -> (f64, f64, f64) {
        let d = self.model.drive(v);
        let meff = self.model.effective_mass_in(&d);
        let coast = -self.model.resistance_n(v, &Conditions::flat(0.0)) / meff;
        let grade = -cond.gravity_along_mps2 * self.model.mass_kg / meff;
        (coast + (a_table - coast) * scale + grade, d.force_n, meff)
    }
}

impl LimitSource for Table<'_> {
    fn corner_speed(&self, cond: &Conditions, guess: Option<f64>, h: &mut Hints) -> (f64, Limit) {
        if !Self::holds(cond) {
            return self.exact.corner_speed(cond, guess, h);
        }
        // h(v) = capacity - demand; scan the speed grid for the first sign
        // change, then find the edge inside the cell.
        let h = |v: f64| {
            let (need, scale) = self.demand(v, cond);
            self.env.ay_max(v).0 * scale - need
        };
        // From here the road is unbanked (`holds`).
        if cond.curvature_per_m == 0.0 {
            return (self.top, Limit::TopSpeed);
        }
        // A flat road of unit grip is the table itself: solve exactly.
        if cond.grip == 1.0 && cond.gravity_normal_mps2 == crate::G_MPS2 {
            return match self
                .env
                .corner_speed_flat(cond.curvature_per_m.abs(), self.top)
            {
                Some((v, axle)) => (v, axle_limit(axle)),
                None => (self.top, Limit::TopSpeed),
            };
        }
        let step = self.env.dv_mps;
        let mut lo = 0.0;
        let mut v = self.env.v_min_mps;
        while v < self.top {
            if h(v) < 0.0 {
                break;
            }
            lo = v;
            v += step;
        }
        if v >= self.top {
            if h(self.top) >= 0.0 {
                return (self.top, Limit::TopSpeed);
            }
            v = self.top;
        }
        if h(lo) < 0.0 {
            // Not even the lowest speed works (grip factor ~0): crawl.
            return (lo.max(0.5), axle_limit(self.env.ay_max(lo).1));
        }
        let (lo, _) = crate::vehicle::limits::edge_search(lo, h(lo), v, h(v), 1e-6, h);
        (lo, axle_limit(self.env.ay_max(lo).1))
    }

    fn coast_ok(&self, v: f64, cond: &Conditions, h: &mut Hints) -> bool {
        if !Self::holds(cond) {
            return self.exact.coast_ok(v, cond, h);
        }
        v <= self.corner_speed(cond, None, h).0
    }

    fn accel(&self, v: f64, cond: &Conditions, h: &mut Hints) -> (f64, Limit) {
        if !Self::holds(cond) {
            return self.exact.accel(v, cond, h);
        }
        let (need, scale) = self.demand(v, cond);
        let (a, axle) = self.env.ax_max_tyres(v, need / scale.max(1e-6));
        let (tyre, force, meff) = self.tyre_accel(v, cond, a, scale);
        let power = (force - self.model.resistance_n(v, cond)) / meff;
        if power < tyre {
            (power, power_limit(power))
        } else {
            (tyre, axle_limit(axle))
        }
    }

    fn decel(&self, v: f64, cond: &Conditions, h: &mut Hints) -> (f64, Limit) {
        if !Self::holds(cond) {
            return self.exact.decel(v, cond, h);
        }
        let (need, scale) = self.demand(v, cond);
        let (a, axle) = self.env.ax_min_tyres(v, need / scale.max(1e-6));
        (self.tyre_accel(v, cond, a, scale).0, braking_limit(axle))
    }
}

/// Simulate one lap of `track` with `car` (use [`Simulator`] to reuse a
/// built car, or its envelope, across laps). `solve_time_ms` covers
/// building the model and the lap.
pub fn simulate(car: &Car, track: &Track, opts: &SimOptions) -> Result<Lap, Error> {
    let t0 = std::time::Instant::now();
    let sim = Simulator::new(car, opts.mode);
    let mut lap = sim.run(track, opts.step_m)?;
    lap.solve_time_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(lap)
}

/// [`simulate`] on a prepared `course` (see [`Course`]): what a setup
/// step or a remedy costs when the track is driven again. The lap is bit
/// for bit [`simulate`]'s on the track the course came from.
/// `solve_time_ms` covers building the model and the lap.
pub fn simulate_course(car: &Car, course: &Course, mode: SolveMode) -> Result<Lap, Error> {
    let t0 = std::time::Instant::now();
    let sim = Simulator::new(car, mode);
    let mut lap = sim.run_course(course)?;
    lap.solve_time_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(lap)
}

/// Road conditions part way `f` from `a` to `b` (for sub-steps).
fn lerp_conditions(a: &Conditions, b: &Conditions, f: f64) -> Conditions {
    let l = |x: f64, y: f64| x + f * (y - x);
    Conditions {
        gravity_normal_mps2: l(a.gravity_normal_mps2, b.gravity_normal_mps2),
        gravity_along_mps2: l(a.gravity_along_mps2, b.gravity_along_mps2),
        banking_rad: l(a.banking_rad, b.banking_rad),
        grip: l(a.grip, b.grip),
        curvature_per_m: l(a.curvature_per_m, b.curvature_per_m),
    }
}

/// What the passes learn at each station, reused by the channels.
struct PassState {
    /// Forward-pass speed and whether the cornering limit capped it.
    vf: Vec<f64>,
    capped: Vec<bool>,
    /// Cornering limit where it was solved for (NaN elsewhere), and what limits it.
    vlim: Vec<(f64, Limit)>,
    /// Acceleration limit at each station's forward speed.
    accel: Vec<(f64, Limit)>,
    /// Braking limit `(speed, acceleration, limit)` where searched (NaN elsewhere).
    decel: Vec<(f64, f64, Limit)>,
    /// True where the backward pass set the speed (braking).
    from_back: Vec<bool>,
}

impl PassState {
    /// True where the lap runs at station `i`'s cornering limit (speed `v`).
    fn at_corner_limit(&self, i: usize, v: f64) -> bool {
        self.capped[i] && v >= self.vf[i] - 1e-9 && self.vlim[i].1 != Limit::TopSpeed
    }

    /// True where the backward pass (braking ahead) set station `i`'s
    /// speed `v`, at road acceleration `ax`.
    fn braking(&self, i: usize, v: f64, ax: f64) -> bool {
        v < self.vf[i] - 1e-6
            || (self.from_back[i]
                && ax < 0.0
                && !self.at_corner_limit(i, v)
                && ax < self.accel[i].0 - 1e-9)
    }

    /// The braking edge `(acceleration, limit)` at station `i`'s own speed
    /// `v`, searched only where the backward pass did not leave it.
    fn braking_edge(
        &mut self,
        i: usize,
        v: f64,
        cond: &Conditions,
        src: &dyn LimitSource,
        h: &mut Hints,
    ) -> (f64, Limit) {
        if (self.decel[i].0 - v).abs() > 1e-9 || self.decel[i].0.is_nan() {
            let (a, l) = src.decel(v, cond, h);
            self.decel[i] = (v, a, l);
        }
        (self.decel[i].1, self.decel[i].2)
    }
}

/// What the channels compute at each station: everything (the full
/// operating point) or the speed profile only.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Channels {
    Full,
    Profile,
}

impl Simulator {
    pub fn new(car: &Car, mode: SolveMode) -> Simulator {
        let model = VehicleModel::new(car);
        let envelope = match mode {
            SolveMode::Envelope => Some(Envelope::build(&model)),
            SolveMode::Exact => None,
        };
        let top = envelope
            .as_ref()
            .map(|e| e.top_speed_mps)
            .unwrap_or_else(|| model.top_speed_mps(&Conditions::flat(0.0)));
        Simulator {
            model,
            envelope,
            car_name: car.name.clone(),
            mode,
            top_speed_mps: top,
        }
    }

    pub fn mode(&self) -> SolveMode {
        self.mode
    }

    /// Drive one lap of `track` resampled at `step_m`.
    pub fn run(&self, track: &Track, step_m: f64) -> Result<Lap, Error> {
        self.run_counted(track, step_m).map(|(lap, _)| lap)
    }

    /// [`Simulator::run`], also returning what the solve cost.
    pub fn run_counted(&self, track: &Track, step_m: f64) -> Result<(Lap, SolveStats), Error> {
        self.run_with(track, step_m, Channels::Full)
    }

    /// The lap's speed profile only: the same passes, lap time and speeds
    /// as [`Simulator::run`], each station's distance, time, position,
    /// curvature, speed, accelerations, gear and limit, but no tyre state
    /// (slip angles, loads, utilisation, steer, throttle and brake are
    /// NaN). The limit's axle is the one the passes' searches found
    /// (`run` reads it from the more utilised axle of the station's own
    /// state, so the two may name different axles where both are close).
    /// For searches that only need lap times and speeds (the racing line's
    /// minimum-time search), at about two thirds of a full lap's cost.
    pub fn run_profile(&self, track: &Track, step_m: f64) -> Result<Lap, Error> {
        self.run_with(track, step_m, Channels::Profile)
            .map(|(lap, _)| lap)
    }

    fn run_with(
        &self,
        track: &Track,
        step_m: f64,
        channels: Channels,
    ) -> Result<(Lap, SolveStats), Error> {
        let t0 = std::time::Instant::now();
        let course = Course::one_lap(track, step_m)?;
        let (mut lap, stats) = self.solve_course(&course, channels)?;
        lap.solve_time_ms = t0.elapsed().as_secs_f64() * 1e3;
        Ok((lap, stats))
    }

    /// One lap of a prepared `course` (built once for any number of laps:
    /// [`Course::new`], [`CourseCache`]): bit for bit [`Simulator::run`]'s
    /// lap of the track and step the course came from. `solve_time_ms`
    /// covers the solve.
    pub fn run_course(&self, course: &Course) -> Result<Lap, Error> {
        self.run_course_counted(course).map(|(lap, _)| lap)
    }

    /// [`Simulator::run_course`], also returning what the solve cost.
    pub fn run_course_counted(&self, course: &Course) -> Result<(Lap, SolveStats), Error> {
        let t0 = std::time::Instant::now();
        let (mut lap, stats) = self.solve_course(course, Channels::Full)?;
        lap.solve_time_ms = t0.elapsed().as_secs_f64() * 1e3;
        Ok((lap, stats))
    }

    fn solve_course(
        &self,
        course: &Course,
        channels: Channels,
    ) -> Result<(Lap, SolveStats), Error> {
        let mut hints = Hints::default();
        let lap = match &self.envelope {
            Some(env) => self.solve(
                course,
                &Table {
                    model: &self.model,
                    env,
                    top: self.top_speed_mps,
                    exact: Exact {
                        model: &self.model,
                        top: self.top_speed_mps,
                    },
                },
                &mut hints,
                channels,
            ),
            None => self.solve(
                course,
                &Exact {
                    model: &self.model,
                    top: self.top_speed_mps,
                },
                &mut hints,
                channels,
            ),
        }?;
        let stats = SolveStats {
            stations: course.len(),
            evaluations: hints.evaluations,
        };
        Ok((lap, stats))
    }

    /// One explicit step of `v^2` over `ds` from `v0` with accelerations
    /// `f(v, conditions)` at the step's ends (Heun's average, but never
    /// beyond the limit at the step's own start, so every station's
    /// acceleration is one the car can hold there; where the acceleration
    /// changes sign within the step, the speed at which it is zero, see
    /// below: a corner entered at its coasting limit then reports the
    /// step's mean deceleration at its first station, a little less than
    /// coasting gives there). `sign` is +1 forward
    /// (traction), -1 backward (braking). A car whose acceleration depends
    /// strongly on its speed takes `substeps` equal sub-steps with the road
    /// interpolated between the stations (see [`Simulator::substeps`]).
    #[allow(clippy::too_many_arguments)]
    fn step(
        v0: f64,
        a1: f64,
        c0: &Conditions,
        c1: &Conditions,
        ds: f64,
        sign: f64,
        substeps: u32,
        f: &mut dyn FnMut(f64, &Conditions) -> f64,
    ) -> f64 {
        let heun = |v0: f64,
                    a1: f64,
                    c1: &Conditions,
                    ds: f64,
                    f: &mut dyn FnMut(f64, &Conditions) -> f64| {
            let u0 = v0 * v0;
            let v_pred = (u0 + sign * 2.0 * a1 * ds).max(0.0).sqrt();
            let a2 = f(v_pred, c1);
            if a1 * a2 < 0.0 {
                // The acceleration changes sign within the step: the car
                // reaches the speed it can just hold, where the exact
                // solution of `du/ds = 2 a(u)` (`u = v^2`) tends without
                // crossing it. Forward from below: drag against power, or
                // the shift rpm in top gear. Forward from above: a steady
                // corner entered at its coasting limit, where the car can
                // only coast and, a little slower, can already drive.
                // Backward (braking, `sign < 0`) the mirror cases: a grade
                // steep enough that braking cannot hold the speed at one
                // end of the step. The step holds that speed, the zero of
                // `a` linear in `v^2`, instead of Heun's average or the
                // start's acceleration, which overshoot it and make the
                // speed oscillate about it station by station (a saw-tooth
                // of 0.1 m/s with brake and throttle alternating on the
                // single-seater's skidpad, 12.537 / 12.441 m/s at 5 m).
                let u_pred = v_pred * v_pred;
                let u_eq = u0 + (u_pred - u0) * a1 / (a1 - a2);
                return u_eq.clamp(u0.min(u_pred), u0.max(u_pred)).sqrt();
            }
            let a = if sign > 0.0 {
                a1.min(0.5 * (a1 + a2))
            } else {
                a1.max(0.5 * (a1 + a2))
            };
            (u0 + sign * 2.0 * a * ds).max(0.0).sqrt()
        };
        if substeps <= 1 {
            return heun(v0, a1, c1, ds, f);
        }
        let n = substeps as f64;
        let (mut v, mut a) = (v0, a1);
        for k in 1..=substeps {
            let end = lerp_conditions(c0, c1, k as f64 / n);
            v = heun(v, a, &end, ds / n, f);
            if k < substeps {
                a = f(v, &end);
            }
        }
        v
    }

    /// Sub-steps for a step of `ds`: an explicit step of `du/ds = 2 a(u)`
    /// (`u = v^2`) is accurate while `2 |da/du| ds` is small; `|da/du|` is at
    /// most `(C_d + (mu + c_rr) C_l)/m` [1/m] from drag and downforce
    /// (`0.5 rho CdA`, `0.5 rho ClA` as `C_d`, `C_l`). It is about 0.002-0.006
    /// for the shipped cars (one step) and 0.5 for a 5 kg car with a GT3's
    /// aero, whose 5 m step then needs 29 sub-steps to stay stable.
    fn substeps(&self, ds: f64) -> u32 {
        let m = &self.model;
        let mu = m
            .tyre_front
            .mu_y
            .max(m.tyre_rear.mu_y)
            .max(m.tyre_front.mu_x.max(m.tyre_rear.mu_x));
        let k = (m.drag_coeff + (mu + m.rolling_resistance) * m.downforce_coeff.abs()) / m.mass_kg;
        let n = (2.0 * k * ds / SUBSTEP_CHANGE).ceil();
        if n.is_finite() {
            n.clamp(1.0, MAX_SUBSTEPS as f64) as u32
        } else {
            MAX_SUBSTEPS
        }
    }

    /// The forward pass: traction and power limited, capped by the
    /// cornering limit where the forward speed cannot be held coasting.
    fn forward(&self, c: &Course, src: &dyn LimitSource, h: &mut Hints) -> PassState {
        let n = c.tr.stations.len();
        let nan = (f64::NAN, Limit::None);
        let mut p = PassState {
            vf: vec![0.0; n],
            capped: vec![false; n],
            vlim: vec![nan; n],
            accel: vec![nan; n],
            decel: vec![(f64::NAN, f64::NAN, Limit::None); n],
            from_back: vec![false; n],
        };
        let cap = |p: &mut PassState, j: usize, v: f64, h: &mut Hints| -> f64 {
            if p.vlim[j].0.is_nan() {
                if src.coast_ok(v, &c.conds[j], h) {
                    p.capped[j] = false;
                    return v;
                }
                p.vlim[j] = src.corner_speed(&c.conds[j], Some(v), h);
            }
            p.capped[j] = v >= p.vlim[j].0;
            v.min(p.vlim[j].0)
        };
        let segments = if c.tr.closed { n } else { n - 1 };
        let advance = |p: &mut PassState, i: usize, j: usize, h: &mut Hints| -> f64 {
            let (a1, lim) = src.accel(p.vf[i], &c.conds[i], h);
            p.accel[i] = (a1, lim);
            let mut f = |v: f64, cond: &Conditions| src.accel(v, cond, h).0;
            let v = Self::step(
                p.vf[i],
                a1,
                &c.conds[i],
                &c.conds[j],
                c.ds[i],
                1.0,
                self.substeps(c.ds[i]),
                &mut f,
            );
            cap(p, j, v, h)
        };
        if c.tr.closed {
            // Start anywhere at its cornering limit; go round until the
            // values repeat (they do from the first capped station on; a
            // circuit of one steady corner converges to its steady speed
            // more slowly, hence more than two laps).
            p.vlim[0] = src.corner_speed(&c.conds[0], None, h);
            p.vf[0] = p.vlim[0].0;
            p.capped[0] = true;
            for step in 0..PERIODIC_LAPS * n {
                let i = step % n;
                let j = (i + 1) % n;
                let next = advance(&mut p, i, j, h);
                if step + 1 >= n && (next - p.vf[j]).abs() < 1e-9 {
                    break;
                }
                p.vf[j] = next;
            }
        } else {
            p.vf[0] = cap(&mut p, 0, c.tr.start_speed_mps, h);
            for i in 0..segments {
                p.vf[i + 1] = advance(&mut p, i, i + 1, h);
            }
            let last = n - 1;
            p.accel[last] = src.accel(p.vf[last], &c.conds[last], h);
        }
        p
    }

    /// The backward pass: braking limited, never above the forward speed.
    /// Returns the lap's speeds.
    fn backward(
        &self,
        c: &Course,
        src: &dyn LimitSource,
        p: &mut PassState,
        h: &mut Hints,
    ) -> Vec<f64> {
        let n = c.tr.stations.len();
        let mut w = p.vf.clone();
        // True where the road itself cannot speed the car up (resistance
        // at rest >= 0: no steep downhill), so braking never raises the
        // speed backwards less than coasting (per car: a course serves
        // any car).
        let resists: Vec<bool> = c
            .conds
            .iter()
            .map(|cd| self.model.resistance_n(0.0, cd) >= 0.0)
            .collect();
        // The speed at `i` from which braking reaches `w[j]` at `j`.
        let retreat = |p: &mut PassState, w: &[f64], i: usize, j: usize, h: &mut Hints| -> f64 {
            // Braking backwards from a speed at or above the forward speed
            // only gives more: nothing to search.
            if w[j] >= p.vf[i] && resists[i] && resists[j] {
                p.from_back[i] = false;
                return p.vf[i];
            }
            // The braking limit at `j`'s speed: found by the step that set
            // `w[j]` (the own-limit check below) or searched now.
            let a1 = if p.decel[j].0 == w[j] {
                p.decel[j].1
            } else {
                let (a, l) = src.decel(w[j], &c.conds[j], h);
                p.decel[j] = (w[j], a, l);
                a
            };
            let mut f = |v: f64, cond: &Conditions| src.decel(v, cond, h).0;
            let v = Self::step(
                w[j],
                a1,
                &c.conds[j],
                &c.conds[i],
                c.ds[i],
                -1.0,
                self.substeps(c.ds[i]),
                &mut f,
            );
            let step_v = v;
            let v = Self::own_braking_limit(v.min(p.vf[i]), w[j], i, c, src, p, h);
            // Braking set the speed: the step's own, or the station's limit
            // lowered it below the forward speed.
            p.from_back[i] = step_v <= p.vf[i] || v < p.vf[i];
            v
        };
        if c.tr.closed {
            let start = (0..n)
                .min_by(|&a, &b| p.vf[a].total_cmp(&p.vf[b]))
                .unwrap_or(0);
            for step in 0..PERIODIC_LAPS * n {
                let j = (start + n - step % n) % n;
                let i = (j + n - 1) % n;
                let prev = retreat(p, &w, i, j, h);
                if step >= n && (prev - w[i]).abs() < 1e-9 {
                    break;
                }
                w[i] = prev;
            }
        } else {
            for i in (0..n - 1).rev() {
                w[i] = retreat(p, &w, i, i + 1, h);
            }
        }
        w
    }

    /// Station `i`'s speed `v` (braking to `v_j` at the next station)
    /// lowered where the station itself could not brake that hard. The
    /// lap's acceleration at `i` is the secant `(v_j^2 - v^2) / (2 ds)` to the
    /// next station (what the channels report there), while the step that
    /// found `v` averaged the limits at both ends (Heun's) or kept the
    /// forward speed, so where the braking limit at `i` is weaker than at
    /// `j` it can ask `i` for more than its tyres give: a station at its
    /// cornering limit before a tighter one (no braking left beside the
    /// lateral load, but the secant brakes), or braking while the bend
    /// opens. There the speed is the highest one from which `i`'s own limit
    /// reaches `v_j`: the root of `u - u_j + 2 ds a_min,i(sqrt u) = 0`
    /// (`u = v^2`) by [`edge_search`](crate::vehicle::limits::edge_search),
    /// an explicit (first-order) step from `i`'s side, taken only where the
    /// second-order one is infeasible. Leaves `i`'s braking limit at the
    /// returned speed in `p.decel[i]` for the next step back.
    fn own_braking_limit(
        v: f64,
        v_j: f64,
        i: usize,
        c: &Course,
        src: &dyn LimitSource,
        p: &mut PassState,
        h: &mut Hints,
    ) -> f64 {
        let ds = c.ds[i];
        let cond = &c.conds[i];
        if ds <= 0.0 || v <= v_j {
            return v;
        }
        let u_j = v_j * v_j;
        // Feasibility margin [m^2/s^2]: >= 0 where the secant braking is
        // one the station's own limit allows.
        let margin = |x: f64, a: f64| u_j - x * x - 2.0 * ds * a;
        let (a_v, l_v) = src.decel(v, cond, h);
        p.decel[i] = (v, a_v, l_v);
        let m_v = margin(v, a_v);
        // A millionth of the step's speed change of slack: rounding.
        if m_v >= -1e-6 * (v * v - u_j) {
            return v;
        }
        let m_0 = margin(0.0, src.decel(0.0, cond, h).0);
        if m_0 < 0.0 {
            // Not even from rest: the limit cannot be met (no grip); keep
            // the step's speed (and its limit, recorded above).
            return v;
        }
        let (good, _) = crate::vehicle::limits::edge_search(0.0, m_0, v, m_v, 1e-9 * v, |x| {
            margin(x, src.decel(x, cond, h).0)
        });
        let (a, l) = src.decel(good, cond, h);
        p.decel[i] = (good, a, l);
        good
    }

    fn solve(
        &self,
        c: &Course,
        src: &dyn LimitSource,
        h: &mut Hints,
        channels: Channels,
    ) -> Result<Lap, Error> {
        let memo = Memo::new(src);
        let src: &dyn LimitSource = &memo;
        let tr = &c.tr;
        let n = tr.stations.len();
        let segments = if tr.closed { n } else { n - 1 };
        let mut p = self.forward(c, src, h);
        let v = self.backward(c, src, &mut p, h);
        if v.iter().skip(1).all(|&x| x <= 1e-6) {
            return Err(Error::Sim(format!(
                "{} cannot move on {}: no tractive force or grip",
                self.car_name, tr.name
            )));
        }

        // Lap time: dt = 2 ds / (v_i + v_j) over each segment.
        let mut t = vec![0.0; n];
        let mut total = 0.0;
        for i in 0..segments {
            let j = (i + 1) % n;
            let vm = 0.5 * (v[i] + v[j]);
            if vm <= 1e-9 {
                return Err(Error::Sim(format!(
                    "{} stops at {:.0} m on {}",
                    self.car_name, tr.stations[i].s_m, tr.name
                )));
            }
            total += c.ds[i] / vm;
            if j != 0 {
                t[j] = total;
            }
        }
        let samples = self.channels(c, src, &mut p, &v, &t, h, channels);
        let mut lap = Lap {
            source: LapSource::Simulated,
            car_name: self.car_name.clone(),
            track_name: tr.name.clone(),
            closed: tr.closed,
            distance_m: tr.length_m,
            lap_time_s: total,
            samples,
            corners: Vec::new(),
            sector_bounds_m: tr.sectors_m.clone(),
            sectors_s: Vec::new(),
            solve_time_ms: 0.0,
        };
        lap.detect_corners();
        lap.compute_sectors();
        Ok(lap)
    }

    /// The per-station channels ([`Channels`]), with the limit and the
    /// braking edge the passes found.
    #[allow(clippy::too_many_arguments)]
    fn channels(
        &self,
        c: &Course,
        src: &dyn LimitSource,
        p: &mut PassState,
        v: &[f64],
        t: &[f64],
        h: &mut Hints,
        kind: Channels,
    ) -> Vec<Sample> {
        let n = c.tr.stations.len();
        let segments = if c.tr.closed { n } else { n - 1 };
        let mut samples: Vec<Sample> = Vec::with_capacity(n);
        for i in 0..n {
            let ax = station_accel(c, v, i, segments, samples.last());
            let sample = match kind {
                Channels::Full => self.full_sample(c, src, p, (v, t), i, ax, h),
                Channels::Profile => self.profile_sample(c, src, p, (v, t), i, ax, h),
            };
            samples.push(sample);
        }
        samples
    }

    /// Station `i`'s full operating point at its speed and acceleration
    /// `ax`: loads, slip angles, steer, utilisation, throttle and brake.
    #[allow(clippy::too_many_arguments)]
    fn full_sample(
        &self,
        c: &Course,
        src: &dyn LimitSource,
        p: &mut PassState,
        (v, t): (&[f64], &[f64]),
        i: usize,
        ax: f64,
        h: &mut Hints,
    ) -> Sample {
        let m = &self.model;
        let st = &c.tr.stations;
        let cond = &c.conds[i];
        let ay = v[i] * v[i] * st[i].curvature_per_m;
        // The stage holds the gear and effective mass the throttle and
        // brake channels need too.
        let stage = m.stage(v[i], ay, cond);
        let state = m.evaluate_staged(&stage, ax, h);
        let at_corner_limit = p.at_corner_limit(i, v[i]);
        let braking = p.braking(i, v[i], ax);
        let decel = |p: &mut PassState, h: &mut Hints| p.braking_edge(i, v[i], cond, src, h);
        // The passes say what bounds the speed here (the cornering
        // limit, braking, the tyres' traction, the engine); which axle
        // is at its limit is read from the station's own state (the
        // more utilised axle), so the label agrees with the channels.
        // A cornering-limited station where the car already picks up
        // throttle (the apex) keeps the axle that limits coasting.
        let front_first = state.front.utilisation() >= state.rear.utilisation();
        let by_use = |front: Limit, rear: Limit| if front_first { front } else { rear };
        let limit = if braking && state.fx_total_n >= 0.0 {
            // Below the forward speed for the braking ahead, but not
            // braking yet (coasting into the braking zone): no limit.
            Limit::None
        } else if at_corner_limit {
            if ax > 0.0 {
                p.vlim[i].1
            } else {
                by_use(Limit::Front, Limit::Rear)
            }
        } else if braking {
            match decel(p, h).1 {
                Limit::Braking => Limit::Braking,
                _ => by_use(Limit::BrakingFront, Limit::BrakingRear),
            }
        } else {
            match p.accel[i].1 {
                Limit::Front | Limit::Rear => by_use(Limit::Front, Limit::Rear),
                other => other,
            }
        };
        let bal = m.balance_hinted(&state, cond, ay, h);
        let drive = stage.drive;
        let need = state.fx_total_n;
        // A station at its coasting limit needs no tyre force beyond the
        // resistance (`need` ~ 0) and has no braking left (`fmax` ~ 0):
        // rounding must not read that as full brake.
        let (throttle, brake) = if need >= -NEED_TOL_G * crate::G_MPS2 * m.mass_kg {
            ((need / drive.force_n.max(1e-9)).clamp(0.0, 1.0), 0.0)
        } else {
            let fmax = -(stage.meff_kg * decel(p, h).0 + state.resistance_n);
            (
                0.0,
                if fmax > 0.0 {
                    (-need / fmax).clamp(0.0, 1.0)
                } else {
                    1.0
                },
            )
        };
        Sample {
            s_m: st[i].s_m,
            t_s: t[i],
            x_m: st[i].x_m,
            y_m: st[i].y_m,
            curvature_per_m: st[i].curvature_per_m,
            v_mps: v[i],
            ax_mps2: ax,
            ay_mps2: ay,
            throttle,
            brake,
            gear: drive.gear,
            rpm: drive.rpm,
            alpha_f_deg: bal.alpha_f_rad.to_degrees(),
            alpha_r_deg: bal.alpha_r_rad.to_degrees(),
            alpha_f_peak_deg: bal.alpha_f_peak_rad.to_degrees(),
            alpha_r_peak_deg: bal.alpha_r_peak_rad.to_degrees(),
            steer_road_deg: bal.steer_rad.to_degrees(),
            steer_wheel_deg: bal.steer_rad.to_degrees() * m.steering_ratio,
            load_n: VehicleModel::wheel_loads(&state, ay),
            limit,
            util_front: state.front.utilisation(),
            util_rear: state.rear.utilisation(),
        }
    }

    /// Station `i` of [`Simulator::run_profile`]: the speed profile and
    /// the limit from the passes, no tyre state.
    #[allow(clippy::too_many_arguments)]
    fn profile_sample(
        &self,
        c: &Course,
        src: &dyn LimitSource,
        p: &mut PassState,
        (v, t): (&[f64], &[f64]),
        i: usize,
        ax: f64,
        h: &mut Hints,
    ) -> Sample {
        let m = &self.model;
        let st = &c.tr.stations;
        let cond = &c.conds[i];
        let drive = m.drive(v[i]);
        let fx_total = m.effective_mass_in(&drive) * ax + m.resistance_n(v[i], cond);
        let braking = p.braking(i, v[i], ax);
        // As in the channels, with the axle the passes' searches found.
        let limit = if braking && fx_total >= 0.0 {
            Limit::None
        } else if p.at_corner_limit(i, v[i]) {
            p.vlim[i].1
        } else if braking {
            p.braking_edge(i, v[i], cond, src, h).1
        } else {
            p.accel[i].1
        };
        let nan = f64::NAN;
        Sample {
            s_m: st[i].s_m,
            t_s: t[i],
            x_m: st[i].x_m,
            y_m: st[i].y_m,
            curvature_per_m: st[i].curvature_per_m,
            v_mps: v[i],
            ax_mps2: ax,
            ay_mps2: v[i] * v[i] * st[i].curvature_per_m,
            throttle: nan,
            brake: nan,
            gear: drive.gear,
            rpm: drive.rpm,
            alpha_f_deg: nan,
            alpha_r_deg: nan,
            alpha_f_peak_deg: nan,
            alpha_r_peak_deg: nan,
            steer_road_deg: nan,
            steer_wheel_deg: nan,
            load_n: [nan; 4],
            limit,
            util_front: nan,
            util_rear: nan,
        }
    }
}

/// Road acceleration at station `i` from the speeds either side,
/// `(v_j^2 - v_i^2) / (2 ds)`; the previous station's at an open
/// course's last station.
fn station_accel(c: &Course, v: &[f64], i: usize, segments: usize, last: Option<&Sample>) -> f64 {
    let n = v.len();
    let j = if i < segments { (i + 1) % n } else { i };
    if i < segments && c.ds[i] > 0.0 {
        (v[j] * v[j] - v[i] * v[i]) / (2.0 * c.ds[i])
    } else {
        last.map(|s| s.ax_mps2).unwrap_or(0.0)
    }
}
