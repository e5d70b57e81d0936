//! apex's own track format: a TOML list of segments (straights, circular
//! arcs and clothoid transitions) with widths, elevation change, banking and
//! grip per segment. The geometry is exact: curvature is what the author
//! wrote (constant on arcs, linear in `s` on transitions), heading is its
//! integral and the position is integrated analytically on straights and
//! arcs and by composite Simpson quadrature on clothoids. Every key is
//! documented in the README section "Tracks".

use super::{Station, Track, checks};
use crate::InputError;
use serde::Deserialize;
use std::f64::consts::PI;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrackFile {
    name: String,
    closed: bool,
    #[serde(default)]
    width_m: Option<f64>,
    #[serde(default)]
    start_speed_mps: Option<f64>,
    #[serde(default)]
    start_elevation_m: Option<f64>,
    #[serde(default)]
    sectors_m: Option<Vec<f64>>,
    #[serde(default)]
    station_step_m: Option<f64>,
    #[serde(default)]
    closure_tolerance_m: Option<f64>,
    #[serde(default)]
    closure_tolerance_deg: Option<f64>,
    #[serde(default)]
    allow_self_crossing: bool,
    #[serde(default)]
    segment: Vec<SegmentSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SegmentSpec {
    #[serde(rename = "type")]
    kind: String,
    length_m: Option<f64>,
    radius_m: Option<f64>,
    angle_deg: Option<f64>,
    direction: Option<String>,
    from_radius_m: Option<f64>,
    to_radius_m: Option<f64>,
    from_curvature_per_m: Option<f64>,
    to_curvature_per_m: Option<f64>,
    width_m: Option<f64>,
    width_left_m: Option<f64>,
    width_right_m: Option<f64>,
    elevation_change_m: Option<f64>,
    banking_deg: Option<f64>,
    grip_factor: Option<f64>,
    #[serde(default)]
    sector_start: bool,
}

/// Shortest segment accepted [m].
pub const MIN_SEGMENT_M: f64 = 0.001;

/// One resolved segment: curvature linear from `k0` to `k1` over `length`.
#[derive(Debug, Clone, Copy)]
struct Seg {
    length_m: f64,
    k0: f64,
    k1: f64,
    width_left_m: f64,
    width_right_m: f64,
    dz_m: f64,
    banking_rad: f64,
    grip: f64,
}

/// Start pose of a segment.
#[derive(Debug, Clone, Copy)]
struct Pose {
    x: f64,
    y: f64,
    psi: f64,
    z: f64,
}

impl Seg {
    fn kappa(&self, u: f64) -> f64 {
        self.k0 + (self.k1 - self.k0) * u / self.length_m
    }

    /// `psi(u) = psi0 + k0 u + (k1 - k0) u^2 / (2 L)`.
    fn heading(&self, psi0: f64, u: f64) -> f64 {
        psi0 + self.k0 * u + (self.k1 - self.k0) * u * u / (2.0 * self.length_m)
    }

    /// Position after `u` metres from `start`: exact for constant
    /// curvature (`x = (sin(psi) - sin(psi0)) / k`, ...), composite Simpson
    /// on `(cos psi, sin psi)` for a clothoid.
    fn pose(&self, start: Pose, u: f64) -> Pose {
        self.pose_between(start.psi, start, 0.0, u)
    }

    /// Position at `u1` from the pose `from` at `u0` on this segment, whose
    /// start heading is `psi0`: integrating only over `[u0, u1]` keeps the
    /// cost of the stations of a long clothoid proportional to its length
    /// (from the segment's start every time, it grew with the square).
    fn pose_between(&self, psi0: f64, from: Pose, u0: f64, u1: f64) -> Pose {
        let psi_a = self.heading(psi0, u0);
        let psi = self.heading(psi0, u1);
        let du = u1 - u0;
        let (dx, dy) = if (self.k1 - self.k0).abs() < 1e-15 {
            let k = self.k0;
            if k.abs() * du < 1e-9 {
                (du * psi_a.cos(), du * psi_a.sin())
            } else {
                ((psi.sin() - psi_a.sin()) / k, (psi_a.cos() - psi.cos()) / k)
            }
        } else {
            let m = (((du / 2.0).ceil() as usize).max(8)) * 2;
            let h = du / m as f64;
            let (mut sx, mut sy) = (0.0, 0.0);
            for j in 0..=m {
                let w = if j == 0 || j == m {
                    1.0
                } else if j % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                let p = self.heading(psi0, u0 + j as f64 * h);
                sx += w * p.cos();
                sy += w * p.sin();
            }
            (sx * h / 3.0, sy * h / 3.0)
        };
        Pose {
            x: from.x + dx,
            y: from.y + dy,
            psi,
            z: from.z + self.dz_m * du / self.length_m,
        }
    }
}

fn err(file: &str, place: impl Into<String>, msg: impl Into<String>) -> InputError {
    InputError::new(file, place, msg)
}

fn check_range(
    file: &str,
    key: &str,
    v: f64,
    lo: f64,
    hi: f64,
    lo_open: bool,
) -> Result<f64, InputError> {
    let ok = v.is_finite() && (if lo_open { v > lo } else { v >= lo }) && v <= hi;
    if ok {
        Ok(v)
    } else {
        Err(err(
            file,
            key,
            format!(
                "{v} is out of range; allowed: {}{lo}, {hi}]",
                if lo_open { "(" } else { "[" }
            ),
        ))
    }
}

fn require(file: &str, key: &str, v: Option<f64>, what: &str) -> Result<f64, InputError> {
    v.ok_or_else(|| err(file, key, format!("missing; {what}")))
}

fn direction_sign(file: &str, key: &str, d: Option<&str>) -> Result<f64, InputError> {
    match d {
        Some("left") => Ok(1.0),
        Some("right") => Ok(-1.0),
        Some(other) => Err(err(
            file,
            key,
            format!("`{other}` is not a direction; allowed: \"left\", \"right\""),
        )),
        None => Err(err(file, key, "missing; allowed: \"left\", \"right\"")),
    }
}

/// The segment (1-based, as in the messages) that holds distance `s`.
fn segment_at(seg_starts: &[f64], s: f64) -> usize {
    seg_starts.partition_point(|&s0| s0 <= s).max(1)
}

/// The plausibility checks of a parsed course (see [`checks`]): no
/// crossing that is not a bridge (unless `allow_self_crossing`), a closed
/// course that turns through a whole turn and is not degenerate, and (with
/// a car) every segment wide enough for it.
#[allow(clippy::too_many_arguments)]
fn check_course(
    file: &str,
    stations: &[Station],
    segs: &[Seg],
    seg_starts: &[f64],
    closed: bool,
    allow_self_crossing: bool,
    vehicle_width_m: Option<f64>,
) -> Result<(), InputError> {
    let pts: Vec<[f64; 2]> = stations.iter().map(|s| [s.x_m, s.y_m]).collect();
    let name = |i: usize| format!("segment[{}]", segment_at(seg_starts, stations[i].s_m));
    let crossing = if allow_self_crossing {
        Default::default()
    } else {
        checks::crossings(file, &pts, closed)?
    };
    if let Some((i, j)) = crossing.bad {
        return Err(err(
            file,
            name(i),
            format!(
                "the course crosses itself at {:.1} m and {:.1} m along the line (in {}): \
                 crossings closer than {} m along the line or shallower than {} deg are errors; \
                 set allow_self_crossing = true for a flat crossing such as a skidpad",
                stations[i].s_m,
                stations[j].s_m,
                name(j),
                checks::BRIDGE_MIN_SEPARATION_M,
                checks::BRIDGE_MIN_ANGLE_DEG
            ),
        ));
    }
    if closed {
        checks::check_closed_spread(file, "segment", &pts)?;
        // The exact turning of the segments, not the stations' sum.
        let turn: f64 = segs
            .iter()
            .map(|sg| 0.5 * (sg.k0 + sg.k1) * sg.length_m)
            .sum::<f64>()
            / (2.0 * PI);
        checks::check_closed_turning(file, "segment", turn, crossing.bridges, allow_self_crossing)?;
    }
    if let Some(w) = vehicle_width_m
        && let Some((i, width)) = checks::narrow_station(stations, w)
    {
        return Err(checks::width_error(file, &name(i), width, w));
    }
    Ok(())
}

/// Parse an apex TOML track (no car: widths are not checked against one).
pub fn parse(file: &str, text: &str) -> Result<Track, InputError> {
    parse_for(file, text, None)
}

/// The file-level keys with their defaults, checked.
struct FileOptions {
    default_width_m: f64,
    step_m: f64,
    closure_tolerance_m: f64,
    closure_tolerance_deg: f64,
    start_speed_mps: f64,
    start_elevation_m: f64,
}

fn file_options(file: &str, spec: &TrackFile) -> Result<FileOptions, InputError> {
    let default_width_m = match spec.width_m {
        Some(w) => check_range(file, "width_m", w, 0.0, 100.0, true)?,
        None => 10.0,
    };
    let step_m = match spec.station_step_m {
        Some(v) => check_range(file, "station_step_m", v, 0.0, 10.0, true)?,
        None => 1.0,
    };
    let closure_tolerance_m = match spec.closure_tolerance_m {
        Some(v) => check_range(file, "closure_tolerance_m", v, 0.0, 100.0, true)?,
        None => 1.0,
    };
    let closure_tolerance_deg = match spec.closure_tolerance_deg {
        Some(v) => check_range(file, "closure_tolerance_deg", v, 0.0, 45.0, true)?,
        None => 1.0,
    };
    let start_speed_mps = match (spec.start_speed_mps, spec.closed) {
        (Some(_), true) => {
            return Err(err(
                file,
                "start_speed_mps",
                "only allowed for open courses (closed = false); a closed lap starts at its own flying speed",
            ));
        }
        (Some(v), false) => check_range(file, "start_speed_mps", v, 0.0, 150.0, false)?,
        (None, _) => 0.0,
    };
    let start_elevation_m = match spec.start_elevation_m {
        Some(v) => check_range(file, "start_elevation_m", v, -1000.0, 9000.0, false)?,
        None => 0.0,
    };

    Ok(FileOptions {
        default_width_m,
        step_m,
        closure_tolerance_m,
        closure_tolerance_deg,
        start_speed_mps,
        start_elevation_m,
    })
}

/// Length and end curvatures `(length_m, k0, k1)` of segment `i` from its
/// type's keys.
fn segment_shape(file: &str, i: usize, sp: &SegmentSpec) -> Result<(f64, f64, f64), InputError> {
    let key = |k: &str| format!("segment[{}].{k}", i + 1);
    let shape = match sp.kind.as_str() {
        "straight" => {
            for (name, v) in [
                ("radius_m", sp.radius_m),
                ("angle_deg", sp.angle_deg),
                ("from_radius_m", sp.from_radius_m),
                ("to_radius_m", sp.to_radius_m),
            ] {
                if v.is_some() {
                    return Err(err(file, key(name), "not allowed on a straight"));
                }
            }
            let l = require(
                file,
                &key("length_m"),
                sp.length_m,
                "allowed: (0, 100000] m",
            )?;
            (
                check_range(file, &key("length_m"), l, 0.0, 1e5, true)?,
                0.0,
                0.0,
            )
        }
        "arc" => {
            if sp.length_m.is_some() {
                return Err(err(
                    file,
                    key("length_m"),
                    "not allowed on an arc; give radius_m and angle_deg",
                ));
            }
            let r = require(
                file,
                &key("radius_m"),
                sp.radius_m,
                "allowed: [1, 100000] m",
            )?;
            let r = check_range(file, &key("radius_m"), r, 1.0, 1e5, false)?;
            let a = require(
                file,
                &key("angle_deg"),
                sp.angle_deg,
                "allowed: (0, 3600] deg",
            )?;
            let a = check_range(file, &key("angle_deg"), a, 0.0, 3600.0, true)?;
            let sg = direction_sign(file, &key("direction"), sp.direction.as_deref())?;
            (r * a.to_radians(), sg / r, sg / r)
        }
        "transition" => {
            let l = require(
                file,
                &key("length_m"),
                sp.length_m,
                "allowed: (0, 100000] m",
            )?;
            let l = check_range(file, &key("length_m"), l, 0.0, 1e5, true)?;
            let by_radius = sp.from_radius_m.is_some() || sp.to_radius_m.is_some();
            let by_kappa = sp.from_curvature_per_m.is_some() || sp.to_curvature_per_m.is_some();
            if by_radius && by_kappa {
                return Err(err(
                    file,
                    key("from_radius_m"),
                    "give either from_/to_radius_m (with direction) or from_/to_curvature_per_m, not both",
                ));
            }
            if by_radius {
                let sg = direction_sign(file, &key("direction"), sp.direction.as_deref())?;
                let k = |name: &str, v: Option<f64>| -> Result<f64, InputError> {
                    match v {
                        None => Ok(0.0),
                        Some(r) => Ok(sg / check_range(file, &key(name), r, 1.0, 1e5, false)?),
                    }
                };
                (
                    l,
                    k("from_radius_m", sp.from_radius_m)?,
                    k("to_radius_m", sp.to_radius_m)?,
                )
            } else {
                if sp.direction.is_some() {
                    return Err(err(
                        file,
                        key("direction"),
                        "not used with signed from_/to_curvature_per_m (positive = left)",
                    ));
                }
                let k = |name: &str, v: Option<f64>| match v {
                    None => Ok(0.0),
                    Some(k) => check_range(file, &key(name), k, -1.0, 1.0, false),
                };
                (
                    l,
                    k("from_curvature_per_m", sp.from_curvature_per_m)?,
                    k("to_curvature_per_m", sp.to_curvature_per_m)?,
                )
            }
        }
        other => {
            return Err(err(
                file,
                key("type"),
                format!(
                    "`{other}` is not a segment type; allowed: \"straight\", \"arc\", \"transition\""
                ),
            ));
        }
    };
    Ok(shape)
}

/// Segment `i` resolved: its shape, widths (`default_width_m` where none
/// is given), elevation change, banking and grip, every key checked.
fn segment(
    file: &str,
    i: usize,
    sp: &SegmentSpec,
    default_width_m: f64,
) -> Result<Seg, InputError> {
    let key = |k: &str| format!("segment[{}].{k}", i + 1);
    let (length, k0, k1) = segment_shape(file, i, sp)?;
    // A segment shorter than a millimetre (an arc of 5e-324 deg) has no
    // length to divide by: its grade and positions would be NaN.
    if length < MIN_SEGMENT_M {
        let k = if sp.kind == "arc" {
            "angle_deg"
        } else {
            "length_m"
        };
        return Err(err(
            file,
            key(k),
            format!(
                "gives a segment {length:e} m long; a segment must be at least {MIN_SEGMENT_M} m long"
            ),
        ));
    }
    if sp.kind != "transition" {
        for (name, v) in [
            ("from_curvature_per_m", sp.from_curvature_per_m),
            ("to_curvature_per_m", sp.to_curvature_per_m),
        ] {
            if v.is_some() {
                return Err(err(file, key(name), "only allowed on a transition"));
            }
        }
    }
    if sp.kind == "straight" && sp.direction.is_some() {
        return Err(err(file, key("direction"), "not allowed on a straight"));
    }
    let (wl, wr) = match (sp.width_m, sp.width_left_m, sp.width_right_m) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
            return Err(err(
                file,
                key("width_m"),
                "give width_m or width_left_m/width_right_m, not both",
            ));
        }
        (Some(w), None, None) => {
            let w = check_range(file, &key("width_m"), w, 0.0, 100.0, true)?;
            (w / 2.0, w / 2.0)
        }
        (None, l, r) => {
            let side = |name: &str, v: Option<f64>| match v {
                Some(v) => check_range(file, &key(name), v, 0.0, 50.0, false),
                None => Ok(default_width_m / 2.0),
            };
            (side("width_left_m", l)?, side("width_right_m", r)?)
        }
    };
    let dz = match sp.elevation_change_m {
        Some(v) => check_range(
            file,
            &key("elevation_change_m"),
            v,
            -0.5 * length,
            0.5 * length,
            false,
        )?,
        None => 0.0,
    };
    let bank = match sp.banking_deg {
        Some(v) => check_range(file, &key("banking_deg"), v, -45.0, 45.0, false)?,
        None => 0.0,
    };
    let grip = match sp.grip_factor {
        // Below a tenth of the tyre's grip no road holds a car (a grip
        // of 5e-324 gave infinite axle utilisation).
        Some(v) => check_range(file, &key("grip_factor"), v, 0.1, 3.0, false)?,
        None => 1.0,
    };
    Ok(Seg {
        length_m: length,
        k0,
        k1,
        width_left_m: wl,
        width_right_m: wr,
        dz_m: dz,
        banking_rad: bank.to_radians(),
        grip,
    })
}

/// The closure error `(dx, dy)` to spread over a closed track's stations
/// (zero for an open course), or the error of a closed track that does not
/// close within the tolerances.
fn closure_error(
    file: &str,
    closed: bool,
    end: Pose,
    opts: &FileOptions,
) -> Result<(f64, f64), InputError> {
    let (z0, tol_m, tol_deg) = (
        opts.start_elevation_m,
        opts.closure_tolerance_m,
        opts.closure_tolerance_deg,
    );
    let (mut ex, mut ey) = (end.x, end.y);
    if closed {
        let dist = ex.hypot(ey);
        let dpsi = (end.psi + PI).rem_euclid(2.0 * PI) - PI;
        let dz = end.z - z0;
        if dist > tol_m || dpsi.to_degrees().abs() > tol_deg {
            return Err(err(
                file,
                "segment",
                format!(
                    "closed track does not close: the end is {dist:.3} m from the start \
                 (dx = {ex:.3} m, dy = {ey:.3} m) and its heading is off by {:.3} deg; \
                 allowed: {tol_m} m and {tol_deg} deg (closure_tolerance_m, closure_tolerance_deg)",
                    dpsi.to_degrees()
                ),
            ));
        }
        if dz.abs() > 0.5 {
            return Err(err(
                file,
                "segment",
                format!(
                    "closed track does not close in elevation: the elevation changes sum to {dz:.3} m; allowed: within 0.5 m of 0"
                ),
            ));
        }
    } else {
        ex = 0.0;
        ey = 0.0;
    }
    Ok((ex, ey))
}

/// Sector boundaries: the segments' `sector_start` marks and `sectors_m`,
/// sorted, without duplicates.
fn sector_bounds(
    file: &str,
    sector_starts: Vec<f64>,
    list: Option<&Vec<f64>>,
    total: f64,
) -> Result<Vec<f64>, InputError> {
    // Sectors.
    let mut sectors: Vec<f64> = sector_starts;
    if let Some(list) = list {
        for (k, &b) in list.iter().enumerate() {
            let b = check_range(file, &format!("sectors_m[{}]", k + 1), b, 0.0, total, true)?;
            if b >= total {
                return Err(err(
                    file,
                    format!("sectors_m[{}]", k + 1),
                    format!("{b} is out of range; allowed: (0, {total:.3}) m (the track length)"),
                ));
            }
            sectors.push(b);
        }
    }
    sectors.sort_by(f64::total_cmp);
    sectors.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    Ok(sectors)
}

/// Stations every `step` (at most) along the segments from their start
/// poses, with the closure error `(ex, ey)` spread linearly.
fn place_stations(
    segs: &[Seg],
    starts: &[Pose],
    total: f64,
    step: f64,
    closed: bool,
    (ex, ey): (f64, f64),
) -> Vec<Station> {
    // Stations.
    let nseg = ((total / step).ceil() as usize).max(if closed { 3 } else { 1 });
    let ds = total / nseg as f64;
    let count = if closed { nseg } else { nseg + 1 };
    let mut stations = Vec::with_capacity(count);
    let mut j = 0usize;
    let mut seg_s0 = 0.0;
    let mut last: Option<(usize, f64, Pose)> = None;
    for i in 0..count {
        let s = (i as f64 * ds).min(total);
        while j + 1 < segs.len() && s >= seg_s0 + segs[j].length_m - 1e-9 {
            seg_s0 += segs[j].length_m;
            j += 1;
        }
        let sg = &segs[j];
        let u = (s - seg_s0).clamp(0.0, sg.length_m);
        let p = match last {
            Some((lj, lu, lp)) if lj == j && lu <= u => sg.pose_between(starts[j].psi, lp, lu, u),
            _ => sg.pose(starts[j], u),
        };
        last = Some((j, u, p));
        let mut st = Station::new(s, sg.kappa(u));
        // Spread the (within-tolerance) closure error linearly so the drawn
        // line closes; curvature is untouched.
        let f = s / total;
        st.x_m = p.x - f * ex;
        st.y_m = p.y - f * ey;
        st.heading_rad = p.psi;
        st.z_m = p.z;
        st.grade = sg.dz_m / sg.length_m;
        st.banking_rad = sg.banking_rad;
        st.width_left_m = sg.width_left_m;
        st.width_right_m = sg.width_right_m;
        st.grip_factor = sg.grip;
        stations.push(st);
    }
    stations
}

/// Parse an apex TOML track for a car `vehicle_width_m` wide: every
/// segment must be at least the car plus [`checks::WIDTH_MARGIN_M`] each
/// side wide.
pub fn parse_for(
    file: &str,
    text: &str,
    vehicle_width_m: Option<f64>,
) -> Result<Track, InputError> {
    let spec: TrackFile = toml::from_str(text).map_err(|e| {
        let place = e
            .span()
            .map(|sp| {
                format!(
                    "line {}",
                    text[..sp.start.min(text.len())].lines().count().max(1)
                )
            })
            .unwrap_or_else(|| "toml".to_string());
        err(file, place, e.message().to_string())
    })?;
    if spec.segment.is_empty() {
        return Err(err(
            file,
            "segment",
            "a track needs at least one [[segment]]",
        ));
    }
    let opts = file_options(file, &spec)?;
    let mut segs = Vec::with_capacity(spec.segment.len());
    let mut sector_starts = Vec::new();
    let mut s_acc = 0.0;
    for (i, sp) in spec.segment.iter().enumerate() {
        if sp.sector_start && i > 0 {
            sector_starts.push(s_acc);
        }
        let sg = segment(file, i, sp, opts.default_width_m)?;
        s_acc += sg.length_m;
        segs.push(sg);
    }
    let total = s_acc;
    // Bound the work before doing it: the length, then the stations.
    checks::check_length(file, "segment", total)?;
    checks::check_station_count(file, "station_step_m", total, opts.step_m)?;

    // Segment start poses.
    let mut starts = Vec::with_capacity(segs.len() + 1);
    let mut pose = Pose {
        x: 0.0,
        y: 0.0,
        psi: 0.0,
        z: opts.start_elevation_m,
    };
    starts.push(pose);
    for sg in &segs {
        pose = sg.pose(pose, sg.length_m);
        starts.push(pose);
    }
    let closure = closure_error(file, spec.closed, pose, &opts)?;
    let sectors = sector_bounds(file, sector_starts, spec.sectors_m.as_ref(), total)?;
    let stations = place_stations(&segs, &starts, total, opts.step_m, spec.closed, closure);
    let seg_starts: Vec<f64> = segs
        .iter()
        .scan(0.0, |acc, sg| {
            let s0 = *acc;
            *acc += sg.length_m;
            Some(s0)
        })
        .collect();
    check_course(
        file,
        &stations,
        &segs,
        &seg_starts,
        spec.closed,
        spec.allow_self_crossing,
        vehicle_width_m,
    )?;
    Ok(Track {
        name: spec.name.clone(),
        source: file.to_string(),
        closed: spec.closed,
        length_m: total,
        stations,
        sectors_m: sectors,
        start_speed_mps: opts.start_speed_mps,
        raceline_length_m: None,
        centreline_length_m: None,
    })
}
