//! g-g diagram: lateral against longitudinal acceleration in g on a braille
//! canvas with equal scales; the friction envelope at the current speed,
//! a fading trail and the current point. Drawn as the driver feels it: a
//! left turn to the left, acceleration up, braking down.

use super::equal_bounds;
use crate::tui::app::{App, TRAIL_S};
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::symbols::Marker;
use ratatui::widgets::Block;
use ratatui::widgets::canvas::{Canvas, Line as CLine};

/// Half range of the axes [g]: the lap's fixed scale, widened (extent plus
/// 10 %) only if the envelope or the point would fall off it.
pub fn axis_half_g(lap_half_g: f64, envelope: &[(f64, f64)], point: (f64, f64)) -> f64 {
    let m = envelope
        .iter()
        .chain(std::iter::once(&point))
        .map(|&(x, y)| x.abs().max(y.abs()))
        .fold(0.0, f64::max);
    if m <= lap_half_g {
        lap_half_g.max(1.0)
    } else {
        (m * 1.1).max(1.0)
    }
}

/// Colour of a trail segment of age `age_s` (newer = brighter).
pub fn trail_color(age_s: f64) -> Color {
    let f = age_s / TRAIL_S;
    if f < 1.0 / 3.0 {
        Color::Yellow
    } else if f < 2.0 / 3.0 {
        Color::Rgb(150, 120, 0)
    } else {
        Color::DarkGray
    }
}

/// Title: speed and utilisation (the speed is left out when narrow).
pub fn title(app: &App, width: u16) -> String {
    let v = app.lap.samples.get(app.idx).map_or(0.0, |s| s.v_mps * 3.6);
    let util = app
        .view
        .utilisation
        .map_or("--".to_string(), |u| format!("{:.0}", u * 100.0));
    if width >= 30 {
        format!(" g-g  {v:.0} km/h  util {util}% ")
    } else {
        format!(" g-g  util {util}% ")
    }
}

pub fn render(f: &mut Frame<'_>, app: &App, area: Rect) {
    let th = app.theme;
    let block = Block::bordered().title(title(app, area.width));
    let inner = block.inner(area);
    let v = &app.view;
    let half = axis_half_g(v.gg_half_g, &v.envelope_g, v.point_g);
    let (xb, yb) = equal_bounds(inner.width, inner.height, 0.0, 0.0, half);
    let canvas = Canvas::default()
        .block(block)
        .marker(Marker::Braille)
        .x_bounds(xb)
        .y_bounds(yb)
        .paint(|ctx| {
            let axis = th.fg(Color::DarkGray);
            ctx.draw(&CLine::new(xb[0], 0.0, xb[1], 0.0, axis));
            ctx.draw(&CLine::new(0.0, yb[0], 0.0, yb[1], axis));
            // 1 g marks on the axes.
            for g in [-1.0, 1.0] {
                ctx.draw(&CLine::new(g, -0.03 * half, g, 0.03 * half, axis));
                ctx.draw(&CLine::new(-0.03 * half, g, 0.03 * half, g, axis));
            }
            let env = th.fg(Color::Green);
            for w in v.envelope_g.windows(2) {
                ctx.draw(&CLine::new(w[0].0, w[0].1, w[1].0, w[1].1, env));
            }
            ctx.layer();
            for w in v.trail_g.windows(2) {
                let c = th.fg(trail_color(w[1].2));
                ctx.draw(&CLine::new(w[0].0, w[0].1, w[1].0, w[1].1, c));
            }
            ctx.layer();
            let (px, py) = v.point_g;
            let d = 0.06 * half;
            let pc = th.fg(Color::White);
            ctx.draw(&CLine::new(px - d, py, px + d, py, pc));
            ctx.draw(&CLine::new(px, py - d, px, py + d, pc));
            ctx.print(xb[0], yb[1], "accel");
            ctx.print(xb[0], yb[0], "brake");
            ctx.print(xb[0], 0.0, "L");
            ctx.print(xb[1] - 0.04 * (xb[1] - xb[0]), 0.0, "R");
        });
    f.render_widget(canvas, area);
}
