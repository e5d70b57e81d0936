//! `apex track info` and `apex track export`: functions that return the text
//! to print, so they are testable without a process.

use super::{CarArgs, CurvatureFrom};
use crate::Error;
use crate::car::Car;
use crate::raceline::{self, LineKind, LineOptions, MinTimeOptions, RacingLine};
use crate::sim::Simulator;
use crate::track::corridor::Corridor;
use crate::track::{CurvatureSource, LoadOptions, Track, TrackKind};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// `apex track` subcommands.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum TrackCommand {
    /// Name, length, corners, tightest radius, sectors and (for a centreline) the racing line
    Info {
        /// Track file (apex TOML, TUM centreline or racing-line CSV, OpenLAP CSV) or a shipped name (club, skidpad, acceleration, autocross)
        file: PathBuf,
        /// Car file whose width bounds the racing line; default: the embedded car
        #[arg(long, value_name = "FILE")]
        car: Option<PathBuf>,
        /// For logged-data (OpenLAP) tracks: derive curvature from the yaw rate or the lateral acceleration
        #[arg(long, value_enum, value_name = "FROM", default_value_t = CurvatureFrom::YawRate)]
        curvature_from: CurvatureFrom,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
        /// For logged-data (OpenLAP) tracks: repair single-sample spikes by a median filter instead of refusing the file
        #[arg(long)]
        despike: bool,
        /// Also compute this racing line for the car and report it and its lap (needs the track's widths)
        #[arg(long, value_enum, value_name = "KIND")]
        line: Option<LineArg>,
    },
    /// Write the driven line as CSV (`# x_m,y_m`, with widths where known)
    Export {
        /// Track file or shipped name
        file: PathBuf,
        /// Output CSV file
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
        /// Overwrite the output file if it exists (a regular file only)
        #[arg(long)]
        force: bool,
        /// Car file whose width bounds the racing line; default: the embedded car
        #[arg(long, value_name = "FILE")]
        car: Option<PathBuf>,
        /// For logged-data (OpenLAP) tracks: derive curvature from the yaw rate or the lateral acceleration
        #[arg(long, value_enum, value_name = "FROM", default_value_t = CurvatureFrom::YawRate)]
        curvature_from: CurvatureFrom,
        /// For logged-data (OpenLAP) tracks: repair single-sample spikes by a median filter instead of refusing the file
        #[arg(long)]
        despike: bool,
    },
    /// Compute a racing line for a car and write it (`.csv`: `# x_m,y_m`; `.toml`: stations with widths)
    Line {
        /// Track with widths: a TUM centreline CSV, an apex TOML track, or a shipped name (club)
        file: PathBuf,
        #[command(flatten)]
        car: CarArgs,
        /// Which line
        #[arg(long, value_enum, value_name = "KIND", default_value_t = LineArg::MinCurvature)]
        line: LineArg,
        /// Output file (.csv or .toml)
        #[arg(short = 'o', long, value_name = "FILE")]
        out: Option<PathBuf>,
        /// Overwrite the output file if it exists (a regular file only)
        #[arg(long)]
        force: bool,
        /// Clearance from the edges beyond half the car width, metres (negative: onto the kerbs)
        #[arg(long, value_name = "M", default_value_t = crate::track::tum::MARGIN_M, allow_negative_numbers = true)]
        margin: f64,
        /// Station spacing the line's lap is solved at, metres
        #[arg(long, value_name = "M", default_value_t = 5.0)]
        step_m: f64,
        /// The envelope solver instead of the full model at every station (faster, for many laps)
        #[arg(long)]
        envelope: bool,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
    },
    /// Build a track (apex TOML) from a recorded lap of a log file
    FromReplay(FromReplay),
}

/// `apex track from-replay`: a track from a recorded lap.
#[derive(Debug, Clone, clap::Args)]
pub struct FromReplay {
    /// Log file (any format `apex replay info` reads)
    pub file: PathBuf,
    /// Lap to take the line from (a number or `best`)
    #[arg(long, value_name = "N|best", default_value = "best")]
    pub lap: String,
    /// Output track file (apex TOML)
    #[arg(short = 'o', long, value_name = "FILE")]
    pub out: PathBuf,
    /// Overwrite the output file if it exists (a regular file only)
    #[arg(long)]
    pub force: bool,
    /// Station spacing of the track [m]
    #[arg(long, value_name = "M", default_value_t = crate::replay::track::STEP_M)]
    pub step_m: f64,
    #[command(flatten)]
    pub read: super::replay::ReadArgs,
}

/// `apex track from-replay FILE [--lap N] -o track.toml`.
pub fn from_replay(c: &FromReplay) -> Result<String, Error> {
    super::check_arg("--step-m", Some(c.step_m), 50.0, "m")?;
    let (s, lap) = super::replay::load_lap(&c.file, &c.lap, &c.read)?;
    let name = format!("{} (recorded)", lap.track_name);
    let t = crate::replay::track::track_from_lap(&lap, &name, c.step_m);
    let comment = format!(
        "Track from lap {} ({}) of {}\nby apex track from-replay; curvature from the recorded lap, widths unknown (10 m)",
        c.lap,
        crate::format::fmt_time(lap.lap_time_s),
        s.file
    );
    let text = crate::replay::track::track_toml(&t, &comment);
    // What apex writes it must read back.
    crate::track::segments::parse(&c.out.display().to_string(), &text)?;
    crate::fsutil::write_atomic(&c.out, text.as_bytes(), c.force)?;
    Ok(format!(
        "wrote {} ({:.1} m, {}, {} corners) to {}",
        t.name,
        t.length_m,
        if t.closed { "closed" } else { "open" },
        crate::track::find_corners(&t.stations).len(),
        c.out.display()
    ))
}

/// Run an `apex track` subcommand.
pub fn run(cmd: &TrackCommand) -> Result<String, Error> {
    let source = |c: CurvatureFrom| {
        super::TrackArgs {
            track: None,
            curvature_from: c,
            despike: false,
        }
        .source()
    };
    match cmd {
        TrackCommand::Info {
            file,
            car,
            curvature_from,
            json,
            despike,
            line,
        } => info_line(
            file,
            car.as_deref(),
            *json,
            source(*curvature_from),
            *despike,
            *line,
        ),
        TrackCommand::Export {
            file,
            out,
            force,
            car,
            curvature_from,
            despike,
        } => export_opts(
            file,
            out,
            *force,
            car.as_deref(),
            source(*curvature_from),
            *despike,
        ),
        TrackCommand::Line {
            file,
            car,
            line,
            out,
            force,
            margin,
            step_m,
            envelope,
            json,
        } => line_cmd(
            file,
            car,
            &LineRequest {
                kind: line.kind(),
                margin_m: *margin,
                step_m: *step_m,
                mode: super::sim_options(*step_m, *envelope).mode,
            },
            out.as_deref(),
            *force,
            *json,
        ),
        TrackCommand::FromReplay(c) => from_replay(c),
    }
}

fn load(
    track: &Path,
    car: Option<&Path>,
    curvature: CurvatureSource,
    despike: bool,
) -> Result<(Track, f64), Error> {
    let (_, car) = super::load_car(&CarArgs {
        car: car.map(Path::to_path_buf),
        ..CarArgs::default()
    })?;
    let t = super::load_track_opts(Some(track), &car, curvature, despike)?;
    Ok((t, car.geometry.width_m))
}

/// `apex track info F [--car C] [--json]`.
pub fn info(
    track: &Path,
    car: Option<&Path>,
    json: bool,
    curvature: CurvatureSource,
) -> Result<String, Error> {
    info_opts(track, car, json, curvature, false)
}

/// [`info`] with `--despike` for logged data.
pub fn info_opts(
    track: &Path,
    car: Option<&Path>,
    json: bool,
    curvature: CurvatureSource,
    despike: bool,
) -> Result<String, Error> {
    info_line(track, car, json, curvature, despike, None)
}

/// [`info_opts`] with the driven line's lap for the car and, with `line`,
/// a racing line computed for it (JSON `line`, text `line` rows).
pub fn info_line(
    track: &Path,
    car: Option<&Path>,
    json: bool,
    curvature: CurvatureSource,
    despike: bool,
    line: Option<LineArg>,
) -> Result<String, Error> {
    let (t, width) = load(track, car, curvature, despike)?;
    let i = crate::track::info::summarise(&t, width);
    let (_, the_car) = super::load_car(&CarArgs {
        car: car.map(Path::to_path_buf),
        ..CarArgs::default()
    })?;
    let step_m = 5.0;
    // A track the car cannot lap still has its summary.
    let driven = crate::sim::simulate(&the_car, &t, &super::sim_options(step_m, false))
        .ok()
        .map(|l| l.lap_time_s);
    let computed = match line {
        Some(l) => {
            let req = LineRequest {
                kind: l.kind(),
                margin_m: crate::track::tum::MARGIN_M,
                step_m,
                mode: crate::sim::SolveMode::Exact,
            };
            Some((racing_line(Some(track), &the_car, &req)?.0, req))
        }
        None => None,
    };
    let driven_kind = if t.raceline_length_m.is_some() {
        "min-curvature"
    } else {
        "as-given"
    };
    if json {
        let mut v = serde_json::to_value(rounded(&i)).expect("track info serialises");
        v["driven_line"] = serde_json::json!({
            "kind": driven_kind,
            "car": the_car.name,
            "lap_time_s": driven.map(|t| crate::format::r(t, 3)),
            "step_m": step_m,
        });
        v["line"] = match &computed {
            Some((l, req)) => line_value(l, req),
            None => v["driven_line"].clone(),
        };
        return Ok(serde_json::to_string_pretty(&v).expect("track info serialises"));
    }
    let mut s = String::new();
    let _ = writeln!(s, "{} ({})", i.name, i.source);
    let _ = writeln!(
        s,
        "  length        {:.1} m, {}{}",
        i.length_m,
        if i.closed {
            "closed circuit"
        } else {
            "open course"
        },
        line_for(&t, width)
    );
    if let Some(v) = i.start_speed_mps {
        let _ = writeln!(s, "  start speed   {:.1} m/s", v);
    }
    let _ = writeln!(s, "  corners       {}", i.corners);
    match i.min_radius_m {
        Some(r) => {
            let _ = writeln!(s, "  tightest      R {r:.1} m");
        }
        None => {
            let _ = writeln!(s, "  tightest      straight");
        }
    }
    if i.sectors_m.is_empty() {
        let _ = writeln!(s, "  sectors       1");
    } else {
        let b: Vec<String> = i.sectors_m.iter().map(|b| format!("{b:.1}")).collect();
        let _ = writeln!(
            s,
            "  sectors       {} (boundaries at {} m)",
            i.sectors_m.len() + 1,
            b.join(", ")
        );
    }
    if i.elevation_range_m > 0.0 {
        let _ = writeln!(s, "  elevation     {:.1} m range", i.elevation_range_m);
    }
    if let (Some(rl), Some(cl)) = (i.raceline_length_m, i.centreline_length_m) {
        let _ = writeln!(
            s,
            "  racing line   {:.1} m (centreline {:.1} m, {:+.2} %), for a car {:.2} m wide",
            rl,
            cl,
            (rl / cl - 1.0) * 100.0,
            width
        );
    }
    if let Some(w) = i.width_use {
        let _ = writeln!(
            s,
            "  width use     {:.0} % of the usable half-width on average, at the usable edge {:.0} % of the lap, closest {:.2} m from an edge",
            w.mean_fraction * 100.0,
            w.at_limit_fraction * 100.0,
            w.min_edge_clearance_m
        );
    }
    if let Some(lap) = driven {
        let _ = writeln!(
            s,
            "  lap           {} on the {} line for {} ({} m stations)",
            crate::format::fmt_time(lap),
            driven_kind,
            the_car.name,
            step_m
        );
    }
    if let Some((l, _)) = &computed {
        let _ = writeln!(
            s,
            "  {:<13} {} ({:+.3} s vs the minimum-curvature line), {:.1} m",
            l.kind.as_str(),
            crate::format::fmt_time(l.lap_time_s),
            l.lap_time_s - l.min_curvature_lap_time_s,
            l.track.length_m
        );
    }
    Ok(s.trim_end().to_string())
}

/// `apex track export F --out G.csv [--force] [--car C]`.
pub fn export(
    track: &Path,
    out: &Path,
    force: bool,
    car: Option<&Path>,
    curvature: CurvatureSource,
) -> Result<String, Error> {
    export_opts(track, out, force, car, curvature, false)
}

/// [`export`] with `--despike` for logged data.
pub fn export_opts(
    track: &Path,
    out: &Path,
    force: bool,
    car: Option<&Path>,
    curvature: CurvatureSource,
    despike: bool,
) -> Result<String, Error> {
    let (t, width) = load(track, car, curvature, despike)?;
    let text = crate::track::info::export_csv(&t);
    crate::fsutil::write_atomic(out, text.as_bytes(), force)?;
    Ok(format!(
        "wrote {} points ({:.1} m, {}{}) to {}",
        t.stations.len(),
        t.length_m,
        if t.closed { "closed" } else { "open" },
        line_for(&t, width),
        out.display()
    ))
}

/// `; racing line for a car W m wide` when the driven line was computed
/// from a centreline: its length depends on the car's width (a narrower car
/// cuts the corners more), so `info` and `export` agree only for the same
/// `--car` (Monza: 5764.8 m for the GT3's 2.04 m, 5762.5 m for the
/// formula-student car).
fn line_for(t: &Track, width_m: f64) -> String {
    if t.raceline_length_m.is_some() {
        format!(", racing line for a car {width_m:.2} m wide")
    } else {
        String::new()
    }
}

/// The summary with lengths and distances rounded to the millimetre and
/// fractions to 1e-4, for stable JSON.
pub fn rounded(i: &crate::track::info::TrackInfo) -> crate::track::info::TrackInfo {
    use crate::format::r;
    let mm = |x: f64| r(x, 3);
    let mut o = i.clone();
    o.length_m = mm(o.length_m);
    o.min_radius_m = o.min_radius_m.map(mm);
    o.sectors_m = o.sectors_m.iter().map(|&x| mm(x)).collect();
    o.raceline_length_m = o.raceline_length_m.map(mm);
    o.centreline_length_m = o.centreline_length_m.map(mm);
    o.elevation_range_m = mm(o.elevation_range_m);
    o.start_speed_mps = o.start_speed_mps.map(mm);
    if let Some(w) = o.width_use.as_mut() {
        w.mean_fraction = r(w.mean_fraction, 4);
        w.at_limit_fraction = r(w.at_limit_fraction, 4);
        w.min_edge_clearance_m = mm(w.min_edge_clearance_m);
    }
    o
}

/// Which racing line, on the command line.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum LineArg {
    /// Geometry only: the least total curvature inside the widths
    #[default]
    MinCurvature,
    /// The car's own fastest line, found by the lap solver from the minimum-curvature one
    MinTime,
}

impl LineArg {
    pub fn kind(self) -> LineKind {
        match self {
            LineArg::MinCurvature => LineKind::MinCurvature,
            LineArg::MinTime => LineKind::MinTime,
        }
    }
}

/// The racing-line options every command that computes a line shares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineRequest {
    pub kind: LineKind,
    /// Clearance beyond half the car width [m]; negative puts the car on
    /// the kerbs.
    pub margin_m: f64,
    /// Station spacing the line's lap is solved at [m].
    pub step_m: f64,
    pub mode: crate::sim::SolveMode,
}

/// Allowed `--margin` range [m]: from 1 m over the edge (onto a kerb) to
/// 5 m inside it.
pub const MARGIN_RANGE_M: (f64, f64) = (-1.0, 5.0);

/// `--margin` within [`MARGIN_RANGE_M`].
pub fn check_margin(margin_m: f64) -> Result<(), Error> {
    let (a, b) = MARGIN_RANGE_M;
    if margin_m.is_finite() && (a..=b).contains(&margin_m) {
        return Ok(());
    }
    Err(crate::InputError::new(
        "--margin",
        "value",
        format!("{margin_m} is out of range; allowed: [{a}, {b}] m"),
    )
    .into())
}

/// The corridor a line for `car` is solved in: a TUM centreline's own
/// (nodes on the smoothed centreline, edges from its widths), or one built
/// around any other track that knows its widths (apex TOML tracks). Also
/// returns the text the track was read from, for the cache key.
pub fn corridor_for(
    track: Option<&Path>,
    car: &Car,
    margin_m: f64,
) -> Result<(Corridor, String), Error> {
    let opts = LoadOptions {
        vehicle_width_m: car.geometry.width_m,
        margin_m,
        ..LoadOptions::default()
    };
    let file = track.map_or("embedded:club".to_string(), |p| p.display().to_string());
    let mut key_text = None;
    if let Some(p) = track.filter(|p| p.is_file()) {
        let text = crate::fsutil::read_text_limited(p, crate::fsutil::MAX_TRACK_FILE_BYTES)?;
        if crate::track::detect_kind(&file, &text)? == TrackKind::Centreline {
            let imp = crate::track::tum::import_centreline(&file, &text, &opts)?;
            return Ok((imp.corridor, text));
        }
        key_text = Some(text);
    }
    let t = super::load_track_opts(track, car, CurvatureSource::default(), false)?;
    let corridor = raceline::corridor_of(&t, opts.clearance_m()).ok_or_else(|| -> Error {
        crate::InputError::new(
            &file,
            "widths",
            "a racing line needs the track's widths (a TUM centreline with widths, or an apex \
             TOML track with width_m); this track has none",
        )
        .into()
    })?;
    // A file is identified by its text, an embedded track by its name (and
    // apex's version, in the key).
    let text = key_text.unwrap_or(file);
    Ok((corridor, text))
}

/// The racing line of `req` for `car` on `track`. A minimum-time line is
/// kept in the line cache ([`cache_dir`]) under a hash of the car, the
/// track text and the options, so the next command with the same inputs
/// reuses it; the cache never holds anything but apex's own files.
pub fn racing_line(
    track: Option<&Path>,
    car: &Car,
    req: &LineRequest,
) -> Result<(RacingLine, Corridor), Error> {
    check_margin(req.margin_m)?;
    super::check_step(req.step_m)?;
    let (corridor, text) = corridor_for(track, car, req.margin_m)?;
    let sim = Simulator::new(car, req.mode);
    let opts = LineOptions {
        kind: req.kind,
        min_time: MinTimeOptions {
            step_m: req.step_m,
            ..MinTimeOptions::default()
        },
    };
    if req.kind == LineKind::MinCurvature {
        return Ok((raceline::solve(&corridor, &sim, &opts)?, corridor));
    }
    let key = cache_key(car, &text, req);
    let cached = cache_dir()
        .map(|d| d.join(format!("{key:016x}.txt")))
        .and_then(|p| read_cached(&p, corridor.len()));
    if let Some(alpha) = cached {
        let track = corridor.line(&alpha, raceline::LINE_STEP_M, true);
        let start = corridor.min_curvature(raceline::LINE_STEP_M);
        let t = sim.run(&track, req.step_m)?.lap_time_s;
        let t0 = sim.run(&start.track, req.step_m)?.lap_time_s;
        let line = RacingLine {
            kind: LineKind::MinTime,
            track,
            offsets_m: alpha,
            lap_time_s: t,
            min_curvature_lap_time_s: t0,
            laps: 0,
        };
        return Ok((line, corridor));
    }
    let line = raceline::solve(&corridor, &sim, &opts)?;
    if let Some(dir) = cache_dir() {
        // A cache that cannot be written only costs the next run time.
        let _ = std::fs::create_dir_all(&dir);
        let mut s = format!("{CACHE_HEADER} {}\n", line.offsets_m.len());
        for a in &line.offsets_m {
            let _ = writeln!(s, "{a:.17e}");
        }
        let _ =
            crate::fsutil::write_atomic(&dir.join(format!("{key:016x}.txt")), s.as_bytes(), true);
    }
    Ok((line, corridor))
}

/// First line of a cached line file, then the node count.
const CACHE_HEADER: &str = "# apex min-time line offsets v1";

/// The line cache: `$APEX_CACHE_DIR`, else `$XDG_CACHE_HOME/apex/lines`,
/// else `$HOME/.cache/apex/lines`; none when none of them is set (an
/// empty `APEX_CACHE_DIR` turns the cache off).
pub fn cache_dir() -> Option<PathBuf> {
    let var = |k: &str| std::env::var_os(k);
    if let Some(d) = var("APEX_CACHE_DIR") {
        return (!d.is_empty()).then(|| PathBuf::from(d));
    }
    if let Some(d) = var("XDG_CACHE_HOME").filter(|d| !d.is_empty()) {
        return Some(PathBuf::from(d).join("apex").join("lines"));
    }
    var("HOME")
        .filter(|d| !d.is_empty())
        .map(|h| PathBuf::from(h).join(".cache").join("apex").join("lines"))
}

/// Hash of everything the line depends on: apex's version, the search's
/// revision, the built car (every parameter), the track text and the
/// options.
fn cache_key(car: &Car, track_text: &str, req: &LineRequest) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    env!("CARGO_PKG_VERSION").hash(&mut h);
    raceline::SEARCH_REVISION.hash(&mut h);
    format!("{car:?}").hash(&mut h);
    track_text.hash(&mut h);
    format!("{req:?}").hash(&mut h);
    h.finish()
}

/// Offsets from a cache file, if it is apex's, complete and finite.
fn read_cached(path: &Path, nodes: usize) -> Option<Vec<f64>> {
    let max = 64 + 32 * nodes as u64;
    let text = crate::fsutil::read_text_limited(path, max).ok()?;
    let mut lines = text.lines();
    let head = lines.next()?;
    let n: usize = head.strip_prefix(CACHE_HEADER)?.trim().parse().ok()?;
    let alpha: Vec<f64> = lines.filter_map(|l| l.trim().parse().ok()).collect();
    (n == nodes && alpha.len() == nodes && alpha.iter().all(|a| a.is_finite())).then_some(alpha)
}

/// `apex track line FILE --car C [--line K] [-o OUT] [--force]`: compute
/// the line, write it (`.csv`: `# x_m,y_m`, driven as given when read
/// back; `.toml`: the stations with offsets and widths) and summarise it.
pub fn line_cmd(
    track: &Path,
    car_args: &CarArgs,
    req: &LineRequest,
    out: Option<&Path>,
    force: bool,
    json: bool,
) -> Result<String, Error> {
    let (_, car) = super::load_car(car_args)?;
    // Refused before the (seconds of) work; write_atomic checks again.
    if let Some(p) = out.filter(|p| !force && p.symlink_metadata().is_ok()) {
        return Err(Error::Exists {
            path: p.display().to_string(),
        });
    }
    let t0 = std::time::Instant::now();
    let (line, corridor) = racing_line(Some(track), &car, req)?;
    let seconds = t0.elapsed().as_secs_f64();
    let (_, worst) = corridor.shortfall(&line.offsets_m, &line.track);
    let min_edge = line
        .track
        .stations
        .iter()
        .map(|s| s.width_left_m.min(s.width_right_m))
        .fold(f64::INFINITY, f64::min);
    if let Some(p) = out {
        let text = if p
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
        {
            line_toml(&line, &car.name)
        } else {
            let mut s = String::from("# x_m,y_m\n");
            for st in &line.track.stations {
                let _ = writeln!(s, "{:.4},{:.4}", st.x_m, st.y_m);
            }
            s
        };
        crate::fsutil::write_atomic(p, text.as_bytes(), force)?;
    }
    if json {
        let v = serde_json::json!({
            "track": line.track.name,
            "car": car.name,
            "line": line_value(&line, req),
            "length_m": crate::format::r(line.track.length_m, 1),
            "min_edge_distance_m": crate::format::r(min_edge, 3),
            "clearance_m": crate::format::r(corridor.clearance_m, 3),
            "clearance_shortfall_m": crate::format::r(worst.max(0.0), 3),
            "solver_laps": line.laps,
            "compute_s": crate::format::r(seconds, 3),
            "out": out.map(|p| p.display().to_string()),
        });
        return Ok(serde_json::to_string_pretty(&v).expect("line serialises"));
    }
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} line, {} on {}",
        line.kind.as_str(),
        car.name,
        line.track.name
    );
    let _ = writeln!(
        s,
        "  lap           {} ({:+.3} s vs the minimum-curvature line {}), at {} m stations",
        crate::format::fmt_time(line.lap_time_s),
        line.lap_time_s - line.min_curvature_lap_time_s,
        crate::format::fmt_time(line.min_curvature_lap_time_s),
        req.step_m
    );
    let _ = writeln!(
        s,
        "  line          {:.1} m, closest {:.2} m from an edge (clearance {:.2} m = half the car + margin {:+.2} m)",
        line.track.length_m, min_edge, corridor.clearance_m, req.margin_m
    );
    let _ = writeln!(
        s,
        "  computed in   {:.2} s ({} solver laps{})",
        seconds,
        line.laps,
        if line.laps == 0 && line.kind == LineKind::MinTime {
            ", from the line cache"
        } else {
            ""
        }
    );
    if let Some(p) = out {
        let _ = writeln!(s, "  wrote         {}", p.display());
    }
    Ok(s.trim_end().to_string())
}

/// A line's kind and lap times as JSON.
pub fn line_value(line: &RacingLine, req: &LineRequest) -> serde_json::Value {
    use crate::format::r;
    serde_json::json!({
        "kind": line.kind.as_str(),
        "lap_time_s": r(line.lap_time_s, 3),
        "min_curvature_lap_time_s": r(line.min_curvature_lap_time_s, 3),
        "margin_m": r(req.margin_m, 3),
        "step_m": req.step_m,
    })
}

/// The line as TOML: what it is, then one `[[station]]` per metre.
fn line_toml(line: &RacingLine, car: &str) -> String {
    let mut s = String::new();
    let q = |x: &str| toml::Value::String(x.to_string()).to_string();
    let _ = writeln!(
        s,
        "# apex racing line (stations every {} m)",
        raceline::LINE_STEP_M
    );
    let _ = writeln!(s, "kind = {}", q(line.kind.as_str()));
    let _ = writeln!(s, "track = {}", q(&line.track.name));
    let _ = writeln!(s, "car = {}", q(car));
    let _ = writeln!(s, "closed = {}", line.track.closed);
    let _ = writeln!(s, "length_m = {:.3}", line.track.length_m);
    let _ = writeln!(s, "lap_time_s = {:.3}", line.lap_time_s);
    let _ = writeln!(
        s,
        "min_curvature_lap_time_s = {:.3}",
        line.min_curvature_lap_time_s
    );
    for st in &line.track.stations {
        let _ = writeln!(
            s,
            "\n[[station]]\ns_m = {:.3}\nx_m = {:.4}\ny_m = {:.4}\ncurvature_per_m = {:.6e}\nwidth_left_m = {:.4}\nwidth_right_m = {:.4}",
            st.s_m, st.x_m, st.y_m, st.curvature_per_m, st.width_left_m, st.width_right_m
        );
    }
    s
}
