//! The terminal trainer (ratatui + crossterm).
