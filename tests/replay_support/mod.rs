//! Synthetic logger sessions for the replay tests: apex's simulated club
//! lap driven several times (each lap a little slower), sampled at a fixed
//! rate, and written in each logger's layout as the loggers write it.
#![allow(dead_code)]

use apex::sim::Lap;
use std::path::{Path, PathBuf};

/// GPS origin of the synthetic circuit (the club lap's x/y laid here).
pub const LAT0: f64 = 52.07;
pub const LON0: f64 = -1.02;

/// One sampled session.
pub struct Synth {
    pub rate_hz: f64,
    pub t: Vec<f64>,
    pub v: Vec<f64>,
    pub ax: Vec<f64>,
    pub ay: Vec<f64>,
    pub yaw: Vec<f64>,
    pub lat: Vec<f64>,
    pub lon: Vec<f64>,
    pub heading_deg: Vec<f64>,
    pub lap_dist: Vec<f64>,
    pub total_dist: Vec<f64>,
    pub lap_no: Vec<u32>,
    pub throttle: Vec<f64>,
    pub brake: Vec<f64>,
    pub gear: Vec<f64>,
    pub rpm: Vec<f64>,
    /// Start/finish crossings [s].
    pub crossings: Vec<f64>,
    /// Times of the complete laps [s].
    pub lap_times: Vec<f64>,
    pub duration: f64,
    pub lap_length_m: f64,
}

pub fn sim_lap() -> Lap {
    let car = apex::car::CarSpec::default_car().build().unwrap();
    let track = apex::track::default_track();
    apex::sim::simulate(&car, &track, &apex::sim::SimOptions::default()).unwrap()
}

fn lerp_at(lap: &Lap, t: f64) -> apex::sim::Sample {
    let p = &lap.samples;
    let last = p[p.len() - 1];
    let (a, b) = if t >= last.t_s {
        // Between the last station and the line: towards the first station,
        // one lap on.
        let mut b = p[0];
        b.t_s = lap.lap_time_s;
        b.s_m = lap.distance_m;
        (last, b)
    } else {
        let i = p.partition_point(|x| x.t_s <= t).clamp(1, p.len() - 1);
        (p[i - 1], p[i])
    };
    let f = if b.t_s > a.t_s {
        ((t - a.t_s) / (b.t_s - a.t_s)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let l = |x: f64, y: f64| x + f * (y - x);
    let mut s = a;
    s.s_m = l(a.s_m, b.s_m);
    s.x_m = l(a.x_m, b.x_m);
    s.y_m = l(a.y_m, b.y_m);
    s.v_mps = l(a.v_mps, b.v_mps);
    s.ax_mps2 = l(a.ax_mps2, b.ax_mps2);
    s.ay_mps2 = l(a.ay_mps2, b.ay_mps2);
    s.curvature_per_m = l(a.curvature_per_m, b.curvature_per_m);
    s.throttle = l(a.throttle, b.throttle);
    s.brake = l(a.brake, b.brake);
    s.rpm = l(a.rpm, b.rpm);
    s
}

/// `laps` timed laps, with an out-lap (the last 40 % of a lap) before and
/// an in-lap (the first 30 %) after; lap k is driven `1 + 0.01 k` times
/// slower (speeds over, times times the factor).
pub fn session(lap: &Lap, laps: usize, rate_hz: f64) -> Synth {
    let big_t = lap.lap_time_s;
    // Pieces: (factor, local start time, local end time).
    let mut pieces = vec![(1.0, 0.6 * big_t, big_t)];
    for k in 0..laps {
        pieces.push((1.0 + 0.01 * (k + 1) as f64, 0.0, big_t));
    }
    pieces.push((1.05, 0.0, 0.3 * big_t));
    let mut starts = vec![0.0];
    for p in &pieces {
        let last = *starts.last().unwrap();
        starts.push(last + p.0 * (p.2 - p.1));
    }
    let duration = *starts.last().unwrap();
    let crossings: Vec<f64> = starts[1..starts.len() - 1].to_vec();
    let lap_times: Vec<f64> = (1..=laps).map(|k| pieces[k].0 * big_t).collect();
    let n = (duration * rate_hz).floor() as usize + 1;
    let mut s = Synth {
        rate_hz,
        t: Vec::with_capacity(n),
        v: vec![],
        ax: vec![],
        ay: vec![],
        yaw: vec![],
        lat: vec![],
        lon: vec![],
        heading_deg: vec![],
        lap_dist: vec![],
        total_dist: vec![],
        lap_no: vec![],
        throttle: vec![],
        brake: vec![],
        gear: vec![],
        rpm: vec![],
        crossings,
        lap_times,
        duration,
        lap_length_m: lap.distance_m,
    };
    let k_m = 180.0 / std::f64::consts::PI / 6_371_008.8;
    let mut done_dist = 0.0;
    let mut piece_done = vec![0.0; pieces.len()];
    for (k, p) in pieces.iter().enumerate() {
        piece_done[k] = done_dist;
        let d0 = lerp_at(lap, p.1).s_m;
        let d1 = if p.2 >= big_t {
            lap.distance_m
        } else {
            lerp_at(lap, p.2).s_m
        };
        done_dist += d1 - d0;
    }
    for i in 0..n {
        let t = i as f64 / rate_hz;
        let k = (starts.partition_point(|&x| x <= t)).clamp(1, pieces.len()) - 1;
        let (f, l0, _) = pieces[k];
        let local = l0 + (t - starts[k]) / f;
        let p = lerp_at(lap, local.min(big_t));
        let v = p.v_mps / f;
        s.t.push(t);
        s.v.push(v);
        s.ax.push(p.ax_mps2 / (f * f));
        s.ay.push(p.ay_mps2 / (f * f));
        s.yaw.push(v * p.curvature_per_m);
        s.lat.push(LAT0 + p.y_m * k_m);
        s.lon.push(LON0 + p.x_m * k_m / (LAT0.to_radians()).cos());
        s.heading_deg.push(0.0);
        s.lap_dist.push(p.s_m);
        s.total_dist
            .push(piece_done[k] + p.s_m - lerp_at(lap, l0).s_m);
        s.lap_no.push(k as u32);
        s.throttle.push(p.throttle);
        s.brake.push(p.brake);
        s.gear.push(p.gear as f64);
        s.rpm.push(p.rpm);
    }
    s
}

fn clock(t: f64) -> String {
    let m = (t / 60.0).floor();
    format!("{}:{:06.3}", m as i64, t - 60.0 * m)
}

/// AiM RaceStudio CSV: quoted preamble, blank, names, units, blank, data.
pub fn aim_csv(s: &Synth) -> String {
    let mut o = String::new();
    let q = |x: &str| format!("\"{x}\"");
    o.push_str("\"Format\",\"AiM CSV File\"\r\n\"Session\",\"Club\"\r\n\"Vehicle\",\"GT3\"\r\n\"Racer\",\"Test Driver\"\r\n\"Championship\",\"\"\r\n\"Comment\",\"\"\r\n\"Date\",\"Saturday, May 31, 2025\"\r\n\"Time\",\"5:19 PM\"\r\n");
    o.push_str(&format!(
        "\"Sample Rate\",\"{}\"\r\n\"Duration\",\"{:.3}\"\r\n\"Segment\",\"Session\"\r\n",
        s.rate_hz, s.duration
    ));
    let mut ends: Vec<f64> = s.crossings.clone();
    ends.push(s.duration);
    o.push_str("\"Beacon Markers\"");
    for e in &ends {
        o.push_str(&format!(",\"{e:.3}\""));
    }
    o.push_str("\r\n\"Segment Times\"");
    let mut prev = 0.0;
    for e in &ends {
        o.push_str(&format!(",\"{}\"", clock(e - prev)));
        prev = *e;
    }
    o.push_str("\r\n\r\n");
    let names = [
        "Time",
        "GPS Speed",
        "GPS LatAcc",
        "GPS LonAcc",
        "GPS Latitude",
        "GPS Longitude",
        "RPM",
        "Distance on GPS Speed",
    ];
    let units = ["s", "km/h", "g", "g", "deg", "deg", "rpm", "m"];
    o.push_str(&names.map(q).join(","));
    o.push_str("\r\n");
    o.push_str(&units.map(q).join(","));
    o.push_str("\r\n\r\n");
    for i in 0..s.t.len() {
        let row = [
            format!("{:.3}", s.t[i]),
            format!("{:.2}", s.v[i] * 3.6),
            format!("{:.3}", s.ay[i] / 9.80665),
            format!("{:.3}", s.ax[i] / 9.80665),
            format!("{:.8}", s.lat[i]),
            format!("{:.8}", s.lon[i]),
            format!("{:.0}", s.rpm[i]),
            format!("{:.2}", s.total_dist[i]),
        ];
        o.push_str(&row.iter().map(|c| q(c)).collect::<Vec<_>>().join(","));
        o.push_str("\r\n");
    }
    o
}

/// RaceChrono CSV v3: banner, `Format,3`, preamble, three header rows,
/// sparse rows (GPS every other row).
pub fn racechrono_csv(s: &Synth) -> String {
    let mut o = String::new();
    o.push_str("This file is created using RaceChrono Pro v10.1.3 ( http://racechrono.com/ ).\nFormat,3\nSession title,\"Club test\"\nSession type,Lap timing\nTrack name,\"Club\"\nDriver name,\nCreated,04/08/2026,13:14\nNote,\n\n");
    o.push_str("timestamp,fragment_id,lap_number,elapsed_time,distance_traveled,accuracy,altitude,bearing,latitude,longitude,satellites,speed,lateral_acc,longitudinal_acc,speed\n");
    o.push_str("unix time,,,s,m,m,m,deg,deg,deg,sats,m/s,G,G,m/s\n");
    o.push_str(",,,,,100: gps,100: gps,100: gps,100: gps,100: gps,100: gps,100: gps,calc,calc,300: canbus\n");
    for i in 0..s.t.len() {
        let gps = i % 2 == 0;
        let lap = if s.lap_no[i] == 0 {
            String::new()
        } else {
            s.lap_no[i].to_string()
        };
        let g = |x: String| if gps { x } else { String::new() };
        o.push_str(&format!(
            "{:.3},0,{lap},{:.3},{:.2},{},{},{},{},{},{},{},{:.3},{:.3},{:.2}\n",
            1_754_000_000.0 + s.t[i],
            s.t[i],
            s.total_dist[i],
            g("1.0".into()),
            g("100.0".into()),
            g("0.0".into()),
            g(format!("{:.8}", s.lat[i])),
            g(format!("{:.8}", s.lon[i])),
            g("12".into()),
            g(format!("{:.3}", s.v[i])),
            s.ay[i] / 9.80665,
            s.ax[i] / 9.80665,
            s.v[i] * 0.97,
        ));
    }
    o
}

/// TrackAddict CSV: comments, header, rows with GPS_Update, `# Lap N:`
/// lines where each lap ends, `# Session End`. Accel X positive braking.
pub fn trackaddict_csv(s: &Synth) -> String {
    let mut o = String::from(
        "# RaceRender Data: TrackAddict 4.8.0 on iOS 15.5 [iPhone12,1] (Mode: 0)\n# Vehicle: 2019 Test Car\n# GPS: iOS; Type: 1\n",
    );
    o.push_str("\"Time\",\"UTC Time\",\"Lap\",\"GPS_Update\",\"GPS_Delay\",\"Latitude\",\"Longitude\",\"Altitude (m)\",\"Speed (MPH)\",\"Heading\",\"Accuracy (m)\",\"Accel X\",\"Accel Y\",\"Accel Z\"\n");
    let mut next = 0usize;
    let (mut la, mut lo, mut sp) = (s.lat[0], s.lon[0], s.v[0]);
    let mut prev_t = 0.0;
    for i in 0..s.t.len() {
        while next < s.crossings.len() && s.t[i] > s.crossings[next] {
            let start = if next == 0 {
                0.0
            } else {
                s.crossings[next - 1]
            };
            let lt = s.crossings[next] - start;
            let m = (lt / 60.0).floor();
            o.push_str(&format!(
                "# Lap {}: 00:{:02}:{:06.3}\n",
                next,
                m as i64,
                lt - 60.0 * m
            ));
            let _ = prev_t;
            next += 1;
        }
        let fix = i % 2 == 0;
        if fix {
            la = s.lat[i];
            lo = s.lon[i];
            sp = s.v[i];
        }
        o.push_str(&format!(
            "{:.3},{:.3},{},{},0.1,{:.9},{:.9},100.0,{:.2},0.0,3.0,{:.3},{:.3},1.000\n",
            s.t[i],
            1_654_012_345.0 + s.t[i],
            s.lap_no[i],
            if fix { 1 } else { 0 },
            la,
            lo,
            sp / 0.44704,
            -s.ax[i] / 9.80665,
            s.ay[i] / 9.80665,
        ));
        prev_t = s.t[i];
    }
    o.push_str("# Session End\n");
    o
}

/// VBOX `.vbo`: date line, sections, minutes, longitude positive West,
/// a `[laptiming]` start line across the path at the first crossing.
pub fn vbo(s: &Synth) -> String {
    let mut o = String::from(
        "File created on 24/05/2026 at 13:30:00\n\n[header]\nsatellites\ntime\nlatitude\nlongitude\nvelocity kmh\nheading\nheight\nvertical velocity kmh\nLongAcc\nLatAcc\n\n[channel units]\ng\ng\n\n[comments]\nsynthetic session\n\n",
    );
    // Start line: 40 m across the path at the first crossing.
    let i = (s.crossings[0] * s.rate_hz).round() as usize;
    let (dlat, dlon) = (s.lat[i + 1] - s.lat[i - 1], s.lon[i + 1] - s.lon[i - 1]);
    let c = LAT0.to_radians().cos();
    let (ex, ny) = (dlon * c, dlat);
    let len = ex.hypot(ny);
    let (px, py) = (-ny / len, ex / len);
    let half = 20.0 * 180.0 / std::f64::consts::PI / 6_371_008.8;
    let (la1, lo1) = (s.lat[i] + py * half, s.lon[i] + px * half / c);
    let (la2, lo2) = (s.lat[i] - py * half, s.lon[i] - px * half / c);
    o.push_str(&format!(
        "[laptiming]\nStart   {:+012.5} {:+012.5} {:+012.5} {:+012.5} ¬ Start / Finish\n\n",
        -lo1 * 60.0,
        la1 * 60.0,
        -lo2 * 60.0,
        la2 * 60.0
    ));
    o.push_str("[column names]\nsats time lat long velocity heading height vert-vel longacc latacc\n\n[data]\n");
    for i in 0..s.t.len() {
        let tod = 12.0 * 3600.0 + 34.0 * 60.0 + s.t[i];
        let (h, m) = ((tod / 3600.0).floor(), ((tod % 3600.0) / 60.0).floor());
        let sec = tod - h * 3600.0 - m * 60.0;
        o.push_str(&format!(
            "011 {:02}{:02}{:06.3} {:+012.5} {:+012.5} {:07.3} 000.00 +00100.00 +000.000 {:+.3} {:+.3}\n",
            h as i64,
            m as i64,
            sec,
            s.lat[i] * 60.0,
            -s.lon[i] * 60.0,
            s.v[i] * 3.6,
            s.ax[i] / 9.80665,
            s.ay[i] / 9.80665,
        ));
    }
    o
}

/// A MoTeC `.ld` as an i2 logger lays it out (16-bit channels at their
/// own rates, a `Lap Distance` reset at each crossing), through apex's
/// writer, plus the `.ldx` of its beacons.
pub fn motec(s: &Synth) -> (Vec<u8>, String) {
    use apex::replay::motec::{WriteChannel, WriteMeta, write_ld, write_ldx};
    let every = |k: usize, v: &[f64]| v.iter().step_by(k).copied().collect::<Vec<f64>>();
    let r = s.rate_hz as u16;
    let ch = |name: &str, unit: &str, rate: u16, dec: i16, v: Vec<f64>| WriteChannel {
        name: name.into(),
        short_name: name.chars().take(7).collect(),
        unit: unit.into(),
        rate_hz: rate,
        dec,
        values: v,
    };
    let kph: Vec<f64> = s.v.iter().map(|v| v * 3.6).collect();
    let lat_g: Vec<f64> = s.ay.iter().map(|a| a / 9.80665).collect();
    let long_g: Vec<f64> = s.ax.iter().map(|a| a / 9.80665).collect();
    let yaw: Vec<f64> = s.yaw.iter().map(|y| y.to_degrees()).collect();
    let chans = vec![
        ch("Ground Speed", "km/h", r, 1, kph),
        ch("G Force Lat", "G", r, 2, lat_g),
        ch("G Force Long", "G", r, 2, long_g),
        ch("Gyro Yaw Velocity", "deg/s", r, 1, yaw),
        ch("Engine RPM", "rpm", r / 2, 0, every(2, &s.rpm)),
        ch("Lap Distance", "m", r / 10, 0, every(10, &s.lap_dist)),
        ch(
            "Throttle Pos",
            "%",
            r,
            1,
            s.throttle.iter().map(|x| x * 100.0).collect(),
        ),
    ];
    let meta = WriteMeta {
        driver: "Test Driver".into(),
        vehicle: "GT3".into(),
        venue: "Club".into(),
        event: "test day".into(),
        session: "1".into(),
        comment: "synthetic".into(),
        date: "23/11/2025".into(),
        time: "09:53:00".into(),
    };
    (write_ld(&meta, &chans), write_ldx(&s.crossings, None))
}

/// Any CSV (for `--map`): semicolon, decimal comma, ms times.
pub fn custom_csv(s: &Synth) -> (String, String) {
    let mut o =
        String::from("Zeit;Geschw;QuerG;LaengsG;Breite;Laenge;Runde\nms;kmh;g;g;deg;deg;\n");
    for i in 0..s.t.len() {
        o.push_str(
            &format!(
                "{:.0};{:.2};{:.3};{:.3};{:.8};{:.8};{}\n",
                s.t[i] * 1000.0,
                s.v[i] * 3.6,
                s.ay[i] / 9.80665,
                s.ax[i] / 9.80665,
                s.lat[i],
                s.lon[i],
                s.lap_no[i]
            )
            .replace('.', ","),
        );
    }
    let map = "delimiter = \";\"\ndecimal = \",\"\nheader_row = 1\ndata_row = 3\nvenue = \"Club\"\n\n[columns]\ntime = { column = \"Zeit\", unit = \"ms\" }\nspeed = { column = \"Geschw\", unit = \"km/h\" }\nlat_accel = { column = \"QuerG\", unit = \"g\" }\nlong_accel = { column = \"LaengsG\", unit = \"g\" }\nlatitude = { column = \"Breite\", unit = \"deg\" }\nlongitude = { column = \"Laenge\", unit = \"deg\" }\nlap_number = { column = \"Runde\" }\n".to_string();
    (o, map)
}

/// MoTeC's own sample log (Calder Park, 23/11/2005), as the motec-i2 crate
/// ships it in its package; found in cargo's registry, not in this repo.
/// Absent, the caller skips (and says so), except under `CI=true`, where
/// it must be there (motec-i2 is a dev-dependency).
pub fn motec_sample() -> Option<PathBuf> {
    let home = std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| Path::new(&h).join(".cargo")))?;
    let reg = home.join("registry/src");
    let found = std::fs::read_dir(&reg).ok()?.flatten().find_map(|d| {
        let p = d.path().join("motec-i2-0.2.0/samples/Sample1.ld");
        p.exists().then_some(p)
    });
    if found.is_none() {
        eprintln!(
            "skipped: motec-i2's samples/Sample1.ld not found under {}",
            reg.display()
        );
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "the MoTeC sample is missing under CI"
        );
    }
    found
}

/// Run the apex binary with `args`.
pub fn apex(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_apex"))
        .args(args)
        .output()
        .expect("run apex")
}

/// Run apex, assert it succeeded, and return its standard output.
pub fn ok(args: &[&str]) -> String {
    let out = apex(args);
    assert!(
        out.status.success(),
        "apex {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// A fresh, empty temporary folder `apex-{prefix}-{pid}-{name}`.
pub fn tmp_dir(prefix: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("apex-{prefix}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
