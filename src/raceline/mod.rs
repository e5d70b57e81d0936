//! Racing lines for a car: the minimum-time line, built on the lap solver.
//!
//! The minimum-curvature line ([`Corridor::min_curvature`]) is geometry
//! only. The minimum-time line starts from it and descends on the lap time
//! itself, as the solver computes it for the car:
//!
//! 1. drive the line (`Simulator::run`);
//! 2. the lap-time gradient with respect to the node offsets,
//!    `dT/d alpha = J_kappa^T dT/d kappa + J_h^T dT/d h`, from the
//!    per-station sensitivities of the quasi-steady passes
//!    ([`sensitivity`]) and the Jacobians of the nodes' curvature and
//!    segment lengths;
//! 3. a step in the corridor: the minimiser of the linear model plus a
//!    trust term in the curvature metric (`mincurv::metric_step`, one
//!    banded box QP), so the line changes smoothly;
//! 4. accept the step if the solver's lap is faster, else shrink the trust
//!    region; stop when steps no longer pay.
//!
//! Every accepted line is faster than the one before, so the result is
//! never slower than the minimum-curvature start; the driven line is then
//! checked against the edges like the minimum-curvature line, with the
//! same tightening and re-solves.

pub mod overlay;
pub mod probe;
pub mod sensitivity;

use crate::Error;
use crate::sim::{Lap, Simulator};
use crate::track::Track;
use crate::track::corridor::{CLEARANCE_ROUNDS, CLEARANCE_TOLERANCE_M, Corridor, CorridorLine};
use crate::track::mincurv;
pub use probe::Envelope;

/// Revision of the minimum-time search, part of the line cache's key: a
/// changed search (or lap solver it drives) must not be served a line an
/// earlier one cached under the same apex version. 3: the solver holds the
/// steady speed on steady corners (issue 8).
pub const SEARCH_REVISION: u32 = 3;

/// Station spacing of the returned line [m] (the solver resamples it).
pub const LINE_STEP_M: f64 = 1.0;

/// Which racing line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineKind {
    /// Geometry only: `minimise integral kappa^2 ds` in the corridor.
    #[default]
    MinCurvature,
    /// The car's own fastest line, from the minimum-curvature one.
    MinTime,
}

impl LineKind {
    pub fn as_str(&self) -> &'static str {
        match self {
            LineKind::MinCurvature => "min-curvature",
            LineKind::MinTime => "min-time",
        }
    }
}

/// Options of [`solve`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LineOptions {
    pub kind: LineKind,
    /// The minimum-time search (its `step_m` is also the step the lap
    /// times of [`RacingLine`] are solved at).
    pub min_time: MinTimeOptions,
}

/// A racing line for a car, with its lap times.
#[derive(Debug, Clone)]
pub struct RacingLine {
    pub kind: LineKind,
    /// The line driven (stations every [`LINE_STEP_M`], widths to the
    /// edges).
    pub track: Track,
    /// Offsets from the corridor's reference at its nodes [m], positive
    /// to the left.
    pub offsets_m: Vec<f64>,
    /// Lap time on this line and on the minimum-curvature line, solved at
    /// `min_time.step_m` [s].
    pub lap_time_s: f64,
    pub min_curvature_lap_time_s: f64,
    /// Solver runs the line cost (1 for the minimum-curvature line).
    pub laps: usize,
}

/// Node spacing of a corridor built around a track with widths [m] (as
/// for TUM centrelines, [`crate::track::tum::OPTIMISATION_STEP_M`]).
pub const NODE_STEP_M: f64 = crate::track::tum::OPTIMISATION_STEP_M;

/// The corridor around a track that knows its widths (an apex TOML track
/// with widths, or a TUM centreline's line), nodes every
/// [`NODE_STEP_M`], `clearance_m` from the edges; `None` without widths.
pub fn corridor_of(track: &Track, clearance_m: f64) -> Option<Corridor> {
    Corridor::from_track(track, NODE_STEP_M, clearance_m)
}

/// The racing line of `opts.kind` in `corridor` for the car of `sim`.
/// The minimum-time line is never slower than the minimum-curvature one
/// (it falls back to it) and keeps the same clearance to the edges.
pub fn solve(
    corridor: &Corridor,
    sim: &Simulator,
    opts: &LineOptions,
) -> Result<RacingLine, Error> {
    let start = corridor.min_curvature(LINE_STEP_M);
    match opts.kind {
        LineKind::MinCurvature => {
            let lap = sim.run(&start.track, opts.min_time.step_m)?;
            Ok(RacingLine {
                kind: LineKind::MinCurvature,
                track: start.track,
                offsets_m: start.alpha_m,
                lap_time_s: lap.lap_time_s,
                min_curvature_lap_time_s: lap.lap_time_s,
                laps: 1,
            })
        }
        LineKind::MinTime => {
            let mt = min_time(corridor, &start, sim, &opts.min_time)?;
            Ok(RacingLine {
                kind: LineKind::MinTime,
                track: mt.line.track,
                offsets_m: mt.line.alpha_m,
                lap_time_s: mt.lap_time_s,
                min_curvature_lap_time_s: mt.start_lap_time_s,
                laps: mt.laps,
            })
        }
    }
}

/// Options of the minimum-time search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinTimeOptions {
    /// Station spacing the laps are solved at [m] (the step the line will
    /// be driven at).
    pub step_m: f64,
    /// Laps the search may solve at most (each costs one solver run).
    pub max_laps: usize,
    /// Stop when the last [`STALL_STEPS`] accepted steps together gained
    /// less than this fraction of the lap time.
    pub tolerance: f64,
    /// Drive the search's laps on the car's g-g-V envelope
    /// ([`crate::sim::SolveMode::Envelope`], tabulated once from the full
    /// model) even when `sim` is exact: a lap costs about half as much.
    /// The start, the returned line's lap time and the never-slower test
    /// always use `sim` itself. Off by default: on the R 20 m hairpins
    /// the GT3's envelope search ends with the apex early (-28 deg) where
    /// the full model's finds the late apex of a power-limited car (+24
    /// deg), both at 15.18 s: the lap time is flat in the apex there, and
    /// the envelope's small differences from the full model decide.
    pub envelope_search: bool,
}

impl Default for MinTimeOptions {
    fn default() -> Self {
        MinTimeOptions {
            step_m: 5.0,
            max_laps: 30,
            tolerance: 2e-5,
            envelope_search: false,
        }
    }
}

/// Powers of the speed weights tried, and rounds of re-weighting at most.
pub const SPEED_WEIGHT_POWERS: [f64; 4] = [-1.0, -2.0, -3.0, -4.0];
pub const SPEED_WEIGHT_ROUNDS: usize = 3;
/// Largest station spacing the search solves its laps at [m].
pub const SEARCH_STEP_M: f64 = 2.0;
/// Steps the stopping test looks back over.
pub const STALL_STEPS: usize = 8;
/// Largest offset change of the first trial step [m].
pub const FIRST_STEP_M: f64 = 1.0;
/// Sideways-shift weight of the trust metric, relative to the mean
/// curvature-Hessian diagonal: changes longer than about 60 m are
/// limited by the shift, shorter ones by their curvature.
pub const SHIFT_WEIGHT: f64 = 1e-3;
/// Range of the trust weights (the step shrinks about as `1 / mu`).
pub const MU_MIN: f64 = 1e-3;
pub const MU_MAX: f64 = 1e9;
/// A speed minimum is slower than every station this far either side [m].
pub const MINIMA_WINDOW_M: f64 = 30.0;

/// A minimum-time line and how it was found.
#[derive(Debug, Clone)]
pub struct MinTimeLine {
    pub line: CorridorLine,
    /// Lap time on this line and on the minimum-curvature start, solved at
    /// [`MinTimeOptions::step_m`] on the returned tracks [s].
    pub lap_time_s: f64,
    pub start_lap_time_s: f64,
    /// Solver runs used, accepted steps.
    pub laps: usize,
    pub accepted: usize,
}

/// One evaluated line.
struct Eval {
    alpha: Vec<f64>,
    lap: Lap,
}

fn evaluate(c: &Corridor, sim: &Simulator, alpha: Vec<f64>, step_m: f64) -> Result<Eval, Error> {
    // The search reads lap times, speeds and limits only: no tyre state.
    let lap = sim.run_profile(&c.line(&alpha, step_m, false), step_m)?;
    Ok(Eval { alpha, lap })
}

/// The minimum-time line in `corridor` for the car of `sim`, from the
/// minimum-curvature line `start` (whose tightened bounds it keeps).
pub fn min_time(
    corridor: &Corridor,
    start: &CorridorLine,
    sim: &Simulator,
    opts: &MinTimeOptions,
) -> Result<MinTimeLine, Error> {
    let full = sim;
    let start_lap = sim.run_profile(&start.track, opts.step_m)?;
    let search = search_simulator(sim, opts);
    let sim = &search;
    let env = Envelope::probe(sim)?;
    let (mut lo, mut hi) = (start.lo.clone(), start.hi.clone());
    let step = search_step(opts);
    let mut laps = 1;
    let mut cur = evaluate(corridor, sim, start.alpha_m.clone(), step)?;
    laps += 1;
    let mut accepted = 0;
    let mut mu = Vec::new();
    for round in 0..=CLEARANCE_ROUNDS {
        if round == 0 {
            let (best, n) = speed_weighted(corridor, sim, cur, &lo, &hi, step, opts, &mut laps)?;
            cur = best;
            accepted += n;
        }
        let (best, n) = descend(corridor, sim, &env, cur, &lo, &hi, opts, &mut mu, &mut laps)?;
        cur = best;
        accepted += n;
        let track = corridor.line(&cur.alpha, LINE_STEP_M, true);
        let (short, worst) = corridor.shortfall(&cur.alpha, &track);
        if worst <= CLEARANCE_TOLERANCE_M || round == CLEARANCE_ROUNDS {
            break;
        }
        corridor.tighten(&short, &mut lo, &mut hi);
        let clamped = project(corridor, &cur.alpha, &lo, &hi);
        cur = evaluate(corridor, sim, clamped, step)?;
        laps += 1;
    }
    let alpha = cur.alpha;
    let track = corridor.line(&alpha, LINE_STEP_M, true);
    let lap = full.run(&track, opts.step_m)?;
    laps += 1;
    let (_, worst) = corridor.shortfall(&alpha, &track);
    let line = if lap.lap_time_s < start_lap.lap_time_s && worst <= CLEARANCE_TOLERANCE_M {
        CorridorLine {
            alpha_m: alpha,
            lo,
            hi,
            track,
            iterations: accepted,
            converged: true,
        }
    } else {
        // Never slower than the start, never closer to the edges.
        start.clone()
    };
    let lap_time_s = lap.lap_time_s.min(start_lap.lap_time_s);
    Ok(MinTimeLine {
        line,
        lap_time_s,
        start_lap_time_s: start_lap.lap_time_s,
        laps,
        accepted,
    })
}

/// The simulator the search drives its laps with: `sim` itself, or (with
/// [`MinTimeOptions::envelope_search`]) the same car on its g-g-V envelope
/// tabulated from the full model (the car does not change while the line
/// is optimised, so the table is built once per line, in a few
/// milliseconds). On Spa with the single-seater the envelope lap is 0.05 %
/// slower than the full model's, a twentieth of what the search gains,
/// and the lap time returned is always the full model's.
fn search_simulator(sim: &Simulator, opts: &MinTimeOptions) -> Simulator {
    let mut s = sim.clone();
    if opts.envelope_search && s.envelope.is_none() {
        s.envelope = Some(crate::vehicle::Envelope::build(&s.model));
    }
    s
}

/// The speed-weighted minimum-curvature family: `minimise sum_i (v_i /
/// vbar)^beta w_i kappa_i^2` with `v_i` the speed the current line is
/// driven at, for each `beta` of [`SPEED_WEIGHT_POWERS`], warm-started
/// from the current offsets; the fastest lap becomes the current line and
/// the weights are taken again from its speeds, for at most
/// [`SPEED_WEIGHT_ROUNDS`] rounds or until no member is faster. A
/// negative power makes curvature dear where the car is slow: every
/// metre per second lost at a corner's slowest point is lost again down
/// the chains on either side, while curvature in the fast braking and
/// exit phases costs only some of the friction ellipse. (On Spa with the
/// single-seater, 1 m stations: `beta = -2` is 1.0 % faster than the
/// minimum-curvature line, `-3` 1.1 %, `+2` 1.0 % slower.)
#[allow(clippy::too_many_arguments)]
fn speed_weighted(
    c: &Corridor,
    sim: &Simulator,
    mut cur: Eval,
    lo: &[f64],
    hi: &[f64],
    step: f64,
    opts: &MinTimeOptions,
    laps: &mut usize,
) -> Result<(Eval, usize), Error> {
    let mut accepted = 0;
    for _ in 0..SPEED_WEIGHT_ROUNDS {
        let v = node_speeds(c, &cur);
        let vbar = v.iter().sum::<f64>() / v.len().max(1) as f64;
        let mut best: Option<Eval> = None;
        for beta in SPEED_WEIGHT_POWERS {
            if *laps >= opts.max_laps {
                break;
            }
            let w: Vec<f64> = v.iter().map(|x| (x / vbar).powf(beta)).collect();
            let sol = mincurv::optimise_weighted(
                &c.p,
                &c.normal,
                lo,
                hi,
                c.closed,
                Some(&cur.alpha),
                Some(&w),
            );
            let e = evaluate(c, sim, sol.alpha_m, step)?;
            *laps += 1;
            let bar = best
                .as_ref()
                .map_or(cur.lap.lap_time_s, |b| b.lap.lap_time_s);
            if e.lap.lap_time_s < bar {
                best = Some(e);
            }
        }
        match best {
            Some(b) => {
                cur = b;
                accepted += 1;
            }
            None => break,
        }
    }
    Ok((cur, accepted))
}

/// The offsets nearest `alpha` inside `lo..hi` in the curvature metric:
/// moving a few nodes off a tightened bound by plain clamping would bend
/// the line there, and near a corner taken flat out a little more
/// curvature can cost seconds (`v^2 = a0 / (kappa - c)` with downforce);
/// the projection spreads the move over the neighbours instead.
fn project(c: &Corridor, alpha: &[f64], lo: &[f64], hi: &[f64]) -> Vec<f64> {
    let nu = SHIFT_WEIGHT * mean_diag(c);
    mincurv::project(&c.p, &c.normal, alpha, 1.0, nu, lo, hi, c.closed)
}

/// The speed at each node of the lap of `e`.
fn node_speeds(c: &Corridor, e: &Eval) -> Vec<f64> {
    let sn = node_distances(c, &e.alpha, e.lap.distance_m);
    let s = &e.lap.samples;
    (0..c.len())
        .map(|i| {
            let j = s.partition_point(|q| q.s_m < sn[i]).min(s.len() - 1);
            s[j].v_mps.max(1.0)
        })
        .collect()
}

/// Trust-region descent from `cur` inside `lo..hi` on the lap-time
/// gradient ([`node_gradient`]), one trust weight per node (`mu`, carried
/// between calls). Returns the best line and the accepted steps.
///
/// The lap splits into regions at its speed maxima (where an acceleration
/// chain meets the next braking chain): a change of the line inside one
/// region changes the time spent in it and nowhere else, to first order.
/// So one trial lap tests the step in every region at once: regions whose
/// time fell keep it and widen their trust region, the others drop it and
/// narrow theirs; if only some kept it, the combined line is solved once
/// more (the acceptance test is always the solver's whole lap).
#[allow(clippy::too_many_arguments)]
fn descend(
    c: &Corridor,
    sim: &Simulator,
    env: &Envelope,
    mut cur: Eval,
    lo: &[f64],
    hi: &[f64],
    opts: &MinTimeOptions,
    mu: &mut Vec<f64>,
    laps: &mut usize,
) -> Result<(Eval, usize), Error> {
    let n = c.len();
    let step = search_step(opts);
    let mut gains: Vec<f64> = Vec::new();
    let mut accepted = 0;
    let shift = SHIFT_WEIGHT * mean_diag(c);
    while *laps + 2 <= opts.max_laps {
        let before = cur.lap.lap_time_s;
        let grad = node_gradient(c, &cur, env);
        if mu.is_empty() {
            *mu = vec![first_mu(c, &cur.alpha, &grad, lo, hi); n];
        }
        let nu: Vec<f64> = mu.iter().map(|m| m * shift).collect();
        let (target, _) = mincurv::metric_step(
            &c.p, &c.normal, &cur.alpha, &grad, mu, &nu, lo, hi, c.closed,
        );
        let trial = evaluate(c, sim, target, step)?;
        *laps += 1;
        let bounds = region_bounds(c, &cur);
        let t_cur = region_times(c, &cur, &bounds);
        let t_new = region_times(c, &trial, &bounds);
        let mut keep = vec![false; bounds.len()];
        for r in 0..bounds.len() {
            let moved =
                region_nodes(&bounds, r, n).any(|i| (trial.alpha[i] - cur.alpha[i]).abs() > 1e-6);
            keep[r] = moved && t_new[r] < t_cur[r];
            let factor = match (keep[r], moved) {
                (true, _) => 0.5,
                (false, true) => 4.0,
                (false, false) => 1.0,
            };
            for i in region_nodes(&bounds, r, n) {
                mu[i] = (mu[i] * factor).clamp(MU_MIN, MU_MAX);
            }
        }
        match pick(c, sim, &cur, trial, &bounds, &keep, step, laps)? {
            Some(e) => {
                gains.push((before - e.lap.lap_time_s) / before);
                cur = e;
                accepted += 1;
            }
            None => gains.push(0.0),
        }
        let recent: f64 = gains.iter().rev().take(STALL_STEPS).sum();
        if gains.len() >= STALL_STEPS && recent < opts.tolerance {
            break;
        }
    }
    Ok((cur, accepted))
}

/// The better of the trial and the line that keeps the trial only in the
/// regions whose time it lowered (solved once more), if either beats `cur`.
#[allow(clippy::too_many_arguments)]
fn pick(
    c: &Corridor,
    sim: &Simulator,
    cur: &Eval,
    trial: Eval,
    bounds: &[usize],
    keep: &[bool],
    step: f64,
    laps: &mut usize,
) -> Result<Option<Eval>, Error> {
    let n = c.len();
    let before = cur.lap.lap_time_s;
    if keep.iter().all(|&k| k) || !keep.iter().any(|&k| k) {
        return Ok((trial.lap.lap_time_s < before).then_some(trial));
    }
    let mut mix = cur.alpha.clone();
    for r in (0..bounds.len()).filter(|&r| keep[r]) {
        for i in region_nodes(bounds, r, n) {
            mix[i] = trial.alpha[i];
        }
    }
    let mixed = evaluate(c, sim, mix, step)?;
    *laps += 1;
    let best = if mixed.lap.lap_time_s <= trial.lap.lap_time_s {
        mixed
    } else {
        trial
    };
    Ok((best.lap.lap_time_s < before).then_some(best))
}

/// The station spacing the search solves its laps at: the drive step, at
/// most [`SEARCH_STEP_M`]. On a coarser grid the lap time jitters with
/// where the stations fall on a sharp apex (up to 0.15 s on Spa at 5 m
/// for a shift of the grid by 2 cm, against 0.03 s at 2 m), which would
/// drown the gains of single steps and let the search chase the grid.
fn search_step(opts: &MinTimeOptions) -> f64 {
    opts.step_m.min(SEARCH_STEP_M)
}

/// Node indices of region `r` (from `bounds[r]` up to the next bound,
/// wrapping).
fn region_nodes(bounds: &[usize], r: usize, n: usize) -> impl Iterator<Item = usize> {
    let a = bounds[r];
    let b = if r + 1 < bounds.len() {
        bounds[r + 1]
    } else {
        bounds[0] + n
    };
    (a..b).map(move |i| i % n)
}

/// Region starts (node indices, increasing): the nodes nearest the lap's
/// speed maxima, one between every two consecutive speed minima.
fn region_bounds(c: &Corridor, e: &Eval) -> Vec<usize> {
    let s = &e.lap.samples;
    let m = s.len();
    let v: Vec<f64> = s.iter().map(|x| x.v_mps).collect();
    // Speed minima: stations slower than every station within 30 m.
    let window = (MINIMA_WINDOW_M / (e.lap.distance_m / m as f64)).ceil() as usize;
    let minima: Vec<usize> = (0..m)
        .filter(|&i| {
            (1..=window).all(|d| {
                let (a, b) = ((i + m - d % m) % m, (i + d) % m);
                (c.closed || (i >= d && i + d < m)) && v[i] <= v[a] && v[i] < v[b]
            })
        })
        .collect();
    if minima.len() < 2 {
        return vec![0];
    }
    let sn = node_distances(c, &e.alpha, e.lap.distance_m);
    let mut bounds: Vec<usize> = Vec::new();
    for k in 0..minima.len() {
        let (a, b) = (minima[k], minima[(k + 1) % minima.len()]);
        if !c.closed && b < a {
            continue;
        }
        let span = if b > a { b - a } else { b + m - a };
        let top = (0..span)
            .map(|d| (a + d) % m)
            .max_by(|&x, &y| v[x].total_cmp(&v[y]))
            .unwrap_or(a);
        let i = sn.partition_point(|&x| x < s[top].s_m).min(c.len() - 1);
        bounds.push(i);
    }
    bounds.sort_unstable();
    bounds.dedup();
    if !c.closed && bounds.first() != Some(&0) {
        bounds.insert(0, 0);
    }
    bounds
}

/// Time spent in each region of `bounds` [s].
fn region_times(c: &Corridor, e: &Eval, bounds: &[usize]) -> Vec<f64> {
    let sn = node_distances(c, &e.alpha, e.lap.distance_m);
    let s = &e.lap.samples;
    let t_at = |x: f64| {
        let i = s.partition_point(|q| q.s_m <= x);
        if i == 0 {
            return 0.0;
        }
        let a = &s[i - 1];
        let (sb, tb) = match s.get(i) {
            Some(b) => (b.s_m, b.t_s),
            None => (e.lap.distance_m, e.lap.lap_time_s),
        };
        let f = if sb > a.s_m {
            (x - a.s_m) / (sb - a.s_m)
        } else {
            0.0
        };
        a.t_s + f * (tb - a.t_s)
    };
    let tb: Vec<f64> = bounds.iter().map(|&i| t_at(sn[i])).collect();
    (0..bounds.len())
        .map(|r| {
            if r + 1 < bounds.len() {
                tb[r + 1] - tb[r]
            } else if c.closed {
                e.lap.lap_time_s - tb[r] + tb[0]
            } else {
                e.lap.lap_time_s - tb[r]
            }
        })
        .collect()
}

/// Line distance of every node (and the closing point) for offsets
/// `alpha`: cumulative chord length scaled to the line's length.
fn node_distances(c: &Corridor, alpha: &[f64], length_m: f64) -> Vec<f64> {
    let r = c.points(alpha);
    let n = r.len();
    let mut sn = vec![0.0; n + 1];
    for i in 1..=n {
        let (a, b) = (r[i - 1], r[i % n]);
        sn[i] = sn[i - 1] + (b[0] - a[0]).hypot(b[1] - a[1]);
    }
    let total = if c.closed { sn[n] } else { sn[n - 1] };
    let k = if total > 0.0 { length_m / total } else { 1.0 };
    sn.iter_mut().for_each(|v| *v *= k);
    sn
}

/// The curvature-Hessian diagonal is about `6 w / h^4` for node spacing
/// `h` and weight `w = h`: the scale the shift weight is set against.
fn mean_diag(c: &Corridor) -> f64 {
    let h = c.reference_length_m / c.len().max(1) as f64;
    6.0 / h.powi(3)
}

/// A trust weight whose step moves no node more than [`FIRST_STEP_M`]:
/// the step shrinks about as `1/mu`, so a few trial solves set the scale.
fn first_mu(c: &Corridor, alpha: &[f64], grad: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
    let n = c.len();
    let mut mu = 1.0;
    for _ in 0..4 {
        let m = vec![mu; n];
        let nu = vec![mu * SHIFT_WEIGHT * mean_diag(c); n];
        let (x, _) = mincurv::metric_step(&c.p, &c.normal, alpha, grad, &m, &nu, lo, hi, c.closed);
        let moved = x
            .iter()
            .zip(alpha)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if moved <= FIRST_STEP_M && moved > 0.3 * FIRST_STEP_M {
            break;
        }
        mu *= (moved / FIRST_STEP_M).max(1e-3);
    }
    mu.clamp(MU_MIN, MU_MAX)
}

/// `dT / d alpha_i` at the nodes: per-station sensitivities of the lap
/// spread onto the nodes (curvature by hat functions about each node,
/// length by the segment each station lies in), then through the
/// Jacobians of the second-difference node curvature `kappa_i = a_i .
/// (r_{i+1} - 2 r_i + r_{i-1})` (tangent frozen, as in [`mincurv`]) and of
/// the segment lengths `h_i = |r_{i+1} - r_i|`.
fn node_gradient(c: &Corridor, e: &Eval, env: &Envelope) -> Vec<f64> {
    let (dk, glen) = node_terms(c, e, env);
    let mut g = curvature_chain(c, &e.alpha, &dk);
    g.iter_mut().zip(&glen).for_each(|(a, b)| *a += b);
    g
}

/// The node curvature sensitivities `dT/d kappa_i` and the length part
/// of the gradient, `J_h^T dT/d h`.
fn node_terms(c: &Corridor, e: &Eval, env: &Envelope) -> (Vec<f64>, Vec<f64>) {
    let sens = sensitivity::lap_sensitivity(&e.lap, env);
    let n = c.len();
    let r = c.points(&e.alpha);
    let sn = node_distances(c, &e.alpha, e.lap.distance_m);
    // Station sums onto nodes, normalised by how much of each node's hat
    // (or segment) the stations cover: with stations every 2 m and nodes
    // every 3 m the plain sums alternate between nodes that catch two
    // stations and nodes that catch one, and the second difference of the
    // curvature chain turns that into a sawtooth gradient (on a circle
    // +-0.2 s/m per node around a true -0.0003).
    let mut dk = vec![0.0; n];
    let mut hat = vec![0.0; n];
    let mut dh = vec![0.0; n];
    let mut cover = vec![0.0; n];
    let samples = &e.lap.samples;
    let mut i = 0;
    for (m, smp) in samples.iter().enumerate() {
        while i + 1 < n && sn[i + 1] <= smp.s_m {
            i += 1;
        }
        let seg = (sn[i + 1] - sn[i]).max(1e-9);
        let f = ((smp.s_m - sn[i]) / seg).clamp(0.0, 1.0);
        let j = if c.closed {
            (i + 1) % n
        } else {
            (i + 1).min(n - 1)
        };
        let ds = if m + 1 < samples.len() {
            samples[m + 1].s_m - smp.s_m
        } else {
            e.lap.distance_m - smp.s_m
        };
        dk[i] += (1.0 - f) * sens.d_kappa[m];
        dk[j] += f * sens.d_kappa[m];
        hat[i] += (1.0 - f) * ds;
        hat[j] += f * ds;
        dh[i] += sens.d_ds[m] * ds;
        cover[i] += ds;
    }
    let segs = if c.closed { n } else { n - 1 };
    for k in 0..n {
        let left = match k {
            0 if c.closed => sn[n] - sn[n - 1],
            0 => 0.0,
            _ => sn[k] - sn[k - 1],
        };
        let right = if k < segs { sn[k + 1] - sn[k] } else { 0.0 };
        let width = 0.5 * (left + right);
        if hat[k] > 0.0 {
            dk[k] *= width / hat[k];
        }
        if cover[k] > 0.0 {
            dh[k] /= cover[k];
        }
    }
    let nrm = &c.normal;
    let mut g = vec![0.0; n];
    for i in 0..segs {
        let ip = (i + 1) % n;
        let d = [r[ip][0] - r[i][0], r[ip][1] - r[i][1]];
        let h = d[0].hypot(d[1]).max(1e-9);
        let u = [d[0] / h, d[1] / h];
        g[ip] += dh[i] * (u[0] * nrm[ip][0] + u[1] * nrm[ip][1]);
        g[i] -= dh[i] * (u[0] * nrm[i][0] + u[1] * nrm[i][1]);
    }
    (dk, g)
}

/// `J_kappa^T dk`: node curvature sensitivities to offset gradients, with
/// the exact derivative of the discrete curvature `kappa_i = (d1 x d2) /
/// |d1|^3`, `d1 = (r_{i+1} - r_{i-1}) / 2`, `d2 = r_{i+1} - 2 r_i +
/// r_{i-1}`. (Freezing the tangent, as the minimum-curvature QP does,
/// drops the `|d1|^-3` term and gets even the sign wrong for a uniform
/// shift: on a circle moving inwards shortens `d1` and tightens the
/// curvature, while the frozen form says it loosens.)
fn curvature_chain(c: &Corridor, alpha: &[f64], dk: &[f64]) -> Vec<f64> {
    let n = c.len();
    let r = c.points(alpha);
    let nrm = &c.normal;
    let mut g = vec![0.0; n];
    let rows: Vec<usize> = if c.closed {
        (0..n).collect()
    } else {
        (1..n - 1).collect()
    };
    let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
    for &i in &rows {
        let (im, ip) = ((i + n - 1) % n, (i + 1) % n);
        let d1 = [(r[ip][0] - r[im][0]) / 2.0, (r[ip][1] - r[im][1]) / 2.0];
        let d2 = [
            r[ip][0] - 2.0 * r[i][0] + r[im][0],
            r[ip][1] - 2.0 * r[i][1] + r[im][1],
        ];
        let len2 = (d1[0] * d1[0] + d1[1] * d1[1]).max(1e-18);
        let len3 = len2 * len2.sqrt();
        let k = cross(d1, d2) / len3;
        // (node, d(d1)/d alpha, d(d2)/d alpha) as multiples of its normal.
        for (j, e1, e2) in [(im, -0.5, 1.0), (i, 0.0, -2.0), (ip, 0.5, 1.0)] {
            let nv = nrm[j];
            let dd1 = [e1 * nv[0], e1 * nv[1]];
            let dd2 = [e2 * nv[0], e2 * nv[1]];
            let dkda = (cross(dd1, d2) + cross(d1, dd2)) / len3
                - 3.0 * k * (d1[0] * dd1[0] + d1[1] * dd1[1]) / len2;
            g[j] += dk[i] * dkda;
        }
    }
    g
}

/// The lap time of the line with offsets `alpha` driven at `step_m` and
/// its gradient `dT / d alpha` from the reconstructed adjoint (for checks
/// against finite differences).
pub fn lap_time_gradient(
    corridor: &Corridor,
    sim: &Simulator,
    env: &Envelope,
    alpha: &[f64],
    step_m: f64,
) -> Result<(f64, Vec<f64>), Error> {
    let e = evaluate(corridor, sim, alpha.to_vec(), step_m)?;
    let g = node_gradient(corridor, &e, env);
    Ok((e.lap.lap_time_s, g))
}
