//! Every file reader apex has, in one table shared by the property suite
//! (`tests/props.rs`) and the `cargo fuzz` harness (`fuzz/`), with the
//! invariants any reader's result must pass. A new reader (the replay
//! readers: MoTeC .ld, AiM / RaceChrono / TrackAddict CSV, VBOX) is one
//! line in [`READERS`] and a seed folder under `tests/fuzz_corpus/`.
//!
//! The contract for any input: no panic, and either a one-line message
//! (no control characters, a sane length) or a result whose numbers pass
//! [`check_track`] / [`check_car`], including a lap driven on it whose
//! numbers pass [`check_lap`].

#![allow(dead_code)]

use apex::car::{Car, CarSpec};
use apex::sim::{Lap, SimOptions, Simulator, SolveMode};
use apex::track::{self, LoadOptions, Track, checks};
use apex::vehicle::Conditions;

/// What a reader made of an input.
pub enum Outcome {
    Track(Track),
    Car(Box<Car>),
    Rejected(String),
}

/// One reader: its name (the seed folder under `tests/fuzz_corpus/`), the
/// file name its input is given (kind detection reads the extension), and
/// the function.
pub struct ReaderSpec {
    pub name: &'static str,
    pub file_name: &'static str,
    pub read: fn(&str, &str) -> Outcome,
}

/// Every reader. Add a line here for a new one.
pub const READERS: &[ReaderSpec] = &[
    ReaderSpec {
        name: "toml_track",
        file_name: "fuzz.toml",
        read: read_track,
    },
    ReaderSpec {
        name: "tum_centreline",
        file_name: "fuzz.csv",
        read: read_track,
    },
    ReaderSpec {
        name: "tum_raceline",
        file_name: "fuzz.csv",
        read: read_track,
    },
    ReaderSpec {
        name: "openlap",
        file_name: "fuzz.csv",
        read: read_track,
    },
    ReaderSpec {
        name: "openlap_despike",
        file_name: "fuzz.csv",
        read: read_track_despike,
    },
    ReaderSpec {
        name: "car",
        file_name: "fuzz-car.toml",
        read: read_car,
    },
    ReaderSpec {
        name: "setup",
        file_name: "fuzz-setup.toml",
        read: read_setup,
    },
];

fn outcome<T>(r: Result<T, impl std::fmt::Display>, f: fn(T) -> Outcome) -> Outcome {
    match r {
        Ok(v) => f(v),
        Err(e) => Outcome::Rejected(e.to_string()),
    }
}

pub fn read_track(file: &str, text: &str) -> Outcome {
    outcome(
        track::from_text(file, text, &LoadOptions::default()),
        Outcome::Track,
    )
}

pub fn read_track_despike(file: &str, text: &str) -> Outcome {
    let opts = LoadOptions {
        despike: true,
        ..LoadOptions::default()
    };
    outcome(track::from_text(file, text, &opts), Outcome::Track)
}

pub fn read_car(file: &str, text: &str) -> Outcome {
    outcome(CarSpec::from_str(file, text).and_then(|s| s.build()), |c| {
        Outcome::Car(Box::new(c))
    })
}

/// A setup file applied to the embedded default car.
pub fn read_setup(file: &str, text: &str) -> Outcome {
    let mut spec = CarSpec::default_car();
    outcome(
        spec.apply_setup_text(file, text).and_then(|_| spec.build()),
        |c| Outcome::Car(Box::new(c)),
    )
}

/// Seeds of a reader: the files of `tests/fuzz_corpus/NAME/`.
pub fn seeds(name: &str) -> Vec<String> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("fuzz_corpus")
        .join(name);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    files
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect()
}

/// A rejection must be one terminal line: no control characters (escaped
/// instead), not empty, at most about a thousand characters however large
/// the bad cell was.
pub fn check_message(msg: &str) -> Result<(), String> {
    if msg.is_empty() {
        return Err("empty error message".into());
    }
    if let Some(c) = msg.chars().find(|c| c.is_control()) {
        return Err(format!("control character {c:?} in the message: {msg:?}"));
    }
    if msg.chars().count() > 1200 {
        return Err(format!("message of {} characters", msg.chars().count()));
    }
    Ok(())
}

/// A track's numbers: finite, distances increasing from 0 within the
/// length, the length and station count within the documented bounds.
pub fn check_track(t: &Track) -> Result<(), String> {
    if !(t.length_m.is_finite() && t.length_m > 0.0 && t.length_m <= checks::MAX_TRACK_LENGTH_M) {
        return Err(format!("length {}", t.length_m));
    }
    if t.stations.len() < 2 || t.stations.len() > checks::MAX_STATIONS {
        return Err(format!("{} stations", t.stations.len()));
    }
    let mut prev = -1.0;
    for (i, s) in t.stations.iter().enumerate() {
        let vals = s.values();
        if vals.iter().any(|v| !v.is_finite()) {
            return Err(format!("station {i} not finite: {s:?}"));
        }
        if s.s_m <= prev || s.s_m > t.length_m + 1e-6 {
            return Err(format!("station {i} at s = {} after {prev}", s.s_m));
        }
        if s.grip_factor <= 0.0 || s.width_left_m < 0.0 || s.width_right_m < 0.0 {
            return Err(format!("station {i}: {s:?}"));
        }
        prev = s.s_m;
    }
    if !(t.start_speed_mps.is_finite() && t.start_speed_mps >= 0.0) {
        return Err(format!("start speed {}", t.start_speed_mps));
    }
    Ok(())
}

/// A lap's numbers: finite, lap time > 0, speeds within [0, top speed],
/// lateral acceleration within the tyre limit (the model's coasting limit
/// at the station's speed and conditions, 5 % and 0.2 m/s^2 beyond it
/// for the envelope's interpolation) at up to `probes` stations, time
/// increasing. `rs` is the track as the solver resampled it.
pub fn check_lap(sim: &Simulator, rs: &Track, lap: &Lap, probes: usize) -> Result<(), String> {
    if !(lap.lap_time_s.is_finite() && lap.lap_time_s > 0.0) {
        return Err(format!("lap time {}", lap.lap_time_s));
    }
    let top = sim
        .envelope
        .as_ref()
        .map(|e| e.top_speed_mps)
        .unwrap_or_else(|| sim.model.top_speed_mps(&Conditions::flat(0.0)));
    let mut t_prev = -1.0;
    for (i, s) in lap.samples.iter().enumerate() {
        let vals = [
            s.t_s,
            s.v_mps,
            s.ax_mps2,
            s.ay_mps2,
            s.throttle,
            s.brake,
            s.rpm,
            s.alpha_f_deg,
            s.alpha_r_deg,
            s.steer_road_deg,
            s.util_front,
            s.util_rear,
        ];
        if vals.iter().any(|v| !v.is_finite()) || s.load_n.iter().any(|v| !v.is_finite()) {
            return Err(format!("sample {i} not finite: {s:?}"));
        }
        if s.v_mps < 0.0 || s.v_mps > top * (1.0 + 1e-9) + 1e-9 {
            return Err(format!("sample {i}: speed {} outside [0, {top}]", s.v_mps));
        }
        if s.t_s < t_prev {
            return Err(format!("sample {i}: time {} before {t_prev}", s.t_s));
        }
        t_prev = s.t_s;
    }
    if rs.stations.len() != lap.samples.len() {
        return Err(format!(
            "{} samples for {} stations",
            lap.samples.len(),
            rs.stations.len()
        ));
    }
    let n = lap.samples.len();
    let stride = (n / probes.max(1)).max(1);
    for i in (0..n).step_by(stride) {
        let s = &lap.samples[i];
        let st = &rs.stations[i];
        let cond = Conditions::at(st);
        let (ay_max, _) = sim.model.max_lateral(s.v_mps.max(0.5), &cond);
        // The envelope is the model's own table on a flat road of unit
        // grip (5 % covers its interpolation); on banked, grip-scaled or
        // steep stations envelope mode asks the full model (the campaign
        // had found the scaled table up to 18 % beyond the limit there).
        if s.ay_mps2.abs() > ay_max * 1.05 + 0.2 {
            return Err(format!(
                "sample {i}: lateral {} m/s^2 beyond the tyre limit {ay_max} at {} m/s",
                s.ay_mps2, s.v_mps
            ));
        }
    }
    Ok(())
}

/// A lap on `track` by `sim` at a step that keeps it under `max_stations`,
/// checked; a solver refusal must be a one-line message.
pub fn drive(sim: &Simulator, track: &Track, max_stations: usize) -> Result<(), String> {
    let step = (track.length_m / max_stations as f64).max(2.0);
    match sim.run(track, step) {
        Ok(lap) => check_lap(sim, &track.resampled(step), &lap, 25),
        Err(e) => check_message(&e.to_string()),
    }
}

/// The default car's simulator, built once per test thread.
pub fn default_sim() -> Simulator {
    thread_local! {
        static SIM: Simulator = {
            let car = CarSpec::default_car().build().unwrap();
            Simulator::new(&car, SolveMode::Envelope)
        };
    }
    SIM.with(|s| s.clone())
}

/// A short test circuit for cars (the embedded club circuit).
pub fn test_track() -> Track {
    track::default_track()
}

/// Check a reader's outcome: the message, or the track/car and a lap.
pub fn check(out: Outcome) -> Result<(), String> {
    match out {
        Outcome::Rejected(msg) => check_message(&msg),
        Outcome::Track(t) => {
            check_track(&t)?;
            drive(&default_sim(), &t, 400)
        }
        Outcome::Car(car) => check_car(&car),
    }
}

/// A car drives a lap of the test circuit whose numbers pass [`check_lap`]
/// (or the solver says in one line why it cannot).
pub fn check_car(car: &Car) -> Result<(), String> {
    let sim = Simulator::new(car, SolveMode::Envelope);
    if let Some(e) = &sim.envelope
        && !(e.top_speed_mps.is_finite() && e.top_speed_mps > 0.0)
    {
        return Err(format!("top speed {}", e.top_speed_mps));
    }
    drive(&sim, &test_track(), 120)
}

/// Options of the solver used by the suite (default step).
pub fn options() -> SimOptions {
    SimOptions::default()
}
