//! The trainer's state and its `update(event)`: playback, setup editing
//! with undo, re-simulation, the corner table, the save prompt, quitting and
//! the troubleshooter. Everything a panel shows is computed here or in
//! [`super::data`] (envelope at the current speed, trail, delta trace,
//! corner rows, setup rows); the panels in [`super::render`] only draw.
//!
//! An App is built on a car and track that it simulates ([`App::new`]), or
//! on a given lap and reference ([`App::with_laps`], a recorded lap against
//! the simulated limit lap): then the setup cannot be edited, since the
//! recorded lap would not follow it.

pub use super::data::{
    CornerRow, DELTA_CLASSES, GgRange, LIMIT_CLASSES, MapData, MapRun, SPEED_CLASSES, Traces,
    corner_rows, delta_class, gg_range, limit_class, runs, speed_class, window,
};
use super::params::{PanelParam, ParamKind, display_value, panel_params};
pub use super::params::{short_label, step_decimals};
use super::playback::Playback;
use super::render::cache::RenderCache;
use super::stats::Stats;
use super::theme::Theme;
use super::troubleshooter::{Focus, Troubleshooter};
use crate::Error;
use crate::car::{Car, CarSpec, ParamSpec};
use crate::format::fmt_time;
use crate::sim::{Lap, PhaseBalance, SimOptions};
use crate::track::Track;
use crate::vehicle::VehicleModel;
use crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const G: f64 = crate::G_MPS2;

/// Length of the fading trail on the g-g diagram [s of lap time].
pub const TRAIL_S: f64 = 3.0;
/// Number of points of the friction envelope polygon.
pub const ENVELOPE_POINTS: usize = 72;
/// Scrub step of the arrow keys [s of lap time].
pub const SCRUB_S: f64 = 1.0;
/// Half width of the zoomed trace window [m].
pub const TRACE_ZOOM_HALF_M: f64 = 400.0;
/// A status message fades after this much wall time [s].
pub const STATUS_S: f64 = 6.0;
/// Deltas smaller than this count as "the same lap" [s].
pub const SAME_LAP_S: f64 = 5e-4;

/// An input to [`App::update`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    Key(KeyEvent),
    /// Wall time elapsed since the previous tick.
    Tick(Duration),
    Resize(u16, u16),
}

impl Event {
    /// A plain key press (for tests and scripts).
    pub fn key(code: KeyCode) -> Event {
        Event::Key(KeyEvent::new(code, KeyModifiers::NONE))
    }

    pub fn char(c: char) -> Event {
        Event::key(KeyCode::Char(c))
    }

    pub fn ctrl(c: char) -> Event {
        Event::Key(KeyEvent::new(KeyCode::Char(c), KeyModifiers::CONTROL))
    }
}

/// What the track map is coloured by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapMode {
    Speed,
    Limit,
    /// Where time is gained or lost against the reference.
    Delta,
}

/// Which overlay or prompt has the keyboard.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Mode {
    Normal,
    Help,
    /// Typing the file name to save the setup to; `confirm` = the file
    /// exists and we are asking whether to overwrite it.
    Save {
        input: String,
        confirm: bool,
    },
    Doctor,
    /// The study view: a sweep of the selected key (`v`).
    Study,
    /// `q` with unsaved setup changes: quit, save or stay.
    ConfirmQuit,
}

/// The dashboard's lower half: traces and setup, or the corner table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Screen {
    #[default]
    Dashboard,
    Corners,
    /// The coach panel (`o`): where a recorded lap loses time, per corner.
    Coach,
}

/// One setup change that `u` can take back.
#[derive(Debug, Clone, PartialEq)]
pub struct Undo {
    /// The setup before the change.
    pub spec: CarSpec,
    /// What the change was, for the status line.
    pub what: String,
}

/// One row of the setup panel.
#[derive(Debug, Clone, PartialEq, Hash)]
pub struct SetupRow {
    pub key: &'static str,
    pub section: &'static str,
    pub label: String,
    /// The value as shown, in the engineer's unit (`ideal` for an unset
    /// brake bias).
    pub value: String,
    pub unit: &'static str,
    /// The quasi-steady model reacts to it on this car (`~` otherwise:
    /// dampers, toe, a torque split on a two-wheel-drive car).
    pub modelled: bool,
    /// Differs from the file's value.
    pub changed: bool,
}

/// What the panels show at the current position; refreshed on every tick
/// and change.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct View {
    /// Friction envelope at the current speed as `(rightward g, forward g)`:
    /// screen coordinates of the g-g diagram, where the point moves the way
    /// the acceleration points as the driver sees it (a left turn to the
    /// left, braking down). `Sample::ay_mps2` is positive to the left, so
    /// rightward g is `-ay/g`.
    pub envelope_g: Vec<(f64, f64)>,
    pub envelope_speed_mps: f64,
    /// Trail of the last [`TRAIL_S`] seconds: `(rightward g, forward g, age s)`, oldest first.
    pub trail_g: Vec<(f64, f64, f64)>,
    /// Current point `(rightward g, forward g)`.
    pub point_g: (f64, f64),
    /// The reference lap's point at the same distance (g-g ghost).
    pub ref_point_g: Option<(f64, f64)>,
    /// Where the reference car is at the same lap time (map ghost) [m].
    pub ghost_xy: Option<(f64, f64)>,
    /// Combined acceleration over the envelope radius in its direction.
    pub utilisation: Option<f64>,
    /// Friction-ellipse utilisation of the front and rear axle at this
    /// station (the solver's, the same state as the active limit).
    pub axle_util: (f64, f64),
    /// Peak-grip slip angles of the front and rear axle at the current speed [deg].
    pub peak_slip_deg: (f64, f64),
    /// Current time minus reference time at the current distance [s].
    pub delta_here_s: f64,
    /// Axis range of the g-g diagram, fixed for a lap (see [`gg_range`]) so
    /// the envelope visibly grows and shrinks with speed.
    pub gg: GgRange,
}

/// The trainer.
pub struct App {
    pub theme: Theme,
    /// The car as loaded (file, setup files, overrides): what reset returns to.
    pub spec_file: CarSpec,
    /// The car built from `spec_file`.
    pub car_file: Car,
    /// The car being edited.
    pub spec: CarSpec,
    pub car: Car,
    /// The setup last saved (or loaded): quitting asks when `spec` differs.
    pub spec_saved: CarSpec,
    pub track: Track,
    pub sim_opts: SimOptions,
    pub model: VehicleModel,
    pub lap: Lap,
    /// The baseline lap the current one is compared with.
    pub reference: Lap,
    /// The setup can be edited (false for a recorded lap).
    pub editable: bool,
    pub traces: Traces,
    pub ref_traces: Traces,
    /// Current lap minus reference by distance ([`Lap::delta_to`]).
    pub delta: Vec<(f64, f64)>,
    pub corners: Vec<CornerRow>,
    pub corner_sel: usize,
    /// The coach's view of a recorded lap against the reference (none
    /// while the setup is editable: the panel is for replays).
    pub coach: Option<super::coach::CoachView>,
    pub map: MapData,
    pub map_mode: MapMode,
    /// The map mode follows the laps (delta once they differ) until the
    /// user picks one with `m`.
    pub map_mode_auto: bool,
    pub trace_zoom: bool,
    pub screen: Screen,
    pub playback: Playback,
    /// Current station index into `lap.samples`.
    pub idx: usize,
    pub view: View,
    /// The setup panel's parameters; `setup_sel` indexes them and `setup_rows`.
    pub params: Vec<PanelParam>,
    pub setup_sel: usize,
    pub setup_rows: Vec<SetupRow>,
    /// Tunable keys outside `[setup]` (aero, mass, ...) that differ from the
    /// file: `(key, value)`; saved as their own tables.
    pub other_changes: Vec<(&'static str, toml::Value)>,
    /// Setup changes `u` takes back, newest last.
    pub undo: Vec<Undo>,
    pub mode: Mode,
    pub show_debug: bool,
    pub doctor: Troubleshooter,
    /// The study view's sweep (`v`).
    pub study_view: crate::tui::study::StudyView,
    /// One-line message in the header (last action, error); fades after
    /// [`STATUS_S`].
    pub status: String,
    status_seen: String,
    status_age_s: f64,
    pub stats: Stats,
    /// The track at the step, kept between setup steps (rebuilt when
    /// either changes: the cache compares the whole track).
    course: crate::sim::CourseCache,
    pub quit: bool,
    pub frame: u64,
    /// Bumped whenever a lap or the reference changes (render caches key on it).
    pub lap_gen: u64,
    /// Directory a relative save path is taken from.
    pub save_dir: PathBuf,
    /// What the panels cached between frames (drawn content that only
    /// changes with the laps or the screen size).
    pub cache: RefCell<RenderCache>,
    /// The transient-handling screen (`y`), when open.
    pub manoeuvre: Option<super::manoeuvre::ManoeuvreScreen>,
    /// The map's racing-line overlay (`L`) and what its panel draws.
    pub lines: super::lines::LineOverlay,
    pub lines_view: super::lines::LinesView,
}

impl App {
    /// Build the trainer on a car spec and a track; simulates the lap (which
    /// is also the first reference).
    pub fn new(spec: CarSpec, track: Track, sim_opts: SimOptions) -> Result<App, Error> {
        let car = spec.build()?;
        let t0 = Instant::now();
        let lap = crate::sim::simulate(&car, &track, &sim_opts)?;
        let took = t0.elapsed();
        let mut app = App::build(spec, car, track, sim_opts, lap.clone(), lap, true);
        app.stats.record_resim(took);
        Ok(app)
    }

    /// The trainer on a given lap against a given reference (a recorded lap
    /// against the simulated limit lap of `spec` on `track`). The setup
    /// cannot be edited: the lap would not follow it.
    pub fn with_laps(
        spec: CarSpec,
        track: Track,
        sim_opts: SimOptions,
        lap: Lap,
        reference: Lap,
    ) -> Result<App, Error> {
        let car = spec.build()?;
        Ok(App::build(
            spec, car, track, sim_opts, lap, reference, false,
        ))
    }

    fn build(
        spec: CarSpec,
        car: Car,
        track: Track,
        sim_opts: SimOptions,
        lap: Lap,
        reference: Lap,
        editable: bool,
    ) -> App {
        let model = VehicleModel::new(&car);
        let source =
            super::lines::LineSource::in_process(&track, sim_opts, crate::track::tum::MARGIN_M);
        let lines = super::lines::LineOverlay::new(Some(source), &car);
        let mut app = App {
            theme: Theme::from_env(),
            spec_file: spec.clone(),
            car_file: car.clone(),
            spec_saved: spec.clone(),
            spec,
            car,
            track,
            sim_opts,
            course: crate::sim::CourseCache::default(),
            model,
            traces: Traces::default(),
            ref_traces: Traces::from_lap(&reference),
            delta: Vec::new(),
            corners: Vec::new(),
            corner_sel: 0,
            coach: None,
            map: MapData::default(),
            reference,
            lap,
            editable,
            map_mode: MapMode::Speed,
            map_mode_auto: true,
            trace_zoom: false,
            screen: Screen::Dashboard,
            playback: Playback::default(),
            idx: 0,
            view: View::default(),
            params: panel_params(),
            setup_sel: 0,
            setup_rows: Vec::new(),
            other_changes: Vec::new(),
            undo: Vec::new(),
            mode: Mode::Normal,
            show_debug: false,
            doctor: Troubleshooter::default(),
            study_view: Default::default(),
            status: String::new(),
            status_seen: String::new(),
            status_age_s: 0.0,
            stats: Stats::default(),
            quit: false,
            frame: 0,
            lap_gen: 0,
            save_dir: PathBuf::from("."),
            cache: RefCell::new(RenderCache::default()),
            manoeuvre: None,
            lines,
            lines_view: Default::default(),
        };
        app.refresh_laps();
        app.refresh_setup_rows();
        app.refresh_view();
        app
    }

    /// Handle one event.
    pub fn update(&mut self, event: Event) {
        if let Some(screen) = self.manoeuvre.as_mut() {
            screen.update(event);
            self.quit |= screen.quit;
            if screen.closed {
                self.manoeuvre = None;
            }
            return;
        }
        match event {
            Event::Tick(dt) => {
                self.frame += 1;
                self.playback.advance(dt.as_secs_f64(), self.lap.lap_time_s);
                if let Some(result) = self.doctor.poll() {
                    self.status = result;
                }
                if self.study_view.poll() {
                    self.status = format!("study of {} done", self.study_view.key);
                }
                self.poll_lines();
                self.age_status(dt.as_secs_f64());
                self.sync_idx();
            }
            Event::Resize(_, _) => {}
            Event::Key(k) => {
                if k.kind == KeyEventKind::Release {
                    return;
                }
                if k.modifiers.contains(KeyModifiers::CONTROL)
                    && matches!(k.code, KeyCode::Char('c') | KeyCode::Char('q'))
                {
                    // Ctrl-C asks once when edits would be lost; a second
                    // Ctrl-C quits.
                    if self.mode == Mode::ConfirmQuit {
                        self.quit = true;
                    } else {
                        self.request_quit();
                    }
                    return;
                }
                match self.mode.clone() {
                    Mode::Normal => self.key_normal(k),
                    Mode::Help => match k.code {
                        KeyCode::Esc | KeyCode::Char('?') | KeyCode::Enter => {
                            self.mode = Mode::Normal
                        }
                        KeyCode::Char('q') => self.request_quit(),
                        _ => {}
                    },
                    Mode::Save { input, confirm } => self.key_save(k, input, confirm),
                    Mode::Doctor => self.key_doctor(k),
                    Mode::Study => self.key_study(k),
                    Mode::ConfirmQuit => self.key_confirm_quit(k),
                }
            }
        }
        self.refresh_view();
    }

    /// Clear the status message once it has been up for [`STATUS_S`].
    fn age_status(&mut self, dt_s: f64) {
        if self.status != self.status_seen {
            self.status_seen = self.status.clone();
            self.status_age_s = 0.0;
        } else if !self.status.is_empty() {
            self.status_age_s += dt_s;
            if self.status_age_s > STATUS_S {
                self.status.clear();
                self.status_seen.clear();
            }
        }
    }

    /// The setup differs from the one last saved or loaded.
    pub fn unsaved(&self) -> bool {
        self.editable && self.spec.doc != self.spec_saved.doc
    }

    /// `q`: quit, or ask first when setup edits are unsaved.
    pub fn request_quit(&mut self) {
        if self.unsaved() {
            self.mode = Mode::ConfirmQuit;
        } else {
            self.quit = true;
        }
    }

    fn key_confirm_quit(&mut self, k: KeyEvent) {
        match k.code {
            KeyCode::Char('y') | KeyCode::Char('Y') | KeyCode::Char('q') => self.quit = true,
            KeyCode::Char('s') | KeyCode::Char('S') => {
                self.mode = Mode::Save {
                    input: self.default_save_name(),
                    confirm: false,
                }
            }
            KeyCode::Char('n') | KeyCode::Char('N') | KeyCode::Esc => {
                self.mode = Mode::Normal;
                self.status = "not quitting: the setup changes are still unsaved".into();
            }
            _ => {}
        }
    }

    fn key_normal(&mut self, k: KeyEvent) {
        let lt = self.lap.lap_time_s;
        let corners = matches!(self.screen, Screen::Corners | Screen::Coach);
        match k.code {
            KeyCode::Char('q') => self.request_quit(),
            KeyCode::Esc if corners => self.screen = Screen::Dashboard,
            KeyCode::Esc => self.status = "Esc closes panels and prompts; q quits".into(),
            KeyCode::Char('?') | KeyCode::F(1) => self.mode = Mode::Help,
            KeyCode::Char(' ') => self.toggle_play(),
            KeyCode::Char('+') | KeyCode::Char('=') => self.playback.faster(),
            KeyCode::Char('-') | KeyCode::Char('_') => self.playback.slower(),
            KeyCode::Char('l') => self.playback.looping = !self.playback.looping,
            KeyCode::Char('L') => self.toggle_lines(),
            KeyCode::Right => {
                self.playback.scrub(SCRUB_S, lt);
                self.sync_idx();
            }
            KeyCode::Left => {
                self.playback.scrub(-SCRUB_S, lt);
                self.sync_idx();
            }
            KeyCode::Char('.') => self.step_station(1),
            KeyCode::Char(',') => self.step_station(-1),
            KeyCode::Char('n') => self.jump_corner(true),
            KeyCode::Char('p') => self.jump_corner(false),
            KeyCode::Home => {
                self.playback.t_s = 0.0;
                self.sync_idx();
            }
            KeyCode::Char('m') => {
                self.map_mode_auto = false;
                self.map_mode = match self.map_mode {
                    MapMode::Speed => MapMode::Limit,
                    MapMode::Limit => MapMode::Delta,
                    MapMode::Delta => MapMode::Speed,
                }
            }
            KeyCode::Char('z') => self.trace_zoom = !self.trace_zoom,
            KeyCode::Char('o') => {
                self.screen = if self.screen == Screen::Coach {
                    Screen::Dashboard
                } else {
                    Screen::Coach
                }
            }
            KeyCode::Char('c') => {
                self.screen = if self.screen == Screen::Corners {
                    Screen::Dashboard
                } else {
                    Screen::Corners
                }
            }
            KeyCode::Up | KeyCode::Char('k') if corners => self.select_corner(-1),
            KeyCode::Down | KeyCode::Char('j') if corners => self.select_corner(1),
            KeyCode::Enter if corners => self.select_corner(0),
            KeyCode::Up | KeyCode::Char('k') => {
                self.setup_sel = self
                    .setup_sel
                    .checked_sub(1)
                    .unwrap_or(self.params.len() - 1)
            }
            KeyCode::Down | KeyCode::Char('j') => {
                self.setup_sel = (self.setup_sel + 1) % self.params.len()
            }
            KeyCode::Char(']') | KeyCode::Char('[') if corners => {
                self.status = "the setup panel is hidden: c or Esc shows it".into()
            }
            KeyCode::Char(']') => self.step_selected(1.0),
            KeyCode::Char('[') => self.step_selected(-1.0),
            KeyCode::Char('r') => self.reset_setup(),
            KeyCode::Char('u') => self.undo_change(),
            KeyCode::Char('b') => {
                self.reference = self.lap.clone();
                self.ref_traces = self.traces.clone();
                self.refresh_laps();
                self.status = "reference set to the current lap".into();
            }
            KeyCode::Char('s') => {
                self.mode = Mode::Save {
                    input: self.default_save_name(),
                    confirm: false,
                }
            }
            KeyCode::Char('t') => self.open_doctor(),
            KeyCode::Char('y') => {
                match super::manoeuvre::ManoeuvreScreen::new(&self.spec, self.theme) {
                    Ok(screen) => self.manoeuvre = Some(screen),
                    Err(e) => self.status = format!("manoeuvre: {e}"),
                }
            }
            KeyCode::Char('v') if self.editable => self.open_study(),
            KeyCode::Char('d') => self.show_debug = !self.show_debug,
            _ => {}
        }
    }

    /// Space: pause or play; at the end of a lap that does not loop, play
    /// again from the line.
    pub fn toggle_play(&mut self) {
        let at_end = self.playback.t_s >= self.lap.lap_time_s - 1e-9;
        if self.playback.paused && at_end && !self.playback.looping {
            self.playback.t_s = 0.0;
            self.playback.paused = false;
            self.sync_idx();
        } else {
            self.playback.paused = !self.playback.paused;
        }
    }

    fn key_save(&mut self, k: KeyEvent, mut input: String, confirm: bool) {
        if confirm {
            match k.code {
                KeyCode::Char('y') | KeyCode::Char('Y') => {
                    self.save_setup(&input, true);
                    self.mode = Mode::Normal;
                }
                KeyCode::Esc => {
                    self.mode = Mode::Normal;
                    self.status = "save cancelled".into();
                }
                _ => {
                    self.mode = Mode::Save {
                        input,
                        confirm: false,
                    }
                }
            }
            return;
        }
        match k.code {
            KeyCode::Esc => {
                self.mode = Mode::Normal;
                self.status = "save cancelled".into();
            }
            KeyCode::Enter => {
                if input.trim().is_empty() {
                    return;
                }
                if self.save_setup(&input, false) {
                    self.mode = Mode::Normal;
                } else if self.save_path(&input).exists() {
                    self.mode = Mode::Save {
                        input,
                        confirm: true,
                    };
                }
            }
            KeyCode::Backspace => {
                input.pop();
                self.mode = Mode::Save {
                    input,
                    confirm: false,
                };
            }
            KeyCode::Char(c) if !c.is_control() => {
                input.push(c);
                self.mode = Mode::Save {
                    input,
                    confirm: false,
                };
            }
            _ => {}
        }
    }

    fn key_doctor(&mut self, k: KeyEvent) {
        if self.doctor.pending.is_some() {
            match k.code {
                KeyCode::Char('y') | KeyCode::Char('Y') | KeyCode::Enter => {
                    if let Some(r) = self.doctor.pending.take() {
                        self.apply_remedy_now(&r);
                    }
                }
                _ => {
                    self.doctor.pending = None;
                    self.status = "remedy not applied".into();
                }
            }
            return;
        }
        match k.code {
            KeyCode::Esc | KeyCode::Char('t') => self.mode = Mode::Normal,
            KeyCode::Char('q') => self.request_quit(),
            KeyCode::Char('?') => self.mode = Mode::Help,
            KeyCode::Tab | KeyCode::BackTab | KeyCode::Left | KeyCode::Right => {
                self.doctor.toggle_focus()
            }
            KeyCode::Up | KeyCode::Char('k') => self.doctor.move_sel(-1),
            KeyCode::Down | KeyCode::Char('j') => self.doctor.move_sel(1),
            KeyCode::Enter if self.doctor.focus == Focus::Complaints => self.run_diagnosis(),
            KeyCode::Char('g') => self.run_diagnosis(),
            KeyCode::Char('a') | KeyCode::Enter => self.apply_remedy(),
            KeyCode::Char('u') => self.undo_change(),
            KeyCode::Char(' ') => self.toggle_play(),
            _ => {}
        }
    }

    /// Keep `idx` on the station at the playback time.
    fn sync_idx(&mut self) {
        self.idx = self.lap.index_at_time(self.playback.t_s);
    }

    /// Step `n` stations (pauses playback).
    pub fn step_station(&mut self, n: isize) {
        let len = self.lap.samples.len();
        if len == 0 {
            return;
        }
        self.playback.paused = true;
        let i = self.idx as isize + n;
        let i = if self.lap.closed {
            i.rem_euclid(len as isize) as usize
        } else {
            i.clamp(0, len as isize - 1) as usize
        };
        self.idx = i;
        self.playback.t_s = self.lap.samples[i].t_s;
    }

    /// Jump to the apex of the next (or previous) corner.
    pub fn jump_corner(&mut self, forward: bool) {
        let cs = &self.lap.corners;
        if cs.is_empty() {
            self.status = "no corners on this track".into();
            return;
        }
        let i = self.idx;
        let target = if forward {
            cs.iter()
                .position(|c| c.apex_idx > i)
                .or(if self.lap.closed { Some(0) } else { None })
        } else {
            cs.iter()
                .rposition(|c| c.apex_idx < i)
                .or(if self.lap.closed {
                    Some(cs.len() - 1)
                } else {
                    None
                })
        };
        if let Some(k) = target {
            self.goto_corner(k);
        }
    }

    /// Put the car at the apex of corner `k` (index into `lap.corners`).
    pub fn goto_corner(&mut self, k: usize) {
        let Some(c) = self.lap.corners.get(k) else {
            return;
        };
        let (n, apex) = (c.number, c.apex_idx);
        self.corner_sel = k;
        self.seek_index(apex);
        self.status = format!("corner {n}: apex at {:.0} m", self.lap.samples[apex].s_m);
    }

    /// Move the corner table's selection by `d` rows (0 = stay) and jump to
    /// that corner's apex.
    pub fn select_corner(&mut self, d: isize) {
        let n = self.lap.corners.len();
        if n == 0 {
            self.status = "no corners on this track".into();
            return;
        }
        let k = (self.corner_sel as isize + d).rem_euclid(n as isize) as usize;
        self.goto_corner(k);
    }

    /// The value of a setup key now: the spec's number, else what the car
    /// was built with (`None` = brake bias left to the ideal distribution).
    pub fn param_value(&self, key: &str) -> Option<f64> {
        self.spec
            .get_f64(key)
            .or_else(|| built_value(&self.car, key))
    }

    /// Index of `key` in the setup panel.
    pub fn param_index(&self, key: &str) -> Option<usize> {
        self.params.iter().position(|p| p.key == key)
    }

    /// The key of the selected setup row.
    pub fn selected_key(&self) -> &'static str {
        self.params[self.setup_sel.min(self.params.len() - 1)].key
    }

    /// Step the selected setup parameter by `dir` steps (a word parameter
    /// to the next or previous choice) and re-simulate.
    pub fn step_selected(&mut self, dir: f64) {
        if !self.editable {
            self.status = "this lap is recorded: the setup cannot change it".into();
            return;
        }
        let param = self.params[self.setup_sel.min(self.params.len() - 1)];
        let p = match param.kind {
            ParamKind::Number(p) => p,
            ParamKind::Word(choices) => return self.step_word(param.key, choices, dir),
        };
        let cur = match self.param_value(p.key) {
            Some(v) => v,
            None => ideal_brake_bias(&self.car, self.lap.max_braking_g()),
        };
        let new = stepped(cur, dir, p);
        if (new - cur).abs() < 1e-12 {
            let (lo, u) = display_value(p, p.min);
            let (hi, _) = display_value(p, p.max);
            self.status = format!("{} is at its limit ({lo} .. {hi} {u})", short_label(p.key));
            return;
        }
        if let Err(e) = self.apply_change(p.key, new) {
            self.status = e;
        }
    }

    fn step_word(&mut self, key: &'static str, choices: &[&str], dir: f64) {
        let cur = crate::car::car_value(&self.car, key)
            .and_then(|v| match v {
                crate::car::ParamValue::Word(w) => Some(w),
                _ => None,
            })
            .unwrap_or_default();
        let i = choices.iter().position(|c| *c == cur).unwrap_or(0) as isize;
        let n = choices.len() as isize;
        let next = choices[(i + dir.signum() as isize).rem_euclid(n) as usize];
        let mut spec = self.spec.clone();
        if let Err(e) = spec.set(key, toml::Value::String(next.to_string())) {
            self.status = e.to_string();
            return;
        }
        let what = format!("{} {cur} → {next}", short_label(key));
        match self.change_spec(spec, &what) {
            Ok(()) => self.status = self.lap_message(&what),
            Err(e) => self.status = e,
        }
    }

    /// `lap 1:20.945 (+0.018 s vs ref) · what`: the lap delta first, so it
    /// is what stays visible when the line is cut.
    pub fn lap_message(&self, what: &str) -> String {
        format!(
            "lap {} ({} s vs ref) · {what}",
            fmt_time(self.lap.lap_time_s),
            super::render::fmt_delta(self.lap.lap_time_s - self.reference.lap_time_s)
        )
    }

    /// Set `key` to `value`, rebuild the car and re-simulate; on error the
    /// previous setup stays and the message is returned.
    pub fn apply_change(&mut self, key: &str, value: f64) -> Result<(), String> {
        let mut spec = self.spec.clone();
        spec.set(key, toml::Value::Float(value))
            .map_err(|e| e.to_string())?;
        let what = match crate::car::param_spec(key) {
            Some(p) => {
                let old = self
                    .param_value(key)
                    .map_or("ideal".to_string(), |v| display_value(p, v).0);
                let (new, unit) = display_value(p, value);
                format!("{} {old} → {new} {unit}", short_label(key))
            }
            None => format!("{key} = {value}"),
        };
        self.change_spec(spec, &what)?;
        if let Some(i) = self.param_index(key) {
            self.setup_sel = i;
        }
        self.status = self.lap_message(&what);
        Ok(())
    }

    /// Make `spec` current (re-simulating) and remember the old one for
    /// `u`.
    fn change_spec(&mut self, spec: CarSpec, what: &str) -> Result<(), String> {
        let before = self.spec.clone();
        self.resimulate(spec)?;
        self.undo.push(Undo {
            spec: before,
            what: what.to_string(),
        });
        Ok(())
    }

    /// Take back the last setup change (`u`).
    pub fn undo_change(&mut self) {
        if !self.editable {
            self.status = "this lap is recorded: no setup changes to undo".into();
            return;
        }
        let Some(u) = self.undo.pop() else {
            self.status = "nothing to undo".into();
            return;
        };
        match self.resimulate(u.spec.clone()) {
            Ok(()) => self.status = self.lap_message(&format!("undone: {}", u.what)),
            Err(e) => {
                self.status = format!("cannot undo {}: {e}", u.what);
                self.undo.push(u);
            }
        }
    }

    /// Back to the file's setup (undoable).
    pub fn reset_setup(&mut self) {
        if !self.editable {
            self.status = "this lap is recorded: the setup cannot change it".into();
            return;
        }
        if self.spec.doc == self.spec_file.doc {
            self.status = "the setup is already the file's".into();
            return;
        }
        match self.change_spec(self.spec_file.clone(), "reset to the file's setup") {
            Ok(()) => self.status = self.lap_message("setup reset to the file's values (u undoes)"),
            Err(e) => self.status = e,
        }
    }

    /// Validate `spec`, simulate it and make it current (the reference lap
    /// stays). Keeps the playback at the same distance.
    pub fn resimulate(&mut self, spec: CarSpec) -> Result<(), String> {
        let car = spec.build().map_err(|e| e.to_string())?;
        let t0 = Instant::now();
        // The course is reused while the track and step stay.
        let course = self
            .course
            .get(&self.track, self.sim_opts.step_m)
            .map_err(|e| e.to_string())?;
        let lap = crate::sim::simulate_course(&car, course, self.sim_opts.mode)
            .map_err(|e| e.to_string())?;
        self.stats.record_resim(t0.elapsed());
        let s = self.lap.samples.get(self.idx).map_or(0.0, |x| x.s_m);
        self.model = VehicleModel::new(&car);
        self.spec = spec;
        self.car = car;
        self.lap = lap;
        self.lines.car_changed(&self.car);
        self.refresh_laps();
        self.idx = self.lap.index_at_distance(s);
        self.playback.t_s = self.lap.samples.get(self.idx).map_or(0.0, |x| x.t_s);
        self.refresh_setup_rows();
        self.refresh_view();
        Ok(())
    }

    /// `L`: show or hide the racing lines on the map (computed in the
    /// background the first time for a car, see [`super::lines`]).
    pub fn toggle_lines(&mut self) {
        self.lines.toggle(&self.car);
        self.status = match (self.lines.visible, self.lines.computing()) {
            (false, _) => "racing lines off".into(),
            (true, true) => "racing lines: computing the min-time line for this car…".into(),
            (true, false) => "racing lines on (L hides them)".into(),
        };
        self.refresh_lines_view();
    }

    /// Take what the line computation delivered.
    fn poll_lines(&mut self) {
        let generation = self.lines.generation;
        if let Some(msg) = self.lines.poll() {
            self.status = msg;
        }
        if self.lines.generation != generation {
            self.refresh_lines_view();
        }
    }

    /// Wait for the line computation to finish, at most `timeout`
    /// (headless rendering and tests; the live trainer polls on ticks).
    pub fn wait_lines(&mut self, timeout: Duration) {
        if let Some(msg) = self.lines.wait(timeout) {
            self.status = msg;
        }
        self.refresh_lines_view();
    }

    /// Use `source` for the racing lines (the launcher's, through the line
    /// cache); lines already computed are dropped.
    pub fn set_line_source(&mut self, source: super::lines::LineSource) {
        self.lines.set_source(source);
        self.refresh_lines_view();
    }

    fn refresh_lines_view(&mut self) {
        self.lines_view = super::lines::LinesView::new(self.lines.lines.as_ref(), &self.lap);
    }

    /// Show `lap` against `reference` (a recorded lap, or hand-built laps in
    /// tests) without re-simulating; playback restarts at the line.
    pub fn load_laps(&mut self, lap: Lap, reference: Lap) {
        self.ref_traces = Traces::from_lap(&reference);
        self.lap = lap;
        self.reference = reference;
        self.idx = 0;
        self.corner_sel = 0;
        self.playback.t_s = 0.0;
        self.view = View::default();
        self.refresh_laps();
        self.refresh_view();
    }

    /// Recompute what follows from the laps: traces, delta, map, corner
    /// table, g-g range; the map turns to the delta once the laps differ.
    fn refresh_laps(&mut self) {
        self.traces = Traces::from_lap(&self.lap);
        self.delta = self.lap.delta_to(&self.reference);
        self.map = MapData::from_lap(&self.lap, &self.delta);
        self.corners = corner_rows(&self.lap, &self.reference);
        self.coach = (!self.editable)
            .then(|| super::coach::CoachView::new(&self.lap, &self.reference, &self.car));
        self.corner_sel = self.corner_sel.min(self.corners.len().saturating_sub(1));
        self.view.gg = gg_range(&self.model, &self.lap);
        self.view.envelope_g.clear();
        self.refresh_lines_view();
        if self.map_mode_auto {
            self.map_mode = if self.laps_differ() {
                MapMode::Delta
            } else {
                MapMode::Speed
            };
        }
        self.lap_gen += 1;
    }

    /// The current lap differs from the reference somewhere on the lap.
    pub fn laps_differ(&self) -> bool {
        self.delta.iter().any(|p| p.1.abs() > SAME_LAP_S)
    }

    /// Put the car at station `idx` (pauses playback).
    pub fn seek_index(&mut self, idx: usize) {
        if self.lap.samples.is_empty() {
            return;
        }
        self.idx = idx.min(self.lap.samples.len() - 1);
        self.playback.t_s = self.lap.samples[self.idx].t_s;
        self.playback.paused = true;
        self.refresh_view();
    }

    /// The text of a setup file for the current car: a header comment (car,
    /// track, lap time, date), its `[setup]` table plus every other tunable
    /// key changed from the file (as its own table), so applying the file to
    /// the car reproduces this setup.
    pub fn setup_file_text(&self) -> String {
        self.setup_file_text_at(
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
        )
    }

    /// [`App::setup_file_text`] stamped with `unix_s`.
    pub fn setup_file_text_at(&self, unix_s: u64) -> String {
        let mut out = toml::Table::new();
        if let Some(s) = self.spec.doc.get("setup") {
            out.insert("setup".to_string(), s.clone());
        }
        for (key, value) in &self.other_changes {
            let Some((section, name)) = key.split_once('.') else {
                continue;
            };
            let t = out
                .entry(section.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if let toml::Value::Table(t) = t {
                t.insert(name.to_string(), value.clone());
            }
        }
        let d = self.lap.lap_time_s - self.reference.lap_time_s;
        let header = format!(
            "# apex setup for {car} ({file}) on {track}\n\
             # lap {lap} simulated ({delta} s against the reference {rlap}); saved {date}\n\
             # use: apex sim --car {file} --setup THIS_FILE\n\n",
            car = self.car.name,
            file = self
                .spec
                .file
                .strip_prefix("embedded:")
                .unwrap_or(&self.spec.file),
            track = self.track.name,
            lap = fmt_time(self.lap.lap_time_s),
            delta = super::render::fmt_delta(d),
            rlap = fmt_time(self.reference.lap_time_s),
            date = crate::format::fmt_utc_minutes(unix_s),
        );
        header + &toml::to_string(&out).unwrap_or_default()
    }

    fn refresh_setup_rows(&mut self) {
        self.other_changes = self
            .params
            .iter()
            .filter(|p| !p.key.starts_with("setup."))
            .filter_map(|p| {
                let now = self.spec.get(p.key)?;
                match self.spec_file.get(p.key) {
                    Some(f) if same_value(f, now) => None,
                    _ => Some((p.key, now.clone())),
                }
            })
            .collect();
        let rows: Vec<SetupRow> = self.params.iter().map(|p| self.setup_row(p)).collect();
        self.setup_rows = rows;
    }

    fn setup_row(&self, p: &PanelParam) -> SetupRow {
        let pt = &self.car.powertrain;
        let applies = match p.key {
            "powertrain.torque_split_front" => pt.layout == crate::car::Layout::Awd,
            "powertrain.lsd_locking" => pt.differential == crate::car::Differential::Lsd,
            _ => true,
        };
        match p.kind {
            ParamKind::Number(spec) => {
                let v = self.param_value(p.key);
                let fv = self
                    .spec_file
                    .get_f64(p.key)
                    .or_else(|| built_value(&self.car_file, p.key));
                let (value, unit) = match v {
                    Some(v) => display_value(spec, v),
                    None => (
                        "ideal".to_string(),
                        super::params::display_unit(p.key, spec.unit).1,
                    ),
                };
                SetupRow {
                    key: p.key,
                    section: p.section,
                    label: short_label(p.key),
                    value,
                    unit,
                    modelled: spec.modelled && applies,
                    changed: match (v, fv) {
                        (Some(a), Some(b)) => (a - b).abs() > 1e-9,
                        (None, None) => false,
                        _ => true,
                    },
                }
            }
            ParamKind::Word(_) => {
                let word = |car: &Car| match crate::car::car_value(car, p.key) {
                    Some(crate::car::ParamValue::Word(w)) => w,
                    _ => String::new(),
                };
                let (now, file) = (word(&self.car), word(&self.car_file));
                SetupRow {
                    key: p.key,
                    section: p.section,
                    label: short_label(p.key),
                    changed: now != file,
                    value: now,
                    unit: "",
                    modelled: true,
                }
            }
        }
    }

    /// Recompute what the panels show at the current station.
    pub fn refresh_view(&mut self) {
        let Some(s) = self.lap.samples.get(self.idx).copied() else {
            return;
        };
        if self.view.gg == GgRange::default() {
            self.view.gg = gg_range(&self.model, &self.lap);
        }
        if self.view.envelope_g.is_empty() || (s.v_mps - self.view.envelope_speed_mps).abs() > 0.25
        {
            self.view.envelope_g = self
                .model
                .gg_envelope(s.v_mps, ENVELOPE_POINTS)
                .into_iter()
                .map(|(ax, ay)| (-ay / G, ax / G))
                .collect();
            self.view.envelope_speed_mps = s.v_mps;
        }
        // The peak-grip slip angles at this station's own loads (they grow
        // with the load on the outside tyres).
        self.view.peak_slip_deg =
            self.model
                .peak_slip_angles_at_deg(s.v_mps, s.ax_mps2, s.ay_mps2, s.curvature_per_m);
        self.view.point_g = (-s.ay_mps2 / G, s.ax_mps2 / G);
        let combined = (s.ay_mps2.powi(2) + s.ax_mps2.powi(2)).sqrt() / G;
        self.view.utilisation = envelope_radius(&self.view.envelope_g, -s.ay_mps2, s.ax_mps2)
            .filter(|r| *r > 1e-9)
            .map(|r| combined / r);
        self.view.axle_util = (s.util_front, s.util_rear);
        self.view.trail_g = trail(&self.lap, self.idx, TRAIL_S);
        self.view.delta_here_s = self.lap.delta_at(&self.reference, s.s_m);
        let rs = self.lap.aligned_distance(&self.reference, s.s_m);
        let r = &self.reference;
        self.view.ref_point_g = r
            .samples
            .get(r.index_at_distance(rs))
            .map(|q| (-q.ay_mps2 / G, q.ax_mps2 / G));
        self.view.ghost_xy = (self.playback.t_s <= r.lap_time_s || r.closed)
            .then(|| {
                let t = if r.lap_time_s > 0.0 && r.closed {
                    self.playback.t_s.rem_euclid(r.lap_time_s)
                } else {
                    self.playback.t_s
                };
                r.samples.get(r.index_at_time(t)).map(|q| (q.x_m, q.y_m))
            })
            .flatten();
    }

    /// Balance now and of the reference, per phase.
    pub fn balance(&self) -> (PhaseBalance, PhaseBalance) {
        (self.lap.balance_deg(), self.reference.balance_deg())
    }

    fn default_save_name(&self) -> String {
        let slug: String = self
            .car
            .name
            .to_lowercase()
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
            .collect();
        let slug = slug.trim_matches('-').to_string();
        let slug = if slug.is_empty() { "car".into() } else { slug };
        for k in 1..1000 {
            let name = if k == 1 {
                format!("{slug}-setup.toml")
            } else {
                format!("{slug}-setup-{k}.toml")
            };
            if !self.save_path(&name).exists() {
                return name;
            }
        }
        format!("{slug}-setup.toml")
    }

    fn save_path(&self, input: &str) -> PathBuf {
        let p = Path::new(input.trim());
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.save_dir.join(p)
        }
    }

    /// Write the current setup; `false` if it was not written.
    fn save_setup(&mut self, input: &str, force: bool) -> bool {
        let path = self.save_path(input);
        match crate::fsutil::write_atomic(&path, self.setup_file_text().as_bytes(), force) {
            Ok(()) => {
                self.status = format!("setup saved to {}", path.display());
                self.spec_saved = self.spec.clone();
                true
            }
            Err(Error::Exists { .. }) => {
                self.status = format!("{} exists: overwrite? y/n", path.display());
                false
            }
            Err(e) => {
                self.status = format!("not saved: {e}");
                false
            }
        }
    }

    /// Open the troubleshooter on the current car, track and setup.
    pub fn open_doctor(&mut self) {
        self.doctor.open(&self.lap);
        self.mode = Mode::Doctor;
    }

    /// Diagnose the selected complaint in the background.
    pub fn run_diagnosis(&mut self) {
        self.doctor
            .start(&self.spec, &self.track, &self.sim_opts, self.frame);
    }

    /// `a` (or Enter on a remedy): ask to apply the selected remedy of the
    /// list on screen. Nothing happens when no list is shown.
    pub fn apply_remedy(&mut self) {
        let Some(r) = self.doctor.selected_remedy().cloned() else {
            self.status = if self.doctor.remedies().is_empty() {
                "no remedies on screen: Enter diagnoses the selected complaint".into()
            } else {
                "no remedy selected".into()
            };
            return;
        };
        if !r.modelled || r.changes.is_empty() || r.lap_time_delta_s.is_none() {
            self.status = format!("{}: advice only, not a simulated change", r.parameter);
            return;
        }
        if !self.editable {
            self.status = "this lap is recorded: a remedy cannot change it".into();
            return;
        }
        self.doctor.pending = Some(r);
    }

    /// Apply `r` to the setup and re-simulate; the reference lap stays.
    pub fn apply_remedy_now(&mut self, r: &crate::doctor::Remedy) {
        // Every key the remedy sets (two tyre pressures, a differential
        // type given as a word, ...).
        let mut spec = self.spec.clone();
        if let Err(e) = crate::doctor::apply_remedy(&mut spec, r) {
            self.status = format!("cannot apply {}: {e}", r.parameter);
            return;
        }
        let what = remedy_summary(r);
        match self.change_spec(spec, &what) {
            Ok(()) => {
                if let Some(i) = self.param_index(&r.changes[0].key) {
                    self.setup_sel = i;
                }
                self.status = self.lap_message(&format!("applied {what}"));
                self.doctor.applied = Some(r.parameter.clone());
            }
            Err(e) => self.status = format!("cannot apply {}: {e}", r.parameter),
        }
    }
}

/// `arb F 600 → 690 N·m/°` (every key of the remedy, joined with `, `).
pub fn remedy_summary(r: &crate::doctor::Remedy) -> String {
    r.changes
        .iter()
        .map(|c| {
            let p = crate::car::param_spec(&c.key);
            let show = |v: &crate::car::ParamValue| match (v, p) {
                (crate::car::ParamValue::Number(x), Some(p)) => display_value(p, *x),
                (v, _) => (v.display(), ""),
            };
            let old = c.old.as_ref().map_or(("?".to_string(), ""), show).0;
            let (new, unit) = show(&c.new);
            format!("{} {old} → {new} {unit}", short_label(&c.key))
                .trim_end()
                .to_string()
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Two TOML values are the same setting (numbers compared as numbers).
fn same_value(a: &toml::Value, b: &toml::Value) -> bool {
    match (
        crate::car::reader::as_number(a),
        crate::car::reader::as_number(b),
    ) {
        (Some(x), Some(y)) => (x - y).abs() <= 1e-12,
        _ => a == b,
    }
}

/// Lap time at distance `s_m`, linearly interpolated between stations
/// ([`Lap::time_at_distance`]).
pub fn time_at_distance(lap: &Lap, s_m: f64) -> f64 {
    lap.time_at_distance(s_m)
}

/// `cur + dir*step`, clamped to the parameter's range and rounded to the
/// step's decimals (so repeated steps do not accumulate binary noise).
pub fn stepped(cur: f64, dir: f64, p: &ParamSpec) -> f64 {
    let v = (cur + dir * p.step).clamp(p.min, p.max);
    let m = 10f64.powi(step_decimals(p.step) as i32);
    (v * m).round() / m
}

/// The value a built car uses for a setup key.
fn built_value(car: &Car, key: &str) -> Option<f64> {
    crate::car::car_value(car, key).and_then(|v| v.number())
}

/// Ideal front brake share at a deceleration of `decel_g`: the front axle's
/// share of the dynamic load, `b/L + (h/L)*a_x/g` (load transfer
/// `m*a_x*h/L`; Milliken, RCVD ch. 21, or any brake-balance text). Used only
/// as the starting value when a car with "ideal" bias gets a fixed one.
pub fn ideal_brake_bias(car: &Car, decel_g: f64) -> f64 {
    car.mass.front_weight_fraction + decel_g * car.mass.cg_height_m / car.geometry.wheelbase_m
}

/// Radius of the closed polygon `poly` (points around the origin) in the
/// direction of `(x, y)`: where the ray from the origin crosses the polygon.
/// `None` if it crosses no edge (degenerate polygon).
pub fn envelope_radius(poly: &[(f64, f64)], x: f64, y: f64) -> Option<f64> {
    let len = (x * x + y * y).sqrt();
    if poly.len() < 3 {
        return None;
    }
    let (dx, dy) = if len > 1e-12 {
        (x / len, y / len)
    } else {
        (0.0, 1.0)
    };
    let mut best: Option<f64> = None;
    for k in 0..poly.len() {
        let (ax, ay) = poly[k];
        let (bx, by) = poly[(k + 1) % poly.len()];
        let (ex, ey) = (bx - ax, by - ay);
        // Solve t*d = a + u*e for t >= 0, u in [0, 1].
        let den = dx * ey - dy * ex;
        if den.abs() < 1e-12 {
            continue;
        }
        let t = (ax * ey - ay * ex) / den;
        let u = (ax * dy - ay * dx) / den;
        if t >= 0.0 && (-1e-9..=1.0 + 1e-9).contains(&u) {
            best = Some(best.map_or(t, |b: f64| b.max(t)));
        }
    }
    best
}

/// The g-g trail ending at station `idx`: the stations of the last `span_s`
/// seconds as `(rightward g, forward g, age s)` (see [`View::envelope_g`]), oldest first (wrapping
/// into the end of a closed lap).
pub fn trail(lap: &Lap, idx: usize, span_s: f64) -> Vec<(f64, f64, f64)> {
    let n = lap.samples.len();
    if n == 0 {
        return Vec::new();
    }
    let now = lap.samples[idx.min(n - 1)].t_s;
    let mut out = Vec::new();
    let mut i = idx.min(n - 1);
    for _ in 0..n {
        let s = &lap.samples[i];
        let mut age = now - s.t_s;
        if age < 0.0 {
            age += lap.lap_time_s;
        }
        if age > span_s {
            break;
        }
        out.push((-s.ay_mps2 / G, s.ax_mps2 / G, age));
        if i == 0 {
            if !lap.closed {
                break;
            }
            i = n - 1;
        } else {
            i -= 1;
        }
    }
    out.reverse();
    out
}
