//! Traces against distance: speed, throttle/brake and lateral g, each with
//! the reference lap as a second (grey) line and a cursor at the car.

use crate::tui::app::{App, TRACE_ZOOM_HALF_M, window};
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType};

/// The distance window shown: the whole lap, or a window around the car.
pub fn x_window(app: &App) -> [f64; 2] {
    let len = app.lap.distance_m.max(1.0);
    if !app.trace_zoom {
        return [0.0, len];
    }
    let s = app.lap.samples.get(app.idx).map_or(0.0, |x| x.s_m);
    let w = (2.0 * TRACE_ZOOM_HALF_M).min(len);
    let lo = (s - 0.5 * w).clamp(0.0, len - w);
    [lo, lo + w]
}

fn symmetric(data: &[(f64, f64)], min: f64) -> f64 {
    data.iter().map(|p| p.1.abs()).fold(min, f64::max) * 1.05
}

struct Trace<'a> {
    title: String,
    cur: Vec<&'a [(f64, f64)]>,
    refs: Vec<&'a [(f64, f64)]>,
    colors: Vec<Color>,
    y: [f64; 2],
}

fn chart<'a>(app: &App, t: &'a Trace<'a>, xw: [f64; 2], cursor: &'a [(f64, f64); 2]) -> Chart<'a> {
    let th = app.theme;
    let mut ds = Vec::new();
    // Without colour the reference is told apart by its marker.
    let ref_marker = if th.color {
        Marker::Braille
    } else {
        Marker::Dot
    };
    for r in &t.refs {
        ds.push(
            Dataset::default()
                .marker(ref_marker)
                .graph_type(GraphType::Line)
                .style(Style::default().fg(th.reference()))
                .data(window(r, xw[0], xw[1])),
        );
    }
    for (c, col) in t.cur.iter().zip(&t.colors) {
        ds.push(
            Dataset::default()
                .marker(Marker::Braille)
                .graph_type(GraphType::Line)
                .style(Style::default().fg(th.fg(*col)))
                .data(window(c, xw[0], xw[1])),
        );
    }
    ds.push(
        Dataset::default()
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::default().fg(th.fg(Color::White)))
            .data(cursor),
    );
    Chart::new(ds)
        .block(Block::new().title(t.title.clone()))
        .x_axis(Axis::default().bounds(xw))
        .y_axis(Axis::default().bounds(t.y))
}

pub fn render(f: &mut Frame<'_>, app: &App, area: Rect) {
    let mark = if app.theme.color { "grey" } else { "•" };
    let block = Block::bordered().title(if area.width >= 42 {
        format!(" traces vs distance (reference: {mark}) ")
    } else {
        format!(" traces (ref: {mark}) ")
    });
    let inner = block.inner(area);
    f.render_widget(block, area);
    let Some(s) = app.lap.samples.get(app.idx) else {
        return;
    };
    let r = app
        .reference
        .samples
        .get(app.reference.index_at_distance(s.s_m));
    let xw = x_window(app);
    let tr = &app.traces;
    let rt = &app.ref_traces;
    let vmax = tr
        .speed_kph
        .iter()
        .chain(&rt.speed_kph)
        .map(|p| p.1)
        .fold(10.0, f64::max)
        * 1.05;
    // Speed axis from just below the slowest point of either lap, so the
    // differences between the laps use the panel's height.
    let vmin = tr
        .speed_kph
        .iter()
        .chain(&rt.speed_kph)
        .map(|p| p.1)
        .fold(vmax, f64::min);
    let vmin = (vmin - 0.1 * (vmax - vmin) - 1.0).max(0.0);
    let gmax = symmetric(&tr.lat_g, 0.5).max(symmetric(&rt.lat_g, 0.5));
    let traces = [
        Trace {
            title: format!(
                "speed {:.0} km/h (ref {:.0})",
                s.v_mps * 3.6,
                r.map_or(0.0, |r| r.v_mps * 3.6)
            ),
            cur: vec![&tr.speed_kph],
            refs: vec![&rt.speed_kph],
            colors: vec![Color::Cyan],
            y: [vmin, vmax],
        },
        Trace {
            title: format!(
                "throttle {:.0}% brake {:.0}%",
                s.throttle * 100.0,
                s.brake * 100.0
            ),
            cur: vec![&tr.throttle_pct, &tr.brake_pct],
            refs: vec![&rt.throttle_pct, &rt.brake_pct],
            colors: vec![Color::Green, Color::Red],
            y: [-105.0, 105.0],
        },
        Trace {
            title: format!("lateral {:+.2} g", s.ay_mps2 / crate::G_MPS2),
            cur: vec![&tr.lat_g],
            refs: vec![&rt.lat_g],
            colors: vec![Color::Yellow],
            y: [-gmax, gmax],
        },
    ];
    let rows = super::split_rows(inner, 3);
    for (i, t) in traces.iter().enumerate() {
        let cursor = [(s.s_m, t.y[0]), (s.s_m, t.y[1])];
        f.render_widget(chart(app, t, xw, &cursor), rows[i]);
    }
}
