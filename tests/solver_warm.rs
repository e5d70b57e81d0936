//! Warm starts across laps (issue 8): a lap solved from an earlier lap's
//! per-station starts agrees with the same lap solved cold, on every
//! shipped car, after small (one setup step) and large setup changes; and
//! a prepared course gives the lap `simulate` gives, bit for bit.

use apex::car::CarSpec;
use apex::sim::{Course, CourseCache, Lap, SimOptions, Simulator, SolveMode, simulate};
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

/// `key` scaled by `f` (or moved by `add` where the value is near 0).
fn changed(spec: &CarSpec, changes: &[(&str, f64, f64)]) -> Option<CarSpec> {
    let mut s = spec.clone();
    for &(key, f, add) in changes {
        let x = s.get_f64(key)?;
        let y = x * f + add;
        s.set(key, toml::Value::Float(y)).ok()?;
    }
    s.build().ok().map(|_| s)
}

/// Largest difference of each channel between two laps of one course.
struct Diff {
    lap_rel: f64,
    v: f64,
    ax: f64,
    slip_deg: f64,
    load_rel: f64,
    util: f64,
    pedal: f64,
    /// Stations whose label swapped front/rear.
    limits: usize,
}

fn diff(a: &Lap, b: &Lap) -> Diff {
    assert_eq!(a.samples.len(), b.samples.len());
    let mut d = Diff {
        lap_rel: ((a.lap_time_s - b.lap_time_s) / a.lap_time_s).abs(),
        v: 0.0,
        ax: 0.0,
        slip_deg: 0.0,
        load_rel: 0.0,
        util: 0.0,
        pedal: 0.0,
        limits: 0,
    };
    let m = |x: &mut f64, y: f64| *x = x.max(y.abs());
    for (p, q) in a.samples.iter().zip(&b.samples) {
        m(&mut d.v, p.v_mps - q.v_mps);
        m(&mut d.ax, p.ax_mps2 - q.ax_mps2);
        for (x, y) in [
            (p.alpha_f_deg, q.alpha_f_deg),
            (p.alpha_r_deg, q.alpha_r_deg),
            (p.alpha_f_peak_deg, q.alpha_f_peak_deg),
            (p.alpha_r_peak_deg, q.alpha_r_peak_deg),
            (p.steer_road_deg, q.steer_road_deg),
        ] {
            m(&mut d.slip_deg, x - y);
        }
        for (x, y) in p.load_n.iter().zip(&q.load_n) {
            m(&mut d.load_rel, (x - y) / x.abs().max(1.0));
        }
        m(&mut d.util, p.util_front - q.util_front);
        m(&mut d.util, p.util_rear - q.util_rear);
        m(&mut d.pedal, p.throttle - q.throttle);
        m(&mut d.pedal, p.brake - q.brake);
        // The cornering search's axle (the label of a cornering-limited
        // station picking up throttle) is the axle of its last margin
        // evaluation, which the search's path decides: on a steady corner
        // it alternates front/rear station by station in a cold lap
        // already (roadster, club circuit). Only such swaps may differ.
        use apex::sim::Limit::{Front, Rear};
        if p.limit != q.limit {
            assert!(
                matches!((p.limit, q.limit), (Front, Rear) | (Rear, Front)),
                "limit at {:.0} m: {:?} vs {:?}",
                p.s_m,
                p.limit,
                q.limit
            );
            d.limits += 1;
        }
    }
    d
}

/// A prepared course (and the cache's) drives the lap `simulate` drives,
/// bit for bit, on every shipped car and track, and a cold lap of
/// `run_course` is that lap too.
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
            let (got, _) = sim.run_course(course, None).unwrap();
            assert_eq!(
                want.lap_time_s.to_bits(),
                got.lap_time_s.to_bits(),
                "{name} {}",
                t.name
            );
            assert_eq!(format!("{:?}", want.samples), format!("{:?}", got.samples));
        }
    }
}

/// The cache rebuilds when the track changes under the same name, and a
/// warm start made on another course is ignored (the lap is the cold one).
#[test]
fn a_changed_track_never_reuses_a_stale_course() {
    let car = CarSpec::default_car().build().unwrap();
    let sim = Simulator::new(&car, SolveMode::Exact);
    let mut cache = CourseCache::default();
    let t = apex::track::default_track();
    let (_, warm) = sim.run_course(cache.get(&t, 5.0).unwrap(), None).unwrap();
    let mut t2 = t.clone();
    for st in &mut t2.stations {
        st.curvature_per_m *= 1.05;
    }
    let course2 = cache.get(&t2, 5.0).unwrap();
    assert!(course2.matches(&t2, 5.0) && !course2.matches(&t, 5.0));
    assert!(!course2.matches(&t2, 4.0));
    let (warm_lap, _) = sim.run_course(course2, Some(&warm)).unwrap();
    let cold = sim.run(&t2, 5.0).unwrap();
    assert_eq!(warm_lap.lap_time_s.to_bits(), cold.lap_time_s.to_bits());
    let other = Course::new(&t2, 5.0).unwrap();
    let (lap, _) = sim.run_course(&other, Some(&warm)).unwrap();
    assert_eq!(lap.lap_time_s.to_bits(), cold.lap_time_s.to_bits());
}

/// Warm against cold after setup changes, small (one step of the front
/// bar, the trainer's `]`) and large (springs, bars, camber, pressures and
/// the brake bias moved far), on every shipped car and track.
///
/// The warm start seeds only the unimodal searches (each axle's capacity
/// peak, found to a 1e-4 relative slip-angle step with the force to
/// ~1e-11, and the channels' slip solves, to 1e-7 of the peak slip angle);
/// the cold lap's edges and cornering speeds then start from the same
/// neighbouring-station chain and stop on their own tolerances (edges
/// 1e-6 m/s^2, cornering speed 1e-7 of the top speed, ~1e-5 m/s). Bounds:
/// - lap time 1e-9 relative (the lead's figure);
/// - speed 1e-5 m/s (the cornering speed's tolerance at ~100 m/s);
/// - acceleration `2 v dv / ds` = 2 * 100 * 1e-5 / 5 = 4e-4 m/s^2 (the
///   secant acceleration moves with either end's speed);
/// - loads, utilisation, pedals 1e-5 (relative, `2 dv / v` at 2 m/s);
/// - slip and steer angles 0.07 deg: at a station at its limit the axle
///   works at the peak of its curve, where `dF/dalpha = 0` and a relative
///   force change `e` moves the slip angle by `alpha_peak sqrt(2 e)`
///   (`e` = 1e-5 above, peak slip angles up to ~15 deg: 0.067 deg);
/// - no station's limit label changes, but for front/rear swaps of the
///   cornering search's axle (see `diff`), counted in the output.
#[test]
fn warm_laps_agree_with_cold_laps() {
    let small: &[(&str, f64, f64)] = &[("setup.arb_front_nm_per_deg", 1.1, 0.0)];
    let large: &[(&str, f64, f64)] = &[
        ("setup.spring_front_n_per_mm", 1.6, 0.0),
        ("setup.arb_rear_nm_per_deg", 0.5, 0.0),
        ("setup.camber_front_deg", 0.6, 0.0),
        ("setup.tyre_pressure_rear_bar", 1.0, 0.2),
        ("setup.brake_bias_front", 1.0, -0.06),
    ];
    let opts = SimOptions::default();
    let mut worst = 0.0f64;
    for t in tracks() {
        let course = Course::new(&t, opts.step_m).unwrap();
        for (name, spec) in cars() {
            let base = Simulator::new(&spec.build().unwrap(), SolveMode::Exact);
            let (_, warm) = base.run_course(&course, None).unwrap();
            for (what, ch) in [("small", small), ("large", large)] {
                let Some(s) = changed(&spec, ch) else {
                    continue;
                };
                let sim = Simulator::new(&s.build().unwrap(), SolveMode::Exact);
                let (cold, _) = sim.run_course(&course, None).unwrap();
                let (hot, _) = sim.run_course(&course, Some(&warm)).unwrap();
                let d = diff(&cold, &hot);
                println!(
                    "{name} {} {what}: lap {:.1e} v {:.1e} ax {:.1e} slip {:.1e} deg load {:.1e} util {:.1e} pedal {:.1e} limits {}",
                    t.name, d.lap_rel, d.v, d.ax, d.slip_deg, d.load_rel, d.util, d.pedal, d.limits
                );
                worst = worst.max(d.lap_rel);
                let at = format!("{name} {} {what}", t.name);
                assert!(d.lap_rel <= 1e-9, "{at}: lap {:e}", d.lap_rel);
                assert!(d.v <= 1e-5, "{at}: speed {:e} m/s", d.v);
                assert!(d.ax <= 4e-4, "{at}: ax {:e} m/s^2", d.ax);
                assert!(
                    d.load_rel <= 1e-5 && d.util <= 1e-5 && d.pedal <= 1e-5,
                    "{at}"
                );
                assert!(d.slip_deg <= 0.07, "{at}: slip {:e} deg", d.slip_deg);
            }
        }
    }
    println!("worst lap time difference {worst:.1e} relative");
}
