//! Racing lines (issue 16): the minimum-curvature line's geometry, the
//! minimum-time line against it, clearance to the edges, and the
//! minimum-curvature line against the published TUM racing lines.

use apex::car::{Car, CarSpec};
use apex::raceline::{self, LineKind, LineOptions, RacingLine};
use apex::sim::{Simulator, SolveMode};
use apex::track::corridor::{CLEARANCE_TOLERANCE_M, Corridor};
use apex::track::{LoadOptions, Track, segments, tum};
use std::path::PathBuf;

fn car(name: &str) -> Car {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("cars/{name}.toml"));
    let text = std::fs::read_to_string(&path).unwrap();
    CarSpec::from_str(&path.display().to_string(), &text)
        .unwrap()
        .build()
        .unwrap()
}

fn track(name: &str, toml: &str, width_m: f64) -> Track {
    segments::parse_for(name, toml, Some(width_m)).unwrap()
}

fn line(c: &Corridor, car: &Car, kind: LineKind) -> RacingLine {
    let sim = Simulator::new(car, SolveMode::Exact);
    let opts = LineOptions {
        kind,
        ..Default::default()
    };
    raceline::solve(c, &sim, &opts).unwrap()
}

/// Every station of the driven line keeps the clearance to both edges
/// (within the corridor's tolerance), measured against the edges.
fn assert_inside(c: &Corridor, l: &RacingLine, what: &str) {
    let (_, worst) = c.shortfall(&l.offsets_m, &l.track);
    assert!(
        worst <= CLEARANCE_TOLERANCE_M + 1e-9,
        "{what}: the line comes {worst:.3} m closer to an edge than the clearance {:.2} m",
        c.clearance_m
    );
    let closest = l
        .track
        .stations
        .iter()
        .map(|s| s.width_left_m.min(s.width_right_m))
        .fold(f64::INFINITY, f64::min);
    assert!(
        closest >= c.clearance_m - CLEARANCE_TOLERANCE_M - 1e-9,
        "{what}: a station is {closest:.3} m from an edge, clearance {:.2} m",
        c.clearance_m
    );
}

const CIRCLE: &str = r#"
name = "circle"
closed = true
width_m = 10.0

[[segment]]
type = "arc"
radius_m = 100.0
angle_deg = 360.0
direction = "left"
"#;

/// On a circle the fastest line is the tightest circle the clearance
/// allows: lap time `2 pi r / v` with `v = sqrt(ay r)` grows as `sqrt(r)`
/// (downforce only slows that growth). The minimum-curvature line is a
/// concentric circle too (every node at the same offset), though not the
/// inner one: `integral kappa^2 ds = 2 pi / r` falls with the radius.
#[test]
fn on_a_circle_the_line_is_the_circle_at_the_inner_edges_offset() {
    let t = track("circle.toml", CIRCLE, 2.0);
    let clearance = 1.5;
    let c = raceline::corridor_of(&t, clearance).unwrap();
    // A left-hand circle of radius 100 m, 10 m wide: the inner edge is at
    // R 95 m, the line keeps 1.5 m from it, so R 96.5 m.
    let r_inner = 100.0 - 5.0 + clearance;
    let n = t.stations.len() as f64;
    let centre = t
        .stations
        .iter()
        .fold([0.0, 0.0], |a, s| [a[0] + s.x_m / n, a[1] + s.y_m / n]);
    let radii = |l: &RacingLine| -> Vec<f64> {
        l.track
            .stations
            .iter()
            .map(|s| (s.x_m - centre[0]).hypot(s.y_m - centre[1]))
            .collect()
    };
    let car = car("gt3");
    let mc = line(&c, &car, LineKind::MinCurvature);
    let r = radii(&mc);
    let (lo, hi) = (
        r.iter().cloned().fold(f64::INFINITY, f64::min),
        r.iter().cloned().fold(0.0, f64::max),
    );
    assert!(
        hi - lo < 0.02,
        "min-curvature: radius {lo:.3}..{hi:.3} m, not a circle"
    );
    assert_inside(&c, &mc, "circle, min-curvature");
    let mt = line(&c, &car, LineKind::MinTime);
    for (s, r) in mt.track.stations.iter().zip(radii(&mt)) {
        assert!(
            (r - r_inner).abs() < 0.02,
            "min-time: station at s = {:.1} m is at R {r:.3} m, expected {r_inner} m",
            s.s_m
        );
    }
    assert!(mt.lap_time_s < mc.lap_time_s);
    assert_inside(&c, &mt, "circle, min-time");
}

/// A stadium: two 150 m straights joined by constant-radius hairpins of
/// R 20 m, 14 m wide.
const HAIRPINS: &str = r#"
name = "hairpins"
closed = true
width_m = 14.0

[[segment]]
type = "straight"
length_m = 150.0

[[segment]]
type = "arc"
radius_m = 20.0
angle_deg = 180.0
direction = "left"

[[segment]]
type = "straight"
length_m = 150.0

[[segment]]
type = "arc"
radius_m = 20.0
angle_deg = 180.0
direction = "left"
"#;

/// The first hairpin's apex: the angle around its centre (150, 20) [deg],
/// from -90 at the entry to +90 at the exit, of the driven line's point
/// closest to the centre (the clipping point, where the line comes
/// nearest the inside of the corner).
fn apex_deg(l: &RacingLine) -> f64 {
    let d = |x: f64, y: f64| (x - 150.0).hypot(y - 20.0);
    let p = l
        .track
        .stations
        .iter()
        .filter(|q| q.x_m > 140.0 && q.y_m > -5.0 && q.y_m < 45.0)
        .min_by(|p, q| d(p.x_m, p.y_m).total_cmp(&d(q.x_m, q.y_m)))
        .unwrap();
    (p.y_m - 20.0).atan2(p.x_m - 150.0).to_degrees()
}

#[test]
fn on_a_constant_radius_hairpin_the_min_time_apex_is_later() {
    let t = track("hairpins.toml", HAIRPINS, 2.0);
    let c = raceline::corridor_of(&t, 1.3).unwrap();
    let car = car("gt3");
    let mc = line(&c, &car, LineKind::MinCurvature);
    let mt = line(&c, &car, LineKind::MinTime);
    let (a, b) = (apex_deg(&mc), apex_deg(&mt));
    // A car that brakes harder than it accelerates (power-limited) gains
    // by turning in later and straightening the exit: the apex moves
    // towards the exit.
    eprintln!(
        "apex: min-curvature {a:.1} deg, min-time {b:.1} deg; laps {:.3} s, {:.3} s",
        mc.lap_time_s, mt.lap_time_s
    );
    assert!(
        b >= a + 5.0,
        "minimum-curvature apex at {a:.1} deg, minimum-time apex at {b:.1} deg: not later"
    );
    assert!(
        mt.lap_time_s < mc.lap_time_s,
        "min-time {:.3} s vs min-curvature {:.3} s",
        mt.lap_time_s,
        mc.lap_time_s
    );
    assert_inside(&c, &mc, "hairpins, min-curvature");
    assert_inside(&c, &mt, "hairpins, min-time");
}

#[test]
fn min_time_is_faster_and_inside_the_widths_on_the_club_circuit() {
    let t = apex::track::default_track();
    for (name, margin) in [("gt3", 0.3), ("single-seater", -0.2)] {
        let car = car(name);
        let clearance = car.geometry.width_m / 2.0 + margin;
        let c = raceline::corridor_of(&t, clearance).unwrap();
        let mc = line(&c, &car, LineKind::MinCurvature);
        let mt = line(&c, &car, LineKind::MinTime);
        assert!(
            mt.lap_time_s < mc.lap_time_s,
            "{name}: min-time {:.3} s, min-curvature {:.3} s",
            mt.lap_time_s,
            mc.lap_time_s
        );
        assert!((mt.min_curvature_lap_time_s - mc.lap_time_s).abs() < 1e-9);
        assert_inside(&c, &mc, &format!("club, {name}, min-curvature"));
        assert_inside(&c, &mt, &format!("club, {name}, min-time"));
    }
}

fn tum_dir() -> Option<PathBuf> {
    let p =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/tumftm-racetrack-database");
    if p.exists() {
        return Some(p);
    }
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "{} is missing on CI",
        p.display()
    );
    eprintln!("skipped: {} not found", p.display());
    None
}

/// The TUM published racing lines keep 0.75 m from the edges to the car's
/// centre (their optimisation width 1.5 m; measured on the five circuits,
/// the 5th percentile of the published lines' edge distance is 0.749-0.751
/// m): for a 2 m car, half the car less 0.25 m.
const TUM_MARGIN_M: f64 = -0.25;

/// The issue asks for apex's line within 0.5 % of the published one,
/// both driven by the 2017 F1-class car. The laps are compared at 1 m
/// stations, where the gap has converged (within 0.012 % of its 0.5 m
/// figure on all five circuits): at the default 5 m the two lines carry
/// different discretisation errors (from 5 m to 0.5 m the published
/// line's lap drops 0.32-0.53 %, apex's 0.23-0.33 %), of the order of the
/// band itself (Silverstone -0.52 % at 5 m, -0.43 % at 1 m). The 5 m
/// figures are printed too.
#[test]
fn min_curvature_is_within_half_a_percent_of_the_published_tum_lines() {
    let Some(dir) = tum_dir() else { return };
    let f1 = car("f1-2017");
    let sim = Simulator::new(&f1, SolveMode::Exact);
    let opts = LoadOptions {
        vehicle_width_m: f1.geometry.width_m,
        margin_m: TUM_MARGIN_M,
        ..Default::default()
    };
    let mut gaps = Vec::new();
    for name in ["Monza", "Spa", "Budapest", "Silverstone", "Suzuka"] {
        let read = |sub: &str| std::fs::read_to_string(dir.join(sub).join(format!("{name}.csv")));
        let imp = tum::import_centreline(name, &read("tracks").unwrap(), &opts).unwrap();
        let published = tum::import_raceline(name, &read("racelines").unwrap()).unwrap();
        let lap = |t: &Track, step_m: f64| sim.run(t, step_m).unwrap().lap_time_s;
        let (ours, theirs) = (lap(&imp.raceline, 1.0), lap(&published, 1.0));
        let d = (ours / theirs - 1.0) * 100.0;
        let d5 = (lap(&imp.raceline, 5.0) / lap(&published, 5.0) - 1.0) * 100.0;
        eprintln!("{name}: apex {ours:.3} s, TUM {theirs:.3} s ({d:+.2} %; {d5:+.2} % at 5 m)");
        gaps.push((name, ours, theirs, d));
    }
    for (name, ours, theirs, d) in gaps {
        assert!(
            d.abs() <= 0.5,
            "{name}: the 2017 F1-class car laps apex's line in {ours:.3} s, the published one in {theirs:.3} s ({d:+.2} %, 1 m stations)"
        );
    }
}

#[test]
fn the_spa_lines_keep_the_clearance() {
    let Some(dir) = tum_dir() else { return };
    let text = std::fs::read_to_string(dir.join("tracks/Spa.csv")).unwrap();
    let car = car("single-seater");
    let opts = LoadOptions {
        vehicle_width_m: car.geometry.width_m,
        ..Default::default()
    };
    let imp = tum::import_centreline("Spa", &text, &opts).unwrap();
    let mc = line(&imp.corridor, &car, LineKind::MinCurvature);
    assert_inside(&imp.corridor, &mc, "Spa, min-curvature");
    let mt = line(&imp.corridor, &car, LineKind::MinTime);
    assert_inside(&imp.corridor, &mt, "Spa, min-time");
    assert!(mt.lap_time_s < mc.lap_time_s);
}

// ---- The command line: apex track line, sim --line, track info --json ----

fn apex(args: &[&str], cache: &std::path::Path) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_apex"))
        .args(args)
        .env("APEX_CACHE_DIR", cache)
        .output()
        .unwrap()
}

fn json_of(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "apex failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn track_line_writes_caches_and_never_overwrites_without_force() {
    let dir = std::env::temp_dir().join(format!("apex-raceline-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let cache = dir.join("cache");
    let out = dir.join("line.csv");
    let o = out.to_str().unwrap();
    let args = [
        "track",
        "line",
        "club",
        "--car",
        "single-seater",
        "--line",
        "min-time",
        "-o",
        o,
        "--json",
    ];
    let first = json_of(&apex(&args, &cache));
    assert_eq!(first["line"]["kind"], "min-time");
    let (t, t0) = (
        first["line"]["lap_time_s"].as_f64().unwrap(),
        first["line"]["min_curvature_lap_time_s"].as_f64().unwrap(),
    );
    assert!(t < t0, "min-time {t} s, min-curvature {t0} s");
    assert!(first["clearance_shortfall_m"].as_f64().unwrap() <= CLEARANCE_TOLERANCE_M);
    let written = std::fs::read_to_string(&out).unwrap();
    assert!(written.starts_with("# x_m,y_m\n"));
    // The written line reads back as a racing line of the same length.
    let back = apex::track::tum::import_raceline("line.csv", &written).unwrap();
    let len = first["length_m"].as_f64().unwrap();
    assert!(
        (back.length_m - len).abs() < 0.01 * len,
        "{} vs {len}",
        back.length_m
    );
    assert_eq!(
        std::fs::read_dir(&cache).unwrap().count(),
        1,
        "one cached line"
    );
    // Again without --force: refused, the file untouched.
    let again = apex(&args, &cache);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), written);
    // With --force: replaced, from the cache (no solver laps), same lap.
    let mut forced = args.to_vec();
    forced.push("--force");
    let second = json_of(&apex(&forced, &cache));
    assert_eq!(second["solver_laps"], 0);
    assert!((second["line"]["lap_time_s"].as_f64().unwrap() - t).abs() < 1e-3);
    // TOML: what it is, then the stations.
    let toml_out = dir.join("line.toml");
    let tt = toml_out.to_str().unwrap();
    json_of(&apex(
        &[
            "track",
            "line",
            "club",
            "--car",
            "single-seater",
            "--line",
            "min-time",
            "-o",
            tt,
            "--json",
        ],
        &cache,
    ));
    let v: toml::Value = toml::from_str(&std::fs::read_to_string(&toml_out).unwrap()).unwrap();
    assert_eq!(v["kind"].as_str(), Some("min-time"));
    assert!(v["station"].as_array().unwrap().len() > 1000);
    // sim --line min-time drives the cached line.
    let sim = json_of(&apex(
        &[
            "sim",
            "--track",
            "club",
            "--car",
            "single-seater",
            "--line",
            "min-time",
            "--json",
        ],
        &cache,
    ));
    assert!((sim["lap_time_s"].as_f64().unwrap() - t).abs() < 1e-3);
    assert_eq!(sim["line"]["kind"], "min-time");
    // track info --json: the driven line and, with --line, the computed one.
    let info = json_of(&apex(
        &[
            "track",
            "info",
            "club",
            "--car",
            "single-seater",
            "--json",
            "--line",
            "min-time",
        ],
        &cache,
    ));
    assert_eq!(info["driven_line"]["kind"], "as-given");
    assert!((info["line"]["lap_time_s"].as_f64().unwrap() - t).abs() < 1e-3);
    // A track without widths has no corridor: one line, exit 2.
    let bad = apex(
        &[
            "track",
            "line",
            "skidpad",
            "--margin",
            "9",
            "--car",
            "single-seater",
        ],
        &cache,
    );
    assert_eq!(bad.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}
