//! Profiling helper: runs laps on a built envelope.
//! `cargo run --release --example profile_lap -- [N] [TRACK]`
fn main() {
    let car = apex::car::CarSpec::default_car().build().unwrap();
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(50);
    let track = match args.get(2) {
        Some(p) => apex::track::load(
            std::path::Path::new(p),
            &apex::track::LoadOptions::default(),
        )
        .unwrap(),
        None => apex::track::default_track(),
    };
    let sim = apex::sim::Simulator::new(&car, apex::sim::SolveMode::Envelope);
    let t0 = std::time::Instant::now();
    let mut t = 0.0;
    for _ in 0..n {
        t += sim.run(&track, 5.0).unwrap().lap_time_s;
    }
    println!(
        "{} laps of {:.0} m, mean {:.3} ms, lap {:.3} s",
        n,
        track.length_m,
        t0.elapsed().as_secs_f64() * 1e3 / n as f64,
        t / n as f64
    );
}
