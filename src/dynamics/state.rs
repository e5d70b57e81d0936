//! The integrated state and the fixed-step fourth-order Runge-Kutta step.

/// Everything integrated in time. The single-track model leaves the wheel
/// spins alone (their derivatives are zero).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State {
    /// Body-axis velocities of the CG [m/s] and yaw rate [rad/s].
    pub vx: f64,
    pub vy: f64,
    pub r: f64,
    /// Position of the CG on the ground [m] and heading [rad].
    pub x: f64,
    pub y: f64,
    pub psi: f64,
    /// Wheel spins [rad/s], FL FR RL RR.
    pub omega: [f64; 4],
    /// The accelerations the loads follow (lagged by the roll and pitch
    /// time constants) [m/s^2].
    pub ax_f: f64,
    pub ay_f: f64,
    /// Integral of the speed error of the speed-holding driver [m].
    pub speed_int: f64,
    /// The path-following driver's road-wheel steer [rad].
    pub steer_d: f64,
    /// The linear reference car: lateral velocity, yaw rate, position, heading.
    pub ref_vy: f64,
    pub ref_r: f64,
    pub ref_x: f64,
    pub ref_y: f64,
    pub ref_psi: f64,
}

impl State {
    /// `self + h k`, field by field.
    #[inline]
    pub fn axpy(&self, k: &State, h: f64) -> State {
        let mut omega = self.omega;
        for (w, dw) in omega.iter_mut().zip(k.omega) {
            *w += h * dw;
        }
        State {
            vx: self.vx + h * k.vx,
            vy: self.vy + h * k.vy,
            r: self.r + h * k.r,
            x: self.x + h * k.x,
            y: self.y + h * k.y,
            psi: self.psi + h * k.psi,
            omega,
            ax_f: self.ax_f + h * k.ax_f,
            ay_f: self.ay_f + h * k.ay_f,
            speed_int: self.speed_int + h * k.speed_int,
            steer_d: self.steer_d + h * k.steer_d,
            ref_vy: self.ref_vy + h * k.ref_vy,
            ref_r: self.ref_r + h * k.ref_r,
            ref_x: self.ref_x + h * k.ref_x,
            ref_y: self.ref_y + h * k.ref_y,
            ref_psi: self.ref_psi + h * k.ref_psi,
        }
    }

    /// Whether every field is finite: `x * 0` is 0 for a finite `x` and
    /// NaN for an infinite or NaN one, and NaN survives the sum.
    pub fn is_finite(&self) -> bool {
        let zero: f64 = [
            self.vx,
            self.vy,
            self.r,
            self.x,
            self.y,
            self.psi,
            self.ax_f,
            self.ay_f,
            self.speed_int,
            self.steer_d,
            self.ref_vy,
            self.ref_r,
            self.ref_x,
            self.ref_y,
            self.ref_psi,
        ]
        .iter()
        .chain(self.omega.iter())
        .map(|x| x * 0.0)
        .sum();
        zero == 0.0
    }

    /// Sideslip angle of the CG [rad]: `beta = atan(v_y / v_x)`.
    ///
    /// With the denominator positive, `atan2(y, x) = atan(y/x)`; below
    /// 7 deg by the series of [`super::two_track::atan`] (within a few ulps
    /// of the library's, tested there), a dozen operations.
    #[inline]
    pub fn beta(&self) -> f64 {
        super::two_track::atan(self.vy / self.vx.abs().max(1e-6))
    }

    pub fn speed(&self) -> f64 {
        self.vx.hypot(self.vy)
    }
}

/// One classical fourth-order Runge-Kutta step of `dx/dt = f(t, x)` from
/// `(t, x)` with step `h`, given `k1 = f(t, x)` already evaluated (the
/// caller records the outputs of that first evaluation):
///
/// `x+ = x + h/6 (k1 + 2 k2 + 2 k3 + k4)`, `k2 = f(t + h/2, x + h/2 k1)`,
/// `k3 = f(t + h/2, x + h/2 k2)`, `k4 = f(t + h, x + h k3)`
/// (Hairer, Norsett & Wanner, *Solving ODEs I*, sec. II.1).
///
/// The default step is 1 ms: the body modes are 1-3 Hz and the
/// fastest mode, the wheel spin relative to the road (`lambda = C_x R^2 /
/// (I_w v)`, several hundred per second at road speeds), stays inside
/// RK4's stability interval (`h lambda < 2.78`); where it would not, the
/// caller subdivides the step (see `simulate`). The global error falls as
/// `h^4` (`tests/dynamics.rs` checks the order).
#[inline]
pub fn rk4_step(
    t: f64,
    x: &State,
    k1: &State,
    h: f64,
    mut f: impl FnMut(f64, &State) -> State,
) -> State {
    let k2 = f(t + 0.5 * h, &x.axpy(k1, 0.5 * h));
    let k3 = f(t + 0.5 * h, &x.axpy(&k2, 0.5 * h));
    let k4 = f(t + h, &x.axpy(&k3, h));
    let mut sum = k1.axpy(&k2, 2.0);
    sum = sum.axpy(&k3, 2.0);
    sum = sum.axpy(&k4, 1.0);
    x.axpy(&sum, h / 6.0)
}

/// One step of the second-order implicit-explicit Adams scheme CNAB2
/// (Ascher, Ruuth & Wetton, *Implicit-explicit methods for time-dependent
/// PDEs*, SIAM J. Numer. Anal. 32, 1995): one new model evaluation per
/// step. Each wheel spin's derivative is split as `f = (f - L w) + L w`
/// with `L = -lambda` its linearised tyre stiffness through the wheel
/// (`lambda = C_x R^2/(I_w |u|)`, [`super::two_track::wheel_rates`]); the
/// first part is advanced by Adams-Bashforth 2, the second by the
/// trapezoidal rule:
///
/// `x+ = x + h (3/2 f - 1/2 f_prev)` for every state but the wheel spins,
/// `w+ = w + (h (3/2 f_w - 1/2 f_w,prev) + (h lambda/2)(w - w_prev)) / (1 + h lambda/2)`.
///
/// The splitting is exact for any `lambda`, so the scheme is second order
/// whatever the stiffness estimate; the estimate only decides stability:
/// the wheel-spin mode (hundreds per second) is damped at any step, and the
/// explicit part only sees the body (1-3 Hz), the load lags (>= 5 ms) and
/// the driver, far inside Adams-Bashforth 2's interval `h |mu| < 1`. A
/// limited-slip clutch couples the two wheels of an axle; the caller falls
/// back to RK4 where that coupling is fast for `h`. `f_prev` is the
/// derivative at the previous step (one `h` earlier, with the same inputs
/// regime) and `omega_prev` the wheel spins there.
#[inline]
pub fn cnab2_step(
    x: &State,
    f: &State,
    f_prev: &State,
    omega_prev: &[f64; 4],
    lambda: &[f64; 4],
    h: f64,
) -> State {
    let mut y = x.axpy(f, 1.5 * h).axpy(f_prev, -0.5 * h);
    for i in 0..4 {
        let a = 0.5 * h * lambda[i];
        let ab = 1.5 * f.omega[i] - 0.5 * f_prev.omega[i];
        y.omega[i] = x.omega[i] + (h * ab + a * (x.omega[i] - omega_prev[i])) / (1.0 + a);
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `w' = -lambda (w - g(t))` with a slow forcing `g`: CNAB2 stays
    /// stable far beyond Adams-Bashforth's limit and converges at second
    /// order.
    #[test]
    fn cnab2_is_stable_on_a_stiff_wheel_and_second_order() {
        let solve = |h: f64, lambda: f64| {
            let g = |t: f64| (3.0 * t).sin();
            let f = |t: f64, w: f64| {
                let mut d = State::default();
                d.omega[0] = -lambda * (w - g(t));
                d.x = (2.0 * t).cos();
                d
            };
            let exact_start = |t: f64| {
                // The slow manifold plus nothing: start on the exact solution
                // of the linear ODE from w(0) = 0 is awkward; use RK4 at h/64.
                let mut s = State::default();
                let n = (t / (h / 64.0)).round() as usize;
                let hs = h / 64.0;
                for k in 0..n {
                    let tk = k as f64 * hs;
                    let k1 = f(tk, s.omega[0]);
                    s = rk4_step(tk, &s, &k1, hs, |t, x| f(t, x.omega[0]));
                }
                s
            };
            let mut prev = State::default();
            let mut f_prev = f(0.0, 0.0);
            let mut s = exact_start(h);
            let n = (1.0 / h).round() as usize;
            for k in 1..n {
                let t = k as f64 * h;
                let fk = f(t, s.omega[0]);
                let next = cnab2_step(&s, &fk, &f_prev, &prev.omega, &[lambda, 0.0, 0.0, 0.0], h);
                prev = s;
                f_prev = fk;
                s = next;
            }
            (s.omega[0], s.x)
        };
        // Reference: RK4 at a tiny step.
        let reference = |lambda: f64| {
            let h = 1e-5;
            let mut s = State::default();
            for k in 0..100_000 {
                let t = k as f64 * h;
                let f = |t: f64, x: &State| {
                    let mut d = State::default();
                    d.omega[0] = -lambda * (x.omega[0] - (3.0 * t).sin());
                    d.x = (2.0 * t).cos();
                    d
                };
                let k1 = f(t, &s);
                s = rk4_step(t, &s, &k1, h, f);
            }
            (s.omega[0], s.x)
        };
        for lambda in [300.0, 3000.0] {
            let (w0, x0) = reference(lambda);
            let err = |h: f64| {
                let (w, x) = solve(h, lambda);
                (w - w0).abs().max((x - x0).abs())
            };
            let (e2, e1) = (err(2e-3), err(1e-3));
            assert!(e1.is_finite() && e1 < 1e-5, "lambda {lambda}: {e1:e}");
            // h lambda = 3 and 6: Adams-Bashforth alone would diverge (|h lambda| < 1).
            assert!(e2 / e1 > 3.0, "lambda {lambda}: order, {e2:e} / {e1:e}");
        }
    }
}
