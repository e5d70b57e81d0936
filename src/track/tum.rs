//! TUM racetrack-database CSVs (github.com/TUMFTM/racetrack-database):
//! centrelines with track widths (`# x_m,y_m,w_tr_right_m,w_tr_left_m`),
//! from which a minimum-curvature racing line is computed, and racing lines
//! (`# x_m,y_m`), driven as given.

use super::corridor::{Corridor, Edges};
use super::geometry::{self, DEFAULT_SMOOTHING_CUTOFF_M, SmoothLine, smooth_line};
use super::mincurv;
use super::{LoadOptions, Track, checks};
use crate::InputError;

/// Spacing of the racing-line optimisation nodes [m] (Heilmeier et al. use
/// about 3 m too).
pub const OPTIMISATION_STEP_M: f64 = 3.0;
/// Station spacing of imported tracks [m].
pub const STATION_STEP_M: f64 = 1.0;
/// Clearance kept to the track edge besides half the car width [m] (the
/// default of [`LoadOptions::margin_m`]).
pub const MARGIN_M: f64 = 0.3;
pub use super::corridor::{CLEARANCE_ROUNDS, CLEARANCE_TOLERANCE_M};

/// A point farther than this many median point spacings from both of its
/// neighbours, where the line doubles back through it, is an outlier (see
/// [`find_outlier`]).
pub const OUTLIER_SPACINGS: f64 = 10.0;

/// The first outlier point: one that is farther than [`OUTLIER_SPACINGS`]
/// median spacings from both neighbours *and* where the detour through it
/// is more than twice the direct distance between the neighbours (the line
/// turns back by more than about 120 degrees there). The second condition
/// keeps sparsely sampled straights legal (a lone point on a straight is
/// far from both neighbours but lies between them); a stray point that
/// leaves the line and returns fails both. In the TUM database the nearest
/// neighbour of every point is at most 1.07 median spacings away.
///
/// An endpoint of an open line has one neighbour; it is an outlier when it
/// is that far from it while the line without it would close (a lap whose
/// first or last row is stray).
pub fn find_outlier(xy: &[[f64; 2]], closed: bool, median: f64) -> Option<usize> {
    let n = xy.len();
    let limit = OUTLIER_SPACINGS * median.max(1e-9);
    let d = |a: usize, b: usize| (xy[a][0] - xy[b][0]).hypot(xy[a][1] - xy[b][1]);
    (0..n).find(|&i| {
        if !closed && (i == 0 || i + 1 == n) {
            if n < 4 {
                return false;
            }
            let (nb, far_end, other) = if i == 0 {
                (1, n - 1, 1)
            } else {
                (n - 2, 0, n - 2)
            };
            return d(i, nb) > limit && d(other, far_end) <= 3.0 * median;
        }
        let (a, b) = ((i + n - 1) % n, (i + 1) % n);
        let (da, db) = (d(i, a), d(i, b));
        da.min(db) > limit && da + db > 2.0 * d(a, b)
    })
}

/// Points read from a CSV with their file row numbers (1-based lines).
#[derive(Debug, Clone)]
pub struct Points {
    pub xy: Vec<[f64; 2]>,
    /// `(left, right)` widths [m], for centrelines.
    pub widths: Option<Vec<[f64; 2]>>,
    pub rows: Vec<usize>,
    pub closed: bool,
    /// Crossings that are bridges (over/underpasses), for the turning check.
    pub bridges: usize,
}

/// A line that turns back through more than this at one point reverses on
/// itself (a cusp) [deg]; the TUM database turns at most a few degrees per
/// point.
pub const MAX_POINT_TURN_DEG: f64 = 170.0;

/// The first point where the line reverses on itself (turns through more
/// than [`MAX_POINT_TURN_DEG`]).
fn find_reversal(xy: &[[f64; 2]], closed: bool) -> Option<usize> {
    let n = xy.len();
    let range = if closed { 0..n } else { 1..n.saturating_sub(1) };
    range.into_iter().find(|&i| {
        let (a, b, c) = (xy[(i + n - 1) % n], xy[i], xy[(i + 1) % n]);
        let (u, v) = ([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
        let cross = u[0] * v[1] - u[1] * v[0];
        let dot = u[0] * v[0] + u[1] * v[1];
        cross.atan2(dot).abs().to_degrees() > MAX_POINT_TURN_DEG
    })
}

/// Column names of a TUM CSV, in order.
const TUM_COLUMNS: [&str; 4] = ["x_m", "y_m", "w_tr_right_m", "w_tr_left_m"];

/// One data row's `ncols` values (the rest 0): numbers, finite, widths
/// not negative.
fn parse_row(file: &str, row: usize, line: &str, ncols: usize) -> Result<[f64; 4], InputError> {
    let names = TUM_COLUMNS;
    let fields: Vec<&str> = line.split(',').map(str::trim).collect();
    if fields.len() != ncols {
        return Err(InputError::new(
            file,
            format!("row {row}"),
            format!(
                "expected {ncols} columns ({}), found {}; allowed: exactly {ncols}",
                names[..ncols].join(","),
                fields.len()
            ),
        ));
    }
    let mut v = [0.0f64; 4];
    for c in 0..ncols {
        let x: f64 = fields[c].parse().map_err(|_| {
            InputError::new(
                file,
                format!("row {row}"),
                format!(
                    "column `{}`: `{}` is not a number",
                    names[c],
                    crate::error::quote(fields[c])
                ),
            )
        })?;
        if !x.is_finite() {
            return Err(InputError::new(
                file,
                format!("row {row}"),
                format!("column `{}`: {x} is not finite", names[c]),
            ));
        }
        if c >= 2 && x < 0.0 {
            return Err(InputError::new(
                file,
                format!("row {row}"),
                format!(
                    "column `{}`: width {x} is negative; allowed: >= 0 m",
                    names[c]
                ),
            ));
        }
        v[c] = x;
    }
    Ok(v)
}

/// The line's shape checks: no outlier point, no crossing that is not a
/// bridge, no reversal. Returns the bridges.
fn check_shape(
    file: &str,
    xy: &[[f64; 2]],
    rows: &[usize],
    closed: bool,
    median: f64,
) -> Result<usize, InputError> {
    if let Some(i) = find_outlier(xy, closed, median) {
        let n = xy.len();
        let d = |a: usize, b: usize| (xy[a][0] - xy[b][0]).hypot(xy[a][1] - xy[b][1]);
        let near = if i == 0 {
            d(0, 1)
        } else if i + 1 == n {
            d(i, i - 1)
        } else {
            d(i, i - 1).min(d(i, (i + 1) % n))
        };
        return Err(InputError::new(
            file,
            format!("row {}", rows[i]),
            format!(
                "outlier point: {near:.1} m from its neighbours and doubling back \
                 ({OUTLIER_SPACINGS}x the median point spacing {median:.2} m is the most allowed \
                 for a point that leaves the line and returns)"
            ),
        ));
    }
    let crossings = checks::crossings(file, xy, closed)?;
    if let Some((i, j)) = crossings.bad {
        let n = xy.len();
        return Err(InputError::new(
            file,
            format!("rows {}-{}", rows[i], rows[(i + 1) % n]),
            format!(
                "the line crosses itself (the segment between these rows crosses rows {}-{}, \
                 too close along the line or too shallow to be a bridge)",
                rows[j],
                rows[(j + 1) % n]
            ),
        ));
    }
    if let Some(i) = find_reversal(xy, closed) {
        return Err(InputError::new(
            file,
            format!("row {}", rows[i]),
            format!(
                "the line reverses on itself at this point (turns back by more than \
                 {MAX_POINT_TURN_DEG} deg)"
            ),
        ));
    }
    Ok(crossings.bridges)
}

/// Parse a TUM CSV: `ncols` = 2 (racing line) or 4 (centreline with widths
/// right, left).
pub fn parse(file: &str, text: &str, ncols: usize) -> Result<Points, InputError> {
    let mut xy = Vec::new();
    let mut widths = Vec::new();
    let mut rows = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let row = k + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if xy.len() >= checks::MAX_TRACK_POINTS {
            checks::check_points(file, xy.len() + 1)?;
        }
        let v = parse_row(file, row, line, ncols)?;
        // Drop exact repeats of the previous point (zero-length segments).
        if let Some(last) = xy.last()
            && *last == [v[0], v[1]]
        {
            continue;
        }
        xy.push([v[0], v[1]]);
        if ncols >= 4 {
            widths.push([v[3], v[2]]);
        }
        rows.push(row);
    }
    if xy.len() >= 2 && xy[0] == xy[xy.len() - 1] {
        // The last point repeats the first: closed, drop the repeat.
        xy.pop();
        rows.pop();
        if ncols >= 4 {
            widths.pop();
        }
    }
    if xy.len() < 3 {
        return Err(InputError::new(
            file,
            "rows",
            format!("{} distinct points; a track needs at least 3", xy.len()),
        ));
    }
    // Closed when the gap from the last point back to the first is no more
    // than three typical point spacings.
    let mut spacing: Vec<f64> = xy
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .collect();
    spacing.sort_by(f64::total_cmp);
    let median = spacing[spacing.len() / 2];
    let (a, b) = (xy[0], xy[xy.len() - 1]);
    let closed = (a[0] - b[0]).hypot(a[1] - b[1]) <= 3.0 * median.max(1e-9);
    // Bound the work of the smoothing (a sample every metre) first.
    checks::check_length(file, "rows", geometry::polyline_length(&xy, closed))?;
    if closed {
        checks::check_closed_spread(file, "rows", &xy)?;
    }
    let bridges = check_shape(file, &xy, &rows, closed, median)?;
    Ok(Points {
        xy,
        widths: (ncols >= 4).then_some(widths),
        rows,
        closed,
        bridges,
    })
}

/// A closed line must turn through a whole turn (see
/// [`checks::check_closed_turning`]), measured on the smoothed line.
fn check_turning(file: &str, pts: &Points, line: &SmoothLine) -> Result<(), InputError> {
    if !pts.closed {
        return Ok(());
    }
    let turns = checks::turns(&line.stations, line.length_m, true);
    checks::check_closed_turning(file, "rows", turns, pts.bridges, false)
}

/// A centreline import: the smoothed centreline and the racing line.
#[derive(Debug, Clone)]
pub struct CentrelineImport {
    /// The centreline driven as it is (stations every [`STATION_STEP_M`]).
    pub centreline: Track,
    /// The minimum-curvature racing line with widths to the track edges.
    pub raceline: Track,
    /// Offsets of the racing line from the centreline at the optimisation
    /// nodes [m], positive to the left, with the usable bounds.
    pub offsets_m: Vec<f64>,
    pub lower_bound_m: Vec<f64>,
    pub upper_bound_m: Vec<f64>,
    /// Whether every active-set QP converged.
    pub converged: bool,
    pub iterations: usize,
    /// The corridor the line was optimised in (nodes, bounds, edges), for
    /// other lines on the same track (the minimum-time line).
    pub corridor: Corridor,
}

fn name_of(file: &str) -> String {
    std::path::Path::new(file)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| file.to_string())
}

fn track_from(file: &str, line: SmoothLine) -> Track {
    Track {
        name: name_of(file),
        source: file.to_string(),
        closed: line.closed,
        length_m: line.length_m,
        stations: line.stations,
        sectors_m: Vec::new(),
        start_speed_mps: 0.0,
        raceline_length_m: None,
        centreline_length_m: None,
    }
}

/// Read a TUM racing-line CSV: the line is driven as given (spline-fitted
/// and smoothed against point noise).
pub fn import_raceline(file: &str, text: &str) -> Result<Track, InputError> {
    let pts = parse(file, text, 2)?;
    let line = smooth_line(
        &pts.xy,
        None,
        pts.closed,
        DEFAULT_SMOOTHING_CUTOFF_M,
        STATION_STEP_M,
    );
    check_finite(file, &line)?;
    check_smoothing(file, &pts, &line)?;
    check_turning(file, &pts, &line)?;
    Ok(track_from(file, line))
}

/// A closed lap must be at least this many smoothing wavelengths
/// ([`DEFAULT_SMOOTHING_CUTOFF_M`]) long: the smoothing flattens whole-lap
/// features shorter than that (a 3 m circle shrinks to a dot).
pub const MIN_LAP_WAVELENGTHS: f64 = 4.0;
/// The smoothed line must keep at least this fraction of the raw polyline's
/// length; losing more means the points describe features smaller than the
/// smoothing keeps. The TUM database loses at most 0.1 % (centrelines keep
/// >= 0.9990 of their polyline length, racing lines >= 0.9999).
pub const MIN_SMOOTHED_LENGTH_FRACTION: f64 = 0.95;

/// Reject lines whose features the smoothing cannot keep: a closed lap
/// shorter than [`MIN_LAP_WAVELENGTHS`] x the smoothing wavelength, or a
/// smoothed line shorter than [`MIN_SMOOTHED_LENGTH_FRACTION`] of the raw
/// polyline.
fn check_smoothing(file: &str, pts: &Points, line: &SmoothLine) -> Result<(), InputError> {
    let raw = geometry::polyline_length(&pts.xy, pts.closed);
    let min_lap = MIN_LAP_WAVELENGTHS * DEFAULT_SMOOTHING_CUTOFF_M;
    if pts.closed && raw < min_lap {
        return Err(InputError::new(
            file,
            "rows",
            format!(
                "the closed lap is {raw:.1} m long; the minimum is {min_lap:.0} m \
                 ({MIN_LAP_WAVELENGTHS} x the {DEFAULT_SMOOTHING_CUTOFF_M} m smoothing wavelength, \
                 which flattens anything shorter)"
            ),
        ));
    }
    if line.length_m < MIN_SMOOTHED_LENGTH_FRACTION * raw {
        return Err(InputError::new(
            file,
            "rows",
            format!(
                "smoothing shortens the line from {raw:.1} m to {:.1} m: its features are smaller \
                 than the {DEFAULT_SMOOTHING_CUTOFF_M} m smoothing wavelength keeps; the smoothed \
                 line must keep at least {:.0} % of the length",
                line.length_m,
                100.0 * MIN_SMOOTHED_LENGTH_FRACTION
            ),
        ));
    }
    Ok(())
}

fn check_finite(file: &str, line: &SmoothLine) -> Result<(), InputError> {
    if line.length_m.is_finite()
        && line.length_m > 0.0
        && line
            .stations
            .iter()
            .all(|s| s.x_m.is_finite() && s.y_m.is_finite() && s.curvature_per_m.is_finite())
    {
        Ok(())
    } else {
        Err(InputError::new(
            file,
            "rows",
            "the points do not form a usable line (degenerate geometry)",
        ))
    }
}

/// Every raw row must leave room for the car and both margins:
/// `w_tr_right_m + w_tr_left_m - vehicle_width - 2 * margin >= 0`.
/// (Station widths are interpolated linearly between rows, so their sums
/// are never below the smallest row's.)
fn check_usable_width(
    file: &str,
    pts: &Points,
    vehicle_width_m: f64,
    margin_m: f64,
) -> Result<(), InputError> {
    let need = (vehicle_width_m + 2.0 * margin_m).max(0.0);
    let Some(widths) = &pts.widths else {
        return Ok(());
    };
    for (w, row) in widths.iter().zip(&pts.rows) {
        let usable = w[0] + w[1] - need;
        if usable < 0.0 {
            return Err(InputError::new(
                file,
                format!("row {row}"),
                format!(
                    "the track is {:.3} m wide (w_tr_right_m {} + w_tr_left_m {}); usable width \
                     w_tr_right_m + w_tr_left_m - car width {vehicle_width_m} m - 2 x {margin_m} m \
                     margin = {usable:.3} m; allowed: >= 0 (at least {need:.2} m wide)",
                    w[0] + w[1],
                    w[1],
                    w[0]
                ),
            ));
        }
    }
    Ok(())
}

/// Read a TUM centreline CSV and compute the minimum-curvature racing line
/// inside the widths less half the car width and [`MARGIN_M`] (see
/// [`mincurv`]).
pub fn import_centreline(
    file: &str,
    text: &str,
    opts: &LoadOptions,
) -> Result<CentrelineImport, InputError> {
    if !(opts.vehicle_width_m.is_finite() && opts.vehicle_width_m >= 0.0) {
        return Err(InputError::new(
            file,
            "vehicle width",
            format!(
                "{} is not a valid car width; allowed: >= 0 m",
                opts.vehicle_width_m
            ),
        ));
    }
    let clearance = opts.clearance_m();
    if !(opts.margin_m.is_finite() && clearance >= 0.0) {
        return Err(InputError::new(
            file,
            "margin",
            format!(
                "{} m is not a valid margin for a {} m wide car; allowed: >= {} m (half the car \
                 over the edge)",
                opts.margin_m,
                opts.vehicle_width_m,
                -opts.vehicle_width_m / 2.0
            ),
        ));
    }
    let pts = parse(file, text, 4)?;
    check_usable_width(file, &pts, opts.vehicle_width_m, opts.margin_m)?;
    let widths = pts.widths.as_deref();
    let raw_widths = pts.widths.clone().unwrap_or_default();
    let mut centre = smooth_line(
        &pts.xy,
        widths,
        pts.closed,
        DEFAULT_SMOOTHING_CUTOFF_M,
        STATION_STEP_M,
    );
    check_finite(file, &centre)?;
    check_smoothing(file, &pts, &centre)?;
    check_turning(file, &pts, &centre)?;
    geometry::rebase_widths(&pts.xy, &raw_widths, pts.closed, &mut centre.stations);
    let mut nodes = smooth_line(
        &pts.xy,
        widths,
        pts.closed,
        DEFAULT_SMOOTHING_CUTOFF_M,
        OPTIMISATION_STEP_M,
    );
    geometry::rebase_widths(&pts.xy, &raw_widths, pts.closed, &mut nodes.stations);
    // The QP keeps the nodes inside the bounds, but the spline through them
    // cuts slightly deeper into corners, and the edges are the raw
    // polyline's: the corridor measures the driven line against the raw
    // edges and re-solves with tightened bounds where it comes too close.
    let corridor = Corridor::new(
        &name_of(file),
        file,
        pts.closed,
        nodes.stations,
        nodes.length_m,
        Edges {
            xy: pts.xy.clone(),
            widths: raw_widths,
            closed: pts.closed,
        },
        clearance,
        Vec::new(),
        0.0,
    );
    let line = corridor.min_curvature(STATION_STEP_M);
    check_finite_track(file, &line.track)?;
    if !line.converged {
        return Err(InputError::new(
            file,
            "rows",
            format!(
                "the racing-line optimisation did not converge within {} projected-Newton \
                 iterations per solve; the centreline or its widths are too irregular",
                mincurv::PROJECTED_NEWTON_ITERATIONS
            ),
        ));
    }
    let rl = line.track;
    let centreline_length = centre.length_m;
    let mut centreline = track_from(file, centre);
    centreline.centreline_length_m = Some(centreline_length);
    let mut raceline = rl;
    raceline.centreline_length_m = Some(centreline_length);
    Ok(CentrelineImport {
        centreline,
        raceline,
        offsets_m: line.alpha_m,
        lower_bound_m: line.lo,
        upper_bound_m: line.hi,
        converged: line.converged,
        iterations: line.iterations,
        corridor,
    })
}

fn check_finite_track(file: &str, t: &Track) -> Result<(), InputError> {
    if t.length_m.is_finite()
        && t.length_m > 0.0
        && t.stations
            .iter()
            .all(|s| s.x_m.is_finite() && s.y_m.is_finite() && s.curvature_per_m.is_finite())
    {
        Ok(())
    } else {
        Err(InputError::new(
            file,
            "rows",
            "the racing line does not form a usable line (degenerate geometry)",
        ))
    }
}
