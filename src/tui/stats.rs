//! Timing histograms of the trainer: frame render time and re-simulation
//! time, recorded in microseconds with hdrhistogram.

use hdrhistogram::Histogram;
use std::time::Duration;

/// p50 / p99 / max of one histogram [ms], `None` when empty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    pub count: u64,
    pub p50_ms: f64,
    pub p99_ms: f64,
    pub max_ms: f64,
}

#[derive(Debug, Clone)]
pub struct Stats {
    pub render_us: Histogram<u64>,
    pub resim_us: Histogram<u64>,
}

fn hist() -> Histogram<u64> {
    // 1 us .. 10 min at 3 significant figures.
    Histogram::new_with_bounds(1, 600_000_000, 3).expect("valid histogram bounds")
}

fn us(d: Duration) -> u64 {
    (d.as_micros() as u64).clamp(1, 600_000_000)
}

impl Default for Stats {
    fn default() -> Self {
        Stats {
            render_us: hist(),
            resim_us: hist(),
        }
    }
}

/// Summarise a microsecond histogram.
pub fn summary(h: &Histogram<u64>) -> Option<Summary> {
    if h.is_empty() {
        return None;
    }
    Some(Summary {
        count: h.len(),
        p50_ms: h.value_at_quantile(0.5) as f64 / 1e3,
        p99_ms: h.value_at_quantile(0.99) as f64 / 1e3,
        max_ms: h.max() as f64 / 1e3,
    })
}

/// One line: `name  n=..  p50 .. ms  p99 .. ms  max .. ms`.
pub fn summary_line(name: &str, s: Option<Summary>) -> String {
    match s {
        Some(s) => format!(
            "{name:<7} n={:<6} p50 {:>7.3} ms  p99 {:>7.3} ms  max {:>7.3} ms",
            s.count, s.p50_ms, s.p99_ms, s.max_ms
        ),
        None => format!("{name:<7} n=0"),
    }
}

impl Stats {
    pub fn record_render(&mut self, d: Duration) {
        let _ = self.render_us.record(us(d));
    }

    pub fn record_resim(&mut self, d: Duration) {
        let _ = self.resim_us.record(us(d));
    }

    /// The `--stats` report printed on exit.
    pub fn report(&self) -> String {
        format!(
            "{}\n{}",
            summary_line("render", summary(&self.render_us)),
            summary_line("resim", summary(&self.resim_us))
        )
    }
}
