//! The edge between the command line and the library: reads files into
//! validated types and runs the headless commands. Functions return the text
//! to print so they can be tested without a process.

use crate::Error;
use crate::car::{Car, CarSpec};
use crate::fsutil;
use crate::track::{self, LoadOptions, Track};
use std::path::{Path, PathBuf};

/// Car, setup files and `--set` overrides as given on the command line.
#[derive(Debug, Clone, Default)]
pub struct CarArgs {
    /// Car file; `None` = the embedded default car.
    pub car: Option<PathBuf>,
    /// Setup files applied in order.
    pub setup: Vec<PathBuf>,
    /// `section.key=value` overrides applied last.
    pub set: Vec<String>,
}

/// Read the car file (or the embedded default), apply setup files and
/// overrides, and return the raw spec (for editing) and the validated car.
pub fn load_car(args: &CarArgs) -> Result<(CarSpec, Car), Error> {
    let mut spec = match &args.car {
        Some(p) => load_car_spec(p)?,
        None => CarSpec::default_car(),
    };
    for s in &args.setup {
        let text = fsutil::read_text(s)?;
        spec.apply_setup_text(&s.display().to_string(), &text)?;
    }
    for a in &args.set {
        spec.set_assignment(a)?;
    }
    let car = spec.build()?;
    Ok((spec, car))
}

/// Read a car file; `embedded:NAME` (or a bare shipped name like `gt3`
/// that is not a file) gives an embedded car.
pub fn load_car_spec(path: &Path) -> Result<CarSpec, Error> {
    let text_path = path.display().to_string();
    if let Some(name) = text_path.strip_prefix("embedded:") {
        return CarSpec::embedded(name).ok_or_else(|| {
            crate::InputError::new(
                &text_path,
                "car",
                format!(
                    "no embedded car `{name}`; shipped: {}",
                    embedded_car_names()
                ),
            )
            .into()
        });
    }
    if !path.exists()
        && let Some(spec) = CarSpec::embedded(&text_path)
    {
        return Ok(spec);
    }
    let text = fsutil::read_text(path)?;
    Ok(CarSpec::from_str(&text_path, &text)?)
}

fn embedded_car_names() -> String {
    crate::car::EMBEDDED_CARS
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Read a track file, or the embedded default when `None`; the car's width
/// bounds a computed racing line. `embedded:NAME` (or a bare shipped name
/// like `club` that is not a file) gives an embedded track.
pub fn load_track(path: Option<&Path>, car: &Car) -> Result<Track, Error> {
    load_track_with(path, car, track::CurvatureSource::default())
}

/// [`load_track`] with the choice of how logged (OpenLAP) data gives
/// curvature: yaw rate over speed (default) or lateral acceleration over
/// speed squared.
pub fn load_track_with(
    path: Option<&Path>,
    car: &Car,
    curvature: track::CurvatureSource,
) -> Result<Track, Error> {
    let Some(p) = path else {
        return Ok(track::default_track());
    };
    let text_path = p.display().to_string();
    if let Some(name) = text_path.strip_prefix("embedded:") {
        return track::embedded(name).ok_or_else(|| {
            crate::InputError::new(
                &text_path,
                "track",
                format!(
                    "no embedded track `{name}`; shipped: {}",
                    track::EMBEDDED_TRACKS
                        .iter()
                        .map(|(n, _)| n.trim_end_matches(".toml"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
            .into()
        });
    }
    if !p.exists()
        && let Some(t) = track::embedded(&text_path)
    {
        return Ok(t);
    }
    track::load(
        p,
        &LoadOptions {
            vehicle_width_m: car.geometry.width_m,
            curvature_source: curvature,
        },
    )
}

/// `apex sim`.
#[derive(Debug, Clone)]
pub struct SimCommand {
    pub car: CarArgs,
    pub track: Option<PathBuf>,
    pub step_m: f64,
    pub json: bool,
    pub channels: Option<PathBuf>,
    pub force: bool,
    pub exact: bool,
    pub curvature_from: track::CurvatureSource,
}

impl Default for SimCommand {
    fn default() -> Self {
        SimCommand {
            car: CarArgs::default(),
            track: None,
            step_m: 5.0,
            json: false,
            channels: None,
            force: false,
            exact: false,
            curvature_from: track::CurvatureSource::default(),
        }
    }
}

/// A positive, finite command-line number no larger than `max`.
fn check_arg(flag: &str, value: Option<f64>, max: f64, unit: &str) -> Result<(), Error> {
    match value {
        Some(x) if !(x.is_finite() && x > 0.0 && x <= max) => Err(crate::InputError::new(
            flag,
            "value",
            format!("{x} is out of range; allowed: (0, {max}] {unit}"),
        )
        .into()),
        _ => Ok(()),
    }
}

fn check_step(step_m: f64) -> Result<(), Error> {
    check_arg("--step-m", Some(step_m), 100.0, "m")
}

fn sim_options(step_m: f64, exact: bool) -> crate::sim::SimOptions {
    crate::sim::SimOptions {
        step_m,
        mode: if exact {
            crate::sim::SolveMode::Exact
        } else {
            crate::sim::SolveMode::Envelope
        },
    }
}

pub fn sim(cmd: &SimCommand) -> Result<String, Error> {
    check_step(cmd.step_m)?;
    let (_, car) = load_car(&cmd.car)?;
    let track = load_track_with(cmd.track.as_deref(), &car, cmd.curvature_from)?;
    let lap = crate::sim::simulate(&car, &track, &sim_options(cmd.step_m, cmd.exact))?;
    if let Some(path) = &cmd.channels {
        fsutil::write_atomic(
            path,
            crate::report::channels_csv(&lap).as_bytes(),
            cmd.force,
        )?;
    }
    Ok(if cmd.json {
        crate::report::sim_json(&lap)
    } else {
        crate::report::sim_text(&lap)
    })
}

/// `apex score`.
#[derive(Debug, Clone)]
pub struct ScoreCommand {
    pub car: Option<PathBuf>,
    pub track: Option<PathBuf>,
    pub setups: Vec<PathBuf>,
    pub set: Vec<String>,
    pub step_m: f64,
    pub json: bool,
    pub curvature_from: track::CurvatureSource,
}

pub fn score(cmd: &ScoreCommand) -> Result<String, Error> {
    check_step(cmd.step_m)?;
    let mut rows = Vec::new();
    let mut track: Option<Track> = None;
    for s in &cmd.setups {
        let (_, car) = load_car(&CarArgs {
            car: cmd.car.clone(),
            setup: vec![s.clone()],
            set: cmd.set.clone(),
        })?;
        if track.is_none() {
            track = Some(load_track_with(
                cmd.track.as_deref(),
                &car,
                cmd.curvature_from,
            )?);
        }
        let lap = crate::sim::simulate(
            &car,
            track.as_ref().expect("loaded"),
            &sim_options(cmd.step_m, false),
        )?;
        rows.push((s.display().to_string(), lap));
    }
    rows.sort_by(|a, b| a.1.lap_time_s.total_cmp(&b.1.lap_time_s));
    Ok(if cmd.json {
        crate::report::score_json(&rows)
    } else {
        crate::report::score_text(&rows)
    })
}

/// `apex steady`.
#[derive(Debug, Clone)]
pub struct SteadyCommand {
    pub car: CarArgs,
    pub speed_kph: f64,
    pub lat_accel_mps2: Option<f64>,
    pub radius_m: Option<f64>,
    pub json: bool,
}

pub fn steady(cmd: &SteadyCommand) -> Result<String, Error> {
    check_arg("--speed-kph", Some(cmd.speed_kph), 500.0, "km/h")?;
    check_arg("--lat-accel-mps2", cmd.lat_accel_mps2, 100.0, "m/s^2")?;
    check_arg("--radius-m", cmd.radius_m, 1e5, "m")?;
    let (_, car) = load_car(&cmd.car)?;
    let analysis = crate::vehicle::steady::analyse(
        &car,
        cmd.speed_kph / 3.6,
        cmd.lat_accel_mps2,
        cmd.radius_m,
    );
    Ok(if cmd.json {
        crate::report::steady_json(&analysis)
    } else {
        crate::report::steady_text(&analysis)
    })
}
