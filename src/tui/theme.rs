//! Colours, with a monochrome variant when `NO_COLOR` is set
//! (<https://no-color.org>: any non-empty value disables colour).

use ratatui::style::{Color, Modifier, Style};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Theme {
    pub color: bool,
}

impl Theme {
    /// Colour unless `NO_COLOR` is set to a non-empty value.
    pub fn from_env() -> Theme {
        let no_color = std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty());
        Theme { color: !no_color }
    }

    pub fn plain() -> Theme {
        Theme { color: false }
    }

    /// `c` when colour is on, the terminal default otherwise.
    pub fn fg(&self, c: Color) -> Color {
        if self.color { c } else { Color::Reset }
    }

    pub fn style(&self, c: Color) -> Style {
        Style::default().fg(self.fg(c))
    }

    pub fn bold(&self) -> Style {
        Style::default().add_modifier(Modifier::BOLD)
    }

    pub fn dim(&self) -> Style {
        if self.color {
            Style::default().fg(Color::DarkGray)
        } else {
            Style::default().add_modifier(Modifier::DIM)
        }
    }

    pub fn highlight(&self) -> Style {
        if self.color {
            Style::default().fg(Color::Black).bg(Color::Cyan)
        } else {
            Style::default().add_modifier(Modifier::REVERSED)
        }
    }

    /// Current lap line colour and reference lap line colour.
    pub fn current(&self) -> Color {
        self.fg(Color::Cyan)
    }

    pub fn reference(&self) -> Color {
        self.fg(Color::DarkGray)
    }
}
