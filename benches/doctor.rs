//! Troubleshooter benchmarks: one full diagnosis (baseline lap plus every
//! modelled remedy at both steps) of the default GT3 on the embedded track
//! at the CLI's 5 m step, and `--detect` on a simulated lap
//! (`cargo bench --bench doctor`).

use apex::car::CarSpec;
use apex::doctor;
use apex::sim::{SimOptions, simulate};
use apex::track::default_track;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let spec = CarSpec::default_car();
    let track = default_track();
    let opts = SimOptions::default();
    let mut g = c.benchmark_group("doctor");
    g.sample_size(10);
    for id in ["mid-understeer", "exit-oversteer", "braking-instability"] {
        let d = doctor::diagnose(&spec, &track, id, &opts).unwrap();
        let n = d
            .remedies
            .iter()
            .filter(|r| r.lap_time_delta_s.is_some())
            .count();
        eprintln!("{id}: {n} simulated remedies on {:.0} m", track.length_m);
        g.bench_function(format!("diagnose {id}"), |b| {
            b.iter(|| doctor::diagnose(black_box(&spec), black_box(&track), id, &opts).unwrap())
        });
    }
    let lap = simulate(&spec.build().unwrap(), &track, &opts).unwrap();
    g.bench_function("detect", |b| b.iter(|| doctor::detect(black_box(&lap))));
    g.bench_function("match_complaint", |b| {
        b.iter(|| doctor::match_complaint(black_box("it snaps loose on power")))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
