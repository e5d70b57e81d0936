//! From measured points to a smooth driven line: chord-length cubic spline,
//! uniform resampling, Whittaker smoothing (removes point noise before it is
//! differentiated twice), a second spline through the smoothed points and
//! analytic heading and curvature.

use super::Station;
use super::numeric::{CubicSpline, whittaker, whittaker_lambda};

/// Spacing of the intermediate uniform resampling used for smoothing [m].
pub const SMOOTHING_SPACING_M: f64 = 1.0;
/// Default half-power wavelength of the positional smoothing [m]. Point
/// noise of +-5 cm every 2 m would swing raw curvature by more than half of
/// 1/R on a 50 m circle; with 30 m the error stays under 3 % (a test), while
/// a 15 m hairpin given every 5 m keeps its radius to about 5 % (position
/// smoothing barely moves features that are long compared with the cutoff;
/// curvature is its second derivative, so short-wavelength noise is what
/// it removes).
pub const DEFAULT_SMOOTHING_CUTOFF_M: f64 = 30.0;

/// A smooth driven line sampled at uniform arc length.
#[derive(Debug, Clone)]
pub struct SmoothLine {
    pub closed: bool,
    pub length_m: f64,
    pub stations: Vec<Station>,
}

/// Fit a smooth line through `pts` (closed: the last point does not repeat
/// the first) and sample it every `step_m` metres (adjusted to divide the
/// length). `widths` are `(left, right)` per point, interpolated along the
/// line. `cutoff_m` is the smoothing wavelength (0 = interpolate exactly).
pub fn smooth_line(
    pts: &[[f64; 2]],
    widths: Option<&[[f64; 2]]>,
    closed: bool,
    cutoff_m: f64,
    step_m: f64,
) -> SmoothLine {
    // 1. Chord-length parametrisation of the raw points.
    let (t_raw, xr, yr, wr) = parametrise(pts, widths, closed);
    let total = *t_raw.last().unwrap_or(&0.0);
    let sx = CubicSpline::new(&t_raw, &xr, closed);
    let sy = CubicSpline::new(&t_raw, &yr, closed);
    // 2. Uniform resampling every ~1 m and smoothing.
    let nseg = ((total / SMOOTHING_SPACING_M).round() as usize).max(if closed { 8 } else { 4 });
    let h0 = total / nseg as f64;
    let count = if closed { nseg } else { nseg + 1 };
    let mut ux: Vec<f64> = (0..count).map(|i| sx.eval(i as f64 * h0).0).collect();
    let mut uy: Vec<f64> = (0..count).map(|i| sy.eval(i as f64 * h0).0).collect();
    if cutoff_m > 0.0 {
        let lambda = whittaker_lambda(cutoff_m, h0);
        ux = whittaker(&ux, lambda, closed);
        uy = whittaker(&uy, lambda, closed);
    }
    let smooth_pts: Vec<[f64; 2]> = ux.iter().zip(&uy).map(|(&x, &y)| [x, y]).collect();
    // 3. Spline through the smoothed points, sampled at the station step.
    let (t2, x2, y2, _) = parametrise(&smooth_pts, None, closed);
    let length = *t2.last().unwrap_or(&0.0);
    let sx2 = CubicSpline::new(&t2, &x2, closed);
    let sy2 = CubicSpline::new(&t2, &y2, closed);
    let segs = ((length / step_m.max(1e-3)).ceil() as usize).max(if closed { 3 } else { 1 });
    let ds = length / segs as f64;
    let n_out = if closed { segs } else { segs + 1 };
    let wl_spline = wr.as_ref().map(|w| lerp_table(&t_raw, &w.0));
    let wr_spline = wr.as_ref().map(|w| lerp_table(&t_raw, &w.1));
    let stations = (0..n_out)
        .map(|i| {
            let s = (i as f64 * ds).min(length);
            let (x, dx, ddx) = sx2.eval(s);
            let (y, dy, ddy) = sy2.eval(s);
            let speed2 = (dx * dx + dy * dy).max(1e-18);
            let kappa = (dx * ddy - dy * ddx) / speed2.powf(1.5);
            let mut st = Station::new(s, kappa);
            st.x_m = x;
            st.y_m = y;
            st.heading_rad = dy.atan2(dx);
            let frac = if length > 0.0 {
                s / length * total
            } else {
                0.0
            };
            if let (Some(l), Some(r)) = (&wl_spline, &wr_spline) {
                st.width_left_m = l.at(frac);
                st.width_right_m = r.at(frac);
            }
            st
        })
        .collect();
    SmoothLine {
        closed,
        length_m: length,
        stations,
    }
}

type Param = (Vec<f64>, Vec<f64>, Vec<f64>, Option<(Vec<f64>, Vec<f64>)>);

fn parametrise(pts: &[[f64; 2]], widths: Option<&[[f64; 2]]>, closed: bool) -> Param {
    let mut t = Vec::with_capacity(pts.len() + 1);
    let mut x = Vec::with_capacity(pts.len() + 1);
    let mut y = Vec::with_capacity(pts.len() + 1);
    let mut wl = Vec::new();
    let mut wr = Vec::new();
    let n = pts.len();
    let m = if closed { n + 1 } else { n };
    let mut acc = 0.0;
    for k in 0..m {
        let p = pts[k % n];
        if k > 0 {
            let q = pts[(k - 1) % n];
            // Coincident points would give a zero-length knot interval.
            acc += (p[0] - q[0]).hypot(p[1] - q[1]).max(1e-6);
        }
        t.push(acc);
        x.push(p[0]);
        y.push(p[1]);
        if let Some(w) = widths {
            wl.push(w[k % n][0]);
            wr.push(w[k % n][1]);
        }
    }
    let w = widths.map(|_| (wl, wr));
    (t, x, y, w)
}

struct LerpTable<'a> {
    t: &'a [f64],
    v: Vec<f64>,
}

fn lerp_table<'a>(t: &'a [f64], v: &[f64]) -> LerpTable<'a> {
    LerpTable { t, v: v.to_vec() }
}

impl LerpTable<'_> {
    fn at(&self, x: f64) -> f64 {
        let n = self.t.len();
        if n == 0 {
            return 0.0;
        }
        let x = x.clamp(self.t[0], self.t[n - 1]);
        let i = match self.t.binary_search_by(|v| v.total_cmp(&x)) {
            Ok(i) => return self.v[i],
            Err(i) => i.clamp(1, n - 1),
        };
        let (t0, t1) = (self.t[i - 1], self.t[i]);
        let f = if t1 > t0 { (x - t0) / (t1 - t0) } else { 0.0 };
        self.v[i - 1] + f * (self.v[i] - self.v[i - 1])
    }
}

/// Length of the polyline through `pts` (closed: including the closing
/// segment).
pub fn polyline_length(pts: &[[f64; 2]], closed: bool) -> f64 {
    let n = pts.len();
    let m = if closed { n } else { n.saturating_sub(1) };
    (0..m)
        .map(|i| {
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            (b[0] - a[0]).hypot(b[1] - a[1])
        })
        .sum()
}

/// The self-crossings of a line, sorted into bridges and errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Crossings {
    /// The first crossing that is not a bridge, as the first points of its
    /// two segments.
    pub bad: Option<(usize, usize)>,
    /// Crossings that are bridges (over/underpasses), each counted once
    /// (a crossing through a point touches up to four segment pairs).
    pub bridges: usize,
}

/// Self-crossings sorted into bridges and errors: two segments that meet
/// closer than `min_separation_m` apart along the line, or at less than
/// `min_angle_deg`, fold the line back on itself (points out of order),
/// whereas a clean crossing of far-apart parts of the lap at a real angle
/// is an over- or underpass (Suzuka's figure-eight) and is allowed.
pub fn classify_crossings(
    pts: &[[f64; 2]],
    closed: bool,
    min_separation_m: f64,
    min_angle_deg: f64,
) -> Result<Crossings, TooComplex> {
    let n = pts.len();
    let mut out = Crossings::default();
    if n < 3 {
        return Ok(out);
    }
    let mut s = vec![0.0; n + 1];
    for i in 0..n {
        let (a, b) = (pts[i], pts[(i + 1) % n]);
        s[i + 1] = s[i] + (b[0] - a[0]).hypot(b[1] - a[1]);
    }
    let total = if closed { s[n] } else { s[n - 1] };
    let mut last_bridge: Option<(usize, usize)> = None;
    for (i, j) in scan_crossings(pts, closed)? {
        let mut sep = (s[j] - s[i]).abs();
        if closed {
            sep = sep.min(total - sep);
        }
        let dir = |k: usize| {
            let (a, b) = (pts[k], pts[(k + 1) % n]);
            (b[1] - a[1]).atan2(b[0] - a[0])
        };
        let mut ang = (dir(i) - dir(j)).abs() % std::f64::consts::PI;
        ang = ang.min(std::f64::consts::PI - ang);
        if sep < min_separation_m || ang.to_degrees() < min_angle_deg {
            out.bad.get_or_insert((i, j));
        } else if !last_bridge.is_some_and(|(a, b)| i <= a + 2 && j.abs_diff(b) <= 2) {
            out.bridges += 1;
            last_bridge = Some((i, j));
        }
    }
    Ok(out)
}

/// The first self-crossing that is not a bridge (see
/// [`classify_crossings`]); a line too irregular to scan reports none.
pub fn find_bad_crossing(
    pts: &[[f64; 2]],
    closed: bool,
    min_separation_m: f64,
    min_angle_deg: f64,
) -> Option<(usize, usize)> {
    classify_crossings(pts, closed, min_separation_m, min_angle_deg)
        .ok()
        .and_then(|c| c.bad)
}

/// Most crossings collected by [`scan_crossings`]: a line with more is
/// folded beyond repair, and the first ones are enough to name.
pub const MAX_CROSSINGS: usize = 1000;
/// Work bound of [`scan_crossings`]: grid entries plus segment pairs
/// tested. A line whose segments are so uneven that this is exceeded (a
/// few kilometre-long segments among millimetre ones) is refused rather
/// than checked for minutes.
pub const MAX_CROSSING_WORK: usize = 50_000_000;

/// The crossing scan ran out of its work bound ([`MAX_CROSSING_WORK`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooComplex;

/// All pairs of non-adjacent polyline segments that cross or touch, as
/// indices of their first points (segment `i` runs from point `i` to
/// `i+1`), sorted, at most [`MAX_CROSSINGS`]. Uses a uniform grid (cells
/// about twice the median segment length, at most 2048 a side), so a
/// 100 000-point line is checked in milliseconds; the segment test is exact
/// ([`segments_meet`]).
pub fn scan_crossings(pts: &[[f64; 2]], closed: bool) -> Result<Vec<(usize, usize)>, TooComplex> {
    let n = pts.len();
    let nseg = if closed { n } else { n.saturating_sub(1) };
    if nseg < 2 || pts.iter().any(|p| !(p[0].is_finite() && p[1].is_finite())) {
        return Ok(Vec::new());
    }
    let seg = |i: usize| (pts[i], pts[(i + 1) % n]);
    let (mut xmin, mut ymin, mut xmax, mut ymax) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    let mut lens: Vec<f64> = Vec::with_capacity(nseg);
    for i in 0..nseg {
        let (a, b) = seg(i);
        xmin = xmin.min(a[0]).min(b[0]);
        ymin = ymin.min(a[1]).min(b[1]);
        xmax = xmax.max(a[0]).max(b[0]);
        ymax = ymax.max(a[1]).max(b[1]);
        lens.push((b[0] - a[0]).hypot(b[1] - a[1]));
    }
    let extent = (xmax - xmin).max(ymax - ymin).max(1e-9);
    let mid = lens.len() / 2;
    let median = *lens.select_nth_unstable_by(mid, f64::total_cmp).1;
    let cell = (2.0 * median).max(extent / 2048.0).max(1e-9);
    let nx = ((xmax - xmin) / cell) as usize + 1;
    let ny = ((ymax - ymin) / cell) as usize + 1;
    let mut work = 0usize;
    let mut grid: std::collections::BTreeMap<(usize, usize), Vec<usize>> = Default::default();
    for i in 0..nseg {
        let (a, b) = seg(i);
        let cx0 = ((a[0].min(b[0]) - xmin) / cell) as usize;
        let cx1 = (((a[0].max(b[0]) - xmin) / cell) as usize).min(nx - 1);
        let cy0 = ((a[1].min(b[1]) - ymin) / cell) as usize;
        let cy1 = (((a[1].max(b[1]) - ymin) / cell) as usize).min(ny - 1);
        work += (cx1 - cx0 + 1) * (cy1 - cy0 + 1);
        if work > MAX_CROSSING_WORK {
            return Err(TooComplex);
        }
        for cx in cx0..=cx1 {
            for cy in cy0..=cy1 {
                grid.entry((cx, cy)).or_default().push(i);
            }
        }
    }
    let mut found: Vec<(usize, usize)> = Vec::new();
    for list in grid.values() {
        work += list.len() * list.len().saturating_sub(1) / 2;
        if work > MAX_CROSSING_WORK {
            return Err(TooComplex);
        }
        for (k, &i) in list.iter().enumerate() {
            for &j in &list[k + 1..] {
                let (i, j) = (i.min(j), i.max(j));
                let adjacent = j == i + 1 || (closed && i == 0 && j == nseg - 1);
                if adjacent || i == j {
                    continue;
                }
                let (a, b) = seg(i);
                let (c, d) = seg(j);
                if segments_meet(a, b, c, d) {
                    found.push((i, j));
                }
            }
        }
        if found.len() > 4 * MAX_CROSSINGS {
            break;
        }
    }
    found.sort_unstable();
    found.dedup();
    found.truncate(MAX_CROSSINGS);
    Ok(found)
}

/// [`scan_crossings`], with a line beyond the work bound reporting no
/// crossings (callers that must know use `scan_crossings`).
pub fn find_self_crossings(pts: &[[f64; 2]], closed: bool) -> Vec<(usize, usize)> {
    scan_crossings(pts, closed).unwrap_or_default()
}

/// Whether the closed segments `ab` and `cd` have a point in common: a
/// proper crossing, a touch (an end on the other segment) or a collinear
/// overlap. Exact: the bounding boxes must overlap, and the orientation
/// signs come from Shewchuk's adaptive predicates (`robust::orient2d`), so
/// points of a straight line that rounding puts a hair off it are never
/// taken for a crossing, and a crossing exactly through a point is found.
pub fn segments_meet(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    if a[0].max(b[0]) < c[0].min(d[0])
        || c[0].max(d[0]) < a[0].min(b[0])
        || a[1].max(b[1]) < c[1].min(d[1])
        || c[1].max(d[1]) < a[1].min(b[1])
    {
        return false;
    }
    let p = |q: [f64; 2]| robust::Coord { x: q[0], y: q[1] };
    let sign = |x: f64| (x > 0.0) as i32 - (x < 0.0) as i32;
    let d1 = sign(robust::orient2d(p(c), p(d), p(a)));
    let d2 = sign(robust::orient2d(p(c), p(d), p(b)));
    let d3 = sign(robust::orient2d(p(a), p(b), p(c)));
    let d4 = sign(robust::orient2d(p(a), p(b), p(d)));
    // Both ends of one segment strictly on one side of the other: apart.
    // Otherwise they meet; with all four zero the segments are collinear
    // and, their boxes overlapping, overlap.
    d1 * d2 <= 0 && d3 * d4 <= 0
}

/// `sum kappa_i^2 ds_i` over the stations [1/m]: the bending energy of the
/// line, the quantity the minimum-curvature racing line minimises.
pub fn curvature_energy(stations: &[Station], length_m: f64, closed: bool) -> f64 {
    let n = stations.len();
    (0..n)
        .map(|i| {
            let ds = if i + 1 < n {
                stations[i + 1].s_m - stations[i].s_m
            } else if closed {
                length_m - stations[i].s_m
            } else {
                0.0
            };
            stations[i].curvature_per_m.powi(2) * ds
        })
        .sum()
}

/// Re-measure station widths against the raw points they were smoothed
/// from: each station is projected onto the raw polyline, its signed
/// lateral displacement `delta` (positive left) is measured, and its widths
/// become the raw widths there less the displacement (`left - delta`,
/// `right + delta`). Smoothing moves the line by up to decimetres in tight
/// corners; this keeps the track edges where the file put them.
/// `raw_widths` are `(left, right)` per raw point.
pub fn rebase_widths(
    raw: &[[f64; 2]],
    raw_widths: &[[f64; 2]],
    closed: bool,
    stations: &mut [Station],
) {
    let n = raw.len();
    let nseg = if closed { n } else { n.saturating_sub(1) };
    if nseg == 0 {
        return;
    }
    let mut hint: Option<usize> = None;
    for st in stations.iter_mut() {
        let q = [st.x_m, st.y_m];
        let window: Box<dyn Iterator<Item = usize>> = match hint {
            None => Box::new(0..nseg),
            Some(h) if closed => Box::new((0..101).map(move |k| (h + nseg - 50 + k) % nseg)),
            Some(h) => Box::new(h.saturating_sub(50)..(h + 51).min(nseg)),
        };
        // Nearest segment by squared distance (one square root per
        // station, not per candidate: this runs for every station of every
        // racing line checked against the edges).
        let mut best = (f64::INFINITY, 0usize, 0.0f64, 0.0f64);
        for i in window {
            let (a, b) = (raw[i], raw[(i + 1) % n]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let l2 = (dx * dx + dy * dy).max(1e-18);
            let t = (((q[0] - a[0]) * dx + (q[1] - a[1]) * dy) / l2).clamp(0.0, 1.0);
            let (ex, ey) = (q[0] - (a[0] + t * dx), q[1] - (a[1] + t * dy));
            let d2 = ex * ex + ey * ey;
            if d2 < best.0 {
                let side = dx * (q[1] - a[1]) - dy * (q[0] - a[0]);
                best = (d2, i, t, ex.hypot(ey) * side.signum());
            }
        }
        let (_, i, t, delta) = best;
        hint = Some(i);
        let (wa, wb) = (raw_widths[i], raw_widths[(i + 1) % n]);
        let wl = wa[0] + t * (wb[0] - wa[0]);
        let wr = wa[1] + t * (wb[1] - wa[1]);
        st.width_left_m = (wl - delta).max(0.0);
        st.width_right_m = (wr + delta).max(0.0);
    }
}
