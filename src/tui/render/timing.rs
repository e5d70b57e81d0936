//! Timing: lap time against the reference, current time and the delta at
//! this point, sector times, and the four wheel loads.

use super::{fmt_delta, fmt_time};
use crate::tui::app::App;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph};

/// Inner width from which the panel uses its compact wide lines.
pub const WIDE: u16 = 34;

/// Rows the panel needs (borders included) at a panel `width`.
pub fn height(app: &App, width: u16) -> u16 {
    let head = if width.saturating_sub(2) >= WIDE {
        3
    } else {
        5
    };
    2 + head + app.lap.sectors_s.len().max(1) as u16 + 2
}

fn delta_color(d: f64) -> Color {
    if d < -0.0005 {
        Color::Green
    } else if d > 0.0005 {
        Color::Red
    } else {
        Color::Reset
    }
}

/// The panel's lines at inner width `width`.
pub fn lines(app: &App, width: u16) -> Vec<Line<'static>> {
    let th = app.theme;
    let lap = &app.lap;
    let rf = &app.reference;
    let d_lap = lap.lap_time_s - rf.lap_time_s;
    let d_here = app.view.delta_here_s;
    let s = lap.samples.get(app.idx);
    let mut out = if width < WIDE {
        vec![
            Line::from(vec![
                Span::raw(format!("lap  {:>9} Δ ", fmt_time(lap.lap_time_s))),
                Span::styled(fmt_delta(d_lap), th.style(delta_color(d_lap))),
            ]),
            Line::from(format!("ref  {:>9}", fmt_time(rf.lap_time_s))),
            Line::from(vec![
                Span::raw(format!("time {:>9} Δ ", fmt_time(app.playback.t_s))),
                Span::styled(fmt_delta(d_here), th.style(delta_color(d_here))),
            ]),
            Line::from(format!(
                "{:.0} m  gear {}  {:.0} rpm",
                s.map_or(0.0, |s| s.s_m),
                s.map_or(0, |s| s.gear),
                s.map_or(0.0, |s| s.rpm)
            )),
            Line::from(format!("limit {}", s.map_or("-", |s| s.limit.as_str()))),
        ]
    } else {
        vec![
            Line::from(vec![
                Span::raw(format!(
                    "lap  {:>9} ref {} ",
                    fmt_time(lap.lap_time_s),
                    fmt_time(rf.lap_time_s)
                )),
                Span::styled(fmt_delta(d_lap), th.style(delta_color(d_lap))),
            ]),
            Line::from(vec![
                Span::raw(format!(
                    "time {:>9} at {:.0} m Δ ",
                    fmt_time(app.playback.t_s),
                    s.map_or(0.0, |s| s.s_m)
                )),
                Span::styled(fmt_delta(d_here), th.style(delta_color(d_here))),
            ]),
            Line::from(format!(
                "gear {} {:.0} rpm limit {}",
                s.map_or(0, |s| s.gear),
                s.map_or(0.0, |s| s.rpm),
                s.map_or("-", |s| s.limit.as_str())
            )),
        ]
    };
    if lap.sectors_s.is_empty() {
        out.push(Line::from("sectors --"));
    }
    for (k, t) in lap.sectors_s.iter().enumerate() {
        let d = rf.sectors_s.get(k).map(|r| t - r);
        let mut spans = vec![Span::raw(format!("S{}   {:>9} ", k + 1, fmt_time(*t)))];
        if let Some(d) = d {
            spans.push(Span::styled(fmt_delta(d), th.style(delta_color(d))));
        }
        out.push(Line::from(spans));
    }
    let l = s.map_or([0.0; 4], |s| s.load_n);
    out.push(Line::from(format!(
        "load FL {:>5.0} FR {:>5.0} N",
        l[0], l[1]
    )));
    out.push(Line::from(format!(
        "     RL {:>5.0} RR {:>5.0} N",
        l[2], l[3]
    )));
    out
}

pub fn render(f: &mut Frame<'_>, app: &App, area: Rect) {
    f.render_widget(
        Paragraph::new(lines(app, area.width.saturating_sub(2)))
            .block(Block::bordered().title(" timing ")),
        area,
    );
}
