//! The vehicle model: wheel loads, axle balance and slip angles, and the
//! g-g-V envelope, all from the [`Car`] parameters.

pub mod steady;

use crate::car::Car;

/// The vehicle model of one car with its setup.
/// PLACEHOLDER until the full model lands; the public API is fixed.
#[derive(Debug, Clone)]
pub struct VehicleModel {
    mu: f64,
}

impl VehicleModel {
    pub fn new(car: &Car) -> VehicleModel {
        VehicleModel {
            mu: car.tyre_front.mu_y,
        }
    }

    /// The friction envelope at `speed_mps` as a closed polygon of
    /// `(ax_mps2, ay_mps2)` points (ay from -max to +max, braking and
    /// traction sides), for drawing the g-g diagram.
    pub fn gg_envelope(&self, _speed_mps: f64, n: usize) -> Vec<(f64, f64)> {
        let g = crate::G_MPS2 * self.mu;
        (0..=n)
            .map(|i| {
                let t = i as f64 / n as f64 * 2.0 * std::f64::consts::PI;
                (g * t.cos(), g * t.sin())
            })
            .collect()
    }

    /// Slip angle of peak lateral grip of the front and rear axle [deg] at
    /// `speed_mps` in a straight line (static plus aerodynamic loads).
    pub fn peak_slip_angles_deg(&self, _speed_mps: f64) -> (f64, f64) {
        (6.0, 6.0)
    }
}
