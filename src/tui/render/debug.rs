//! Debug overlay: frame render and re-simulation time, p50/p99/max.

use crate::tui::app::App;
use crate::tui::stats::summary;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::Line;
use ratatui::widgets::{Block, Clear, Paragraph};

/// `name p50 .. p99 .. max .. ms` for one histogram.
pub fn line(name: &str, h: &hdrhistogram::Histogram<u64>) -> String {
    match summary(h) {
        Some(s) => format!(
            "{name:<6} p50 {:.2} p99 {:.2} max {:.2} ms",
            s.p50_ms, s.p99_ms, s.max_ms
        ),
        None => format!("{name:<6} no samples"),
    }
}

pub fn render(f: &mut Frame<'_>, app: &App, area: Rect) {
    let lines = vec![
        Line::from(line("render", &app.stats.render_us)),
        Line::from(line("resim", &app.stats.resim_us)),
        Line::from(format!(
            "frames {}  stations {}",
            app.frame,
            app.lap.samples.len()
        )),
    ];
    let w = 46.min(area.width);
    let rect = Rect {
        x: area.x + area.width - w,
        y: area.y + 1,
        width: w,
        height: 5.min(area.height),
    };
    f.render_widget(Clear, rect);
    f.render_widget(
        Paragraph::new(lines).block(Block::bordered().title(" debug ")),
        rect,
    );
}
