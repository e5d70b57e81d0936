//! Profiling helper: runs laps on a built envelope (`cargo run --release --example profile_lap`).
fn main() {
    let car = apex::car::CarSpec::default_car().build().unwrap();
    let track = apex::track::default_track();
    let sim = apex::sim::Simulator::new(&car, apex::sim::SolveMode::Envelope);
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(50);
    let t0 = std::time::Instant::now();
    let mut t = 0.0;
    for _ in 0..n {
        t += sim.run(&track, 5.0).unwrap().lap_time_s;
    }
    println!(
        "{} laps, mean {:.3} ms, lap {:.3} s",
        n,
        t0.elapsed().as_secs_f64() * 1e3 / n as f64,
        t / n as f64
    );
}
