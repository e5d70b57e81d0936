//! From a session's span to a [`Lap`]: distance, curvature, accelerations
//! and position from whatever the logger recorded.
//!
//! - Distance: a distance channel unwrapped across its resets; when speed is
//!   recorded too, the lap's distance is speed integrated over time
//!   (smooth, logged at a higher rate) scaled to the distance channel's lap
//!   total, as the OpenLAP importer does. Else integrated speed, else the
//!   GPS path length.
//! - Curvature `kappa(s)` is the kernel-weighted ratio over distance
//!   (Gaussian, sigma [`CURVATURE_SIGMA_M`]): `sum K r / sum K v` from the
//!   yaw rate, `sum K a_y / sum K v^2` from the lateral acceleration, or
//!   `sum K psi_dot / sum K v` with the GPS course rate; each sample weighs
//!   by the distance it covers, so standstill gives no spikes.
//! - Signs are checked against each other: lateral acceleration and yaw
//!   rate must turn the same way as the GPS path (left positive), and the
//!   longitudinal acceleration must correlate with `dv/dt`; a channel
//!   logged with the opposite convention is flipped (with a note).
//! - Channels the logger did not record are `NaN` and absent from the
//!   lap's [`ChannelSet`]; derived ones (acceleration from speed, ...) are
//!   present.

use super::laps::{LapSpan, gps_origin, to_local};
use super::{Channel, ChannelSet, LapSource, Q, Session, interp_at, resample};
use crate::InputError;
use crate::sim::{Lap, Limit, Sample};
use std::collections::BTreeMap;

/// Gaussian kernel width of the curvature estimate [m].
pub const CURVATURE_SIGMA_M: f64 = 5.0;
/// Speeds below this count as this in curvature denominators [m/s].
pub const SPEED_FLOOR_MPS: f64 = 2.0;
/// A GPS fix rate at or above this [Hz] makes the GPS path the default
/// curvature source.
pub const GPS_CURVATURE_MIN_HZ: f64 = 5.0;

/// Where a recorded lap's curvature comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CurvatureFrom {
    /// GPS path when logged at >= 5 Hz, else yaw rate, else lateral
    /// acceleration, else a slower GPS path.
    #[default]
    Auto,
    Gps,
    YawRate,
    LateralAccel,
}

impl CurvatureFrom {
    pub fn as_str(&self) -> &'static str {
        match self {
            CurvatureFrom::Auto => "auto",
            CurvatureFrom::Gps => "GPS path",
            CurvatureFrom::YawRate => "yaw rate / speed",
            CurvatureFrom::LateralAccel => "lateral acceleration / speed^2",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BuildOptions {
    pub curvature: CurvatureFrom,
}

/// `Limit` as the code apex writes in its channels (0 none, 1 front,
/// 2 rear, 3 power, 4 braking-front, 5 braking-rear, 6 top-speed,
/// 7 braking with both axles at their limit together).
pub fn limit_code(l: Limit) -> f64 {
    match l {
        Limit::None => 0.0,
        Limit::Front => 1.0,
        Limit::Rear => 2.0,
        Limit::Power => 3.0,
        Limit::BrakingFront => 4.0,
        Limit::BrakingRear => 5.0,
        Limit::TopSpeed => 6.0,
        Limit::Braking => 7.0,
    }
}

pub fn limit_from_code(c: f64) -> Limit {
    match c.round() as i64 {
        1 => Limit::Front,
        2 => Limit::Rear,
        3 => Limit::Power,
        4 => Limit::BrakingFront,
        5 => Limit::BrakingRear,
        6 => Limit::TopSpeed,
        7 => Limit::Braking,
        _ => Limit::None,
    }
}

/// Cumulative distance of the session on `t`, and the lap-distance resets.
/// Derives the speed from distance (or the GPS path) when it was not
/// logged. Refuses a session with neither speed, distance nor GPS.
pub fn session_distance(
    file: &str,
    t: &[f64],
    q: &mut BTreeMap<Q, Vec<f64>>,
    raw_distance: Option<(Vec<f64>, Vec<f64>)>,
    derived: &mut Vec<Q>,
    notes: &mut Vec<String>,
) -> Result<(Vec<f64>, Vec<f64>), InputError> {
    let mut resets = Vec::new();
    let s_cum = if let Some((td, d)) = raw_distance {
        let speed = q.get(&Q::Speed).cloned();
        let (cum, r) = unwrap_distance(&td, &d, |x| speed.as_ref().map(|v| interp_at(t, v, x)));
        resets = r;
        let c = resample(&td, &cum, t, false);
        q.insert(Q::Distance, c.clone());
        c
    } else if let Some(v) = q.get(&Q::Speed) {
        cumtrapz(t, v)
    } else if let Some(s) = gps_path_length(t, q) {
        notes.push("distance from the GPS path (no speed or distance channel)".into());
        s
    } else {
        return Err(InputError::new(
            file,
            "channels",
            "no speed, distance or GPS position channel; a lap needs speed or distance \
             (looked for e.g. `Ground Speed`, `GPS Speed`, `Speed`, `Lap Distance`, `GPS Latitude`)",
        ));
    };
    if let std::collections::btree_map::Entry::Vacant(e) = q.entry(Q::Speed) {
        e.insert(
            derivative(t, &s_cum, 0.5)
                .into_iter()
                .map(|x| x.max(0.0))
                .collect(),
        );
        derived.push(Q::Speed);
        notes.push("speed derived from distance".into());
    }
    Ok((s_cum, resets))
}

/// Unwrap a lap-distance channel into a cumulative one. A reset is a drop
/// of more than 50 m to under half the previous value; the crossing is
/// timed at `t_i - d_i / v` from the first sample after it.
fn unwrap_distance(
    t: &[f64],
    d: &[f64],
    speed_at: impl Fn(f64) -> Option<f64>,
) -> (Vec<f64>, Vec<f64>) {
    let mut cum = Vec::with_capacity(d.len());
    let mut resets = Vec::new();
    let mut acc = 0.0;
    for i in 0..d.len() {
        if i > 0 {
            let inc = d[i] - d[i - 1];
            if inc < -50.0 && d[i] < 0.5 * d[i - 1] {
                let dt = t[i] - t[i - 1];
                let v = speed_at(t[i]).filter(|v| *v > 0.5).or_else(|| {
                    (i >= 2 && t[i - 1] > t[i - 2])
                        .then(|| (d[i - 1] - d[i - 2]) / (t[i - 1] - t[i - 2]))
                        .filter(|v| *v > 0.5)
                });
                let tc = match v {
                    Some(v) => (t[i] - d[i].max(0.0) / v).clamp(t[i - 1], t[i]),
                    None => t[i],
                };
                resets.push(tc);
                acc += v.map(|v| v * (tc - t[i - 1])).unwrap_or(0.0) + d[i].max(0.0);
                let _ = dt;
            } else if inc > 0.0 {
                acc += inc;
            }
        }
        cum.push(acc);
    }
    (cum, resets)
}

fn gps_path_length(t: &[f64], q: &BTreeMap<Q, Vec<f64>>) -> Option<Vec<f64>> {
    let lat = q.get(&Q::Latitude)?;
    let lon = q.get(&Q::Longitude)?;
    let o = lat
        .iter()
        .zip(lon)
        .find(|(a, b)| a.is_finite() && b.is_finite())?;
    let o = (*o.0, *o.1);
    let mut s = Vec::with_capacity(t.len());
    let mut acc = 0.0;
    let mut prev: Option<(f64, f64)> = None;
    for i in 0..t.len() {
        if lat[i].is_finite() && lon[i].is_finite() {
            let p = to_local(o, lat[i], lon[i]);
            if let Some(pp) = prev {
                acc += (p.0 - pp.0).hypot(p.1 - pp.1);
            }
            prev = Some(p);
        }
        s.push(acc);
    }
    Some(s)
}

/// Trapezoidal integral of `v` over `t`, starting at 0.
pub fn cumtrapz(t: &[f64], v: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(t.len());
    let mut acc = 0.0;
    for i in 0..t.len() {
        if i > 0 {
            acc += 0.5 * (v[i] + v[i - 1]) * (t[i] - t[i - 1]);
        }
        out.push(acc);
    }
    out
}

/// Derivative of `y(t)` by the central difference over `±half_s` seconds.
pub fn derivative(t: &[f64], y: &[f64], half_s: f64) -> Vec<f64> {
    let n = t.len();
    let mut out = vec![0.0; n];
    let (mut a, mut b) = (0usize, 0usize);
    for i in 0..n {
        while a < i && t[i] - t[a] > half_s {
            a += 1;
        }
        while b + 1 < n && t[b + 1] - t[i] <= half_s {
            b += 1;
        }
        let (lo, hi) = (a.min(i), b.max(i));
        out[i] = if t[hi] > t[lo] {
            (y[hi] - y[lo]) / (t[hi] - t[lo])
        } else {
            0.0
        };
    }
    out
}

/// Kernel-weighted ratio `sum K num / max(sum K den, sum K floor)` over
/// distance `s` (sorted), Gaussian of width `sigma`.
pub fn kernel_ratio(s: &[f64], num: &[f64], den: &[f64], sigma: f64, floor: f64) -> Vec<f64> {
    let n = s.len();
    let reach = 3.0 * sigma;
    let mut out = vec![0.0; n];
    let (mut a, mut b) = (0usize, 0usize);
    for j in 0..n {
        while a < n && s[a] < s[j] - reach {
            a += 1;
        }
        while b < n && s[b] <= s[j] + reach {
            b += 1;
        }
        let (mut sn, mut sd, mut sw) = (0.0, 0.0, 0.0);
        for i in a..b {
            let u = (s[i] - s[j]) / sigma;
            let w = (-0.5 * u * u).exp();
            sn += w * num[i];
            sd += w * den[i];
            sw += w;
        }
        out[j] = if sw > 0.0 {
            sn / sd.max(sw * floor)
        } else {
            0.0
        };
    }
    out
}

/// Pearson correlation of two series over their finite pairs (0 if none).
fn corr(a: &[f64], b: &[f64]) -> f64 {
    let pairs: Vec<(f64, f64)> = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| (*x, *y))
        .collect();
    if pairs.len() < 3 {
        return 0.0;
    }
    let n = pairs.len() as f64;
    let (ma, mb) = pairs
        .iter()
        .fold((0.0, 0.0), |(p, q), (x, y)| (p + x / n, q + y / n));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in pairs {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    if saa > 0.0 && sbb > 0.0 {
        sab / (saa * sbb).sqrt()
    } else {
        0.0
    }
}

/// The lap's time grid: the span's ends plus every session sample inside.
fn lap_times(session: &Session, span: &LapSpan) -> Vec<f64> {
    let t = &session.t_s;
    let i0 = t.partition_point(|&x| x <= span.start_s);
    let i1 = t.partition_point(|&x| x < span.end_s);
    let mut tt = Vec::with_capacity(i1.saturating_sub(i0) + 2);
    tt.push(span.start_s);
    for &x in &t[i0..i1] {
        if x > tt[tt.len() - 1] + 1e-9 {
            tt.push(x);
        }
    }
    if span.end_s > tt[tt.len() - 1] + 1e-9 {
        tt.push(span.end_s);
    }
    tt
}

/// The session's quantity `q` on the lap's grid, if logged.
fn on(session: &Session, q: Q, tt: &[f64]) -> Option<Vec<f64>> {
    let v = session.get(q)?;
    Some(resample(&session.t_s, v, tt, q.is_discrete()))
}

/// Flip the logged yaw rate, lateral and longitudinal acceleration where
/// their sign convention disagrees with the GPS turn direction (`v psi'`)
/// or, without GPS, with each other and with `dv/dt`.
fn fix_signs(
    v: &[f64],
    dvdt: &[f64],
    psi_dot_gps: Option<&Vec<f64>>,
    yaw: &mut Option<Vec<f64>>,
    ay: &mut Option<Vec<f64>>,
    ax: &mut Option<Vec<f64>>,
) {
    // Sign conventions, checked against the GPS turn direction and dv/dt.
    if let Some(pd) = psi_dot_gps {
        if let Some(r) = yaw.as_mut()
            && corr(r, pd) < -0.3
        {
            r.iter_mut().for_each(|x| *x = -*x);
        }
        if let Some(a) = ay.as_mut() {
            let vpd: Vec<f64> = v.iter().zip(pd).map(|(v, p)| v * p).collect();
            if corr(a, &vpd) < -0.3 {
                a.iter_mut().for_each(|x| *x = -*x);
            }
        }
    } else if let (Some(r), Some(a)) = (yaw.as_mut(), ay.as_ref()) {
        let vr: Vec<f64> = v.iter().zip(r.iter()).map(|(v, r)| v * r).collect();
        if corr(a, &vr) < -0.3 {
            r.iter_mut().for_each(|x| *x = -*x);
        }
    }
    if let Some(a) = ax.as_mut()
        && corr(a, dvdt) < -0.3
    {
        a.iter_mut().for_each(|x| *x = -*x);
    }
}

/// A header field, trimmed, or `fallback` when it is empty.
fn display_name(x: &str, fallback: &str) -> String {
    if x.trim().is_empty() {
        fallback.to_string()
    } else {
        x.trim().to_string()
    }
}

/// The lap's path: GPS, else logged x/y, else integrated from the
/// curvature; marks `Position` in `set` when it was logged.
fn positions(
    session: &Session,
    tt: &[f64],
    xy_gps: Option<Vec<(f64, f64)>>,
    s: &[f64],
    kappa: &[f64],
    set: &mut ChannelSet,
) -> Vec<(f64, f64)> {
    match (xy_gps, on(session, Q::X, tt), on(session, Q::Y, tt)) {
        (Some(xy), _, _) => {
            set.insert(Channel::Position);
            xy
        }
        (None, Some(x), Some(y)) => {
            set.insert(Channel::Position);
            x.into_iter().zip(y).collect()
        }
        _ => integrate_path(s, kappa),
    }
}

/// Sector boundaries [m]: the session's split markers inside `span`.
fn sector_bounds(session: &Session, span: &LapSpan, tt: &[f64], s: &[f64]) -> Vec<f64> {
    session
        .split_markers
        .iter()
        .filter(|&&m| m > span.start_s && m < span.end_s)
        .map(|&m| interp_at(tt, s, m))
        .collect()
}

/// Build the [`Lap`] of `span`.
pub fn build_lap(
    session: &Session,
    span: &LapSpan,
    opts: &BuildOptions,
) -> Result<Lap, InputError> {
    let file = &session.file;
    let tt = lap_times(session, span);
    if tt.len() < 3 || span.lap_time_s() <= 0.0 {
        return Err(InputError::new(
            file,
            format!("lap {}", span.number),
            "the lap holds fewer than 3 samples",
        ));
    }
    let mut set = ChannelSet::EMPTY.with(Channel::Motion);
    let t_lap: Vec<f64> = tt.iter().map(|x| x - span.start_s).collect();
    let v: Vec<f64> = on(session, Q::Speed, &tt)
        .ok_or_else(|| InputError::new(file, format!("lap {}", span.number), "no speed"))?
        .into_iter()
        .map(|x| x.max(0.0))
        .collect();
    let s = lap_distance(session, span, &tt, &v);
    let distance = s[s.len() - 1];
    if distance < 1.0 {
        return Err(InputError::new(
            file,
            format!("lap {}", span.number),
            format!("the car covers {distance:.2} m in this lap; a lap needs to move"),
        ));
    }
    let dvdt = derivative(&t_lap, &v, 0.25);
    let xy_gps = gps_xy(session, &tt);
    let psi_dot_gps = xy_gps.as_ref().map(|xy| gps_course_rate(&t_lap, xy));
    let mut yaw = on(session, Q::YawRate, &tt);
    let mut ay = on(session, Q::LatAccel, &tt);
    let mut ax = on(session, Q::LongAccel, &tt);
    // Sign conventions, checked against the GPS turn direction and dv/dt.
    fix_signs(&v, &dvdt, psi_dot_gps.as_ref(), &mut yaw, &mut ay, &mut ax);
    let kappa = match on(session, Q::Curvature, &tt) {
        Some(k) => k,
        None => curvature(session, span, opts, &s, &v, &yaw, &ay, &psi_dot_gps)?,
    };
    set.insert(Channel::Curvature);
    let ax = ax.unwrap_or(dvdt);
    set.insert(Channel::LongAccel);
    let ay = ay.unwrap_or_else(|| v.iter().zip(&kappa).map(|(v, k)| v * v * k).collect());
    set.insert(Channel::LatAccel);
    let xy = positions(session, &tt, xy_gps, &s, &kappa, &mut set);
    let mut opt = |q: Q, c: Channel| -> Vec<f64> {
        match on(session, q, &tt) {
            Some(x) => {
                set.insert(c);
                x
            }
            None => vec![f64::NAN; tt.len()],
        }
    };
    let throttle = opt(Q::Throttle, Channel::Throttle);
    let brake = opt(Q::Brake, Channel::Brake);
    let gear = opt(Q::Gear, Channel::Gear);
    let rpm = opt(Q::Rpm, Channel::Rpm);
    let steer_wheel = opt(Q::Steering, Channel::SteerWheel);
    let steer_road = opt(Q::SteerRoad, Channel::SteerRoad);
    let af = opt(Q::AlphaFront, Channel::SlipAngles);
    let ar = opt(Q::AlphaRear, Channel::SlipAngles);
    let loads: Vec<Vec<f64>> = [Q::LoadFl, Q::LoadFr, Q::LoadRl, Q::LoadRr]
        .into_iter()
        .map(|q| opt(q, Channel::WheelLoads))
        .collect();
    let limit = opt(Q::LimitCode, Channel::Limit);
    let uf = opt(Q::UtilFront, Channel::Utilisation);
    let ur = opt(Q::UtilRear, Channel::Utilisation);
    let samples: Vec<Sample> = (0..tt.len())
        .map(|i| Sample {
            s_m: s[i],
            t_s: t_lap[i],
            x_m: xy[i].0,
            y_m: xy[i].1,
            curvature_per_m: kappa[i],
            v_mps: v[i],
            ax_mps2: ax[i],
            ay_mps2: ay[i],
            throttle: throttle[i],
            brake: brake[i],
            gear: if gear[i].is_finite() {
                gear[i].round().clamp(0.0, 20.0) as u8
            } else {
                0
            },
            rpm: rpm[i],
            alpha_f_deg: af[i],
            alpha_r_deg: ar[i],
            steer_road_deg: steer_road[i],
            steer_wheel_deg: steer_wheel[i],
            load_n: [loads[0][i], loads[1][i], loads[2][i], loads[3][i]],
            limit: if limit[i].is_finite() {
                limit_from_code(limit[i])
            } else {
                Limit::None
            },
            util_front: uf[i],
            util_rear: ur[i],
            // A logger records slip angles at best, never the tyres' peaks.
            alpha_f_peak_deg: f64::NAN,
            alpha_r_peak_deg: f64::NAN,
        })
        .collect();
    let sector_bounds_m = sector_bounds(session, span, &tt, &s);
    let mut lap = Lap {
        source: LapSource::Recorded {
            file: file.clone(),
            channels: set,
        },
        car_name: display_name(&session.meta.vehicle, "recorded car"),
        track_name: display_name(&session.meta.venue, "recorded track"),
        closed: span.complete,
        distance_m: distance,
        lap_time_s: span.lap_time_s(),
        samples,
        corners: Vec::new(),
        sector_bounds_m,
        sectors_s: Vec::new(),
        solve_time_ms: 0.0,
    };
    lap.detect_corners();
    lap.compute_sectors();
    Ok(lap)
}

/// Distance along the lap on the grid `tt` [m], non-decreasing from 0.
fn lap_distance(session: &Session, span: &LapSpan, tt: &[f64], v: &[f64]) -> Vec<f64> {
    let s0 = session.s_at(span.start_s);
    let from_channel: Vec<f64> = tt.iter().map(|&x| session.s_at(x) - s0).collect();
    let total = from_channel[from_channel.len() - 1];
    let speed_logged = !session.derived.contains(&Q::Speed);
    let mut s = if session.get(Q::Distance).is_some() && speed_logged {
        let integ = cumtrapz(tt, v);
        let ti = integ[integ.len() - 1];
        let ratio = if ti > 0.0 { total / ti } else { 0.0 };
        if (0.8..=1.25).contains(&ratio) {
            integ.into_iter().map(|x| x * ratio).collect()
        } else {
            from_channel
        }
    } else {
        from_channel
    };
    let mut m = 0.0f64;
    for x in s.iter_mut() {
        m = m.max(*x);
        *x = m;
    }
    s
}

/// GPS positions on the grid in local metres (session origin), when the
/// whole lap has fixes.
fn gps_xy(session: &Session, tt: &[f64]) -> Option<Vec<(f64, f64)>> {
    let o = gps_origin(session)?;
    let lat = on(session, Q::Latitude, tt)?;
    let lon = on(session, Q::Longitude, tt)?;
    if lat.iter().chain(&lon).any(|x| !x.is_finite()) {
        return None;
    }
    Some(
        lat.iter()
            .zip(&lon)
            .map(|(a, b)| to_local(o, *a, *b))
            .collect(),
    )
}

/// Course rate of the GPS path [rad/s]: the heading of the chord over
/// ±0.5 s, differentiated over ±0.25 s (unwrapped).
fn gps_course_rate(t: &[f64], xy: &[(f64, f64)]) -> Vec<f64> {
    let n = t.len();
    let mut psi = vec![0.0; n];
    let (mut a, mut b) = (0usize, 0usize);
    let mut last = 0.0f64;
    for i in 0..n {
        while a < i && t[i] - t[a] > 0.5 {
            a += 1;
        }
        while b + 1 < n && t[b + 1] - t[i] <= 0.5 {
            b += 1;
        }
        let (dx, dy) = (xy[b].0 - xy[a].0, xy[b].1 - xy[a].1);
        let h = if dx.hypot(dy) > 0.5 {
            dy.atan2(dx)
        } else {
            last
        };
        // Unwrap onto the previous heading.
        let mut d = h - last;
        while d > std::f64::consts::PI {
            d -= 2.0 * std::f64::consts::PI;
        }
        while d < -std::f64::consts::PI {
            d += 2.0 * std::f64::consts::PI;
        }
        last = if i == 0 { h } else { last + d };
        psi[i] = last;
    }
    derivative(t, &psi, 0.25)
}

#[allow(clippy::too_many_arguments)]
fn curvature(
    session: &Session,
    span: &LapSpan,
    opts: &BuildOptions,
    s: &[f64],
    v: &[f64],
    yaw: &Option<Vec<f64>>,
    ay: &Option<Vec<f64>>,
    psi_dot_gps: &Option<Vec<f64>>,
) -> Result<Vec<f64>, InputError> {
    let gps_rate = session
        .channels
        .iter()
        .filter(|c| c.maps_to == Some("latitude"))
        .map(|c| c.rate_hz)
        .next()
        .unwrap_or(0.0);
    let choice = match opts.curvature {
        CurvatureFrom::Auto => {
            if psi_dot_gps.is_some() && gps_rate >= GPS_CURVATURE_MIN_HZ {
                CurvatureFrom::Gps
            } else if yaw.is_some() {
                CurvatureFrom::YawRate
            } else if ay.is_some() {
                CurvatureFrom::LateralAccel
            } else {
                CurvatureFrom::Gps
            }
        }
        c => c,
    };
    let missing = |what: &str| {
        InputError::new(
            &session.file,
            format!("lap {}", span.number),
            format!("curvature from {what} needs that channel, which the file does not have"),
        )
    };
    let sigma = CURVATURE_SIGMA_M;
    Ok(match choice {
        CurvatureFrom::YawRate => {
            let r = yaw.as_ref().ok_or_else(|| missing("the yaw rate"))?;
            kernel_ratio(s, r, v, sigma, SPEED_FLOOR_MPS)
        }
        CurvatureFrom::LateralAccel => {
            let a = ay
                .as_ref()
                .ok_or_else(|| missing("the lateral acceleration"))?;
            let v2: Vec<f64> = v.iter().map(|x| x * x).collect();
            kernel_ratio(s, a, &v2, sigma, SPEED_FLOOR_MPS * SPEED_FLOOR_MPS)
        }
        CurvatureFrom::Gps | CurvatureFrom::Auto => {
            let p = psi_dot_gps.as_ref().ok_or_else(|| {
                InputError::new(
                    &session.file,
                    format!("lap {}", span.number),
                    "no channel gives the curvature: the file has no GPS position, yaw rate or lateral acceleration",
                )
            })?;
            kernel_ratio(s, p, v, sigma, SPEED_FLOOR_MPS)
        }
    })
}

/// Position by integrating heading `psi' = kappa` over `s` (midpoint rule).
pub fn integrate_path(s: &[f64], kappa: &[f64]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(s.len());
    let (mut x, mut y, mut psi) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..s.len() {
        if i > 0 {
            let ds = s[i] - s[i - 1];
            let dpsi = 0.5 * (kappa[i] + kappa[i - 1]) * ds;
            let mid = psi + 0.5 * dpsi;
            x += ds * mid.cos();
            y += ds * mid.sin();
            psi += dpsi;
        }
        out.push((x, y));
    }
    out
}
