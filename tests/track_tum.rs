//! The TUM racetrack database (LGPL-3.0, used by path only, never copied):
//! every centreline and racing line imports; every computed racing line
//! stays inside the track limits, is no longer than the centreline and
//! bends less.

use apex::track::geometry::curvature_energy;
use apex::track::{self, LoadOptions, tum};
use std::path::PathBuf;

fn data_dir() -> Option<PathBuf> {
    let dir =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/tumftm-racetrack-database");
    if dir.is_dir() {
        return Some(dir);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!(
            "TUM racetrack database missing at {} while CI=true",
            dir.display()
        );
    }
    eprintln!(
        "skipped: TUM racetrack database not found at {}",
        dir.display()
    );
    None
}

fn csv_files(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("readable data folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    v.sort();
    v
}

/// Signed lateral offset (positive left) of `q` from the polyline `c`
/// (closed), and the widths interpolated there; searches a window around
/// `hint` (the previous match) after a global search for the first point.
fn project(c: &[[f64; 4]], q: [f64; 2], hint: Option<usize>) -> (usize, f64, f64, f64) {
    let n = c.len();
    let candidates: Box<dyn Iterator<Item = usize>> = match hint {
        None => Box::new(0..n),
        Some(h) => Box::new((0..120).map(move |k| (h + n - 40 + k) % n)),
    };
    let mut best = (0usize, f64::INFINITY, 0.0, 0.0, 0.0);
    for i in candidates {
        let a = c[i];
        let b = c[(i + 1) % n];
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l2 = dx * dx + dy * dy;
        let t = (((q[0] - a[0]) * dx + (q[1] - a[1]) * dy) / l2).clamp(0.0, 1.0);
        let (px, py) = (a[0] + t * dx, a[1] + t * dy);
        let d = (q[0] - px).hypot(q[1] - py);
        if d < best.1 {
            let side = dx * (q[1] - a[1]) - dy * (q[0] - a[0]);
            let off = d * side.signum();
            let wr = a[2] + t * (b[2] - a[2]);
            let wl = a[3] + t * (b[3] - a[3]);
            best = (i, d, off, wr, wl);
        }
    }
    (best.0, best.2, best.3, best.4)
}

fn read_raw(text: &str) -> Vec<[f64; 4]> {
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3]]
        })
        .collect()
}

#[test]
fn all_centrelines_give_a_racing_line_inside_the_limits_shorter_and_straighter() {
    let Some(dir) = data_dir() else { return };
    let files = csv_files(&dir.join("tracks"));
    assert_eq!(files.len(), 25, "the database ships 25 centrelines");
    let width = 2.0;
    let opts = LoadOptions {
        vehicle_width_m: width,
        ..LoadOptions::default()
    };
    let (mut overall, mut kept_min) = (f64::INFINITY, f64::INFINITY);
    for f in files {
        let name = f.display().to_string();
        let text = std::fs::read_to_string(&f).unwrap();
        let imp =
            tum::import_centreline(&name, &text, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (cl, rl) = (&imp.centreline, &imp.raceline);
        assert!(rl.closed && cl.closed, "{name}: circuits are closed");
        // Every station of the driven line keeps the car on the track with
        // the documented margin: lateral offset from the published
        // centreline within the widths less half the car and
        // `tum::MARGIN_M` (0.3 m), less CLEARANCE_SLACK_M.
        let raw = read_raw(&text);
        let mut hint = None;
        let mut worst: f64 = f64::INFINITY;
        for st in &rl.stations {
            let (i, off, wr, wl) = project(&raw, [st.x_m, st.y_m], hint);
            hint = Some(i);
            let room = (wl - width / 2.0 - off).min(off + wr - width / 2.0);
            worst = worst.min(room);
        }
        assert!(
            worst >= tum::MARGIN_M - CLEARANCE_SLACK_M,
            "{name}: the car comes within {worst:.3} m of the edge; documented margin {} m",
            tum::MARGIN_M
        );
        overall = overall.min(worst);
        // The smoothing keeps the lap's length (the importer rejects a
        // loss of more than 5 %).
        let raw_xy: Vec<[f64; 2]> = raw.iter().map(|r| [r[0], r[1]]).collect();
        let kept = cl.length_m / track::geometry::polyline_length(&raw_xy, true);
        kept_min = kept_min.min(kept);
        assert!(
            rl.length_m <= cl.length_m,
            "{name}: racing line {:.1} m longer than the centreline {:.1} m",
            rl.length_m,
            cl.length_m
        );
        let (ec, er) = (
            curvature_energy(&cl.stations, cl.length_m, true),
            curvature_energy(&rl.stations, rl.length_m, true),
        );
        assert!(
            er < ec,
            "{name}: sum kappa^2 ds of the racing line {er:.5} not below the centreline's {ec:.5}"
        );
        // A closed circuit turns through one full revolution (none for a
        // figure-eight such as Suzuka).
        assert_whole_turns(&name, curvature_energy_turn(rl));
        assert_eq!(rl.raceline_length_m, Some(rl.length_m));
        assert_eq!(rl.centreline_length_m, Some(cl.length_m));
        eprintln!(
            "{:>14}: centreline {:7.1} m, racing line {:7.1} m, sum k^2 ds {:.4} -> {:.4}, min room {:.2} m, {} iterations{}",
            f.file_stem().unwrap().to_string_lossy(),
            cl.length_m,
            rl.length_m,
            ec,
            er,
            worst,
            imp.iterations,
            if imp.converged {
                ""
            } else {
                " (active set capped)"
            }
        );
    }
    eprintln!(
        "all centrelines: closest approach to the edge beyond half the car {overall:.3} m \
         (margin {} m); smoothing keeps >= {:.4} of the raw length",
        tum::MARGIN_M,
        kept_min
    );
}

/// How far inside the 0.3 m margin the driven line may come [m]: the
/// importer re-solves until no station is more than
/// `tum::CLEARANCE_TOLERANCE_M` (1 cm) short, measured exactly as here
/// (projection on the raw polyline, widths interpolated linearly); the rest
/// covers the capped number of re-solves.
const CLEARANCE_SLACK_M: f64 = 0.02;

/// The tangent of a closed curve turns through a whole number of
/// revolutions: +-1 for a simple loop, 0 for a figure-eight.
fn assert_whole_turns(name: &str, turn: f64) {
    let rev = turn / (2.0 * std::f64::consts::PI);
    assert!(
        rev.round().abs() <= 1.0 && (rev - rev.round()).abs() < 0.003,
        "{name}: total turning {turn:.4} rad is not a whole number of revolutions"
    );
}

fn curvature_energy_turn(t: &apex::track::Track) -> f64 {
    let n = t.stations.len();
    (0..n)
        .map(|i| {
            let ds = if i + 1 < n {
                t.stations[i + 1].s_m - t.stations[i].s_m
            } else {
                t.length_m - t.stations[i].s_m
            };
            t.stations[i].curvature_per_m * ds
        })
        .sum()
}

#[test]
fn all_racing_lines_import_as_closed_circuits() {
    let Some(dir) = data_dir() else { return };
    let files = csv_files(&dir.join("racelines"));
    assert_eq!(files.len(), 25, "the database ships 25 racing lines");
    for f in files {
        let name = f.display().to_string();
        let t = track::load(&f, &LoadOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(t.closed, "{name}");
        assert!(t.raceline_length_m.is_none(), "{name}: driven as given");
        let text = std::fs::read_to_string(&f).unwrap();
        let xy: Vec<[f64; 2]> = text
            .lines()
            .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
            .map(|l| {
                let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().unwrap()).collect();
                [v[0], v[1]]
            })
            .collect();
        let kept = t.length_m / track::geometry::polyline_length(&xy, true);
        eprintln!("{name}: smoothing keeps {kept:.4} of the raw length");
        assert!(
            t.length_m > 2000.0 && t.length_m < 8000.0,
            "{name}: {} m",
            t.length_m
        );
        assert_whole_turns(&name, curvature_energy_turn(&t));
        // Smooth curvature: no station bends tighter than 8 m radius (the
        // tightest hairpins in the set are about 10-15 m).
        let kmax = t
            .stations
            .iter()
            .map(|s| s.curvature_per_m.abs())
            .fold(0.0, f64::max);
        assert!(kmax < 1.0 / 8.0, "{name}: curvature spike {kmax:.4} 1/m");
    }
}

#[test]
fn wider_car_gets_a_line_with_less_room_and_more_curvature() {
    let Some(dir) = data_dir() else { return };
    let f = dir.join("tracks/Monza.csv");
    let text = std::fs::read_to_string(&f).unwrap();
    let run = |w: f64| {
        tum::import_centreline(
            "Monza.csv",
            &text,
            &LoadOptions {
                vehicle_width_m: w,
                ..LoadOptions::default()
            },
        )
        .unwrap()
    };
    let narrow = run(1.5);
    let wide = run(4.0);
    let e = |t: &apex::track::Track| curvature_energy(&t.stations, t.length_m, true);
    // Less usable width can only make the optimum worse.
    assert!(e(&wide.raceline) > e(&narrow.raceline));
    for (a, (l, h)) in wide
        .offsets_m
        .iter()
        .zip(wide.lower_bound_m.iter().zip(&wide.upper_bound_m))
    {
        assert!(
            *a >= l - 1e-6 && *a <= h + 1e-6,
            "offset {a} outside [{l}, {h}]"
        );
    }
}
