//! The standard manoeuvres and their parameters, and the [`Plan`] each
//! resolves to: a steer source (an open-loop profile or the path-following
//! driver), a speed source, a brake schedule, a duration and the instant
//! the metrics measure from.
//!
//! | kind | standard | what happens |
//! |---|---|---|
//! | `step-steer` | ISO 7401 | constant speed, steer stepped at 400 deg/s (steering wheel) at 0.5 s |
//! | `ramp-steer` | ISO 4138 (slowly increasing steer) | constant speed, steer rising linearly from 0.5 s |
//! | `sine` | ISO 7401 (sinusoidal input) | constant speed, 1 Hz sine steer from 0.5 s |
//! | `sine-with-dwell` | FMVSS 126 / UN R140 | coasting from 80 km/h, 0.7 Hz sine with 0.5 s dwell at the second peak |
//! | `lane-change`, `double-lane-change` | ISO 3888-1 | path-following driver through the lanes at constant speed |
//! | `circle` | ISO 4138 (constant radius) | driver on a circle, speed rising slowly until the car leaves it |
//! | `brake-in-turn` | ISO 7975 | steady circle, then steering fixed and a brake force applied |
//! | `throttle-off` | ISO 9816 | steady circle, then steering fixed and the throttle released |

use super::Control;
use super::course::{LaneCourse, Path};
use super::driver::PathDriver;
use super::params::Params;
use crate::G_MPS2;
use crate::InputError;

/// The manoeuvres.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    StepSteer,
    RampSteer,
    Sine,
    SineWithDwell,
    LaneChange,
    DoubleLaneChange,
    Circle,
    BrakeInTurn,
    ThrottleOff,
}

impl Kind {
    pub const ALL: [Kind; 9] = [
        Kind::StepSteer,
        Kind::RampSteer,
        Kind::Sine,
        Kind::SineWithDwell,
        Kind::LaneChange,
        Kind::DoubleLaneChange,
        Kind::Circle,
        Kind::BrakeInTurn,
        Kind::ThrottleOff,
    ];

    pub fn as_str(&self) -> &'static str {
        match self {
            Kind::StepSteer => "step-steer",
            Kind::RampSteer => "ramp-steer",
            Kind::Sine => "sine",
            Kind::SineWithDwell => "sine-with-dwell",
            Kind::LaneChange => "lane-change",
            Kind::DoubleLaneChange => "double-lane-change",
            Kind::Circle => "circle",
            Kind::BrakeInTurn => "brake-in-turn",
            Kind::ThrottleOff => "throttle-off",
        }
    }

    /// Whether the simulated driver steers (the steer is not a parameter).
    pub fn driver_steers(&self) -> bool {
        matches!(
            self,
            Kind::LaneChange
                | Kind::DoubleLaneChange
                | Kind::Circle
                | Kind::BrakeInTurn
                | Kind::ThrottleOff
        )
    }

    /// Default speed [km/h].
    pub fn default_speed_kph(&self) -> f64 {
        match self {
            Kind::StepSteer | Kind::RampSteer | Kind::Sine => 100.0,
            Kind::SineWithDwell | Kind::LaneChange | Kind::DoubleLaneChange => 80.0,
            Kind::Circle => 30.0,
            Kind::BrakeInTurn => 80.0,
            Kind::ThrottleOff => 90.0,
        }
    }
}

/// A manoeuvre as asked for: the kind and its parameters (`None` = the
/// kind's default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Manoeuvre {
    pub kind: Kind,
    /// Entry speed [m/s] (the start speed of the circle).
    pub speed_mps: f64,
    /// Steer amplitude at the road wheels [rad]: the step, the ramp's end,
    /// the sine's amplitude.
    pub steer_rad: Option<f64>,
    pub duration_s: Option<f64>,
    /// Circle radius [m] (`circle`, `brake-in-turn`, `throttle-off`).
    pub radius_m: Option<f64>,
    /// Sine frequency [Hz].
    pub frequency_hz: Option<f64>,
    /// Brake force at the contact patches [N] and its front share.
    pub brake_n: Option<f64>,
    pub brake_front: Option<f64>,
    /// Speed rise on the circle [m/s^2].
    pub accel_mps2: Option<f64>,
    pub control: Control,
}

impl Manoeuvre {
    /// A manoeuvre of `kind` at `speed_mps` with every other parameter at its default.
    pub fn new(kind: Kind, speed_mps: f64) -> Manoeuvre {
        Manoeuvre {
            kind,
            speed_mps,
            steer_rad: None,
            duration_s: None,
            radius_m: None,
            frequency_hz: None,
            brake_n: None,
            brake_front: None,
            accel_mps2: None,
            control: Control::None,
        }
    }
}

/// An open-loop road-wheel steer profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Profile {
    /// Held at `amplitude` from the start.
    Constant { amplitude: f64 },
    /// From 0 at `t0` to `amplitude` at `rate` [rad/s], then held.
    Step { t0: f64, amplitude: f64, rate: f64 },
    /// Rising at `rate` from `t0`.
    Ramp { t0: f64, rate: f64 },
    /// `amplitude sin(2 pi f (t - t0))` from `t0`.
    Sine { t0: f64, amplitude: f64, freq: f64 },
    /// FMVSS 126: a sine up to its second peak (3/4 period), held there
    /// for `dwell`, then the last quarter period back to zero.
    SineDwell {
        t0: f64,
        amplitude: f64,
        freq: f64,
        dwell: f64,
    },
}

/// A sine for [`Profile::at_by`]: a trait rather than a closure, so that
/// the time loop's (`simulate::SinCosCache`) can be marked to inline
/// into the loop's vector-compiled copy (a closure cannot).
pub trait Sine {
    fn sin(&self, x: f64) -> f64;
}

/// The library's sine.
struct LibrarySine;

impl Sine for LibrarySine {
    #[inline]
    fn sin(&self, x: f64) -> f64 {
        x.sin()
    }
}

impl Profile {
    /// Road-wheel steer at time `t` [rad].
    pub fn at(&self, t: f64) -> f64 {
        self.at_by(t, &LibrarySine)
    }

    /// [`Profile::at`] with the sine computed by `sin` (the time loop
    /// passes one that rotates the previous stage's sine, see
    /// `simulate::SinCosCache`: the phase moves little within a step).
    #[inline(always)]
    pub fn at_by(&self, t: f64, sin: &impl Sine) -> f64 {
        use std::f64::consts::PI;
        match *self {
            Profile::Constant { amplitude } => amplitude,
            Profile::Step {
                t0,
                amplitude,
                rate,
            } => {
                let x = (t - t0).max(0.0) * rate;
                x.min(amplitude.abs()) * amplitude.signum()
            }
            Profile::Ramp { t0, rate } => (t - t0).max(0.0) * rate,
            Profile::Sine {
                t0,
                amplitude,
                freq,
            } => {
                if t <= t0 {
                    0.0
                } else {
                    amplitude * sin.sin(2.0 * PI * freq * (t - t0))
                }
            }
            Profile::SineDwell {
                t0,
                amplitude,
                freq,
                dwell,
            } => {
                let tau = t - t0;
                let three_q = 0.75 / freq;
                if tau <= 0.0 {
                    0.0
                } else if tau <= three_q {
                    amplitude * sin.sin(2.0 * PI * freq * tau)
                } else if tau <= three_q + dwell {
                    -amplitude
                } else if tau <= 1.0 / freq + dwell {
                    amplitude * sin.sin(2.0 * PI * freq * (tau - dwell))
                } else {
                    0.0
                }
            }
        }
    }
}

/// Where the steer comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum SteerSource {
    Open(Profile),
    /// The path-following driver; from `freeze_at_s` on the steering wheel
    /// is held where it is.
    Driver {
        driver: PathDriver,
        freeze_at_s: Option<f64>,
    },
}

/// A brake application: the force rises linearly over `ramp_s` from `t0_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeSchedule {
    pub t0_s: f64,
    pub ramp_s: f64,
    pub force_n: f64,
    pub front: f64,
}

impl BrakeSchedule {
    pub fn at(&self, t: f64) -> f64 {
        if t <= self.t0_s {
            0.0
        } else {
            self.force_n * ((t - self.t0_s) / self.ramp_s.max(1e-9)).min(1.0)
        }
    }
}

/// How the car starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    /// Straight ahead at `x_m`.
    Straight { x_m: f64 },
    /// In the linear model's steady state on the plan's circle.
    OnCircle,
}

/// A manoeuvre resolved into what the simulation runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub kind: Kind,
    pub steer: SteerSource,
    /// The path the deviation is measured from (the straight line for
    /// open-loop steer).
    pub path: Path,
    pub speed_mps: f64,
    /// Target speed rise [m/s^2] (the circle).
    pub accel_mps2: f64,
    /// From this time on the throttle is closed.
    pub throttle_off_at_s: Option<f64>,
    pub brake: Option<BrakeSchedule>,
    pub duration_s: f64,
    /// The instant the manoeuvre's metrics count from (ISO 7401: 50 % of
    /// the steer step; the brake or throttle action; the course entry).
    pub event_s: f64,
    pub start: Start,
    /// A path deviation beyond this ends the run [m].
    pub max_deviation_m: Option<f64>,
    /// The run ends when the car passes this `x` [m] (lane changes).
    pub end_x_m: Option<f64>,
    pub control: Control,
    /// Road-wheel steer amplitude [rad] (open-loop kinds; the sine with
    /// dwell's `A` times its multiple).
    pub steer_amplitude_rad: f64,
    /// Sine frequency [Hz].
    pub frequency_hz: f64,
    pub radius_m: Option<f64>,
}

/// ISO 7401 steering-wheel rate of the step [deg/s].
pub const STEP_WHEEL_RATE_DEG_S: f64 = 400.0;
/// Start of the open-loop inputs [s].
pub const INPUT_START_S: f64 = 0.5;
/// Settling time on the circle before a brake or throttle action [s].
pub const CIRCLE_SETTLE_S: f64 = 3.0;
/// Lateral acceleration the default steer of the step, the sine and the
/// ISO 7401 reference aims at, in the linear model [m/s^2].
pub const REFERENCE_AY_MPS2: f64 = 4.0;

impl Plan {
    /// Resolve `m` for the car of `p`. Errors name the parameter.
    pub fn new(p: &Params, m: &Manoeuvre) -> Result<Plan, InputError> {
        let v = m.speed_mps;
        let bad = |place: &str, msg: String| Err(InputError::new("manoeuvre", place, msg));
        if !(v.is_finite() && (5.0..=150.0).contains(&v)) {
            return bad(
                "speed",
                format!("{v} m/s is out of range; allowed: [5, 150] m/s"),
            );
        }
        if m.steer_rad.is_some() && m.kind.driver_steers() {
            return bad(
                "steer",
                format!(
                    "{} is steered by the path-following driver; the steer is not a parameter",
                    m.kind.as_str()
                ),
            );
        }
        if m.control != Control::None && p.options.model != super::ModelKind::TwoTrack {
            return bad(
                "control",
                "yaw control brakes single wheels and needs the two-track model".into(),
            );
        }
        let default_steer = p.linear_steer_for_ay(v, REFERENCE_AY_MPS2);
        let steer = m.steer_rad.unwrap_or(default_steer);
        let sr = p.steering_ratio();
        let mut plan = Plan {
            kind: m.kind,
            steer: SteerSource::Open(Profile::Constant { amplitude: 0.0 }),
            path: Path::Straight,
            speed_mps: v,
            accel_mps2: 0.0,
            throttle_off_at_s: None,
            brake: None,
            duration_s: 5.0,
            event_s: INPUT_START_S,
            start: Start::Straight { x_m: 0.0 },
            max_deviation_m: None,
            end_x_m: None,
            control: m.control,
            steer_amplitude_rad: steer,
            frequency_hz: m.frequency_hz.unwrap_or(1.0),
            radius_m: None,
        };
        match m.kind {
            Kind::StepSteer => {
                let rate = STEP_WHEEL_RATE_DEG_S.to_radians() / sr;
                plan.steer = SteerSource::Open(Profile::Step {
                    t0: INPUT_START_S,
                    amplitude: steer,
                    rate,
                });
                plan.event_s = INPUT_START_S + 0.5 * steer.abs() / rate;
                plan.duration_s = 5.0;
            }
            Kind::RampSteer => ramp(p, m, &mut plan),
            Kind::Sine => {
                plan.steer = SteerSource::Open(Profile::Sine {
                    t0: INPUT_START_S,
                    amplitude: steer,
                    freq: plan.frequency_hz,
                });
                plan.duration_s = INPUT_START_S + 5.0 / plan.frequency_hz;
            }
            Kind::SineWithDwell => sine_with_dwell(p, m, &mut plan),
            Kind::LaneChange | Kind::DoubleLaneChange => lanes(p, m, &mut plan),
            Kind::Circle => circle(m, &mut plan),
            Kind::BrakeInTurn | Kind::ThrottleOff => in_turn(p, m, &mut plan)?,
        }
        if let Some(d) = m.duration_s {
            plan.duration_s = d;
        }
        Ok(plan)
    }
}

/// Ramp steer: to the given steer (default twice the linear model's steer
/// at the point-mass friction limit) over the run.
fn ramp(p: &Params, m: &Manoeuvre, plan: &mut Plan) {
    let duration = m.duration_s.unwrap_or(12.0);
    let end = m.steer_rad.unwrap_or_else(|| {
        2.0 * p.linear_steer_for_ay(m.speed_mps, p.lateral_limit_mps2(m.speed_mps))
    });
    plan.steer_amplitude_rad = end;
    plan.steer = SteerSource::Open(Profile::Ramp {
        t0: INPUT_START_S,
        rate: end / (duration - INPUT_START_S).max(0.5),
    });
    plan.duration_s = duration;
}

/// FMVSS 126 S7.9: `A` = the steering-wheel angle for 0.3 g in the slowly
/// increasing steer test (here the linear model's), amplitude 6.5 `A` up to
/// 270 deg at the steering wheel; 0.7 Hz, 500 ms dwell; coasting.
fn sine_with_dwell(p: &Params, m: &Manoeuvre, plan: &mut Plan) {
    let sr = p.steering_ratio();
    let a = p.linear_steer_for_ay(m.speed_mps, 0.3 * G_MPS2);
    let amp = m
        .steer_rad
        .unwrap_or_else(|| (6.5 * a).min(270f64.to_radians() / sr));
    let freq = m.frequency_hz.unwrap_or(0.7);
    plan.frequency_hz = freq;
    plan.steer_amplitude_rad = amp;
    plan.steer = SteerSource::Open(Profile::SineDwell {
        t0: INPUT_START_S,
        amplitude: amp,
        freq,
        dwell: 0.5,
    });
    plan.throttle_off_at_s = Some(INPUT_START_S);
    plan.duration_s = INPUT_START_S + 1.0 / freq + 0.5 + 2.5;
}

/// ISO 3888-1 lanes: start 10 m before the first gate, end 30 m after the last.
fn lanes(p: &Params, m: &Manoeuvre, plan: &mut Plan) {
    let course = if m.kind == Kind::LaneChange {
        LaneCourse::iso3888_single(p.width_m)
    } else {
        LaneCourse::iso3888_double(p.width_m)
    };
    let end = course.end_x_m + 30.0;
    plan.steer = SteerSource::Driver {
        driver: PathDriver::default(),
        freeze_at_s: None,
    };
    plan.start = Start::Straight { x_m: -10.0 };
    plan.event_s = 10.0 / m.speed_mps;
    plan.duration_s = (end + 10.0) / m.speed_mps * 1.5 + 1.0;
    plan.end_x_m = Some(end);
    plan.max_deviation_m = Some(8.0);
    plan.path = Path::Lanes(course);
}

/// ISO 4138 constant radius: default 40 m, speed rising at 0.5 m/s^2 until
/// the car is 2 m off the circle (its limit) or the time is up.
fn circle(m: &Manoeuvre, plan: &mut Plan) {
    let r = m.radius_m.unwrap_or(40.0);
    plan.radius_m = Some(r);
    plan.path = Path::Circle { radius_m: r };
    plan.steer = SteerSource::Driver {
        driver: PathDriver::default(),
        freeze_at_s: None,
    };
    plan.start = Start::OnCircle;
    plan.accel_mps2 = m.accel_mps2.unwrap_or(0.5);
    plan.event_s = 1.0;
    plan.duration_s = 60.0;
    plan.max_deviation_m = Some(2.0);
}

/// ISO 7975 / ISO 9816: steady on a circle (default 100 m) for
/// [`CIRCLE_SETTLE_S`], then the steering wheel held and the brake applied
/// (over 0.2 s; default 4 m/s^2 worth of force) or the throttle closed.
fn in_turn(p: &Params, m: &Manoeuvre, plan: &mut Plan) -> Result<(), InputError> {
    let r = m.radius_m.unwrap_or(100.0);
    plan.radius_m = Some(r);
    plan.path = Path::Circle { radius_m: r };
    let t_action = CIRCLE_SETTLE_S;
    plan.steer = SteerSource::Driver {
        driver: PathDriver::default(),
        freeze_at_s: Some(t_action),
    };
    plan.start = Start::OnCircle;
    plan.event_s = t_action;
    plan.duration_s = t_action + 3.0;
    plan.throttle_off_at_s = Some(t_action);
    if m.kind == Kind::BrakeInTurn {
        let front = m.brake_front.unwrap_or(p.brake_front_default);
        if !(0.0..=1.0).contains(&front) {
            return Err(InputError::new(
                "manoeuvre",
                "brake front share",
                format!("{front} is out of range; allowed: [0, 1]"),
            ));
        }
        plan.brake = Some(BrakeSchedule {
            t0_s: t_action,
            ramp_s: 0.2,
            force_n: m.brake_n.unwrap_or(4.0 * p.mass_kg()),
            front,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sine_with_dwell_holds_the_second_peak_then_returns_to_zero() {
        let p = Profile::SineDwell {
            t0: 0.5,
            amplitude: 0.1,
            freq: 0.7,
            dwell: 0.5,
        };
        let q = 0.25 / 0.7;
        assert_eq!(p.at(0.5), 0.0);
        assert!((p.at(0.5 + q) - 0.1).abs() < 1e-12);
        assert!((p.at(0.5 + 3.0 * q) + 0.1).abs() < 1e-12);
        assert!((p.at(0.5 + 3.0 * q + 0.3) + 0.1).abs() < 1e-12);
        // Back to zero a quarter period after the dwell, continuously.
        let end = 0.5 + 4.0 * q + 0.5;
        assert!(p.at(end - 1e-6).abs() < 1e-5);
        assert_eq!(p.at(end + 0.1), 0.0);
    }

    #[test]
    fn the_step_rises_at_its_rate_and_holds() {
        let p = Profile::Step {
            t0: 0.5,
            amplitude: -0.02,
            rate: 0.5,
        };
        assert_eq!(p.at(0.4), 0.0);
        assert!((p.at(0.52) + 0.01).abs() < 1e-12);
        assert!((p.at(2.0) + 0.02).abs() < 1e-12);
    }
}
