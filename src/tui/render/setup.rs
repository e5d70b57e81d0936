//! Setup panel: the `[setup]` parameters with values and units, the
//! selected one highlighted; below, the lap time, its change against the
//! reference and the change in entry/mid/exit balance.

use super::{fmt_delta, fmt_time};
use crate::tui::app::{App, SetupRow, step_decimals};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, List, ListItem, ListState, Paragraph};

/// One list row: `*` marks a value changed from the file, `~` a parameter
/// the simulator does not model.
/// When narrow, the unit is dropped before the value is cut.
pub fn row_text(r: &SetupRow, width: usize) -> String {
    let mark = if r.changed { '*' } else { ' ' };
    let model = if r.modelled { ' ' } else { '~' };
    let head = format!("{mark}{model}{}", r.label);
    let mut tail = format!("{} {}", r.value, r.unit);
    if head.chars().count() + 1 + tail.chars().count() > width {
        tail = r.value.clone();
    }
    let pad = width
        .saturating_sub(head.chars().count() + tail.chars().count())
        .max(1);
    format!("{head}{}{tail}", " ".repeat(pad))
}

/// A changed key outside `[setup]`: `*key   value`, the key cut (`…`) so
/// the value always shows.
pub fn other_text(key: &str, value: &str, width: usize) -> String {
    let room = width.saturating_sub(value.chars().count() + 2);
    let key: String = if key.chars().count() > room {
        key.chars()
            .take(room.saturating_sub(1))
            .chain(std::iter::once('…'))
            .collect()
    } else {
        key.to_string()
    };
    let pad = width
        .saturating_sub(1 + key.chars().count() + value.chars().count())
        .max(1);
    format!("*{key}{}{value}", " ".repeat(pad))
}

/// The summary lines under the list.
pub fn summary(app: &App) -> Vec<Line<'static>> {
    let th = app.theme;
    let d = app.lap.lap_time_s - app.reference.lap_time_s;
    let (b, rb) = app.balance();
    vec![
        Line::from(vec![
            Span::raw(format!("{} Δref ", fmt_time(app.lap.lap_time_s))),
            Span::styled(format!("{} s", fmt_delta(d)), th.bold()),
        ]),
        // "+ = understeer" shortened when the panel is narrow (80 columns).
        Line::styled("Δ balance ° (+ = US)", th.dim()),
        Line::from(format!(
            "E {:+.2} M {:+.2} X {:+.2}",
            b.entry - rb.entry,
            b.mid - rb.mid,
            b.exit - rb.exit
        )),
    ]
}

pub fn render(f: &mut Frame<'_>, app: &App, area: Rect) {
    let th = app.theme;
    let block = Block::bordered().title(if area.width >= 38 {
        " setup ([ ] change, ~ not modelled) "
    } else {
        " setup [ ] "
    });
    let inner = block.inner(area);
    f.render_widget(block, area);
    let w = inner.width as usize;
    let other = app.other_changes.len().min(3) as u16;
    let [list_area, other_area, sum_area] = Layout::vertical([
        Constraint::Min(1),
        Constraint::Length(other),
        Constraint::Length(3),
    ])
    .areas(inner);
    let other_lines: Vec<Line> = app
        .other_changes
        .iter()
        .map(|(k, v)| {
            let d = crate::car::param_spec(k).map_or(3, |p| step_decimals(p.step));
            Line::styled(other_text(k, &format!("{v:.d$}"), w), th.bold())
        })
        .collect();
    f.render_widget(Paragraph::new(other_lines), other_area);
    let items: Vec<ListItem> = app
        .setup_rows
        .iter()
        .map(|r| {
            let style = if r.modelled {
                ratatui::style::Style::default()
            } else {
                th.dim()
            };
            ListItem::new(Line::styled(row_text(r, w), style))
        })
        .collect();
    let mut state = ListState::default().with_selected(Some(app.setup_sel));
    f.render_stateful_widget(
        List::new(items).highlight_style(th.highlight()),
        list_area,
        &mut state,
    );
    f.render_widget(Paragraph::new(summary(app)), sum_area);
}
