//! TUM racetrack-database CSVs (github.com/TUMFTM/racetrack-database):
//! centrelines with track widths (`# x_m,y_m,w_tr_right_m,w_tr_left_m`),
//! from which a minimum-curvature racing line is computed, and racing lines
//! (`# x_m,y_m`), driven as given.

use super::geometry::{self, DEFAULT_SMOOTHING_CUTOFF_M, SmoothLine, smooth_line};
use super::mincurv;
use super::{LoadOptions, Track};
use crate::InputError;

/// Spacing of the racing-line optimisation nodes [m] (Heilmeier et al. use
/// about 3 m too).
pub const OPTIMISATION_STEP_M: f64 = 3.0;
/// Station spacing of imported tracks [m].
pub const STATION_STEP_M: f64 = 1.0;
/// Clearance kept to the track edge besides half the car width [m].
pub const MARGIN_M: f64 = 0.3;

/// Points read from a CSV with their file row numbers (1-based lines).
#[derive(Debug, Clone)]
pub struct Points {
    pub xy: Vec<[f64; 2]>,
    /// `(left, right)` widths [m], for centrelines.
    pub widths: Option<Vec<[f64; 2]>>,
    pub rows: Vec<usize>,
    pub closed: bool,
}

/// Parse a TUM CSV: `ncols` = 2 (racing line) or 4 (centreline with widths
/// right, left).
pub fn parse(file: &str, text: &str, ncols: usize) -> Result<Points, InputError> {
    let names = ["x_m", "y_m", "w_tr_right_m", "w_tr_left_m"];
    let mut xy = Vec::new();
    let mut widths = Vec::new();
    let mut rows = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let row = k + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() < ncols {
            return Err(InputError::new(
                file,
                format!("row {row}"),
                format!(
                    "expected {ncols} columns ({}), found {}",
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
                    format!("column `{}`: `{}` is not a number", names[c], fields[c]),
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
    if let Some((i, j)) = geometry::find_bad_crossing(&xy, closed, 200.0, 20.0) {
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
    Ok(Points {
        xy,
        widths: (ncols >= 4).then_some(widths),
        rows,
        closed,
    })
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
    Ok(track_from(file, line))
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
    let pts = parse(file, text, 4)?;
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
    geometry::rebase_widths(&pts.xy, &raw_widths, pts.closed, &mut centre.stations);
    let mut nodes = smooth_line(
        &pts.xy,
        widths,
        pts.closed,
        DEFAULT_SMOOTHING_CUTOFF_M,
        OPTIMISATION_STEP_M,
    );
    geometry::rebase_widths(&pts.xy, &raw_widths, pts.closed, &mut nodes.stations);
    let clearance = opts.vehicle_width_m / 2.0 + MARGIN_M;
    let p: Vec<[f64; 2]> = nodes.stations.iter().map(|s| [s.x_m, s.y_m]).collect();
    let normal: Vec<[f64; 2]> = nodes
        .stations
        .iter()
        .map(|s| [-s.heading_rad.sin(), s.heading_rad.cos()])
        .collect();
    let mut lo = Vec::with_capacity(p.len());
    let mut hi = Vec::with_capacity(p.len());
    for s in &nodes.stations {
        let (wl, wr) = (s.width_left_m, s.width_right_m);
        let (mut l, mut h) = (-(wr - clearance), wl - clearance);
        // Never move past 80 % of the radius towards a centre of curvature:
        // beyond it neighbouring normals cross and the offset line folds.
        let k = s.curvature_per_m;
        if k > 1e-9 {
            h = h.min(0.8 / k);
        } else if k < -1e-9 {
            l = l.max(0.8 / k);
        }
        if l > h {
            // Narrower than the car plus margins: drive the middle.
            let mid = 0.5 * (wl - wr);
            l = mid;
            h = mid;
        }
        lo.push(l);
        hi.push(h);
    }
    let sol = mincurv::optimise(&p, &normal, &lo, &hi, pts.closed);
    let rl_pts: Vec<[f64; 2]> = p
        .iter()
        .zip(&normal)
        .zip(&sol.alpha_m)
        .map(|((q, nv), a)| [q[0] + a * nv[0], q[1] + a * nv[1]])
        .collect();
    let rl_widths: Vec<[f64; 2]> = nodes
        .stations
        .iter()
        .zip(&sol.alpha_m)
        .map(|(s, a)| [s.width_left_m - a, s.width_right_m + a])
        .collect();
    let rl = smooth_line(
        &rl_pts,
        Some(&rl_widths),
        pts.closed,
        2.0 * OPTIMISATION_STEP_M,
        STATION_STEP_M,
    );
    check_finite(file, &rl)?;
    let centreline_length = centre.length_m;
    let raceline_length = rl.length_m;
    let mut centreline = track_from(file, centre);
    centreline.centreline_length_m = Some(centreline_length);
    let mut raceline = track_from(file, rl);
    raceline.raceline_length_m = Some(raceline_length);
    raceline.centreline_length_m = Some(centreline_length);
    Ok(CentrelineImport {
        centreline,
        raceline,
        offsets_m: sol.alpha_m,
        lower_bound_m: lo,
        upper_bound_m: hi,
        converged: sol.converged,
        iterations: sol.iterations,
    })
}
