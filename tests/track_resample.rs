//! `Track::resampled` (issue 8, speed): the resampler walks the source
//! stations with cursors instead of a binary search per station and copies
//! only the track's metadata; every resampled station must be the one the
//! straightforward implementation (kept here as the reference, as it was
//! before) gives, float for float.

use apex::track::{Station, Track};
use std::path::PathBuf;

/// The resampler as it was (binary search per turn, `rem_euclid`,
/// `floor`, the whole track cloned): the reference.
fn reference(tr: &Track, step_m: f64) -> Track {
    let src = &tr.stations;
    if src.len() < 2 || step_m <= 0.0 || !step_m.is_finite() {
        return tr.clone();
    }
    let segments = ((tr.length_m / step_m)
        .ceil()
        .min(apex::track::checks::MAX_STATIONS as f64) as usize)
        .max(if tr.closed { 3 } else { 1 });
    let ds = tr.length_m / segments as f64;
    let count = if tr.closed { segments } else { segments + 1 };
    let mut cum = vec![0.0];
    let mut t = 0.0;
    for j in 0..src.len() {
        let (sb, kb) = match src.get(j + 1) {
            Some(b) => (b.s_m, b.curvature_per_m),
            None if tr.closed => (tr.length_m, src[0].curvature_per_m),
            None => break,
        };
        let a = &src[j];
        t += 0.5 * (a.curvature_per_m + kb) * (sb - a.s_m).max(0.0);
        cum.push(t);
    }
    let turn_at = |s: f64| {
        let len = tr.length_m;
        let (s, laps) = if tr.closed && len > 0.0 {
            let l = (s / len).floor();
            (s - l * len, l)
        } else {
            (s.clamp(0.0, len), 0.0)
        };
        let j = src.partition_point(|p| p.s_m <= s).saturating_sub(1);
        let a = &src[j];
        let (sb, kb) = match src.get(j + 1) {
            Some(b) => (b.s_m, b.curvature_per_m),
            None if tr.closed => (len, src[0].curvature_per_m),
            None => (a.s_m, a.curvature_per_m),
        };
        let x = (s - a.s_m).max(0.0);
        let slope = if sb > a.s_m {
            (kb - a.curvature_per_m) / (sb - a.s_m)
        } else {
            0.0
        };
        let total = cum.last().copied().unwrap_or(0.0);
        cum[j] + a.curvature_per_m * x + 0.5 * slope * x * x + laps * total
    };
    let mean_curvature = |s: f64| {
        let (lo, hi) = if tr.closed {
            (s - 0.5 * ds, s + 0.5 * ds)
        } else {
            ((s - 0.5 * ds).max(0.0), (s + 0.5 * ds).min(tr.length_m))
        };
        if hi > lo {
            (turn_at(hi) - turn_at(lo)) / (hi - lo)
        } else {
            0.0
        }
    };
    let mut out = Vec::with_capacity(count);
    let mut j = 0usize;
    for i in 0..count {
        let s = (i as f64 * ds).min(tr.length_m);
        while j + 1 < src.len() && src[j + 1].s_m <= s {
            j += 1;
        }
        let a = &src[j];
        let (b, sb) = if j + 1 < src.len() {
            (&src[j + 1], src[j + 1].s_m)
        } else if tr.closed {
            (&src[0], tr.length_m)
        } else {
            (a, a.s_m)
        };
        let f = if sb > a.s_m {
            ((s - a.s_m) / (sb - a.s_m)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let lerp = |u: f64, v: f64| u + f * (v - u);
        let dh = (b.heading_rad - a.heading_rad + std::f64::consts::PI)
            .rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI;
        out.push(Station {
            s_m: s,
            x_m: lerp(a.x_m, b.x_m),
            y_m: lerp(a.y_m, b.y_m),
            heading_rad: a.heading_rad + f * dh,
            curvature_per_m: mean_curvature(s),
            grade: lerp(a.grade, b.grade),
            banking_rad: lerp(a.banking_rad, b.banking_rad),
            z_m: lerp(a.z_m, b.z_m),
            width_left_m: lerp(a.width_left_m, b.width_left_m),
            width_right_m: lerp(a.width_right_m, b.width_right_m),
            grip_factor: lerp(a.grip_factor, b.grip_factor),
        });
    }
    Track {
        stations: out,
        ..tr.clone()
    }
}

fn bits(s: &Station) -> [u64; 11] {
    s.values().map(f64::to_bits)
}

/// Every field of `got` is `want`'s, floats compared bit for bit.
fn assert_same(got: &Track, want: &Track, what: &str) {
    assert_eq!(got.name, want.name, "{what}");
    assert_eq!(got.source, want.source, "{what}");
    assert_eq!(got.closed, want.closed, "{what}");
    assert_eq!(got.length_m.to_bits(), want.length_m.to_bits(), "{what}");
    assert_eq!(
        got.start_speed_mps.to_bits(),
        want.start_speed_mps.to_bits(),
        "{what}"
    );
    let opt = |x: Option<f64>| x.map(f64::to_bits);
    assert_eq!(
        opt(got.raceline_length_m),
        opt(want.raceline_length_m),
        "{what}"
    );
    assert_eq!(
        opt(got.centreline_length_m),
        opt(want.centreline_length_m),
        "{what}"
    );
    let sec = |t: &Track| t.sectors_m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(sec(got), sec(want), "{what}");
    assert_eq!(got.stations.len(), want.stations.len(), "{what}");
    for (i, (a, b)) in got.stations.iter().zip(&want.stations).enumerate() {
        assert_eq!(bits(a), bits(b), "{what}: station {i}: {a:?} vs {b:?}");
    }
}

/// Steps finer and coarser than the sources' (about 1 m), one that does
/// not divide any length, one longer than every track, and the refused
/// ones (the track comes back unchanged).
const STEPS: [f64; 10] = [0.3, 1.0, 2.5, 3.7, 5.0, 10.0, 50.0, 1e4, 0.0, f64::NAN];

fn check(tracks: &[Track]) {
    for tr in tracks {
        for step in STEPS {
            let what = format!("{} at {step} m", tr.source);
            assert_same(&tr.resampled(step), &reference(tr, step), &what);
        }
    }
}

/// Curvature that changes sign and size along the line, with grade,
/// banking, widths and grip varying, so every interpolated field is
/// exercised.
fn wavy(closed: bool) -> Track {
    let k: Vec<f64> = (0..400)
        .map(|i| 0.02 * (i as f64 * 0.07).sin() + 0.01 * (i as f64 * 0.31).cos())
        .collect();
    let mut t = Track::from_curvature("wavy", closed, 0.75, &k);
    for (i, st) in t.stations.iter_mut().enumerate() {
        let u = i as f64 * 0.05;
        st.grade = 0.03 * u.sin();
        st.banking_rad = 0.05 * (0.7 * u).cos();
        st.z_m = 2.0 * (0.3 * u).sin();
        st.width_left_m = 5.0 + u.cos();
        st.width_right_m = 6.0 + (1.3 * u).sin();
        st.grip_factor = 1.0 + 0.1 * (0.2 * u).sin();
    }
    t.sectors_m = vec![100.0, 200.0];
    t
}

/// The shipped tracks and generated ones (closed and open, headings past
/// many turns), plus uneven sources: stations at irregular spacing,
/// repeated distances, and out of order (where the resampler must fall
/// back on the search the reference does).
#[test]
fn resampled_stations_are_the_reference_bit_for_bit() {
    let mut tracks: Vec<Track> = ["club", "autocross", "skidpad", "acceleration"]
        .iter()
        .map(|n| apex::track::embedded(n).unwrap())
        .collect();
    tracks.push(Track::circle(40.0, 1.0));
    tracks.push(Track::circle(3.0, 0.2));
    tracks.push(Track::straight(75.0, 1.0));
    tracks.push(wavy(true));
    tracks.push(wavy(false));
    let mut uneven = wavy(true);
    for (i, st) in uneven.stations.iter_mut().enumerate() {
        st.s_m += 0.3 * (i as f64 * 1.7).sin();
    }
    tracks.push(uneven.clone());
    let mut repeated = wavy(false);
    for i in (10..repeated.stations.len()).step_by(17) {
        repeated.stations[i].s_m = repeated.stations[i - 1].s_m;
    }
    tracks.push(repeated);
    let mut unsorted = uneven;
    unsorted.stations.swap(50, 60);
    unsorted.stations[120..280].reverse();
    unsorted.stations[300].s_m = f64::NAN;
    assert!(
        unsorted.stations.windows(2).any(|w| w[0].s_m > w[1].s_m),
        "the unsorted track is unsorted"
    );
    tracks.push(unsorted);
    check(&tracks);
}

/// The TUM racing lines and the OpenLAP logged tracks (an open hill
/// climb among them), the sources `apex sim` resamples most.
#[test]
fn resampled_real_tracks_are_the_reference_bit_for_bit() {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    let dirs = ["tumftm-racetrack-database/racelines", "openlap-logged"];
    if !dirs.iter().all(|d| data.join(d).is_dir()) {
        if std::env::var("CI").is_ok_and(|v| v == "true") {
            panic!("shared data missing at {} while CI=true", data.display());
        }
        eprintln!("skipped: shared data not found at {}", data.display());
        return;
    }
    let mut tracks = Vec::new();
    for d in dirs {
        let mut files: Vec<PathBuf> = std::fs::read_dir(data.join(d))
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "csv"))
            .collect();
        files.sort();
        for f in files {
            tracks.push(apex::track::load(&f, &apex::track::LoadOptions::default()).unwrap());
        }
    }
    assert!(tracks.len() >= 27, "{} tracks", tracks.len());
    check(&tracks);
}
