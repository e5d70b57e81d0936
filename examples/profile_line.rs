//! Profiling helper for the racing line (issue 16): times the parts of the
//! minimum-time line for a car on a TUM centreline (default Spa with the
//! single-seater): the minimum-curvature start, the envelope probe, one
//! solver lap at the search's and at the drive's step, and the whole
//! minimum-time search, and prints its laps and lap times.
//! `cargo run --release --example profile_line -- [CIRCUIT] [CAR] [N]`
use apex::car::CarSpec;
use apex::raceline::{self, Envelope, LineKind, LineOptions};
use apex::sim::{Simulator, SolveMode};
use apex::track::{LoadOptions, tum};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let circuit = args.get(1).map_or("Spa", String::as_str);
    let car_name = args.get(2).map_or("single-seater", String::as_str);
    let n: usize = args.get(3).and_then(|a| a.parse().ok()).unwrap_or(3);
    let dir = "../shared/data/tumftm-racetrack-database";
    let text = std::fs::read_to_string(format!("{dir}/tracks/{circuit}.csv")).unwrap();
    let spec = match CarSpec::embedded(car_name) {
        Some(s) => s,
        None => CarSpec::from_str(car_name, &std::fs::read_to_string(car_name).unwrap()).unwrap(),
    };
    let car = spec.build().unwrap();
    let opts = LoadOptions {
        vehicle_width_m: car.geometry.width_m,
        ..LoadOptions::default()
    };
    let corridor = tum::import_centreline(circuit, &text, &opts)
        .unwrap()
        .corridor;
    let sim = Simulator::new(&car, SolveMode::Exact);
    let ms = |t: Instant| t.elapsed().as_secs_f64() * 1e3;
    let t = Instant::now();
    let start = corridor.min_curvature(raceline::LINE_STEP_M);
    println!(
        "min-curvature line: {:.1} ms (offsets checksum {:.12e})",
        ms(t),
        checksum(&start.alpha_m)
    );
    let t = Instant::now();
    Envelope::probe(&sim).unwrap();
    println!("envelope probe: {:.1} ms", ms(t));
    for step in [2.0, 5.0] {
        let t = Instant::now();
        let lap = sim.run(&start.track, step).unwrap();
        println!(
            "one lap at {step} m: {:.1} ms ({:.3} s)",
            ms(t),
            lap.lap_time_s
        );
        let t = Instant::now();
        let lap = sim.run_profile(&start.track, step).unwrap();
        println!(
            "one speed-profile lap at {step} m: {:.1} ms ({:.3} s)",
            ms(t),
            lap.lap_time_s
        );
    }
    let t = Instant::now();
    let esim = Simulator::new(&car, SolveMode::Envelope);
    println!("envelope build: {:.1} ms", ms(t));
    for step in [2.0, 5.0] {
        let t = Instant::now();
        let lap = esim.run(&start.track, step).unwrap();
        println!(
            "one envelope lap at {step} m: {:.1} ms ({:.3} s)",
            ms(t),
            lap.lap_time_s
        );
    }
    let o = LineOptions {
        kind: LineKind::MinTime,
        ..LineOptions::default()
    };
    for _ in 0..n {
        let t = Instant::now();
        let l = raceline::solve(&corridor, &sim, &o).unwrap();
        println!(
            "min-time line: {:.0} ms, {} laps, {:.3} s vs min-curvature {:.3} s ({:+.2} %)",
            ms(t),
            l.laps,
            l.lap_time_s,
            l.min_curvature_lap_time_s,
            (l.lap_time_s / l.min_curvature_lap_time_s - 1.0) * 100.0
        );
        println!("  offsets checksum {:.12e}", checksum(&l.offsets_m));
    }
}

/// A fingerprint of a line's offsets (to tell a pure speed-up, which keeps
/// it, from a change of the result).
fn checksum(alpha: &[f64]) -> f64 {
    alpha
        .iter()
        .enumerate()
        .map(|(i, a)| a * (1.0 + (i % 7) as f64))
        .sum()
}
