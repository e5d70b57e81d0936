//! The two-track model: four tyres at their own positions, loads, cambers,
//! slip angles and slip ratios, four wheel spins, drive through the
//! differentials, brakes per wheel.
//!
//! Body (axes x forward, y left; wheel `i` at `(x_i, y_i)` from the CG,
//! steered by `d_i` = steer +- toe; Rajamani sec. 2.5, Pacejka ch. 1):
//!
//! ```text
//!   m (dv_x/dt - r v_y) = sum F_x,i - D          (F in body axes)
//!   m (dv_y/dt + r v_x) = sum F_y,i
//!   I_z dr/dt           = sum (x_i F_y,i - y_i F_x,i)
//!   I_w dw_i/dt         = T_drive,i - T_brake,i - F_xw,i R - T_roll,i
//! ```
//!
//! Slips in the wheel axes, with the wheel-centre velocity `(u_i, w_i)`
//! (`u_i = (v_x - r y_i) cos d_i + (v_y + r x_i) sin d_i`, `w_i` the
//! perpendicular part): `alpha_i = -atan(w_i/|u_i|)`,
//! `kappa_i = (w_i R - u_i)/|u_i|` (both denominators floored at 1 m/s).
//! The axle slip angle is the mean of its two tyres'.
//! Forces: [`super::tyre::combined_mf`], four tyres at once
//! ([`super::tyre::FourTyres`]), or linear at the static loads.
//!
//! Differentials: open = equal torques; limited-slip = a torque-sensing
//! clutch moving up to `S |T|` (locking `S`, torque bias ratio
//! `(1+S)/(1-S)`) from the faster to the slower wheel,
//! `dT = S |T| x/sqrt(1 + x^2)`, `x = dw/(1 rad/s)`; locked = one shaft (both wheels spin
//! together). A stopped wheel stays stopped while its brake can hold it
//! (Coulomb friction, no reverse spin).

use super::lanes::{Four, Lanes, Portable};
use super::params::Params;
use super::state::State;
use super::tyre::FourForces;
use super::{Eval, Inputs, Trig, TyreModel};
use crate::car::Differential;

/// Floor of the slip-ratio denominator [m/s].
const SLIP_SPEED_FLOOR_MPS: f64 = 1.0;
/// Speed difference over which a limited-slip clutch goes from open to
/// its full locking torque [rad/s].
const LSD_SLIP_SCALE_RAD_S: f64 = 1.0;

/// `atan x`: by its Taylor series `x - x^3/3 + x^5/5 - ...` to the
/// `x^17` term for `|x| <= 1/8`; the series alternates with falling
/// terms, so the error is below the first term left out, `|x|^19/19`, a
/// relative `x^18/19 < 3e-18` (under a fortieth of an ulp of the result),
/// else [`f64::atan`]. Slip angles below 7 deg take the series: nine
/// multiply-adds instead of the library's general routine, which cost a
/// tenth of the two-track model's time.
#[inline]
pub fn atan(x: f64) -> f64 {
    if x.abs() > 0.125 {
        return x.atan();
    }
    atan_series(x)
}

/// The series of [`atan`] alone (exact to rounding for `|x| <= 1/8`): no
/// branch ([`atan_series_lanes`] runs four at once).
#[inline(always)]
fn atan_series(x: f64) -> f64 {
    const C: [f64; 9] = ATAN_C;
    let x2 = x * x;
    let mut acc = C[8];
    for c in C[..8].iter().rev() {
        acc = c + x2 * acc;
    }
    x * acc
}

/// The coefficients of [`atan_series`]: `(-1)^n/(2n + 1)`, `n = 0..=8`.
const ATAN_C: [f64; 9] = [
    1.0,
    -1.0 / 3.0,
    1.0 / 5.0,
    -1.0 / 7.0,
    1.0 / 9.0,
    -1.0 / 11.0,
    1.0 / 13.0,
    -1.0 / 15.0,
    1.0 / 17.0,
];

/// Road-wheel steer of each wheel [rad]: the steer plus toe (toe-in
/// turns a left wheel right).
#[inline]
pub fn wheel_steer(p: &Params, steer: f64) -> [f64; 4] {
    let (tf, tr) = (p.toe_rad[0], p.toe_rad[1]);
    [steer - tf, steer + tf, -tr, tr]
}

/// Sine and cosine of each wheel's steer, from one `sin_cos` of the
/// steer and the toe's (constant) by the angle-sum rule (the model uses
/// [`wheel_steer_sin_cos_lanes`], tested against this).
#[cfg(test)]
fn wheel_steer_sin_cos(p: &Params, steer: (f64, f64)) -> ([f64; 4], [f64; 4]) {
    let (sd, cd) = steer;
    let (st, ct) = p.toe_sin_cos[0];
    let (sr, cr) = p.toe_sin_cos[1];
    (
        [sd * ct - cd * st, sd * ct + cd * st, -sr, sr],
        [cd * ct + sd * st, cd * ct - sd * st, cr, cr],
    )
}

/// [`wheel_steer_sin_cos`] in lanes: the front lanes by the same
/// products (`a - b` as `a + (-b)`, the same value), the rear lanes the
/// toe's constants.
#[inline(always)]
fn wheel_steer_sin_cos_lanes<L: Lanes>(p: &Params, l: L, steer: (f64, f64)) -> (L::F, L::F) {
    let (sd, cd) = (l.splat(steer.0), l.splat(steer.1));
    let (st, ct) = p.toe_sin_cos[0];
    let (sr, cr) = p.toe_sin_cos[1];
    let (front_ct, front_st) = (l.load([ct, ct, 0.0, 0.0]), l.load([-st, st, 0.0, 0.0]));
    let sin_front = sd * front_ct + cd * front_st;
    let cos_front = cd * front_ct - sd * front_st;
    // Lanes 0 and 1 from the products, 2 and 3 the constants.
    let lane = l.load([0.0, 0.0, 1.0, 1.0]);
    let half = l.splat(0.5);
    (
        lane.select_lt(half, sin_front, l.load([0.0, 0.0, -sr, sr])),
        lane.select_lt(half, cos_front, l.load([0.0, 0.0, cr, cr])),
    )
}

/// State derivative and outputs of the two-track model (body, wheels and
/// load-lag states).
pub fn derivative(p: &Params, s: &State, u: &Inputs) -> (State, Eval) {
    let mut out = Eval::default();
    let ds = derivative_with::<true, true, Portable>(
        p,
        s,
        u,
        &Trig::of(u.steer_rad, s.psi),
        &mut out,
        Portable,
    );
    (ds, out)
}

/// [`derivative`] with the steer's and heading's sines given; the outputs
/// are written to `out` only with `OUTPUTS` (RK4's inner stages need the
/// derivative alone), and only those a lean run reads (the accelerations,
/// axle slip angles, tyre power and slip stiffnesses) unless `FULL` (the
/// controllers and the per-tyre detail read the rest): the fields left
/// out are not written at all, so their values need not be kept until
/// the end of the evaluation. The per-wheel arithmetic runs in the lanes
/// of `l` (the same operations in the same order for any backend, see
/// [`super::lanes`]).
#[inline(always)]
pub fn derivative_with<const OUTPUTS: bool, const FULL: bool, L: Lanes>(
    p: &Params,
    s: &State,
    u: &Inputs,
    trig: &Trig,
    out: &mut Eval,
    l: L,
) -> State {
    let vm = &p.vm;
    let loads = p.tyre_loads(s);
    // Lane by lane over the four wheels, the rare large slip angle fixed after.
    let (sin_d, cos_d) = wheel_steer_sin_cos_lanes(p, l, trig.steer);
    let omega = l.load(s.omega);
    let rad = l.load(p.wheel_radius_m);
    let (wx, wy) = (l.load(p.wheel_x_m), l.load(p.wheel_y_m));
    let r = l.splat(s.r);
    let vxi = l.splat(s.vx) - r * wy;
    let vyi = l.splat(s.vy) + r * wx;
    let uw = vxi * cos_d + vyi * sin_d;
    let ww = -vxi * sin_d + vyi * cos_d;
    // One division for both slips: the slip angle's denominator is
    // the slip ratio's above its 1 m/s floor, where the run stops anyway.
    let inv = l.splat(1.0) / uw.abs().fmax(l.splat(SLIP_SPEED_FLOOR_MPS));
    let tan_alpha = ww * inv;
    let kappa = (omega * rad - uw) * inv;
    let mut alpha = -atan_series_lanes(l, tan_alpha);
    if tan_alpha.any_abs_gt(0.125) {
        let (x, mut a) = (tan_alpha.to_array(), alpha.to_array());
        for i in 0..4 {
            if x[i].abs() > 0.125 {
                a[i] = -x[i].atan();
            }
        }
        alpha = l.load(a);
    }
    let ([fx, fy, fx_max], slip_stiffness) = match p.options.tyres {
        TyreModel::MagicFormula => {
            p.tyres
                .forces_with(l, kappa, alpha, loads.fz_n, l.load(loads.camber_deg))
        }
        TyreModel::Linear => (
            [
                l.load(p.c_kappa_tyre) * kappa,
                l.load(p.c_alpha_tyre) * alpha,
                l.splat(f64::INFINITY),
            ],
            l.load(p.c_kappa_tyre),
        ),
    };
    let drive = drive_torques(p, s, u);
    let brake = brake_torques(p, u);
    let mut ds = State::default();
    let fxb = fx * cos_d - fy * sin_d;
    let fyb = fx * sin_d + fy * cos_d;
    let mzi = wx * fyb - wy * fxb;
    let power = fx * (uw - omega * rad) + fy * ww;
    // Rolling resistance as a torque on the wheel, faded in over the
    // first 1 m/s of wheel speed so a stopped wheel has none (`clamp`:
    // below 0 to 0, then above 1 to 1).
    let fade = l
        .splat(0.0)
        .fmax(omega * rad / l.splat(SLIP_SPEED_FLOOR_MPS));
    let fade = l.splat(1.0).fmin(fade);
    let roll_torque = l.splat(vm.rolling_resistance) * l.load(loads.fz_n) * rad * fade;
    // The four sums in wheel order (as a scalar loop would add them from
    // zero), in the lanes of one vector: lane j of row i is wheel i's
    // term of sum j.
    let [w0, w1, w2, w3] = l.transpose([fxb, fyb, mzi, power]);
    let [fx_sum, fy_sum, mz, tyre_power] = (l.splat(0.0) + w0 + w1 + w2 + w3).to_array();
    let force = FourForces {
        fx: fx.to_array(),
        fy: fy.to_array(),
        fx_max: fx_max.to_array(),
    };
    if p.vm.powertrain.differential == Differential::Locked {
        let roll_torque = roll_torque.to_array();
        wheel_accelerations(p, s, &force, &drive, &brake, &roll_torque, &mut ds);
    } else {
        // [`wheel_accelerations`] without a locked axle, in lanes: the
        // same operations per wheel. A wheel not spinning forward keeps
        // the net torque only if it is positive: `f64::max(x, 0.0)` there
        // and `if x > 0 { x } else { 0 }` here agree for every `x` but -0
        // (both give 0 for NaN), and the net torque is never -0: a
        // difference `a - b` is -0 only for `a` = -0 and `b` = +0, back
        // to a drive torque of -0, which `drive_torques` never gives
        // (0, or half a non-zero total plus or minus the clutch torque).
        let radius = l.load([p.radius_m[0], p.radius_m[0], p.radius_m[1], p.radius_m[1]]);
        let inertia = l.load([
            p.wheel_inertia_kg_m2[0],
            p.wheel_inertia_kg_m2[0],
            p.wheel_inertia_kg_m2[1],
            p.wheel_inertia_kg_m2[1],
        ]);
        let net = l.load(drive) - fx * radius - roll_torque - l.load(brake);
        let zero = l.splat(0.0);
        let held = zero.select_lt(omega, net, net.fmax(zero));
        ds.omega = (held / inertia).to_array();
    }
    let drag = vm.drag_n(s.vx) * s.vx.signum();
    let m = vm.mass_kg;
    let ax = (fx_sum - drag) / m;
    let ay = fy_sum / m;
    ds.vx = ax + s.r * s.vy;
    ds.vy = ay - s.r * s.vx;
    ds.r = mz / p.yaw_inertia_kg_m2;
    super::single_track::kinematics(p, s, trig.heading, ax, ay, &mut ds);
    if !OUTPUTS {
        return ds;
    }
    // Field by field: a struct literal would be built aside and copied.
    let alpha = alpha.to_array();
    out.ax_mps2 = ax;
    out.ay_mps2 = ay;
    out.alpha_axle_rad = [0.5 * (alpha[0] + alpha[1]), 0.5 * (alpha[2] + alpha[3])];
    out.slip_stiffness_n = slip_stiffness.to_array();
    out.tyre_power_w = tyre_power;
    if !FULL {
        return ds;
    }
    let roll_torque = roll_torque.to_array();
    let mut roll_power = 0.0;
    for (t, w) in roll_torque.iter().zip(s.omega) {
        roll_power -= t * w;
    }
    out.alpha_rad = alpha;
    out.kappa = kappa.to_array();
    out.fz_n = loads.fz_n;
    out.fx_n = force.fx;
    out.fy_n = force.fy;
    out.fx_max_n = force.fx_max;
    out.resistance_power_w = roll_power - drag * s.vx;
    out.brake_nm = brake;
    out.drive_nm = drive;
    out.roll_deg = loads.roll_deg;
    ds
}

/// [`atan_series`] in the lanes of `l` (the same operations per lane).
#[inline(always)]
fn atan_series_lanes<L: Lanes>(l: L, x: L::F) -> L::F {
    let x2 = x * x;
    let mut acc = l.splat(ATAN_C[8]);
    for &c in ATAN_C[..8].iter().rev() {
        acc = l.splat(c) + x2 * acc;
    }
    x * acc
}

/// Drive torque per wheel [N m]: the drive force times the radius, split
/// front/rear by `drive_front_share`, across each driven axle by its
/// differential (a locked axle's split does not matter: its wheels turn
/// together, see [`wheel_accelerations`]).
#[inline(always)]
fn drive_torques(p: &Params, s: &State, u: &Inputs) -> [f64; 4] {
    let vm = &p.vm;
    let mut t = [0.0; 4];
    for axle in 0..2 {
        let share = if axle == 0 {
            u.drive_front_share
        } else {
            1.0 - u.drive_front_share
        };
        let total = u.drive_n * share * p.radius_m[axle];
        if total == 0.0 {
            continue;
        }
        let (l, r) = (2 * axle, 2 * axle + 1);
        let dt = match vm.powertrain.differential {
            Differential::Lsd => {
                let dw = s.omega[l] - s.omega[r];
                let x = dw / LSD_SLIP_SCALE_RAD_S;
                vm.locking * total.abs() * x / (1.0 + x * x).sqrt()
            }
            Differential::Open | Differential::Locked => 0.0,
        };
        t[l] = 0.5 * (total - dt);
        t[r] = 0.5 * (total + dt);
    }
    t
}

/// Brake torque per wheel [N m]: the driver's force split by the bias,
/// equal left and right (one line pressure per axle), plus the ESP's.
fn brake_torques(p: &Params, u: &Inputs) -> [f64; 4] {
    let front = u.brake_n * u.brake_front / 2.0 * p.radius_m[0];
    let rear = u.brake_n * (1.0 - u.brake_front) / 2.0 * p.radius_m[1];
    [
        front + u.esp_nm[0],
        front + u.esp_nm[1],
        rear + u.esp_nm[2],
        rear + u.esp_nm[3],
    ]
}

/// Wheel spin accelerations `I_w dw/dt = T_drive - T_brake - F_x R - T_roll`
/// with brakes as Coulomb friction: a wheel at (or below) zero spin stays
/// there unless the other torques turn it forward against the brake. A
/// locked differential makes one shaft of its axle's two wheels (one
/// inertia `2 I_w`, the sum of the torques).
#[inline(always)]
fn wheel_accelerations(
    p: &Params,
    s: &State,
    force: &FourForces,
    drive: &[f64; 4],
    brake: &[f64; 4],
    roll: &[f64; 4],
    ds: &mut State,
) {
    let free = |i: usize| drive[i] - force.fx[i] * p.radius_m[i / 2] - roll[i];
    let accel = |omega: f64, net_free: f64, brake: f64, inertia: f64| {
        if omega > 0.0 {
            (net_free - brake) / inertia
        } else {
            (net_free - brake).max(0.0) / inertia
        }
    };
    let locked = p.vm.powertrain.differential == Differential::Locked;
    for axle in 0..2 {
        let (l, r) = (2 * axle, 2 * axle + 1);
        let inertia = p.wheel_inertia_kg_m2[axle];
        let share = if axle == 0 {
            p.vm.drive_front_share
        } else {
            1.0 - p.vm.drive_front_share
        };
        if locked && share > 0.0 {
            let w = 0.5 * (s.omega[l] + s.omega[r]);
            let dw = accel(w, free(l) + free(r), brake[l] + brake[r], 2.0 * inertia);
            ds.omega[l] = dw;
            ds.omega[r] = dw;
        } else {
            ds.omega[l] = accel(s.omega[l], free(l), brake[l], inertia);
            ds.omega[r] = accel(s.omega[r], free(r), brake[r], inertia);
        }
    }
}

/// Fastest rate of the wheel-spin modes at this state [1/s], with the
/// tyre loads of `eval` (the model's outputs at this state): the tyre's
/// slip stiffness through the wheel, `C_x R^2/(I_w |u|)`, plus a
/// limited-slip clutch's `2 S |T| / (I_w dw_s)`. The caller keeps
/// `h lambda` inside RK4's stability interval with it.
pub fn wheel_mode_rate(p: &Params, s: &State, u: &Inputs, eval: &Eval) -> f64 {
    if p.options.model != super::ModelKind::TwoTrack {
        return 0.0;
    }
    tyre_rates(p, s, eval)
        .iter()
        .fold(lsd_rate(p, u), |a, &b| a.max(b))
}

/// The wheel-spin rates [1/s] at this state: per wheel the tyre's slip
/// stiffness through the wheel, `lambda_i = C_x(F_z,i) R^2/(I_w |u_i|)`
/// (`-d(dw_i/dt)/dw_i` at zero slip; the slope of the combined-slip curve
/// is not steeper), the two wheels of a locked driven axle sharing their
/// mean (one shaft); and the fastest limited-slip clutch rate (which
/// couples the two wheels of an axle). Zero for the single-track model,
/// which has no wheel spins.
#[inline(always)]
pub fn wheel_rates(p: &Params, s: &State, u: &Inputs, eval: &Eval) -> ([f64; 4], f64) {
    wheel_rates_with(p, s, u, eval, Portable)
}

/// [`wheel_rates`] with the per-wheel rates in the lanes of `l` (the same
/// operations per lane).
#[inline(always)]
pub fn wheel_rates_with<L: Lanes>(
    p: &Params,
    s: &State,
    u: &Inputs,
    eval: &Eval,
    l: L,
) -> ([f64; 4], f64) {
    if p.options.model != super::ModelKind::TwoTrack {
        return ([0.0; 4], 0.0);
    }
    let speed = (l.splat(s.vx) - l.splat(s.r) * l.load(p.wheel_y_m))
        .abs()
        .fmax(l.splat(SLIP_SPEED_FLOOR_MPS));
    let r2i = [
        p.r2_per_inertia[0],
        p.r2_per_inertia[0],
        p.r2_per_inertia[1],
        p.r2_per_inertia[1],
    ];
    let mut rate = (l.load(eval.slip_stiffness_n) * l.load(r2i) / speed).to_array();
    if p.vm.powertrain.differential == Differential::Locked {
        for axle in 0..2 {
            let driven = if axle == 0 {
                p.vm.drive_front_share
            } else {
                1.0 - p.vm.drive_front_share
            };
            if driven > 0.0 {
                let mean = 0.5 * (rate[2 * axle] + rate[2 * axle + 1]);
                rate[2 * axle] = mean;
                rate[2 * axle + 1] = mean;
            }
        }
    }
    (rate, lsd_rate(p, u))
}

/// `C_x(F_z) R^2/(I_w |u|)` per wheel [1/s], with the slip stiffnesses
/// the evaluation `eval` computed.
#[inline]
fn tyre_rates(p: &Params, s: &State, eval: &Eval) -> [f64; 4] {
    let mut rate = [0.0; 4];
    for (i, l) in rate.iter_mut().enumerate() {
        let speed = (s.vx - s.r * p.wheel_y_m[i])
            .abs()
            .max(SLIP_SPEED_FLOOR_MPS);
        *l = eval.slip_stiffness_n[i] * p.r2_per_inertia[i / 2] / speed;
    }
    rate
}

/// A limited-slip clutch's rate `2 S |T| / (I_w dw_s)`, the faster axle [1/s]
/// (zero without one).
fn lsd_rate(p: &Params, u: &Inputs) -> f64 {
    let vm = &p.vm;
    let mut lambda: f64 = 0.0;
    if vm.powertrain.differential == Differential::Lsd {
        for axle in 0..2 {
            let share = if axle == 0 {
                u.drive_front_share
            } else {
                1.0 - u.drive_front_share
            };
            let torque = (u.drive_n * share * p.radius_m[axle]).abs();
            lambda = lambda.max(
                2.0 * vm.locking * torque / (p.wheel_inertia_kg_m2[axle] * LSD_SLIP_SCALE_RAD_S),
            );
        }
    }
    lambda
}

#[cfg(test)]
mod tests {
    /// The four-lane series is the scalar one to the bit (both backends).
    #[test]
    fn the_four_lane_series_is_the_scalar_one() {
        use super::super::lanes::{Four, Lanes, Portable};
        for i in -5000..=5000 {
            let x = [0, 1, 2, 3].map(|k| (i * 4 + k) as f64 * 0.125 / 20000.0 + 1e-9 * k as f64);
            let mut fours = vec![super::atan_series_lanes(Portable, Portable.load(x)).to_array()];
            #[cfg(target_arch = "x86_64")]
            if let Some(v) = super::super::lanes::Avx2::detect() {
                fours.push(super::atan_series_lanes(v, v.load(x)).to_array());
            }
            for four in fours {
                for k in 0..4 {
                    assert_eq!(
                        four[k].to_bits(),
                        super::atan_series(x[k]).to_bits(),
                        "{}",
                        x[k]
                    );
                }
            }
        }
    }

    /// The wheels' steer sines and cosines in lanes are the scalar
    /// angle-sum rule's to the bit (both backends, toe in and out).
    #[test]
    fn the_lane_steer_trig_is_the_scalar_one() {
        use super::super::lanes::{Four, Portable};
        use super::super::{ModelOptions, Params};
        let car = crate::car::CarSpec::default_car().build().unwrap();
        let mut p = Params::new(&car, ModelOptions::default());
        for toe in [[0.0, 0.0], [0.002, -0.003], [-0.01, 0.004]] {
            p.toe_rad = toe;
            p.toe_sin_cos = toe.map(f64::sin_cos);
            for k in -300..=300 {
                let steer = (k as f64 * 0.0017).sin_cos();
                let (ws, wc) = super::wheel_steer_sin_cos(&p, steer);
                let (ps, pc) = super::wheel_steer_sin_cos_lanes(&p, Portable, steer);
                assert_eq!(ps.to_array().map(f64::to_bits), ws.map(f64::to_bits));
                assert_eq!(pc.to_array().map(f64::to_bits), wc.map(f64::to_bits));
                #[cfg(target_arch = "x86_64")]
                if let Some(v) = super::super::lanes::Avx2::detect() {
                    let (vs, vc) = super::wheel_steer_sin_cos_lanes(&p, v, steer);
                    assert_eq!(vs.to_array().map(f64::to_bits), ws.map(f64::to_bits));
                    assert_eq!(vc.to_array().map(f64::to_bits), wc.map(f64::to_bits));
                }
            }
        }
    }

    #[test]
    fn the_series_atan_agrees_with_the_library() {
        let mut worst: f64 = 0.0;
        for i in -20000..=20000 {
            let x = i as f64 * 0.2 / 20000.0 + 1e-7 * (i as f64).sin();
            let (a, b) = (super::atan(x), x.atan());
            worst = worst.max((a - b).abs() / b.abs().max(1e-300));
        }
        // Within a few ulps (2.2e-16 each): the rounding of a dozen
        // multiply-adds and the library's own (under one ulp).
        assert!(worst < 1e-15, "{worst:e}");
        // And over the whole range (the library's own beyond 1/8), both signs.
        let mut worst: f64 = 0.0;
        for i in -3000..=3000 {
            let x = 10f64.powf(i as f64 * 0.1) * if i % 2 == 0 { 1.0 } else { -1.0 };
            let (a, b) = (super::atan(x), x.atan());
            worst = worst.max((a - b).abs() / b.abs());
        }
        assert!(worst < 1e-15, "{worst:e}");
        assert_eq!(super::atan(0.0), 0.0);
        assert_eq!(super::atan(-1e-300), -1e-300);
    }
}
