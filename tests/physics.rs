//! Physics of the vehicle model and the lap solver against closed forms.

use apex::G_MPS2;
use apex::car::{CarSpec, tyre::magic_formula, tyre::magic_formula_peak_slip};
use apex::sim::{Limit, SimOptions, SolveMode, simulate};
use apex::track::Track;
use apex::vehicle::{Conditions, VehicleModel};

/// The default GT3 with overrides.
fn car_with(sets: &[&str]) -> apex::car::Car {
    let mut spec = CarSpec::default_car();
    for s in sets {
        spec.set_assignment(s).unwrap();
    }
    spec.build().unwrap()
}

/// A car whose grip is exactly `mu * Fz` at any load and camber, with no
/// aero, no rolling resistance, no rotating mass and an open differential:
/// the point-mass closed forms must hold for it.
const IDEAL: &[&str] = &[
    "aero.downforce_area_m2=0.0",
    "aero.drag_area_m2=0.0",
    "tyre.load_sensitivity_per_n=0.0",
    "tyre.rear.load_sensitivity_per_n=0.0",
    "tyre.cornering_stiffness_per_rad=[30.0, 0.0]",
    "tyre.rear.cornering_stiffness_per_rad=[30.0, 0.0]",
    "tyre.camber_sensitivity_per_deg2=0.0",
    "tyre.camber_sensitivity_x_per_deg2=0.0",
    "tyre.rolling_resistance=0.0",
    "powertrain.differential=\"open\"",
    "powertrain.rotating_mass_factor=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
];

#[test]
fn magic_formula_known_points() {
    // D = 2500 N, C = 1.6, BCD = 30000 N/rad, E = 0 -> B = 7.5.
    let (d, c) = (2500.0, 1.6);
    let b = 30000.0 / (c * d);
    let f = magic_formula(0.1, b, c, d, 0.0);
    assert!((f - 2142.7).abs() < 0.05, "F(0.1) = {f}");
    let peak = magic_formula_peak_slip(b, c, 0.0);
    assert!((peak - 0.1995).abs() < 5e-5, "peak slip = {peak}");
    assert!((magic_formula(peak, b, c, d, 0.0) - 2500.0).abs() < 1e-6);
    // The slope at the origin is the cornering stiffness BCD.
    let slope = magic_formula(1e-7, b, c, d, 0.0) / 1e-7;
    assert!((slope - 30000.0).abs() < 0.1, "slope {slope}");
    // With E != 0 the peak is still where dF/dx = 0.
    let e = 0.5;
    let pe = magic_formula_peak_slip(b, c, e);
    let h = 1e-5;
    let left = magic_formula(pe - h, b, c, d, e);
    let right = magic_formula(pe + h, b, c, d, e);
    let mid = magic_formula(pe, b, c, d, e);
    assert!(mid >= left && mid >= right && (mid - d).abs() < 1e-6);
}

#[test]
fn skidpad_speed_is_sqrt_mu_g_r() {
    let car = car_with(IDEAL);
    let mu = car.tyre_front.mu_y;
    for &r in &[15.0, 50.0, 150.0] {
        let lap = simulate(
            &car,
            &Track::circle(r, 1.0),
            &SimOptions {
                step_m: 1.0,
                mode: SolveMode::Exact,
            },
        )
        .unwrap();
        let expect = (mu * G_MPS2 * r).sqrt();
        for s in &lap.samples {
            assert!(
                (s.v_mps - expect).abs() / expect < 2e-3,
                "R={r}: v={} expected {expect}",
                s.v_mps
            );
        }
        let t_expect = 2.0 * std::f64::consts::PI * r / expect;
        assert!((lap.lap_time_s - t_expect).abs() / t_expect < 2e-3);
        // Envelope mode agrees.
        let lap_e = simulate(
            &car,
            &Track::circle(r, 1.0),
            &SimOptions {
                step_m: 1.0,
                mode: SolveMode::Envelope,
            },
        )
        .unwrap();
        assert!(
            (lap_e.lap_time_s - t_expect).abs() / t_expect < 3e-3,
            "envelope {} vs {t_expect}",
            lap_e.lap_time_s
        );
    }
}

#[test]
fn skidpad_with_downforce_matches_closed_form() {
    // m v^2/R = mu (m g + k v^2)  =>  v^2 = mu m g / (m/R - mu k), k = rho ClA / 2.
    // Aero balance equal to the weight split keeps both axles equally loaded.
    let mut sets: Vec<&str> = IDEAL
        .iter()
        .copied()
        .filter(|s| !s.starts_with("aero.downforce"))
        .collect();
    sets.push("aero.downforce_area_m2=2.4");
    sets.push("aero.front_downforce_fraction=0.46");
    let car = car_with(&sets);
    let mu = car.tyre_front.mu_y;
    let m = car.mass.total_kg;
    let k = 0.5 * car.aero.air_density_kg_m3 * car.aero.downforce_area_m2;
    for &r in &[40.0, 120.0] {
        let v2 = mu * m * G_MPS2 / (m / r - mu * k);
        let expect = v2.sqrt();
        let lap = simulate(
            &car,
            &Track::circle(r, 2.0),
            &SimOptions {
                step_m: 2.0,
                mode: SolveMode::Exact,
            },
        )
        .unwrap();
        let v = lap.samples[10].v_mps;
        assert!(
            (v - expect).abs() / expect < 2e-3,
            "R={r}: v={v} expected {expect}"
        );
        // More than without downforce.
        assert!(v > (mu * G_MPS2 * r).sqrt() * 1.03);
    }
}

#[test]
fn braking_distance_is_v2_over_2_mu_g() {
    // Ideal brake distribution: the whole car decelerates at mu_x g.
    let mut spec = CarSpec::default_car();
    for s in IDEAL {
        spec.set_assignment(s).unwrap();
    }
    spec.doc
        .get_mut("setup")
        .unwrap()
        .as_table_mut()
        .unwrap()
        .remove("brake_bias_front");
    let car = spec.build().unwrap();
    assert!(car.setup.brake_bias_front.is_none());
    let model = VehicleModel::new(&car);
    let mu_x = car.tyre_front.mu_x;
    let (a, _) = model.max_decel_tyres(40.0, 0.0, &Conditions::flat(0.0));
    assert!(
        (a + mu_x * G_MPS2).abs() < 1e-2,
        "decel {a} vs {}",
        -mu_x * G_MPS2
    );

    // In a lap: a 600 m straight into a 10 m radius hairpin (open course).
    let ds = 0.5;
    let mut k = vec![0.0; (600.0 / ds) as usize];
    k.extend(vec![0.1; (30.0 / ds) as usize]);
    let mut track = Track::from_curvature("brake test", false, ds, &k);
    track.start_speed_mps = 0.0;
    let lap = simulate(
        &car,
        &track,
        &SimOptions {
            step_m: ds,
            mode: SolveMode::Exact,
        },
    )
    .unwrap();
    let peak = lap
        .samples
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.v_mps.total_cmp(&b.1.v_mps))
        .unwrap()
        .0;
    let v_peak = lap.samples[peak].v_mps;
    let corner_start = lap
        .samples
        .iter()
        .position(|s| s.curvature_per_m > 0.05)
        .unwrap();
    let v_c = lap.samples[corner_start].v_mps;
    let dist = lap.samples[corner_start].s_m - lap.samples[peak].s_m;
    let expect = (v_peak * v_peak - v_c * v_c) / (2.0 * mu_x * G_MPS2);
    assert!(
        (dist - expect).abs() < 1.0 + 0.01 * expect,
        "braking distance {dist} m, expected {expect} m"
    );
    assert!(lap.samples[peak + 2].brake > 0.9, "braking at the limit");
}

#[test]
fn drag_limited_top_speed() {
    // A constant-power engine: v_top solves P eta = 0.5 rho CdA v^3 (no rolling resistance).
    let power_w = 300_000.0;
    let curve: Vec<String> = (0..200)
        .map(|i| {
            let rpm = 1000.0 + i as f64 * 50.0;
            format!(
                "[{rpm:.1}, {:.4}]",
                power_w / (rpm * 2.0 * std::f64::consts::PI / 60.0)
            )
        })
        .collect();
    let curve_set = format!("powertrain.torque_curve_rpm_nm=[{}]", curve.join(", "));
    let mut sets: Vec<String> = IDEAL
        .iter()
        .filter(|s| !s.starts_with("aero.drag"))
        .map(|s| s.to_string())
        .collect();
    sets.push("aero.drag_area_m2=0.8".into());
    sets.push(curve_set);
    sets.push("powertrain.shift_rpm=10900.0".into());
    sets.push("powertrain.gear_ratios=[3.0, 2.2, 1.7, 1.38, 1.15, 0.75]".into());
    let refs: Vec<&str> = sets.iter().map(|s| s.as_str()).collect();
    let car = car_with(&refs);
    let eta = car.powertrain.efficiency;
    let expect = (2.0 * power_w * eta / (car.aero.air_density_kg_m3 * 0.8)).powf(1.0 / 3.0);
    let model = VehicleModel::new(&car);
    let v_top = model.top_speed_mps(&Conditions::flat(0.0));
    assert!(
        v_top < model.gearing_top_speed_mps,
        "drag limited, not rev limited"
    );
    assert!(
        (v_top - expect).abs() / expect < 5e-3,
        "top speed {v_top} vs {expect}"
    );
    // A long straight reaches it (within 1 %) and never exceeds it.
    let lap = simulate(
        &car,
        &Track::straight(8000.0, 10.0),
        &SimOptions {
            step_m: 10.0,
            mode: SolveMode::Envelope,
        },
    )
    .unwrap();
    let vmax = lap.top_speed_mps();
    assert!(
        vmax <= expect * 1.005 && vmax > expect * 0.99,
        "lap top speed {vmax} vs {expect}"
    );
}

#[test]
fn wheel_loads_sum_to_weight_plus_downforce_and_never_go_negative() {
    let car = car_with(&["mass.cg_height_m=1.2"]); // tall: inside wheels lift
    let model = VehicleModel::new(&car);
    let w = car.mass.total_kg * G_MPS2;
    for &(v, ax, ay) in &[
        (20.0, 0.0, 0.0),
        (50.0, -12.0, 8.0),
        (30.0, 5.0, 15.0),
        (60.0, 0.0, 25.0),
    ] {
        let st = model.evaluate(v, ax, ay, &Conditions::flat(ay / (v * v)));
        let loads = VehicleModel::wheel_loads(&st, ay);
        let sum: f64 = loads.iter().sum();
        let expect = w + model.downforce_n(v);
        assert!(
            (sum - expect).abs() < 1e-6 * expect,
            "sum {sum} vs {expect}"
        );
        assert!(
            loads.iter().all(|&l| l >= 0.0 && l.is_finite()),
            "{loads:?}"
        );
    }
    // At 25 m/s^2 with a 1.2 m CG both inner wheels are off the ground.
    let st = model.evaluate(60.0, 0.0, 25.0, &Conditions::flat(25.0 / 3600.0));
    assert_eq!(st.front.fz[0], 0.0);
    assert_eq!(st.rear.fz[0], 0.0);
}

#[test]
fn longitudinal_and_lateral_transfer_formulas() {
    let car = car_with(&["aero.downforce_area_m2=0.0"]);
    let model = VehicleModel::new(&car);
    let m = car.mass.total_kg;
    let l = car.geometry.wheelbase_m;
    let h = car.mass.cg_height_m;
    // Longitudinal: m ax h / L moves from front to rear.
    let (f0, r0, _) = model.loads(30.0, 0.0, 0.0, G_MPS2);
    let (f1, r1, _) = model.loads(30.0, 8.0, 0.0, G_MPS2);
    let dx = m * 8.0 * h / l;
    assert!(((f0[0] + f0[1]) - (f1[0] + f1[1]) - dx).abs() < 1e-6);
    assert!(((r1[0] + r1[1]) - (r0[0] + r0[1]) - dx).abs() < 1e-6);
    // Lateral: dW_f/ay = (m/t_f)(H K_f/(K_f+K_r) + (b/L) z_f).
    let (kf, kr) = car.roll_stiffness_nm_per_rad();
    let (a, b) = (car.a_m(), car.b_m());
    let zf = car.suspension.roll_centre_front_m;
    let zr = car.suspension.roll_centre_rear_m;
    let hh = h - (zf + (zr - zf) * a / l);
    let ay = 10.0;
    let dwf = m / car.geometry.track_front_m * (hh * kf / (kf + kr) + b / l * zf) * ay;
    let dwr = m / car.geometry.track_rear_m * (hh * kr / (kf + kr) + a / l * zr) * ay;
    let (f, r, _) = model.loads(30.0, 0.0, ay, G_MPS2);
    assert!(
        ((f[1] - f[0]) / 2.0 - dwf).abs() < 1e-6,
        "front transfer {} vs {dwf}",
        (f[1] - f[0]) / 2.0
    );
    assert!(((r[1] - r[0]) / 2.0 - dwr).abs() < 1e-6);
    // Independent of the split: the two axles' transfers carry the whole
    // overturning moment, dW_f t_f + dW_r t_r = m ay h (moment balance about
    // the ground), for any roll stiffness and roll-centre heights.
    for sets in [
        &["setup.arb_front_nm_per_deg=3000"][..],
        &[
            "suspension.roll_centre_rear_m=0.2",
            "setup.spring_rear_n_per_mm=400",
        ][..],
    ] {
        let car = car_with(sets);
        let model = VehicleModel::new(&car);
        let (f, r, _) = model.loads(30.0, 0.0, ay, G_MPS2);
        let moment = (f[1] - f[0]) / 2.0 * car.geometry.track_front_m
            + (r[1] - r[0]) / 2.0 * car.geometry.track_rear_m;
        let expect = car.mass.total_kg * ay * car.mass.cg_height_m;
        assert!(
            (moment - expect).abs() < 1e-6 * expect,
            "{sets:?}: {moment} vs {expect}"
        );
    }
}

#[test]
fn exact_and_envelope_modes_agree() {
    let spec = CarSpec::default_car();
    let car = spec.build().unwrap();
    let track = apex::track::default_track();
    let e = simulate(
        &car,
        &track,
        &SimOptions {
            step_m: 5.0,
            mode: SolveMode::Envelope,
        },
    )
    .unwrap();
    let x = simulate(
        &car,
        &track,
        &SimOptions {
            step_m: 5.0,
            mode: SolveMode::Exact,
        },
    )
    .unwrap();
    let rel = (e.lap_time_s - x.lap_time_s).abs() / x.lap_time_s;
    assert!(
        rel < 2e-3,
        "envelope {} s vs exact {} s",
        e.lap_time_s,
        x.lap_time_s
    );
    // Station speeds agree within 1.5 %.
    for (a, b) in e.samples.iter().zip(&x.samples) {
        assert!(
            (a.v_mps - b.v_mps).abs() <= 0.015 * b.v_mps + 0.05,
            "at {} m: {} vs {}",
            a.s_m,
            a.v_mps,
            b.v_mps
        );
    }
}

#[test]
fn combined_accelerations_stay_inside_the_envelope() {
    let car = CarSpec::default_car().build().unwrap();
    let lap = simulate(&car, &apex::track::default_track(), &SimOptions::default()).unwrap();
    for s in &lap.samples {
        assert!(
            s.util_front <= 1.03 && s.util_rear <= 1.03,
            "at {} m: utilisation {} / {}",
            s.s_m,
            s.util_front,
            s.util_rear
        );
    }
    // Closed lap: periodic.
    let first = lap.samples.first().unwrap().v_mps;
    let last = lap.samples.last().unwrap().v_mps;
    assert!(
        (first - last).abs() < 0.05 * first.max(last),
        "start {first} vs finish {last}"
    );
}

fn lap_time(car: &apex::car::Car) -> f64 {
    simulate(car, &apex::track::default_track(), &SimOptions::default())
        .unwrap()
        .lap_time_s
}

#[test]
fn more_power_is_never_slower_and_more_grip_is_faster() {
    let base = car_with(&[]);
    let t0 = lap_time(&base);
    let strong = car_with(&[
        "powertrain.torque_curve_rpm_nm=[[3000.0, 504.0], [6000.0, 624.0], [8500.0, 564.0]]",
    ]);
    let t1 = lap_time(&strong);
    assert!(t1 < t0, "20 % more torque: {t1} vs {t0}");
    // 6 % more friction than the shipped tyre, both directions.
    let grippy = car_with(&[
        &format!("tyre.mu_y={}", base.tyre_front.mu_y * 1.06),
        &format!("tyre.mu_x={}", base.tyre_front.mu_x * 1.06),
        &format!("tyre.rear.mu_y={}", base.tyre_rear.mu_y * 1.06),
        &format!("tyre.rear.mu_x={}", base.tyre_rear.mu_x * 1.06),
    ]);
    let t2 = lap_time(&grippy);
    assert!(t2 < t0 - 0.3, "more grip: {t2} vs {t0}");
    let heavy = car_with(&["mass.total_kg=1500.0"]);
    assert!(lap_time(&heavy) > t0);
}

#[test]
fn stiffer_front_bar_moves_mid_corner_balance_to_understeer() {
    let track = apex::track::default_track();
    let bal = |arb: f64| {
        let car = car_with(&[&format!("setup.arb_front_nm_per_deg={arb}")]);
        simulate(&car, &track, &SimOptions::default())
            .unwrap()
            .balance_deg()
            .mid
    };
    let soft = bal(500.0);
    let mid = bal(1500.0);
    let stiff = bal(4000.0);
    assert!(
        soft < mid && mid < stiff,
        "mid balance {soft} < {mid} < {stiff}"
    );
}

#[test]
fn rearward_brake_bias_makes_the_rear_saturate_first() {
    let track = apex::track::default_track();
    let counts = |bias: f64| {
        let car = car_with(&[&format!("setup.brake_bias_front={bias}")]);
        let lap = simulate(&car, &track, &SimOptions::default()).unwrap();
        // Straight-line braking only: when trail-braking into a clothoid
        // the rear also carries lateral force and may saturate first.
        let straight = |s: &&apex::sim::Sample| {
            s.curvature_per_m.abs() < apex::sim::lap::CORNER_CURVATURE_PER_M
        };
        let f = lap
            .samples
            .iter()
            .filter(straight)
            .filter(|s| s.limit == Limit::BrakingFront)
            .count();
        let r = lap
            .samples
            .iter()
            .filter(straight)
            .filter(|s| s.limit == Limit::BrakingRear)
            .count();
        (f, r, lap.lap_time_s)
    };
    let (f_fwd, r_fwd, _) = counts(0.70);
    let (f_rwd, r_rwd, _) = counts(0.40);
    assert!(
        f_fwd > 0 && r_fwd == 0,
        "forward bias: front saturates ({f_fwd} front, {r_fwd} rear)"
    );
    assert!(
        r_rwd > 0 && f_rwd == 0,
        "rearward bias: rear saturates ({f_rwd} front, {r_rwd} rear)"
    );
}

#[test]
fn locked_differential_adds_understeer_in_slow_corners() {
    let track = Track::circle(15.0, 1.0);
    let bal = |diff: &str| {
        let car = car_with(&[&format!("powertrain.differential=\"{diff}\"")]);
        simulate(
            &car,
            &track,
            &SimOptions {
                step_m: 1.0,
                mode: SolveMode::Envelope,
            },
        )
        .unwrap()
        .samples[5]
            .balance_deg()
    };
    assert!(bal("locked") > bal("lsd") && bal("lsd") > bal("open"));
}

#[test]
fn open_differential_is_limited_by_the_inside_tyre() {
    let ay = 12.0;
    let v = 25.0;
    let cond = Conditions::flat(ay / (v * v));
    let traction = |diff: &str| {
        let car = car_with(&[&format!("powertrain.differential=\"{diff}\"")]);
        VehicleModel::new(&car).max_accel_tyres(v, ay, &cond).0
    };
    let (open, lsd, locked) = (traction("open"), traction("lsd"), traction("locked"));
    assert!(
        open < lsd && lsd < locked,
        "traction open {open} < lsd {lsd} < locked {locked}"
    );
    // The open axle gives each tyre the same force: the inner tyre's limit
    // sets it, so the axle's drive force is at most twice the inner tyre's peak.
    let car = car_with(&["powertrain.differential=\"open\""]);
    let model = VehicleModel::new(&car);
    let st = model.evaluate(v, open, ay, &cond);
    assert!((st.rear.fx[0] - st.rear.fx[1]).abs() < 1e-6);
    assert!(st.rear.fx[0] <= st.rear.fx_max[0] * (1.0 + 1e-6));
}

#[test]
fn grade_and_banking_change_the_limits() {
    let car = car_with(&[]);
    let track_with = |grade: f64, bank: f64| {
        let mut t = Track::circle(60.0, 2.0);
        for s in &mut t.stations {
            s.grade = grade;
            s.banking_rad = bank;
        }
        t
    };
    let v = |t: &Track, mode| {
        simulate(&car, t, &SimOptions { step_m: 2.0, mode })
            .unwrap()
            .samples[3]
            .v_mps
    };
    for mode in [SolveMode::Exact, SolveMode::Envelope] {
        let flat = v(&track_with(0.0, 0.0), mode);
        let banked = v(&track_with(0.0, 10f64.to_radians()), mode);
        let adverse = v(&track_with(0.0, -10f64.to_radians()), mode);
        assert!(
            banked > flat * 1.03 && adverse < flat * 0.97,
            "{mode:?}: banked {banked}, flat {flat}, adverse {adverse}"
        );
    }
    // Uphill the car accelerates less: a climb costs time on a straight.
    let mut up = Track::straight(1000.0, 5.0);
    for s in &mut up.stations {
        s.grade = 0.08;
    }
    let flat = simulate(&car, &Track::straight(1000.0, 5.0), &SimOptions::default()).unwrap();
    let climb = simulate(&car, &up, &SimOptions::default()).unwrap();
    assert!(climb.lap_time_s > flat.lap_time_s * 1.02);
}

#[test]
fn camber_and_pressure_have_an_optimum() {
    let track = apex::track::default_track();
    let t = |sets: &[&str]| {
        simulate(&car_with(sets), &track, &SimOptions::default())
            .unwrap()
            .lap_time_s
    };
    let camber: Vec<f64> = [0.0, -1.5, -3.0, -4.5, -7.0]
        .iter()
        .map(|c| t(&[&format!("setup.camber_front_deg={c}")]))
        .collect();
    let best = camber.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(
        camber[0] > best && camber[4] > best,
        "interior optimum: {camber:?}"
    );
    let base = t(&[]);
    assert!(
        t(&[
            "setup.tyre_pressure_front_bar=2.6",
            "setup.tyre_pressure_rear_bar=2.6"
        ]) > base + 0.2
    );
    assert!(
        t(&[
            "setup.tyre_pressure_front_bar=1.2",
            "setup.tyre_pressure_rear_bar=1.2"
        ]) > base + 0.2
    );
}

#[test]
fn open_course_starts_from_rest() {
    let car = car_with(&[]);
    let lap = simulate(
        &car,
        &Track::straight(75.0, 0.5),
        &SimOptions {
            step_m: 0.5,
            mode: SolveMode::Exact,
        },
    )
    .unwrap();
    assert_eq!(lap.samples[0].v_mps, 0.0);
    // Faster than nothing, slower than a grip-only launch at mu_x g with all
    // the weight on the driven wheels: t >= sqrt(2 d / (mu_x g)).
    let bound = (2.0 * 75.0 / (car.tyre_rear.mu_x * G_MPS2)).sqrt();
    assert!(
        lap.lap_time_s > bound && lap.lap_time_s < 6.0,
        "75 m in {} s (bound {bound})",
        lap.lap_time_s
    );
    // Speeds increase monotonically on a straight from rest.
    assert!(lap.samples.windows(2).all(|w| w[1].v_mps >= w[0].v_mps));
}

#[test]
fn the_active_limit_is_the_more_utilised_axle() {
    // The limit label and the utilisation channels come from the same
    // state, in both solver modes (the apex stations where the car is
    // already on the throttle are labelled by the cornering limit, so allow
    // a few). At a 2.5 m step: with the measured slicks' load sensitivity
    // the braking limit falls by more than 3 % over a 5 m segment at
    // 40 m/s (less downforce), and a station's acceleration is the
    // segment's finite difference, so at 5 m straight-line braking stations
    // sit up to 5 % below their own limit (88 % of labels within 3 % in
    // exact mode, 93 % at 2.5 m).
    let car = car_with(&[]);
    for mode in [SolveMode::Envelope, SolveMode::Exact] {
        let lap = simulate(
            &car,
            &apex::track::default_track(),
            &SimOptions { step_m: 2.5, mode },
        )
        .unwrap();
        let labelled: Vec<_> = lap
            .samples
            .iter()
            .filter(|s| {
                matches!(
                    s.limit,
                    Limit::Front | Limit::Rear | Limit::BrakingFront | Limit::BrakingRear
                )
            })
            .collect();
        let wrong = labelled
            .iter()
            .filter(|s| {
                (s.util_front >= s.util_rear)
                    != matches!(s.limit, Limit::Front | Limit::BrakingFront)
            })
            .count();
        // Enough tyre-limited stations for the shares below to mean
        // something (the GT3 spends most of the club lap on full power).
        assert!(
            labelled.len() >= 100,
            "{mode:?}: only {} tyre-limited stations",
            labelled.len()
        );
        assert!(
            wrong * 100 <= 2 * labelled.len(),
            "{mode:?}: {wrong} of {} labels name the less utilised axle",
            labelled.len()
        );
        // Tyre-limited stations are at their limit: the labelled axle is near 1.
        let near = labelled
            .iter()
            .filter(|s| {
                let u = if matches!(s.limit, Limit::Front | Limit::BrakingFront) {
                    s.util_front
                } else {
                    s.util_rear
                };
                (u - 1.0).abs() < 0.03
            })
            .count();
        assert!(
            near * 10 >= 9 * labelled.len(),
            "{mode:?}: only {near} of {} labelled axles at their limit",
            labelled.len()
        );
    }
}

/// On banked and high- or low-grip roads the envelope mode asks the full
/// model (the flat-road table scaled by grip and normal load ignores the
/// tyres' load sensitivity: it was 8.7 % high on 5 deg of banking, 18 %
/// at grip 1.38), so both modes give the same lap there; on the flat road
/// of unit grip they differ only by the table's interpolation.
#[test]
fn envelope_mode_matches_the_full_model_on_banked_and_grip_arcs() {
    let arc = |grip: f64, bank: f64| {
        let text = format!(
            "name = \"arc\"\nclosed = false\nwidth_m = 12.0\n\
             [[segment]]\ntype = \"straight\"\nlength_m = 200.0\n\
             [[segment]]\ntype = \"arc\"\nradius_m = 133.0\nangle_deg = 120.0\n\
             direction = \"left\"\nbanking_deg = {bank}\ngrip_factor = {grip}\n\
             [[segment]]\ntype = \"straight\"\nlength_m = 200.0\n"
        );
        apex::track::from_text("arc.toml", &text, &apex::track::LoadOptions::default()).unwrap()
    };
    let max_ay = |lap: &apex::sim::Lap| {
        lap.samples
            .iter()
            .map(|p| p.ay_mps2.abs())
            .fold(0.0, f64::max)
    };
    for name in ["gt3", "single-seater", "roadster"] {
        let car = CarSpec::embedded(name).unwrap().build().unwrap();
        for (grip, bank) in [
            (1.0, 5.0),
            (1.0, -5.0),
            (1.1, 0.0),
            (1.38, -5.0),
            (0.7, 3.0),
        ] {
            let track = arc(grip, bank);
            let run = |mode| simulate(&car, &track, &SimOptions { step_m: 5.0, mode }).unwrap();
            let (e, x) = (run(SolveMode::Envelope), run(SolveMode::Exact));
            let rel = (e.lap_time_s - x.lap_time_s).abs() / x.lap_time_s;
            let ay = (max_ay(&e) - max_ay(&x)).abs() / max_ay(&x);
            // The straights are table stations, the arc full-model ones;
            // what is left is the table's interpolation on the straights
            // and at the arc's ends (measured: below 1e-4 of the lap).
            assert!(
                rel < 1e-3 && ay < 2e-3,
                "{name}, grip {grip}, banking {bank} deg: envelope {} s / {:.3} m/s^2, \
                 full model {} s / {:.3} m/s^2",
                e.lap_time_s,
                max_ay(&e),
                x.lap_time_s,
                max_ay(&x)
            );
        }
    }
}
