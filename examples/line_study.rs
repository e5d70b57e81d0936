//! Racing-line study on the TUM circuits (the README's racing-line table):
//! for each car and circuit, the lap on the published TUM racing line, on
//! apex's minimum-curvature line and on apex's minimum-time line, with the
//! computing times.
//!
//! `cargo run --release --example line_study -- [CARS] [CIRCUITS]`, both
//! comma-separated (default `cars/f1-2017.toml` and the five issue-16
//! circuits). Environment: `MARGIN` (line clearance beyond half the car,
//! default the TUM published lines' 0.75 m edge clearance for a 2 m car,
//! i.e. -0.25), `ENVELOPE=1` (envelope solver instead of the exact one),
//! `STEP` (the laps' station spacing, default 5 m; the lines do not
//! depend on it), `MINTIME=0` (skip the minimum-time line), `CLUB=1` (also the shipped
//! club circuit), `LAPS` (solver runs the minimum-time search may use),
//! `ENVSEARCH=1` (the minimum-time search drives the car's envelope, not
//! the full model), `KAPPA=1` (also `integral kappa^2 ds`, length and the
//! smallest and 5th-percentile edge clearance of apex's and the published
//! line, both measured against the centreline file's raw edges).
use apex::car::CarSpec;
use apex::raceline::{self, LineKind, LineOptions};
use apex::sim::{Simulator, SolveMode};
use apex::track::{LoadOptions, tum};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cars: Vec<String> = args
        .get(1)
        .map(|s| s.split(',').map(String::from).collect())
        .unwrap_or(vec!["cars/f1-2017.toml".into()]);
    let circuits: Vec<String> = args
        .get(2)
        .map(|s| s.split(',').map(String::from).collect())
        .unwrap_or(
            ["Monza", "Spa", "Budapest", "Silverstone", "Suzuka"]
                .map(String::from)
                .to_vec(),
        );
    let env = |k: &str| std::env::var(k).ok();
    let margin: f64 = env("MARGIN").and_then(|v| v.parse().ok()).unwrap_or(-0.25);
    let mode = if env("ENVELOPE").is_some_and(|v| v == "1") {
        SolveMode::Envelope
    } else {
        SolveMode::Exact
    };
    let min_time = env("MINTIME").is_none_or(|v| v != "0");
    let dir = "../shared/data/tumftm-racetrack-database";
    println!(
        "car | circuit | TUM line s | min-curv s (vs TUM) | min-curv ms | min-time s (vs min-curv) | min-time ms"
    );
    for car_name in &cars {
        let text = std::fs::read_to_string(car_name).unwrap();
        let car = CarSpec::from_str(car_name, &text).unwrap().build().unwrap();
        let sim = Simulator::new(&car, mode);
        let opts = LoadOptions {
            vehicle_width_m: car.geometry.width_m,
            margin_m: margin,
            ..Default::default()
        };
        let mut runs: Vec<(
            String,
            Option<apex::track::Track>,
            apex::track::corridor::Corridor,
        )> = Vec::new();
        for name in &circuits {
            let cl = std::fs::read_to_string(format!("{dir}/tracks/{name}.csv")).unwrap();
            let rl = std::fs::read_to_string(format!("{dir}/racelines/{name}.csv")).unwrap();
            let imp = tum::import_centreline(name, &cl, &opts).unwrap();
            let tum_rl = tum::import_raceline(name, &rl).unwrap();
            runs.push((name.clone(), Some(tum_rl), imp.corridor));
        }
        if env("CLUB").is_some_and(|v| v == "1") {
            let t = apex::track::embedded("club").unwrap();
            let c = raceline::corridor_of(&t, opts.clearance_m()).unwrap();
            runs.push(("club".into(), None, c));
        }
        for (name, tum_rl, corridor) in runs {
            let t0 = Instant::now();
            let mc = raceline::solve(&corridor, &sim, &LineOptions::default()).unwrap();
            let t_mc = t0.elapsed().as_secs_f64();
            let step: f64 = env("STEP").and_then(|v| v.parse().ok()).unwrap_or(5.0);
            let a = sim.run(&mc.track, step).unwrap().lap_time_s;
            let b = tum_rl
                .as_ref()
                .map(|t| sim.run(t, step).unwrap().lap_time_s);
            let vs = b.map_or("-".into(), |b| format!("{:+.2} %", (a / b - 1.0) * 100.0));
            if env("KAPPA").is_some_and(|v| v == "1") {
                let k2 = |t: &apex::track::Track| -> f64 {
                    let st = &t.stations;
                    (0..st.len())
                        .map(|i| {
                            let ds = if i + 1 < st.len() {
                                st[i + 1].s_m - st[i].s_m
                            } else {
                                t.length_m - st[i].s_m
                            };
                            st[i].curvature_per_m.powi(2) * ds
                        })
                        .sum()
                };
                let clear = |t: &apex::track::Track| -> (f64, f64) {
                    let mut d: Vec<f64> = t
                        .stations
                        .iter()
                        .map(|s| s.width_left_m.min(s.width_right_m))
                        .collect();
                    d.sort_by(f64::total_cmp);
                    (d[0], d[d.len() / 20])
                };
                if let Some(p) = &tum_rl {
                    let mut p2 = p.clone();
                    apex::track::geometry::rebase_widths(
                        &corridor.edges.xy,
                        &corridor.edges.widths,
                        corridor.edges.closed,
                        &mut p2.stations,
                    );
                    println!(
                        "KAPPA {name}: apex int k^2 ds {:.5} len {:.1} clear {:?} | TUM {:.5} len {:.1} clear {:?}",
                        k2(&mc.track),
                        mc.track.length_m,
                        clear(&mc.track),
                        k2(p),
                        p.length_m,
                        clear(&p2)
                    );
                }
            }
            let mut row = format!(
                "{} | {name} | {} | {a:.3} ({vs}) | {:.0}",
                car.name,
                b.map_or("-".into(), |b| format!("{b:.3}")),
                t_mc * 1e3
            );
            if min_time {
                let t0 = Instant::now();
                let mt = raceline::solve(
                    &corridor,
                    &sim,
                    &LineOptions {
                        kind: LineKind::MinTime,
                        min_time: raceline::MinTimeOptions {
                            max_laps: env("LAPS")
                                .and_then(|v| v.parse().ok())
                                .unwrap_or(raceline::MinTimeOptions::default().max_laps),
                            envelope_search: env("ENVSEARCH").is_some_and(|v| v == "1"),
                            ..Default::default()
                        },
                    },
                )
                .unwrap();
                let t_mt = t0.elapsed().as_secs_f64();
                let c = sim.run(&mt.track, step).unwrap().lap_time_s;
                row += &format!(
                    " | {c:.3} ({:+.2} %) | {:.0}",
                    (c / a - 1.0) * 100.0,
                    t_mt * 1e3
                );
            }
            println!("{row}");
        }
    }
}
