//! Headless reports: human summaries and stable JSON for `sim`, `score` and
//! `steady`, and the per-station channels CSV. They show what the TUI panels
//! show; field names are a contract read by tests and other tools.

use crate::sim::{Lap, PhaseBalance};
use crate::vehicle::steady::SteadyAnalysis;
use serde_json::{Value, json};
use std::fmt::Write;

const KPH: f64 = 3.6;

/// Round to `d` decimals so the JSON stays readable and stable.
pub fn r(x: f64, d: i32) -> f64 {
    let p = 10f64.powi(d);
    (x * p).round() / p
}

fn balance_json(b: &PhaseBalance) -> Value {
    json!({ "entry": r(b.entry, 3), "mid": r(b.mid, 3), "exit": r(b.exit, 3) })
}

/// The `apex sim --json` object.
pub fn sim_value(lap: &Lap) -> Value {
    json!({
        "car": lap.car_name,
        "track": lap.track_name,
        "lap_time_s": r(lap.lap_time_s, 3),
        "distance_m": r(lap.distance_m, 1),
        "top_speed_kph": r(lap.top_speed_mps() * KPH, 1),
        "min_speed_kph": r(lap.min_speed_mps() * KPH, 1),
        "sectors_s": lap.sectors_s.iter().map(|s| r(*s, 3)).collect::<Vec<_>>(),
        "max_lateral_g": r(lap.max_lateral_g(), 3),
        "max_braking_g": r(lap.max_braking_g(), 3),
        "balance_deg": balance_json(&lap.balance_deg()),
        "corners": lap.corners.iter().map(|c| json!({
            "number": c.number,
            "direction": c.direction,
            "apex_m": r(c.apex_m, 1),
            "min_speed_kph": r(c.min_speed_mps * KPH, 1),
            "min_radius_m": r(c.min_radius_m, 1),
            "limit": c.limit.as_str(),
            "balance_deg": balance_json(&c.balance_deg),
        })).collect::<Vec<_>>(),
        "stations": lap.samples.len(),
        "solve_time_ms": r(lap.solve_time_ms, 3),
    })
}

pub fn sim_json(lap: &Lap) -> String {
    serde_json::to_string_pretty(&sim_value(lap)).expect("json")
}

/// Lap time as `m:ss.mmm` (or `ss.mmm` under a minute; `--` when not finite).
pub fn fmt_time(t: f64) -> String {
    if !t.is_finite() {
        return "--".into();
    }
    let neg = t < 0.0;
    let t = t.abs();
    let m = (t / 60.0).floor();
    let s = if m >= 1.0 {
        format!("{}:{:06.3}", m as i64, t - 60.0 * m)
    } else {
        format!("{t:.3}")
    };
    if neg { format!("-{s}") } else { s }
}

/// Human lap summary.
pub fn sim_text(lap: &Lap) -> String {
    let mut s = String::new();
    let b = lap.balance_deg();
    let _ = writeln!(s, "{} on {}", lap.car_name, lap.track_name);
    let _ = writeln!(
        s,
        "lap time      {} ({:.3} s) over {:.0} m, {} stations",
        fmt_time(lap.lap_time_s),
        lap.lap_time_s,
        lap.distance_m,
        lap.samples.len()
    );
    let sectors: Vec<String> = lap.sectors_s.iter().map(|t| format!("{t:.3}")).collect();
    let _ = writeln!(s, "sectors       {} s", sectors.join(" / "));
    let _ = writeln!(
        s,
        "speed         top {:.1} km/h, min {:.1} km/h",
        lap.top_speed_mps() * KPH,
        lap.min_speed_mps() * KPH
    );
    let _ = writeln!(
        s,
        "g             max lateral {:.2} g, max braking {:.2} g",
        lap.max_lateral_g(),
        lap.max_braking_g()
    );
    let _ = writeln!(
        s,
        "balance       entry {:+.2}  mid {:+.2}  exit {:+.2} deg (front minus rear slip; + = understeer)",
        b.entry, b.mid, b.exit
    );
    let _ = writeln!(s, "corners       {}", lap.corners.len());
    let _ = writeln!(
        s,
        "  #  dir    apex m  radius m  min km/h  limit          entry    mid   exit"
    );
    for c in &lap.corners {
        let _ = writeln!(
            s,
            "{:>3}  {:<5} {:>7.0}  {:>8.1}  {:>8.1}  {:<13} {:>+6.2} {:>+6.2} {:>+6.2}",
            c.number,
            format!("{:?}", c.direction).to_lowercase(),
            c.apex_m,
            c.min_radius_m,
            c.min_speed_mps * KPH,
            c.limit.as_str(),
            c.balance_deg.entry,
            c.balance_deg.mid,
            c.balance_deg.exit
        );
    }
    let _ = write!(s, "solver        {:.2} ms", lap.solve_time_ms);
    s
}

/// Column names of the channels CSV (units in the names).
pub const CHANNEL_COLUMNS: &[&str] = &[
    "s_m",
    "t_s",
    "x_m",
    "y_m",
    "curvature_per_m",
    "v_mps",
    "ax_mps2",
    "ay_mps2",
    "throttle",
    "brake",
    "gear",
    "rpm",
    "alpha_f_deg",
    "alpha_r_deg",
    "steer_road_deg",
    "steer_wheel_deg",
    "load_fl_n",
    "load_fr_n",
    "load_rl_n",
    "load_rr_n",
    "limit",
    "util_front",
    "util_rear",
];

/// Per-station channels as CSV, one row per station.
pub fn channels_csv(lap: &Lap) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let _ = w.write_record(CHANNEL_COLUMNS);
    for p in &lap.samples {
        let f = |x: f64| format!("{x:.6}");
        let _ = w.write_record([
            f(p.s_m),
            f(p.t_s),
            f(p.x_m),
            f(p.y_m),
            format!("{:.8}", p.curvature_per_m),
            f(p.v_mps),
            f(p.ax_mps2),
            f(p.ay_mps2),
            format!("{:.4}", p.throttle),
            format!("{:.4}", p.brake),
            p.gear.to_string(),
            format!("{:.1}", p.rpm),
            f(p.alpha_f_deg),
            f(p.alpha_r_deg),
            f(p.steer_road_deg),
            f(p.steer_wheel_deg),
            format!("{:.1}", p.load_n[0]),
            format!("{:.1}", p.load_n[1]),
            format!("{:.1}", p.load_n[2]),
            format!("{:.1}", p.load_n[3]),
            p.limit.as_str().to_string(),
            format!("{:.4}", p.util_front),
            format!("{:.4}", p.util_rear),
        ]);
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// `apex score --json`: rows sorted by lap time.
pub fn score_value(rows: &[(String, Lap)]) -> Value {
    let best = rows.first().map(|r| r.1.lap_time_s).unwrap_or(0.0);
    Value::Array(
        rows.iter()
            .enumerate()
            .map(|(i, (setup, lap))| {
                json!({
                    "rank": i + 1,
                    "setup": setup,
                    "lap_time_s": r(lap.lap_time_s, 3),
                    "delta_s": r(lap.lap_time_s - best, 3),
                    "balance_deg": balance_json(&lap.balance_deg()),
                })
            })
            .collect(),
    )
}

pub fn score_json(rows: &[(String, Lap)]) -> String {
    serde_json::to_string_pretty(&score_value(rows)).expect("json")
}

pub fn score_text(rows: &[(String, Lap)]) -> String {
    let best = rows.first().map(|r| r.1.lap_time_s).unwrap_or(0.0);
    let mut s = String::new();
    let _ = writeln!(s, "rank  lap time    delta s   entry    mid   exit  setup");
    for (i, (setup, lap)) in rows.iter().enumerate() {
        let b = lap.balance_deg();
        let _ = writeln!(
            s,
            "{:>4}  {:>9}  {:>+8.3}  {:>+6.2} {:>+6.2} {:>+6.2}  {}",
            i + 1,
            fmt_time(lap.lap_time_s),
            lap.lap_time_s - best,
            b.entry,
            b.mid,
            b.exit,
            setup
        );
    }
    let _ = write!(
        s,
        "balance in deg, front minus rear slip angle; + = understeer"
    );
    s
}

pub fn steady_value(a: &SteadyAnalysis) -> Value {
    let opt = |x: Option<f64>, d: i32| x.map(|v| json!(r(v, d))).unwrap_or(Value::Null);
    json!({
        "car": a.car,
        "cornering_stiffness_front_n_per_rad": r(a.cornering_stiffness_front_n_per_rad, 1),
        "cornering_stiffness_rear_n_per_rad": r(a.cornering_stiffness_rear_n_per_rad, 1),
        "understeer_gradient_rad_per_mps2": a.understeer_gradient_rad_per_mps2,
        "understeer_gradient_deg_per_g": r(a.understeer_gradient_deg_per_g, 5),
        "characteristic_speed_mps": opt(a.characteristic_speed_mps, 3),
        "critical_speed_mps": opt(a.critical_speed_mps, 3),
        "static_margin": r(a.static_margin, 5),
        "neutral_steer_point_m": r(a.neutral_steer_point_m, 4),
        "speed_kph": r(a.speed_kph, 2),
        "yaw_natural_frequency_hz": opt(a.yaw_natural_frequency_hz, 4),
        "yaw_damping_ratio": opt(a.yaw_damping_ratio, 4),
        "steer": a.steer.iter().map(|p| json!({
            "speed_kph": r(p.speed_kph, 2),
            "radius_m": r(p.radius_m, 3),
            "lat_accel_mps2": r(p.lat_accel_mps2, 4),
            "road_wheel_deg": r(p.road_wheel_deg, 5),
            "steering_wheel_deg": r(p.steering_wheel_deg, 4),
        })).collect::<Vec<_>>(),
    })
}

pub fn steady_json(a: &SteadyAnalysis) -> String {
    serde_json::to_string_pretty(&steady_value(a)).expect("json")
}

pub fn steady_text(a: &SteadyAnalysis) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{}: linear single-track model at static loads", a.car);
    let _ = writeln!(
        s,
        "axle cornering stiffness  front {:.0} N/rad, rear {:.0} N/rad",
        a.cornering_stiffness_front_n_per_rad, a.cornering_stiffness_rear_n_per_rad
    );
    let _ = writeln!(
        s,
        "understeer gradient       {:.6} rad/(m/s^2) = {:+.3} deg/g",
        a.understeer_gradient_rad_per_mps2, a.understeer_gradient_deg_per_g
    );
    match (a.characteristic_speed_mps, a.critical_speed_mps) {
        (Some(v), _) => {
            let _ = writeln!(
                s,
                "characteristic speed      {:.1} m/s ({:.0} km/h): understeer",
                v,
                v * KPH
            );
        }
        (_, Some(v)) => {
            let _ = writeln!(
                s,
                "critical speed            {:.1} m/s ({:.0} km/h): oversteer, unstable above",
                v,
                v * KPH
            );
        }
        _ => {
            let _ = writeln!(s, "neutral steer");
        }
    }
    let _ = writeln!(
        s,
        "static margin             {:+.4} (neutral steer point {:.3} m behind the front axle)",
        a.static_margin, a.neutral_steer_point_m
    );
    match (a.yaw_natural_frequency_hz, a.yaw_damping_ratio) {
        (Some(f), Some(z)) => {
            let _ = writeln!(
                s,
                "yaw mode at {:.0} km/h      {:.3} Hz, damping ratio {:.3}",
                a.speed_kph, f, z
            );
        }
        _ => {
            let _ = writeln!(
                s,
                "yaw mode at {:.0} km/h      divergent (above the critical speed)",
                a.speed_kph
            );
        }
    }
    let _ = writeln!(
        s,
        "  km/h   radius m   ay m/s^2   road wheel deg   steering wheel deg"
    );
    for p in &a.steer {
        let _ = writeln!(
            s,
            "{:>6.0} {:>10.1} {:>10.2} {:>16.3} {:>20.2}",
            p.speed_kph, p.radius_m, p.lat_accel_mps2, p.road_wheel_deg, p.steering_wheel_deg
        );
    }
    s.pop();
    s
}
