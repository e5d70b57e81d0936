//! Tracks: the driven line as stations with curvature, elevation, banking
//! and widths.
//!
//! Every source (apex's own TOML segments, TUM centreline and racing-line
//! CSVs, OpenLAP logged data) ends up as one [`Track`]; the solver only sees
//! stations.

pub mod checks;
pub mod corners;
pub mod corridor;
pub mod geometry;
pub mod info;
pub mod mincurv;
pub mod numeric;
pub mod openlap;
pub mod segments;
pub mod tum;

pub use corners::{CORNER_CURVATURE_PER_M, CornerRun, find_corner_runs, find_corners};

use crate::InputError;
use serde::Serialize;

/// One point of the driven line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Station {
    /// Distance along the driven line from the start/finish line [m].
    pub s_m: f64,
    pub x_m: f64,
    pub y_m: f64,
    pub heading_rad: f64,
    /// Signed curvature of the driven line [1/m], positive = left turn.
    pub curvature_per_m: f64,
    /// Road gradient dz/ds (rise over run), positive = uphill.
    pub grade: f64,
    /// Banking angle [rad], positive = banked to help a left turn (the road
    /// rises to the right).
    pub banking_rad: f64,
    /// Elevation [m].
    pub z_m: f64,
    /// Usable width to the left/right of the driven line [m] (0 when unknown).
    pub width_left_m: f64,
    pub width_right_m: f64,
    /// Grip scale of the surface (1 = the tyre's own friction).
    pub grip_factor: f64,
}

impl Station {
    pub fn new(s_m: f64, curvature_per_m: f64) -> Station {
        Station {
            s_m,
            x_m: 0.0,
            y_m: 0.0,
            heading_rad: 0.0,
            curvature_per_m,
            grade: 0.0,
            banking_rad: 0.0,
            z_m: 0.0,
            width_left_m: 0.0,
            width_right_m: 0.0,
            grip_factor: 1.0,
        }
    }

    /// Every field, in declaration order: for checks that treat them
    /// alike (all finite; equal bit for bit).
    pub fn values(&self) -> [f64; 11] {
        [
            self.s_m,
            self.x_m,
            self.y_m,
            self.heading_rad,
            self.curvature_per_m,
            self.grade,
            self.banking_rad,
            self.z_m,
            self.width_left_m,
            self.width_right_m,
            self.grip_factor,
        ]
    }
}

/// A track: stations along the driven line. For a closed circuit the line
/// runs from `s = 0` to `length_m`, the last station lies before `length_m`
/// and the lap wraps to the first; for an open course the last station is at
/// `length_m`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Track {
    pub name: String,
    /// The file it was read from (or `embedded:NAME`).
    pub source: String,
    pub closed: bool,
    pub length_m: f64,
    pub stations: Vec<Station>,
    /// Distances at which sectors 2, 3, ... start [m]; empty = one sector.
    pub sectors_m: Vec<f64>,
    /// Speed at the start of an open course [m/s] (0 = from rest).
    pub start_speed_mps: f64,
    /// Length of the computed racing line when the track came from a
    /// centreline import; `None` otherwise.
    pub raceline_length_m: Option<f64>,
    /// Length of the source centreline for a centreline import.
    pub centreline_length_m: Option<f64>,
}

impl Track {
    /// Build a track from a curvature profile sampled every `ds_m` metres,
    /// integrating heading and position (`psi' = kappa`, `x' = cos psi`,
    /// `y' = sin psi`, midpoint rule). `closed` tracks wrap: `curvatures[i]`
    /// is at `s = i*ds` and the lap is `n*ds` long.
    pub fn from_curvature(name: &str, closed: bool, ds_m: f64, curvatures: &[f64]) -> Track {
        let n = curvatures.len();
        let mut stations = Vec::with_capacity(n);
        let (mut x, mut y, mut psi) = (0.0f64, 0.0f64, 0.0f64);
        for (i, &k) in curvatures.iter().enumerate() {
            let mut st = Station::new(i as f64 * ds_m, k);
            st.x_m = x;
            st.y_m = y;
            st.heading_rad = psi;
            stations.push(st);
            let k_next = if i + 1 < n { curvatures[i + 1] } else { k };
            let dpsi = 0.5 * (k + k_next) * ds_m;
            let mid = psi + 0.5 * dpsi;
            x += ds_m * mid.cos();
            y += ds_m * mid.sin();
            psi += dpsi;
        }
        let length_m = if closed {
            n as f64 * ds_m
        } else {
            (n.saturating_sub(1)) as f64 * ds_m
        };
        Track {
            name: name.to_string(),
            source: format!("generated:{name}"),
            closed,
            length_m,
            stations,
            sectors_m: Vec::new(),
            start_speed_mps: 0.0,
            raceline_length_m: None,
            centreline_length_m: None,
        }
    }

    /// A closed circle of radius `r` (a skidpad), counter-clockwise.
    pub fn circle(radius_m: f64, ds_m: f64) -> Track {
        let n = ((2.0 * std::f64::consts::PI * radius_m / ds_m).round() as usize).max(8);
        let ds = 2.0 * std::f64::consts::PI * radius_m / n as f64;
        Track::from_curvature("circle", true, ds, &vec![1.0 / radius_m; n])
    }

    /// An open straight of `length_m`.
    pub fn straight(length_m: f64, ds_m: f64) -> Track {
        let n = ((length_m / ds_m).round() as usize).max(1);
        Track::from_curvature("straight", false, length_m / n as f64, &vec![0.0; n + 1])
    }

    /// Cumulative turn `T(s) = integral of kappa` [rad] at each source
    /// station, with the source's curvature linear between stations (and,
    /// closed, from the last station back to the first at `length_m`); the
    /// last entry is the whole lap's turn. Also whether the stations' `s_m`
    /// never decrease (and none is NaN), the condition for [`TurnCursor`].
    fn cumulative_turn(&self) -> (Vec<f64>, bool) {
        let src = &self.stations;
        let mut cum = Vec::with_capacity(src.len() + 1);
        let mut t = 0.0;
        let mut sorted = true;
        cum.push(0.0);
        let segment = |t: f64, a: &Station, sb: f64, kb: f64| {
            t + 0.5 * (a.curvature_per_m + kb) * (sb - a.s_m).max(0.0)
        };
        // One tight pass over the pairs (`extend` of a sized iterator
        // writes without a capacity check per entry), then the closing
        // segment of a closed track.
        cum.extend(src.windows(2).map(|w| {
            sorted &= w[0].s_m <= w[1].s_m;
            t = segment(t, &w[0], w[1].s_m, w[1].curvature_per_m);
            t
        }));
        if let (true, Some(a), Some(first)) = (self.closed, src.last(), src.first()) {
            cum.push(segment(t, a, self.length_m, first.curvature_per_m));
        }
        (cum, sorted)
    }

    /// `T(s)` from [`Track::cumulative_turn`]: exact for curvature linear
    /// between the stations; a closed track's `s` wraps (each lap adds the
    /// lap's turn), an open track's is clamped to `[0, length_m]`. The
    /// source station below `s` is the one `cursor` finds (see
    /// [`TurnCursor`]).
    #[inline(always)]
    fn turn_at(&self, cum: &[f64], s: f64, cursor: &mut TurnCursor) -> f64 {
        let src = &self.stations;
        let len = self.length_m;
        let (s, laps) = if self.closed && len > 0.0 {
            let q = s / len;
            // `floor` is a libm call; inside the first lap it is +0.
            let l = if q > 0.0 && q < 1.0 {
                0.0
            } else {
                floor_cold(q)
            };
            (s - l * len, l)
        } else {
            (s.clamp(0.0, len), 0.0)
        };
        let j = cursor.below(src, s);
        let a = &src[j];
        let (sb, kb) = match src.get(j + 1) {
            Some(b) => (b.s_m, b.curvature_per_m),
            None if self.closed => (len, src[0].curvature_per_m),
            None => (a.s_m, a.curvature_per_m),
        };
        let x = (s - a.s_m).max(0.0);
        let slope = if sb > a.s_m {
            (kb - a.curvature_per_m) / (sb - a.s_m)
        } else {
            0.0
        };
        let total = cum.last().copied().unwrap_or(0.0);
        cum[j] + a.curvature_per_m * x + 0.5 * slope * x * x + laps * total
    }

    /// Stations resampled every `step_m` metres (at most; the step is
    /// adjusted so the stations divide the length evenly). Values are
    /// interpolated linearly between the source stations, which are already
    /// smooth (spline-fitted) where the source needs it, except the
    /// curvature: each station takes the mean curvature over its own step
    /// (`(T(s + ds/2) - T(s - ds/2)) / ds`, the turn over the step divided
    /// by its length), so a bend shorter than the step still turns the car
    /// through its whole angle (a 1 m-radius 90 degree bend between
    /// straights at a 5 m step reads as a 3.2 m radius over the step
    /// instead of vanishing between two stations). Where the curvature is
    /// smooth over the step the mean equals the point value to
    /// `ds^2 kappa'' / 24`.
    pub fn resampled(&self, step_m: f64) -> Track {
        let src = &self.stations;
        if src.len() < 2 || step_m <= 0.0 || !step_m.is_finite() {
            return self.clone();
        }
        // Callers refuse more than `checks::MAX_STATIONS` stations with a
        // message first (`checks::check_station_count`); the clamp only
        // keeps a request for billions from aborting on the allocation.
        let segments = ((self.length_m / step_m)
            .ceil()
            .min(checks::MAX_STATIONS as f64) as usize)
            .max(if self.closed { 3 } else { 1 });
        let ds = self.length_m / segments as f64;
        let count = if self.closed { segments } else { segments + 1 };
        let mut out = Vec::with_capacity(count);
        let (cum, sorted) = self.cumulative_turn();
        // One cursor for the step's ends and the station, visited in
        // order along the line (`lo <= s <= hi`, and the next station's
        // `lo` is this one's `hi` to rounding), so it walks the source
        // once; it gives the station's own `j` too on a sorted source,
        // where it is what the walk from the last station's gives.
        let mut at = TurnCursor::new(sorted);
        let mut j = 0usize;
        for i in 0..count {
            let s = (i as f64 * ds).min(self.length_m);
            let (lo, hi) = if self.closed {
                (s - 0.5 * ds, s + 0.5 * ds)
            } else {
                ((s - 0.5 * ds).max(0.0), (s + 0.5 * ds).min(self.length_m))
            };
            // The mean curvature over the step (see above).
            let turn_lo = (hi > lo).then(|| self.turn_at(&cum, lo, &mut at));
            if sorted {
                j = at.below(src, s);
            } else {
                while j + 1 < src.len() && src[j + 1].s_m <= s {
                    j += 1;
                }
            }
            let curvature_per_m = match turn_lo {
                Some(t_lo) => (self.turn_at(&cum, hi, &mut at) - t_lo) / (hi - lo),
                None => 0.0,
            };
            let a = &src[j];
            let (b, sb) = if j + 1 < src.len() {
                (&src[j + 1], src[j + 1].s_m)
            } else if self.closed {
                (&src[0], self.length_m)
            } else {
                (a, a.s_m)
            };
            let f = if sb > a.s_m {
                ((s - a.s_m) / (sb - a.s_m)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let lerp = |u: f64, v: f64| u + f * (v - u);
            // Heading difference wrapped to [-pi, pi) in one step (a loop
            // subtracting 2 pi never ends on a heading of 1e20).
            let dh = wrap_2pi(b.heading_rad - a.heading_rad + std::f64::consts::PI)
                - std::f64::consts::PI;
            out.push(Station {
                s_m: s,
                x_m: lerp(a.x_m, b.x_m),
                y_m: lerp(a.y_m, b.y_m),
                heading_rad: a.heading_rad + f * dh,
                curvature_per_m,
                grade: lerp(a.grade, b.grade),
                banking_rad: lerp(a.banking_rad, b.banking_rad),
                z_m: lerp(a.z_m, b.z_m),
                width_left_m: lerp(a.width_left_m, b.width_left_m),
                width_right_m: lerp(a.width_right_m, b.width_right_m),
                grip_factor: lerp(a.grip_factor, b.grip_factor),
            });
        }
        // The metadata only: cloning `self` would copy every source
        // station only to drop them.
        Track {
            name: self.name.clone(),
            source: self.source.clone(),
            closed: self.closed,
            length_m: self.length_m,
            stations: out,
            sectors_m: self.sectors_m.clone(),
            start_speed_mps: self.start_speed_mps,
            raceline_length_m: self.raceline_length_m,
            centreline_length_m: self.centreline_length_m,
        }
    }
}

/// `q.floor()` out of line: the compiler would otherwise evaluate the
/// (cheap to it, a libm call here) intrinsic on both sides of a branch.
#[inline(never)]
fn floor_cold(q: f64) -> f64 {
    q.floor()
}

/// `x.rem_euclid(2 pi)`, bit for bit, without the `fmod` call where `x`
/// already lies in `[0, 2 pi)` (where `fmod` returns `x` itself, being
/// exact).
fn wrap_2pi(x: f64) -> f64 {
    let tau = 2.0 * std::f64::consts::PI;
    if (0.0..tau).contains(&x) {
        x
    } else {
        x.rem_euclid(tau)
    }
}

/// Finds the source station below a distance, `stations.partition_point(
/// |p| p.s_m <= s).saturating_sub(1)`, for distances that mostly grow
/// from one call to the next: from the last answer, by walking forward.
/// On stations whose `s_m` never decrease the walk gives the search's
/// answer exactly (the last station at or below `s`, or 0); it is used only
/// there, and only when the last answer is at or below `s`, otherwise the
/// binary search answers.
struct TurnCursor {
    sorted: bool,
    j: usize,
}

impl TurnCursor {
    fn new(sorted: bool) -> TurnCursor {
        TurnCursor { sorted, j: 0 }
    }

    fn below(&mut self, src: &[Station], s: f64) -> usize {
        let mut j = self.j;
        if self.sorted && j < src.len() && (j == 0 || src[j].s_m <= s) {
            while j + 1 < src.len() && src[j + 1].s_m <= s {
                j += 1;
            }
        } else {
            j = src.partition_point(|p| p.s_m <= s).saturating_sub(1);
        }
        self.j = j;
        j
    }
}

/// How curvature is derived from OpenLAP logged data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CurvatureSource {
    /// `kappa = yaw_rate / speed` (default).
    #[default]
    YawRate,
    /// `kappa = lateral_acceleration / speed^2`.
    LateralAccel,
}

/// Options for reading a track file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadOptions {
    /// Overall car width used to keep a computed racing line inside the
    /// limits, and to check every track format's widths [m].
    pub vehicle_width_m: f64,
    pub curvature_source: CurvatureSource,
    /// Clearance a computed racing line keeps to the track edges beyond
    /// half the car width [m] (negative: the car may put that much over
    /// the edge, onto the kerbs).
    pub margin_m: f64,
    /// Logged data: repair single-sample spikes by a median filter instead
    /// of refusing the file (`--despike`).
    pub despike: bool,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            vehicle_width_m: 2.0,
            curvature_source: CurvatureSource::YawRate,
            margin_m: tum::MARGIN_M,
            despike: false,
        }
    }
}

impl LoadOptions {
    /// Edge-to-line clearance of a computed racing line: half the car plus
    /// the margin [m].
    pub fn clearance_m(&self) -> f64 {
        self.vehicle_width_m / 2.0 + self.margin_m
    }
}

/// What a reader changed on the way in: samples repaired by `despike`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LoadReport {
    pub repaired: Vec<openlap::Repair>,
}

impl LoadReport {
    /// One line for the user, or `None` when nothing was changed.
    pub fn summary(&self, file: &str) -> Option<String> {
        if self.repaired.is_empty() {
            return None;
        }
        let shown: Vec<String> = self
            .repaired
            .iter()
            .take(5)
            .map(|r| format!("{} row {}: {} -> {}", r.channel, r.row, r.from, r.to))
            .collect();
        Some(format!(
            "{}: --despike changed {} sample(s) by a median filter ({}{})",
            crate::error::clean(file, crate::error::PLACE_CHARS),
            self.repaired.len(),
            shown.join("; "),
            if self.repaired.len() > 5 { "; ..." } else { "" }
        ))
    }
}

/// The kinds of track file apex reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackKind {
    /// apex's own segment format (`.toml`).
    Segments,
    /// TUM centreline with widths (`# x_m,y_m,w_tr_right_m,w_tr_left_m`).
    Centreline,
    /// TUM-style racing line (`# x_m,y_m`).
    Raceline,
    /// OpenLAP / OpenTRACK logged-data export.
    OpenLap,
}

/// Detect the kind of a track file from its extension and header.
pub fn detect_kind(file: &str, text: &str) -> Result<TrackKind, InputError> {
    let lower = file.to_ascii_lowercase();
    if lower.ends_with(".toml") {
        return Ok(TrackKind::Segments);
    }
    let head: Vec<&str> = text.lines().take(40).collect();
    let (first_row, first) = head
        .iter()
        .map(|l| l.trim())
        .enumerate()
        .find(|(_, l)| !l.is_empty())
        .map(|(i, l)| (i + 1, l))
        .unwrap_or((1, ""));
    let norm = |l: &str| l.to_ascii_lowercase().replace([' ', '#'], "");
    if first.starts_with('#') {
        let h = norm(first);
        if h == "x_m,y_m,w_tr_right_m,w_tr_left_m" {
            return Ok(TrackKind::Centreline);
        }
        if h == "x_m,y_m" {
            return Ok(TrackKind::Raceline);
        }
        // A header row (names separated by commas) that is neither: say
        // so, rather than reading it as one kind and counting columns.
        if h.contains(',') {
            return Err(InputError::new(
                file,
                format!("row {first_row}"),
                format!(
                    "header `{}` does not match any known format; expected \
                     `# x_m,y_m,w_tr_right_m,w_tr_left_m` (TUM centreline) or `# x_m,y_m` \
                     (racing line)",
                    crate::error::quote(first)
                ),
            ));
        }
    }
    if head
        .iter()
        .any(|l| norm(l).starts_with("distance,speed,yawvelocity"))
        || first.to_ascii_lowercase().starts_with("format,opentrack")
    {
        return Ok(TrackKind::OpenLap);
    }
    if !lower.ends_with(".csv") && (first.contains('=') || first.starts_with('[')) {
        return Ok(TrackKind::Segments);
    }
    Err(InputError::new(
        file,
        "row 1",
        "unknown track file; expected an apex .toml track, a TUM CSV with header \
         `# x_m,y_m,w_tr_right_m,w_tr_left_m` or `# x_m,y_m`, or an OpenLAP logged-data CSV \
         (`Distance,Speed,Yaw Velocity,...`)",
    ))
}

/// Parse track text of any supported kind (`file` names it in errors).
pub fn from_text(file: &str, text: &str, opts: &LoadOptions) -> Result<Track, InputError> {
    from_text_report(file, text, opts).map(|(t, _)| t)
}

/// [`from_text`], also saying what the reader repaired.
pub fn from_text_report(
    file: &str,
    text: &str,
    opts: &LoadOptions,
) -> Result<(Track, LoadReport), InputError> {
    let mut report = LoadReport::default();
    let track = match detect_kind(file, text)? {
        TrackKind::Segments => segments::parse_for(file, text, Some(opts.vehicle_width_m))?,
        TrackKind::Centreline => tum::import_centreline(file, text, opts)?.raceline,
        TrackKind::Raceline => tum::import_raceline(file, text)?,
        TrackKind::OpenLap => {
            let (t, repaired) =
                openlap::import_with(file, text, opts.curvature_source, opts.despike)?;
            report.repaired = repaired;
            t
        }
    };
    Ok((track, report))
}

/// Read a track file of any supported kind (detected from extension and
/// header): apex TOML segments, a TUM centreline (the minimum-curvature
/// racing line is computed and driven), a racing line, or OpenLAP logged
/// data. The file is read bounded ([`crate::fsutil::read_text`]).
pub fn load(path: &std::path::Path, opts: &LoadOptions) -> Result<Track, crate::Error> {
    load_report(path, opts).map(|(t, _)| t)
}

/// [`load`], also saying what the reader repaired.
pub fn load_report(
    path: &std::path::Path,
    opts: &LoadOptions,
) -> Result<(Track, LoadReport), crate::Error> {
    let text = crate::fsutil::read_text_limited(path, crate::fsutil::MAX_TRACK_FILE_BYTES)?;
    Ok(from_text_report(&path.display().to_string(), &text, opts)?)
}

/// Tracks shipped with apex, embedded in the binary: `(file name, TOML)`.
pub const EMBEDDED_TRACKS: &[(&str, &str)] = &[
    ("club.toml", include_str!("../../tracks/club.toml")),
    ("skidpad.toml", include_str!("../../tracks/skidpad.toml")),
    (
        "acceleration.toml",
        include_str!("../../tracks/acceleration.toml"),
    ),
    (
        "autocross.toml",
        include_str!("../../tracks/autocross.toml"),
    ),
];

/// An embedded track by name (`club` or `club.toml`).
pub fn embedded(name: &str) -> Option<Track> {
    EMBEDDED_TRACKS
        .iter()
        .find(|(n, _)| *n == name || n.trim_end_matches(".toml") == name)
        .map(|(n, text)| {
            let file = format!("embedded:{}", n.trim_end_matches(".toml"));
            segments::parse(&file, text).expect("embedded track parses (checked by the tests)")
        })
}

/// The embedded default track: the club circuit (`tracks/club.toml`).
pub fn default_track() -> Track {
    embedded("club").expect("the club circuit is embedded")
}
