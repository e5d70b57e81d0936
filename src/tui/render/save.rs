//! Save prompt: the file name to write the setup to, and the overwrite
//! question when that file exists.

use super::centered;
use crate::tui::app::{App, Mode};
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::Line;
use ratatui::widgets::{Block, Clear, Paragraph};

pub fn render(f: &mut Frame<'_>, app: &App, area: Rect) {
    let Mode::Save { input, confirm } = &app.mode else {
        return;
    };
    let rect = centered(area, 64, 5);
    let lines = if *confirm {
        vec![
            Line::from(format!("{input} already exists.")),
            Line::from("Overwrite it? y = overwrite, n = change the name"),
        ]
    } else {
        vec![
            Line::from(format!("file: {input}_")),
            Line::styled(
                "Enter saves the [setup] table, Esc cancels",
                app.theme.dim(),
            ),
        ]
    };
    f.render_widget(Clear, rect);
    f.render_widget(
        Paragraph::new(lines).block(Block::bordered().title(" save setup ")),
        rect,
    );
}
