//! The terminal trainer (ratatui + crossterm): a live g-g diagram, slip
//! angles, track map, traces and timing of a simulated lap played back on a
//! real clock, with setup editing that re-simulates on every change and the
//! setup troubleshooter in an overlay.
//!
//! Shape: [`app::App`] holds the state and computes what the panels show,
//! [`app::App::update`] handles one [`app::Event`], and [`render::draw`]
//! draws a frame from the App (each panel in its own module). [`run`] is
//! the event loop on a real terminal; [`headless`] renders to ratatui's
//! `TestBackend`. Reading files and the command's options live in
//! `cmd::tui`.

pub mod app;
pub mod coach;
pub mod data;
pub mod lines;
pub mod manoeuvre;
pub mod params;
pub mod playback;
pub mod render;
pub mod stats;
pub mod study;
pub mod theme;
pub mod troubleshooter;

pub use app::{App, Event};

use crate::Error;
use crossterm::event::{self as ct, Event as CtEvent};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::buffer::Buffer;
use std::time::{Duration, Instant};

/// Frame period of the live trainer and of headless playback (30 fps).
pub const FRAME: Duration = Duration::from_millis(33);

/// The text of a buffer, one line per row, trailing spaces trimmed.
pub fn buffer_text(buf: &Buffer) -> String {
    let w = buf.area.width as usize;
    let mut out = String::new();
    for row in buf.content.chunks(w.max(1)) {
        let mut line = String::new();
        let mut skip = 0usize;
        for c in row {
            if skip > 0 {
                skip -= 1;
                continue;
            }
            line.push_str(c.symbol());
            skip = unicode_width(c.symbol()).saturating_sub(1);
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

fn unicode_width(s: &str) -> usize {
    ratatui::text::Span::raw(s).width()
}

/// Draw one frame of `app` into a `TestBackend` of `w` x `h` and return
/// the terminal (for tests).
pub fn render_to_buffer(app: &App, w: u16, h: u16) -> Buffer {
    let mut term = Terminal::new(TestBackend::new(w, h)).expect("test backend");
    term.draw(|f| render::draw(f, app))
        .expect("draw to test backend");
    term.backend().buffer().clone()
}

/// Headless mode: play `frames` frames (one [`FRAME`] of lap time each),
/// rendering each to a test backend, and return the last frame as text.
pub fn headless(app: &mut App, frames: u32, size: (u16, u16)) -> Result<String, Error> {
    headless_paced(app, frames, size, false)
}

/// [`headless`], with `realtime` one frame every [`FRAME`] of wall time as
/// the live trainer draws (it sleeps between frames, so a loaded machine's
/// scheduler treats it as the trainer, not as a batch job).
pub fn headless_paced(
    app: &mut App,
    frames: u32,
    size: (u16, u16),
    realtime: bool,
) -> Result<String, Error> {
    let mut term = Terminal::new(TestBackend::new(size.0, size.1))
        .map_err(|e| Error::Sim(format!("test backend: {e}")))?;
    let mut next = Instant::now();
    for _ in 0..frames.max(1) {
        if realtime {
            std::thread::sleep(next.saturating_duration_since(Instant::now()));
            next += FRAME;
        }
        app.update(Event::Tick(FRAME));
        let t0 = Instant::now();
        term.draw(|f| render::draw(f, app))
            .map_err(|e| Error::Sim(format!("draw: {e}")))?;
        app.stats.record_render(t0.elapsed());
    }
    Ok(buffer_text(term.backend().buffer()))
}

/// Run the trainer on a real terminal until the user quits. The terminal
/// is restored on quit, on error and on panic (ratatui's hook).
pub fn run_terminal(app: &mut App) -> Result<(), Error> {
    // ratatui::init enters the alternate screen and raw mode and installs
    // a panic hook that restores the terminal before the panic message.
    let mut term = match ratatui::try_init() {
        Ok(t) => t,
        Err(e) => {
            ratatui::restore();
            return Err(Error::io("terminal", e));
        }
    };
    let r = event_loop(&mut term, app);
    ratatui::restore();
    r
}

fn event_loop(term: &mut ratatui::DefaultTerminal, app: &mut App) -> Result<(), Error> {
    let io = |e: std::io::Error| Error::io("terminal", e);
    let mut last = Instant::now();
    loop {
        let t0 = Instant::now();
        term.draw(|f| render::draw(f, app)).map_err(io)?;
        app.stats.record_render(t0.elapsed());
        let deadline = last + FRAME;
        // Handle every pending input until the next frame is due.
        loop {
            let wait = deadline.saturating_duration_since(Instant::now());
            if !ct::poll(wait).map_err(io)? {
                break;
            }
            match ct::read().map_err(io)? {
                CtEvent::Key(k) => app.update(Event::Key(k)),
                CtEvent::Resize(w, h) => app.update(Event::Resize(w, h)),
                _ => {}
            }
            if app.quit {
                return Ok(());
            }
        }
        let now = Instant::now();
        app.update(Event::Tick(now - last));
        last = now;
        if app.quit {
            return Ok(());
        }
    }
}
