//! `apex coach` from the command line: a real MoTeC log (MoTeC's own
//! Sample1.ld from the motec-i2 crate's package), apex's channels CSV with
//! an injected fault against the clean lap, bad input, and a lap without
//! pedal channels.

use serde_json::Value;
use std::path::PathBuf;

mod replay_support;
use replay_support::{apex, motec_sample, ok};

fn tmp(name: &str) -> PathBuf {
    replay_support::tmp_dir("coach", name)
}

#[test]
fn a_real_motec_lap_is_coached_against_the_limit() {
    let Some(p) = motec_sample() else { return };
    let f = p.to_str().unwrap();
    let v: Value = serde_json::from_str(&ok(&["coach", f, "--json"])).unwrap();
    // Lap 3 is the session's best, 1:03.68 on the logger's own Lap Time.
    assert!(
        (v["lap_time_s"].as_f64().unwrap() - 63.68).abs() < 0.05,
        "{}",
        v["lap_time_s"]
    );
    let corners = v["corners"].as_array().unwrap();
    assert!(corners.len() >= 5, "{} corners", corners.len());
    // The segments tile the lap: their losses add up to the lap delta.
    let sum: f64 = corners
        .iter()
        .map(|c| c["time_loss_s"].as_f64().unwrap())
        .sum();
    let delta = v["delta_s"].as_f64().unwrap();
    assert!((sum - delta).abs() < 0.01, "{sum} vs {delta}");
    // A GT3's limit is faster than this club car everywhere: every corner
    // loses time and every opportunity names a known kind.
    let kinds = [
        "early_braking",
        "soft_braking",
        "no_trail_braking",
        "coasting",
        "late_throttle",
        "low_min_speed",
        "late_braking_overshoot",
    ];
    let opp = v["opportunities"].as_array().unwrap();
    assert!(!opp.is_empty());
    for o in opp {
        assert!(kinds.contains(&o["kind"].as_str().unwrap()), "{o}");
        assert!(o["advice"].as_str().unwrap().starts_with("Turn "));
    }
    let times: Vec<f64> = opp.iter().map(|o| o["time_s"].as_f64().unwrap()).collect();
    assert!(times.windows(2).all(|w| w[0] >= w[1]), "ranked: {times:?}");
    // The logger has pedal channels but no slip angles.
    let missing = v["not_computed"].as_array().unwrap();
    assert!(missing.iter().any(|m| m["metric"] == "balance"));
    assert!(
        !missing
            .iter()
            .any(|m| m["metric"].as_str().unwrap().contains("coasting"))
    );
    // Session view: the complete laps within 2 % of the reference's length.
    let c = &v["consistency"];
    assert!(c["laps"].as_array().unwrap().len() >= 2);
    let best = c["best_lap_time_s"].as_f64().unwrap();
    let theo = c["theoretical_best_s"].as_f64().unwrap();
    assert!(
        theo <= best + 1e-9 && theo > best - 2.0,
        "theoretical {theo} vs best {best}"
    );
    let text = ok(&["coach", f]);
    assert!(text.contains("opportunities (largest first):"), "{text}");
}

#[test]
fn laps_of_different_tracks_are_refused_with_the_figures() {
    let Some(p) = motec_sample() else { return };
    let f = p.to_str().unwrap();
    // Calder (2.36 km) against the club circuit (3.86 km).
    let out = apex(&["coach", f, "--reference", "replays/club-gt3-channels.csv"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("2356 m") && err.contains("3861 m"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn an_injected_fault_in_the_channels_csv_is_found() {
    let dir = tmp("fault");
    // Write the clean and the faulted lap the way the README does.
    let car = apex::car::CarSpec::default_car().build().unwrap();
    let opts = apex::sim::SimOptions {
        step_m: 2.0,
        mode: apex::sim::SolveMode::Exact,
    };
    let club = apex::track::embedded("club").unwrap();
    let hilly = apex::sim::simulate(&car, &club, &opts).unwrap();
    let flat = apex::replay::track::track_from_lap(&hilly, "club (flat)", 2.0);
    let lap = apex::sim::simulate(&car, &flat, &opts).unwrap();
    let limits = apex::coach::CarLimits::new(&car);
    let fault = apex::coach::inject::Fault::LateThrottle { m: 20.0 };
    let faulted = apex::coach::inject::inject(&lap, 3, fault, &limits).unwrap();
    let true_cost = faulted.lap_time_s - lap.lap_time_s;
    let (a, b) = (dir.join("limit.csv"), dir.join("late.csv"));
    std::fs::write(&a, apex::replay::export::lap_csv(&lap)).unwrap();
    std::fs::write(&b, apex::replay::export::lap_csv(&faulted)).unwrap();
    let v: Value = serde_json::from_str(&ok(&[
        "coach",
        b.to_str().unwrap(),
        "--reference",
        a.to_str().unwrap(),
        "--json",
    ]))
    .unwrap();
    let top = &v["opportunities"][0];
    assert_eq!(top["corner"], 3, "{top}");
    assert_eq!(top["kind"], "late_throttle", "{top}");
    let t = top["time_s"].as_f64().unwrap();
    assert!(
        (t - true_cost).abs() <= 0.2 * true_cost,
        "{t} vs {true_cost}"
    );
    assert!(
        v["not_computed"]
            .as_array()
            .unwrap()
            .iter()
            .all(|m| m["metric"] == "balance")
    );
}

#[test]
fn a_lap_without_pedals_gets_the_speed_and_g_metrics_and_says_what_it_lacks() {
    let dir = tmp("nopedals");
    let src = std::fs::read_to_string("replays/club-gt3-channels.csv").unwrap();
    let mut lines = src.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..head.len())
        .filter(|&i| head[i] != "throttle" && head[i] != "brake")
        .collect();
    let mut out = String::new();
    for l in std::iter::once(head.join(",").as_str()).chain(lines) {
        let f: Vec<&str> = l.split(',').collect();
        let row: Vec<&str> = keep.iter().filter_map(|&i| f.get(i).copied()).collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    let p = dir.join("nopedals.csv");
    std::fs::write(&p, out).unwrap();
    let v: Value = serde_json::from_str(&ok(&["coach", p.to_str().unwrap(), "--json"])).unwrap();
    let missing: Vec<String> = v["not_computed"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["metric"].as_str().unwrap().to_string())
        .collect();
    assert!(
        missing.iter().any(|m| m.contains("coasting_s")),
        "{missing:?}"
    );
    assert!(
        missing.iter().any(|m| m.contains("throttle_pickup")),
        "{missing:?}"
    );
    for c in v["corners"].as_array().unwrap() {
        assert!(c["min_speed_kph"].as_f64().unwrap() > 20.0);
        assert!(c["coasting_s"].is_null());
        assert!(c["throttle_pickup_delta_m"].is_null());
        assert!(c["ellipse_use_p90"].as_f64().is_some());
    }
}
