//! The single-track (bicycle) model: the two tyres of each axle share the
//! axle's slip angle; the body moves in the plane (`v_x`, `v_y`, `r`).
//!
//! Equations (body axes, Milliken & Milliken RCVD ch. 5; Rajamani,
//! *Vehicle Dynamics and Control*, sec. 2.3, without the small-angle
//! approximations):
//!
//! ```text
//!   m (dv_x/dt - r v_y) = F_xf cos d - F_yf sin d + F_xr - D - R_roll
//!   m (dv_y/dt + r v_x) = F_xf sin d + F_yf cos d + F_yr
//!   I_z dr/dt           = a (F_xf sin d + F_yf cos d) - b F_yr
//!   alpha_f = d - atan((v_y + a r)/v_x),   alpha_r = -atan((v_y - b r)/v_x)
//! ```
//!
//! Tyres: linear (`F_y = C alpha`, the axle stiffness at static load of
//! `apex steady`), or the car's Magic-Formula tyres at axle level: the sum
//! of the two tyres' curves at the axle slip angle, each at its own load
//! (with or without lateral transfer) and camber, each derated by the
//! friction ellipse for its share of the axle's longitudinal force. There
//! are no wheel spins: drive and brake forces are applied as demanded
//! (within the tyres' longitudinal peaks with Magic-Formula tyres).

use super::params::Params;
use super::state::State;
use super::tyre::{TyreForce, axle_mf, split_axle};
use super::{Eval, Inputs, Trig, TyreModel};

/// State derivative and outputs of the single-track model (body and
/// load-lag states only; the caller adds the driver's and the reference's).
pub fn derivative(p: &Params, s: &State, u: &Inputs) -> (State, Eval) {
    derivative_with(p, s, u, &Trig::of(u.steer_rad, s.psi))
}

/// [`derivative`] with the steer's and heading's sines given.
pub fn derivative_with(p: &Params, s: &State, u: &Inputs, trig: &Trig) -> (State, Eval) {
    let vm = &p.vm;
    let (a, b, m) = (vm.a_m, vm.b_m, vm.mass_kg);
    let loads = p.tyre_loads(s);
    let d = u.steer_rad;
    let vx = s.vx.max(1e-3);
    let alpha_f = d - (s.vy + a * s.r).atan2(vx);
    let alpha_r = -(s.vy - b * s.r).atan2(vx);
    // Longitudinal demand per axle: drive by the torque split, brakes by the bias.
    let fx_front = u.drive_n * u.drive_front_share - u.brake_n * u.brake_front;
    let fx_rear = u.drive_n * (1.0 - u.drive_front_share) - u.brake_n * (1.0 - u.brake_front);
    let fz = loads.fz_n;
    let cam = loads.camber_deg;
    let (front, rear) = match p.options.tyres {
        TyreModel::Linear => (
            linear_axle(p.cf_axle_n_per_rad, alpha_f, fx_front),
            linear_axle(p.cr_axle_n_per_rad, alpha_r, fx_rear),
        ),
        TyreModel::MagicFormula => {
            let fxmax = |t: &crate::car::Tyre, i: usize| t.fx_max(fz[i], cam[i]);
            let lock = |share: f64, fx: f64| (fx >= 0.0 && share > 0.0).then_some(vm.locking);
            let fxmf = [fxmax(&vm.tyre_front, 0), fxmax(&vm.tyre_front, 1)];
            let fxmr = [fxmax(&vm.tyre_rear, 2), fxmax(&vm.tyre_rear, 3)];
            let ff = split_axle(fx_front, fxmf, lock(u.drive_front_share, fx_front));
            let fr = split_axle(fx_rear, fxmr, lock(1.0 - u.drive_front_share, fx_rear));
            (
                axle_mf(
                    &vm.tyre_front,
                    alpha_f,
                    [fz[0], fz[1]],
                    [cam[0], cam[1]],
                    ff,
                ),
                axle_mf(&vm.tyre_rear, alpha_r, [fz[2], fz[3]], [cam[2], cam[3]], fr),
            )
        }
    };
    let fxf = front[0].fx + front[1].fx;
    let fyf = front[0].fy + front[1].fy;
    let fxr = rear[0].fx + rear[1].fx;
    let fyr = rear[0].fy + rear[1].fy;
    let (sin_d, cos_d) = trig.steer;
    let drag = vm.drag_n(s.vx) * s.vx.signum();
    let roll_res = vm.rolling_resistance * fz.iter().sum::<f64>() * s.vx.signum();
    let fx_body = fxf * cos_d - fyf * sin_d + fxr - drag - roll_res;
    let fy_body = fxf * sin_d + fyf * cos_d + fyr;
    let mz = a * (fxf * sin_d + fyf * cos_d) - b * fyr;
    let ax = fx_body / m;
    let ay = fy_body / m;
    // Lateral slip velocities of the axles in the wheel axes: the tyres'
    // dissipation is F_y times them (the longitudinal forces act without slip).
    let w_f = -s.vx * sin_d + (s.vy + a * s.r) * cos_d;
    let w_r = s.vy - b * s.r;
    let mut ds = State {
        vx: ax + s.r * s.vy,
        vy: ay - s.r * s.vx,
        r: mz / p.yaw_inertia_kg_m2,
        ..Default::default()
    };
    kinematics(p, s, trig.heading, ax, ay, &mut ds);
    let per = [front[0], front[1], rear[0], rear[1]];
    let eval = Eval {
        ax_mps2: ax,
        ay_mps2: ay,
        alpha_axle_rad: [alpha_f, alpha_r],
        alpha_rad: [alpha_f, alpha_f, alpha_r, alpha_r],
        kappa: [f64::NAN; 4],
        fz_n: fz,
        fx_n: per.map(|f| f.fx),
        fy_n: per.map(|f| f.fy),
        fx_max_n: per.map(|f| f.fx_max),
        slip_stiffness_n: [0.0; 4],
        tyre_power_w: fyf * w_f + fyr * w_r,
        resistance_power_w: -(drag + roll_res) * s.vx,
        brake_nm: [
            u.brake_n * u.brake_front / 2.0 * p.radius_m[0],
            u.brake_n * u.brake_front / 2.0 * p.radius_m[0],
            u.brake_n * (1.0 - u.brake_front) / 2.0 * p.radius_m[1],
            u.brake_n * (1.0 - u.brake_front) / 2.0 * p.radius_m[1],
        ],
        drive_nm: [
            fx_front.max(0.0) / 2.0 * p.radius_m[0],
            fx_front.max(0.0) / 2.0 * p.radius_m[0],
            fx_rear.max(0.0) / 2.0 * p.radius_m[1],
            fx_rear.max(0.0) / 2.0 * p.radius_m[1],
        ],
        roll_deg: loads.roll_deg,
    };
    (ds, eval)
}

/// A linear axle: `F_y = C alpha` shared equally by its tyres, the
/// longitudinal force as demanded.
fn linear_axle(c: f64, alpha: f64, fx: f64) -> [TyreForce; 2] {
    let t = TyreForce {
        fx: fx / 2.0,
        fy: c * alpha / 2.0,
        fx_max: f64::INFINITY,
    };
    [t, t]
}

/// Position, heading and load-lag derivatives shared by both models:
/// `dX/dt = v_x cos psi - v_y sin psi`, `dY/dt = v_x sin psi + v_y cos psi`,
/// `dpsi/dt = r`, and the first-order lag of the accelerations the loads
/// follow, `d a_f/dt = (a - a_f)/tau`.
#[inline]
pub fn kinematics(p: &Params, s: &State, heading: (f64, f64), ax: f64, ay: f64, ds: &mut State) {
    let (sin_p, cos_p) = heading;
    ds.x = s.vx * cos_p - s.vy * sin_p;
    ds.y = s.vx * sin_p + s.vy * cos_p;
    ds.psi = s.r;
    ds.ax_f = (ax - s.ax_f) * p.inv_tau_pitch_per_s;
    ds.ay_f = (ay - s.ay_f) * p.inv_tau_roll_per_s;
}
