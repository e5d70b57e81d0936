//! The vehicle model: wheel loads, axle balance and slip angles, and the
//! g-g-V envelope, all from the [`Car`] parameters.
//!
//! The model is the classic quasi-steady one (Milliken & Milliken, *Race Car
//! Vehicle Dynamics* (RCVD) ch. 18; Gillespie ch. 6): the car is in
//! equilibrium at every instant under a given speed `v`, longitudinal
//! acceleration `ax` and lateral acceleration `ay`. From those follow the
//! four wheel loads (static, aero, longitudinal and lateral transfer), the
//! longitudinal force each tyre must give (drive through the differential,
//! or brakes through the bias), the lateral force each axle must give (yaw
//! equilibrium), and whether each axle can: a tyre's lateral curve is a
//! Magic Formula whose peak is derated by the friction ellipse for its
//! longitudinal force, and the axle can give at most the peak of the sum of
//! its two tyres' curves at a common slip angle.
//!
//! The evaluation is staged so that the solver's searches redo only what
//! changes: a [`Stage`] holds what depends on the speed (gear, effective
//! mass, resistance, downforce) and on the lateral acceleration (lateral
//! transfer, roll, cambers); [`Stage::axles`] adds what depends on the
//! longitudinal acceleration (axle loads, the tyres' curves and
//! longitudinal peaks, the lateral demand). [`VehicleModel::evaluate`] is
//! the full operating point built from the same pieces, and the limits in
//! [`limits`] search over them.

pub mod axle;
pub mod envelope;
pub mod fastmath;
pub mod info;
pub mod limits;
pub mod steady;

use crate::G_MPS2;
use crate::car::{Car, DriveState, Gear, Powertrain, Tyre};

pub use axle::{AxleCurves, Capacity, LateralCurve};
pub use envelope::Envelope;
pub use limits::{Edge, Hints};

/// Front or rear.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axle {
    Front,
    Rear,
}

impl Axle {
    /// Index into per-axle arrays: front 0, rear 1.
    #[inline]
    pub fn index(self) -> usize {
        match self {
            Axle::Front => 0,
            Axle::Rear => 1,
        }
    }

    fn from_index(i: usize) -> Axle {
        if i == 0 { Axle::Front } else { Axle::Rear }
    }
}

/// Road conditions at a station that change the tyre-plane accelerations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditions {
    /// Acceleration pressing the car into the road from gravity [m/s^2]
    /// (`g cos(grade) cos(bank)`; banking adds `ay sin(bank)` on top).
    pub gravity_normal_mps2: f64,
    /// Gravity along the road [m/s^2], `g sin(grade)`, positive uphill (resists).
    pub gravity_along_mps2: f64,
    /// Banking angle [rad], positive = helps a left turn.
    pub banking_rad: f64,
    /// Surface grip scale.
    pub grip: f64,
    /// Path curvature [1/m] (for the differential's kinematics).
    pub curvature_per_m: f64,
}

impl Conditions {
    /// A flat, level road of normal grip.
    pub fn flat(curvature_per_m: f64) -> Conditions {
        Conditions {
            gravity_normal_mps2: G_MPS2,
            gravity_along_mps2: 0.0,
            banking_rad: 0.0,
            grip: 1.0,
            curvature_per_m,
        }
    }

    /// Conditions at a track station.
    pub fn at(st: &crate::track::Station) -> Conditions {
        let grip = st.grip_factor.max(0.0);
        if st.grade == 0.0 && st.banking_rad == 0.0 {
            return Conditions {
                grip,
                ..Conditions::flat(st.curvature_per_m)
            };
        }
        let grade = st.grade.atan();
        Conditions {
            gravity_normal_mps2: G_MPS2 * grade.cos() * st.banking_rad.cos(),
            gravity_along_mps2: G_MPS2 * grade.sin(),
            banking_rad: st.banking_rad,
            grip,
            curvature_per_m: st.curvature_per_m,
        }
    }

    /// The same road with another path curvature.
    #[inline]
    pub fn with_curvature(&self, curvature_per_m: f64) -> Conditions {
        Conditions {
            curvature_per_m,
            ..*self
        }
    }

    /// True for a level road without banking.
    #[inline]
    pub fn is_level(&self) -> bool {
        self.banking_rad == 0.0 && self.gravity_along_mps2 == 0.0
    }

    /// Lateral acceleration in the road plane and the normal acceleration
    /// for a path lateral acceleration `ay` (signed, + = left):
    /// `ay_road = ay cos(b) - g sin(b)`, `an = g_n + ay sin(b)`.
    #[inline]
    pub fn road_plane(&self, ay: f64) -> (f64, f64) {
        if self.banking_rad == 0.0 {
            return (ay, self.gravity_normal_mps2);
        }
        let (s, c) = self.banking_rad.sin_cos();
        (ay * c - G_MPS2 * s, self.gravity_normal_mps2 + ay * s)
    }
}

/// Forces and capacity of one axle at an operating point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
/// (Default: an unloaded axle.)
pub struct AxleState {
    /// Loads of the inner and outer tyre [N].
    pub fz: [f64; 2],
    /// Camber of the inner and outer tyre to the road [deg].
    pub camber_deg: [f64; 2],
    /// Longitudinal force of the inner and outer tyre [N] (+ = driving).
    pub fx: [f64; 2],
    /// Peak longitudinal force of each tyre [N].
    pub fx_max: [f64; 2],
    /// Friction-ellipse derate of each tyre's lateral peak.
    pub derate: [f64; 2],
    /// Lateral force the axle must give [N] (magnitude).
    pub fy_demand: f64,
    /// Most lateral force the axle can give with these loads and derates [N].
    pub fy_capacity: f64,
    /// Slip angle at which `fy_capacity` is reached [rad].
    pub alpha_at_capacity_rad: f64,
    /// `-d2F/dalpha2` of the derated curves at that slip angle [N/rad^2].
    pub capacity_curvature: f64,
    /// Pure lateral capacity (no longitudinal force) [N], for utilisation.
    pub fy_capacity_pure: f64,
    /// False when a tyre's longitudinal force exceeds its peak.
    pub longitudinal_ok: bool,
    /// The two tyres' lateral curves at this load case (derated).
    pub curves: AxleCurves,
}

impl AxleState {
    pub fn feasible(&self) -> bool {
        self.longitudinal_ok && self.fy_demand <= self.fy_capacity
    }

    /// The capacity search's result for [`AxleCurves::slip_for`].
    pub fn capacity(&self) -> Capacity {
        Capacity {
            force_n: self.fy_capacity,
            alpha_rad: self.alpha_at_capacity_rad,
            curvature: self.capacity_curvature,
        }
    }

    /// Friction-ellipse utilisation of the axle, 1 exactly at its limit:
    /// the larger of the tyres' longitudinal use `|Fx_i|/Fx_max,i` and the
    /// lateral demand over the lateral capacity the friction ellipse leaves
    /// (`Fy / Fy_cap(Fx)`). It is below 1 exactly when the axle is feasible,
    /// so it agrees with the limit the solver reports.
    pub fn utilisation(&self) -> f64 {
        let ux = (0..2)
            .map(|i| {
                if self.fx_max[i] > 0.0 {
                    self.fx[i].abs() / self.fx_max[i]
                } else if self.fx[i].abs() > 1e-6 {
                    2.0
                } else {
                    0.0
                }
            })
            .fold(0.0, f64::max);
        let uy = if self.fy_capacity > 0.0 {
            self.fy_demand / self.fy_capacity
        } else if self.fy_demand > 0.0 {
            1.0 + if self.fy_capacity_pure > 0.0 {
                self.fy_demand / self.fy_capacity_pure
            } else {
                1.0
            }
        } else {
            0.0
        };
        ux.max(uy)
    }

    /// Distance to the axle's limit as a force [N]: `Fy_cap - Fy` when the
    /// tyres can give their longitudinal force, otherwise `-Fy` less the
    /// longitudinal excess.
    pub fn margin_n(&self) -> f64 {
        if self.longitudinal_ok {
            self.fy_capacity - self.fy_demand
        } else {
            let excess = (0..2)
                .map(|i| self.fx[i].abs() - self.fx_max[i])
                .fold(0.0, f64::max);
            -self.fy_demand - excess
        }
    }
}

/// Everything the model knows at one operating point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PointState {
    pub front: AxleState,
    pub rear: AxleState,
    /// Body roll [deg].
    pub roll_deg: f64,
    /// Total tyre longitudinal force needed [N] (+ = drive, - = brake).
    pub fx_total_n: f64,
    /// Drag plus rolling resistance plus grade [N].
    pub resistance_n: f64,
    /// Yaw moment of the differential resisting the turn [N m].
    pub diff_moment_nm: f64,
}

impl PointState {
    pub fn feasible(&self) -> bool {
        self.front.feasible() && self.rear.feasible()
    }

    /// The axle closer to (or further beyond) its limit: the one that limits.
    pub fn limiting_axle(&self) -> Axle {
        if self.front.margin_n() <= self.rear.margin_n() {
            Axle::Front
        } else {
            Axle::Rear
        }
    }

    /// The smaller axle margin [N] (>= 0 when feasible).
    pub fn margin_n(&self) -> f64 {
        self.front.margin_n().min(self.rear.margin_n())
    }
}

/// Slip angles and steering at an operating point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Balance {
    /// Front and rear axle slip angle [rad], positive in the direction of the turn.
    pub alpha_f_rad: f64,
    pub alpha_r_rad: f64,
    /// Road-wheel steer `delta = L*kappa + alpha_f - alpha_r` [rad].
    pub steer_rad: f64,
    /// Slip angle at which each axle reaches its peak lateral force at this
    /// point's loads, cambers and derates [rad] (`alpha_at_capacity_rad`),
    /// magnitude: the reference of the normalised balance
    /// (`sim::normalised_balance_deg`).
    pub alpha_f_peak_rad: f64,
    pub alpha_r_peak_rad: f64,
}

/// The vehicle model of one car with its setup: constants derived once from
/// the parameters.
#[derive(Debug, Clone)]
pub struct VehicleModel {
    pub mass_kg: f64,
    pub a_m: f64,
    pub b_m: f64,
    pub wheelbase_m: f64,
    pub cg_height_m: f64,
    pub track_front_m: f64,
    pub track_rear_m: f64,
    pub steering_ratio: f64,
    /// `0.5 rho Cl A` [N/(m/s)^2] and its front share.
    pub downforce_coeff: f64,
    pub downforce_front: f64,
    /// `0.5 rho Cd A` [N/(m/s)^2].
    pub drag_coeff: f64,
    /// Lateral load transfer per unit lateral acceleration [N/(m/s^2)], front and rear.
    pub lt_front_per_mps2: f64,
    pub lt_rear_per_mps2: f64,
    /// Roll angle per unit lateral acceleration [deg/(m/s^2)].
    pub roll_deg_per_mps2: f64,
    pub tyre_front: Tyre,
    pub tyre_rear: Tyre,
    pub camber_front_deg: f64,
    pub camber_rear_deg: f64,
    pub camber_gain_front: f64,
    pub camber_gain_rear: f64,
    pub rolling_resistance: f64,
    pub powertrain: Powertrain,
    pub tyre_radius_m: f64,
    pub brake_bias_front: Option<f64>,
    /// Share of drive force to the front axle.
    pub drive_front_share: f64,
    pub locking: f64,
    /// Top speed allowed by the gearing (shift rpm in top gear) [m/s].
    pub gearing_top_speed_mps: f64,
    /// Best gear every [`GEAR_TABLE_STEP_MPS`] of road speed, so that the
    /// hot path evaluates one gear instead of searching all of them.
    gear_table: Vec<u8>,
    /// Each gear's constants, by 0-based index (looked up once here rather
    /// than at every stage).
    gears: Vec<Gear>,
}

/// Speed resolution of the gear table [m/s].
const GEAR_TABLE_STEP_MPS: f64 = 0.25;

/// The best gear ([`Powertrain::drive`]) at every [`GEAR_TABLE_STEP_MPS`]
/// from rest to two steps past the gearing's top speed.
fn gear_table(p: &Powertrain, tyre_radius_m: f64) -> Vec<u8> {
    let top = p.max_speed_mps(tyre_radius_m);
    let n = (top / GEAR_TABLE_STEP_MPS).ceil() as usize + 2;
    p.best_gears(GEAR_TABLE_STEP_MPS, n, tyre_radius_m)
}

/// Whether two powertrains on two tyre radii give the same gear table:
/// every input of [`gear_table`] equal to the bit.
fn same_gearing(p: &Powertrain, r: f64, q: &Powertrain, rq: f64) -> bool {
    let bits = |a: &[f64], b: &[f64]| {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    };
    bits(
        &[r, p.final_drive, p.shift_rpm, p.efficiency],
        &[rq, q.final_drive, q.shift_rpm, q.efficiency],
    ) && bits(&p.gear_ratios, &q.gear_ratios)
        && bits(&p.rotating_mass_factor, &q.rotating_mass_factor)
        && bits(
            p.torque_curve_rpm_nm.as_flattened(),
            q.torque_curve_rpm_nm.as_flattened(),
        )
}

/// The state of the car at one speed and lateral acceleration on one road,
/// before the longitudinal acceleration is chosen: stages 1 (speed) and 2
/// (lateral) of the staged evaluation.
#[derive(Debug, Clone, Copy)]
pub struct Stage {
    pub v: f64,
    /// Path lateral acceleration (signed) and its road-plane magnitude [m/s^2].
    pub ay: f64,
    pub ay_abs: f64,
    /// Normal acceleration [m/s^2].
    pub an: f64,
    pub roll_deg: f64,
    /// Camber to the road [deg], `[front, rear][inner, outer]`.
    pub camber_deg: [[f64; 2]; 2],
    pub resistance_n: f64,
    pub drive: DriveState,
    pub meff_kg: f64,
    pub grip: f64,
    pub kappa_abs: f64,
    /// Camber factors `(lateral, longitudinal)` of each tyre, `[axle][inner, outer]`.
    camber_factor: [[(f64, f64); 2]; 2],
    /// Axle loads at zero longitudinal acceleration [N].
    axle_load0: [f64; 2],
    /// Lateral load transfer before any wheel lifts [N].
    transfer: [f64; 2],
    /// The lateral demand's moments about the axles before the
    /// differential's moment: `[m |ay| b, m |ay| a]` [N m] (see
    /// [`VehicleModel::load_case`]).
    lateral_moment: [f64; 2],
}

/// One axle at a longitudinal acceleration, before the longitudinal force
/// is split: loads, each tyre's longitudinal peak and pure lateral curve.
#[derive(Debug, Clone, Copy, Default)]
pub struct AxleLoad {
    pub fz: [f64; 2],
    pub fx_max: [f64; 2],
    /// Lateral curves with the surface grip and no longitudinal derate.
    pub pure: AxleCurves,
}

impl AxleLoad {
    #[inline]
    pub fn fx_max_sum(&self) -> f64 {
        self.fx_max[0] + self.fx_max[1]
    }
}

/// Both axles at a longitudinal acceleration (stage 3): loads, curves and
/// the lateral force each axle must give.
#[derive(Debug, Clone, Copy, Default)]
pub struct Axles {
    pub ax: f64,
    pub axle: [AxleLoad; 2],
    /// Lateral demand [N], front and rear.
    pub fy: [f64; 2],
    pub diff_moment_nm: f64,
    /// Tyre longitudinal force needed [N] (+ drive, - brake).
    pub fx_total_n: f64,
}

/// Both axles at a longitudinal acceleration without the lateral curves:
/// `[front, rear][inner, outer]` loads and longitudinal peaks, the lateral
/// demand and the differential's moment (see [`VehicleModel::load_case`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct LoadCase {
    pub fz: [[f64; 2]; 2],
    pub fx_max: [[f64; 2]; 2],
    /// Lateral demand [N], front and rear.
    pub fy: [f64; 2],
    pub diff_moment_nm: f64,
    /// Tyre longitudinal force needed [N] (+ drive, - brake).
    pub fx_total_n: f64,
}

/// The friction-ellipse derate `(1 - u^n)^(1/n)` of a tyre at longitudinal
/// utilisation `u` (Milliken RCVD ch. 2), 0 beyond the peak.
#[inline]
pub fn ellipse(u: f64, n: f64) -> f64 {
    if u >= 1.0 {
        return 0.0;
    }
    if n == 2.0 {
        (1.0 - u * u).sqrt()
    } else {
        (1.0 - u.powf(n)).powf(1.0 / n)
    }
}

/// Longitudinal force an axle can still give while it carries lateral force
/// `fy`: with both tyres at the same longitudinal utilisation (brakes, a
/// locked differential), the axle's friction ellipse
/// `(Fx/Fx_max)^n + (Fy/Fy_cap)^n <= 1` gives `Fx = Fx_max (1 - (Fy/Fy_cap)^n)^(1/n)`.
/// Negative (as much as it is short) once `fy` exceeds the pure capacity,
/// so that it is continuous for root finding.
#[inline]
pub fn longitudinal_available(fy: f64, fy_cap: f64, fx_max: f64, n: f64) -> f64 {
    if fy <= 0.0 {
        return fx_max;
    }
    if fy_cap <= 0.0 {
        return -fy;
    }
    let r = fy / fy_cap;
    let q = if n == 2.0 { r * r } else { r.powf(n) };
    let w = if n == 2.0 {
        (1.0 - q).abs().sqrt()
    } else {
        (1.0 - q).abs().powf(1.0 / n)
    };
    if q <= 1.0 { fx_max * w } else { -fx_max * w }
}

impl VehicleModel {
    pub fn new(car: &Car) -> VehicleModel {
        Self::with_gear_table(car, gear_table(&car.powertrain, car.tyre_rear.radius_m))
    }

    /// [`VehicleModel::new`] for a car that may share its gearing with the
    /// car `like` was built for: the gear table depends only on the gear
    /// ratios, final drive, shift rpm, torque curve, efficiency,
    /// rotating-mass factors and the rear tyre radius, so when those are
    /// the same to the bit it is copied rather than built again (the
    /// troubleshooter builds a model per probe of a setup change).
    pub fn new_like(car: &Car, like: &VehicleModel) -> VehicleModel {
        let table = if same_gearing(
            &car.powertrain,
            car.tyre_rear.radius_m,
            &like.powertrain,
            like.tyre_radius_m,
        ) {
            like.gear_table.clone()
        } else {
            gear_table(&car.powertrain, car.tyre_rear.radius_m)
        };
        Self::with_gear_table(car, table)
    }

    fn with_gear_table(car: &Car, gear_table: Vec<u8>) -> VehicleModel {
        let m = car.mass.total_kg;
        let (a, b, l) = (car.a_m(), car.b_m(), car.geometry.wheelbase_m);
        let h = car.mass.cg_height_m;
        let (kf, kr) = car.roll_stiffness_nm_per_rad();
        let zf = car.suspension.roll_centre_front_m;
        let zr = car.suspension.roll_centre_rear_m;
        // Roll-axis height under the CG and the CG's height above it.
        let z_axis = zf + (zr - zf) * a / l;
        let h_roll = h - z_axis;
        let kf_share = kf / (kf + kr);
        let tf = car.geometry.track_front_m;
        let tr = car.geometry.track_rear_m;
        let rho = car.aero.air_density_kg_m3;
        VehicleModel {
            mass_kg: m,
            a_m: a,
            b_m: b,
            wheelbase_m: l,
            cg_height_m: h,
            track_front_m: tf,
            track_rear_m: tr,
            steering_ratio: car.geometry.steering_ratio,
            downforce_coeff: 0.5 * rho * car.aero.downforce_area_m2,
            downforce_front: car.aero.front_downforce_fraction,
            drag_coeff: 0.5 * rho * car.aero.drag_area_m2,
            // RCVD eq. 18.4: dW_f/ay = (m/t_f) (H K_f/(K_f+K_r) + (b/L) z_f), likewise rear.
            lt_front_per_mps2: m / tf * (h_roll * kf_share + b / l * zf),
            lt_rear_per_mps2: m / tr * (h_roll * (1.0 - kf_share) + a / l * zr),
            // Roll angle phi = m ay H / (K_f + K_r).
            roll_deg_per_mps2: (m * h_roll / (kf + kr)).to_degrees(),
            tyre_front: car
                .tyre_front
                .at_pressure(car.setup.tyre_pressure_front_bar),
            tyre_rear: car.tyre_rear.at_pressure(car.setup.tyre_pressure_rear_bar),
            camber_front_deg: car.setup.camber_front_deg,
            camber_rear_deg: car.setup.camber_rear_deg,
            camber_gain_front: car.suspension.camber_gain_front_deg_per_deg,
            camber_gain_rear: car.suspension.camber_gain_rear_deg_per_deg,
            rolling_resistance: 0.5
                * (car.tyre_front.rolling_resistance + car.tyre_rear.rolling_resistance),
            powertrain: car.powertrain.clone(),
            tyre_radius_m: car.tyre_rear.radius_m,
            brake_bias_front: car.setup.brake_bias_front,
            drive_front_share: car.powertrain.front_share(),
            locking: car.powertrain.locking(),
            gearing_top_speed_mps: car.powertrain.max_speed_mps(car.tyre_rear.radius_m),
            gear_table,
            gears: (0..car.powertrain.gear_ratios.len())
                .map(|i| car.powertrain.gear(i))
                .collect(),
        }
    }

    /// Aerodynamic downforce `0.5 rho ClA v^2` [N].
    #[inline]
    pub fn downforce_n(&self, v: f64) -> f64 {
        self.downforce_coeff * v * v
    }

    /// Aerodynamic drag `0.5 rho CdA v^2` [N].
    #[inline]
    pub fn drag_n(&self, v: f64) -> f64 {
        self.drag_coeff * v * v
    }

    /// Resistance to motion at speed `v` [N]: drag, rolling resistance
    /// `c_rr * (m g_n + downforce)` and the grade component `m g sin(theta)`.
    #[inline]
    pub fn resistance_n(&self, v: f64, cond: &Conditions) -> f64 {
        self.drag_n(v)
            + self.rolling_resistance
                * (self.mass_kg * cond.gravity_normal_mps2 + self.downforce_n(v))
            + self.mass_kg * cond.gravity_along_mps2
    }

    /// Full-throttle drive state at `v` in the best gear (the gear that
    /// gives the most thrust, looked up from a table at 0.25 m/s; between
    /// two table speeds the higher-thrust of their two gears is used).
    #[inline]
    pub fn drive(&self, v: f64) -> DriveState {
        let x = (v.max(0.0) / GEAR_TABLE_STEP_MPS) as usize;
        // `x + 1` would overflow for an infinite speed (`as usize`
        // saturates): compare without adding.
        if x >= self.gear_table.len().saturating_sub(1) {
            return self.powertrain.drive(v, self.tyre_radius_m);
        }
        let (g0, g1) = (self.gear_table[x], self.gear_table[x + 1]);
        // The table's gears are 1-based gears of the box (from `drive`).
        let gear = |g: u8| &self.gears[g as usize - 1];
        let d0 = self
            .powertrain
            .drive_through(gear(g0), v, self.tyre_radius_m);
        if g0 == g1 {
            return d0;
        }
        let d1 = self
            .powertrain
            .drive_through(gear(g1), v, self.tyre_radius_m);
        if d1.force_n / (1.0 + d1.mass_factor) > d0.force_n / (1.0 + d0.mass_factor) {
            d1
        } else {
            d0
        }
    }

    /// Effective mass for longitudinal acceleration at `v` [kg]: `m (1 + f_gear)`.
    #[inline]
    pub fn effective_mass_kg(&self, v: f64) -> f64 {
        self.effective_mass_in(&self.drive(v))
    }

    /// Effective mass [kg] in the gear of `drive`: `m (1 + f_gear)` (for
    /// callers that already hold the drive state).
    #[inline]
    pub fn effective_mass_in(&self, drive: &DriveState) -> f64 {
        self.mass_kg * (1.0 + drive.mass_factor)
    }

    /// Wheel loads [N] as `(front [inner, outer], rear [inner, outer], roll deg)`
    /// for road-plane accelerations `ax`, `|ay|` and normal acceleration `an`:
    ///
    /// - axle: `F_f = m an b/L + DF_f - m ax h/L`, `F_r = m an a/L + DF_r + m ax h/L`
    /// - lateral transfer per axle from [`VehicleModel::lt_front_per_mps2`]
    ///   (roll stiffness split and roll-centre heights, RCVD eq. 18.4)
    /// - a load never goes below zero: when an inner wheel lifts, the roll
    ///   moment that axle cannot carry moves to the other axle.
    pub fn loads(&self, v: f64, ax: f64, ay_abs: f64, an: f64) -> ([f64; 2], [f64; 2], f64) {
        let load0 = self.axle_loads0(v, an);
        let (f, r) = self.split_loads(
            self.axle_loads_at(load0, ax),
            [
                self.lt_front_per_mps2 * ay_abs,
                self.lt_rear_per_mps2 * ay_abs,
            ],
        );
        (f, r, self.roll_deg_per_mps2 * ay_abs)
    }

    /// Axle loads at zero longitudinal acceleration [N]: weight share and aero.
    #[inline]
    fn axle_loads0(&self, v: f64, an: f64) -> [f64; 2] {
        let (m, l) = (self.mass_kg, self.wheelbase_m);
        let df = self.downforce_n(v);
        [
            m * an * self.b_m / l + df * self.downforce_front,
            m * an * self.a_m / l + df * (1.0 - self.downforce_front),
        ]
    }

    /// Axle loads with the longitudinal transfer `m ax h / L` [N].
    #[inline]
    fn axle_loads_at(&self, load0: [f64; 2], ax: f64) -> [f64; 2] {
        let dx = self.mass_kg * ax * self.cg_height_m / self.wheelbase_m;
        [(load0[0] - dx).max(0.0), (load0[1] + dx).max(0.0)]
    }

    /// Inner and outer loads of both axles from axle loads and lateral
    /// transfers; a lifted inner wheel hands the rest of its axle's roll
    /// moment to the other axle (scaled by the track widths).
    #[inline]
    fn split_loads(&self, axle: [f64; 2], transfer: [f64; 2]) -> ([f64; 2], [f64; 2]) {
        let [ff, fr] = axle;
        let [mut dwf, mut dwr] = transfer;
        if dwf > ff / 2.0 {
            dwr += (dwf - ff / 2.0) * self.track_front_m / self.track_rear_m;
            dwf = ff / 2.0;
        }
        if dwr > fr / 2.0 {
            dwf = (dwf + (dwr - fr / 2.0) * self.track_rear_m / self.track_front_m).min(ff / 2.0);
            dwr = fr / 2.0;
        }
        (
            [ff / 2.0 - dwf, ff / 2.0 + dwf],
            [fr / 2.0 - dwr, fr / 2.0 + dwr],
        )
    }

    /// Camber of inner and outer tyre to the road [deg] for body roll
    /// `roll_deg`: the outer wheel leans out with the body, the inner in,
    /// less the gain the linkage recovers:
    /// `gamma_out = gamma_0 + (1 - g) phi`, `gamma_in = gamma_0 - (1 - g) phi`.
    #[inline]
    fn cambers(static_deg: f64, gain: f64, roll_deg: f64) -> [f64; 2] {
        let d = (1.0 - gain) * roll_deg;
        [static_deg - d, static_deg + d]
    }

    /// The tyre of an axle.
    #[inline]
    pub fn tyre(&self, axle: Axle) -> &Tyre {
        match axle {
            Axle::Front => &self.tyre_front,
            Axle::Rear => &self.tyre_rear,
        }
    }

    /// Share of the drive force to axle `i` (0 front, 1 rear).
    #[inline]
    fn drive_share(&self, i: usize) -> f64 {
        if i == 0 {
            self.drive_front_share
        } else {
            1.0 - self.drive_front_share
        }
    }

    /// Stages 1 and 2 at speed `v` and path lateral acceleration `ay`
    /// (signed) under `cond`.
    #[inline]
    pub fn stage(&self, v: f64, ay: f64, cond: &Conditions) -> Stage {
        let (ay_road, an) = cond.road_plane(ay);
        let ay_abs = ay_road.abs();
        let roll = self.roll_deg_per_mps2 * ay_abs;
        let drive = self.drive(v);
        let camber_deg = [
            Self::cambers(self.camber_front_deg, self.camber_gain_front, roll),
            Self::cambers(self.camber_rear_deg, self.camber_gain_rear, roll),
        ];
        let factors =
            |t: &Tyre, cam: [f64; 2]| cam.map(|c| (t.camber_factor_y(c), t.camber_factor_x(c)));
        Stage {
            v,
            ay,
            ay_abs,
            an,
            roll_deg: roll,
            camber_factor: [
                factors(&self.tyre_front, camber_deg[0]),
                factors(&self.tyre_rear, camber_deg[1]),
            ],
            camber_deg,
            resistance_n: self.resistance_n(v, cond),
            drive,
            meff_kg: self.effective_mass_in(&drive),
            grip: cond.grip,
            kappa_abs: cond.curvature_per_m.abs(),
            axle_load0: self.axle_loads0(v, an),
            transfer: [
                self.lt_front_per_mps2 * ay_abs,
                self.lt_rear_per_mps2 * ay_abs,
            ],
            lateral_moment: [
                self.mass_kg * ay_abs * self.b_m,
                self.mass_kg * ay_abs * self.a_m,
            ],
        }
    }

    /// Stage 3 at road acceleration `ax`: loads, the tyres' pure curves and
    /// longitudinal peaks, the differential's yaw moment and the lateral
    /// demand ([`VehicleModel::load_case`] with the lateral curves).
    #[inline]
    pub fn axles(&self, st: &Stage, ax: f64) -> Axles {
        let lc = self.load_case_inlined(st, ax, [true; 2]);
        let grip = st.grip;
        let load = |t: &Tyre, fz: [f64; 2], fx_max: [f64; 2], cf: [(f64, f64); 2]| AxleLoad {
            fz,
            fx_max,
            pure: AxleCurves([
                LateralCurve::with_camber_factor(t, fz[0], cf[0].0, grip),
                LateralCurve::with_camber_factor(t, fz[1], cf[1].0, grip),
            ]),
        };
        Axles {
            ax,
            axle: [
                load(
                    &self.tyre_front,
                    lc.fz[0],
                    lc.fx_max[0],
                    st.camber_factor[0],
                ),
                load(&self.tyre_rear, lc.fz[1], lc.fx_max[1], st.camber_factor[1]),
            ],
            fy: lc.fy,
            diff_moment_nm: lc.diff_moment_nm,
            fx_total_n: lc.fx_total_n,
        }
    }

    /// Stage 3 without the lateral curves (what a feasibility check needs
    /// first: the curves' peaks settle most checks without their slopes):
    /// loads, longitudinal peaks, the differential's yaw moment and the
    /// lateral demand from yaw equilibrium `F_yf = (m ay b + M_d)/L`,
    /// `F_yr = (m ay a - M_d)/L`. `M_d` resists the turn: a locked or
    /// limited-slip axle drags its inner wheel forward,
    /// `dFx = lock * min(C_x(F_z,in) t kappa, F_x,max,in)`, `M_d = dFx t/2`.
    #[inline]
    pub fn load_case(&self, st: &Stage, ax: f64) -> LoadCase {
        self.load_case_inlined(st, ax, [true; 2])
    }

    /// [`VehicleModel::load_case`], always inlined (into
    /// [`VehicleModel::axles`], which would otherwise copy its result),
    /// with the longitudinal peaks of axle `i` only where `peaks[i]` (0
    /// elsewhere: a feasibility check reads only the driven axles').
    #[inline(always)]
    fn load_case_inlined(&self, st: &Stage, ax: f64, peaks: [bool; 2]) -> LoadCase {
        let (fzf, fzr) = self.split_loads(self.axle_loads_at(st.axle_load0, ax), st.transfer);
        let grip = st.grip;
        let peak = |t: &Tyre, fz: f64, cf: (f64, f64)| t.fx_max_with(fz, cf.1) * grip;
        let fz = [fzf, fzr];
        let axle_peaks = |i: usize| {
            if peaks[i] {
                let (t, cf) = (self.tyre(Axle::from_index(i)), st.camber_factor[i]);
                [peak(t, fz[i][0], cf[0]), peak(t, fz[i][1], cf[1])]
            } else {
                [0.0; 2]
            }
        };
        let fx_max = [axle_peaks(0), axle_peaks(1)];
        let mut md = 0.0;
        if self.locking > 0.0 && st.kappa_abs > 0.0 {
            for (i, track) in [self.track_front_m, self.track_rear_m]
                .into_iter()
                .enumerate()
            {
                if self.drive_share(i) > 0.0 && fz[i][0] > 0.0 {
                    let t = self.tyre(Axle::from_index(i));
                    // `min` as one `minsd`: the first operand is positive
                    // (kappa > 0), and `f64::min` would add a NaN test
                    // of the second.
                    let drag = t.slip_stiffness(fz[i][0]) * track * st.kappa_abs;
                    let inner = if peaks[i] {
                        fx_max[i][0]
                    } else {
                        peak(t, fz[i][0], st.camber_factor[i][0])
                    };
                    let dfx = self.locking * if drag < inner { drag } else { inner };
                    md += dfx * track / 2.0;
                }
            }
        }
        let l = self.wheelbase_m;
        LoadCase {
            fz,
            fx_max,
            fy: [
                ((st.lateral_moment[0] + md) / l).max(0.0),
                ((st.lateral_moment[1] - md) / l).max(0.0),
            ],
            diff_moment_nm: md,
            fx_total_n: st.meff_kg * ax + st.resistance_n,
        }
    }

    /// Lateral peaks `D` [N] of axle `i`'s two tyres at loads `fz`, each
    /// scaled by its derate `k`: the `d` of the curves
    /// [`VehicleModel::axles`] builds, scaled as [`AxleCurves::scaled`]
    /// scales them (0 for an absent curve), without their slopes.
    #[inline]
    pub fn lateral_peaks(&self, st: &Stage, i: usize, fz: [f64; 2], k: [f64; 2]) -> [f64; 2] {
        let t = self.tyre(Axle::from_index(i));
        let grip = st.grip;
        let peak = |j: usize| {
            if fz[j] <= 0.0 || grip <= 0.0 || k[j] <= 0.0 {
                return 0.0;
            }
            let d = t.fy_max_with(fz[j], st.camber_factor[i][j].0).max(1e-9) * grip;
            d * k[j]
        };
        [peak(0), peak(1)]
    }

    /// Axle `i`'s pure lateral curves at loads `fz` (as in [`VehicleModel::axles`]).
    #[inline]
    pub fn pure_curves(&self, st: &Stage, i: usize, fz: [f64; 2]) -> AxleCurves {
        let t = self.tyre(Axle::from_index(i));
        let cf = st.camber_factor[i];
        AxleCurves([
            LateralCurve::with_camber_factor(t, fz[0], cf[0].0, st.grip),
            LateralCurve::with_camber_factor(t, fz[1], cf[1].0, st.grip),
        ])
    }

    /// Each tyre's longitudinal peak [N] at road acceleration `ax`,
    /// `[front, rear][inner, outer]` (the loads of [`VehicleModel::axles`]
    /// without the lateral curves).
    #[inline]
    pub fn fx_max_at(&self, st: &Stage, ax: f64) -> [[f64; 2]; 2] {
        let (fzf, fzr) = self.split_loads(self.axle_loads_at(st.axle_load0, ax), st.transfer);
        let peak = |t: &Tyre, fz: [f64; 2], cf: [(f64, f64); 2]| {
            [
                t.fx_max_with(fz[0], cf[0].1) * st.grip,
                t.fx_max_with(fz[1], cf[1].1) * st.grip,
            ]
        };
        [
            peak(&self.tyre_front, fzf, st.camber_factor[0]),
            peak(&self.tyre_rear, fzr, st.camber_factor[1]),
        ]
    }

    /// Each axle's longitudinal force [N] and the differential locking of
    /// a driven axle (`None` for braking or an undriven axle).
    ///
    /// Drive goes to the axles by the layout's torque split. Braking goes by
    /// the fixed bias or, without one, ideally: in proportion to the
    /// longitudinal force each axle can still give while carrying its
    /// lateral demand ([`longitudinal_available`]), so that at the limit
    /// both axles reach their combined limit together (the distribution
    /// that maximises the deceleration).
    pub fn split(&self, ax: &Axles, cap_pure: &[Capacity; 2]) -> ([f64; 2], [Option<f64>; 2]) {
        let f = ax.fx_total_n;
        if f >= 0.0 {
            let share = self.drive_front_share;
            return (
                [f * share, f * (1.0 - share)],
                [
                    (share > 0.0).then_some(self.locking),
                    (share < 1.0).then_some(self.locking),
                ],
            );
        }
        let bias = match self.brake_bias_front {
            Some(b) => b,
            None => {
                let avail = |i: usize| {
                    longitudinal_available(
                        ax.fy[i],
                        cap_pure[i].force_n,
                        ax.axle[i].fx_max_sum(),
                        self.tyre(Axle::from_index(i)).ellipse_n,
                    )
                    .max(0.0)
                };
                let (af, ar) = (avail(0), avail(1));
                let (cf, cr) = (ax.axle[0].fx_max_sum(), ax.axle[1].fx_max_sum());
                if af + ar > 0.0 {
                    af / (af + ar)
                } else if cf + cr > 0.0 {
                    cf / (cf + cr)
                } else {
                    0.5
                }
            }
        };
        ([f * bias, f * (1.0 - bias)], [None, None])
    }

    /// Split an axle's longitudinal force between its tyres: brakes and a
    /// locked differential share it by tyre capacity (both tyres at the
    /// same utilisation); an open differential gives both tyres the same
    /// force (the inner one limits); a limited-slip one blends the two by
    /// its locking coefficient.
    #[inline]
    pub fn tyre_forces(fx_axle: f64, fx_max: [f64; 2], lock: Option<f64>) -> [f64; 2] {
        let total = fx_max[0] + fx_max[1];
        let by_capacity = if total > 0.0 {
            [fx_axle * fx_max[0] / total, fx_axle * fx_max[1] / total]
        } else {
            [fx_axle / 2.0; 2]
        };
        match lock {
            Some(lock) => {
                let equal = fx_axle / 2.0;
                [
                    equal + lock * (by_capacity[0] - equal),
                    equal + lock * (by_capacity[1] - equal),
                ]
            }
            None => by_capacity,
        }
    }

    /// One axle's state: its tyres' longitudinal forces, their
    /// friction-ellipse derates `(1 - |Fx/Fx_max|^n)^(1/n)` and the
    /// capacity of the derated curves (the pure capacity scaled by the
    /// derate when both tyres are equally used).
    #[allow(clippy::too_many_arguments)]
    // Always inlined into `state_from`: out of line, each of its two
    // calls built the state on the stack and copied it into the point.
    #[inline(always)]
    fn axle_state(
        &self,
        t: &Tyre,
        load: &AxleLoad,
        cam: [f64; 2],
        fx_axle: f64,
        lock: Option<f64>,
        fy: f64,
        pure: Capacity,
    ) -> AxleState {
        let fx = Self::tyre_forces(fx_axle, load.fx_max, lock);
        let mut ok = true;
        let mut derate = [1.0; 2];
        for i in 0..2 {
            if fx[i].abs() > load.fx_max[i] * (1.0 + 1e-9) && fx[i].abs() > 1e-6 {
                ok = false;
                derate[i] = 0.0;
            } else {
                derate[i] = t.ellipse_derate(fx[i], load.fx_max[i]);
            }
        }
        let curves = load.pure.scaled(derate);
        let cap =
            if (derate[0] - derate[1]).abs() < 1e-12 || load.pure.0.iter().any(Option::is_none) {
                // A derate scales a curve about the origin and leaves its peak
                // slip angle where it is.
                let k = match load.pure.0 {
                    [Some(_), None] => derate[0],
                    [None, Some(_)] => derate[1],
                    _ => derate[0],
                };
                Capacity {
                    force_n: k * pure.force_n,
                    alpha_rad: pure.alpha_rad,
                    curvature: k * pure.curvature,
                }
            } else {
                curves.capacity_from(Some(pure.alpha_rad))
            };
        AxleState {
            fz: load.fz,
            camber_deg: cam,
            fx,
            fx_max: load.fx_max,
            derate,
            fy_demand: fy,
            fy_capacity: cap.force_n,
            alpha_at_capacity_rad: cap.alpha_rad,
            capacity_curvature: cap.curvature,
            fy_capacity_pure: pure.force_n,
            longitudinal_ok: ok,
            curves,
        }
    }

    /// Evaluate the model at speed `v`, net road acceleration `ax` and path
    /// lateral acceleration `ay` (signed) under `cond`: loads, longitudinal
    /// split (see [`VehicleModel::split`]), each tyre's derate and each
    /// axle's demand and capacity. Tyre force needed:
    /// `F = m (1 + f_gear) ax + R(v)`.
    pub fn evaluate(&self, v: f64, ax: f64, ay: f64, cond: &Conditions) -> PointState {
        self.evaluate_hinted(v, ax, ay, cond, &mut Hints::default())
    }

    /// [`VehicleModel::evaluate`] with the capacity searches started from
    /// (and updating) `hints`.
    pub fn evaluate_hinted(
        &self,
        v: f64,
        ax: f64,
        ay: f64,
        cond: &Conditions,
        hints: &mut Hints,
    ) -> PointState {
        self.evaluate_staged(&self.stage(v, ay, cond), ax, hints)
    }

    /// [`VehicleModel::evaluate_hinted`] at a built stage.
    pub fn evaluate_staged(&self, st: &Stage, ax: f64, hints: &mut Hints) -> PointState {
        let axles = self.axles(st, ax);
        let pure = [
            hints.capacity(0, &axles.axle[0].pure),
            hints.capacity(1, &axles.axle[1].pure),
        ];
        self.state_from(st, &axles, &pure)
    }

    /// The full operating point from the stages and the pure capacities.
    pub fn state_from(&self, st: &Stage, axles: &Axles, pure: &[Capacity; 2]) -> PointState {
        let (fx, lock) = self.split(axles, pure);
        PointState {
            front: self.axle_state(
                &self.tyre_front,
                &axles.axle[0],
                st.camber_deg[0],
                fx[0],
                lock[0],
                axles.fy[0],
                pure[0],
            ),
            rear: self.axle_state(
                &self.tyre_rear,
                &axles.axle[1],
                st.camber_deg[1],
                fx[1],
                lock[1],
                axles.fy[1],
                pure[1],
            ),
            roll_deg: st.roll_deg,
            fx_total_n: axles.fx_total_n,
            resistance_n: st.resistance_n,
            diff_moment_nm: axles.diff_moment_nm,
        }
    }

    /// Axle slip angles and road-wheel steer at an evaluated point:
    /// each axle's slip angle is where its two tyres together give the
    /// axle's lateral force; `delta = L kappa + alpha_f - alpha_r`.
    pub fn balance(&self, st: &PointState, cond: &Conditions, ay: f64) -> Balance {
        self.balance_hinted(st, cond, ay, &mut Hints::default())
    }

    /// [`VehicleModel::balance`] with each axle's slip solve started from
    /// (and updating) the slip angles in `hints`.
    pub fn balance_hinted(
        &self,
        st: &PointState,
        cond: &Conditions,
        ay: f64,
        hints: &mut Hints,
    ) -> Balance {
        let sign = if ay >= 0.0 { 1.0 } else { -1.0 };
        let af =
            st.front
                .curves
                .slip_warm(st.front.fy_demand, &st.front.capacity(), &mut hints.slip[0]);
        let ar =
            st.rear
                .curves
                .slip_warm(st.rear.fy_demand, &st.rear.capacity(), &mut hints.slip[1]);
        Balance {
            alpha_f_rad: sign * af,
            alpha_r_rad: sign * ar,
            steer_rad: self.wheelbase_m * cond.curvature_per_m + sign * (af - ar),
            alpha_f_peak_rad: st.front.alpha_at_capacity_rad,
            alpha_r_peak_rad: st.rear.alpha_at_capacity_rad,
        }
    }

    /// Tyre loads in the order FL, FR, RL, RR for a turn of sign `ay`.
    pub fn wheel_loads(st: &PointState, ay: f64) -> [f64; 4] {
        if ay >= 0.0 {
            [st.front.fz[0], st.front.fz[1], st.rear.fz[0], st.rear.fz[1]]
        } else {
            [st.front.fz[1], st.front.fz[0], st.rear.fz[1], st.rear.fz[0]]
        }
    }

    /// Road acceleration at full throttle from the engine alone:
    /// `(F_drive(v) - R(v)) / m_eff`.
    pub fn max_accel_power(&self, v: f64, cond: &Conditions) -> f64 {
        let d = self.drive(v);
        (d.force_n - self.resistance_n(v, cond)) / self.effective_mass_in(&d)
    }

    /// Top speed [m/s]: the highest speed at which full-throttle thrust still
    /// beats the resistance, within the gearing's limit.
    pub fn top_speed_mps(&self, cond: &Conditions) -> f64 {
        let vmax = self.gearing_top_speed_mps;
        let n = 400;
        let mut last_ok = 0.0;
        for i in 1..=n {
            let v = vmax * i as f64 / n as f64;
            if self.max_accel_power(v, cond) > 0.0 {
                last_ok = v;
            } else {
                // Refine between last_ok and v.
                let (mut lo, mut hi) = (last_ok, v);
                for _ in 0..40 {
                    let mid = 0.5 * (lo + hi);
                    if self.max_accel_power(mid, cond) > 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                return lo;
            }
        }
        vmax
    }

    /// The friction envelope at `speed_mps` as a closed polygon of
    /// `(ax_mps2, ay_mps2)` points: the traction side (tyres and engine) from
    /// `-ay_max` to `+ay_max`, then the braking side back, on a flat road.
    pub fn gg_envelope(&self, speed_mps: f64, n: usize) -> Vec<(f64, f64)> {
        let cond = Conditions::flat(0.0);
        let v = speed_mps.max(0.5);
        let (ay_max, _) = self.max_lateral(v, &cond);
        let n = n.max(4);
        let power = self.max_accel_power(v, &cond);
        let levels: Vec<f64> = (0..=n)
            .map(|i| -ay_max + 2.0 * ay_max * i as f64 / n as f64)
            .collect();
        let mut pts = Vec::with_capacity(2 * n + 3);
        let mut hints = Hints::default();
        for &ay in &levels {
            let c = cond.with_curvature(ay / (v * v));
            pts.push((self.traction_edge(v, ay, &c, &mut hints).ax.min(power), ay));
        }
        for &ay in levels.iter().rev() {
            let c = cond.with_curvature(ay / (v * v));
            pts.push((self.braking_edge(v, ay, &c, &mut hints).ax, ay));
        }
        pts.push(pts[0]);
        pts
    }

    /// Slip angle at which each axle reaches its peak lateral force [deg],
    /// front and rear, at the operating point `(v, ax, ay)` on a flat road
    /// with path curvature `kappa`: the peak of the sum of its two tyres'
    /// curves with their own loads, cambers and friction-ellipse derates.
    pub fn peak_slip_angles_at_deg(
        &self,
        v: f64,
        ax: f64,
        ay: f64,
        curvature_per_m: f64,
    ) -> (f64, f64) {
        let st = self.evaluate(v, ax, ay, &Conditions::flat(curvature_per_m));
        (
            st.front.alpha_at_capacity_rad.to_degrees(),
            st.rear.alpha_at_capacity_rad.to_degrees(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::car::CarSpec;

    const CARS: [&str; 4] = ["gt3", "roadster", "formula-student", "single-seater"];

    /// The feasibility checks' load cases, with only some axles'
    /// longitudinal peaks, give the full load case's loads, lateral
    /// demand and differential moment to the bit, and the same peaks where
    /// they compute them (the differential's drag of an axle without them
    /// computes its own inner peak).
    #[test]
    fn partial_load_cases_match_the_full_one() {
        for name in CARS {
            let car = CarSpec::embedded(name).unwrap().build().unwrap();
            let m = VehicleModel::new(&car);
            for v in [5.0, 20.0, 45.0, 80.0] {
                for ay in [0.0, 6.0, 15.0, 30.0] {
                    let cond = Conditions::flat(ay / (v * v));
                    let st = m.stage(v, ay, &cond);
                    for ax in [-30.0, -5.0, 0.0, 3.0, 12.0] {
                        let full = m.load_case(&st, ax);
                        for peaks in [[false; 2], [true, false], [false, true]] {
                            let part = m.load_case_inlined(&st, ax, peaks);
                            assert_eq!(part.fz, full.fz, "{name} v {v} ay {ay} ax {ax}");
                            assert_eq!(part.fy, full.fy, "{name} v {v} ay {ay} ax {ax}");
                            assert_eq!(part.diff_moment_nm, full.diff_moment_nm);
                            assert_eq!(part.fx_total_n, full.fx_total_n);
                            for (i, &wanted) in peaks.iter().enumerate() {
                                let want = if wanted { full.fx_max[i] } else { [0.0; 2] };
                                assert_eq!(part.fx_max[i], want, "{name} axle {i}");
                            }
                        }
                    }
                }
            }
        }
    }

    /// The model's drive state through its stored gear constants is the
    /// powertrain's own in every gear, and the best gear's is the full
    /// search's at the gear table's speeds.
    #[test]
    fn stored_gears_give_the_powertrains_drive() {
        for name in CARS {
            let car = CarSpec::embedded(name).unwrap().build().unwrap();
            let m = VehicleModel::new(&car);
            let p = &car.powertrain;
            let r = m.tyre_radius_m;
            for (i, g) in m.gears.iter().enumerate() {
                for k in 0..200 {
                    let v = k as f64 * 0.37;
                    let want = p.drive_in_gear((i + 1) as u8, v, r);
                    assert_eq!(
                        p.drive_through(g, v, r),
                        want,
                        "{name} gear {} v {v}",
                        i + 1
                    );
                }
            }
            for k in 0..m.gear_table.len() {
                let v = k as f64 * GEAR_TABLE_STEP_MPS;
                assert_eq!(m.drive(v), p.drive(v, r), "{name} v {v}");
            }
        }
    }

    /// The gear table as it was first built: [`Powertrain::drive`]'s full
    /// search at every table speed.
    fn gear_table_by_search(p: &Powertrain, r: f64, step: f64, n: usize) -> Vec<u8> {
        (0..n).map(|i| p.drive(i as f64 * step, r).gear).collect()
    }

    /// Every car file shipped in `cars/` and every embedded car.
    fn shipped_cars() -> Vec<(String, Car)> {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cars");
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .expect("cars/ exists")
            .map(|e| e.expect("dir entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        files.sort();
        let mut cars: Vec<(String, Car)> = files
            .iter()
            .map(|f| {
                let text = std::fs::read_to_string(f).expect("car file reads");
                let name = f.display().to_string();
                let car = CarSpec::from_str(&name, &text).unwrap().build().unwrap();
                (name, car)
            })
            .collect();
        assert!(cars.len() >= 5, "expected the shipped cars in {dir:?}");
        for (n, _) in crate::car::EMBEDDED_CARS {
            cars.push((
                n.to_string(),
                CarSpec::embedded(n).unwrap().build().unwrap(),
            ));
        }
        cars
    }

    /// Gearings the shipped cars do not have: ties between gears, a torque
    /// dip that makes a lower gear win again above a higher one, a curve of
    /// one point and of many, no thrust at all, no rotating-mass factors,
    /// a shift rpm inside the curve, other final drives and tyre radii.
    fn edited_gearings(p: &Powertrain, r: f64) -> Vec<(String, Powertrain, f64)> {
        let mut out = vec![("as shipped".to_string(), p.clone(), r)];
        let mut edit = |what: &str, f: &dyn Fn(&mut Powertrain), r: f64| {
            let mut q = p.clone();
            f(&mut q);
            out.push((what.to_string(), q, r));
        };
        edit("final drive x0.8", &|q| q.final_drive *= 0.8, r);
        edit("final drive x1.3", &|q| q.final_drive *= 1.3, r);
        edit("radius x1.1", &|_| {}, r * 1.1);
        edit("no mass factors", &|q| q.rotating_mass_factor.clear(), r);
        edit(
            "mass factors reversed",
            &|q| q.rotating_mass_factor.reverse(),
            r,
        );
        edit(
            "heavy first gears",
            &|q| {
                for (i, f) in q.rotating_mass_factor.iter_mut().enumerate() {
                    *f = 1.5 / (i + 1) as f64;
                }
            },
            r,
        );
        edit(
            "torque dip",
            &|q| {
                let c = &mut q.torque_curve_rpm_nm;
                let mid = c.len() / 2;
                c[mid][1] *= 0.3;
            },
            r,
        );
        edit("one-point curve", &|q| q.torque_curve_rpm_nm.truncate(1), r);
        edit(
            "flat curve (ties without mass factors)",
            &|q| {
                for pt in q.torque_curve_rpm_nm.iter_mut() {
                    pt[1] = 300.0;
                }
                q.rotating_mass_factor.clear();
            },
            r,
        );
        edit("no thrust", &|q| q.efficiency = 0.0, r);
        edit(
            "two equal gears",
            &|q| {
                q.gear_ratios[1] = q.gear_ratios[0];
                q.rotating_mass_factor.clear();
            },
            r,
        );
        edit(
            "shift inside the curve",
            &|q| {
                let c = &q.torque_curve_rpm_nm;
                q.shift_rpm = 0.5 * (c[0][0] + c[c.len() - 1][0]);
            },
            r,
        );
        edit(
            "many-point wavy curve",
            &|q| {
                let (lo, hi) = (q.torque_curve_rpm_nm[0][0], q.shift_rpm + 500.0);
                let mut x: u64 = 12345;
                q.torque_curve_rpm_nm = (0..40)
                    .map(|i| {
                        x = x
                            .wrapping_mul(6364136223846793005)
                            .wrapping_add(1442695040888963407);
                        let t = 100.0 + (x >> 40) as f64 / (1u64 << 24) as f64 * 400.0;
                        [lo + (hi - lo) * i as f64 / 39.0, t]
                    })
                    .collect();
            },
            r,
        );
        out
    }

    /// The car's model's gear table is the search per entry.
    fn assert_gear_table_is_the_search(car: &Car, what: &str) {
        let m = VehicleModel::new(car);
        let (p, r) = (&car.powertrain, car.tyre_rear.radius_m);
        assert_eq!(
            m.gear_table,
            gear_table_by_search(p, r, GEAR_TABLE_STEP_MPS, m.gear_table.len()),
            "{what}"
        );
    }

    /// The gear table from [`Powertrain::best_gears`]' sweep is the one
    /// the full search per entry built, entry for entry, on every shipped
    /// car and on edited gearings, and the sweep agrees with the search at
    /// steps other than the table's too.
    #[test]
    fn gear_table_sweep_is_the_full_search() {
        let mut tables = 0;
        for (name, car) in shipped_cars() {
            assert_gear_table_is_the_search(&car, &name);
            let (p, r) = (&car.powertrain, car.tyre_rear.radius_m);
            for (what, q, r) in edited_gearings(p, r) {
                let n = (q.max_speed_mps(r) / GEAR_TABLE_STEP_MPS).ceil() as usize + 2;
                let table = gear_table(&q, r);
                assert_eq!(table.len(), n, "{name}, {what}");
                assert_eq!(
                    table,
                    gear_table_by_search(&q, r, GEAR_TABLE_STEP_MPS, n),
                    "{name}, {what}"
                );
                for step in [0.1, 0.37, 2.0] {
                    let n = (q.max_speed_mps(r) / step).ceil() as usize + 2;
                    assert_eq!(
                        q.best_gears(step, n, r),
                        gear_table_by_search(&q, r, step, n),
                        "{name}, {what}, step {step}"
                    );
                }
                tables += 1;
            }
        }
        assert!(tables >= 9 * 14, "{tables} gearings compared");
    }

    /// A model built like another car's is the model built afresh, field
    /// for field: with the gear table copied when only the setup differs,
    /// and rebuilt when the gearing differs (where a copied table would
    /// be wrong).
    #[test]
    fn model_built_like_another_is_the_fresh_model() {
        let edits: &[(&str, &str, bool)] = &[
            ("setup.camber_front_deg", "-2.0", true),
            ("powertrain.lsd_locking", "0.8", true),
            ("powertrain.final_drive", "4.4", false),
            ("tyre.rear.radius_m", "0.36", false),
            ("powertrain.shift_rpm", "7000.0", false),
        ];
        for name in CARS {
            let like = VehicleModel::new(&CarSpec::embedded(name).unwrap().build().unwrap());
            for &(key, value, same_table) in edits {
                let mut spec = CarSpec::embedded(name).unwrap();
                spec.set(key, crate::car::parse_value(value)).unwrap();
                let car = spec.build().unwrap();
                let fresh = VehicleModel::new(&car);
                assert_eq!(
                    fresh.gear_table == like.gear_table,
                    same_table,
                    "{name} {key}: the edit should {}change the table",
                    if same_table { "not " } else { "" }
                );
                let built = VehicleModel::new_like(&car, &like);
                assert_eq!(format!("{built:?}"), format!("{fresh:?}"), "{name} {key}");
            }
        }
    }

    /// Gearings edited through the car file (and so validated) give the
    /// full search's table in the model.
    #[test]
    fn edited_car_files_keep_the_gear_table() {
        let edits: &[&[(&str, &str)]] = &[
            &[("powertrain.final_drive", "4.4")],
            &[
                ("powertrain.gear_ratios", "[3.2, 2.1, 1.5, 1.1]"),
                ("powertrain.rotating_mass_factor", "[0.1, 0.05, 0.03, 0.02]"),
            ],
            &[
                ("powertrain.gear_ratios", "[2.9, 1.6]"),
                ("powertrain.rotating_mass_factor", "[0.5, 0.01]"),
            ],
            &[(
                "powertrain.torque_curve_rpm_nm",
                "[[2000.0, 500.0], [4000.0, 150.0], [6500.0, 480.0], [9000.0, 100.0]]",
            )],
            &[("powertrain.shift_rpm", "5000.0")],
            &[("tyre.rear.radius_m", "0.36")],
        ];
        for name in CARS {
            for set in edits {
                let mut spec = CarSpec::embedded(name).unwrap();
                for (k, v) in *set {
                    spec.set(k, crate::car::parse_value(v)).unwrap();
                }
                let car = spec.build().unwrap();
                assert_gear_table_is_the_search(&car, &format!("{name} {set:?}"));
            }
        }
    }
}
