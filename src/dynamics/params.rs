//! The constants the time-domain models need, derived once from a
//! [`Car`]. The loads, aero, gearing and tyre curves come from
//! [`VehicleModel::new`] (roll-stiffness split, roll centres, load-transfer
//! coefficients) and the linear cornering stiffnesses from
//! [`steady::axle_cornering_stiffness`], so the time-domain models and the
//! quasi-steady lap share one car. Only what the quasi-steady model has no
//! use for is added here: wheel spin inertia, the roll and pitch lag of the
//! loads, the toe angles and the wheel positions.

use super::ModelOptions;
use super::tyre::FourTyres;
use crate::G_MPS2;
use crate::car::Car;
use crate::vehicle::VehicleModel;
use crate::vehicle::steady::{axle_cornering_stiffness, understeer_gradient, yaw_mode};

/// Wheel spin inertia per unit `R^4` [kg/m^2] of the estimate
/// `I_w = k R^4` used when a car gives none: 97 kg/m^2 gives 1.3 kg m^2 for
/// an 18-inch GT slick on its rim with a steel disc (R = 0.34 m), 0.9 for a
/// 17-inch road wheel (0.31 m) and 0.3 for a 10-inch Formula Student wheel
/// (0.235 m), the usual magnitudes of wheel-tyre-brake assemblies. An
/// estimate, not data: `--wheel-inertia-kg-m2` overrides it.
pub const WHEEL_INERTIA_PER_R4: f64 = 97.0;

/// Everything the models read, per car and options.
#[derive(Debug, Clone)]
pub struct Params {
    /// The quasi-steady model's constants: loads, aero, tyres, gearing.
    pub vm: VehicleModel,
    pub options: ModelOptions,
    pub yaw_inertia_kg_m2: f64,
    /// Axle cornering stiffness at the static loads [N/rad] (as `apex steady`).
    pub cf_axle_n_per_rad: f64,
    pub cr_axle_n_per_rad: f64,
    /// Per-tyre cornering and slip stiffness at the static loads (linear tyres).
    pub c_alpha_tyre: [f64; 4],
    pub c_kappa_tyre: [f64; 4],
    /// Understeer gradient of the linear model [rad per m/s^2].
    pub understeer_gradient: f64,
    /// Tyre radius and wheel spin inertia, front and rear.
    pub radius_m: [f64; 2],
    /// The radius per wheel, FL FR RL RR [m].
    pub wheel_radius_m: [f64; 4],
    pub wheel_inertia_kg_m2: [f64; 2],
    /// `R^2 / I_w` front and rear [1/kg] (the wheel-spin rates' factor).
    pub r2_per_inertia: [f64; 2],
    /// Time constants with which the loads follow the accelerations [s],
    /// and their inverses (the model multiplies, once per evaluation).
    pub tau_roll_s: f64,
    pub tau_pitch_s: f64,
    pub inv_tau_roll_per_s: f64,
    pub inv_tau_pitch_per_s: f64,
    /// The linear reference model's coefficients (see [`ReferenceCoeffs`]).
    pub reference: ReferenceCoeffs,
    /// The four tyres with their tabulated normalised curves.
    pub tyres: FourTyres,
    /// Static toe per wheel, front and rear [rad], positive = toe-in, and its sine and cosine.
    pub toe_rad: [f64; 2],
    pub toe_sin_cos: [(f64, f64); 2],
    /// Wheel positions from the CG [m], FL FR RL RR.
    pub wheel_x_m: [f64; 4],
    pub wheel_y_m: [f64; 4],
    /// Static brake share of the front axle (the car's, or the ideal one
    /// at 0.5 g when the car leaves it to the ideal distribution).
    pub brake_front_default: f64,
    pub car_name: String,
    pub width_m: f64,
    /// A lower bound of the full-throttle drive force [N] over each speed
    /// bin of [`DRIVE_FLOOR_BIN_MPS`] (see [`Params::drive_floor_n`]).
    drive_floor: Vec<f64>,
    /// The lower of the two axles' lateral friction at its static wheel load.
    static_mu_y: f64,
}

/// Width of the speed bins of the drive-force floor [m/s].
pub const DRIVE_FLOOR_BIN_MPS: f64 = 0.5;
/// Samples per bin, both ends included.
const DRIVE_FLOOR_SAMPLES: usize = 21;
/// The floor is this share of the smallest sampled force in its bin.
const DRIVE_FLOOR_MARGIN: f64 = 0.9;

impl Params {
    /// Derive the constants of `car` for `options`.
    ///
    /// Roll and pitch lag: the body is taken as a spring-damper without
    /// inertia (a Kelvin-Voigt element), so the elastic load transfer
    /// follows the accelerations with `tau = c/K`, roll `c_phi = sum c_w t^2/2`
    /// over `K_phi` (springs and bars, [`Car::roll_stiffness_nm_per_rad`]),
    /// pitch `c_theta = 2 (c_wf a^2 + c_wr b^2)` over `K_theta = 2 (k_wf a^2 + k_wr b^2)`,
    /// with wheel rates and damping `k MR^2`, `c MR^2` and the damping the
    /// mean of bump and rebound (RCVD ch. 16 for the rates). The lag also
    /// breaks the algebraic loop between the loads and the accelerations
    /// they produce.
    pub fn new(car: &Car, options: ModelOptions) -> Params {
        let vm = VehicleModel::new(car);
        let (cf, cr) = axle_cornering_stiffness(car);
        let m = car.mass.total_kg;
        let (a, b, l) = (vm.a_m, vm.b_m, vm.wheelbase_m);
        let k = understeer_gradient(m, a, b, cf, cr);
        let w = m * G_MPS2;
        let fz_f = w * car.mass.front_weight_fraction / 2.0;
        let fz_r = w * (1.0 - car.mass.front_weight_fraction) / 2.0;
        let radius = [car.tyre_front.radius_m, car.tyre_rear.radius_m];
        let inertia = options
            .wheel_inertia_kg_m2
            .map(|i| [i, i])
            .unwrap_or(radius.map(|r| WHEEL_INERTIA_PER_R4 * r.powi(4)));
        let (tau_roll, tau_pitch) = lag_time_constants(car, a, b);
        let s = &car.setup;
        let (tf, tr) = (vm.track_front_m, vm.track_rear_m);
        let brake_front = s.brake_bias_front.unwrap_or_else(|| {
            // Ideal distribution at 0.5 g: the front's share of the load.
            (b + 0.5 * vm.cg_height_m) / l
        });
        Params {
            options,
            yaw_inertia_kg_m2: car.mass.yaw_inertia_kg_m2,
            cf_axle_n_per_rad: cf,
            cr_axle_n_per_rad: cr,
            c_alpha_tyre: [
                vm.tyre_front.cornering_stiffness(fz_f),
                vm.tyre_front.cornering_stiffness(fz_f),
                vm.tyre_rear.cornering_stiffness(fz_r),
                vm.tyre_rear.cornering_stiffness(fz_r),
            ],
            c_kappa_tyre: [
                vm.tyre_front.slip_stiffness(fz_f),
                vm.tyre_front.slip_stiffness(fz_f),
                vm.tyre_rear.slip_stiffness(fz_r),
                vm.tyre_rear.slip_stiffness(fz_r),
            ],
            understeer_gradient: k,
            radius_m: radius,
            wheel_radius_m: [radius[0], radius[0], radius[1], radius[1]],
            wheel_inertia_kg_m2: inertia,
            r2_per_inertia: [0, 1].map(|a| radius[a] * radius[a] / inertia[a]),
            tau_roll_s: tau_roll,
            tau_pitch_s: tau_pitch,
            inv_tau_roll_per_s: 1.0 / tau_roll,
            inv_tau_pitch_per_s: 1.0 / tau_pitch,
            reference: ReferenceCoeffs::new(m, car.mass.yaw_inertia_kg_m2, a, b, cf, cr),
            tyres: FourTyres::new(&vm.tyre_front, &vm.tyre_rear),
            toe_rad: [s.toe_front_deg.to_radians(), s.toe_rear_deg.to_radians()],
            toe_sin_cos: [
                s.toe_front_deg.to_radians().sin_cos(),
                s.toe_rear_deg.to_radians().sin_cos(),
            ],
            wheel_x_m: [a, a, -b, -b],
            wheel_y_m: [tf / 2.0, -tf / 2.0, tr / 2.0, -tr / 2.0],
            brake_front_default: brake_front,
            car_name: car.name.clone(),
            width_m: car.geometry.width_m,
            drive_floor: drive_floor(&vm),
            static_mu_y: static_mu_y(&vm),
            vm,
        }
    }

    /// A force the engine can certainly give at speed `v` [N]: below it the
    /// speed holder's demand needs no look-up of the full-throttle force
    /// ([`VehicleModel::drive`]: the best gear and the torque curve, a
    /// hundred instructions at every evaluation); zero beyond the table.
    #[inline]
    pub fn drive_floor_n(&self, v: f64) -> f64 {
        // Through u32 (one conversion instruction; usize's take several on
        // x86-64): a speed past u32's range saturates, beyond the table too.
        let i = (v.max(0.0) / DRIVE_FLOOR_BIN_MPS) as u32 as usize;
        self.drive_floor.get(i).copied().unwrap_or(0.0)
    }

    pub fn mass_kg(&self) -> f64 {
        self.vm.mass_kg
    }

    /// Steady yaw-rate gain of the linear single-track model [1/s]:
    /// `r/delta = V/(L + K V^2)` (Gillespie eq. 6-17 with `W/g = m`).
    pub fn linear_yaw_gain(&self, speed_mps: f64) -> f64 {
        speed_mps / (self.vm.wheelbase_m + self.understeer_gradient * speed_mps * speed_mps)
    }

    /// Road-wheel steer of the linear model for a steady lateral
    /// acceleration `ay` at `speed`: `delta = (L + K V^2) ay / V^2`.
    pub fn linear_steer_for_ay(&self, speed_mps: f64, ay: f64) -> f64 {
        let v2 = (speed_mps * speed_mps).max(1e-6);
        (self.vm.wheelbase_m + self.understeer_gradient * v2) * ay / v2
    }

    /// The linear model's yaw mode at `speed` (frequency [Hz], damping), as `apex steady`.
    pub fn linear_yaw_mode(&self, speed_mps: f64) -> Option<(f64, f64)> {
        yaw_mode(
            self.vm.mass_kg,
            self.yaw_inertia_kg_m2,
            self.vm.a_m,
            self.vm.b_m,
            self.cf_axle_n_per_rad,
            self.cr_axle_n_per_rad,
            speed_mps,
        )
    }

    /// Critical speed of an oversteering car [m/s] (`sqrt(-L/K)`), if any.
    pub fn critical_speed_mps(&self) -> Option<f64> {
        (self.understeer_gradient < 0.0)
            .then(|| (-self.vm.wheelbase_m / self.understeer_gradient).sqrt())
    }

    /// Eigenvalues of the linear model's (v_y, r) system at `speed` [1/s],
    /// as `(re, im)` pairs: `lambda = (tr/2) +- sqrt((tr/2)^2 - det)` with the
    /// matrix of [`yaw_mode`].
    pub fn linear_eigenvalues(&self, speed_mps: f64) -> [(f64, f64); 2] {
        let (m, iz) = (self.vm.mass_kg, self.yaw_inertia_kg_m2);
        let (a, b) = (self.vm.a_m, self.vm.b_m);
        let (cf, cr, u) = (self.cf_axle_n_per_rad, self.cr_axle_n_per_rad, speed_mps);
        let a11 = -(cf + cr) / (m * u);
        let a12 = -u - (a * cf - b * cr) / (m * u);
        let a21 = -(a * cf - b * cr) / (iz * u);
        let a22 = -(a * a * cf + b * b * cr) / (iz * u);
        eigen2(a11, a12, a21, a22)
    }

    /// Delay of the lateral acceleration behind the road-wheel steer in
    /// the linear single-track model at `speed` [s]: the group delay at
    /// low frequency, `tau = -H'(0)/H(0)` of `H(s) = a_y/delta`, which for
    /// the state-space form `x' = A x + B delta`, `a_y = C x + D delta`
    /// (`x = (v_y, r)`, `a_y = v_y' + u r`) is
    /// `tau = C A^-2 B / (D - C A^-1 B)`. A car with soft tyres, a long
    /// yaw inertia or a high speed builds its lateral acceleration later
    /// (the "lag" of ISO 7401's lateral-acceleration response time); a
    /// negative value means the yaw mode leads (short, stiff cars at low speed).
    pub fn linear_lateral_accel_delay_s(&self, speed_mps: f64) -> f64 {
        let (m, iz) = (self.vm.mass_kg, self.yaw_inertia_kg_m2);
        let (a, b) = (self.vm.a_m, self.vm.b_m);
        let (cf, cr) = (self.cf_axle_n_per_rad, self.cr_axle_n_per_rad);
        let u = speed_mps.max(1.0);
        let a11 = -(cf + cr) / (m * u);
        let a12 = -u - (a * cf - b * cr) / (m * u);
        let a21 = -(a * cf - b * cr) / (iz * u);
        let a22 = -(a * a * cf + b * b * cr) / (iz * u);
        let det = a11 * a22 - a12 * a21;
        if det.abs() < 1e-12 {
            return 0.0;
        }
        let (b1, b2) = (cf / m, a * cf / iz);
        // A^-1 v = [a22 v0 - a12 v1, -a21 v0 + a11 v1] / det.
        let inv = |v: [f64; 2]| {
            [
                (a22 * v[0] - a12 * v[1]) / det,
                (-a21 * v[0] + a11 * v[1]) / det,
            ]
        };
        let (c1, c2) = (a11, a12 + u);
        let x1 = inv([b1, b2]);
        let x2 = inv(x1);
        let h0 = b1 - (c1 * x1[0] + c2 * x1[1]);
        if h0.abs() < 1e-12 {
            return 0.0;
        }
        (c1 * x2[0] + c2 * x2[1]) / h0
    }

    /// Lateral acceleration bound of the reference yaw rate [m/s^2]: the
    /// point-mass friction limit `mu_y (g + DF(v)/m)` with the lower of the
    /// two axles' friction at its static load.
    #[inline]
    pub fn lateral_limit_mps2(&self, speed_mps: f64) -> f64 {
        self.static_mu_y * (G_MPS2 + self.vm.downforce_n(speed_mps) / self.vm.mass_kg)
    }

    /// Steering ratio (steering wheel / road wheel).
    pub fn steering_ratio(&self) -> f64 {
        self.vm.steering_ratio
    }
}

/// The speed-independent parts of the linear single-track model's
/// matrix (Gillespie eq. 6-17's system, as [`Params::linear_eigenvalues`]):
///
/// `dv_y/dt = (vy_vy v_y + vy_r r)/u - u r + vy_steer delta`,
/// `dr/dt = (r_vy v_y + r_r r)/u + r_steer delta`,
///
/// with `vy_vy = -(C_f + C_r)/m`, `vy_r = -(a C_f - b C_r)/m`,
/// `r_vy = -(a C_f - b C_r)/I_z`, `r_r = -(a^2 C_f + b^2 C_r)/I_z`,
/// `vy_steer = C_f/m`, `r_steer = a C_f/I_z`: computed once, so the
/// reference car costs multiplications only at every evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceCoeffs {
    pub vy_vy: f64,
    pub vy_r: f64,
    pub r_vy: f64,
    pub r_r: f64,
    pub vy_steer: f64,
    pub r_steer: f64,
}

impl ReferenceCoeffs {
    pub fn new(m: f64, iz: f64, a: f64, b: f64, cf: f64, cr: f64) -> ReferenceCoeffs {
        ReferenceCoeffs {
            vy_vy: -(cf + cr) / m,
            vy_r: -(a * cf - b * cr) / m,
            r_vy: -(a * cf - b * cr) / iz,
            r_r: -(a * a * cf + b * b * cr) / iz,
            vy_steer: cf / m,
            r_steer: a * cf / iz,
        }
    }
}

/// Eigenvalues of `[[a11, a12], [a21, a22]]` as `(re, im)`, the larger real part first.
pub fn eigen2(a11: f64, a12: f64, a21: f64, a22: f64) -> [(f64, f64); 2] {
    let half_tr = 0.5 * (a11 + a22);
    let det = a11 * a22 - a12 * a21;
    let disc = half_tr * half_tr - det;
    if disc >= 0.0 {
        let s = disc.sqrt();
        [(half_tr + s, 0.0), (half_tr - s, 0.0)]
    } else {
        let s = (-disc).sqrt();
        [(half_tr, s), (half_tr, -s)]
    }
}

/// The lower of the two axles' `mu_y` at its static wheel load (the
/// reference yaw rate's friction bound, [`Params::lateral_limit_mps2`]).
fn static_mu_y(vm: &VehicleModel) -> f64 {
    let w = vm.mass_kg * G_MPS2;
    let ff = w * vm.b_m / vm.wheelbase_m / 2.0;
    let fr = w * vm.a_m / vm.wheelbase_m / 2.0;
    vm.tyre_front.mu_y_at(ff).min(vm.tyre_rear.mu_y_at(fr))
}

/// The drive-force floor per speed bin up to 150 m/s (the manoeuvres'
/// highest entry speed) plus a margin: 90 % of the smallest of 21 samples
/// of the full-throttle force across the bin, both ends included. The
/// force is piecewise linear in speed between the torque curve's points
/// and the gear changes (it falls to zero at the last gear's shift speed,
/// which an end sample catches), so within 2.5 cm/s it cannot dip 10 %
/// below its samples unless the torque curve itself has such a notch;
/// `tests` checks the bound on a fine grid for every shipped car.
fn drive_floor(vm: &VehicleModel) -> Vec<f64> {
    let bins = (150.0 / DRIVE_FLOOR_BIN_MPS).ceil() as usize + 1;
    (0..bins)
        .map(|i| {
            let v0 = i as f64 * DRIVE_FLOOR_BIN_MPS;
            let least = (0..DRIVE_FLOOR_SAMPLES)
                .map(|j| {
                    let v = v0 + DRIVE_FLOOR_BIN_MPS * j as f64 / (DRIVE_FLOOR_SAMPLES - 1) as f64;
                    vm.drive(v).force_n
                })
                .fold(f64::INFINITY, f64::min);
            DRIVE_FLOOR_MARGIN * least.max(0.0)
        })
        .collect()
}

/// Roll and pitch time constants `c/K` [s] (see [`Params::new`]).
fn lag_time_constants(car: &Car, a: f64, b: f64) -> (f64, f64) {
    let s = &car.setup;
    let sus = &car.suspension;
    let (mf2, mr2) = (
        sus.motion_ratio_front.powi(2),
        sus.motion_ratio_rear.powi(2),
    );
    let (tf, tr) = (car.geometry.track_front_m, car.geometry.track_rear_m);
    let cwf = 0.5 * (s.damper_bump_front_n_s_per_m + s.damper_rebound_front_n_s_per_m) * mf2;
    let cwr = 0.5 * (s.damper_bump_rear_n_s_per_m + s.damper_rebound_rear_n_s_per_m) * mr2;
    let kwf = s.spring_front_n_per_mm * 1000.0 * mf2;
    let kwr = s.spring_rear_n_per_mm * 1000.0 * mr2;
    let (kphi_f, kphi_r) = car.roll_stiffness_nm_per_rad();
    let c_roll = cwf * tf * tf / 2.0 + cwr * tr * tr / 2.0;
    let tau_roll = c_roll / (kphi_f + kphi_r);
    let tau_pitch = (cwf * a * a + cwr * b * b) / (kwf * a * a + kwr * b * b);
    // A car without dampers would make the loads jump with the
    // accelerations; a floor of 5 ms keeps the loop well posed.
    (tau_roll.max(5e-3), tau_pitch.max(5e-3))
}

/// Per-tyre loads and cambers (FL, FR, RL, RR) and the body roll.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Loads {
    pub fz_n: [f64; 4],
    pub camber_deg: [f64; 4],
    pub roll_deg: f64,
}

impl Params {
    /// Tyre loads from the quasi-steady model's load law
    /// ([`VehicleModel::loads`]: static weight, aero, longitudinal transfer
    /// `m a_x h/L`, lateral transfer by the roll-stiffness split and roll
    /// centres, RCVD eq. 18.4) at the lagged accelerations of the state, and
    /// the cambers from the roll (the outer tyre leans out with the body).
    /// Without load transfer: static weight and aero only, no roll.
    #[inline]
    pub fn tyre_loads(&self, s: &super::state::State) -> Loads {
        let vm = &self.vm;
        let v = s.vx.max(0.0);
        let (ax, ay) = if self.options.transfers_load() {
            (s.ax_f, s.ay_f)
        } else {
            (0.0, 0.0)
        };
        let (front, rear, roll) = vm.loads(v, ax, ay.abs(), G_MPS2);
        let cf = super::tyre::cambers(vm.camber_front_deg, vm.camber_gain_front, roll);
        let cr = super::tyre::cambers(vm.camber_rear_deg, vm.camber_gain_rear, roll);
        // [inner, outer] to [left, right]: in a left turn (ay > 0) the left
        // tyres are inside.
        let lr = |p: [f64; 2]| if ay >= 0.0 { p } else { [p[1], p[0]] };
        let (f, r, cf, cr) = (lr(front), lr(rear), lr(cf), lr(cr));
        Loads {
            fz_n: [f[0], f[1], r[0], r[1]],
            camber_deg: [cf[0], cf[1], cr[0], cr[1]],
            roll_deg: roll * ay.signum(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::car::{CarSpec, EMBEDDED_CARS};

    #[test]
    fn the_drive_floor_is_below_the_full_throttle_force_on_every_shipped_car() {
        for (file, _) in EMBEDDED_CARS {
            let car = CarSpec::embedded(file).unwrap().build().unwrap();
            let p = Params::new(&car, ModelOptions::default());
            let (mut floored, mut pulling) = (0, 0);
            for i in 0..=1_600_000 {
                // 0.1 mm/s apart, past the table's end.
                let v = i as f64 * 1e-4;
                let (floor, top) = (p.drive_floor_n(v), p.vm.drive(v).force_n);
                assert!(floor <= top, "{file} at {v} m/s: floor {floor} above {top}");
                floored += usize::from(floor > 0.5 * top);
                pulling += usize::from(top > 0.0);
            }
            // And it is useful: near the force itself almost everywhere
            // the engine pulls.
            assert!(floored > pulling * 9 / 10, "{file}: {floored} of {pulling}");
        }
    }
}
