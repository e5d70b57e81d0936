//! Prepared courses (issue 8): a track resampled once and driven by any
//! number of cars or setups gives the lap `simulate` gives, bit for bit,
//! and the cache never answers for a track that has changed.

use apex::car::CarSpec;
use apex::sim::{Course, CourseCache, SimOptions, Simulator, SolveMode, simulate};
use apex::track::Track;

/// Every car file under `cars/` (the four embedded cars and the 2017 F1).
fn cars() -> Vec<(String, CarSpec)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cars");
    let mut out: Vec<(String, CarSpec)> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "toml").then_some(p)
        })
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            let text = std::fs::read_to_string(&p).unwrap();
            (name.clone(), CarSpec::from_str(&name, &text).unwrap())
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(out.len() >= 5, "the shipped cars: {}", out.len());
    out
}

fn tracks() -> Vec<Track> {
    ["club", "autocross", "skidpad", "acceleration"]
        .iter()
        .map(|n| apex::track::embedded(n).unwrap())
        .collect()
}

/// A prepared course (and the cache's) drives the lap `simulate` drives,
/// bit for bit, on every shipped car and track: one course serves every
/// car (nothing car-dependent is kept in it).
#[test]
fn course_laps_are_simulate_laps_bit_for_bit() {
    let opts = SimOptions::default();
    let mut cache = CourseCache::default();
    for t in tracks() {
        for (name, spec) in cars() {
            let car = spec.build().unwrap();
            let want = simulate(&car, &t, &opts).unwrap();
            let course = cache.get(&t, opts.step_m).unwrap();
            let sim = Simulator::new(&car, SolveMode::Exact);
            let got = sim.run_course(course).unwrap();
            assert_eq!(
                want.lap_time_s.to_bits(),
                got.lap_time_s.to_bits(),
                "{name} {}",
                t.name
            );
            assert_eq!(format!("{:?}", want.samples), format!("{:?}", got.samples));
            let via = apex::sim::simulate_course(&car, course, opts.mode).unwrap();
            assert_eq!(want.lap_time_s.to_bits(), via.lap_time_s.to_bits());
        }
    }
}

/// The cache rebuilds when the track changes under the same name or the
/// step changes, and the rebuilt course drives the edited track's lap.
#[test]
fn a_changed_track_never_reuses_a_stale_course() {
    let car = CarSpec::default_car().build().unwrap();
    let sim = Simulator::new(&car, SolveMode::Exact);
    let mut cache = CourseCache::default();
    let t = apex::track::default_track();
    let first = sim.run_course(cache.get(&t, 5.0).unwrap()).unwrap();
    let mut t2 = t.clone();
    for st in &mut t2.stations {
        st.curvature_per_m *= 1.05;
    }
    let course2 = cache.get(&t2, 5.0).unwrap();
    assert!(course2.matches(&t2, 5.0) && !course2.matches(&t, 5.0));
    assert!(!course2.matches(&t2, 4.0));
    let lap2 = sim.run_course(course2).unwrap();
    let cold = sim.run(&t2, 5.0).unwrap();
    assert_eq!(lap2.lap_time_s.to_bits(), cold.lap_time_s.to_bits());
    // 5 % more curvature everywhere is a slower lap: the edit was seen.
    assert!(
        lap2.lap_time_s > first.lap_time_s,
        "{} vs {}",
        lap2.lap_time_s,
        first.lap_time_s
    );
    let other = Course::new(&t2, 4.0).unwrap();
    assert_eq!(
        sim.run_course(&other).unwrap().lap_time_s.to_bits(),
        sim.run(&t2, 4.0).unwrap().lap_time_s.to_bits()
    );
}
