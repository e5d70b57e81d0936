//! Track map: the driven line coloured by speed, by active limit or by
//! where time is gained or lost against the reference (without colour:
//! gains dotted, losses solid), the corner numbers placed so they never
//! overlap, the car `●` and the reference car at the same lap time `○`
//! (the ghost). The line and the labels are drawn once per lap and size
//! ([`super::cache`]); each frame draws only the two cars. With the
//! racing-line overlay on (`L`) the panel is [`super::lines`] instead.

use super::{cache, cell_of, panel_block};
use crate::sim::Limit;
use crate::tui::app::{App, DELTA_CLASSES, LIMIT_CLASSES, MapMode, MapRun, SPEED_CLASSES};
use crate::tui::theme::Theme;
use ratatui::Frame;
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::Widget;
use ratatui::widgets::canvas::{Canvas, Line as CLine, Points};

/// Colour of a speed class, slow (blue) to fast (red).
pub fn speed_color(class: usize) -> Color {
    const C: [Color; SPEED_CLASSES] = [
        Color::Blue,
        Color::Cyan,
        Color::Green,
        Color::Yellow,
        Color::LightRed,
        Color::Red,
    ];
    C[class.min(SPEED_CLASSES - 1)]
}

/// Colour of a delta class, big gain (green) to big loss (red).
pub fn delta_color(class: usize) -> Color {
    const C: [Color; DELTA_CLASSES] = [
        Color::Green,
        Color::LightGreen,
        Color::Gray,
        Color::LightRed,
        Color::Red,
    ];
    C[class.min(DELTA_CLASSES - 1)]
}

/// Colour of a limit class.
pub fn limit_color(l: Limit) -> Color {
    match l {
        Limit::Front => Color::Blue,
        Limit::Rear => Color::Red,
        Limit::Power => Color::Green,
        Limit::BrakingFront => Color::Magenta,
        Limit::BrakingRear => Color::Yellow,
        Limit::Braking => Color::LightMagenta,
        Limit::TopSpeed => Color::White,
        Limit::None => Color::DarkGray,
    }
}

/// Short legend name of a limit.
pub fn limit_short(l: Limit) -> &'static str {
    match l {
        Limit::Front => "front",
        Limit::Rear => "rear",
        Limit::Power => "power",
        Limit::BrakingFront => "brk-F",
        Limit::BrakingRear => "brk-R",
        Limit::Braking => "brake",
        Limit::TopSpeed => "vmax",
        Limit::None => "none",
    }
}

fn legend(app: &App, th: &Theme) -> Line<'static> {
    match app.map_mode {
        MapMode::Speed => {
            let mut spans = vec![Span::raw(format!(" {:.0} ", app.map.min_speed_kph))];
            for c in 0..SPEED_CLASSES {
                spans.push(Span::styled("█", th.style(speed_color(c))));
            }
            spans.push(Span::raw(format!(" {:.0} km/h ", app.map.max_speed_kph)));
            Line::from(spans)
        }
        MapMode::Limit => {
            let mut spans = vec![Span::raw(" ")];
            // Ideal-distribution braking only shows when the lap has it.
            let ideal = app.lap.samples.iter().any(|s| s.limit == Limit::Braking);
            for l in LIMIT_CLASSES
                .iter()
                .take(LIMIT_CLASSES.len() - 1)
                .filter(|l| ideal || **l != Limit::Braking)
            {
                spans.push(Span::styled(
                    format!("{} ", limit_short(*l)),
                    th.style(limit_color(*l)),
                ));
            }
            Line::from(spans)
        }
        MapMode::Delta if th.color => {
            let mut spans = vec![Span::raw(" gain ")];
            for c in 0..DELTA_CLASSES {
                spans.push(Span::styled("█", th.style(delta_color(c))));
            }
            spans.push(Span::raw(" loss vs ref "));
            Line::from(spans)
        }
        MapMode::Delta => Line::from(" loss solid, gain dotted "),
    }
}

/// Equal-scale bounds that fit `[x0, x1, y0, y1]` with a 5 % margin.
pub fn fit_bounds(cols: u16, rows: u16, b: [f64; 4]) -> ([f64; 2], [f64; 2]) {
    let [x0, x1, y0, y1] = b;
    let (mx, my) = (0.025 * (x1 - x0) + 1.0, 0.025 * (y1 - y0) + 1.0);
    super::fit_box(cols, rows, [x0 - mx, x1 + mx, y0 - my, y1 + my])
}

/// Cells of the corner labels: `(column, row, text)`, each next to its
/// apex (right, left, above or below, whichever is free), none touching
/// another; a label with no free place is left out.
pub fn label_cells(
    app: &App,
    inner: Rect,
    xb: [f64; 2],
    yb: [f64; 2],
    drawn: Option<&Buffer>,
) -> Vec<(u16, u16, String)> {
    let mut out: Vec<(u16, u16, String)> = Vec::new();
    // A place off the drawn line, if there is one, before one over it.
    let clear = |x: u16, y: u16, w: u16| {
        drawn.is_none_or(|b| (x..x + w).all(|cx| b[(cx, y)].symbol() == " "))
    };
    let free = |out: &[(u16, u16, String)], x: u16, y: u16, w: u16| {
        x >= inner.x
            && x + w <= inner.right()
            && y >= inner.y
            && y < inner.bottom()
            && !out.iter().any(|(ox, oy, t)| {
                let ow = t.chars().count() as u16;
                oy.abs_diff(y) == 0 && x < ox + ow + 1 && *ox < x + w + 1
            })
    };
    for &(n, x, y) in &app.map.corners {
        let Some((cx, cy)) = cell_of(inner, xb, yb, x, y) else {
            continue;
        };
        let t = n.to_string();
        let w = t.chars().count() as u16;
        let candidates = [
            (cx as i32 + 1, cy as i32),
            (cx as i32 - w as i32, cy as i32),
            (cx as i32, cy as i32 - 1),
            (cx as i32, cy as i32 + 1),
            (cx as i32 + 1, cy as i32 - 1),
            (cx as i32 - w as i32, cy as i32 + 1),
        ];
        let pick = [true, false].into_iter().find_map(|need_clear| {
            candidates.iter().find_map(|&(px, py)| {
                if px < 0 || py < 0 {
                    return None;
                }
                let (px, py) = (px as u16, py as u16);
                (free(&out, px, py, w) && (!need_clear || clear(px, py, w))).then_some((px, py))
            })
        });
        if let Some((px, py)) = pick {
            out.push((px, py, t));
        }
    }
    out
}

fn draw_line(
    app: &App,
    runs: &[MapRun],
    inner: Rect,
    xb: [f64; 2],
    yb: [f64; 2],
    buf: &mut Buffer,
) {
    let th = app.theme;
    let mode = app.map_mode;
    // One braille dot [m]: the dotted (gain) runs put a point on every other.
    let dot = (xb[1] - xb[0]) / (2.0 * f64::from(inner.width.max(1)));
    Canvas::default()
        .marker(Marker::Braille)
        .x_bounds(xb)
        .y_bounds(yb)
        .paint(|ctx| {
            for run in runs {
                let c = match mode {
                    MapMode::Speed => speed_color(run.class),
                    MapMode::Limit => {
                        limit_color(LIMIT_CLASSES[run.class.min(LIMIT_CLASSES.len() - 1)])
                    }
                    MapMode::Delta => delta_color(run.class),
                };
                let c = th.fg(c);
                let dotted = mode == MapMode::Delta && !th.color && run.class < 2;
                for w in run.points.windows(2) {
                    if dotted {
                        let len = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
                        let n = (len / (2.0 * dot)).floor().max(1.0) as usize;
                        let pts: Vec<(f64, f64)> = (0..n)
                            .map(|i| {
                                let f = i as f64 / n as f64;
                                (
                                    w[0].0 + f * (w[1].0 - w[0].0),
                                    w[0].1 + f * (w[1].1 - w[0].1),
                                )
                            })
                            .collect();
                        ctx.draw(&Points {
                            coords: &pts,
                            color: c,
                        });
                    } else {
                        ctx.draw(&CLine::new(w[0].0, w[0].1, w[1].0, w[1].1, c));
                    }
                }
            }
        })
        .render(inner, buf);
    for (x, y, t) in label_cells(app, inner, xb, yb, Some(buf)) {
        buf.set_string(x, y, t, th.bold());
    }
}

pub fn render(f: &mut Frame<'_>, app: &App, area: Rect) {
    if app.lines.visible {
        return super::lines::render(f, app, area);
    }
    let th = app.theme;
    let title = match app.map_mode {
        MapMode::Speed => " track map: speed (m: limit) ",
        MapMode::Limit => " track map: limit (m: delta) ",
        MapMode::Delta => " track map: Δ vs ref (m: speed) ",
    };
    let block = panel_block(title.into(), false, app).title_bottom(legend(app, &th));
    let inner = block.inner(area);
    f.render_widget(block, area);
    if inner.width < 2 || inner.height < 2 {
        return;
    }
    let m = &app.map;
    let (xb, yb) = fit_bounds(inner.width, inner.height, m.bounds);
    let runs = match app.map_mode {
        MapMode::Speed => &m.by_speed,
        MapMode::Limit => &m.by_limit,
        MapMode::Delta => &m.by_delta,
    };
    let key = cache::key((app.lap_gen, app.theme.color, app.map_mode as u8));
    app.cache
        .borrow_mut()
        .blit("map", key, inner, f.buffer_mut(), |b| {
            draw_line(app, runs, inner, xb, yb, b)
        });
    let buf = f.buffer_mut();
    let car = app.lap.samples.get(app.idx).map(|s| (s.x_m, s.y_m));
    let car_cell = car.and_then(|(x, y)| cell_of(inner, xb, yb, x, y));
    if app.laps_differ()
        && let Some((gx, gy)) = app
            .view
            .ghost_xy
            .and_then(|(x, y)| cell_of(inner, xb, yb, x, y))
        && Some((gx, gy)) != car_cell
    {
        buf[(gx, gy)]
            .set_symbol("○")
            .set_style(th.style(Color::Gray));
    }
    if let Some((cx, cy)) = car_cell {
        buf[(cx, cy)]
            .set_symbol("●")
            .set_style(th.style(Color::White).patch(th.bold()));
    }
}
