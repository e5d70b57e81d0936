//! Footer: key hints for the current mode.

use crate::tui::app::{App, Mode};
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::Line;
use ratatui::widgets::Paragraph;

/// The hint line for a mode at a screen `width`.
pub fn hints(mode: &Mode, width: u16) -> &'static str {
    match mode {
        Mode::Normal if width >= 118 => {
            " ? help  q quit  space pause  +/- speed  ←/→ scrub  n/p corner  ↑/↓ param  [/] change  r reset  s save  t doctor"
        }
        Mode::Normal => {
            " ? help  q quit  space pause  ←/→ scrub  ↑/↓ param  [/] change  s save  t doctor"
        }
        Mode::Help => " Esc close help",
        Mode::Save { confirm: false, .. } => " type a file name  Enter save  Esc cancel",
        Mode::Save { confirm: true, .. } => " y overwrite  n edit the name  Esc cancel",
        Mode::Doctor => {
            " ↑/↓ select  Tab complaints/remedies  Enter diagnose / apply  a apply  Esc close"
        }
    }
}

pub fn render(f: &mut Frame<'_>, app: &App, area: Rect) {
    f.render_widget(
        Paragraph::new(Line::styled(hints(&app.mode, area.width), app.theme.dim())),
        area,
    );
}
