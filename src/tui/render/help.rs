//! Help overlay (`?`) listing every key, and the key table the footer uses.

use super::centered;
use crate::tui::app::App;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Clear, Paragraph};

/// Every key of the dashboard: `(keys, what it does)`.
pub const KEYS: &[(&str, &str)] = &[
    (
        "space",
        "pause / play (at the end, without loop: from the start)",
    ),
    ("+ / -", "playback speed 0.25x .. 8x"),
    ("← / →", "scrub 1 s back / forward"),
    (", / .", "step one station back / forward"),
    ("p / n", "previous / next corner apex"),
    ("Home  l", "back to the start line; loop on / off"),
    (
        "m  L",
        "map colour: speed / limit / delta; L: racing lines, offset",
    ),
    ("z", "traces and line map: whole lap / zoom around the car"),
    (
        "c",
        "corner table (↑/↓ jump to a corner's apex, Esc closes)",
    ),
    ("↑ / ↓  k / j", "select a setup parameter"),
    ("[ / ]", "decrease / increase it one step (re-simulates)"),
    (
        "u  r",
        "undo the last setup change; reset to the file's values",
    ),
    ("b", "make the current lap the reference"),
    ("s", "save the setup to a new TOML file"),
    ("t", "troubleshooter (Tab focus, Enter diagnose / apply)"),
    ("o", "coach: time lost per corner, and advice"),
    ("v", "study: sweep the selected key (lap time, balance)"),
    ("y", "transient handling: manoeuvres in the time domain"),
    ("d", "debug timings (render and re-simulation p50/p99/max)"),
    ("Esc", "close a panel, prompt or overlay"),
    ("q  Ctrl-C", "quit (asks first when the setup is unsaved)"),
    ("?", "this help (Esc or ? closes it)"),
];

pub fn render(f: &mut Frame<'_>, app: &App, area: Rect) {
    let th = &app.theme;
    let w = KEYS
        .iter()
        .map(|(k, d)| k.chars().count().max(15) + d.chars().count() + 2)
        .max()
        .unwrap_or(40) as u16
        + 3;
    let rect = centered(area, w, KEYS.len() as u16 + 2);
    let lines: Vec<Line> = KEYS
        .iter()
        .map(|(k, d)| {
            Line::from(vec![
                Span::styled(format!(" {k:<15}"), th.bold()),
                Span::raw(format!(" {d}")),
            ])
        })
        .collect();
    f.render_widget(Clear, rect);
    f.render_widget(
        Paragraph::new(lines).block(Block::bordered().title(" keys ")),
        rect,
    );
}
