//! The lap solver of issue 8: ideal braking, bends shorter than the step,
//! and a step-independent solution for the lightest valid car.

use apex::car::{CarSpec, EMBEDDED_CARS};
use apex::sim::{SimOptions, simulate};
use apex::track::Track;
use apex::vehicle::{Conditions, VehicleModel};

/// Ideal braking (no fixed bias) decelerates at least as hard as every
/// fixed bias from 0.30 to 0.85 at the same state, on every shipped car,
/// straight and in a turn (trail braking, where the lateral load each
/// axle carries moves the ideal split away from the pure-braking one).
/// Tolerance: the braking edge is found to 1e-6 m/s^2 (limits.rs).
#[test]
fn ideal_braking_is_never_beaten_by_a_fixed_bias() {
    for (name, _) in EMBEDDED_CARS {
        let car = CarSpec::embedded(name).unwrap().build().unwrap();
        let mut ideal = VehicleModel::new(&car);
        ideal.brake_bias_front = None;
        for (v, ay_frac) in [(20.0, 0.0), (40.0, 0.0), (30.0, 0.5), (50.0, 0.7)] {
            let cond = Conditions::flat(0.0);
            let ay = ay_frac * ideal.max_lateral(v, &cond).0;
            let (a_ideal, _) = ideal.max_decel_tyres(v, ay, &cond);
            let mut best_fixed = f64::INFINITY;
            for k in 0..=11 {
                let bias = 0.30 + 0.05 * k as f64;
                let mut fixed = ideal.clone();
                fixed.brake_bias_front = Some(bias);
                let (a, _) = fixed.max_decel_tyres(v, ay, &cond);
                assert!(
                    a_ideal <= a + 1e-5,
                    "{name} v {v} ay {ay:.2}: ideal {a_ideal:.5} vs bias {bias:.2} {a:.5} m/s^2"
                );
                best_fixed = best_fixed.min(a);
            }
            // The sweep's best bias comes close to ideal (within the
            // sweep's 0.05 resolution): the comparison is not vacuous.
            assert!(
                best_fixed - a_ideal < 0.05 * a_ideal.abs(),
                "{name} v {v}: best fixed {best_fixed:.3} vs ideal {a_ideal:.3}"
            );
        }
    }
}

/// A 90 degree bend of 1 m radius between two 150 m straights, drawn at
/// 0.05 m: at every step from 0.2 m to 5 m the lap has a cornering
/// station (lateral g well above zero: the bend is not lost between two
/// stations), is slower than the same straights without the bend, and
/// converges with the step.
#[test]
fn a_bend_shorter_than_the_step_is_seen_at_every_step() {
    let ds = 0.05;
    let arc = std::f64::consts::FRAC_PI_2 * 1.0;
    let mut k = vec![0.0; (150.0 / ds) as usize];
    k.extend(std::iter::repeat_n(1.0, (arc / ds).round() as usize));
    k.extend(std::iter::repeat_n(0.0, (150.0 / ds) as usize));
    let bend = Track::from_curvature("1 m bend", false, ds, &k);
    let straight = Track::from_curvature("straight", false, ds, &vec![0.0; k.len()]);
    let car = CarSpec::default_car().build().unwrap();
    let mut times = Vec::new();
    for step in [0.2, 0.5, 1.0, 2.0, 5.0] {
        let opts = SimOptions {
            step_m: step,
            ..SimOptions::default()
        };
        let lap = simulate(&car, &bend, &opts).unwrap();
        let free = simulate(&car, &straight, &opts).unwrap();
        let max_g = lap
            .samples
            .iter()
            .map(|s| s.ay_mps2.abs() / apex::G_MPS2)
            .fold(0.0, f64::max);
        assert!(max_g > 0.5, "step {step}: max lateral {max_g:.2} g");
        assert!(
            lap.lap_time_s > free.lap_time_s + 1.0,
            "step {step}: {:.3} s with the bend, {:.3} s without",
            lap.lap_time_s,
            free.lap_time_s
        );
        times.push((step, lap.lap_time_s, max_g));
    }
    println!("step, lap time, max lateral g: {times:?}");
    // The lap converges with the step: 5 m within 3 % of 0.2 m (1.5 % as
    // measured; the old point-sampled curvature lost the bend, 28 % off).
    let t02 = times[0].1;
    for &(step, t, _) in &times[1..] {
        assert!(
            (t - t02).abs() < 0.03 * t02,
            "step {step}: {t:.3} vs {t02:.3} s"
        );
    }
}

/// The lightest car the schema allows (the GT3's aero and tyres on
/// `MIN_MASS_KG`) gets the same lap at 0.2, 1 and 5 m steps within 1 %:
/// its acceleration depends so strongly on speed that a plain explicit
/// step oscillates (issue 8, item 4); the sub-steps keep it stable.
#[test]
fn the_lightest_car_laps_alike_at_every_step() {
    let mut spec = CarSpec::default_car();
    spec.set("mass.total_kg", apex::car::MIN_MASS_KG.into())
        .unwrap();
    let car = spec.build().unwrap();
    let track = apex::track::embedded("club").unwrap();
    let lap = |step: f64| {
        simulate(
            &car,
            &track,
            &SimOptions {
                step_m: step,
                ..SimOptions::default()
            },
        )
        .unwrap()
        .lap_time_s
    };
    let (t02, t1, t5) = (lap(0.2), lap(1.0), lap(5.0));
    println!(
        "{} kg: {t02:.3} / {t1:.3} / {t5:.3} s at 0.2 / 1 / 5 m",
        apex::car::MIN_MASS_KG
    );
    for t in [t1, t5] {
        assert!((t - t02).abs() < 0.01 * t02, "{t02:.3} vs {t:.3} s");
    }
}

/// The speed-profile lap (`Simulator::run_profile`, what the racing line's
/// minimum-time search drives) is the full lap without the tyre state: the
/// same passes, so the same lap time and speeds to the last bit, and the
/// same kind of limit at every station (which axle may differ: the full
/// lap reads it from the station's more utilised axle, the profile from the
/// passes' searches). Every shipped car on every shipped track.
#[test]
fn the_speed_profile_lap_is_the_full_lap_without_tyre_state() {
    use apex::sim::{Limit, Simulator, SolveMode};
    let kind = |l: Limit| match l {
        Limit::Front | Limit::Rear => "axle",
        Limit::Braking | Limit::BrakingFront | Limit::BrakingRear => "braking",
        other => other.as_str(),
    };
    for (name, _) in EMBEDDED_CARS {
        let car = CarSpec::embedded(name).unwrap().build().unwrap();
        let sim = Simulator::new(&car, SolveMode::Exact);
        for track_name in ["club", "skidpad", "acceleration", "autocross"] {
            let track = apex::track::embedded(track_name).unwrap();
            let full = sim.run(&track, 5.0).unwrap();
            let prof = sim.run_profile(&track, 5.0).unwrap();
            assert_eq!(full.lap_time_s, prof.lap_time_s, "{name} {track_name}");
            assert_eq!(full.samples.len(), prof.samples.len());
            for (a, b) in full.samples.iter().zip(&prof.samples) {
                assert_eq!(a.v_mps, b.v_mps, "{name} {track_name} {} m", a.s_m);
                assert_eq!(a.ax_mps2, b.ax_mps2);
                assert_eq!(a.gear, b.gear);
                assert_eq!(
                    kind(a.limit),
                    kind(b.limit),
                    "{name} {track_name} at {:.0} m",
                    a.s_m
                );
                assert!(b.alpha_f_deg.is_nan() && b.load_n[0].is_nan());
            }
        }
    }
}

/// A steady circle entered at its coasting limit is driven at one steady
/// speed (issue 8, item 4): on the FS skidpad (two circles of 9.125 m) every
/// shipped car, at 5 m and 1 m steps, holds the same speed at every station
/// of a circle from 10 m after the crossing on, within 1e-3 m/s, with no
/// brake and an even throttle (the drag's share), and that speed is the
/// 0.25 m step's. Before the fix the 5 m step alternated between coasting at
/// the limit and throttle below it (12.537 / 12.441 m/s on the
/// single-seater, brake 1.000 every other station). The tolerance is 1/100
/// of that saw-tooth and 20 times the step-to-step settling after the entry
/// (6e-5 m/s at 5 m on the single-seater).
#[test]
fn a_steady_circle_entered_at_its_limit_is_driven_steadily() {
    let track = apex::track::embedded("skidpad").unwrap();
    let kappa = 1.0 / 9.125;
    for (name, _) in EMBEDDED_CARS {
        let car = CarSpec::embedded(name).unwrap().build().unwrap();
        let steady = |step: f64| {
            let lap = simulate(
                &car,
                &track,
                &SimOptions {
                    step_m: step,
                    ..SimOptions::default()
                },
            )
            .unwrap();
            // Stations on a circle at least 10 m past the crossing (at 0 m
            // and half a lap) and 10 m before the next.
            let half = 0.5 * lap.distance_m;
            lap.samples
                .iter()
                .filter(|s| {
                    let d = s.s_m % half;
                    d > 10.0 && d < half - 10.0 && (s.curvature_per_m.abs() - kappa).abs() < 1e-9
                })
                .map(|s| (s.v_mps, s.throttle, s.brake))
                .collect::<Vec<_>>()
        };
        let fine = steady(0.25);
        let v_fine = fine[fine.len() / 4].0;
        for step in [5.0, 1.0] {
            let st = steady(step);
            assert!(st.len() >= 10, "{name}: {} steady stations", st.len());
            let (lo, hi) = st.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), s| {
                (lo.min(s.0), hi.max(s.0))
            });
            let (tlo, thi) = st.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), s| {
                (lo.min(s.1), hi.max(s.1))
            });
            let brake = st.iter().map(|s| s.2).fold(0.0, f64::max);
            println!(
                "{name} at {step} m: {lo:.4}..{hi:.4} m/s (0.25 m: {v_fine:.4}), throttle {tlo:.4}..{thi:.4}, brake {brake:.4}"
            );
            assert!(hi - lo < 1e-3, "{name} at {step} m: {lo:.4}..{hi:.4} m/s");
            assert!(
                (lo - v_fine).abs() < 1e-3,
                "{name} at {step} m: {lo:.4} vs {v_fine:.4} m/s at 0.25 m"
            );
            assert!(brake == 0.0, "{name} at {step} m: brake {brake}");
            assert!(
                tlo > 0.0 && thi - tlo < 0.005,
                "{name} at {step} m: throttle {tlo:.4}..{thi:.4}"
            );
        }
    }
}

/// The 5 m lap of the autocross (constant-radius corners entered at their
/// limit) is at least as close to the 0.25 m lap as it was before the
/// steady-corner fix, on every shipped car: the saw-tooth cost time at every
/// steady corner; holding the steady speed removes that part of the 5 m
/// error (the rest is the step's own discretisation). Before: the lap-time
/// error at 5 m [s] of the release before the fix (JSON lap times, 1 ms).
#[test]
fn the_5_m_autocross_is_no_further_from_the_fine_step_lap() {
    const BEFORE_S: &[(&str, f64)] = &[
        ("gt3.toml", 57.360 - 56.651),
        ("roadster.toml", 79.480 - 78.848),
        ("formula-student.toml", 59.235 - 58.598),
        ("single-seater.toml", 52.930 - 52.742),
    ];
    let track = apex::track::embedded("autocross").unwrap();
    for (name, _) in EMBEDDED_CARS {
        let car = CarSpec::embedded(name).unwrap().build().unwrap();
        let lap = |step: f64| {
            let opts = SimOptions {
                step_m: step,
                ..SimOptions::default()
            };
            simulate(&car, &track, &opts).unwrap().lap_time_s
        };
        let (t5, t_fine) = (lap(5.0), lap(0.25));
        let before = BEFORE_S
            .iter()
            .find(|b| b.0 == *name)
            .unwrap_or_else(|| panic!("no before figure for {name}"))
            .1;
        let err = t5 - t_fine;
        println!(
            "{name}: 5 m {t5:.3} s, 0.25 m {t_fine:.3} s: {err:+.3} s (before {before:+.3} s)"
        );
        // 1 ms: the before figures' rounding.
        assert!(
            err.abs() <= before + 1e-3,
            "{name}: {err:+.3} s vs {before:+.3} s before"
        );
    }
}

/// Every station's reported state is one its tyres can give: where the
/// braking limit at a station is weaker than at the next one (a station at
/// its cornering limit before a tighter bend, or braking while a bend
/// opens), the backward pass lowers the station's speed so that its own
/// limit reaches the next station's (`own_braking_limit`), instead of
/// reporting the secant braking beside a full lateral load (utilisation up
/// to 1.30 on the GT3's autocross and 1.21 on the Formula Student car's
/// before). Tolerance 2 %: the first station of a steady corner entered at
/// its coasting limit reports the step's mean acceleration, a little above
/// coasting (1.001-1.017 on the shipped cars at 5 m).
#[test]
fn no_station_asks_more_than_its_tyres_give() {
    let track = apex::track::embedded("autocross").unwrap();
    for (name, _) in EMBEDDED_CARS {
        let car = CarSpec::embedded(name).unwrap().build().unwrap();
        let lap = simulate(&car, &track, &SimOptions::default()).unwrap();
        let (i, u) = lap
            .samples
            .iter()
            .map(|s| s.util_front.max(s.util_rear))
            .enumerate()
            .fold((0, 0.0), |m, (i, u)| if u > m.1 { (i, u) } else { m });
        let s = &lap.samples[i];
        println!(
            "{name}: highest utilisation {u:.4} at {:.0} m ({:?})",
            s.s_m, s.limit
        );
        assert!(
            u <= 1.02,
            "{name}: utilisation {u:.4} at {:.0} m, {:.2} m/s, ax {:.2} ay {:.2} m/s^2 ({:?})",
            s.s_m,
            s.v_mps,
            s.ax_mps2,
            s.ay_mps2,
            s.limit
        );
    }
}
