//! Time-domain handling: a single-track ("bicycle") and a two-track model
//! of the same [`Car`](crate::car::Car) the lap simulator uses, integrated
//! in time through standard manoeuvres (ISO 7401 step steer, ramp steer,
//! sine, sine with dwell, ISO 3888 lane changes, constant-radius circle,
//! braking and throttle-off in a turn), with a path-following driver, a
//! yaw-rate reference from the linear single-track model, and yaw control
//! (ESP braking one wheel, front/rear torque redistribution).
//!
//! ```text
//!   Car ─> Params (VehicleModel constants, static cornering stiffness,
//!   │              wheel inertia, roll/pitch lag)
//!   │
//!   Manoeuvre ─> Plan (steer profile or driver + path, speed, brakes)
//!                 │
//!   simulate(): CNAB2 (or RK4) at a fixed step (1 ms default)
//!     state: v_x, v_y, r, X, Y, psi, 4 wheel spins, lagged a_x/a_y for the
//!            loads, speed-hold integrator, driver steer, linear reference
//!     controllers (ESP, coupling) sampled every 10 ms, held in between
//!                 │
//!   Run { samples (1 per step), metrics, outcome } ─> cmd::manoeuvre, tui
//! ```
//!
//! Conventions: body axes x forward, y left; yaw rate `r` and steer
//! positive to the left (counter-clockwise seen from above); a slip angle
//! is positive when its tyre's lateral force points left. Wheels are
//! ordered FL, FR, RL, RR. Angles are radians inside, degrees in outputs.
//!
//! This module does no I/O and never prints: the command line
//! (`cmd::manoeuvre`) and the trainer read its results.

pub mod channels;
pub mod control;
pub mod course;
pub mod driver;
pub mod lanes;
pub mod manoeuvre;
pub mod metrics;
pub mod params;
pub mod reference;
pub mod simulate;
pub mod single_track;
pub mod state;
pub mod two_track;
pub mod tyre;

pub use control::Control;
pub use manoeuvre::{Kind, Manoeuvre};
pub use metrics::Metrics;
pub use params::Params;
pub use simulate::{Detail, Outcome, Run, Sample, simulate, simulate_detailed};

/// Which vehicle model to integrate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// Single-track: the two tyres of an axle share one slip angle.
    SingleTrack,
    /// Two-track: four tyres, four wheel spins, per-wheel drive and brakes.
    #[default]
    TwoTrack,
}

/// Which tyre force law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TyreModel {
    /// `F_y = C alpha` with the cornering stiffness `C(F_z)` at the static
    /// load (as `apex steady`), and `F_x = C_x kappa` likewise: no limit.
    Linear,
    /// The car's Magic-Formula tyres with the friction ellipse.
    #[default]
    MagicFormula,
}

/// How the state is advanced from one output step to the next.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Second-order Adams-Bashforth with the wheel spins by the trapezoidal
    /// rule on their tyre stiffness (an implicit-explicit scheme, see
    /// [`state::cnab2_step`]): one model evaluation per step, the one the
    /// step's sample records. Second order; restarted with an RK4 step
    /// where an input jumps.
    #[default]
    Cnab2,
    /// Classical fourth-order Runge-Kutta (four evaluations per step):
    /// the reference the default is checked against.
    Rk4,
}

/// How the model is built and integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelOptions {
    pub model: ModelKind,
    pub tyres: TyreModel,
    /// Lateral and longitudinal load transfer (single-track; the two-track
    /// always has it).
    pub load_transfer: bool,
    /// Integration (and output) step [s]; 1 ms by default.
    pub step_s: f64,
    /// The time-stepping scheme (see [`Integrator`]).
    pub integrator: Integrator,
    /// Wheel spin inertia [kg m^2] for every wheel; `None` = the estimate
    /// [`params::WHEEL_INERTIA_PER_R4`]` R^4`.
    pub wheel_inertia_kg_m2: Option<f64>,
}

impl Default for ModelOptions {
    fn default() -> Self {
        ModelOptions {
            model: ModelKind::TwoTrack,
            tyres: TyreModel::MagicFormula,
            load_transfer: true,
            step_s: DEFAULT_STEP_S,
            integrator: Integrator::default(),
            wheel_inertia_kg_m2: None,
        }
    }
}

impl ModelOptions {
    /// Whether the loads move with the accelerations.
    pub fn transfers_load(&self) -> bool {
        self.load_transfer || self.model == ModelKind::TwoTrack
    }
}

/// Default integration step [s].
pub const DEFAULT_STEP_S: f64 = 1e-3;

/// Below this speed the slip definitions switch to a floor of the
/// denominator and a run ends as "stopped" [m/s].
pub const MIN_SPEED_MPS: f64 = 3.0;

/// What the driver and the controllers ask of the car at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs {
    /// Road-wheel steer [rad], positive left.
    pub steer_rad: f64,
    /// Drive force at the contact patches [N] (>= 0), split front/rear by
    /// `drive_front_share` and across each axle by its differential.
    pub drive_n: f64,
    pub drive_front_share: f64,
    /// Driver's brake force at the contact patches [N] (>= 0) and its front share.
    pub brake_n: f64,
    pub brake_front: f64,
    /// Extra brake torque per wheel from the ESP [N m].
    pub esp_nm: [f64; 4],
}

/// Sines and cosines a model evaluation needs, computed by the caller
/// (the time loop gets them cheaply from the previous stage's, see
/// `simulate::SinCosCache`): of the road-wheel steer and of the heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trig {
    pub steer: (f64, f64),
    pub heading: (f64, f64),
}

impl Trig {
    /// Computed directly.
    pub fn of(steer_rad: f64, heading_rad: f64) -> Trig {
        Trig {
            steer: steer_rad.sin_cos(),
            heading: heading_rad.sin_cos(),
        }
    }
}

/// What a model evaluation gives besides the state derivative: the
/// forces, slips and loads a sample records.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Eval {
    /// Body-axis accelerations of the CG [m/s^2]: `a_x = dv_x/dt - r v_y`,
    /// `a_y = dv_y/dt + r v_x`.
    pub ax_mps2: f64,
    pub ay_mps2: f64,
    /// Axle slip angles at the axle centres [rad].
    pub alpha_axle_rad: [f64; 2],
    /// Per tyre (FL, FR, RL, RR): slip angle [rad], slip ratio (NaN in the
    /// single-track model, which has no wheel spins), load [N], and forces
    /// in the wheel axes [N].
    pub alpha_rad: [f64; 4],
    pub kappa: [f64; 4],
    pub fz_n: [f64; 4],
    pub fx_n: [f64; 4],
    pub fy_n: [f64; 4],
    /// Peak longitudinal force each tyre can give at its load [N].
    pub fx_max_n: [f64; 4],
    /// Slip stiffness of each tyre at its load (floored at 1 N) [N per
    /// unit slip]: the linear law's constant, the Magic Formula's `C_x(F_z)`
    /// (zero in the single-track model, which has no wheel spins).
    pub slip_stiffness_n: [f64; 4],
    /// Power of the tyre forces on the slip velocities [W] (<= 0: the
    /// tyres dissipate), and the power of the drag and rolling resistance.
    pub tyre_power_w: f64,
    pub resistance_power_w: f64,
    /// Brake torque applied per wheel [N m] (driver plus ESP).
    pub brake_nm: [f64; 4],
    /// Drive torque per wheel [N m].
    pub drive_nm: [f64; 4],
    /// Body roll [deg] from the lagged lateral acceleration.
    pub roll_deg: f64,
}

/// Wheel index helpers.
pub const FL: usize = 0;
pub const FR: usize = 1;
pub const RL: usize = 2;
pub const RR: usize = 3;
