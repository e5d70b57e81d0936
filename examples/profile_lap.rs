//! Profiling helper: runs laps and prints the mean time per lap and the
//! model evaluations per station.
//! `cargo run --release --example profile_lap -- [N] [TRACK] [CAR] [MODE]`
//! with MODE one of `exact` (the default: `Simulator::run` on a built
//! full-model simulator), `simulate` (`sim::simulate`, what a setup change
//! costs: the simulator built and the lap driven), `profile`
//! (`Simulator::run_profile`, the speed profile without the per-station
//! tyre state), `envelope` (a lap on a prebuilt envelope) or `course` (a
//! setup step's lap: the car built and driven on a prepared course).
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(50);
    let track = match args.get(2).filter(|a| *a != "-") {
        Some(p) => apex::track::load(
            std::path::Path::new(p),
            &apex::track::LoadOptions::default(),
        )
        .unwrap(),
        None => apex::track::default_track(),
    };
    let spec = match args.get(3) {
        Some(name) => apex::car::CarSpec::embedded(name).expect("a shipped car name"),
        None => apex::car::CarSpec::default_car(),
    };
    let car = spec.build().unwrap();
    let kind = args.get(4).map(String::as_str).unwrap_or("exact");
    let mode = if kind == "envelope" {
        apex::sim::SolveMode::Envelope
    } else {
        apex::sim::SolveMode::Exact
    };
    let sim = apex::sim::Simulator::new(&car, mode);
    let (lap, stats) = sim.run_counted(&track, 5.0).unwrap();
    let opts = apex::sim::SimOptions::default();
    let course = apex::sim::Course::new(&track, 5.0).unwrap();
    // One step of the front bar, as the trainer's `]`.
    let mut stepped = spec.clone();
    let arb = stepped.get_f64("setup.arb_front_nm_per_deg").unwrap();
    stepped
        .set("setup.arb_front_nm_per_deg", toml::Value::Float(arb * 1.1))
        .unwrap();
    let stepped = stepped.build().unwrap();
    let t0 = std::time::Instant::now();
    let mut t = 0.0;
    for _ in 0..n {
        t += match kind {
            "simulate" => apex::sim::simulate(&car, &track, &opts).unwrap(),
            "profile" => sim.run_profile(&track, 5.0).unwrap(),
            "course" => apex::sim::simulate_course(&stepped, &course, mode).unwrap(),
            _ => sim.run(&track, 5.0).unwrap(),
        }
        .lap_time_s;
    }
    println!(
        "{} {} laps of {:.0} m ({} stations), mean {:.3} ms, lap {:.3} s, {:.1} evaluations/station ({})",
        n,
        kind,
        track.length_m,
        stats.stations,
        t0.elapsed().as_secs_f64() * 1e3 / n as f64,
        t / n as f64,
        stats.evaluations_per_station(),
        lap.lap_time_s
    );
}
