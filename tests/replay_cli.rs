//! `apex replay ...`, `apex sim --ld` and `apex track from-replay` from the
//! command line: the real MoTeC sample, the .ld round trip through an
//! independent reader (the motec-i2 crate), and bad input.

use serde_json::Value;
use std::path::{Path, PathBuf};

mod replay_support;
use replay_support::{apex, motec_sample, ok};

fn tmp(name: &str) -> PathBuf {
    replay_support::tmp_dir("replay", name)
}

#[test]
fn real_motec_log_laps_match_its_lap_time_channel() {
    let Some(p) = motec_sample() else { return };
    let v: Value =
        serde_json::from_str(&ok(&["replay", "info", p.to_str().unwrap(), "--json"])).unwrap();
    assert_eq!(v["format"], "MoTeC i2 .ld");
    assert_eq!(v["venue"], "Calder");
    assert_eq!(v["split_by"], "Beacon channel");
    let laps = v["laps"].as_array().unwrap();
    let timed: Vec<&Value> = laps.iter().filter(|l| l["complete"] == true).collect();
    assert_eq!(timed.len(), 4, "{laps:?}");
    for l in &timed {
        let ours = l["lap_time_s"].as_f64().unwrap();
        let logger = l["logger_lap_time_s"]
            .as_f64()
            .expect("the logger's Lap Time");
        assert!(
            (ours - logger).abs() <= 0.05,
            "lap {}: {ours} vs the logger's {logger}",
            l["number"]
        );
    }
    // The logger's own values (its Lap Time channel): 65.15, 63.68, 65.18, 63.75 s.
    let logger: Vec<f64> = timed
        .iter()
        .map(|l| l["logger_lap_time_s"].as_f64().unwrap())
        .collect();
    assert_eq!(logger, [65.15, 63.68, 65.18, 63.75]);
    assert_eq!(v["best_lap"]["number"], 3);
    // G Force Lat/Long ranges of the session.
    assert!((v["lateral_g"]["min"].as_f64().unwrap() + 1.56).abs() < 0.01);
    assert!((v["lateral_g"]["max"].as_f64().unwrap() - 1.62).abs() < 0.01);
    assert!((v["longitudinal_g"]["min"].as_f64().unwrap() + 1.10).abs() < 0.01);
    // Compare two of its laps, and a lap against the simulated limit.
    let c: Value = serde_json::from_str(&ok(&[
        "replay",
        "compare",
        p.to_str().unwrap(),
        "--lap",
        "3",
        "--lap",
        "2",
        "--json",
    ]))
    .unwrap();
    let d = c["delta_s"].as_f64().unwrap();
    let trace = c["delta_trace"]["delta_s"].as_array().unwrap();
    assert!(
        (trace.last().unwrap().as_f64().unwrap() - d).abs() < 0.01,
        "the trace ends at the lap delta"
    );
    let sectors: f64 = c["sectors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["delta_s"].as_f64().unwrap())
        .sum();
    assert!((sectors - d).abs() < 0.01);
}

/// Samples of `name` decoded by the motec-i2 crate.
fn independent(bytes: &[u8], name: &str) -> (String, u16, Vec<f64>) {
    use motec_i2::*;
    let mut cur = std::io::Cursor::new(bytes.to_vec());
    let mut r = LDReader::new(&mut cur);
    let chans = r.read_channels().expect("motec-i2 reads the channel list");
    let c = chans
        .iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("{name} missing"));
    let data = r.channel_data(c).expect("motec-i2 reads the samples");
    (
        c.unit.clone(),
        c.sample_rate,
        data.iter().map(|s| s.decode_f64(c)).collect(),
    )
}

#[test]
fn sim_ld_reads_back_through_apex_and_motec_i2() {
    let d = tmp("ld");
    let ld = d.join("club.ld");
    let csv = d.join("club.csv");
    ok(&[
        "sim",
        "--ld",
        ld.to_str().unwrap(),
        "--channels",
        csv.to_str().unwrap(),
    ]);
    assert!(d.join("club.ldx").exists());
    let bytes = std::fs::read(&ld).unwrap();
    // Independent reader: header, channels, units, values within resolution.
    let mut cur = std::io::Cursor::new(bytes.clone());
    let h = motec_i2::LDReader::new(&mut cur).read_header().unwrap();
    assert_eq!(h.venue, "apex club circuit");
    assert_eq!(h.vehicleid, "Generic GT3");
    let sim = apex::sim::simulate(
        &apex::car::CarSpec::default_car().build().unwrap(),
        &apex::track::default_track(),
        &apex::sim::SimOptions::default(),
    )
    .unwrap();
    let check = |name: &str, unit: &str, res: f64, f: &dyn Fn(&apex::sim::Sample) -> f64| {
        let (u, rate, v) = independent(&bytes, name);
        assert_eq!(u, unit, "{name}");
        assert_eq!(rate, 50);
        // Value at t = k / 50 against the lap interpolated in time.
        for k in (0..v.len() - 1).step_by(97) {
            let t = k as f64 / 50.0;
            let i = sim.index_at_time(t);
            let (a, b) = (
                &sim.samples[i],
                &sim.samples[(i + 1).min(sim.samples.len() - 1)],
            );
            let w = if b.t_s > a.t_s {
                ((t - a.t_s) / (b.t_s - a.t_s)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let want = f(a) + w * (f(b) - f(a));
            assert!(
                (v[k] - want).abs() <= res / 2.0 + 1e-9,
                "{name} at {t} s: {} vs {want}",
                v[k]
            );
        }
    };
    check("Ground Speed", "km/h", 0.01, &|p| p.v_mps * 3.6);
    check("G Force Lat", "G", 0.001, &|p| p.ay_mps2 / apex::G_MPS2);
    check("Lap Distance", "m", 0.01, &|p| p.s_m);
    check("Slip Angle Front", "deg", 0.01, &|p| p.alpha_f_deg);
    check("Axle Util Rear", "%", 0.1, &|p| p.util_rear * 100.0);
    // And through apex: one complete lap with apex's own channels, the same
    // lap time and the same channels as the CSV of the same lap.
    let v: Value =
        serde_json::from_str(&ok(&["replay", "info", ld.to_str().unwrap(), "--json"])).unwrap();
    assert_eq!(v["split_by"], "ldx beacon markers");
    let lap = &v["laps"][0];
    assert_eq!(lap["complete"], true);
    assert!((lap["lap_time_s"].as_f64().unwrap() - sim.lap_time_s).abs() < 1e-3);
    let maps: Vec<&str> = v["channels"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|c| c["maps_to"].as_str())
        .collect();
    for q in [
        "speed",
        "lat_accel",
        "long_accel",
        "throttle",
        "brake",
        "steering",
        "gear",
        "rpm",
        "distance",
        "alpha_front",
        "alpha_rear",
        "limit",
        "util_front",
        "util_rear",
    ] {
        assert!(maps.contains(&q), "{q} not read back: {maps:?}");
    }
    // Never over an existing file without --force.
    let out = apex(&["sim", "--ld", ld.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--force"));
    ok(&["sim", "--ld", ld.to_str().unwrap(), "--force"]);
}

#[test]
fn export_and_track_from_replay() {
    let d = tmp("export");
    let ld = d.join("club.ld");
    ok(&["sim", "--ld", ld.to_str().unwrap()]);
    let csv = d.join("lap.csv");
    ok(&[
        "replay",
        "export",
        ld.to_str().unwrap(),
        "--to",
        csv.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("s_m,t_s,"));
    let out = apex(&[
        "replay",
        "export",
        ld.to_str().unwrap(),
        "--to",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2), "no overwrite without --force");
    // A track from the recorded lap: apex reads it and drives about the same lap.
    let track = d.join("club-recorded.toml");
    ok(&[
        "track",
        "from-replay",
        ld.to_str().unwrap(),
        "-o",
        track.to_str().unwrap(),
    ]);
    let info: Value =
        serde_json::from_str(&ok(&["track", "info", track.to_str().unwrap(), "--json"])).unwrap();
    assert!(
        (info["length_m"].as_f64().unwrap() - 3856.0).abs() < 10.0,
        "{info}"
    );
    let sim: Value =
        serde_json::from_str(&ok(&["sim", "--track", track.to_str().unwrap(), "--json"])).unwrap();
    let base: Value = serde_json::from_str(&ok(&["sim", "--json"])).unwrap();
    let (a, b) = (
        sim["lap_time_s"].as_f64().unwrap(),
        base["lap_time_s"].as_f64().unwrap(),
    );
    assert!(
        (a - b).abs() / b < 0.02,
        "recorded-line lap {a} vs the club lap {b}"
    );
}

fn bad(path: &Path, bytes: &[u8], want: &str) {
    std::fs::write(path, bytes).unwrap();
    let out = apex(&["replay", "info", path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{}: {err}", path.display());
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(
        err.contains(&path.display().to_string()) && err.contains(want),
        "{err}"
    );
}

#[test]
fn bad_logs_exit_2_with_one_line() {
    let d = tmp("bad");
    let good = {
        let ld = d.join("good.ld");
        ok(&["sim", "--ld", ld.to_str().unwrap()]);
        std::fs::read(&ld).unwrap()
    };
    bad(&d.join("empty.ld"), b"", "empty");
    bad(&d.join("short.ld"), &good[..900], "truncated");
    let mut hostile = good.clone();
    hostile[8..12].copy_from_slice(&0xFFFF_FF00u32.to_le_bytes());
    bad(&d.join("pointer.ld"), &hostile, "past the end");
    // First channel block: 10 million samples, far more than the file holds.
    let meta = u32::from_le_bytes(good[8..12].try_into().unwrap()) as usize;
    let mut long = good.clone();
    long[meta + 12..meta + 16].copy_from_slice(&10_000_000u32.to_le_bytes());
    bad(&d.join("long.ld"), &long, "run past the end");
    let mut zero = good.clone();
    zero[meta + 22..meta + 24].copy_from_slice(&0u16.to_le_bytes());
    bad(&d.join("rate.ld"), &zero, "0 Hz");
    let mut looped = good.clone();
    looped[meta + 4..meta + 8].copy_from_slice(&(meta as u32).to_le_bytes());
    bad(&d.join("loop.ld"), &looped, "loops");
    bad(
        &d.join("nan.csv"),
        b"\"Format\",\"AiM CSV File\"\n\n\"Time\",\"GPS Speed\"\n\"s\",\"km/h\"\n\n\"0.0\",\"10\"\n\"0.1\",\"NaN\"\n\"0.2\",\"12\"\n",
        "NaN",
    );
    bad(
        &d.join("garbage.csv"),
        b"a,b,c\n1,2,3\n",
        "not a replay format",
    );
    // A directory is not a file.
    let out = apex(&["replay", "info", d.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
}
