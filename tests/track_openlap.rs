//! OpenLAP logged-data import: the shipped logs of Paul Ricard (closed) and
//! the Portaria hill climb (open), and synthetic logs with known answers.

use apex::track::{self, CurvatureSource, LoadOptions, Track};
use std::path::PathBuf;

fn data(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/openlap-logged")
        .join(name);
    if p.is_file() {
        return Some(p);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("OpenLAP data missing at {} while CI=true", p.display());
    }
    eprintln!("skipped: {} not found", p.display());
    None
}

fn load(p: &std::path::Path, src: CurvatureSource) -> Track {
    track::load(
        p,
        &LoadOptions {
            curvature_source: src,
            ..LoadOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

fn turning_rad(t: &Track) -> f64 {
    let ds = t.length_m / t.stations.len() as f64;
    t.stations.iter().map(|s| s.curvature_per_m * ds).sum()
}

#[test]
fn paul_ricard_imports_as_a_closed_lap_that_turns_once() {
    let Some(p) = data("paul-ricard.csv") else {
        return;
    };
    for src in [CurvatureSource::YawRate, CurvatureSource::LateralAccel] {
        let t = load(&p, src);
        assert_eq!(t.name, "Paul Ricard");
        assert!(t.closed);
        // Last logged distance 5762 m plus one sample spacing.
        assert!((t.length_m - 5763.0).abs() < 2.0, "{}", t.length_m);
        // The logged yaw rate (or lateral acceleration) over speed,
        // integrated over a lap, must come back to one revolution. The
        // channels are rounded to 0.1 deg/s and 0.1 g and a body-fixed
        // accelerometer also picks up g sin(roll) in corners, so allow 6 %
        // (the logged yaw rate integrated over time alone gives 1.035).
        let rev = turning_rad(&t) / (2.0 * std::f64::consts::PI);
        eprintln!("{src:?}: {rev} revolutions");
        assert!((rev.abs() - 1.0).abs() < 0.06, "{src:?}: {rev} revolutions");
        // The drawn map closes (the residual is spread along the lap).
        let (a, b) = (t.stations[0], t.stations[t.stations.len() - 1]);
        assert!((a.x_m - b.x_m).hypot(a.y_m - b.y_m) < 5.0);
        assert!(t.stations.iter().all(|s| s.grip_factor == 1.0));
    }
}

#[test]
fn yaw_rate_and_lateral_acceleration_agree_on_the_corners() {
    let Some(p) = data("paul-ricard.csv") else {
        return;
    };
    let a = load(&p, CurvatureSource::YawRate);
    let b = load(&p, CurvatureSource::LateralAccel);
    assert_eq!(a.stations.len(), b.stations.len());
    // Both are measurements of the same path: a_y = v r in steady
    // cornering, so the two curvature profiles must correlate strongly.
    let ka: Vec<f64> = a.stations.iter().map(|s| s.curvature_per_m).collect();
    let kb: Vec<f64> = b.stations.iter().map(|s| s.curvature_per_m).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (ma, mb) = (mean(&ka), mean(&kb));
    let cov: f64 = ka.iter().zip(&kb).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = ka.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = kb.iter().map(|y| (y - mb).powi(2)).sum();
    let r = cov / (va * vb).sqrt();
    assert!(r > 0.9, "correlation {r}");
}

#[test]
fn portaria_hill_climb_is_open_from_rest_and_climbs() {
    let Some(p) = data("portaria-hillclimb.csv") else {
        return;
    };
    let t = load(&p, CurvatureSource::YawRate);
    assert_eq!(t.name, "Portaria");
    assert!(!t.closed);
    // Distance is logged in km: 3.008 km.
    assert!((t.length_m - 3008.0).abs() < 1.0, "{}", t.length_m);
    assert!(t.start_speed_mps < 0.5, "starts from rest");
    // Logged elevation 379 m at the start, 551 m at the finish.
    let rise = t.stations[t.stations.len() - 1].z_m - t.stations[0].z_m;
    assert!((rise - 172.0).abs() < 5.0, "rise {rise}");
    // The grade integrates to the rise.
    let ds = t.length_m / (t.stations.len() - 1) as f64;
    let from_grade: f64 = t.stations.iter().map(|s| s.grade * ds).sum();
    assert!((from_grade - rise).abs() < 3.0, "{from_grade} vs {rise}");
    // Standing-start samples (v = 0 with a yaw-rate offset) give no spike.
    let kmax = t
        .stations
        .iter()
        .map(|s| s.curvature_per_m.abs())
        .fold(0.0, f64::max);
    assert!(kmax < 1.0 / 5.0, "curvature spike {kmax}");
}

/// A synthetic log at 20 Hz: `v` m/s, yaw rate `r` rad/s, lateral
/// acceleration `ay` g, over `dist` metres.
fn synthetic(config: &str, v: f64, r_degps: f64, ay_g: f64, dist: f64, sectors: bool) -> String {
    let mut s = format!(
        "Format,OpenTRACK,,,,,,\nName,Synthetic,,,,,,\nConfig,{config},,,,,,\nDirection,Forward,,,,,,\nMirror,Off,,,,,,\nExport Frequency,20,Hz,,,,,\n,,,,,,,\nDistance,Speed,Yaw Velocity,Lateral Acceleration,Elevation,Banking,Grip Factor,Sector\nm,m/s,deg/s,G,m,deg,,\n,,,,,,,\n"
    );
    let n = (dist / (v / 20.0)) as usize;
    for i in 0..n {
        let d = i as f64 * v / 20.0;
        let sector = if sectors && d > dist / 2.0 { 2 } else { 1 };
        s.push_str(&format!(
            "{d},{v},{r_degps},{ay_g},{},2,0.9,{sector}\n",
            100.0 + 0.05 * d
        ));
    }
    s
}

#[test]
fn curvature_source_selects_yaw_rate_or_lateral_acceleration() {
    // r = 22.918 deg/s = 0.4 rad/s at 20 m/s: kappa = 0.02 1/m.
    // a_y = 0.5 g = 4.903 m/s^2: kappa = 4.903 / 400 = 0.012258 1/m.
    let text = synthetic("Open", 20.0, 0.4f64.to_degrees(), 0.5, 400.0, true);
    let yaw = track::openlap::import("syn.csv", &text, CurvatureSource::YawRate).unwrap();
    let lat = track::openlap::import("syn.csv", &text, CurvatureSource::LateralAccel).unwrap();
    let mid = yaw.stations.len() / 2;
    assert!((yaw.stations[mid].curvature_per_m - 0.02).abs() < 1e-9);
    let want = 0.5 * apex::G_MPS2 / 400.0;
    assert!((lat.stations[mid].curvature_per_m - want).abs() < 1e-9);
    // Grade 5 %, banking 2 deg, grip 0.9, a sector change half way.
    assert!((yaw.stations[mid].grade - 0.05).abs() < 1e-6);
    assert!((yaw.stations[mid].banking_rad - 2f64.to_radians()).abs() < 1e-9);
    assert!((yaw.stations[mid].grip_factor - 0.9).abs() < 1e-12);
    assert_eq!(yaw.sectors_m.len(), 1);
    assert!((yaw.sectors_m[0] - 200.0).abs() < 1.5);
    assert!((yaw.start_speed_mps - 20.0).abs() < 1e-9);
}

#[test]
fn a_closed_constant_radius_log_draws_a_circle() {
    // 2 pi * 50 m at 20 m/s and r = v / R = 0.4 rad/s.
    let circumference = 2.0 * std::f64::consts::PI * 50.0;
    let text = synthetic(
        "Closed",
        20.0,
        0.4f64.to_degrees(),
        0.0,
        circumference,
        false,
    );
    let t = track::openlap::import("circle.csv", &text, CurvatureSource::YawRate).unwrap();
    assert!(t.closed);
    assert!((t.length_m - circumference).abs() < 1.1);
    // Every point of the drawn map lies on one circle of radius 50 m.
    let n = t.stations.len() as f64;
    let cx = t.stations.iter().map(|s| s.x_m).sum::<f64>() / n;
    let cy = t.stations.iter().map(|s| s.y_m).sum::<f64>() / n;
    for s in &t.stations {
        let r = (s.x_m - cx).hypot(s.y_m - cy);
        assert!((r - 50.0).abs() < 0.5, "radius {r}");
    }
}
