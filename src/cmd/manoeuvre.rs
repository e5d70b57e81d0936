//! `apex manoeuvre KIND`: one standard manoeuvre in the time domain, its
//! metrics as a summary or JSON, its time history as a channels CSV, and,
//! with yaw control, the comparison of no control, torque redistribution
//! and ESP on the same manoeuvre.

use super::{CarArgs, check_arg, load_car};
use crate::dynamics::{
    self, Control, Kind, Manoeuvre, ModelKind, ModelOptions, Params, Run, TyreModel,
};
use crate::format::{KPH, r};
use crate::{Error, InputError, fsutil};
use serde_json::{Value, json};
use std::fmt::Write;
use std::path::PathBuf;

/// The manoeuvres on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum KindArg {
    /// ISO 7401 step steer at constant speed
    StepSteer,
    /// Slowly increasing steer at constant speed (ISO 4138)
    RampSteer,
    /// Sinusoidal steer at constant speed (ISO 7401), 1 Hz by default
    Sine,
    /// FMVSS 126 sine with dwell, 0.7 Hz, coasting
    SineWithDwell,
    /// Single lane change (first half of ISO 3888-1), path-following driver
    LaneChange,
    /// ISO 3888-1 double lane change, path-following driver
    DoubleLaneChange,
    /// Constant-radius circle with the speed rising (ISO 4138)
    Circle,
    /// Braking in a steady turn with the steering held (ISO 7975)
    BrakeInTurn,
    /// Throttle released in a steady turn with the steering held (ISO 9816)
    ThrottleOff,
}

impl KindArg {
    pub fn kind(self) -> Kind {
        match self {
            KindArg::StepSteer => Kind::StepSteer,
            KindArg::RampSteer => Kind::RampSteer,
            KindArg::Sine => Kind::Sine,
            KindArg::SineWithDwell => Kind::SineWithDwell,
            KindArg::LaneChange => Kind::LaneChange,
            KindArg::DoubleLaneChange => Kind::DoubleLaneChange,
            KindArg::Circle => Kind::Circle,
            KindArg::BrakeInTurn => Kind::BrakeInTurn,
            KindArg::ThrottleOff => Kind::ThrottleOff,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum ModelArg {
    /// Single-track (bicycle) model
    Single,
    /// Two-track model with wheel spins (default)
    #[default]
    TwoTrack,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum TyresArg {
    /// Linear tyres: cornering stiffness C(Fz) at the static load, no limit
    Linear,
    /// The car's Magic-Formula tyres with the friction ellipse (default)
    #[default]
    Mf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum ControlArg {
    /// No yaw control (default)
    #[default]
    None,
    /// ESP braking one wheel
    Esp,
    /// Front/rear torque redistribution (all-wheel-drive cars)
    Redistribution,
    /// Both
    Both,
}

impl ControlArg {
    fn control(self) -> Control {
        match self {
            ControlArg::None => Control::None,
            ControlArg::Esp => Control::Esp,
            ControlArg::Redistribution => Control::Redistribution,
            ControlArg::Both => Control::Both,
        }
    }
}

/// `apex manoeuvre` as given on the command line.
#[derive(Debug, Clone, clap::Args)]
pub struct ManoeuvreCommand {
    /// The manoeuvre
    #[arg(value_enum)]
    pub kind: KindArg,
    #[command(flatten)]
    pub car: CarArgs,
    /// Speed (the start speed of `circle`); default 100 km/h for step-steer, ramp-steer and sine, 80 for sine-with-dwell, the lane changes and brake-in-turn, 90 for throttle-off, 30 for circle
    #[arg(long, value_name = "KPH")]
    pub speed_kph: Option<f64>,
    /// Steer at the road wheels: the step, the end of the ramp, the sine's amplitude; default the linear model's steer for 4 m/s^2 (ramp: twice its steer at the friction limit; sine-with-dwell: 6.5 times its steer for 0.3 g, FMVSS 126)
    #[arg(
        long,
        value_name = "DEG",
        allow_negative_numbers = true,
        conflicts_with = "steer_wheel_deg"
    )]
    pub steer_deg: Option<f64>,
    /// The same given at the steering wheel
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub steer_wheel_deg: Option<f64>,
    /// Vehicle model
    #[arg(long, value_enum, default_value_t = ModelArg::TwoTrack)]
    pub model: ModelArg,
    /// Tyre model
    #[arg(long, value_enum, default_value_t = TyresArg::Mf)]
    pub tyres: TyresArg,
    /// Lateral and longitudinal load transfer in the single-track model (the two-track model always has it)
    #[arg(long)]
    pub load_transfer: bool,
    /// brake-in-turn: brake force at the contact patches; default the mass times 4 m/s^2
    #[arg(long, value_name = "N")]
    pub brake_n: Option<f64>,
    /// brake-in-turn: front share of the brake force; default the car's setup.brake_bias_front
    #[arg(long, value_name = "FRACTION")]
    pub brake_bias_front: Option<f64>,
    /// Yaw control; any but `none` also compares none, redistribution and ESP on the same manoeuvre
    #[arg(long, value_enum, default_value_t = ControlArg::None)]
    pub control: ControlArg,
    /// Length of the run; default per manoeuvre
    #[arg(long, value_name = "S")]
    pub duration_s: Option<f64>,
    /// circle, brake-in-turn, throttle-off: radius; default 40 m (circle), 100 m
    #[arg(long, value_name = "M")]
    pub radius_m: Option<f64>,
    /// sine, sine-with-dwell: frequency; default 1 Hz (sine), 0.7 Hz
    #[arg(long, value_name = "HZ")]
    pub frequency_hz: Option<f64>,
    /// circle: speed rise; default 0.5 m/s^2
    #[arg(long, value_name = "MPS2")]
    pub accel_mps2: Option<f64>,
    /// Integration and output step (CNAB2, one sample per step)
    #[arg(long, value_name = "MS", default_value_t = 1.0)]
    pub step_ms: f64,
    /// Wheel spin inertia of every wheel; default an estimate from the tyre radius (97 kg/m^2 R^4)
    #[arg(long, value_name = "KG_M2")]
    pub wheel_inertia_kg_m2: Option<f64>,
    /// Print one JSON object instead of the summary
    #[arg(long)]
    pub json: bool,
    /// Also write the time history to this CSV file (one row per step)
    #[arg(long, value_name = "FILE")]
    pub channels: Option<PathBuf>,
    /// Overwrite the --channels file if it exists (a regular file only)
    #[arg(long)]
    pub force: bool,
}

impl ManoeuvreCommand {
    /// The command with every option at its default.
    pub fn new(kind: KindArg) -> ManoeuvreCommand {
        ManoeuvreCommand {
            kind,
            car: CarArgs::default(),
            speed_kph: None,
            steer_deg: None,
            steer_wheel_deg: None,
            model: ModelArg::TwoTrack,
            tyres: TyresArg::Mf,
            load_transfer: false,
            brake_n: None,
            brake_bias_front: None,
            control: ControlArg::None,
            duration_s: None,
            radius_m: None,
            frequency_hz: None,
            accel_mps2: None,
            step_ms: 1.0,
            wheel_inertia_kg_m2: None,
            json: false,
            channels: None,
            force: false,
        }
    }
}

/// Most steps one run may take (the time history stays in memory).
pub const MAX_STEPS: f64 = 200_000.0;

fn bad(flag: &str, message: String) -> Error {
    InputError::new(flag, "value", message).into()
}

/// Range checks and combinations that do not make sense.
fn validate(cmd: &ManoeuvreCommand, kind: Kind) -> Result<(), Error> {
    check_arg("--speed-kph", cmd.speed_kph, 540.0, "km/h")?;
    if cmd.speed_kph.is_some_and(|v| v < 18.0) {
        return Err(bad(
            "--speed-kph",
            "below 18 km/h; allowed: [18, 540] km/h".into(),
        ));
    }
    for (flag, v, max) in [
        ("--steer-deg", cmd.steer_deg, 45.0),
        ("--steer-wheel-deg", cmd.steer_wheel_deg, 1080.0),
    ] {
        if let Some(x) = v
            && !(x.is_finite() && x.abs() <= max && x != 0.0)
        {
            return Err(bad(
                flag,
                format!("{x} is out of range; allowed: [-{max}, {max}] deg, not 0"),
            ));
        }
    }
    check_arg("--duration-s", cmd.duration_s, 600.0, "s")?;
    check_arg("--step-ms", Some(cmd.step_ms), 5.0, "ms")?;
    check_arg("--radius-m", cmd.radius_m, 5000.0, "m")?;
    check_arg("--frequency-hz", cmd.frequency_hz, 5.0, "Hz")?;
    check_arg("--accel-mps2", cmd.accel_mps2, 5.0, "m/s^2")?;
    check_arg("--brake-n", cmd.brake_n, 1e6, "N")?;
    check_arg(
        "--wheel-inertia-kg-m2",
        cmd.wheel_inertia_kg_m2,
        50.0,
        "kg m^2",
    )?;
    if let Some(b) = cmd.brake_bias_front
        && !(0.0..=1.0).contains(&b)
    {
        return Err(bad(
            "--brake-bias-front",
            format!("{b} is out of range; allowed: [0, 1]"),
        ));
    }
    if cmd.radius_m.is_some_and(|r| r < 5.0) {
        return Err(bad("--radius-m", "below 5 m; allowed: [5, 5000] m".into()));
    }
    let name = kind.as_str();
    let only = |flag: &str, given: bool, ok: bool, kinds: &str| {
        if given && !ok {
            Err(bad(
                flag,
                format!("does not apply to {name}; it is for {kinds}"),
            ))
        } else {
            Ok(())
        }
    };
    if kind.driver_steers() {
        let given = cmd.steer_deg.is_some() || cmd.steer_wheel_deg.is_some();
        let flag = if cmd.steer_deg.is_some() {
            "--steer-deg"
        } else {
            "--steer-wheel-deg"
        };
        if given {
            return Err(bad(
                flag,
                format!(
                    "{name} is steered by the path-following driver; the steer is not a parameter"
                ),
            ));
        }
    }
    let circles = matches!(kind, Kind::Circle | Kind::BrakeInTurn | Kind::ThrottleOff);
    only(
        "--radius-m",
        cmd.radius_m.is_some(),
        circles,
        "circle, brake-in-turn, throttle-off",
    )?;
    let sines = matches!(kind, Kind::Sine | Kind::SineWithDwell);
    only(
        "--frequency-hz",
        cmd.frequency_hz.is_some(),
        sines,
        "sine, sine-with-dwell",
    )?;
    only(
        "--accel-mps2",
        cmd.accel_mps2.is_some(),
        kind == Kind::Circle,
        "circle",
    )?;
    let braking = kind == Kind::BrakeInTurn;
    only("--brake-n", cmd.brake_n.is_some(), braking, "brake-in-turn")?;
    only(
        "--brake-bias-front",
        cmd.brake_bias_front.is_some(),
        braking,
        "brake-in-turn",
    )?;
    if cmd.control != ControlArg::None && cmd.model == ModelArg::Single {
        return Err(bad(
            "--control",
            "yaw control brakes single wheels and needs --model two-track".into(),
        ));
    }
    Ok(())
}

/// The model options and the manoeuvre of the command for `params`'s car.
fn manoeuvre(cmd: &ManoeuvreCommand, kind: Kind, steering_ratio: f64) -> Manoeuvre {
    let speed = cmd.speed_kph.unwrap_or(kind.default_speed_kph()) / KPH;
    let mut m = Manoeuvre::new(kind, speed);
    m.steer_rad = cmd
        .steer_deg
        .map(f64::to_radians)
        .or(cmd.steer_wheel_deg.map(|d| d.to_radians() / steering_ratio));
    m.duration_s = cmd.duration_s;
    m.radius_m = cmd.radius_m;
    m.frequency_hz = cmd.frequency_hz;
    m.brake_n = cmd.brake_n;
    m.brake_front = cmd.brake_bias_front;
    m.accel_mps2 = cmd.accel_mps2;
    m.control = cmd.control.control();
    m
}

/// Run `apex manoeuvre`.
pub fn run(cmd: &ManoeuvreCommand) -> Result<String, Error> {
    let kind = cmd.kind.kind();
    validate(cmd, kind)?;
    let (_, car) = load_car(&cmd.car)?;
    let options = ModelOptions {
        model: match cmd.model {
            ModelArg::Single => ModelKind::SingleTrack,
            ModelArg::TwoTrack => ModelKind::TwoTrack,
        },
        tyres: match cmd.tyres {
            TyresArg::Linear => TyreModel::Linear,
            TyresArg::Mf => TyreModel::MagicFormula,
        },
        load_transfer: cmd.load_transfer,
        step_s: cmd.step_ms / 1000.0,
        integrator: Default::default(),
        wheel_inertia_kg_m2: cmd.wheel_inertia_kg_m2,
    };
    let params = Params::new(&car, options);
    let m = manoeuvre(cmd, kind, params.steering_ratio());
    let awd = car.powertrain.layout == crate::car::Layout::Awd;
    if m.control.redistribution() && !awd {
        return Err(bad(
            "--control",
            format!(
                "torque redistribution needs an all-wheel-drive car; {} is {} (try --set powertrain.layout=awd)",
                car.name,
                format!("{:?}", car.powertrain.layout).to_lowercase()
            ),
        ));
    }
    let plan = dynamics::manoeuvre::Plan::new(&params, &m)?;
    if plan.duration_s / options.step_s > MAX_STEPS {
        return Err(bad(
            "--duration-s",
            format!(
                "{} s at {} ms is more than {MAX_STEPS} steps; shorten the run or lengthen the step",
                plan.duration_s, cmd.step_ms
            ),
        ));
    }
    // The per-tyre detail only when the channels are written (the same run).
    let run = if cmd.channels.is_some() {
        dynamics::simulate::run_plan_detailed(&params, &plan)
    } else {
        dynamics::simulate::run_plan(&params, &plan)
    };
    let comparison = if m.control == Control::None {
        Vec::new()
    } else {
        compare(&params, &m, awd)?
    };
    if let Some(path) = &cmd.channels {
        let csv = dynamics::channels::channels_csv(&run, params.steering_ratio());
        fsutil::write_atomic(path, csv.as_bytes(), cmd.force)?;
    }
    Ok(if cmd.json {
        serde_json::to_string_pretty(&report_value(&params, &run, &comparison)).expect("json")
    } else {
        report_text(&params, &run, &comparison)
    })
}

/// One row of the control comparison (`None` = not available on this car).
pub struct Compared {
    pub control: Control,
    pub run: Option<Run>,
}

/// The same manoeuvre with no control, redistribution, ESP (and both when asked).
fn compare(p: &Params, m: &Manoeuvre, awd: bool) -> Result<Vec<Compared>, Error> {
    let mut controls = vec![Control::None, Control::Redistribution, Control::Esp];
    if m.control == Control::Both {
        controls.push(Control::Both);
    }
    controls
        .into_iter()
        .map(|c| {
            if c.redistribution() && !awd {
                return Ok(Compared {
                    control: c,
                    run: None,
                });
            }
            let mut mc = *m;
            mc.control = c;
            Ok(Compared {
                control: c,
                run: Some(dynamics::simulate(p, &mc)?),
            })
        })
        .collect()
}

/// Round every float of a JSON value to 4 decimals (NaN and infinities become null).
fn rounded(v: Value) -> Value {
    match v {
        Value::Number(n) => match n.as_f64() {
            Some(x) if n.is_f64() => json!(r(x, 4)),
            _ => Value::Number(n),
        },
        Value::Array(a) => Value::Array(a.into_iter().map(rounded).collect()),
        Value::Object(o) => Value::Object(o.into_iter().map(|(k, v)| (k, rounded(v))).collect()),
        other => other,
    }
}

/// Standard each manoeuvre follows.
fn standard(kind: Kind) -> &'static str {
    match kind {
        Kind::StepSteer | Kind::Sine => "ISO 7401",
        Kind::RampSteer | Kind::Circle => "ISO 4138",
        Kind::SineWithDwell => "FMVSS 126",
        Kind::LaneChange | Kind::DoubleLaneChange => "ISO 3888-1",
        Kind::BrakeInTurn => "ISO 7975",
        Kind::ThrottleOff => "ISO 9816",
    }
}

fn comparison_value(rows: &[Compared]) -> Value {
    Value::Array(
        rows.iter()
            .map(|c| match &c.run {
                None => json!({ "control": c.control.as_str(), "available": false }),
                Some(run) => {
                    let m = &run.metrics;
                    json!({
                        "control": c.control.as_str(),
                        "available": true,
                        "outcome": run.outcome.as_str(),
                        "yaw_error_rms_deg_s": m.yaw_error_rms_deg_s,
                        "yaw_error_max_deg_s": m.yaw_error_max_deg_s,
                        "path_deviation_max_m": m.path_deviation_max_m,
                        "speed_lost_kph": m.speed_lost_kph,
                        "peak_jerk_mps3": m.peak_jerk_mps3,
                        "max_beta_deg": m.max_beta_deg,
                        "esp_active_s": m.esp_active_s,
                    })
                }
            })
            .collect(),
    )
}

/// The `apex manoeuvre --json` object.
pub fn report_value(p: &Params, run: &Run, comparison: &[Compared]) -> Value {
    let plan = &run.plan;
    let sr = p.steering_ratio();
    let v = plan.speed_mps;
    let mode = p.linear_yaw_mode(v);
    let linear = json!({
        "understeer_gradient_deg_per_g": p.understeer_gradient.to_degrees() * crate::G_MPS2,
        "characteristic_speed_mps": (p.understeer_gradient > 0.0).then(|| (p.vm.wheelbase_m / p.understeer_gradient).sqrt()),
        "critical_speed_mps": p.critical_speed_mps(),
        "yaw_gain_per_s": p.linear_yaw_gain(v),
        "yaw_frequency_hz": mode.map(|m| m.0),
        "yaw_damping": mode.map(|m| m.1),
    });
    let opts = &p.options;
    rounded(json!({
        "car": p.car_name,
        "manoeuvre": plan.kind.as_str(),
        "standard": standard(plan.kind),
        "model": opts.model,
        "tyres": opts.tyres,
        "load_transfer": opts.transfers_load(),
        "control": plan.control.as_str(),
        "speed_kph": v * KPH,
        "steer_road_deg": plan.steer_amplitude_rad.to_degrees(),
        "steer_wheel_deg": plan.steer_amplitude_rad.to_degrees() * sr,
        "step_ms": run.step_s * 1000.0,
        "integrator": opts.integrator,
        "duration_s": run.samples.last().map(|s| s.t_s).unwrap_or(0.0),
        "outcome": run.outcome.as_str(),
        "samples": run.samples.len(),
        "substepped_steps": run.substepped_steps,
        "linear": linear,
        "metrics": serde_json::to_value(&run.metrics).expect("metrics serialise"),
        "comparison": if comparison.is_empty() { Value::Null } else { comparison_value(comparison) },
    }))
}

fn opt(x: Option<f64>, d: usize, unit: &str) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.d$}{unit}"),
        _ => "--".into(),
    }
}

/// Human summary.
pub fn report_text(p: &Params, run: &Run, comparison: &[Compared]) -> String {
    let plan = &run.plan;
    let m = &run.metrics;
    let sr = p.steering_ratio();
    let mut s = String::new();
    let opts = &p.options;
    let model = match opts.model {
        ModelKind::SingleTrack if opts.load_transfer => "single-track with load transfer",
        ModelKind::SingleTrack => "single-track",
        ModelKind::TwoTrack => "two-track",
    };
    let tyres = match opts.tyres {
        TyreModel::Linear => "linear tyres",
        TyreModel::MagicFormula => "Magic-Formula tyres",
    };
    let _ = writeln!(
        s,
        "{}: {} ({}), {model}, {tyres}, control {}",
        p.car_name,
        plan.kind.as_str(),
        standard(plan.kind),
        plan.control.as_str()
    );
    let steer = if plan.kind.driver_steers() {
        "steered by the path-following driver".to_string()
    } else {
        format!(
            "steer {:.2} deg road wheel ({:.1} deg steering wheel)",
            plan.steer_amplitude_rad.to_degrees(),
            plan.steer_amplitude_rad.to_degrees() * sr
        )
    };
    let _ = writeln!(s, "entry         {:.0} km/h, {steer}", plan.speed_mps * KPH);
    let last_t = run.samples.last().map(|x| x.t_s).unwrap_or(0.0);
    let _ = writeln!(
        s,
        "outcome       {} after {:.2} s ({} samples, step {:.2} ms)",
        run.outcome.as_str(),
        last_t,
        run.samples.len(),
        run.step_s * 1000.0
    );
    kind_text(&mut s, p, run);
    let _ = writeln!(
        s,
        "peaks         a_y {:.2} m/s^2, beta {:.2} deg, yaw rate {:.1} deg/s",
        m.max_lateral_accel_mps2, m.max_beta_deg, m.max_yaw_rate_deg_s
    );
    // Off a path the driver follows, the deviation is signed (+ = left);
    // from the reference car's path it is a distance.
    let (what, last) = if plan.kind.driver_steers() {
        ("path", format!("{:+.2}", m.path_deviation_final_m))
    } else {
        (
            "reference car's path",
            format!("{:.2}", m.path_deviation_final_m),
        )
    };
    let _ = writeln!(
        s,
        "vs reference  yaw-rate error rms {:.2}, max {:.2} deg/s; deviation from the {what} max {:.2} m, final {last} m",
        m.yaw_error_rms_deg_s, m.yaw_error_max_deg_s, m.path_deviation_max_m
    );
    let radius = match m.final_path_radius_m {
        Some(r) if r > 2000.0 => "straight".to_string(),
        other => opt(other, 1, " m"),
    };
    let _ = writeln!(
        s,
        "speed         entry {:.1}, final {:.1} km/h, lost {:.1} km/h; final path radius {radius}",
        m.entry_speed_kph, m.final_speed_kph, m.speed_lost_kph
    );
    let _ = writeln!(
        s,
        "comfort       peak longitudinal jerk {:.1} m/s^3; tyres dissipated {:.1} kJ{}",
        m.peak_jerk_mps3,
        m.tyre_energy_kj,
        if m.esp_active_s > 0.0 {
            format!("; ESP braked {:.2} s", m.esp_active_s)
        } else {
            String::new()
        }
    );
    let stability = if m.stable {
        "stable".to_string()
    } else {
        format!(
            "divergent{}",
            m.divergence_rate_per_s
                .map(|r| format!(", growth rate {r:.3} 1/s"))
                .unwrap_or_default()
        )
    };
    let _ = writeln!(s, "stability     {stability}");
    if !comparison.is_empty() {
        comparison_text(&mut s, comparison);
    }
    s.pop();
    s
}

/// The manoeuvre's own measures.
fn kind_text(s: &mut String, p: &Params, run: &Run) {
    let m = &run.metrics;
    let sr = p.steering_ratio();
    if let Some(st) = &m.step {
        let lin = st.linear_yaw_gain_per_s;
        let _ = writeln!(
            s,
            "steady state  yaw rate {:.2} deg/s, a_y {:.2} m/s^2, beta {:.2} deg{}",
            st.steady_yaw_rate_deg_s,
            st.steady_lateral_accel_mps2,
            st.steady_beta_deg,
            if st.settled { "" } else { " (not settled)" }
        );
        let _ = writeln!(
            s,
            "yaw gain      {:.3} 1/s; linear model V/(L + K V^2) {:.3} 1/s ({:+.2} %)",
            st.yaw_gain_per_s,
            lin,
            (st.yaw_gain_per_s / lin - 1.0) * 100.0
        );
        let _ = writeln!(
            s,
            "response      rise {} (10-90 %), to 90 % {}, to peak {}, overshoot {}, a_y to 90 % {}",
            opt(st.rise_time_s, 3, " s"),
            opt(st.response_time_s, 3, " s"),
            opt(st.peak_time_s, 3, " s"),
            opt(st.overshoot_pct, 1, " %"),
            opt(st.lateral_accel_response_time_s, 3, " s")
        );
        let lm = p.linear_yaw_mode(run.plan.speed_mps);
        let _ = writeln!(
            s,
            "yaw mode      {}, damping {} (linear model {}, {})",
            opt(st.yaw_frequency_hz, 3, " Hz"),
            opt(st.yaw_damping, 3, ""),
            opt(lm.map(|x| x.0), 3, " Hz"),
            opt(lm.map(|x| x.1), 3, "")
        );
    }
    if let Some(x) = &m.sine {
        let _ = writeln!(
            s,
            "at {:.2} Hz    yaw gain {:.3} 1/s, lag {:.1} deg ({:.0} ms); a_y gain {:.1} m/s^2/rad, lag {:.1} deg ({:.0} ms)",
            x.frequency_hz,
            x.yaw_gain_per_s,
            x.yaw_phase_lag_deg,
            x.yaw_delay_ms,
            x.lateral_accel_gain,
            x.lateral_accel_phase_lag_deg,
            x.lateral_accel_delay_ms
        );
    }
    if let Some(d) = &m.dwell {
        let _ = writeln!(
            s,
            "FMVSS 126     amplitude {:.0} deg steering wheel; yaw ratio {:.1} % at 1.0 s (<= 35), {:.1} % at 1.75 s (<= 20); lateral displacement {:.2} m (>= 1.83): {}",
            d.amplitude_wheel_deg,
            d.yaw_ratio_1_0s_pct,
            d.yaw_ratio_1_75s_pct,
            d.lateral_displacement_m,
            if d.passes { "pass" } else { "fail" }
        );
    }
    if let Some(l) = &m.lanes {
        let _ = writeln!(
            s,
            "lanes         {}; exit {:.1} km/h; steering wheel up to {:.0} deg",
            if l.clean {
                "clean (inside every lane)".to_string()
            } else {
                format!("outside a lane by up to {:.2} m", l.gate_excess_max_m)
            },
            l.exit_speed_kph,
            l.max_steer_wheel_deg
        );
    }
    if let Some(c) = &m.circle {
        let _ = writeln!(
            s,
            "circle        R {:.0} m: held a_y {:.2} m/s^2 at {:.1} km/h with {:.0} deg steering wheel; understeer gradient {}",
            c.radius_m,
            c.max_lateral_accel_mps2,
            c.speed_at_max_kph,
            c.steer_wheel_at_max_deg,
            opt(c.understeer_gradient_deg_per_g, 3, " deg/g")
        );
    }
    if let Some(rm) = &m.ramp {
        let _ = writeln!(
            s,
            "ramp          max a_y {:.2} m/s^2 at {:.0} deg steering wheel; understeer gradient {}",
            rm.max_lateral_accel_mps2,
            rm.steer_wheel_at_max_deg,
            opt(rm.understeer_gradient_deg_per_g, 3, " deg/g")
        );
    }
    if let Some(t) = &m.in_turn {
        let _ = writeln!(
            s,
            "after {:.1} s   yaw rate {:.2} -> {:.2} deg/s in 1 s (x{:.3}; x{:.3} of the circle's), beta {:.2} -> {:.2} deg, rear slip up to {:.2} deg, path radius {}, decel {:.2} m/s^2",
            t.action_s,
            t.yaw_rate_before_deg_s,
            t.yaw_rate_1s_deg_s,
            t.yaw_ratio_1s,
            t.yaw_ratio_to_path_1s,
            t.beta_before_deg,
            t.beta_1s_deg,
            t.max_rear_slip_deg,
            opt(t.path_radius_1s_m, 1, " m"),
            t.mean_decel_mps2
        );
    }
    let _ = sr;
}

fn comparison_text(s: &mut String, rows: &[Compared]) {
    let _ = writeln!(
        s,
        "control comparison (same manoeuvre):\n  control          outcome     yaw err rms/max deg/s   path dev m   speed lost km/h   peak jerk m/s^3"
    );
    for c in rows {
        match &c.run {
            None => {
                let _ = writeln!(
                    s,
                    "  {:<16} not available (needs all-wheel drive)",
                    c.control.as_str()
                );
            }
            Some(run) => {
                let m = &run.metrics;
                let _ = writeln!(
                    s,
                    "  {:<16} {:<11} {:>9.2} / {:<9.2} {:>10.2} {:>17.1} {:>17.1}",
                    c.control.as_str(),
                    run.outcome.as_str(),
                    m.yaw_error_rms_deg_s,
                    m.yaw_error_max_deg_s,
                    m.path_deviation_max_m,
                    m.speed_lost_kph,
                    m.peak_jerk_mps3
                );
            }
        }
    }
}
