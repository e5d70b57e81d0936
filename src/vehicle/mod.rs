//! The vehicle model: wheel loads, axle balance and slip angles, and the
//! g-g-V envelope, all from the [`Car`](crate::car::Car) parameters.
pub mod steady;
