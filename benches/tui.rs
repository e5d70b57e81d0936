//! Frame render time of the trainer at 120x40 on the default car and track.
//!
//! Criterion measures the mean frame; a second pass draws one frame at each
//! of 2000 playback positions around the lap (so every panel state is seen)
//! and records each into an hdrhistogram for the p50/p99/max the README
//! quotes (target: p99 < 8 ms).

use apex::tui::{App, Event, render};
use criterion::Criterion;
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use std::hint::black_box;
use std::time::{Duration, Instant};

fn app() -> App {
    let mut a = App::new(
        apex::car::CarSpec::default_car(),
        apex::track::default_track(),
        apex::sim::SimOptions::default(),
    )
    .expect("default lap");
    a.theme = apex::tui::theme::Theme { color: true };
    a
}

fn bench_render(c: &mut Criterion) {
    let mut a = app();
    a.update(Event::Tick(Duration::from_secs(20)));
    let mut term = Terminal::new(TestBackend::new(120, 40)).unwrap();
    c.bench_function("tui frame 120x40", |b| {
        b.iter(|| {
            term.draw(|f| render::draw(f, black_box(&a))).unwrap();
        })
    });
}

fn histogram_pass() {
    let mut a = app();
    let mut term = Terminal::new(TestBackend::new(120, 40)).unwrap();
    let mut h = hdrhistogram::Histogram::<u64>::new_with_bounds(1, 60_000_000, 3).unwrap();
    let frames = 2000;
    let dt = Duration::from_secs_f64(a.lap.lap_time_s / frames as f64);
    for _ in 0..frames {
        a.update(Event::Tick(dt));
        let t0 = Instant::now();
        term.draw(|f| render::draw(f, &a)).unwrap();
        h.record(t0.elapsed().as_micros().max(1) as u64).unwrap();
    }
    println!(
        "tui frame 120x40 over {frames} positions: p50 {:.3} ms  p99 {:.3} ms  max {:.3} ms",
        h.value_at_quantile(0.5) as f64 / 1e3,
        h.value_at_quantile(0.99) as f64 / 1e3,
        h.max() as f64 / 1e3
    );
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    bench_render(&mut c);
    c.final_summary();
    histogram_pass();
}
