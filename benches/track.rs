//! Track import benchmarks: the TUM Spa centreline (~7 km, the longest
//! circuit of the database) read, spline-fitted and optimised into a
//! minimum-curvature racing line; and a racing-line import.

use apex::track::{LoadOptions, tum};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::PathBuf;

fn data(rel: &str) -> Option<(String, String)> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/tumftm-racetrack-database")
        .join(rel);
    match std::fs::read_to_string(&p) {
        Ok(t) => Some((p.display().to_string(), t)),
        Err(_) => {
            eprintln!("skipped: {} not found", p.display());
            None
        }
    }
}

fn bench(c: &mut Criterion) {
    let opts = LoadOptions::default();
    if let Some((name, text)) = data("tracks/Spa.csv") {
        c.bench_function("spa centreline import + racing line", |b| {
            b.iter(|| tum::import_centreline(black_box(&name), black_box(&text), &opts).unwrap())
        });
    }
    if let Some((name, text)) = data("racelines/Spa.csv") {
        c.bench_function("spa racing-line import", |b| {
            b.iter(|| tum::import_raceline(black_box(&name), black_box(&text)).unwrap())
        });
    }
    c.bench_function("club circuit (embedded TOML)", |b| {
        b.iter(apex::track::default_track)
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
