//! Drawing: the dashboard layout and one module per panel. Panels read the
//! [`App`] and draw; they compute nothing physical. What changes only with
//! the laps or the screen size is drawn once into [`cache`] and copied on
//! later frames.

pub mod cache;
pub mod coach;
pub mod corners;
pub mod debug;
pub mod doctor;
pub mod footer;
pub mod gg;
pub mod header;
pub mod help;
pub mod lines;
pub mod manoeuvre;
pub mod map;
pub mod quit;
pub mod save;
pub mod scale;
pub mod setup;
pub mod slip;
pub mod study;
pub mod timing;
pub mod traces;

use super::app::{App, Mode, Screen};
use ratatui::Frame;
use ratatui::layout::{Constraint, Flex, Layout, Rect};
use ratatui::text::Line;
use ratatui::widgets::{Block, BorderType, Paragraph, Wrap};

/// Smallest terminal the dashboard is drawn in.
pub const MIN_WIDTH: u16 = 80;
pub const MIN_HEIGHT: u16 = 24;
/// Rows of the slip panel (borders included).
pub const SLIP_H: u16 = 8;

/// Where each panel goes on a screen of a given size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Areas {
    pub header: Rect,
    pub main: Rect,
    pub footer: Rect,
    pub gg: Rect,
    pub slip: Rect,
    pub timing: Rect,
    pub map: Rect,
    /// Traces (dashboard) or the corner table (corner screen).
    pub lower: Rect,
    /// The setup panel; empty on the corner screen of a short layout.
    pub setup: Rect,
    /// The timing panel sits under the g-g (the screen is tall enough).
    pub tall: bool,
}

/// Rows the g-g needs at a panel width for its range at equal scales:
/// the range's height over its width, a row being two columns tall.
pub fn gg_rows(app: &App, width: u16) -> u16 {
    let r = app.view.gg;
    let w = f64::from(width.saturating_sub(2).max(1));
    let per_col = 2.0 * r.x_half / w;
    let rows = ((r.y_hi - r.y_lo) / (2.0 * per_col)).ceil();
    (rows.clamp(4.0, 200.0) as u16) + 2
}

/// The layout (120x40 "tall" shown; columns 30/38/32 %, rows scale):
///
/// ```text
///  header: apex · lap time and delta · playback · last message
/// ┌ g-g ───────────┐┌ track map ──────────────┐┌ setup ────────────────┐
/// │ envelope ⣿,    ││ line by speed, limit or ││ springs & bars        │
/// │ trail ·, car ●,││ delta; car ●, ghost ○,  ││  spring F  180 N/mm   │
/// │ ref ○, 1 g grid││ corner numbers          ││ brakes                │
/// └────────────────┘└─────────────────────────┘│  brake bias  68 % F   │
/// ┌ slip angles ───┐┌ traces vs distance ─────┐│ ... every key the     │
/// │ F/R, peak, grip││ speed        (+ref)     ││ troubleshooter can    │
/// └────────────────┘│ Δ time vs ref           ││ change, by section    │
/// ┌ timing ────────┐│ throttle/brake (+ref)   ││                       │
/// │ lap, ref, Δ    ││ lateral g    (+ref)     ││ lap, Δ ref,           │
/// │ sectors, loads ││ corners ·1··2·  m scale ││ Δ balance E/M/X       │
/// │ Δ by distance  │└─────────────────────────┘└───────────────────────┘
/// └────────────────┘
///  footer: key hints
/// ```
///
/// Short screens (80x24: the timing does not fit under the g-g) keep the
/// timing at the top of the right column, above the setup:
///
/// ```text
/// ┌ g-g ───────┐┌ track map ────────┐┌ timing ──────────┐
/// │            ││                   │└──────────────────┘
/// │            │└───────────────────┘┌ setup ───────────┐
/// └────────────┘┌ traces ───────────┐│                  │
/// ┌ slip ──────┐│                   ││                  │
/// └────────────┘└───────────────────┘└──────────────────┘
/// ```
///
/// With `L` the track map's place holds the racing-line overlay instead
/// ([`lines`]): the driven, minimum-curvature and minimum-time lines over
/// the lap times and the offset trace, zoomed around the car with `z`.
///
/// The corner screen (`c`) puts the corner table in place of the traces,
/// spanning the middle and right columns under the map (the setup keeps
/// the right column beside the map when tall, and is hidden when short).
///
/// Overlays drawn on top: help (`?`), troubleshooter (`t`), save prompt
/// (`s`), quit confirmation, debug timings (`d`). The transient-handling
/// screen (`y`) replaces the dashboard while it is open (its layout in
/// [`manoeuvre`]). Below
/// [`MIN_WIDTH`]x[`MIN_HEIGHT`] only a message with the minimum size is
/// drawn.
pub fn areas(app: &App, area: Rect) -> Areas {
    let [header, main, footer] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(10),
        Constraint::Length(1),
    ])
    .areas(area);
    let [left, mid, right] = Layout::horizontal([
        Constraint::Percentage(30),
        Constraint::Percentage(38),
        Constraint::Percentage(32),
    ])
    .areas(main);
    let timing_tall = timing::height(app, left.width, true);
    let tall = left.height >= gg_rows(app, left.width) + SLIP_H + timing_tall;
    let (gg, slip, timing, right_rest) = if tall {
        let [g, s, t] = Layout::vertical([
            Constraint::Min(4),
            Constraint::Length(SLIP_H),
            Constraint::Length(timing_tall),
        ])
        .areas(left);
        (g, s, t, right)
    } else {
        let [g, s] = Layout::vertical([Constraint::Min(4), Constraint::Length(SLIP_H)]).areas(left);
        let th = timing::height(app, right.width, false).min(right.height);
        let [t, r] = Layout::vertical([Constraint::Length(th), Constraint::Min(0)]).areas(right);
        (g, s, t, r)
    };
    // On the corner screen of a short layout the table starts under the
    // timing panel, so the map is at least as tall.
    let map_h = (mid.height * 45 / 100).max(if tall || app.screen == Screen::Dashboard {
        0
    } else {
        timing.height
    });
    let [map, traces] =
        Layout::vertical([Constraint::Length(map_h), Constraint::Min(0)]).areas(mid);
    let (lower, setup) = match app.screen {
        Screen::Dashboard => (traces, right_rest),
        Screen::Corners | Screen::Coach => {
            let lower = Rect {
                width: right.right() - traces.x,
                ..traces
            };
            let setup = if tall {
                Rect {
                    height: traces.y - right.y,
                    ..right
                }
            } else {
                Rect::default()
            };
            (lower, setup)
        }
    };
    Areas {
        header,
        main,
        footer,
        gg,
        slip,
        timing,
        map,
        lower,
        setup,
        tall,
    }
}

/// Draw the whole screen (see [`areas`] for the layout).
pub fn draw(f: &mut Frame<'_>, app: &App) {
    let area = f.area();
    if area.width < MIN_WIDTH || area.height < MIN_HEIGHT {
        draw_too_small(f, area);
        return;
    }
    if let Some(screen) = &app.manoeuvre {
        manoeuvre::render(f, screen, area);
        return;
    }
    let a = areas(app, area);
    header::render(f, app, a.header);
    footer::render(f, app, a.footer);
    gg::render(f, app, a.gg);
    slip::render(f, app, a.slip);
    map::render(f, app, a.map);
    timing::render(f, app, a.timing);
    match app.screen {
        Screen::Dashboard => traces::render(f, app, a.lower),
        Screen::Corners => corners::render(f, app, a.lower),
        Screen::Coach => coach::render(f, app, a.lower),
    }
    if a.setup.height >= 3 {
        setup::render(f, app, a.setup);
    }
    match &app.mode {
        Mode::Help => help::render(f, app, area),
        Mode::Doctor => doctor::render(f, app, a.main),
        Mode::Study => study::render(f, app, a.main),
        Mode::Save { .. } => save::render(f, app, area),
        Mode::ConfirmQuit => quit::render(f, app, area),
        Mode::Normal => {}
    }
    if app.show_debug {
        debug::render(f, app, area);
    }
}

/// A panel's block: thick borders and a `▶` before the title when the
/// panel has the keyboard (visible without colour too).
pub fn panel_block(title: String, focused: bool, app: &App) -> Block<'static> {
    if focused {
        Block::bordered()
            .border_type(BorderType::Thick)
            .border_style(app.theme.bold())
            .title(Line::styled(format!("▶{title}"), app.theme.bold()))
    } else {
        Block::bordered().title(title)
    }
}

/// The message shown when the terminal is below the minimum size.
pub fn too_small_message(width: u16, height: u16) -> String {
    format!(
        "Terminal too small: {width}x{height}. apex needs at least {MIN_WIDTH}x{MIN_HEIGHT}; enlarge the window or press q to quit."
    )
}

fn draw_too_small(f: &mut Frame<'_>, area: Rect) {
    let text = too_small_message(area.width, area.height);
    let lines = (text.len() as u16 / area.width.max(1)) + 1;
    let [v] = Layout::vertical([Constraint::Length(lines.min(area.height))])
        .flex(Flex::Center)
        .areas(area);
    f.render_widget(
        Paragraph::new(Line::from(text))
            .wrap(Wrap { trim: true })
            .centered(),
        v,
    );
}

/// A centred rectangle of `w` x `h` cells (clamped to `area`).
pub fn centered(area: Rect, w: u16, h: u16) -> Rect {
    let w = w.min(area.width);
    let h = h.min(area.height);
    Rect {
        x: area.x + (area.width - w) / 2,
        y: area.y + (area.height - h) / 2,
        width: w,
        height: h,
    }
}

pub use crate::format::fmt_time;

/// A signed time difference `+0.123`.
pub fn fmt_delta(d: f64) -> String {
    if !d.is_finite() {
        return "--".into();
    }
    // Avoid "-0.000".
    let d = if d.abs() < 0.0005 { 0.0 } else { d };
    format!("{d:+.3}")
}

/// `text` cut to `width` characters, ending in `…` when cut.
pub fn ellipsis(text: &str, width: usize) -> String {
    if text.chars().count() <= width {
        return text.to_string();
    }
    if width == 0 {
        return String::new();
    }
    let mut s: String = text.chars().take(width - 1).collect();
    s.push('…');
    s
}

/// Word-wrap `text` into lines of at most `width` characters (a word
/// longer than the width is cut).
pub fn wrap(text: &str, width: usize) -> Vec<String> {
    let width = width.max(1);
    // A line that fits keeps its spacing (columns of a list row).
    if text.chars().count() <= width {
        return vec![text.to_string()];
    }
    let mut out: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        let n = line.chars().count();
        let wn = word.chars().count();
        if n > 0 && n + 1 + wn > width {
            out.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
        while line.chars().count() > width {
            let head: String = line.chars().take(width).collect();
            let tail: String = line.chars().skip(width).collect();
            out.push(head);
            line = tail;
        }
    }
    if !line.is_empty() || out.is_empty() {
        out.push(line);
    }
    out
}

/// Equal-scale canvas bounds around `(cx, cy)` showing at least `half` each
/// way in both directions: a terminal cell is about twice as tall as wide,
/// so one unit spans the same screen length on both axes when
/// `x_span / cols = y_span / (2 * rows)`.
pub fn equal_bounds(cols: u16, rows: u16, cx: f64, cy: f64, half: f64) -> ([f64; 2], [f64; 2]) {
    let cols = f64::from(cols.max(1));
    let rows = f64::from(rows.max(1));
    let (hx, hy) = if cols >= 2.0 * rows {
        (half * cols / (2.0 * rows), half)
    } else {
        (half, half * 2.0 * rows / cols)
    };
    ([cx - hx, cx + hx], [cy - hy, cy + hy])
}

/// Equal-scale bounds that show the box `x0..x1` by `y0..y1` whole in a
/// panel of `cols` x `rows`, centred on the box.
pub fn fit_box(cols: u16, rows: u16, b: [f64; 4]) -> ([f64; 2], [f64; 2]) {
    let [x0, x1, y0, y1] = b;
    let (c, r) = (f64::from(cols.max(1)), f64::from(rows.max(1)));
    // Units per column; a row is two columns tall.
    let s = ((x1 - x0) / c).max((y1 - y0) / (2.0 * r)).max(1e-9);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    (
        [cx - 0.5 * s * c, cx + 0.5 * s * c],
        [cy - s * r, cy + s * r],
    )
}

/// The cell (column, row) inside `inner` where the canvas point `(x, y)`
/// is drawn for bounds `xb`, `yb` (ratatui's braille grid: 2x4 dots a
/// cell, coordinates rounded to the nearest dot).
pub fn cell_of(inner: Rect, xb: [f64; 2], yb: [f64; 2], x: f64, y: f64) -> Option<(u16, u16)> {
    if inner.width == 0 || inner.height == 0 {
        return None;
    }
    if !(xb[0]..=xb[1]).contains(&x) || !(yb[0]..=yb[1]).contains(&y) {
        return None;
    }
    let (w, h) = (f64::from(inner.width), f64::from(inner.height));
    let dx = ((x - xb[0]) * (2.0 * w - 1.0) / (xb[1] - xb[0])).round();
    let dy = ((yb[1] - y) * (4.0 * h - 1.0) / (yb[1] - yb[0])).round();
    let col = ((dx / 2.0) as u16).min(inner.width - 1);
    let row = ((dy / 4.0) as u16).min(inner.height - 1);
    Some((inner.x + col, inner.y + row))
}
