//! Header line: car, track, lap time, playback state, last message.

use super::fmt_time;
use crate::tui::app::App;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

pub fn render(f: &mut Frame<'_>, app: &App, area: Rect) {
    let th = &app.theme;
    let mut spans = vec![
        Span::styled(" apex ", th.highlight()),
        Span::raw(format!(
            " {} · {} · lap {} · {} ",
            app.lap.car_name,
            app.lap.track_name,
            fmt_time(app.lap.lap_time_s),
            app.playback.label()
        )),
    ];
    if !app.status.is_empty() {
        spans.push(Span::styled(format!("· {}", app.status), th.bold()));
    }
    f.render_widget(Paragraph::new(Line::from(spans)), area);
}
