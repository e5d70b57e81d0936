//! The simulated driver: a speed holder (throttle) and a path follower
//! (steering). Both are continuous laws of the state, integrated with the
//! car, so the run converges with the step.

use super::course::Path;
use super::params::Params;
use super::state::State;
use crate::G_MPS2;

/// Speed-holding gains: the drive force is
/// `F = R(v) + m (k_p e + k_i int e)`, `e = v_target - v_x`, with the
/// resistance `R(v)` (drag and rolling) fed forward; limited to `[0,
/// F_engine(v)]` (the engine's full-throttle force in the best gear) with
/// the integral frozen while the limit holds (anti-windup).
pub const SPEED_KP_PER_S: f64 = 2.0;
pub const SPEED_KI_PER_S2: f64 = 1.5;

/// Drive force [N] and the derivative of the speed integrator.
#[inline(always)]
pub fn speed_hold(p: &Params, s: &State, target_mps: f64) -> (f64, f64) {
    let vm = &p.vm;
    let m = vm.mass_kg;
    let v = s.vx.max(0.0);
    let e = target_mps - s.vx;
    let ff = vm.drag_n(v) + vm.rolling_resistance * (m * G_MPS2 + vm.downforce_n(v));
    let raw = ff + m * (SPEED_KP_PER_S * e + SPEED_KI_PER_S2 * s.speed_int);
    if raw <= 0.0 {
        return (0.0, if e < 0.0 { 0.0 } else { e });
    }
    // Within what the engine certainly gives: the demand as it is (the
    // same as below with `top >= raw`, without looking `top` up).
    if raw <= p.drive_floor_n(v) {
        return (raw, e);
    }
    let top = vm.drive(v).force_n;
    let force = raw.clamp(0.0, top);
    let winding_up = (raw > top && e > 0.0) || (raw < 0.0 && e < 0.0);
    (force, if winding_up { 0.0 } else { e })
}

/// Path-follower parameters. The driver steers for the path's curvature
/// where the car will be when its lateral acceleration answers
/// (feedforward, `T v` beyond the nearest point), corrected by the lateral
/// error it predicts at the preview distance `L_d = (preview_s + T) v` if
/// it kept its present course:
///
/// `kappa = kappa_path(s + v T) - 2 (e + L_d sin psi_e) / L_d^2`,
/// `delta_cmd = kappa (L + K v^2)`,
///
/// with `e` the lateral deviation, `psi_e` the course (heading plus
/// sideslip) minus the path's heading, and `T` the response time
/// ([`PathDriver::response_s`]): the hands' lag plus the linear car's
/// lateral-acceleration delay at this speed. The correction is a PD law on
/// the lateral error with damping ratio 0.71 for a kinematic car (`e'' =
/// v^2 kappa`), the preview idea of MacAdam (*Application of an optimal
/// preview control for simulation of closed-loop automobile driving*,
/// IEEE SMC 11, 1981) and pure pursuit (Coulter, CMU-RI-TR-92-01). The
/// driver knows the car: the curvature becomes steer through the linear
/// car's steady gain (its understeer), and both the feedforward and the
/// preview lead by the car's response time, so a road car on soft tyres
/// (the MX-5's lateral acceleration lags its steer by 0.24 s at 80 km/h,
/// the GT3's by 0.05 s) is steered earlier and with a longer preview, as
/// drivers adapt their anticipation to the car's lag (McRuer's crossover
/// model: the driver's lead compensates the controlled element's lag).
/// The hands follow with a first-order neuromuscular lag and a rate
/// limit (MacAdam, *Understanding and Modeling the Human Driver*, VSD 40,
/// 2003: lags of about 0.1 s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathDriver {
    /// Preview time beyond the response time [s].
    pub preview_s: f64,
    pub min_preview_m: f64,
    pub lag_s: f64,
    /// Fastest steering-wheel rate [rad/s].
    pub max_wheel_rate_rad_s: f64,
    /// Road-wheel steer limit [rad].
    pub max_steer_rad: f64,
}

impl Default for PathDriver {
    fn default() -> Self {
        PathDriver {
            preview_s: 0.7,
            min_preview_m: 5.0,
            lag_s: 0.08,
            max_wheel_rate_rad_s: 900f64.to_radians(),
            max_steer_rad: 30f64.to_radians(),
        }
    }
}

impl PathDriver {
    /// The road-wheel steer the driver aims for at this state.
    pub fn steer_command(&self, p: &Params, s: &State, path: &Path) -> f64 {
        let v = s.vx.max(1.0);
        let response = self.response_s(p, v);
        let preview = ((self.preview_s + response) * v).max(self.min_preview_m);
        let at = path.locate(s.x, s.y, s.psi);
        let psi_e = s.psi + s.beta() - at.heading_rad;
        let psi_e = psi_e.sin().atan2(psi_e.cos());
        let ff = path.curvature(at.s_m + response * v);
        let curvature = ff - 2.0 * (at.deviation_m + preview * psi_e.sin()) / (preview * preview);
        let l = p.vm.wheelbase_m;
        let gain = (l + p.understeer_gradient * v * v).max(0.2 * l);
        (curvature * gain).clamp(-self.max_steer_rad, self.max_steer_rad)
    }

    /// How long after a steer command the car's lateral acceleration
    /// follows [s]: the hands' lag plus the linear car's lateral-acceleration
    /// delay at this speed ([`Params::linear_lateral_accel_delay_s`], not
    /// below 0: a car whose yaw leads is not steered late).
    pub fn response_s(&self, p: &Params, speed_mps: f64) -> f64 {
        self.lag_s + p.linear_lateral_accel_delay_s(speed_mps).max(0.0)
    }

    /// Rate of the driver's steer: `d delta/dt = (delta_cmd - delta)/tau`
    /// within the rate limit.
    pub fn steer_rate(&self, p: &Params, s: &State, path: &Path) -> f64 {
        let cmd = self.steer_command(p, s, path);
        let max_rate = self.max_wheel_rate_rad_s / p.steering_ratio();
        ((cmd - s.steer_d) / self.lag_s).clamp(-max_rate, max_rate)
    }
}
