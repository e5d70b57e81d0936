//! The time-domain models against closed forms (linear theory, energy,
//! the integrator's order) and against the physical directions the
//! handling literature states (load transfer, roll-stiffness split, brake
//! balance, ESP).

use apex::G_MPS2;
use apex::car::{Car, CarSpec};
use apex::dynamics::driver::PathDriver;
use apex::dynamics::manoeuvre::{Plan, Profile, SteerSource};
use apex::dynamics::simulate::{kinetic_energy, run_plan, run_plan_detailed};
use apex::dynamics::{
    Control, Integrator, Kind, Manoeuvre, ModelKind, ModelOptions, Outcome, Params, Run, TyreModel,
    simulate,
};
use apex::vehicle::{Conditions, steady};

const CARS: [&str; 4] = ["gt3", "roadster", "formula-student", "single-seater"];

fn car(name: &str, sets: &[&str]) -> Car {
    let mut spec = CarSpec::embedded(name).unwrap();
    for s in sets {
        spec.set_assignment(s).unwrap();
    }
    spec.build().unwrap()
}

fn options(model: ModelKind, tyres: TyreModel, load_transfer: bool) -> ModelOptions {
    ModelOptions {
        model,
        tyres,
        load_transfer,
        ..Default::default()
    }
}

fn linear_single_track() -> ModelOptions {
    options(ModelKind::SingleTrack, TyreModel::Linear, false)
}

fn step(p: &Params, kph: f64, steer_rad: Option<f64>) -> Run {
    let mut m = Manoeuvre::new(Kind::StepSteer, kph / 3.6);
    m.steer_rad = steer_rad;
    simulate(p, &m).unwrap()
}

#[test]
fn linear_single_track_reproduces_apex_steady_gain_and_steering_angle() {
    for name in CARS {
        let c = car(name, &[]);
        let p = Params::new(&c, linear_single_track());
        for kph in [60.0, 100.0, 140.0] {
            let run = step(&p, kph, None);
            assert_eq!(run.outcome, Outcome::Completed);
            let st = run.metrics.step.clone().unwrap();
            assert!(st.settled, "{name} {kph}: not settled");
            // apex steady's numbers, at the speed the run settled at.
            let v = run.samples.last().unwrap().vx_mps;
            let a = steady::analyse(&c, v, Some(4.0), None);
            let l = a.wheelbase_m;
            let k = a.understeer_gradient_rad_per_mps2;
            let gain = v / (l + k * v * v);
            let err = st.yaw_gain_per_s / gain - 1.0;
            assert!(err.abs() < 1e-3, "{name} {kph}: yaw gain off by {err:e}");
            // Steering wheel for 4 m/s^2: the linear run scales with steer.
            let sw =
                st.steer_road_deg * c.geometry.steering_ratio * 4.0 / st.steady_lateral_accel_mps2;
            let table = a
                .steer
                .iter()
                .find(|s| (s.speed_kph - v * 3.6).abs() < 1e-9)
                .unwrap()
                .steering_wheel_deg;
            let err = sw / table - 1.0;
            assert!(
                err.abs() < 1e-3,
                "{name} {kph}: steering wheel off by {err:e}"
            );
        }
    }
}

#[test]
fn yaw_mode_identified_from_the_step_response_matches_apex_steady() {
    for name in CARS {
        let c = car(name, &[]);
        let p = Params::new(&c, linear_single_track());
        let run = step(&p, 100.0, None);
        let st = run.metrics.step.unwrap();
        let a = steady::analyse(&c, 100.0 / 3.6, None, None);
        let (f, z) = (st.yaw_frequency_hz.unwrap(), st.yaw_damping.unwrap());
        let (f0, z0) = (
            a.yaw_natural_frequency_hz.unwrap(),
            a.yaw_damping_ratio.unwrap(),
        );
        assert!((f / f0 - 1.0).abs() < 0.01, "{name}: {f} Hz vs {f0} Hz");
        assert!((z / z0 - 1.0).abs() < 0.01, "{name}: damping {z} vs {z0}");
    }
}

#[test]
fn an_oversteering_car_diverges_above_its_critical_speed_at_its_eigenvalue_and_settles_below() {
    // GT3 with a rear tyre of half the cornering stiffness at every load
    // (both coefficients of C(Fz) = c0 Fz + c1 Fz^2 halved: its maximum
    // -c0/(2 c1) and so the validated load range are unchanged, the peak
    // slip angle doubles to about 10 deg, inside the validated range):
    // K < 0, critical speed about 121 km/h.
    let c = car(
        "gt3",
        &["tyre.rear.cornering_stiffness_per_rad=[26.8, -1.3085e-3]"],
    );
    let p = Params::new(&c, linear_single_track());
    let vc = p.critical_speed_mps().expect("oversteering");
    let a = steady::analyse(&c, vc, None, None);
    assert!((a.critical_speed_mps.unwrap() / vc - 1.0).abs() < 1e-12);
    for f in [0.8, 0.95, 1.05, 1.2, 1.5] {
        let mut m = Manoeuvre::new(Kind::StepSteer, f * vc);
        // A small step keeps the motion a small perturbation for the whole
        // run: near the critical speed lambda is steep in V (0.1 % of speed
        // is 2 % of lambda at 1.05 Vc), and a larger motion costs speed
        // through the tyres' induced drag faster than the speed holder
        // restores it.
        m.steer_rad = Some(0.001f64.to_radians());
        m.duration_s = Some(8.0);
        let run = simulate(&p, &m).unwrap();
        let lambda = p.linear_eigenvalues(f * vc)[0].0;
        if f < 1.0 {
            assert!(run.metrics.stable, "{f} Vc: should settle");
            assert!(lambda < 0.0);
        } else {
            assert!(!run.metrics.stable, "{f} Vc: should diverge");
            let rate = run.metrics.divergence_rate_per_s.unwrap();
            assert!(
                (rate / lambda - 1.0).abs() < 0.01,
                "{f} Vc: growth {rate} vs eigenvalue {lambda}"
            );
        }
    }
}

/// Final `(v_y, r, Y, v_x)` of a 3 s two-track sine run at step `h`.
fn sine_end(c: &Car, h: f64, integrator: Integrator) -> [f64; 4] {
    let p = Params::new(
        c,
        ModelOptions {
            step_s: h,
            integrator,
            ..Default::default()
        },
    );
    let mut m = Manoeuvre::new(Kind::Sine, 100.0 / 3.6);
    m.steer_rad = Some(2f64.to_radians());
    m.duration_s = Some(3.0);
    let run = simulate(&p, &m).unwrap();
    let s = run.samples.last().unwrap();
    assert!((s.t_s - 3.0).abs() < 1e-9);
    [s.vy_mps, s.yaw_rate_rad_s, s.y_m, s.vx_mps]
}

/// Largest error of `sine_end` at `h` against RK4 at 0.125 ms.
fn sine_errors(c: &Car, integrator: Integrator, steps: &[f64]) -> Vec<f64> {
    let reference = sine_end(c, 0.125e-3, Integrator::Rk4);
    steps
        .iter()
        .map(|&h| {
            sine_end(c, h, integrator)
                .iter()
                .zip(reference)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .collect()
}

#[test]
fn rk4_converges_at_fourth_order_on_the_two_track_model() {
    // A smooth input (the sine starts on a step boundary), no sampled
    // controllers: the error against a 0.125 ms reference falls 16x per
    // halving of the step.
    let c = car("gt3", &[]);
    let e = sine_errors(&c, Integrator::Rk4, &[4e-3, 2e-3, 1e-3]);
    println!(
        "RK4: max error at 4, 2, 1 ms: {:.3e} {:.3e} {:.3e}",
        e[0], e[1], e[2]
    );
    assert!(e[0] / e[1] > 12.0 && e[1] / e[2] > 12.0, "order below 3.6");
    assert!(e[2] < 1e-9);
}

#[test]
fn the_default_cnab2_scheme_converges_at_second_order_on_the_two_track_model() {
    // The one-evaluation-per-step scheme against RK4 at 0.125 ms: the
    // error falls 4x per halving of the step (second order; on the GT3
    // and the roadster, whose limited-slip clutches stay slow for the
    // step: the Formula Student and F2 cars' light wheels make the
    // clutch's `h lambda` exceed 0.5 at 2-4 ms, where those steps fall
    // back to RK4), and at the default 1 ms it is below 5e-5 (m/s, rad/s,
    // m; 6e-6 on the GT3, 2e-5 on the roadster) after 3 s of the 1 Hz
    // sine on every car: four orders of magnitude below the lateral
    // velocity, yaw rate and metres of lateral travel it resolves, and
    // below anything a metric reports.
    for name in CARS {
        let c = car(name, &[]);
        let e = sine_errors(&c, Integrator::Cnab2, &[4e-3, 2e-3, 1e-3]);
        println!(
            "{name} CNAB2: max error at 4, 2, 1 ms: {:.3e} {:.3e} {:.3e}",
            e[0], e[1], e[2]
        );
        if name == "gt3" || name == "roadster" {
            assert!(
                e[0] / e[1] > 3.0 && e[1] / e[2] > 3.0,
                "{name}: order below 1.6"
            );
        }
        assert!(e[2] < 5e-5, "{name}: {:e}", e[2]);
    }
}

#[test]
fn the_default_scheme_gives_rk4s_metrics() {
    // The step-response metrics of the two-track car, the default scheme
    // against RK4 at the same 1 ms step, on every shipped car: within
    // 1e-4 relative (gains, accelerations) and 1 ms (times, the output
    // grid's resolution).
    for name in CARS {
        let c = car(name, &[]);
        let run = |integrator| {
            let p = Params::new(
                &c,
                ModelOptions {
                    integrator,
                    ..Default::default()
                },
            );
            step(&p, 100.0, None).metrics.step.unwrap()
        };
        let (a, b) = (run(Integrator::Cnab2), run(Integrator::Rk4));
        let rel = |x: f64, y: f64| (x / y - 1.0).abs();
        println!(
            "{name}: yaw gain {:.6} vs {:.6}, rise {:?} vs {:?} s, overshoot {:?} vs {:?} %",
            a.yaw_gain_per_s,
            b.yaw_gain_per_s,
            a.rise_time_s,
            b.rise_time_s,
            a.overshoot_pct,
            b.overshoot_pct
        );
        assert!(rel(a.yaw_gain_per_s, b.yaw_gain_per_s) < 1e-4, "{name}");
        assert!(
            rel(a.steady_lateral_accel_mps2, b.steady_lateral_accel_mps2) < 1e-4,
            "{name}"
        );
        let (ra, rb) = (a.rise_time_s.unwrap(), b.rise_time_s.unwrap());
        assert!((ra - rb).abs() <= 1.001e-3, "{name}: {ra} vs {rb}");
        let (oa, ob) = (
            a.overshoot_pct.unwrap_or(0.0),
            b.overshoot_pct.unwrap_or(0.0),
        );
        assert!((oa - ob).abs() < 0.05, "{name}: {oa} vs {ob}");
    }
}

/// A plan of `kind` with the throttle closed from the start and a constant
/// road-wheel steer.
fn coasting(p: &Params, steer: f64, duration: f64) -> Plan {
    let mut plan = Plan::new(p, &Manoeuvre::new(Kind::StepSteer, 25.0)).unwrap();
    plan.steer = SteerSource::Open(Profile::Constant { amplitude: steer });
    plan.throttle_off_at_s = Some(0.0);
    plan.duration_s = duration;
    plan.event_s = 0.0;
    plan
}

/// No drag, no rolling resistance, no toe (toe scrubs the tyres going straight).
const NO_RESISTANCE: [&str; 6] = [
    "aero.drag_area_m2=0.0",
    "tyre.rolling_resistance=0.0",
    "tyre.rear.rolling_resistance=0.0",
    "tyre.front.rolling_resistance=0.0",
    "setup.toe_front_deg=0.0",
    "setup.toe_rear_deg=0.0",
];

#[test]
fn a_coasting_car_without_resistance_keeps_its_energy_and_speed() {
    let c = car("gt3", &NO_RESISTANCE);
    for model in [ModelKind::SingleTrack, ModelKind::TwoTrack] {
        let p = Params::new(&c, options(model, TyreModel::MagicFormula, true));
        let run = run_plan_detailed(&p, &coasting(&p, 0.0, 5.0));
        let (e0, e1) = (run.detail[0].energy_j, run.detail.last().unwrap().energy_j);
        assert!((e1 / e0 - 1.0).abs() < 1e-12, "{model:?}: {e0} -> {e1}");
        let v = run.samples.last().unwrap().vx_mps;
        assert!((v - 25.0).abs() < 1e-9, "{model:?}: {v}");
    }
}

#[test]
fn a_coasting_car_against_drag_alone_follows_the_closed_form() {
    // m_eff dv/dt = -k v^2 => v = v0 / (1 + k v0 t / m_eff), with the
    // wheels' inertia in m_eff = m + sum I_w / R^2 (the wheels roll with
    // the car, their slip is tiny).
    let mut sets = NO_RESISTANCE.to_vec();
    sets[0] = "aero.drag_area_m2=0.8";
    let c = car("gt3", &sets);
    let p = Params::new(&c, ModelOptions::default());
    let run = run_plan(&p, &coasting(&p, 0.0, 10.0));
    let k = p.vm.drag_coeff;
    let m_eff = p.mass_kg()
        + 2.0 * p.wheel_inertia_kg_m2[0] / p.radius_m[0].powi(2)
        + 2.0 * p.wheel_inertia_kg_m2[1] / p.radius_m[1].powi(2);
    for s in run.samples.iter().step_by(500) {
        let v = 25.0 / (1.0 + k * 25.0 * s.t_s / m_eff);
        assert!(
            (s.vx_mps / v - 1.0).abs() < 1e-4,
            "t {}: {} vs {v}",
            s.t_s,
            s.vx_mps
        );
    }
}

#[test]
fn coasting_in_a_turn_the_energy_lost_is_the_work_of_the_tyres() {
    // No resistance: d(kinetic energy)/dt = sum F . v_slip over the tyres,
    // which is never positive (tyres only dissipate).
    let c = car("gt3", &NO_RESISTANCE);
    for model in [ModelKind::SingleTrack, ModelKind::TwoTrack] {
        let p = Params::new(&c, options(model, TyreModel::MagicFormula, true));
        let run = run_plan_detailed(&p, &coasting(&p, 3f64.to_radians(), 4.0));
        assert!(run.samples.iter().all(|s| s.tyre_power_w <= 1e-9));
        let h = p.options.step_s;
        let work: f64 = run
            .samples
            .windows(2)
            .map(|w| 0.5 * (w[0].tyre_power_w + w[1].tyre_power_w) * h)
            .sum();
        let de = run.detail.last().unwrap().energy_j - run.detail[0].energy_j;
        assert!(de < -1000.0, "{model:?}: the turn costs energy ({de} J)");
        assert!(
            (work / de - 1.0).abs() < 1e-4,
            "{model:?}: energy change {de} J vs tyre work {work} J"
        );
        let e = kinetic_energy(&p, &apex::dynamics::simulate::initial_state(&p, &run.plan));
        assert!((e / run.detail[0].energy_j - 1.0).abs() < 1e-12);
    }
}

/// Steady lateral acceleration and yaw gain of a step to `share` of the
/// linear steer for the friction limit.
fn steady_at(c: &Car, opts: ModelOptions, share: f64) -> (f64, f64) {
    let p = Params::new(c, opts);
    let v = 100.0 / 3.6;
    let steer = p.linear_steer_for_ay(v, share * p.lateral_limit_mps2(v));
    let st = step(&p, 100.0, Some(steer)).metrics.step.unwrap();
    (st.steady_lateral_accel_mps2, st.yaw_gain_per_s)
}

/// The car's lateral limit at 100 km/h from the quasi-steady model (load
/// transfer, load-sensitive grip, aero, the setup's roll-stiffness split).
fn quasi_steady_limit(p: &Params, v: f64) -> f64 {
    p.vm.max_lateral(v, &Conditions::flat(0.0)).0
}

#[test]
fn lateral_load_transfer_lowers_the_lateral_acceleration_for_the_same_steer() {
    // Two facts of the load-sensitive tyre (mu(Fz) Fz and C(Fz) both
    // concave in the load): the inner tyre loses more than the outer gains.
    // (1) At the limit the effect is first order: the ramp steer's highest
    // lateral acceleration falls by 4-11 % with the shipped tyres.
    // (2) Below the limit it is second order in the transfer and, for a
    // near-neutral car (all four shipped cars have |K| < 1.2e-4 rad per
    // m/s^2), mostly cancels between the axles, since a steady yaw gain
    // V/(L + K V^2) does not depend on the stiffnesses when K = 0: at 60 %
    // of the limit the steady a_y for the same steer falls by 0.3-7 %,
    // asserted beyond 0.1 % (the settled runs agree with themselves to
    // better than 1e-6).
    for name in CARS {
        let c = car(name, &[]);
        let single = |lt| options(ModelKind::SingleTrack, TyreModel::MagicFormula, lt);
        let peak = |lt| {
            let p = Params::new(&c, single(lt));
            let run = simulate(&p, &Manoeuvre::new(Kind::RampSteer, 100.0 / 3.6)).unwrap();
            run.metrics.ramp.unwrap().max_lateral_accel_mps2
        };
        let (peak_with, peak_without) = (peak(true), peak(false));
        println!(
            "{name}: highest a_y {peak_without:.3} -> {peak_with:.3} m/s^2 with load transfer"
        );
        assert!(
            peak_with < 0.97 * peak_without,
            "{name}: {peak_with} vs {peak_without}"
        );
        let same_steer = |lt| {
            let p = Params::new(&c, single(lt));
            let v = 100.0 / 3.6;
            let steer = p.linear_steer_for_ay(v, 0.6 * quasi_steady_limit(&p, v));
            let st = step(&p, 100.0, Some(steer)).metrics.step.unwrap();
            assert!(st.settled, "{name}");
            st.steady_lateral_accel_mps2
        };
        let (with, without) = (same_steer(true), same_steer(false));
        println!("{name}: a_y {without:.3} -> {with:.3} m/s^2 for the same steer");
        assert!(with < 0.999 * without, "{name}: {with} vs {without}");
    }
}

#[test]
fn more_front_roll_stiffness_gives_more_understeer_in_the_step_response() {
    for name in CARS {
        let base = car(name, &[]);
        let stiff = format!(
            "setup.arb_front_nm_per_deg={}",
            (base.setup.arb_front_nm_per_deg * 3.0 + 500.0).min(20000.0)
        );
        let stiffer = car(name, &[&stiff]);
        let (_, g0) = steady_at(&base, ModelOptions::default(), 0.6);
        let (_, g1) = steady_at(&stiffer, ModelOptions::default(), 0.6);
        println!("{name}: yaw gain {g0:.3} -> {g1:.3} 1/s with a stiffer front bar");
        assert!(g1 < 0.99 * g0, "{name}: {g1} vs {g0}");
    }
}

#[test]
fn a_rearward_brake_distribution_in_a_braking_turn_raises_yaw_rate_and_rear_slip() {
    for name in CARS {
        let p = Params::new(&car(name, &[]), ModelOptions::default());
        let at = |front: f64| {
            let mut m = Manoeuvre::new(Kind::BrakeInTurn, 80.0 / 3.6);
            m.brake_front = Some(front);
            simulate(&p, &m).unwrap().metrics.in_turn.unwrap()
        };
        let (fwd, rwd) = (at(0.75), at(0.55));
        println!(
            "{name}: yaw rate 1 s after {:.2} -> {:.2} deg/s, rear slip {:.2} -> {:.2} deg",
            fwd.yaw_rate_1s_deg_s,
            rwd.yaw_rate_1s_deg_s,
            fwd.max_rear_slip_deg,
            rwd.max_rear_slip_deg
        );
        assert!(rwd.yaw_rate_1s_deg_s > fwd.yaw_rate_1s_deg_s, "{name}");
        assert!(rwd.max_rear_slip_deg > fwd.max_rear_slip_deg, "{name}");
    }
}

/// The roadster set up loose: no front anti-roll bar and a rear bar at
/// 7.5x its stock rate (both within the setup's ranges) put most of the
/// lateral load transfer on the rear axle, so at the limit the rear
/// saturates first and the car oversteers. On its stock setup the roadster
/// understeers at the limit (it ploughs through a fast lane change on road
/// tyres that keep 89 % of their peak when sliding, C = 1.3), where braking
/// the rear inner wheel trims the yaw rate but cannot shorten the path.
const LOOSE: [&str; 2] = [
    "setup.arb_front_nm_per_deg=0.0",
    "setup.arb_rear_nm_per_deg=900.0",
];

#[test]
fn esp_cuts_yaw_error_and_path_deviation_in_a_lane_change_at_the_limit_at_a_cost_in_speed() {
    let p = Params::new(&car("roadster", &LOOSE), ModelOptions::default());
    let run = |kph: f64, control| {
        let mut m = Manoeuvre::new(Kind::DoubleLaneChange, kph / 3.6);
        m.control = control;
        simulate(&p, &m).unwrap()
    };
    for kph in [95.0, 97.0] {
        let (off, on) = (run(kph, Control::None), run(kph, Control::Esp));
        let (a, b) = (&off.metrics, &on.metrics);
        println!(
            "loose roadster at {kph} km/h: yaw error rms {:.2} -> {:.2} deg/s, path deviation {:.2} -> {:.2} m, speed lost {:.2} -> {:.2} km/h, jerk {:.1} -> {:.1} m/s^3",
            a.yaw_error_rms_deg_s,
            b.yaw_error_rms_deg_s,
            a.path_deviation_max_m,
            b.path_deviation_max_m,
            a.speed_lost_kph,
            b.speed_lost_kph,
            a.peak_jerk_mps3,
            b.peak_jerk_mps3
        );
        // At the limit: without ESP the car runs well outside the lanes,
        // near the lateral acceleration the quasi-steady model allows.
        assert_eq!(off.outcome, Outcome::Completed);
        assert!(a.lanes.as_ref().unwrap().gate_excess_max_m > 1.0);
        assert!(a.max_lateral_accel_mps2 > 0.85 * quasi_steady_limit(&p, kph / 3.6));
        assert_eq!(on.outcome, Outcome::Completed);
        assert!(b.yaw_error_rms_deg_s < 0.8 * a.yaw_error_rms_deg_s);
        assert!(b.path_deviation_max_m < 0.9 * a.path_deviation_max_m);
        assert!(b.esp_active_s > 0.1);
        // The price: speed (the brakes, the engine cut) and comfort (jerk).
        assert!(b.speed_lost_kph > a.speed_lost_kph + 0.5);
        assert!(b.peak_jerk_mps3 > a.peak_jerk_mps3);
    }
}

#[test]
fn esp_saves_the_formula_student_car_that_spins_in_the_lane_change() {
    let p = Params::new(&car("formula-student", &[]), ModelOptions::default());
    let run = |control| {
        let mut m = Manoeuvre::new(Kind::DoubleLaneChange, 130.0 / 3.6);
        m.control = control;
        simulate(&p, &m).unwrap()
    };
    let (off, on) = (run(Control::None), run(Control::Esp));
    assert_eq!(off.outcome, Outcome::Spun);
    assert_eq!(on.outcome, Outcome::Completed);
    assert!(on.metrics.max_beta_deg < 10.0);
}

#[test]
fn esp_keeps_the_roadster_through_the_fmvss_126_sine_with_dwell() {
    // FMVSS 126's stability criterion is the yaw rate after the steer
    // (<= 35 % of its peak at 1.0 s, <= 20 % at 1.75 s). On its stock setup
    // the roadster fails it without ESP (still yawing after the dwell) and
    // passes with it; set up loose it spins without ESP.
    let run = |sets: &[&str], control| {
        let p = Params::new(&car("roadster", sets), ModelOptions::default());
        let mut m = Manoeuvre::new(Kind::SineWithDwell, 80.0 / 3.6);
        m.control = control;
        simulate(&p, &m).unwrap()
    };
    for sets in [&[][..], &LOOSE[..]] {
        let (off, on) = (run(sets, Control::None), run(sets, Control::Esp));
        let d_off = off.metrics.dwell.unwrap();
        println!(
            "roadster {sets:?} without ESP: {:?}, {d_off:?}",
            off.outcome
        );
        assert!(!d_off.passes);
        assert!(d_off.yaw_ratio_1_75s_pct > 20.0, "{d_off:?}");
        if !sets.is_empty() {
            assert_eq!(off.outcome, Outcome::Spun);
        }
        assert_eq!(on.outcome, Outcome::Completed);
        let d = on.metrics.dwell.unwrap();
        assert!(d.passes, "{d:?}");
    }
}

#[test]
fn torque_redistribution_sends_drive_rearward_when_an_awd_car_understeers() {
    // On the constant-radius circle an understeering car yaws less than
    // the linear reference as it nears the limit under power: the coupling
    // moves torque to the rear, and the car holds more lateral acceleration.
    let c = car(
        "gt3",
        &[
            "powertrain.layout=\"awd\"",
            "powertrain.torque_split_front=0.4",
        ],
    );
    let p = Params::new(&c, ModelOptions::default());
    let circle = |control| {
        let mut m = Manoeuvre::new(Kind::Circle, 30.0 / 3.6);
        m.control = control;
        apex::dynamics::simulate_detailed(&p, &m).unwrap()
    };
    let (off, on) = (circle(Control::None), circle(Control::Redistribution));
    assert!(
        off.detail
            .iter()
            .all(|s| (s.drive_front_share - 0.4).abs() < 1e-12)
    );
    let low = on
        .detail
        .iter()
        .map(|s| s.drive_front_share)
        .fold(1.0, f64::min);
    assert!(low < 0.3, "lowest front share {low}");
    let held = |r: &Run| r.metrics.circle.as_ref().unwrap().max_lateral_accel_mps2;
    println!("held a_y {:.2} -> {:.2} m/s^2", held(&off), held(&on));
    assert!(held(&on) >= held(&off) - 0.05);
}

#[test]
fn the_driver_keeps_every_car_within_5_cm_of_the_iso_3888_lanes_at_80_kph() {
    // The driver leads by each car's response time (hands' lag plus the
    // linear car's lateral-acceleration delay: 0.05 s for the GT3, 0.24 s
    // for the roadster on road tyres at 80 km/h), so the same driver keeps
    // a race car and a road car in the lanes. The quintic centre line asks
    // for 1.1 g and 1.6 g in its transitions at 80 km/h, more than any of
    // the cars holds there, so every car cuts it; the slowest-responding
    // car most (the roadster about 0.7 m, the race cars 0.15-0.3 m): the
    // deviation is bounded at a fifth of the 3.5 m lane offset.
    for name in CARS {
        let p = Params::new(&car(name, &[]), ModelOptions::default());
        let run = simulate(&p, &Manoeuvre::new(Kind::DoubleLaneChange, 80.0 / 3.6)).unwrap();
        let l = run.metrics.lanes.unwrap();
        println!(
            "{name}: outside the lanes by {:.3} m at most, {:.2} m from the centre line, response time {:.3} s",
            l.gate_excess_max_m,
            run.metrics.path_deviation_max_m,
            PathDriver::default().response_s(&p, 80.0 / 3.6)
        );
        assert_eq!(run.outcome, Outcome::Completed, "{name}");
        assert!(
            l.gate_excess_max_m < 0.05,
            "{name}: {}",
            l.gate_excess_max_m
        );
        assert!(run.metrics.path_deviation_max_m < 0.7, "{name}");
    }
}

#[test]
fn the_linear_lateral_acceleration_delay_is_the_step_responses_first_moment() {
    // For a linear system the group delay at low frequency equals the
    // first moment of its impulse response, int t h(t) dt / int h(t) dt,
    // which for a step from rest is int (1 - y(t)/y_inf) dt. Integrated
    // from a linear-tyre run with a fast (near-ideal) steer step.
    for name in CARS {
        let p = Params::new(&car(name, &[]), linear_single_track());
        let v = 80.0 / 3.6;
        let mut plan = Plan::new(&p, &Manoeuvre::new(Kind::StepSteer, v)).unwrap();
        let t0 = 0.5;
        plan.steer = SteerSource::Open(Profile::Step {
            t0,
            amplitude: 0.01,
            rate: 1e3,
        });
        plan.duration_s = 8.0;
        let run = run_plan(&p, &plan);
        let ay_inf = run.samples.last().unwrap().ay_mps2;
        let h = p.options.step_s;
        let moment: f64 = run
            .samples
            .iter()
            .filter(|s| s.t_s > t0)
            .map(|s| (1.0 - s.ay_mps2 / ay_inf) * h)
            .sum();
        // The ramp of 10 us delays the input by 5 us; the sum on the 1 ms
        // grid is first order in h: the two agree within 2 ms (1 % of the
        // roadster's 0.24 s).
        let tau = p.linear_lateral_accel_delay_s(v);
        println!("{name}: {moment:.4} s from the run, {tau:.4} s closed form");
        assert!((moment - tau).abs() < 2e-3, "{name}: {moment} vs {tau}");
    }
}

#[test]
fn a_steady_circle_holds_its_radius_and_the_lateral_acceleration_is_v_squared_over_r() {
    let p = Params::new(&car("gt3", &[]), ModelOptions::default());
    let mut m = Manoeuvre::new(Kind::ThrottleOff, 80.0 / 3.6);
    m.radius_m = Some(100.0);
    let run = simulate(&p, &m).unwrap();
    // Just before the throttle closes, after the driver's settling.
    let s = run
        .samples
        .iter()
        .rfind(|s| s.t_s < run.plan.event_s - 0.01)
        .unwrap();
    // The driver's proportional tracking error on the car's extra understeer.
    assert!(s.path_deviation_m.abs() < 0.15, "{}", s.path_deviation_m);
    let v = s.vx_mps.hypot(s.vy_mps);
    assert!((s.ay_mps2 / (v * v / 100.0) - 1.0).abs() < 0.01);
    assert!((v * 3.6 - 80.0).abs() < 0.5);
    let g = s.ay_mps2 / G_MPS2;
    assert!(g > 0.45 && g < 0.55);
}
