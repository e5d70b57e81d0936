//! `apex tui` (and `apex` on a terminal): loads the car and track, then
//! hands an [`App`] to the trainer's event loop or to headless rendering.

use super::{CarArgs, TrackArgs, load_car};
use crate::Error;
use crate::sim::SimOptions;
use crate::tui::lines::LineSource;
use crate::tui::{App, headless_paced, run_terminal};

/// `apex tui` as given on the command line.
#[derive(Debug, Clone, clap::Args)]
pub struct TuiCommand {
    #[command(flatten)]
    pub car: CarArgs,
    #[command(flatten)]
    pub track: TrackArgs,
    /// Render frames to a test backend and print the last one instead of opening the terminal
    #[arg(long)]
    pub headless: bool,
    /// Frames to render in --headless mode (one 33 ms frame of playback each)
    #[arg(long, value_name = "N", default_value_t = 1, requires = "headless")]
    pub frames: u32,
    /// Screen size in --headless mode
    #[arg(long, value_name = "WxH", default_value = "120x40", requires = "headless", value_parser = parse_size)]
    pub size: (u16, u16),
    /// Print render and re-simulation time histograms (p50/p99/max) on exit
    #[arg(long)]
    pub stats: bool,
    /// In --headless mode, draw one frame every 33 ms of wall time as the live trainer does (default: as fast as possible)
    #[arg(long, requires = "headless")]
    pub realtime: bool,
    /// Open the racing-line overlay on the map (key L): the driven, minimum-curvature and minimum-time lines; in --headless mode the lines are computed before the frames are drawn
    #[arg(long)]
    pub lines: bool,
}

impl Default for TuiCommand {
    fn default() -> Self {
        TuiCommand {
            car: CarArgs::default(),
            track: TrackArgs::default(),
            headless: false,
            frames: 1,
            size: (120, 40),
            stats: false,
            realtime: false,
            lines: false,
        }
    }
}

/// Parse `WIDTHxHEIGHT` (e.g. `120x40`).
pub fn parse_size(text: &str) -> Result<(u16, u16), crate::InputError> {
    let bad = || {
        crate::InputError::new(
            "--size",
            format!("`{text}`"),
            "expected WIDTHxHEIGHT, e.g. 120x40, each 1..=1000",
        )
    };
    let (w, h) = text.trim().split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u16 = w.trim().parse().map_err(|_| bad())?;
    let h: u16 = h.trim().parse().map_err(|_| bad())?;
    if !(1..=1000).contains(&w) || !(1..=1000).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

/// Longest wait for the racing lines in --headless mode.
pub const HEADLESS_LINES_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(300);

/// Load the car and track of `cmd` into an App, its racing lines (`L`)
/// computed through the line cache as `apex track line` does.
pub fn load_app(cmd: &TuiCommand) -> Result<App, Error> {
    let (spec, car) = load_car(&cmd.car)?;
    let track = cmd.track.load(&car)?;
    let opts = SimOptions::default();
    let mut app = App::new(spec, track, opts)?;
    app.set_line_source(line_source(cmd.track.track.clone(), opts));
    Ok(app)
}

/// The trainer's racing lines for a car: [`super::track::racing_line`] on
/// the track file (its corridor: a TUM centreline's own, an apex track's
/// widths), the default margin, the laps at the trainer's step and solver;
/// minimum-time lines go through the line cache.
pub fn line_source(track: Option<std::path::PathBuf>, opts: SimOptions) -> LineSource {
    LineSource::new(move |car, kind| {
        let req = super::track::LineRequest {
            kind,
            margin_m: crate::track::tum::MARGIN_M,
            step_m: opts.step_m,
            mode: opts.mode,
        };
        super::track::racing_line(track.as_deref(), car, &req).map_err(|e| e.to_string())
    })
}

/// Run `apex tui`: the text to print when it ends (the headless frame
/// and/or the `--stats` report).
pub fn run(cmd: &TuiCommand) -> Result<String, Error> {
    use std::io::IsTerminal;
    if !cmd.headless && !std::io::stdout().is_terminal() {
        return Err(crate::InputError::new(
            "apex tui",
            "standard output",
            "is not a terminal; use --headless to print frames instead",
        )
        .into());
    }
    let mut app = load_app(cmd)?;
    if cmd.lines {
        app.toggle_lines();
        if cmd.headless {
            app.wait_lines(HEADLESS_LINES_TIMEOUT);
        }
    }
    let mut out = String::new();
    if cmd.headless {
        out = headless_paced(&mut app, cmd.frames, cmd.size, cmd.realtime)?;
    } else {
        run_terminal(&mut app)?;
    }
    if cmd.stats {
        if !out.is_empty() && !out.ends_with('\n') {
            out.push('\n');
        }
        out.push_str(&app.stats.report());
    }
    Ok(out.trim_end_matches('\n').to_string())
}
