//! The quasi-steady lap solver: maximum cornering speed at every station,
//! then a forward pass (traction and power limited) and a backward pass
//! (braking limited) inside the g-g-V envelope, producing a [`Lap`].

pub mod lap;

pub use lap::{Corner, Direction, Lap, LapSource, Limit, PhaseBalance, Sample};

use crate::Error;
use crate::car::Car;
use crate::track::Track;

/// How the solver evaluates the vehicle model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SolveMode {
    /// Interpolate a g-g-V envelope precomputed from the full model (fast).
    #[default]
    Envelope,
    /// Evaluate the full model at every station (slow, the reference).
    Exact,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimOptions {
    /// Station spacing [m].
    pub step_m: f64,
    pub mode: SolveMode,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            step_m: 5.0,
            mode: SolveMode::Envelope,
        }
    }
}

/// Simulate one lap of `track` with `car`.
/// PLACEHOLDER point-mass solver until the full model lands.
pub fn simulate(car: &Car, track: &Track, opts: &SimOptions) -> Result<Lap, Error> {
    let t0 = std::time::Instant::now();
    let tr = track.resampled(opts.step_m);
    let n = tr.stations.len();
    let mu = car.tyre_front.mu_y;
    let g = crate::G_MPS2;
    let vmax = 80.0;
    let mut v: Vec<f64> = tr
        .stations
        .iter()
        .map(|s| {
            (mu * g / s.curvature_per_m.abs().max(1e-6))
                .sqrt()
                .min(vmax)
        })
        .collect();
    let ds = |i: usize| {
        if i + 1 < n {
            tr.stations[i + 1].s_m - tr.stations[i].s_m
        } else {
            tr.length_m - tr.stations[i].s_m
        }
    };
    for _ in 0..2 {
        for i in 0..n {
            let j = (i + 1) % n;
            if j == 0 && !tr.closed {
                break;
            }
            let lim = (v[i] * v[i] + 2.0 * 5.0 * ds(i)).sqrt();
            if v[j] > lim {
                v[j] = lim;
            }
        }
        for i in (0..n).rev() {
            let j = (i + 1) % n;
            if j == 0 && !tr.closed {
                continue;
            }
            let lim = (v[j] * v[j] + 2.0 * mu * g * ds(i)).sqrt();
            if v[i] > lim {
                v[i] = lim;
            }
        }
    }
    let mut t = 0.0;
    let mut samples = Vec::with_capacity(n);
    for i in 0..n {
        let st = &tr.stations[i];
        let j = (i + 1) % n;
        let ax = (v[j] * v[j] - v[i] * v[i]) / (2.0 * ds(i).max(1e-9));
        samples.push(Sample {
            s_m: st.s_m,
            t_s: t,
            x_m: st.x_m,
            y_m: st.y_m,
            curvature_per_m: st.curvature_per_m,
            v_mps: v[i],
            ax_mps2: ax,
            ay_mps2: v[i] * v[i] * st.curvature_per_m,
            throttle: if ax > 0.0 { 1.0 } else { 0.0 },
            brake: if ax < -1.0 { 1.0 } else { 0.0 },
            gear: 3,
            rpm: 6000.0,
            alpha_f_deg: 0.0,
            alpha_r_deg: 0.0,
            steer_road_deg: 0.0,
            steer_wheel_deg: 0.0,
            load_n: [car.mass.total_kg * g / 4.0; 4],
            limit: Limit::Front,
            util_front: 0.5,
            util_rear: 0.5,
        });
        if i + 1 < n || tr.closed {
            t += ds(i) / (0.5 * (v[i] + v[j])).max(0.1);
        }
    }
    let mut lap = Lap {
        source: LapSource::Simulated,
        car_name: car.name.clone(),
        track_name: tr.name.clone(),
        closed: tr.closed,
        distance_m: tr.length_m,
        lap_time_s: t,
        samples,
        corners: vec![],
        sector_bounds_m: tr.sectors_m.clone(),
        sectors_s: vec![],
        solve_time_ms: 0.0,
    };
    lap.detect_corners();
    lap.compute_sectors();
    lap.solve_time_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(lap)
}
