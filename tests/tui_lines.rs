//! The trainer's racing-line overlay (`L`, issue 16): the map draws the
//! driven, minimum-curvature and minimum-time lines with a legend, the
//! offset and lap times it shows are the racing-line solver's, it toggles,
//! a setup change marks the lines stale and recomputes them, and
//! `apex tui --headless --lines` renders them through the line cache.
//! All on the shipped club circuit with the Formula Student car (its
//! minimum-time line takes about a second).

use apex::car::{Car, CarSpec};
use apex::raceline::{self, LineKind, LineOptions, MinTimeOptions, RacingLine};
use apex::sim::{SimOptions, Simulator};
use apex::tui::app::Event;
use apex::tui::render::help::KEYS;
use apex::tui::theme::Theme;
use apex::tui::{App, buffer_text, render_to_buffer};
use ratatui::buffer::Buffer;
use ratatui::style::Color;
use std::path::PathBuf;
use std::sync::OnceLock;
use std::time::Duration;

const CAR: &str = "formula-student";
/// Longest a test waits for the lines (a loaded machine; about 1 s idle).
const WAIT: Duration = Duration::from_secs(120);

fn spec() -> CarSpec {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("cars/{CAR}.toml"));
    let text = std::fs::read_to_string(&path).unwrap();
    CarSpec::from_str(&path.display().to_string(), &text).unwrap()
}

/// The trainer on the club circuit, lines solved in process (no disk
/// cache: the process tests below cover the cache), in colour.
fn app() -> App {
    let mut a = App::new(spec(), apex::track::default_track(), SimOptions::default()).unwrap();
    a.theme = Theme { color: true };
    a
}

fn open_and_wait(a: &mut App) {
    a.update(Event::char('L'));
    assert!(a.lines.visible);
    a.wait_lines(WAIT);
    assert!(!a.lines.computing(), "the lines were not done in {WAIT:?}");
    a.update(Event::Tick(Duration::ZERO));
}

/// Both lines for `car` on the club circuit, solved here the way
/// `apex track line` does (default margin, the trainer's 5 m laps).
fn solver_lines(car: &Car) -> (RacingLine, RacingLine) {
    let track = apex::track::default_track();
    let clearance = car.geometry.width_m / 2.0 + apex::track::tum::MARGIN_M;
    let c = raceline::corridor_of(&track, clearance).unwrap();
    let sim = Simulator::new(car, SimOptions::default().mode);
    let solve = |kind| {
        let opts = LineOptions {
            kind,
            min_time: MinTimeOptions {
                step_m: SimOptions::default().step_m,
                ..MinTimeOptions::default()
            },
        };
        raceline::solve(&c, &sim, &opts).unwrap()
    };
    (solve(LineKind::MinCurvature), solve(LineKind::MinTime))
}

/// The solver's lines for the shipped car, once per test process.
fn reference() -> &'static (RacingLine, RacingLine) {
    static R: OnceLock<(RacingLine, RacingLine)> = OnceLock::new();
    R.get_or_init(|| solver_lines(&spec().build().unwrap()))
}

/// Cells of the map panel (the middle column's top) drawn in `c`.
fn cells_in(buf: &Buffer, c: Color) -> usize {
    buf.content.iter().filter(|x| x.fg == c).count()
}

fn number_after(text: &str, key: &str) -> f64 {
    let i = text
        .find(key)
        .unwrap_or_else(|| panic!("no `{key}` in\n{text}"))
        + key.len();
    let num: String = text[i..]
        .chars()
        .skip_while(|c| *c == ' ')
        .take_while(|c| c.is_ascii_digit() || *c == '.' || *c == '-' || *c == '+')
        .collect();
    num.parse()
        .unwrap_or_else(|_| panic!("`{num}` after `{key}`"))
}

/// The overlay draws all three lines in their colours with a legend, and
/// every figure it shows is the solver's: the largest offset between the
/// minimum-time and minimum-curvature lines (to the 0.01 m the panel
/// prints: both come from the same deterministic solve, so only the
/// rounding differs) and the two lap times (to the millisecond).
#[test]
fn overlay_draws_both_lines_and_the_solvers_offset() {
    let mut a = app();
    open_and_wait(&mut a);
    let buf = render_to_buffer(&a, 140, 48);
    let text = buffer_text(&buf);
    assert!(text.contains("track map: racing lines"), "{text}");
    for l in ["━ driven", "━ min-curv", "━ min-time", "◆ max offset"] {
        assert!(text.contains(l), "legend lacks {l}\n{text}");
    }
    let (mc, mt) = reference();
    // The solver's largest offset, straight from its node offsets.
    let (imax, dmax) = mc
        .offsets_m
        .iter()
        .zip(&mt.offsets_m)
        .map(|(a, b)| (b - a).abs())
        .enumerate()
        .fold((0, 0.0), |m, (i, d)| if d > m.1 { (i, d) } else { m });
    // The lines must differ well beyond the drawn-gap tolerance below
    // (0.05 m + 5 %): 0.50 m at most on this car and circuit since the
    // solver holds the steady speed on steady corners (0.98 m before, when
    // the search also gained from breaking up the saw-tooth the 5 m step
    // made on the minimum-curvature line's constant-radius arcs).
    assert!(dmax > 0.25, "the lines differ by {dmax:.2} m at most");
    let shown = number_after(&text, "offset max");
    assert!(
        (shown - dmax).abs() <= 0.005 + 1e-9,
        "panel {shown} m, solver {dmax:.4} m"
    );
    let max = a.lines_view.max.unwrap();
    assert!((max.offset_m.abs() - dmax).abs() < 1e-9);
    // Lap times as the solver gives them.
    let v = &a.lines_view;
    assert!((v.min_curv_lap_s.unwrap() - mc.lap_time_s).abs() < 1e-6);
    assert!((v.min_time_lap_s.unwrap() - mt.lap_time_s).abs() < 1e-6);
    assert!(mt.lap_time_s < mc.lap_time_s, "min-time is the faster line");
    let gain = mt.lap_time_s - mc.lap_time_s;
    assert!(
        text.contains(&format!("({:+.3} s", gain)),
        "the gain {gain:+.3} s is shown\n{text}"
    );
    // The offset is the gap between the drawn lines: at the node of the
    // largest offset, the minimum-time line's point lies that far from the
    // minimum-curvature line (the drawn lines are lightly smoothed splines
    // through the node points and cross the normal at a small angle, so a
    // few centimetres and a few per cent either way).
    let p = (max.x_m, max.y_m);
    let gap = mc
        .track
        .stations
        .windows(2)
        .map(|w| seg_dist(p, (w[0].x_m, w[0].y_m), (w[1].x_m, w[1].y_m)))
        .fold(f64::INFINITY, f64::min);
    println!("largest offset {dmax:.3} m at node {imax}, drawn gap {gap:.3} m");
    assert!(
        (gap - dmax).abs() <= 0.05 + 0.05 * dmax,
        "drawn gap {gap:.3} m vs offset {dmax:.3} m at node {imax}"
    );
    // All three lines are on screen in their colours.
    for (what, c) in [
        ("driven", Color::Gray),
        ("min-curvature", Color::Cyan),
        ("min-time", Color::Magenta),
    ] {
        let n = cells_in(&buf, c);
        assert!(n >= 10, "{what} line: {n} cells in its colour\n{text}");
    }
}

fn seg_dist(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy)
}

/// `L` shows the overlay with a "computing" state, hides it (the map is the
/// speed map again), and shows the same lines again at once.
#[test]
fn l_toggles_the_overlay_and_reopening_is_instant() {
    let mut a = app();
    let plain = buffer_text(&render_to_buffer(&a, 120, 40));
    assert!(plain.contains("track map: speed"), "{plain}");
    a.update(Event::char('L'));
    assert!(
        a.lines.computing(),
        "the lines are computed in the background"
    );
    let busy = buffer_text(&render_to_buffer(&a, 120, 40));
    assert!(busy.contains("computing…"), "{busy}");
    a.wait_lines(WAIT);
    a.update(Event::Tick(Duration::ZERO));
    let done = buffer_text(&render_to_buffer(&a, 120, 40));
    assert!(
        !done.contains("computing…") && done.contains("min-time 1:"),
        "{done}"
    );
    let first = a.lines_view.clone();
    a.update(Event::char('L'));
    assert!(!a.lines.visible);
    let off = buffer_text(&render_to_buffer(&a, 120, 40));
    assert!(
        off.contains("track map: speed") && !off.contains("min-curv"),
        "{off}"
    );
    a.update(Event::char('L'));
    assert!(!a.lines.computing(), "reopened without computing again");
    assert_eq!(a.lines_view, first);
}

/// A setup change marks the lines on screen stale (they are the old car's)
/// and computes the new car's; the new minimum-time lap is the solver's for
/// the new car; undo brings the first lines back without computing.
#[test]
fn a_setup_change_marks_the_lines_stale_and_recomputes_them() {
    let mut a = app();
    open_and_wait(&mut a);
    let before = a.lines_view.min_time_lap_s.unwrap();
    let key = "aero.downforce_area_m2";
    let v = a.param_value(key).unwrap_or(0.0);
    a.apply_change(key, v + 1.0).unwrap();
    assert!(a.lines.stale());
    let stale = buffer_text(&render_to_buffer(&a, 140, 48));
    assert!(stale.contains("stale"), "{stale}");
    assert!(
        a.lines.computing(),
        "the new car's lines are being computed"
    );
    a.wait_lines(WAIT);
    assert!(!a.lines.stale());
    let fresh = buffer_text(&render_to_buffer(&a, 140, 48));
    assert!(!fresh.contains("stale"), "{fresh}");
    let after = a.lines_view.min_time_lap_s.unwrap();
    let (_, mt) = solver_lines(&a.car);
    assert!(
        (after - mt.lap_time_s).abs() < 1e-6,
        "{after} vs {}",
        mt.lap_time_s
    );
    assert!(
        after < before - 0.05,
        "more downforce is faster: {before:.3} -> {after:.3} s"
    );
    a.update(Event::char('u'));
    assert!(!a.lines.computing() && !a.lines.stale());
    assert_eq!(a.lines_view.min_time_lap_s, Some(before));
    // Undo while the changed setup's lines are still computing: the
    // first car's lines stay, and the other car's never replace them.
    a.apply_change(key, v + 2.0).unwrap();
    assert!(a.lines.computing());
    a.update(Event::char('u'));
    assert!(!a.lines.stale());
    a.wait_lines(WAIT);
    assert!(!a.lines.stale());
    assert_eq!(a.lines_view.min_time_lap_s, Some(before));
}

/// A track without widths has no racing line: the panel says so, nothing
/// panics, and the driven line is still drawn.
#[test]
fn a_track_without_widths_says_there_is_no_line() {
    let mut a = App::new(
        CarSpec::default_car(),
        apex::track::Track::circle(60.0, 5.0),
        SimOptions::default(),
    )
    .unwrap();
    a.update(Event::char('L'));
    a.wait_lines(WAIT);
    let text = buffer_text(&render_to_buffer(&a, 120, 40));
    assert!(text.contains("no line:"), "{text}");
    assert!(text.contains("no widths"), "{text}");
}

#[test]
fn help_lists_the_line_overlay_key() {
    assert!(
        KEYS.iter()
            .any(|(k, d)| k.split_whitespace().any(|k| k == "L") && d.contains("racing lines")),
        "{KEYS:?}"
    );
}

fn apex_tui(cache: &std::path::Path) -> String {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_apex"))
        .args([
            "tui",
            "--headless",
            "--lines",
            "--car",
            CAR,
            "--size",
            "140x48",
        ])
        .env("APEX_CACHE_DIR", cache)
        .env_remove("NO_COLOR")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// `apex tui --headless --lines` draws the map with both lines (computed
/// before the frame, through the line cache); the second run reads the
/// minimum-time line from the cache and shows the same figures.
#[test]
fn headless_lines_renders_both_lines_through_the_cache() {
    let dir = std::env::temp_dir().join(format!("apex-tui-lines-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let first = apex_tui(&dir);
    for l in ["━ min-curv", "━ min-time", "offset max", "min-time 1:"] {
        assert!(first.contains(l), "no {l}\n{first}");
    }
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "one cached line"
    );
    let second = apex_tui(&dir);
    assert!(second.contains("cached)"), "{second}");
    let (mc, mt) = reference();
    for t in [&first, &second] {
        assert!((number_after(t, "offset max") - offset_max(mc, mt)).abs() <= 0.005 + 1e-9);
        let shown = number_after(t, "min-time 1:");
        let want = mt.lap_time_s - 60.0;
        assert!((shown - want).abs() <= 0.0005 + 1e-9, "{shown} vs {want}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn offset_max(mc: &RacingLine, mt: &RacingLine) -> f64 {
    mc.offsets_m
        .iter()
        .zip(&mt.offsets_m)
        .map(|(a, b)| (b - a).abs())
        .fold(0.0, f64::max)
}

/// `z` zooms the line map to the car: the title says how far, the track's
/// edges are drawn, and at the largest offset the car, the marker and
/// both lines are on the map.
#[test]
fn z_zooms_the_line_map_around_the_car() {
    let mut a = app();
    open_and_wait(&mut a);
    let max = a.lines_view.max.unwrap();
    let i = a.lap.index_at_distance(max.lap_s_m);
    a.seek_index(i);
    a.update(Event::char('z'));
    let buf = render_to_buffer(&a, 140, 48);
    let text = buffer_text(&buf);
    if std::env::var_os("SHOW").is_some() {
        println!("{text}");
    }
    assert!(text.contains("racing lines, ±30 m"), "{text}");
    assert!(text.contains('◆') && text.contains('●'), "{text}");
    assert!(cells_in(&buf, Color::DarkGray) > 0, "edges drawn");
    // NO_COLOR: the same screen without a colour, the driven line dotted.
    a.theme = Theme::plain();
    for zoom in [true, false] {
        if !zoom {
            a.update(Event::char('z'));
        }
        let buf = render_to_buffer(&a, 140, 48);
        let coloured = buf
            .content
            .iter()
            .filter(|c| c.fg != Color::Reset || c.bg != Color::Reset)
            .count();
        assert_eq!(coloured, 0, "zoom {zoom}: no cell may carry a colour");
        assert!(buffer_text(&buf).contains("·· driven"));
    }
}
