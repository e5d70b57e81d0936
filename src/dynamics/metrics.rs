//! What a run says about the car: the standard measures of each
//! manoeuvre, computed from the time history alone.
//!
//! Step steer (ISO 7401 sec. 8): times from the instant the steer reaches
//! 50 % of its step; steady values the mean of the last 0.5 s; rise time
//! from 10 % to 90 % of the steady yaw rate; response time to 90 %; peak
//! response time to the yaw-rate peak; overshoot `(peak - steady)/steady`;
//! the yaw mode (natural frequency, damping) identified from the settling
//! part of the response by least squares, `e_{k+1} = A e_k` on the
//! deviations of `(v_y, r)` from their steady values, `lambda = ln(mu)/h`
//! for the eigenvalues `mu` of `A`.
//!
//! Sine (ISO 7401 sec. 9): gain and phase of yaw rate and lateral
//! acceleration against the steer at the input frequency, from Fourier
//! coefficients over the whole periods after the first.
//!
//! Sine with dwell (FMVSS 126 S5.2): the yaw-rate ratios at 1.0 s and
//! 1.75 s after the end of steer (<= 35 % and <= 20 % to pass), and the
//! lateral displacement 1.07 s after the beginning of steer (>= 1.83 m).
//!
//! Stability: divergent when the run spins or when `ln |dr/dt|` still grows
//! over the last 40 % of the constant-input part; the growth rate is the
//! divergence rate (for a linear car above its critical speed, the
//! positive eigenvalue).

use super::course::{Path, gate_excess};
use super::lanes::{Four, Lanes, Portable};
use super::manoeuvre::{Kind, Plan, Profile, SteerSource};
use super::params::{Params, eigen2};
use super::simulate::Sample;
use crate::format::KPH;
use serde::Serialize;

/// Every measure of a run. Sections that do not apply to the manoeuvre are `None`.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Metrics {
    pub entry_speed_kph: f64,
    pub final_speed_kph: f64,
    /// Entry speed less the lowest speed from the event on [km/h].
    pub speed_lost_kph: f64,
    pub max_lateral_accel_mps2: f64,
    pub max_beta_deg: f64,
    pub max_yaw_rate_deg_s: f64,
    /// Yaw rate against the bounded reference, from the event on.
    pub yaw_error_rms_deg_s: f64,
    pub yaw_error_max_deg_s: f64,
    /// Deviation from the path (path manoeuvres) or from the reference
    /// car's path (open-loop steer) [m].
    pub path_deviation_max_m: f64,
    pub path_deviation_final_m: f64,
    /// `v / r` at the end [m] (`None` when the car is going straight).
    pub final_path_radius_m: Option<f64>,
    /// Largest |d a_x/dt| from the event on, on a 10 ms central difference [m/s^3].
    pub peak_jerk_mps3: f64,
    /// Energy the tyres dissipated [kJ].
    pub tyre_energy_kj: f64,
    pub stable: bool,
    pub divergence_rate_per_s: Option<f64>,
    /// Time the ESP braked [s].
    pub esp_active_s: f64,
    pub step: Option<StepMetrics>,
    pub sine: Option<SineMetrics>,
    pub dwell: Option<DwellMetrics>,
    pub lanes: Option<LaneMetrics>,
    pub circle: Option<CircleMetrics>,
    pub ramp: Option<RampMetrics>,
    pub in_turn: Option<InTurnMetrics>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct StepMetrics {
    pub steer_road_deg: f64,
    pub steady_yaw_rate_deg_s: f64,
    pub steady_lateral_accel_mps2: f64,
    pub steady_beta_deg: f64,
    /// `r/delta` [1/s] and the linear model's `V/(L + K V^2)`.
    pub yaw_gain_per_s: f64,
    pub linear_yaw_gain_per_s: f64,
    pub rise_time_s: Option<f64>,
    pub response_time_s: Option<f64>,
    pub peak_time_s: Option<f64>,
    pub overshoot_pct: Option<f64>,
    pub lateral_accel_response_time_s: Option<f64>,
    pub yaw_frequency_hz: Option<f64>,
    pub yaw_damping: Option<f64>,
    /// The last 0.5 s varied by less than 0.5 % of the steady yaw rate.
    pub settled: bool,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct SineMetrics {
    pub frequency_hz: f64,
    /// Yaw-rate amplitude over steer amplitude [1/s].
    pub yaw_gain_per_s: f64,
    pub yaw_phase_lag_deg: f64,
    pub yaw_delay_ms: f64,
    /// Lateral-acceleration amplitude over steer amplitude [m/s^2 per rad].
    pub lateral_accel_gain: f64,
    pub lateral_accel_phase_lag_deg: f64,
    pub lateral_accel_delay_ms: f64,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct DwellMetrics {
    pub amplitude_wheel_deg: f64,
    pub peak_yaw_rate_deg_s: f64,
    pub yaw_ratio_1_0s_pct: f64,
    pub yaw_ratio_1_75s_pct: f64,
    pub lateral_displacement_m: f64,
    /// All three FMVSS 126 criteria hold.
    pub passes: bool,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct LaneMetrics {
    /// Furthest the footprint reached outside a lane [m] (0 = clean).
    pub gate_excess_max_m: f64,
    pub clean: bool,
    pub exit_speed_kph: f64,
    pub max_steer_wheel_deg: f64,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct CircleMetrics {
    pub radius_m: f64,
    /// Highest lateral acceleration held within 0.5 m of the circle.
    pub max_lateral_accel_mps2: f64,
    pub speed_at_max_kph: f64,
    pub steer_wheel_at_max_deg: f64,
    /// `d delta / d a_y` between 1 and 4 m/s^2 (ISO 4138).
    pub understeer_gradient_deg_per_g: Option<f64>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RampMetrics {
    pub max_lateral_accel_mps2: f64,
    pub steer_wheel_at_max_deg: f64,
    /// `d(delta - L r/v)/d a_y` between 1 and 4 m/s^2.
    pub understeer_gradient_deg_per_g: Option<f64>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct InTurnMetrics {
    pub action_s: f64,
    pub yaw_rate_before_deg_s: f64,
    pub yaw_rate_1s_deg_s: f64,
    /// `r(t + 1 s) / r(t)` and `r(t + 1 s) / (v(t + 1 s)/R)`: above 1 the
    /// car turns tighter than the circle (tuck-in, oversteer).
    pub yaw_ratio_1s: f64,
    pub yaw_ratio_to_path_1s: f64,
    pub beta_before_deg: f64,
    pub beta_1s_deg: f64,
    pub max_rear_slip_deg: f64,
    pub max_front_slip_deg: f64,
    pub path_radius_1s_m: Option<f64>,
    pub mean_decel_mps2: f64,
}

/// Index of the first sample at or after `t`.
fn index_at(samples: &[Sample], t: f64) -> usize {
    samples.partition_point(|s| s.t_s < t - 1e-9)
}

/// Value of `f` at time `t` by linear interpolation.
fn value_at(samples: &[Sample], t: f64, f: impl Fn(&Sample) -> f64) -> Option<f64> {
    let i = index_at(samples, t);
    if i >= samples.len() {
        return None;
    }
    if i == 0 {
        return Some(f(&samples[0]));
    }
    let (a, b) = (&samples[i - 1], &samples[i]);
    let w = (t - a.t_s) / (b.t_s - a.t_s).max(1e-12);
    Some(f(a) + w * (f(b) - f(a)))
}

/// First time from index `from` at which `f` reaches `level` (in the
/// direction of `level`'s sign), interpolated.
fn crossing(
    samples: &[Sample],
    from: usize,
    level: f64,
    f: impl Fn(&Sample) -> f64,
) -> Option<f64> {
    let sign = level.signum();
    for i in from.max(1)..samples.len() {
        let (a, b) = (sign * f(&samples[i - 1]), sign * f(&samples[i]));
        if a < sign * level && b >= sign * level {
            let w = (sign * level - a) / (b - a).max(1e-300);
            return Some(samples[i - 1].t_s + w * (samples[i].t_s - samples[i - 1].t_s));
        }
    }
    None
}

fn mean(samples: &[Sample], f: impl Fn(&Sample) -> f64) -> f64 {
    if samples.is_empty() {
        return 0.0;
    }
    samples.iter().map(f).sum::<f64>() / samples.len() as f64
}

/// All metrics of a run.
pub fn compute(p: &Params, plan: &Plan, samples: &[Sample]) -> Metrics {
    compute_inline(Portable, p, plan, samples)
}

/// [`compute`] inlined where it is called, with its per-sample passes
/// (`common`, `sine`, `stability`): the time loop's AVX2 copy then
/// compiles them for AVX2 as well (the same operations, so the same bits;
/// the loop's test compares the metrics of both copies).
#[inline(always)]
pub(super) fn compute_inline<L: Lanes>(
    l: L,
    p: &Params,
    plan: &Plan,
    samples: &[Sample],
) -> Metrics {
    let mut m = common(p, plan, samples);
    let completed = samples
        .last()
        .is_some_and(|s| s.t_s >= plan.duration_s - 1e-6);
    match plan.kind {
        Kind::StepSteer if completed => m.step = Some(step(p, plan, samples)),
        Kind::Sine => m.sine = sine(l, plan, samples),
        Kind::SineWithDwell => m.dwell = dwell(p, plan, samples),
        Kind::LaneChange | Kind::DoubleLaneChange => m.lanes = Some(lanes(p, plan, samples)),
        Kind::Circle => m.circle = Some(circle(p, plan, samples)),
        Kind::RampSteer => m.ramp = Some(ramp(p, samples)),
        Kind::BrakeInTurn | Kind::ThrottleOff => m.in_turn = in_turn(plan, samples),
        _ => {}
    }
    let (stable, rate) = stability(plan, samples);
    m.stable = stable;
    m.divergence_rate_per_s = rate;
    m
}

/// Measures every run has, in one pass over the samples (each sample is
/// several cache lines; one pass reads them once instead of once per measure).
#[inline(always)]
fn common(p: &Params, plan: &Plan, samples: &[Sample]) -> Metrics {
    let Some(last) = samples.last() else {
        return Metrics::default();
    };
    let h = if samples.len() > 1 {
        samples[1].t_s - samples[0].t_s
    } else {
        p.options.step_s
    };
    let n = samples.len();
    let ev = index_at(samples, plan.event_s).min(n - 1);
    // sqrt rather than hypot: no overflow is possible here, and it is a
    // fifth of the cost over ten thousand samples.
    let speed2 = |s: &Sample| s.vx_mps * s.vx_mps + s.vy_mps * s.vy_mps;
    let speed = |s: &Sample| speed2(s).sqrt();
    let lag = ((0.01 / h).round() as usize).max(1);
    let jerk = ev.max(lag)..n.saturating_sub(lag);
    let mut deviation = Deviations::new(plan, samples);
    let (mut err2, mut err_max, mut dev_max, mut dev_last) = (0.0, 0.0f64, 0.0f64, 0.0);
    let (mut min_speed2, mut peak_jerk) = (f64::INFINITY, 0.0f64);
    let (mut ay_max, mut beta_max, mut r_max) = (0.0f64, 0.0f64, 0.0f64);
    let (mut tyre_power, mut esp) = (0.0, 0usize);
    for (i, s) in samples.iter().enumerate() {
        let dev = deviation.at(i);
        dev_last = dev;
        if i >= ev {
            let e = (s.yaw_rate_rad_s - s.yaw_rate_ref_rad_s).to_degrees();
            err2 += e * e;
            err_max = max_of(err_max, e.abs());
            dev_max = max_of(dev_max, dev.abs());
            // The smallest square: sqrt is monotone, so its root (taken
            // once, below) is the smallest speed, to the bit.
            min_speed2 = min_of(min_speed2, speed2(s));
        }
        ay_max = max_of(ay_max, s.ay_mps2.abs());
        // In radians, converted once: the conversion is a multiplication
        // by a positive constant, whose rounding keeps the order, so the
        // largest converted value is the converted largest one.
        beta_max = max_of(beta_max, s.beta_rad.abs());
        r_max = max_of(r_max, s.yaw_rate_rad_s.abs());
        tyre_power += s.tyre_power_w;
        esp += usize::from(s.esp_active);
    }
    let min_speed = min_speed2.sqrt();
    // The jerk over its own range in a pass of its own (the samples `lag`
    // behind and ahead zipped: no range test or bounds check per sample).
    if jerk.start < jerk.end {
        let behind = &samples[jerk.start - lag..jerk.end - lag];
        let ahead = &samples[jerk.start + lag..jerk.end + lag];
        for (a, b) in behind.iter().zip(ahead) {
            peak_jerk = max_of(peak_jerk, (b.ax_mps2 - a.ax_mps2).abs() / (b.t_s - a.t_s));
        }
    }
    Metrics {
        entry_speed_kph: speed(&samples[ev]) * KPH,
        final_speed_kph: speed(last) * KPH,
        speed_lost_kph: (speed(&samples[ev]) - min_speed) * KPH,
        max_lateral_accel_mps2: ay_max,
        max_beta_deg: beta_max.to_degrees(),
        max_yaw_rate_deg_s: r_max.to_degrees(),
        yaw_error_rms_deg_s: (err2 / (n - ev) as f64).sqrt(),
        yaw_error_max_deg_s: err_max,
        path_deviation_max_m: dev_max,
        path_deviation_final_m: dev_last,
        final_path_radius_m: (last.yaw_rate_rad_s.abs() > 1e-3)
            .then(|| speed(last) / last.yaw_rate_rad_s.abs()),
        peak_jerk_mps3: peak_jerk,
        tyre_energy_kj: -tyre_power * h / 1000.0,
        esp_active_s: esp as f64 * h,
        ..Default::default()
    }
}

/// `acc.max(x)` for a running maximum `acc` that is not NaN (it starts
/// finite or infinite and only ever takes a value of `x` that compared
/// larger): a NaN `x` fails the comparison and leaves `acc`, as
/// `f64::max` does, in one comparison instead of its NaN handling. The
/// values compared here are magnitudes (never -0).
#[inline(always)]
fn max_of(acc: f64, x: f64) -> f64 {
    if x > acc { x } else { acc }
}

/// `acc.min(x)` likewise (see [`max_of`]).
#[inline(always)]
fn min_of(acc: f64, x: f64) -> f64 {
    if x < acc { x } else { acc }
}

/// Per-sample deviation: from the plan's path when the driver follows
/// one, otherwise from the reference car's trajectory (see [`Deviations`]).
pub fn path_deviations(plan: &Plan, samples: &[Sample]) -> Vec<f64> {
    let mut d = Deviations::new(plan, samples);
    (0..samples.len()).map(|i| d.at(i)).collect()
}

/// The deviation of each sample in turn: from the plan's path when the
/// driver follows one, otherwise from the reference car's trajectory: the
/// distance to the nearest of its recorded positions, found by walking
/// from the previous nearest one downhill in distance (both trajectories
/// are smooth and advance together, so the nearest point moves with the
/// run). Samples are visited in order.
struct Deviations<'a> {
    samples: &'a [Sample],
    /// Nearest reference point so far; `None` = the recorded path deviation.
    near: Option<usize>,
}

impl<'a> Deviations<'a> {
    fn new(plan: &Plan, samples: &'a [Sample]) -> Deviations<'a> {
        let recorded =
            matches!(plan.steer, SteerSource::Driver { .. }) || plan.path != Path::Straight;
        Deviations {
            samples,
            near: (!recorded).then_some(0),
        }
    }

    /// The deviation of sample `i` (called for `i = 0, 1, ...`).
    #[inline(always)]
    fn at(&mut self, i: usize) -> f64 {
        let samples = self.samples;
        let s = &samples[i];
        let Some(mut near) = self.near else {
            return s.path_deviation_m;
        };
        let d2 = |k: usize| {
            let q = &samples[k];
            (q.ref_x_m - s.x_m).powi(2) + (q.ref_y_m - s.y_m).powi(2)
        };
        // Each distance computed once (the walk stops at the first that
        // does not improve; a NaN stops it, as a failed comparison).
        let mut best = d2(near);
        let from = near;
        while near + 1 < samples.len() {
            let next = d2(near + 1);
            if next <= best {
                near += 1;
                best = next;
            } else {
                break;
            }
        }
        // After a step forward the point behind is the previous best,
        // not nearer: the walk back would stop at once.
        while near > 0 && near == from {
            let prev = d2(near - 1);
            if prev < best {
                near -= 1;
                best = prev;
            } else {
                break;
            }
        }
        self.near = Some(near);
        best.sqrt()
    }
}

/// Step-steer measures (see the module doc).
fn step(p: &Params, plan: &Plan, samples: &[Sample]) -> StepMetrics {
    let last_t = samples.last().map(|s| s.t_s).unwrap_or(0.0);
    let tail = &samples[index_at(samples, last_t - 0.5)..];
    let r_ss = mean(tail, |s| s.yaw_rate_rad_s);
    let ay_ss = mean(tail, |s| s.ay_mps2);
    let vy_ss = mean(tail, |s| s.vy_mps);
    let beta_ss = mean(tail, |s| s.beta_rad);
    let v_ss = mean(tail, |s| s.vx_mps);
    let steer = plan.steer_amplitude_rad;
    let spread = tail
        .iter()
        .map(|s| (s.yaw_rate_rad_s - r_ss).abs())
        .fold(0.0, f64::max);
    let t0 = plan.event_s;
    let start = index_at(samples, t0);
    let t10 = crossing(samples, start.saturating_sub(1), 0.1 * r_ss, |s| {
        s.yaw_rate_rad_s
    });
    let t90 = crossing(samples, start, 0.9 * r_ss, |s| s.yaw_rate_rad_s);
    let (peak_i, peak) = samples[start..]
        .iter()
        .enumerate()
        .map(|(i, s)| (i + start, s.yaw_rate_rad_s * r_ss.signum()))
        .fold(
            (start, f64::NEG_INFINITY),
            |a, b| if b.1 > a.1 { b } else { a },
        );
    let ay90 = crossing(samples, start, 0.9 * ay_ss, |s| s.ay_mps2);
    // The steer is constant from here on: the free response.
    let steady_from = match plan.steer {
        SteerSource::Open(Profile::Step {
            t0,
            amplitude,
            rate,
        }) => t0 + amplitude.abs() / rate,
        _ => t0,
    };
    let mode = identify_mode(samples, index_at(samples, steady_from), vy_ss, r_ss);
    StepMetrics {
        steer_road_deg: steer.to_degrees(),
        steady_yaw_rate_deg_s: r_ss.to_degrees(),
        steady_lateral_accel_mps2: ay_ss,
        steady_beta_deg: beta_ss.to_degrees(),
        yaw_gain_per_s: r_ss / steer,
        linear_yaw_gain_per_s: p.linear_yaw_gain(v_ss),
        rise_time_s: t10.zip(t90).map(|(a, b)| b - a),
        response_time_s: t90.map(|t| t - t0),
        // A peak is one when it overshoots by more than 0.1 %.
        peak_time_s: (peak > 1.001 * r_ss.abs()).then(|| samples[peak_i].t_s - t0),
        overshoot_pct: (r_ss.abs() > 1e-9).then(|| (peak / r_ss.abs() - 1.0).max(0.0) * 100.0),
        lateral_accel_response_time_s: ay90.map(|t| t - t0),
        yaw_frequency_hz: mode.map(|m| m.0),
        yaw_damping: mode.map(|m| m.1),
        settled: spread < 5e-3 * r_ss.abs().max(1e-6),
    }
}

/// Natural frequency [Hz] and damping of the `(v_y, r)` response from
/// `from` on: least-squares `A` in `e_{k+1} = A e_k`, then `lambda = ln(mu)/h`;
/// a real pair gives `w_n = sqrt(l1 l2)`, `zeta = -(l1 + l2)/(2 w_n)`.
pub fn identify_mode(samples: &[Sample], from: usize, vy_ss: f64, r_ss: f64) -> Option<(f64, f64)> {
    if from + 20 >= samples.len() {
        return None;
    }
    let h = samples[from + 1].t_s - samples[from].t_s;
    let e = |s: &Sample| [s.vy_mps - vy_ss, s.yaw_rate_rad_s - r_ss];
    let e0 = e(&samples[from]);
    let scale = e0[0].abs().max(e0[1].abs()).max(1e-12);
    // Use the part of the decay well above the numerical noise.
    let end = samples[from..]
        .iter()
        .position(|s| {
            let d = e(s);
            d[0].abs().max(d[1].abs()) < 1e-4 * scale
        })
        .map(|i| from + i)
        .unwrap_or(samples.len())
        .min(from + (3.0 / h) as usize);
    if end < from + 20 {
        return None;
    }
    let (mut sxx, mut syx) = ([[0.0; 2]; 2], [[0.0; 2]; 2]);
    for k in from..end - 1 {
        let x = e(&samples[k]);
        let y = e(&samples[k + 1]);
        for i in 0..2 {
            for j in 0..2 {
                sxx[i][j] += x[i] * x[j];
                syx[i][j] += y[i] * x[j];
            }
        }
    }
    let det = sxx[0][0] * sxx[1][1] - sxx[0][1] * sxx[1][0];
    if det.abs() < 1e-300 {
        return None;
    }
    let inv = [
        [sxx[1][1] / det, -sxx[0][1] / det],
        [-sxx[1][0] / det, sxx[0][0] / det],
    ];
    let a = |i: usize, j: usize| syx[i][0] * inv[0][j] + syx[i][1] * inv[1][j];
    let mu = eigen2(a(0, 0), a(0, 1), a(1, 0), a(1, 1));
    let lambda = mu.map(|(re, im)| {
        let modulus = re.hypot(im);
        ((modulus.ln()) / h, im.atan2(re) / h)
    });
    if lambda.iter().any(|l| !l.0.is_finite()) {
        return None;
    }
    let (wn, zeta) = if lambda[0].1.abs() > 1e-12 {
        let wn = lambda[0].0.hypot(lambda[0].1);
        (wn, -lambda[0].0 / wn)
    } else {
        let prod = lambda[0].0 * lambda[1].0;
        if prod <= 0.0 {
            return None;
        }
        let wn = prod.sqrt();
        (wn, -(lambda[0].0 + lambda[1].0) / (2.0 * wn))
    };
    Some((wn / (2.0 * std::f64::consts::PI), zeta))
}

/// Complex Fourier coefficients of the `N` signals of `f` at frequency
/// `freq` over `[t0, t1)`, in one pass. The basis `(sin w t, cos w t)`
/// advances by the rotation through `w h` from sample to sample of the
/// (uniform) grid, anchored afresh with a full sine every
/// [`FOURIER_ANCHOR`] samples and wherever the spacing is not `h`: each
/// rotation adds a few ulps of rounding, so the basis stays within about
/// 1e-13 of the exact one (tested), six orders below the metrics' digits,
/// for one sine per 64 samples instead of one per sample.
///
/// The `N <= 4` signals are accumulated in the lanes of `l` (each lane
/// the same sums in the same order as a scalar accumulator), and the
/// samples in `[t0, t1)` found by bisection (the times increase).
#[inline(always)]
fn fourier<const N: usize, L: Lanes>(
    l: L,
    samples: &[Sample],
    t0: f64,
    t1: f64,
    freq: f64,
    f: impl Fn(&Sample) -> [f64; N],
) -> [(f64, f64); N] {
    const { assert!(N <= 4) };
    let w = 2.0 * std::f64::consts::PI * freq;
    let (mut re, mut im) = (l.splat(0.0), l.splat(0.0));
    let h = match samples {
        [a, b, ..] => b.t_s - a.t_s,
        _ => 0.0,
    };
    // The Cephes sine (a few ulps from the library's, a third of its cost).
    let (sin_h, cos_h) = crate::vehicle::fastmath::sin_cos(w * h);
    let (mut sin, mut cos, mut t_prev, mut since) = (0.0, 1.0, f64::NAN, FOURIER_ANCHOR);
    let from = samples.partition_point(|s| s.t_s < t0);
    let to = samples.partition_point(|s| s.t_s < t1).max(from);
    for s in &samples[from..to] {
        if since >= FOURIER_ANCHOR || (s.t_s - t_prev - h).abs() > 1e-9 * h {
            (sin, cos) = crate::vehicle::fastmath::sin_cos(w * s.t_s);
            since = 0;
        } else {
            (sin, cos) = (sin * cos_h + cos * sin_h, cos * cos_h - sin * sin_h);
        }
        since += 1;
        t_prev = s.t_s;
        let v = f(s);
        let v = l.load(std::array::from_fn(|i| if i < N { v[i] } else { 0.0 }));
        re = re + v * l.splat(cos);
        im = im - v * l.splat(sin);
    }
    let (re, im) = (re.to_array(), im.to_array());
    std::array::from_fn(|i| (re[i], im[i]))
}

/// Samples between fresh sines of the Fourier basis (see [`fourier`]).
const FOURIER_ANCHOR: usize = 64;

/// Gain and phase lag of `y` against the steer `x` (Fourier coefficients
/// at the input frequency) [deg, positive = lagging].
fn gain_phase(x: (f64, f64), y: (f64, f64)) -> (f64, f64) {
    let gain = y.0.hypot(y.1) / x.0.hypot(x.1).max(1e-300);
    let lag = (x.1.atan2(x.0) - y.1.atan2(y.0)).to_degrees();
    let lag = (lag + 180.0).rem_euclid(360.0) - 180.0;
    (gain, lag)
}

#[inline(always)]
fn sine<L: Lanes>(l: L, plan: &Plan, samples: &[Sample]) -> Option<SineMetrics> {
    let f = plan.frequency_hz;
    let period = 1.0 / f;
    let t0 = plan.event_s + period;
    let end = samples.last()?.t_s;
    let periods = ((end - t0) / period + 1e-6).floor();
    if periods < 1.0 {
        return None;
    }
    let t1 = t0 + periods * period;
    let [x, yaw, ay] = fourier(l, samples, t0, t1, f, |s| {
        [s.steer_rad, s.yaw_rate_rad_s, s.ay_mps2]
    });
    let (yg, yl) = gain_phase(x, yaw);
    let (ag, al) = gain_phase(x, ay);
    Some(SineMetrics {
        frequency_hz: f,
        yaw_gain_per_s: yg,
        yaw_phase_lag_deg: yl,
        yaw_delay_ms: yl / 360.0 * period * 1000.0,
        lateral_accel_gain: ag,
        lateral_accel_phase_lag_deg: al,
        lateral_accel_delay_ms: al / 360.0 * period * 1000.0,
    })
}

fn dwell(p: &Params, plan: &Plan, samples: &[Sample]) -> Option<DwellMetrics> {
    let SteerSource::Open(Profile::SineDwell {
        t0,
        amplitude,
        freq,
        dwell,
    }) = plan.steer
    else {
        return None;
    };
    let cos = t0 + 1.0 / freq + dwell;
    let reversal = t0 + 0.5 / freq;
    // The first yaw-rate peak of the second (opposite) lobe.
    let sign = -amplitude.signum();
    let from = index_at(samples, reversal);
    let mut peak = 0.0;
    for s in &samples[from.min(samples.len())..] {
        let r = sign * s.yaw_rate_rad_s;
        if r > peak {
            peak = r;
        } else if peak > 0.0 && r < 0.95 * peak {
            break;
        }
    }
    let ratio = |t: f64| {
        value_at(samples, t, |s| sign * s.yaw_rate_rad_s).map(|r| 100.0 * r / peak.max(1e-9))
    };
    let r1 = ratio(cos + 1.0).unwrap_or(f64::NAN);
    let r175 = ratio(cos + 1.75).unwrap_or(f64::NAN);
    let y0 = value_at(samples, t0, |s| s.y_m).unwrap_or(0.0);
    let disp = value_at(samples, t0 + 1.07, |s| s.y_m).map(|y| (y - y0) * amplitude.signum());
    let disp = disp.unwrap_or(f64::NAN);
    Some(DwellMetrics {
        amplitude_wheel_deg: amplitude.abs().to_degrees() * p.steering_ratio(),
        peak_yaw_rate_deg_s: peak.to_degrees(),
        yaw_ratio_1_0s_pct: r1,
        yaw_ratio_1_75s_pct: r175,
        lateral_displacement_m: disp,
        passes: r1 <= 35.0 && r175 <= 20.0 && disp >= 1.83,
    })
}

fn lanes(p: &Params, plan: &Plan, samples: &[Sample]) -> LaneMetrics {
    let Path::Lanes(course) = &plan.path else {
        return LaneMetrics::default();
    };
    let (a, b) = (p.vm.a_m, p.vm.b_m);
    let excess = samples
        .iter()
        .map(|s| gate_excess(&course.gates, s.x_m, s.y_m, s.psi_rad, a, b, p.width_m))
        .fold(0.0, f64::max);
    let exit = samples
        .iter()
        .find(|s| s.x_m >= course.end_x_m)
        .or(samples.last())
        .map(|s| s.vx_mps.hypot(s.vy_mps) * KPH)
        .unwrap_or(0.0);
    LaneMetrics {
        gate_excess_max_m: excess,
        clean: excess <= 0.0,
        exit_speed_kph: exit,
        max_steer_wheel_deg: samples
            .iter()
            .map(|s| s.steer_rad.abs().to_degrees() * p.steering_ratio())
            .fold(0.0, f64::max),
    }
}

/// Least-squares slope of `y` against `x`.
fn slope(points: &[(f64, f64)]) -> Option<f64> {
    if points.len() < 10 {
        return None;
    }
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 1e-12).then(|| sxy / sxx)
}

/// Understeer gradient [deg/g] from `delta - L/R` against `a_y` in 1..4 m/s^2.
fn gradient_deg_per_g(p: &Params, samples: &[Sample]) -> Option<f64> {
    let l = p.vm.wheelbase_m;
    let pts: Vec<(f64, f64)> = samples
        .iter()
        .filter(|s| s.ay_mps2.abs() >= 1.0 && s.ay_mps2.abs() <= 4.0 && s.vx_mps > 1.0)
        .map(|s| {
            let sign = s.ay_mps2.signum();
            let kinematic = l * s.yaw_rate_rad_s / s.vx_mps;
            (s.ay_mps2.abs(), sign * (s.steer_rad - kinematic))
        })
        .collect();
    slope(&pts).map(|k| k.to_degrees() * crate::G_MPS2)
}

fn circle(p: &Params, plan: &Plan, samples: &[Sample]) -> CircleMetrics {
    let on: Vec<&Sample> = samples
        .iter()
        .filter(|s| s.path_deviation_m.abs() <= 0.5)
        .collect();
    let best = on
        .iter()
        .max_by(|a, b| a.ay_mps2.abs().total_cmp(&b.ay_mps2.abs()))
        .copied();
    CircleMetrics {
        radius_m: plan.radius_m.unwrap_or(0.0),
        max_lateral_accel_mps2: best.map(|s| s.ay_mps2.abs()).unwrap_or(0.0),
        speed_at_max_kph: best.map(|s| s.vx_mps * KPH).unwrap_or(0.0),
        steer_wheel_at_max_deg: best
            .map(|s| s.steer_rad.to_degrees() * p.steering_ratio())
            .unwrap_or(0.0),
        understeer_gradient_deg_per_g: gradient_deg_per_g(p, samples),
    }
}

fn ramp(p: &Params, samples: &[Sample]) -> RampMetrics {
    let best = samples
        .iter()
        .max_by(|a, b| a.ay_mps2.abs().total_cmp(&b.ay_mps2.abs()));
    RampMetrics {
        max_lateral_accel_mps2: best.map(|s| s.ay_mps2.abs()).unwrap_or(0.0),
        steer_wheel_at_max_deg: best
            .map(|s| s.steer_rad.to_degrees() * p.steering_ratio())
            .unwrap_or(0.0),
        understeer_gradient_deg_per_g: gradient_deg_per_g(p, samples),
    }
}

fn in_turn(plan: &Plan, samples: &[Sample]) -> Option<InTurnMetrics> {
    let t0 = plan.event_s;
    let radius = plan.radius_m?;
    let before = &samples[index_at(samples, t0 - 0.2)..index_at(samples, t0)];
    let r0 = mean(before, |s| s.yaw_rate_rad_s);
    let beta0 = mean(before, |s| s.beta_rad);
    let at = |f: &dyn Fn(&Sample) -> f64| value_at(samples, t0 + 1.0, f);
    let r1 = at(&|s| s.yaw_rate_rad_s);
    let v1 = at(&|s| s.vx_mps.hypot(s.vy_mps));
    let after = &samples[index_at(samples, t0).min(samples.len())..];
    let sign = r0.signum();
    let max_slip = |axle: usize| {
        after
            .iter()
            .map(|s| (sign * s.alpha_axle_rad[axle]).to_degrees())
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let v0 = samples
        .get(index_at(samples, t0))
        .map(|s| s.vx_mps.hypot(s.vy_mps))
        .unwrap_or(0.0);
    let t_end = samples.last()?.t_s.min(t0 + 1.0);
    let v_end = value_at(samples, t_end, |s| s.vx_mps.hypot(s.vy_mps)).unwrap_or(v0);
    Some(InTurnMetrics {
        action_s: t0,
        yaw_rate_before_deg_s: r0.to_degrees(),
        yaw_rate_1s_deg_s: r1.map(f64::to_degrees).unwrap_or(f64::NAN),
        yaw_ratio_1s: r1.map(|r| r / r0).unwrap_or(f64::NAN),
        yaw_ratio_to_path_1s: r1
            .zip(v1)
            .map(|(r, v)| r.abs() / (v / radius))
            .unwrap_or(f64::NAN),
        beta_before_deg: beta0.to_degrees(),
        beta_1s_deg: at(&|s| s.beta_rad).map(f64::to_degrees).unwrap_or(f64::NAN),
        max_rear_slip_deg: max_slip(1),
        max_front_slip_deg: max_slip(0),
        path_radius_1s_m: r1
            .zip(v1)
            .and_then(|(r, v)| (r.abs() > 1e-3).then(|| v / r.abs())),
        mean_decel_mps2: (v0 - v_end) / (t_end - t0).max(1e-9),
    })
}

/// Whether the run is stable, and its divergence rate when not.
///
/// A run that spins is divergent. With a constant input after the event
/// (the step steer), the free response decides: `ln |dr/dt|` is fitted by
/// least squares from 0.5 s after the input settles (the fast mode has
/// died out) until the motion leaves the small-perturbation range (speed
/// off by 1 %, sideslip beyond 5 deg) or the run ends; a positive slope
/// above 0.05 1/s is divergence at that rate (for a linear car above its
/// critical speed, the positive eigenvalue).
#[inline(always)]
fn stability(plan: &Plan, samples: &[Sample]) -> (bool, Option<f64>) {
    let n = samples.len();
    if n < 50 {
        return (true, None);
    }
    let spun = samples
        .last()
        .is_some_and(|s| s.beta_rad.abs() > 45f64.to_radians() || s.yaw_rate_rad_s.abs() > 5.0);
    let steady_from = match plan.steer {
        SteerSource::Open(Profile::Step {
            t0,
            amplitude,
            rate,
        }) if plan.kind == Kind::StepSteer => Some(t0 + amplitude.abs() / rate),
        _ => None,
    };
    let rate = steady_from.and_then(|t| growth_rate(samples, index_at(samples, t + 0.5)));
    let growing = rate.is_some_and(|g| g > 0.05);
    if spun || growing {
        (false, rate.filter(|g| *g > 0.05))
    } else {
        (true, None)
    }
}

/// Least-squares slope of `ln |dr/dt|` from sample `from` while the motion
/// stays a small perturbation (see [`stability`]).
fn growth_rate(samples: &[Sample], from: usize) -> Option<f64> {
    let start = samples.get(from)?;
    let v0 = start.vx_mps;
    let end = samples[from..]
        .iter()
        .position(|s| (s.vx_mps - v0).abs() > 0.01 * v0 || s.beta_rad.abs() > 5f64.to_radians())
        .map(|i| from + i)
        .unwrap_or(samples.len());
    let pts: Vec<(f64, f64)> = (from.max(1)..end)
        .filter_map(|i| {
            let dr = (samples[i].yaw_rate_rad_s - samples[i - 1].yaw_rate_rad_s)
                / (samples[i].t_s - samples[i - 1].t_s);
            (dr.abs() > 1e-9).then(|| (samples[i].t_s, dr.abs().ln()))
        })
        .collect();
    let span = pts.last()?.0 - pts.first()?.0;
    if span < 0.5 {
        return None;
    }
    slope(&pts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rotated_fourier_basis_agrees_with_direct_sines() {
        // 10 s at 1 kHz of a 1 Hz signal (the benchmark's grid) and an
        // irregular frequency: the coefficients against those from a
        // library sine at every sample.
        for freq in [1.0, 0.7, 3.3] {
            let w = 2.0 * std::f64::consts::PI * freq;
            let samples: Vec<Sample> = (0..=10_000)
                .map(|k| {
                    let t = k as f64 * 1e-3;
                    Sample {
                        t_s: t,
                        yaw_rate_rad_s: 0.3 * (w * t - 0.4).sin() + 0.01,
                        ..Default::default()
                    }
                })
                .collect();
            let [got] = fourier(Portable, &samples, 1.0, 9.0, freq, |s| [s.yaw_rate_rad_s]);
            let (mut re, mut im) = (0.0, 0.0);
            for s in samples.iter().filter(|s| s.t_s >= 1.0 && s.t_s < 9.0) {
                re += s.yaw_rate_rad_s * (w * s.t_s).cos();
                im -= s.yaw_rate_rad_s * (w * s.t_s).sin();
            }
            let scale = re.hypot(im);
            assert!(
                (got.0 - re).abs() < 1e-12 * scale && (got.1 - im).abs() < 1e-12 * scale,
                "{freq} Hz: {got:?} vs ({re}, {im})"
            );
        }
    }

    /// Samples of a known linear system `e_{k+1} = A e_k` around a steady state.
    fn decay(a: [[f64; 2]; 2], h: f64, n: usize) -> Vec<Sample> {
        let mut e = [0.3, -0.2];
        (0..n)
            .map(|k| {
                let s = Sample {
                    t_s: k as f64 * h,
                    vy_mps: 1.0 + e[0],
                    yaw_rate_rad_s: 0.5 + e[1],
                    ..Default::default()
                };
                e = [
                    a[0][0] * e[0] + a[0][1] * e[1],
                    a[1][0] * e[0] + a[1][1] * e[1],
                ];
                s
            })
            .collect()
    }

    #[test]
    fn identify_mode_recovers_a_damped_oscillation() {
        // Continuous mode w_n = 2 pi 1.5 rad/s, zeta = 0.4, sampled at 1 ms:
        // the discrete matrix is exp(A h) of a companion system.
        let (wn, zeta, h) = (2.0 * std::f64::consts::PI * 1.5, 0.4, 1e-3);
        let (sig, wd) = (-zeta * wn, wn * (1.0 - zeta * zeta).sqrt());
        // exp(A h) for A with eigenvalues sig +- i wd, in real Jordan form.
        let (c, s) = ((wd * h).cos(), (wd * h).sin());
        let g = (sig * h).exp();
        let a = [[g * c, -g * s], [g * s, g * c]];
        let samples = decay(a, h, 3000);
        let (f, z) = identify_mode(&samples, 0, 1.0, 0.5).unwrap();
        assert!((f - 1.5).abs() < 1e-9, "{f}");
        assert!((z - 0.4).abs() < 1e-9, "{z}");
    }

    #[test]
    fn identify_mode_recovers_an_overdamped_pair() {
        let h = 1e-3;
        let (l1, l2) = (-3.0f64, -12.0f64);
        let a = [[(l1 * h).exp(), 0.0], [0.0, (l2 * h).exp()]];
        let (f, z) = identify_mode(&decay(a, h, 2000), 0, 1.0, 0.5).unwrap();
        let wn = (l1 * l2).sqrt();
        assert!((f - wn / (2.0 * std::f64::consts::PI)).abs() < 1e-9);
        assert!((z - (-(l1 + l2) / (2.0 * wn))).abs() < 1e-9);
    }
}
