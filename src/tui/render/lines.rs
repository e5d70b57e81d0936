//! The map with the racing-line overlay (`L`): the driven line (grey), the
//! minimum-curvature line (cyan) and the minimum-time line (magenta), the
//! largest offset between the last two `◆`, the car `●`; under the map the
//! lap times of the three lines and the offset of the minimum-time line
//! from the minimum-curvature one against distance (above the zero line:
//! the minimum-time line runs to the left), with the car's column.
//! Without colour the driven line is dotted and the minimum-time line is
//! drawn over the minimum-curvature one. The lines are drawn once per lap,
//! line set and size ([`super::cache`]).
//!
//! ```text
//! ┌ track map: racing lines (L: off) ───────┐
//! │          ⡴⠒⠒⠒⠒⠒⠒⠒⠒⠒⠒⠒⠒⠒⠒⠒⠒⠒⢦          │
//! │          ⡇      ◆          ⡇ ●        │
//! │ driven 1:20.565 · min-curv 1:12.493     │
//! │ min-time 1:11.721 (-0.772 s)            │
//! │ offset max 2.31 m left at 1234 m (T3)   │
//! │ +2.3 ⠤⠤⣀⡠⠤⠤⠤⠤⠤⠤│⠤⠤⠤⠤⢄⣀⠤⠤⠤⠤⠤⠤⠤⠤⠤⠤  │
//! └ ━ driven ━ min-curv ━ min-time ◆ max ───┘
//! ```

use super::map::fit_bounds;
use super::{cache, cell_of, ellipsis, fmt_delta, fmt_time, panel_block};
use crate::tui::app::App;
use crate::tui::lines::{LinesView, ZOOM_HALF_M};
use crate::tui::theme::Theme;
use ratatui::Frame;
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::Widget;
use ratatui::widgets::canvas::{Canvas, Line as CLine, Points};

/// Colours of the three lines and of the largest-offset marker.
pub const DRIVEN: Color = Color::Gray;
pub const MIN_CURV: Color = Color::Cyan;
pub const MIN_TIME: Color = Color::Magenta;
pub const MAX_MARK: Color = Color::Yellow;
/// Columns of the offset trace's scale.
pub const TRACE_GUTTER: u16 = 6;

/// The legend under the map.
pub fn legend(th: &Theme) -> Line<'static> {
    let driven = if th.color {
        "━ driven "
    } else {
        "·· driven "
    };
    Line::from(vec![
        Span::raw(" "),
        Span::styled(driven, th.style(DRIVEN)),
        Span::styled("━ min-curv ", th.style(MIN_CURV)),
        Span::styled("━ min-time ", th.style(MIN_TIME)),
        Span::styled("◆ max offset ", th.style(MAX_MARK)),
    ])
}

/// The panel title: what it shows (`z`: zoomed around the car) and how it
/// stands.
pub fn title(app: &App) -> String {
    let l = &app.lines;
    let state = if l.stale() {
        if l.computing() {
            " · stale: setup changed, recomputing"
        } else {
            " · stale: setup changed"
        }
    } else {
        ""
    };
    let zoom = if app.trace_zoom {
        format!(", ±{ZOOM_HALF_M:.0} m")
    } else {
        String::new()
    };
    format!(" track map: racing lines{zoom} (L: off){state} ")
}

/// The text rows under the map (lap times, offset), fitted to `width`.
pub fn summary(app: &App, width: usize) -> Vec<String> {
    let v = &app.lines_view;
    let l = &app.lines;
    let mut rows = Vec::new();
    let driven = format!("driven {}", fmt_time(v.driven_lap_s));
    let mc = match v.min_curv_lap_s {
        Some(t) => format!("min-curv {}", fmt_time(t)),
        None if l.computing() => "min-curv computing…".into(),
        None => "min-curv --".into(),
    };
    let mt = match (v.min_time_lap_s, v.min_curv_lap_s) {
        (Some(t), Some(c)) => {
            let how = if v.from_cache {
                ", cached".to_string()
            } else {
                v.min_time_compute_s
                    .map_or(String::new(), |s| format!(", {s:.1} s"))
            };
            format!("min-time {} ({} s{how})", fmt_time(t), fmt_delta(t - c))
        }
        _ if l.computing() => format!(
            "min-time computing… {:.1} s",
            l.computing_s().unwrap_or(0.0)
        ),
        _ => "min-time --".into(),
    };
    let w = |t: &str| t.chars().count();
    if width >= w(&driven) + w(&mc) + w(&mt) + 6 {
        rows.push(format!("{driven} · {mc} · {mt}"));
    } else if width >= w(&driven) + w(&mc) + 3 {
        rows.push(format!("{driven} · {mc}"));
        rows.push(mt);
    } else {
        // Narrow: the driven lap is in the header and the timing panel.
        rows.push(mc);
        rows.push(mt);
    }
    if let Some(e) = &l.error {
        rows.push(format!("no line: {e}"));
    } else if let Some(m) = v.max {
        let side = if m.offset_m >= 0.0 { "left" } else { "right" };
        let at = match m.corner {
            Some(c) => format!("{:.0} m (T{c})", m.lap_s_m),
            None => format!("{:.0} m", m.lap_s_m),
        };
        let full = format!(
            "offset max {:.2} m {side} at {at}, mean {:.2} m",
            m.offset_m.abs(),
            v.mean_abs_m.unwrap_or(0.0)
        );
        let short = format!("offset max {:.2} m {side} at {at}", m.offset_m.abs());
        if w(&full) <= width {
            rows.push(full);
        } else if w(&short) <= width {
            rows.push(short);
        } else {
            let side = if m.offset_m >= 0.0 { "L" } else { "R" };
            rows.push(format!("max {:.2} m {side} at {at}", m.offset_m.abs()));
        }
    }
    rows.into_iter().map(|r| ellipsis(&r, width)).collect()
}

/// Draw the lines inside `xb` x `yb`; `edges` for the zoomed map (at the
/// whole track's scale the edges would only thicken the lines).
fn draw_lines(
    app: &App,
    v: &LinesView,
    inner: Rect,
    (xb, yb): ([f64; 2], [f64; 2]),
    edges: bool,
    buf: &mut Buffer,
) {
    let th = app.theme;
    // Zoomed: only what lies within a window's size of the window.
    let near = edges.then(|| {
        let pad = (xb[1] - xb[0]).max(yb[1] - yb[0]);
        [xb[0] - pad, xb[1] + pad, yb[0] - pad, yb[1] + pad]
    });
    Canvas::default()
        .marker(Marker::Braille)
        .x_bounds(xb)
        .y_bounds(yb)
        .paint(|ctx| {
            if let Some(b) = near {
                for e in &v.edges {
                    let pts: Vec<(f64, f64)> = e
                        .iter()
                        .copied()
                        .filter(|p| p.0 >= b[0] && p.0 <= b[1] && p.1 >= b[2] && p.1 <= b[3])
                        .collect();
                    ctx.draw(&Points {
                        coords: &pts,
                        color: th.fg(Color::DarkGray),
                    });
                }
                ctx.layer();
            }
            if th.color {
                near_polyline(ctx, &v.driven, th.fg(DRIVEN), near);
            } else {
                // Every fourth point: a dotted line under the others.
                let pts: Vec<(f64, f64)> = v.driven.iter().step_by(4).copied().collect();
                ctx.draw(&Points {
                    coords: &pts,
                    color: Color::Reset,
                });
            }
            ctx.layer();
            near_polyline(ctx, &v.min_curv, th.fg(MIN_CURV), near);
            ctx.layer();
            near_polyline(ctx, &v.min_time, th.fg(MIN_TIME), near);
        })
        .render(inner, buf);
}

fn polyline(ctx: &mut ratatui::widgets::canvas::Context<'_>, pts: &[(f64, f64)], c: Color) {
    near_polyline(ctx, pts, c, None);
}

/// A polyline, only its segments with an end within `near` (`[x0, x1,
/// y0, y1]`) when given: the zoomed map draws a few hundred metres of
/// each line, not the lap.
fn near_polyline(
    ctx: &mut ratatui::widgets::canvas::Context<'_>,
    pts: &[(f64, f64)],
    c: Color,
    near: Option<[f64; 4]>,
) {
    let inside = |p: (f64, f64)| {
        near.is_none_or(|b| p.0 >= b[0] && p.0 <= b[1] && p.1 >= b[2] && p.1 <= b[3])
    };
    for w in pts.windows(2) {
        if inside(w[0]) || inside(w[1]) {
            ctx.draw(&CLine::new(w[0].0, w[0].1, w[1].0, w[1].1, c));
        }
    }
}

/// The offset trace: `±max` scale, zero line, the offset, drawn once per
/// line set and size.
fn draw_trace(app: &App, area: Rect, buf: &mut Buffer) {
    let th = app.theme;
    let v = &app.lines_view;
    let half = v.max.map_or(0.5, |m| m.offset_m.abs().max(0.05) * 1.1);
    let len = app.lap.distance_m.max(1.0);
    let plot = Rect {
        x: area.x + TRACE_GUTTER,
        width: area.width.saturating_sub(TRACE_GUTTER),
        ..area
    };
    let top = format!("{:+.1}", half / 1.1);
    buf.set_string(area.x, area.y, ellipsis(&top, 5), th.dim());
    if area.height > 1 {
        let bottom = format!("{:+.1}", -half / 1.1);
        buf.set_string(area.x, area.bottom() - 1, ellipsis(&bottom, 5), th.dim());
    }
    Canvas::default()
        .marker(Marker::Braille)
        .x_bounds([0.0, len])
        .y_bounds([-half, half])
        .paint(|ctx| {
            let n = plot.width.max(1) as usize;
            let zero: Vec<(f64, f64)> = (0..n)
                .map(|i| ((i as f64 + 0.25) * len / n as f64, 0.0))
                .collect();
            ctx.draw(&Points {
                coords: &zero,
                color: th.fg(Color::DarkGray),
            });
            ctx.layer();
            polyline(ctx, &v.trace, th.fg(MIN_TIME));
        })
        .render(plot, buf);
}

pub fn render(f: &mut Frame<'_>, app: &App, area: Rect) {
    let th = app.theme;
    let block = panel_block(title(app), false, app).title_bottom(legend(&th));
    let inner = block.inner(area);
    f.render_widget(block, area);
    if inner.width < 2 || inner.height < 2 {
        return;
    }
    let rows = summary(app, inner.width as usize);
    // The text always; the trace when the map keeps at least six rows.
    let text_h = (rows.len() as u16).min(inner.height.saturating_sub(3));
    let trace_h = if inner.height >= text_h + 8 && !app.lines_view.trace.is_empty() {
        2
    } else {
        0
    };
    let map = Rect {
        height: inner.height - text_h - trace_h,
        ..inner
    };
    let v = &app.lines_view;
    let car = app.lap.samples.get(app.idx).map(|s| (s.x_m, s.y_m));
    let key = cache::key((app.lap_gen, app.lines.generation, th.color));
    let (xb, yb) = match car.filter(|_| app.trace_zoom) {
        Some((x, y)) => {
            // Around the car: drawn every frame, only the nearby stretch.
            let b = super::equal_bounds(map.width, map.height, x, y, ZOOM_HALF_M);
            draw_lines(app, v, map, b, true, f.buffer_mut());
            b
        }
        None => {
            let b = fit_bounds(map.width, map.height, v.bounds);
            app.cache
                .borrow_mut()
                .blit("lines-map", key, map, f.buffer_mut(), |buf| {
                    draw_lines(app, v, map, b, false, buf)
                });
            b
        }
    };
    if trace_h > 0 {
        let trace = Rect {
            y: map.bottom() + text_h,
            height: trace_h,
            ..inner
        };
        app.cache
            .borrow_mut()
            .blit("lines-trace", key, trace, f.buffer_mut(), |b| {
                draw_trace(app, trace, b)
            });
        let plot_w = trace.width.saturating_sub(TRACE_GUTTER);
        let s = app.lap.samples.get(app.idx).map_or(0.0, |x| x.s_m);
        if plot_w > 1 {
            let f_s = (s / app.lap.distance_m.max(1.0)).clamp(0.0, 1.0);
            let col = trace.x + TRACE_GUTTER + (f_s * f64::from(plot_w - 1)).round() as u16;
            let buf = f.buffer_mut();
            for y in trace.top()..trace.bottom() {
                let c = &mut buf[(col, y)];
                if c.symbol() == " " {
                    c.set_symbol("│");
                }
                c.set_style(th.bold());
            }
        }
    }
    let buf = f.buffer_mut();
    for (i, r) in rows.iter().take(text_h as usize).enumerate() {
        buf.set_string(inner.x, map.bottom() + i as u16, r, Style::default());
    }
    if let Some(m) = v.max
        && let Some((x, y)) = cell_of(map, xb, yb, m.x_m, m.y_m)
    {
        buf[(x, y)]
            .set_symbol("◆")
            .set_style(th.style(MAX_MARK).patch(th.bold()));
    }
    if let Some((cx, cy)) = car.and_then(|(x, y)| cell_of(map, xb, yb, x, y)) {
        buf[(cx, cy)]
            .set_symbol("●")
            .set_style(th.style(Color::White).patch(th.bold()));
    }
}
