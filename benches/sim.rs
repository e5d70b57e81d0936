//! Lap-solver benchmarks: one lap of a ~5 km circuit at a 5 m step with
//! the full model (`cargo bench --bench sim`).

use apex::car::CarSpec;
use apex::sim::{SimOptions, Simulator, SolveMode, simulate};
use apex::track::Track;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

/// A 5 km circuit with smooth (linearly blended) curvature: eleven corners
/// from a 15 m hairpin to a 300 m sweeper joined by straights, closed by
/// construction (total turn 360 degrees).
pub fn five_km_circuit() -> Track {
    let ds = 1.0;
    // (straight before, radius, turn in degrees, + = left)
    let corners: [(f64, f64, f64); 11] = [
        (700.0, 15.0, 170.0),
        (350.0, 60.0, -80.0),
        (250.0, 120.0, 90.0),
        (500.0, 300.0, 40.0),
        (200.0, 25.0, -60.0),
        (40.0, 25.0, 60.0),
        (400.0, 45.0, 110.0),
        (300.0, 80.0, -70.0),
        (250.0, 35.0, 120.0),
        (300.0, 150.0, -40.0),
        (200.0, 50.0, 0.0),
    ];
    let total_turn: f64 = corners.iter().map(|c| c.2).sum();
    let mut k = Vec::new();
    for (i, &(straight, r, turn)) in corners.iter().enumerate() {
        let turn = if i == corners.len() - 1 {
            360.0 - (total_turn - turn)
        } else {
            turn
        };
        k.extend(std::iter::repeat_n(0.0, (straight / ds) as usize));
        let kappa = turn.signum() / r;
        let arc = turn.abs().to_radians() * r;
        // 20 m curvature ramps on each side (same total turn).
        let ramp = 20.0f64.min(arc / 2.0);
        let core = arc - ramp;
        let nr = (ramp / ds) as usize;
        for j in 0..nr {
            k.push(kappa * (j as f64 + 0.5) / nr as f64);
        }
        k.extend(std::iter::repeat_n(kappa, (core / ds) as usize));
        for j in 0..nr {
            k.push(kappa * (1.0 - (j as f64 + 0.5) / nr as f64));
        }
    }
    Track::from_curvature("bench 5 km", true, ds, &k)
}

fn bench(c: &mut Criterion) {
    let car = CarSpec::default_car().build().unwrap();
    let track = five_km_circuit();
    eprintln!("bench circuit: {:.0} m", track.length_m);
    let opts = SimOptions::default();
    let mut g = c.benchmark_group("lap_5km_step5m");
    g.bench_function("full-model lap (simulate)", |b| {
        b.iter(|| simulate(black_box(&car), black_box(&track), &opts).unwrap())
    });
    let sim = Simulator::new(&car, SolveMode::Envelope);
    g.bench_function("lap on a built envelope", |b| {
        b.iter(|| sim.run(black_box(&track), 5.0).unwrap())
    });
    g.bench_function("envelope build", |b| {
        b.iter(|| Simulator::new(black_box(&car), SolveMode::Envelope))
    });
    g.finish();

    // The measure: Spa's TUM racing line (6.9 km, 5 m step), the
    // full-model lap a setup change costs (channels included), with the
    // shipped single-seater and the default GT3; Catalunya's centreline
    // too. Skipped, with a message, when the shared data is absent.
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/tumftm-racetrack-database");
    let circuits = [
        ("spa_raceline", data.join("racelines/Spa.csv")),
        ("catalunya_centreline", data.join("tracks/Catalunya.csv")),
    ];
    let single = CarSpec::embedded("single-seater.toml")
        .unwrap()
        .build()
        .unwrap();
    for (label, path) in circuits {
        if !path.exists() {
            eprintln!(
                "skipping the {label} benchmark: {} not found",
                path.display()
            );
            continue;
        }
        let real = apex::track::load(&path, &apex::track::LoadOptions::default()).unwrap();
        eprintln!("{label}: {:.0} m", real.length_m);
        let mut g = c.benchmark_group(format!("lap_{label}_step5m"));
        for (name, car) in [("single-seater", &single), ("gt3", &car)] {
            g.bench_function(format!("{name}: full-model lap (simulate)"), |b| {
                b.iter(|| simulate(black_box(car), black_box(&real), &opts).unwrap())
            });
        }
        // The lap's speed profile only (no per-station tyre state): what
        // the racing line's minimum-time search drives.
        let exact = Simulator::new(&single, SolveMode::Exact);
        g.bench_function("single-seater: speed-profile lap (run_profile)", |b| {
            b.iter(|| exact.run_profile(black_box(&real), 5.0).unwrap())
        });
        let env = Simulator::new(&single, SolveMode::Envelope);
        g.bench_function("single-seater: lap on a built envelope", |b| {
            b.iter(|| env.run(black_box(&real), 5.0).unwrap())
        });
        g.bench_function("single-seater: envelope build", |b| {
            b.iter(|| Simulator::new(black_box(&single), SolveMode::Envelope))
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
