//! The map's racing-line overlay (`L`): the driven line, the
//! minimum-curvature line and the minimum-time line for the current car,
//! and the offset of the minimum-time line from the minimum-curvature one.
//!
//! A minimum-time line costs seconds (club circuit 1-2 s, Spa several), so
//! it is computed on a thread of its own: the minimum-curvature line
//! arrives first (tenths of a second) and is drawn at once, the panel says
//! "computing" until the minimum-time line follows. Lines come from a
//! [`LineSource`]: the launcher (`cmd::tui`) installs one that goes through
//! apex's line cache (the same as `apex track line`), so a line computed
//! once for a car and track is read back at once; without it the App
//! solves in process on its own track's widths.
//!
//! A setup change makes the lines on screen *stale* (they are for the old
//! car): they stay drawn, marked stale, and while the overlay is open the
//! lines for the new car are computed in the background. One computation
//! runs at a time; changes made meanwhile collapse into one more for the
//! latest car. Lines of the last few cars are kept, so undo and reset
//! bring theirs back at once.

use crate::car::Car;
use crate::raceline::overlay::{LineOffset, offset_between};
use crate::raceline::{self, LineKind, LineOptions, MinTimeOptions, RacingLine};
use crate::sim::{Lap, SimOptions, Simulator};
use crate::track::Track;
use crate::track::corridor::Corridor;
use std::sync::Arc;
use std::sync::mpsc::{self, Receiver, TryRecvError};
use std::time::{Duration, Instant};

/// Lines of this many cars are kept (the shown one included).
pub const MEMO: usize = 6;
/// Points of the map's polylines: every this many metres of a 1 m line.
pub const MAP_STEP_M: f64 = 3.0;
/// Half the height of the zoomed line map around the car (`z`) [m]: at
/// 120x40 a braille dot is then about 1.5 m, so lines a metre or two apart
/// separate and the track's edges show.
pub const ZOOM_HALF_M: f64 = 30.0;
/// A maximum offset this close (along the lap) to a corner's apex is
/// placed at that corner [m].
pub const CORNER_NEAR_M: f64 = 150.0;

/// Computes one racing line of a kind for a car: the line and the
/// corridor it lies in.
pub type SolveFn = dyn Fn(&Car, LineKind) -> Result<(RacingLine, Corridor), String> + Send + Sync;

/// Where the overlay's lines come from.
#[derive(Clone)]
pub struct LineSource {
    solve: Arc<SolveFn>,
}

impl std::fmt::Debug for LineSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("LineSource")
    }
}

impl LineSource {
    pub fn new(
        solve: impl Fn(&Car, LineKind) -> Result<(RacingLine, Corridor), String> + Send + Sync + 'static,
    ) -> LineSource {
        LineSource {
            solve: Arc::new(solve),
        }
    }

    /// Lines solved in process in the corridor around `track` (its own
    /// widths), `margin_m` beyond half the car from the edges, the laps at
    /// the trainer's `opts`; no disk cache.
    pub fn in_process(track: &Track, opts: SimOptions, margin_m: f64) -> LineSource {
        let track = track.clone();
        LineSource::new(move |car, kind| {
            let clearance = car.geometry.width_m / 2.0 + margin_m;
            let c = raceline::corridor_of(&track, clearance).ok_or_else(|| {
                format!("{} has no widths: no racing line to compute", track.name)
            })?;
            let sim = Simulator::new(car, opts.mode);
            let lo = LineOptions {
                kind,
                min_time: MinTimeOptions {
                    step_m: opts.step_m,
                    ..MinTimeOptions::default()
                },
            };
            let line = raceline::solve(&c, &sim, &lo).map_err(|e| e.to_string())?;
            Ok((line, c))
        })
    }

    pub fn solve(&self, car: &Car, kind: LineKind) -> Result<(RacingLine, Corridor), String> {
        (self.solve)(car, kind)
    }
}

/// The key lines are kept under: a hash of every parameter of the built car.
pub fn car_key(car: &Car) -> u64 {
    crate::tui::render::cache::key(format!("{car:?}"))
}

/// The lines for one car.
#[derive(Debug, Clone)]
pub struct Lines {
    pub car_key: u64,
    pub min_curv: RacingLine,
    /// None until the minimum-time line has arrived.
    pub min_time: Option<RacingLine>,
    pub corridor: Arc<Corridor>,
    /// The minimum-time line against the minimum-curvature one.
    pub offset: Option<LineOffset>,
    /// Wall time of the minimum-time line [s] (near zero from the cache).
    pub min_time_compute_s: Option<f64>,
}

enum Msg {
    MinCurv(u64, RacingLine, Box<Corridor>),
    MinTime(u64, RacingLine, f64),
    Failed(u64, LineKind, String),
}

struct Working {
    key: u64,
    started: Instant,
    rx: Receiver<Msg>,
}

/// The overlay's state: shown or not, the lines, the background work.
#[derive(Default)]
pub struct LineOverlay {
    pub visible: bool,
    source: Option<LineSource>,
    /// The lines on screen (perhaps for another car: [`LineOverlay::stale`]).
    pub lines: Option<Lines>,
    memo: Vec<Lines>,
    /// Key of the trainer's current car.
    pub car_key: u64,
    /// Why the last computation failed (for the current car).
    pub error: Option<String>,
    working: Option<Working>,
    /// The car to compute next, when a computation for another is running.
    pending: Option<Car>,
    /// The lines of the running computation so far.
    building: Option<Lines>,
    /// Bumped on every change of what the panel shows (render cache key).
    pub generation: u64,
}

impl std::fmt::Debug for LineOverlay {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LineOverlay")
            .field("visible", &self.visible)
            .field("computing", &self.computing())
            .field("stale", &self.stale())
            .field("error", &self.error)
            .finish()
    }
}

impl LineOverlay {
    pub fn new(source: Option<LineSource>, car: &Car) -> LineOverlay {
        LineOverlay {
            source,
            car_key: car_key(car),
            ..LineOverlay::default()
        }
    }

    pub fn set_source(&mut self, source: LineSource) {
        self.source = Some(source);
        self.lines = None;
        self.memo.clear();
        self.generation += 1;
    }

    /// A computation is running.
    pub fn computing(&self) -> bool {
        self.working.is_some()
    }

    /// Seconds the running computation has taken so far.
    pub fn computing_s(&self) -> Option<f64> {
        self.working
            .as_ref()
            .map(|w| w.started.elapsed().as_secs_f64())
    }

    /// The lines on screen are for another setup than the current one.
    pub fn stale(&self) -> bool {
        self.lines
            .as_ref()
            .is_some_and(|l| l.car_key != self.car_key)
    }

    /// `L`: show or hide; showing asks for the current car's lines.
    pub fn toggle(&mut self, car: &Car) {
        self.visible = !self.visible;
        self.generation += 1;
        if self.visible {
            self.want(car);
        }
    }

    /// The trainer's car changed (a setup change, undo, reset).
    pub fn car_changed(&mut self, car: &Car) {
        let key = car_key(car);
        if key == self.car_key {
            return;
        }
        self.car_key = key;
        self.error = None;
        self.generation += 1;
        if self.visible {
            self.want(car);
        }
    }

    /// Make the lines of `car` the shown ones: at once when known, else
    /// computed in the background (after the running computation, if one
    /// for another car is under way).
    fn want(&mut self, car: &Car) {
        let key = car_key(car);
        if self.lines.as_ref().is_some_and(|l| l.car_key == key) {
            self.pending = None;
            return;
        }
        if let Some(i) = self.memo.iter().position(|l| l.car_key == key) {
            self.lines = Some(self.memo[i].clone());
            self.pending = None;
            self.generation += 1;
            return;
        }
        match &self.working {
            Some(w) if w.key == key => self.pending = None,
            Some(_) => self.pending = Some(car.clone()),
            None => self.start(car),
        }
    }

    fn start(&mut self, car: &Car) {
        let Some(source) = self.source.clone() else {
            self.error = Some("no racing lines for this lap".into());
            return;
        };
        let key = car_key(car);
        self.error = None;
        let (tx, rx) = mpsc::channel();
        let car = car.clone();
        std::thread::spawn(move || {
            // A send fails only when the trainer has gone: nothing to do.
            match source.solve(&car, LineKind::MinCurvature) {
                Ok((line, c)) => {
                    let _ = tx.send(Msg::MinCurv(key, line, Box::new(c)));
                }
                Err(e) => {
                    let _ = tx.send(Msg::Failed(key, LineKind::MinCurvature, e));
                    return;
                }
            }
            let t0 = Instant::now();
            let msg = match source.solve(&car, LineKind::MinTime) {
                Ok((line, _)) => Msg::MinTime(key, line, t0.elapsed().as_secs_f64()),
                Err(e) => Msg::Failed(key, LineKind::MinTime, e),
            };
            let _ = tx.send(msg);
        });
        self.working = Some(Working {
            key,
            started: Instant::now(),
            rx,
        });
        self.generation += 1;
    }

    /// Take what the background work delivered; a status message when a
    /// minimum-time line arrived or the work failed.
    pub fn poll(&mut self) -> Option<String> {
        let mut status = None;
        loop {
            let Some(w) = &self.working else {
                return status;
            };
            match w.rx.try_recv() {
                Ok(msg) => {
                    if let Some(s) = self.take(msg) {
                        status = Some(s);
                    }
                }
                Err(TryRecvError::Empty) => return status,
                Err(TryRecvError::Disconnected) => {
                    self.working = None;
                    self.generation += 1;
                    if let Some(car) = self.pending.take() {
                        self.want(&car);
                    }
                }
            }
        }
    }

    /// Lines for car `key` may replace the shown ones: they are the
    /// current car's, or the shown ones are stale anyway (never the
    /// current car's lines by another's, as after an undo while the
    /// changed setup's lines are still being computed).
    fn may_show(&self, key: u64) -> bool {
        key == self.car_key || self.lines.is_none() || self.stale()
    }

    fn take(&mut self, msg: Msg) -> Option<String> {
        self.generation += 1;
        match msg {
            Msg::MinCurv(key, line, c) => {
                let l = Lines {
                    car_key: key,
                    min_curv: line,
                    min_time: None,
                    corridor: Arc::from(c),
                    offset: None,
                    min_time_compute_s: None,
                };
                if self.may_show(key) {
                    self.lines = Some(l.clone());
                }
                self.building = Some(l);
                None
            }
            Msg::MinTime(key, line, secs) => {
                let l = self.building.as_mut().filter(|l| l.car_key == key)?;
                l.offset = offset_between(&l.corridor, &l.min_curv.offsets_m, &line.offsets_m);
                let gain = line.lap_time_s - l.min_curv.lap_time_s;
                let l_laps = line.laps;
                l.min_time = Some(line);
                l.min_time_compute_s = Some(secs);
                let done = l.clone();
                self.building = None;
                if self.may_show(key) {
                    self.lines = Some(done.clone());
                }
                self.memo.retain(|m| m.car_key != key);
                self.memo.push(done);
                if self.memo.len() > MEMO {
                    self.memo.remove(0);
                }
                let how = if l_laps == 0 {
                    "from the line cache".to_string()
                } else {
                    format!("{secs:.1} s")
                };
                Some(format!(
                    "min-time line ready: {} s vs the min-curvature line ({how})",
                    crate::tui::render::fmt_delta(gain)
                ))
            }
            Msg::Failed(key, kind, e) => {
                let e = match kind {
                    LineKind::MinCurvature => e,
                    LineKind::MinTime => format!("min-time: {e}"),
                };
                if key == self.car_key {
                    self.error = Some(e.clone());
                }
                Some(format!("racing line: {e}"))
            }
        }
    }

    /// Block until the running computation (and any pending one) is done,
    /// at most `timeout` (headless rendering and tests).
    pub fn wait(&mut self, timeout: Duration) -> Option<String> {
        let t0 = Instant::now();
        let mut status = None;
        while self.computing() && t0.elapsed() < timeout {
            if let Some(s) = self.poll() {
                status = Some(s);
            }
            if self.computing() {
                std::thread::sleep(Duration::from_millis(5));
            }
        }
        status
    }
}

/// The largest offset, placed on the lap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaxOffset {
    pub x_m: f64,
    pub y_m: f64,
    /// Minimum-time minus minimum-curvature [m], positive to the left.
    pub offset_m: f64,
    /// Distance along the shown lap of its nearest station [m].
    pub lap_s_m: f64,
    /// The corner whose apex is within [`CORNER_NEAR_M`] of it.
    pub corner: Option<usize>,
}

/// What the overlay panel draws, built from the lines and the lap.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LinesView {
    /// The track's left and right edges (from the corridor; none without).
    pub edges: [Vec<(f64, f64)>; 2],
    pub driven: Vec<(f64, f64)>,
    pub min_curv: Vec<(f64, f64)>,
    pub min_time: Vec<(f64, f64)>,
    /// `[x_min, x_max, y_min, y_max]` of every line drawn [m].
    pub bounds: [f64; 4],
    /// The offset against lap distance: `(m along the lap, offset m)`.
    pub trace: Vec<(f64, f64)>,
    pub max: Option<MaxOffset>,
    pub mean_abs_m: Option<f64>,
    pub driven_lap_s: f64,
    pub min_curv_lap_s: Option<f64>,
    pub min_time_lap_s: Option<f64>,
    /// The minimum-time line came from the line cache (no solver laps).
    pub from_cache: bool,
    pub min_time_compute_s: Option<f64>,
}

impl LinesView {
    /// The view of `lines` (none yet: only the driven line) over `lap`.
    pub fn new(lines: Option<&Lines>, lap: &Lap) -> LinesView {
        let driven: Vec<(f64, f64)> = lap.samples.iter().map(|s| (s.x_m, s.y_m)).collect();
        let mut v = LinesView {
            driven,
            driven_lap_s: lap.lap_time_s,
            ..LinesView::default()
        };
        if let Some(l) = lines {
            v.edges = edges(&l.corridor.edges);
            v.min_curv = thin(&l.min_curv.track);
            v.min_curv_lap_s = Some(l.min_curv.lap_time_s);
            if let Some(mt) = &l.min_time {
                v.min_time = thin(&mt.track);
                v.min_time_lap_s = Some(mt.lap_time_s);
                v.from_cache = mt.laps == 0;
                v.min_time_compute_s = l.min_time_compute_s;
            }
            if let Some(o) = &l.offset {
                // Reference distance to lap distance: scaled by the lengths
                // (the same line for an apex track; a centreline against
                // its racing line differs by about 1 %).
                let k = lap.distance_m / l.corridor.reference_length_m.max(1e-9);
                v.trace = o.points.iter().map(|p| (p.s_m * k, p.offset_m)).collect();
                v.mean_abs_m = Some(o.mean_abs_m);
                v.max = Some(place(o, lap));
            }
        }
        v.bounds = bounds(&[&v.driven, &v.min_curv, &v.min_time]);
        v
    }
}

/// Every [`MAP_STEP_M`]-th point of a line (the map cannot show more).
fn thin(t: &Track) -> Vec<(f64, f64)> {
    let every = (MAP_STEP_M / raceline::LINE_STEP_M).round().max(1.0) as usize;
    let mut pts: Vec<(f64, f64)> = t
        .stations
        .iter()
        .step_by(every)
        .map(|s| (s.x_m, s.y_m))
        .collect();
    if let Some(last) = t.stations.last()
        && !(t.stations.len() - 1).is_multiple_of(every)
    {
        pts.push((last.x_m, last.y_m));
    }
    if t.closed
        && let Some(&first) = pts.first()
    {
        pts.push(first);
    }
    pts
}

/// The edge polylines: each point moved by its width along the normal of
/// the edge line (central difference of the points).
fn edges(e: &crate::track::corridor::Edges) -> [Vec<(f64, f64)>; 2] {
    let n = e.xy.len();
    let mut out = [Vec::with_capacity(n + 1), Vec::with_capacity(n + 1)];
    if n < 2 {
        return out;
    }
    for i in 0..n {
        let (a, b) = if e.closed {
            ((i + n - 1) % n, (i + 1) % n)
        } else {
            (i.saturating_sub(1), (i + 1).min(n - 1))
        };
        let (dx, dy) = (e.xy[b][0] - e.xy[a][0], e.xy[b][1] - e.xy[a][1]);
        let len = dx.hypot(dy);
        if len <= 0.0 {
            continue;
        }
        let (nx, ny) = (-dy / len, dx / len);
        let [wl, wr] = e.widths[i];
        let p = e.xy[i];
        out[0].push((p[0] + nx * wl, p[1] + ny * wl));
        out[1].push((p[0] - nx * wr, p[1] - ny * wr));
    }
    if e.closed {
        for side in &mut out {
            if let Some(&first) = side.first() {
                side.push(first);
            }
        }
    }
    out
}

fn bounds(lines: &[&Vec<(f64, f64)>]) -> [f64; 4] {
    let mut b = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for &(x, y) in lines.iter().flat_map(|l| l.iter()) {
        b = [b[0].min(x), b[1].max(x), b[2].min(y), b[3].max(y)];
    }
    if !b[0].is_finite() {
        return [0.0, 1.0, 0.0, 1.0];
    }
    b
}

/// The largest offset on the lap: its nearest station and corner.
fn place(o: &LineOffset, lap: &Lap) -> MaxOffset {
    let p = o.max_point();
    let near = lap.samples.iter().min_by(|a, b| {
        let da = (a.x_m - p.x_m).hypot(a.y_m - p.y_m);
        let db = (b.x_m - p.x_m).hypot(b.y_m - p.y_m);
        da.total_cmp(&db)
    });
    let lap_s_m = near.map_or(p.s_m, |s| s.s_m);
    let gap = |a: f64| {
        let d = (a - lap_s_m).abs();
        if lap.closed {
            d.min(lap.distance_m - d)
        } else {
            d
        }
    };
    let corner = lap
        .corners
        .iter()
        .map(|c| (c.number, gap(c.apex_m)))
        .filter(|c| c.1 <= CORNER_NEAR_M)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|c| c.0);
    MaxOffset {
        x_m: p.x_m,
        y_m: p.y_m,
        offset_m: p.offset_m,
        lap_s_m,
        corner,
    }
}
