//! Malformed track files give an `InputError` naming the file and the row
//! (or key); nothing panics. Smooth curvature survives point noise.

use apex::track::{self, LoadOptions};
use std::f64::consts::PI;

/// A centreline CSV of an oval-ish closed curve with `n` points.
fn centreline(n: usize) -> Vec<String> {
    let mut rows = vec!["# x_m,y_m,w_tr_right_m,w_tr_left_m".to_string()];
    for i in 0..n {
        let t = i as f64 / n as f64 * 2.0 * PI;
        let (x, y) = (300.0 * t.cos(), 120.0 * t.sin());
        rows.push(format!("{x:.4},{y:.4},5.0,5.0"));
    }
    rows
}

fn parse(file: &str, rows: &[String]) -> Result<track::Track, apex::InputError> {
    track::from_text(file, &rows.join("\n"), &LoadOptions::default())
}

#[test]
fn a_bad_number_names_its_row() {
    let mut rows = centreline(900);
    // Row numbers are file lines: the header is row 1.
    rows[811] = "12.5,abc,5.0,5.0".to_string();
    let e = parse("bad.csv", &rows).unwrap_err();
    assert_eq!((e.file.as_str(), e.place.as_str()), ("bad.csv", "row 812"));
    assert!(
        e.message.contains("y_m") && e.message.contains("abc"),
        "{e}"
    );
}

#[test]
fn non_finite_negative_width_short_and_missing_columns_are_rejected() {
    let mut rows = centreline(100);
    rows[5] = "NaN,1.0,5.0,5.0".to_string();
    let e = parse("nan.csv", &rows).unwrap_err();
    assert_eq!(e.place, "row 6");
    assert!(e.message.contains("not finite"), "{e}");

    let mut rows = centreline(100);
    rows[40] = "1.0,inf,5.0,5.0".to_string();
    assert_eq!(parse("inf.csv", &rows).unwrap_err().place, "row 41");

    let mut rows = centreline(100);
    rows[17] = rows[17].replace(",5.0,5.0", ",-1.5,5.0");
    let e = parse("neg.csv", &rows).unwrap_err();
    assert_eq!(e.place, "row 18");
    assert!(
        e.message.contains("w_tr_right_m") && e.message.contains("negative"),
        "{e}"
    );

    let mut rows = centreline(100);
    rows[30] = "1.0,2.0".to_string();
    let e = parse("cols.csv", &rows).unwrap_err();
    assert_eq!(e.place, "row 31");
    assert!(e.message.contains("expected 4 columns"), "{e}");

    let rows = centreline(2);
    let e = parse("short.csv", &rows).unwrap_err();
    assert!(e.message.contains("at least 3"), "{e}");
    let e = parse("empty.csv", &["# x_m,y_m".to_string()]).unwrap_err();
    assert!(e.message.contains("at least 3"), "{e}");
}

#[test]
fn a_self_crossing_centreline_names_the_rows() {
    let mut rows = centreline(200);
    // Swap two neighbouring points: the line folds into a bow-tie.
    rows.swap(50, 51);
    let e = parse("cross.csv", &rows).unwrap_err();
    assert!(e.place.starts_with("rows "), "{e}");
    assert!(e.message.contains("crosses itself"), "{e}");
    let cited: Vec<usize> = e
        .place
        .trim_start_matches("rows ")
        .split('-')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(cited.iter().all(|r| (48..=54).contains(r)), "{e}");
}

#[test]
fn a_figure_eight_crossing_at_a_bridge_is_allowed() {
    // Lemniscate of Gerono, 400 m across: the two lobes cross at right
    // angles far apart along the lap, like Suzuka's bridge.
    let mut rows = vec!["# x_m,y_m".to_string()];
    for i in 0..600 {
        let t = i as f64 / 600.0 * 2.0 * PI;
        rows.push(format!(
            "{:.4},{:.4}",
            200.0 * t.sin(),
            200.0 * t.sin() * t.cos()
        ));
    }
    let t = parse("eight.csv", &rows).unwrap();
    assert!(t.closed);
}

#[test]
fn unknown_files_and_openlap_errors_are_input_errors() {
    let e =
        track::from_text("notes.csv", "hello,world\n1,2\n", &LoadOptions::default()).unwrap_err();
    assert!(e.message.contains("unknown track file"), "{e}");
    let head = "Format,OpenTRACK\nName,X\nConfig,Open\nDistance,Speed,Yaw Velocity,Lateral Acceleration,Elevation,Banking,Grip Factor,Sector\nm,km/h,deg/s,G,m,deg,,\n";
    let e = track::from_text(
        "log.csv",
        &format!("{head}0,50,1,0.1,10,0,1,1\n1,50,x,0.1,10,0,1,1\n"),
        &LoadOptions::default(),
    )
    .unwrap_err();
    assert_eq!(e.place, "row 7");
    let e = track::from_text(
        "log.csv",
        &format!("{head}0,50,1,0.1,10,0,1,1\n5,50,1,0.1,10,0,1,1\n3,50,1,0.1,10,0,1,1\n"),
        &LoadOptions::default(),
    )
    .unwrap_err();
    assert_eq!(e.place, "row 8");
    assert!(e.message.contains("must not decrease"), "{e}");
    let e = track::from_text(
        "log.csv",
        &head.replace("m,km/h", "furlong,km/h"),
        &LoadOptions::default(),
    )
    .unwrap_err();
    assert!(e.message.contains("furlong"), "{e}");
}

#[test]
fn truncated_and_garbled_files_never_panic() {
    let csv = centreline(150).join("\n");
    let toml = track::EMBEDDED_TRACKS[0].1;
    let log = {
        let mut s = String::from(
            "Format,OpenTRACK\nName,X\nConfig,Closed\nDistance,Speed,Yaw Velocity,Lateral Acceleration,Elevation,Banking,Grip Factor,Sector\nm,km/h,deg/s,G,m,deg,,\n",
        );
        for i in 0..300 {
            s.push_str(&format!(
                "{i},80,{:.2},0.5,100,0,1,1\n",
                10.0 * (i as f64 / 30.0).sin()
            ));
        }
        s
    };
    for (name, text) in [
        ("t.csv", csv.as_str()),
        ("t.toml", toml),
        ("l.csv", log.as_str()),
    ] {
        let bytes = text.as_bytes();
        for cut in (0..bytes.len()).step_by(bytes.len() / 97 + 1) {
            let part = String::from_utf8_lossy(&bytes[..cut]).into_owned();
            let _ = track::from_text(name, &part, &LoadOptions::default());
            // Flip a character in the middle of the kept part too.
            let mut b = part.into_bytes();
            if !b.is_empty() {
                let m = b.len() / 2;
                b[m] = b'#';
            }
            let _ = track::from_text(name, &String::from_utf8_lossy(&b), &LoadOptions::default());
        }
    }
}

#[test]
fn point_noise_does_not_make_curvature_spikes() {
    // A 50 m circle sampled every ~2 m with +-5 cm deterministic noise.
    let n = 157;
    let mut rows = vec!["# x_m,y_m".to_string()];
    let mut seed = 12345u64;
    let mut noise = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 0.1
    };
    for i in 0..n {
        let t = i as f64 / n as f64 * 2.0 * PI;
        rows.push(format!(
            "{:.4},{:.4}",
            50.0 * t.cos() + noise(),
            50.0 * t.sin() + noise()
        ));
    }
    let t = parse("noisy.csv", &rows).unwrap();
    assert!(t.closed);
    // Raw second differences of this noise would put curvature errors of
    // order 0.05 m / (2 m)^2 = 0.0125 1/m, 60 % of 1/R; the spline fit plus
    // smoothing keeps every station within 5 % of 1/R.
    for s in &t.stations {
        assert!(
            (s.curvature_per_m * 50.0 - 1.0).abs() < 0.05,
            "s {:.1}: kappa {:.5}",
            s.s_m,
            s.curvature_per_m
        );
    }
    assert!((t.length_m - 2.0 * PI * 50.0).abs() < 0.5, "{}", t.length_m);
}

#[test]
fn an_open_centreline_gives_an_open_racing_line_inside_its_width() {
    // A U: 200 m straight, a 50 m-radius half circle, 200 m back; the ends
    // are 100 m apart, far more than the 4 m point spacing, so it is open.
    let mut rows = vec!["# x_m,y_m,w_tr_right_m,w_tr_left_m".to_string()];
    let total = 400.0 + PI * 50.0;
    let n = (total / 4.0) as usize;
    for i in 0..=n {
        let u = i as f64 / n as f64 * total;
        let (x, y) = if u < 200.0 {
            (u, 0.0)
        } else if u < 200.0 + PI * 50.0 {
            let a = (u - 200.0) / 50.0;
            (200.0 + 50.0 * a.sin(), 50.0 - 50.0 * a.cos())
        } else {
            (200.0 - (u - 200.0 - PI * 50.0), 100.0)
        };
        rows.push(format!("{x:.4},{y:.4},5.0,5.0"));
    }
    let imp =
        track::tum::import_centreline("u.csv", &rows.join("\n"), &LoadOptions::default()).unwrap();
    let (cl, rl) = (&imp.centreline, &imp.raceline);
    assert!(!cl.closed && !rl.closed);
    assert!(rl.length_m < cl.length_m);
    let e = |t: &track::Track| track::geometry::curvature_energy(&t.stations, t.length_m, false);
    assert!(e(rl) < e(cl));
    // Widths to the edges stay at least half the car (1 m) everywhere.
    for s in &rl.stations {
        assert!(
            s.width_left_m >= 1.0 - 0.05 && s.width_right_m >= 1.0 - 0.05,
            "{s:?}"
        );
    }
    // The line takes the inside (left) of the left-hand half circle.
    let apex = rl.stations.iter().min_by(|a, b| {
        let d = |s: &track::Station| (s.x_m - 200.0).hypot(s.y_m - 50.0);
        d(a).total_cmp(&d(b))
    });
    let apex = apex.unwrap();
    assert!(apex.width_left_m < 2.0, "apex {apex:?}");
}

/// Monza's centreline (the TUM database, used by path only), or `None` (the
/// test prints that it skipped) when the shared data folder is absent.
fn monza_rows() -> Option<Vec<String>> {
    let f = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/tumftm-racetrack-database/tracks/Monza.csv");
    match std::fs::read_to_string(&f) {
        Ok(t) => Some(t.lines().map(str::to_string).collect()),
        Err(_) => {
            assert!(
                std::env::var("CI").map_or(true, |v| v != "true"),
                "{} missing while CI=true",
                f.display()
            );
            eprintln!("skipped: {} not found", f.display());
            None
        }
    }
}

#[test]
fn extra_columns_are_rejected_naming_the_row_and_the_columns() {
    let mut rows = centreline(100);
    rows[30] = "1.0,2.0,5.0,5.0,7.0".to_string();
    let e = parse("wide.csv", &rows).unwrap_err();
    assert_eq!((e.file.as_str(), e.place.as_str()), ("wide.csv", "row 31"));
    assert!(
        e.message
            .contains("expected 4 columns (x_m,y_m,w_tr_right_m,w_tr_left_m), found 5"),
        "{e}"
    );
    // A racing line takes exactly x_m,y_m.
    let mut rows = vec!["# x_m,y_m".to_string()];
    for i in 0..100 {
        let t = i as f64 / 100.0 * 2.0 * PI;
        rows.push(format!("{:.4},{:.4}", 100.0 * t.cos(), 100.0 * t.sin()));
    }
    rows[12] = format!("{},5.0", rows[12]);
    let e = parse("rl.csv", &rows).unwrap_err();
    assert_eq!(e.place, "row 13");
    assert!(
        e.message.contains("expected 2 columns (x_m,y_m), found 3"),
        "{e}"
    );
}

#[test]
fn an_outlier_point_names_its_row() {
    let Some(mut rows) = monza_rows() else { return };
    // Row 40 (file line) about 190 m off the line.
    rows[39] = "1,2,3,4".to_string();
    let e = parse("Monza.csv", &rows).unwrap_err();
    assert_eq!((e.file.as_str(), e.place.as_str()), ("Monza.csv", "row 40"));
    assert!(
        e.message.contains("outlier") && e.message.contains("10x the median point spacing"),
        "{e}"
    );
    // The same on a synthetic lap, and on its first row (where the stray
    // point makes the lap look open).
    let mut rows = centreline(300);
    rows[100] = "0.0,0.0,5.0,5.0".to_string();
    assert_eq!(parse("o.csv", &rows).unwrap_err().place, "row 101");
    let mut rows = centreline(300);
    rows[1] = "0.0,0.0,5.0,5.0".to_string();
    assert_eq!(parse("o.csv", &rows).unwrap_err().place, "row 2");
    // A sparse straight (one point every 100 m between 1 m spacing) is no
    // outlier: it lies between its neighbours.
    let mut rows = vec!["# x_m,y_m,w_tr_right_m,w_tr_left_m".to_string()];
    for i in 0..50 {
        rows.push(format!("{i}.0,0.0,5.0,5.0"));
    }
    for x in [150.0, 250.0, 350.0] {
        rows.push(format!("{x},0.0,5.0,5.0"));
    }
    for i in 0..50 {
        rows.push(format!("{}.0,0.0,5.0,5.0", 400 + i));
    }
    let t = parse("sparse.csv", &rows).unwrap();
    assert!(!t.closed);
}

#[test]
fn a_lap_smaller_than_the_smoothing_keeps_is_rejected() {
    // A 3 m circle (lap 18.8 m), 100 points, widths 5/5.
    let mut rows = vec!["# x_m,y_m,w_tr_right_m,w_tr_left_m".to_string()];
    for i in 0..100 {
        let t = i as f64 / 100.0 * 2.0 * PI;
        rows.push(format!("{:.5},{:.5},5,5", 3.0 * t.cos(), 3.0 * t.sin()));
    }
    let e = parse("tiny.csv", &rows).unwrap_err();
    assert_eq!(e.file, "tiny.csv");
    assert!(
        e.message.contains("18.8 m long") && e.message.contains("minimum is 120 m"),
        "{e}"
    );
    // The same circle as a racing line.
    let rl: Vec<String> = std::iter::once("# x_m,y_m".to_string())
        .chain(
            rows[1..]
                .iter()
                .map(|r| r.trim_end_matches(",5,5").to_string()),
        )
        .collect();
    let e = parse("tiny_rl.csv", &rl).unwrap_err();
    assert!(e.message.contains("minimum is 120 m"), "{e}");
    // An open zig-zag of 2 m teeth: long enough, but smoothing flattens
    // it to a straight line, losing far more than 5 % of the length.
    let mut rows = vec!["# x_m,y_m".to_string()];
    for i in 0..200 {
        rows.push(format!(
            "{}.0,{}",
            2 * i,
            if i % 2 == 0 { 0.0 } else { 2.0 }
        ));
    }
    let e = parse("zigzag.csv", &rows).unwrap_err();
    assert_eq!(e.file, "zigzag.csv");
    assert!(
        e.message.contains("smoothing shortens") && e.message.contains("at least 95 %"),
        "{e}"
    );
}

#[test]
fn a_row_narrower_than_the_car_and_margins_is_rejected() {
    let Some(mut rows) = monza_rows() else { return };
    let f: Vec<&str> = rows[19].split(',').collect();
    rows[19] = format!("{},{},0,0", f[0], f[1]);
    let e = parse("Monza.csv", &rows).unwrap_err();
    assert_eq!((e.file.as_str(), e.place.as_str()), ("Monza.csv", "row 20"));
    assert!(
        e.message.contains("usable width")
            && e.message.contains("car width 2 m")
            && e.message.contains("2 x 0.3 m")
            && e.message.contains(">= 0"),
        "{e}"
    );
    // 2.6 m exactly is enough for the default 2.0 m car; a 3 m car is not.
    let mut rows = centreline(200);
    rows[50] = rows[50].replace(",5.0,5.0", ",1.3,1.3");
    parse("narrow.csv", &rows).unwrap();
    let wide = LoadOptions {
        vehicle_width_m: 3.0,
        ..LoadOptions::default()
    };
    let e = track::from_text("narrow.csv", &rows.join("\n"), &wide).unwrap_err();
    assert_eq!(e.place, "row 51");
    assert!(e.message.contains("at least 3.60 m wide"), "{e}");
}
