//! Tyre parameters and the tyre model: load-sensitive friction, load-dependent
//! stiffness, a Magic-Formula force curve and a friction ellipse for
//! combined slip, with camber and pressure acting through documented
//! coefficients.

/// Parameters of one tyre (front and rear may differ). Keys in `[tyre]`,
/// `[tyre.front]`, `[tyre.rear]`; see the README for units and defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct TyreParams {
    pub radius_m: f64,
    pub nominal_load_n: f64,
    pub mu_x: f64,
    pub mu_y: f64,
    pub load_sensitivity_per_n: f64,
    /// `C(Fz) = c0*Fz + c1*Fz^2` [N/rad].
    pub cornering_stiffness_per_rad: [f64; 2],
    /// `Cx(Fz) = c0*Fz + c1*Fz^2` [N per unit slip ratio].
    pub slip_stiffness: [f64; 2],
    /// Magic-Formula shape factor `C` (lateral).
    pub shape_factor: f64,
    /// Magic-Formula shape factor `C` for the longitudinal curve.
    pub shape_factor_x: f64,
    /// Magic-Formula curvature factor `E`.
    pub curvature_factor: f64,
    /// Friction-ellipse exponent `n` (2 = ellipse).
    pub ellipse_exponent: f64,
    pub rolling_resistance: f64,
    /// Tyre-to-road camber of peak lateral grip [deg] (negative = top in).
    pub optimum_camber_deg: f64,
    /// Fractional loss of lateral grip per deg^2 away from the optimum camber.
    pub camber_sensitivity_per_deg2: f64,
    /// Fractional loss of longitudinal grip per deg^2 of camber.
    pub camber_sensitivity_x_per_deg2: f64,
    /// Hot pressure of peak grip [bar].
    pub optimum_pressure_bar: f64,
    /// Fractional loss of grip per bar^2 away from the optimum pressure.
    pub pressure_sensitivity_per_bar2: f64,
    /// Fractional change of cornering and slip stiffness per bar above the optimum.
    pub pressure_stiffness_per_bar: f64,
}

/// The tyre as the vehicle model sees it at one operating condition (camber
/// and pressure already folded in): everything needed to evaluate forces at
/// any load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tyre {
    pub nominal_load_n: f64,
    pub mu_x: f64,
    pub mu_y: f64,
    pub load_sensitivity_per_n: f64,
    /// Load sensitivity of the longitudinal friction [1/N],
    /// `load_sensitivity_per_n * mu_x / mu_y` (see [`Tyre::mu_x_at`]),
    /// folded once instead of at every load case.
    pub load_sensitivity_x_per_n: f64,
    pub c_alpha: [f64; 2],
    pub c_kappa: [f64; 2],
    pub shape_y: f64,
    pub shape_x: f64,
    pub curvature: f64,
    pub ellipse_n: f64,
    /// Lateral grip scale from camber (1 at the optimum), applied per load
    /// case through [`Tyre::camber_factor_y`].
    pub camber_sens_y: f64,
    pub camber_opt_deg: f64,
    pub camber_sens_x: f64,
    /// `B x` at the lateral peak: depends on `C` and `E` only, so it is
    /// solved once (see [`magic_formula_peak_slip`]).
    pub peak_bx: f64,
}

impl TyreParams {
    /// Fold the pressure into a [`Tyre`] (camber depends on roll, so it is
    /// applied per load case).
    ///
    /// Pressure: grip scales by `1 - k_p*(p - p_opt)^2`, stiffness by
    /// `1 + k_s*(p - p_opt)` (a harder tyre is stiffer; Milliken, RCVD ch. 2,
    /// trend only: the coefficients are the user's).
    pub fn at_pressure(&self, pressure_bar: f64) -> Tyre {
        let dp = pressure_bar - self.optimum_pressure_bar;
        let grip = (1.0 - self.pressure_sensitivity_per_bar2 * dp * dp).max(0.05);
        let stiff = (1.0 + self.pressure_stiffness_per_bar * dp).max(0.05);
        let (mu_x, mu_y) = (self.mu_x * grip, self.mu_y * grip);
        let load_sensitivity_per_n = self.load_sensitivity_per_n * grip;
        Tyre {
            nominal_load_n: self.nominal_load_n,
            mu_x,
            mu_y,
            load_sensitivity_per_n,
            load_sensitivity_x_per_n: load_sensitivity_per_n * mu_x / mu_y,
            c_alpha: [
                self.cornering_stiffness_per_rad[0] * stiff,
                self.cornering_stiffness_per_rad[1] * stiff,
            ],
            c_kappa: [
                self.slip_stiffness[0] * stiff,
                self.slip_stiffness[1] * stiff,
            ],
            shape_y: self.shape_factor,
            shape_x: self.shape_factor_x,
            curvature: self.curvature_factor,
            ellipse_n: self.ellipse_exponent,
            camber_sens_y: self.camber_sensitivity_per_deg2,
            camber_opt_deg: self.optimum_camber_deg,
            camber_sens_x: self.camber_sensitivity_x_per_deg2,
            peak_bx: magic_formula_peak_slip(1.0, self.shape_factor, self.curvature_factor),
        }
    }
}

/// Magic Formula (Pacejka, *Tyre and Vehicle Dynamics*, eq. 4.49):
/// `F = D sin(C atan(Bx - E(Bx - atan Bx)))`.
#[inline]
pub fn magic_formula(x: f64, b: f64, c: f64, d: f64, e: f64) -> f64 {
    let bx = b * x;
    let inner = if e == 0.0 {
        bx
    } else {
        bx - e * (bx - bx.atan())
    };
    d * (c * inner.atan()).sin()
}

/// Slip at which the Magic Formula peaks. For `E = 0` it is
/// `tan(pi/(2C))/B`; for other `E` the peak condition
/// `Bx - E(Bx - atan Bx) = tan(pi/(2C))` is solved by Newton's method.
pub fn magic_formula_peak_slip(b: f64, c: f64, e: f64) -> f64 {
    let target = (std::f64::consts::PI / (2.0 * c)).tan();
    if e == 0.0 || c <= 1.0 {
        return target / b;
    }
    // phi(u) = u - E(u - atan u), u = Bx; phi'(u) = 1 - E + E/(1+u^2)
    let mut u = target;
    for _ in 0..30 {
        let f = u - e * (u - u.atan()) - target;
        let df = 1.0 - e + e / (1.0 + u * u);
        if df.abs() < 1e-9 {
            break;
        }
        let step = f / df;
        u -= step;
        if step.abs() < 1e-12 {
            break;
        }
    }
    u.max(1e-6) / b
}

/// `x.max(floor)` for a floor that is a number (never NaN), as one
/// `maxsd`: `f64::max` must also return `x` for a NaN floor, which costs a
/// NaN test and a blend (five instructions) at every one of the load
/// cases' friction and stiffness floors. The same value for every `x`
/// (a NaN `x` gives the floor) when the floor is not NaN and not zero;
/// the floors here are positive fractions of validated coefficients.
#[inline(always)]
fn floored(x: f64, floor: f64) -> f64 {
    if x > floor { x } else { floor }
}

impl Tyre {
    /// Load-sensitive friction `mu(Fz) = mu + s*(Fz - Fz0)`, floored at 10 % of `mu`
    /// so that an extreme load never gives negative grip.
    #[inline]
    pub fn mu_y_at(&self, fz: f64) -> f64 {
        floored(
            self.mu_y + self.load_sensitivity_per_n * (fz - self.nominal_load_n),
            0.1 * self.mu_y,
        )
    }

    /// As [`Tyre::mu_y_at`] for the longitudinal direction (same sensitivity,
    /// scaled by `mu_x/mu_y`: [`Tyre::load_sensitivity_x_per_n`]).
    #[inline]
    pub fn mu_x_at(&self, fz: f64) -> f64 {
        floored(
            self.mu_x + self.load_sensitivity_x_per_n * (fz - self.nominal_load_n),
            0.1 * self.mu_x,
        )
    }

    /// Cornering stiffness `C(Fz) = c0*Fz + c1*Fz^2` [N/rad], floored at 1 % of the linear term.
    #[inline]
    pub fn cornering_stiffness(&self, fz: f64) -> f64 {
        floored(
            self.c_alpha[0] * fz + self.c_alpha[1] * fz * fz,
            0.01 * self.c_alpha[0] * fz.max(1.0),
        )
    }

    /// Longitudinal slip stiffness `Cx(Fz) = c0*Fz + c1*Fz^2` [N/unit slip].
    #[inline]
    pub fn slip_stiffness(&self, fz: f64) -> f64 {
        floored(
            self.c_kappa[0] * fz + self.c_kappa[1] * fz * fz,
            0.01 * self.c_kappa[0] * fz.max(1.0),
        )
    }

    /// Camber factor on lateral grip: `1 - k*(gamma - gamma_opt)^2`, floored at 0.3.
    #[inline]
    pub fn camber_factor_y(&self, camber_deg: f64) -> f64 {
        let d = camber_deg - self.camber_opt_deg;
        (1.0 - self.camber_sens_y * d * d).max(0.3)
    }

    /// Camber factor on longitudinal grip: `1 - k_x*gamma^2`, floored at 0.3.
    #[inline]
    pub fn camber_factor_x(&self, camber_deg: f64) -> f64 {
        (1.0 - self.camber_sens_x * camber_deg * camber_deg).max(0.3)
    }

    /// Peak lateral force `Fy_max = mu_y(Fz)*Fz*camber_factor` [N].
    #[inline]
    pub fn fy_max(&self, fz: f64, camber_deg: f64) -> f64 {
        self.fy_max_with(fz, self.camber_factor_y(camber_deg))
    }

    /// [`Tyre::fy_max`] with the camber factor already evaluated.
    #[inline]
    pub fn fy_max_with(&self, fz: f64, camber_factor_y: f64) -> f64 {
        if fz <= 0.0 {
            return 0.0;
        }
        self.mu_y_at(fz) * fz * camber_factor_y
    }

    /// Peak longitudinal force `Fx_max = mu_x(Fz)*Fz*camber_factor_x` [N].
    #[inline]
    pub fn fx_max(&self, fz: f64, camber_deg: f64) -> f64 {
        self.fx_max_with(fz, self.camber_factor_x(camber_deg))
    }

    /// [`Tyre::fx_max`] with the camber factor already evaluated.
    #[inline]
    pub fn fx_max_with(&self, fz: f64, camber_factor_x: f64) -> f64 {
        if fz <= 0.0 {
            return 0.0;
        }
        self.mu_x_at(fz) * fz * camber_factor_x
    }

    /// Magic-Formula coefficients `(B, C, D, E)` of the lateral curve at load
    /// `fz`, with `D = Fy_max` scaled by `derate` (the friction-ellipse factor
    /// for the tyre's longitudinal force) and `B = C_alpha/(C*D)` so that the
    /// slope at zero slip is the cornering stiffness (scaled by the same
    /// derate: the curve shrinks about the origin).
    #[inline]
    pub fn lateral_coefficients(&self, fz: f64, camber_deg: f64) -> (f64, f64, f64, f64) {
        self.lateral_coefficients_with(fz, self.camber_factor_y(camber_deg))
    }

    /// [`Tyre::lateral_coefficients`] with the camber factor already evaluated.
    #[inline]
    pub fn lateral_coefficients_with(&self, fz: f64, camber_factor_y: f64) -> (f64, f64, f64, f64) {
        let d = self.fy_max_with(fz, camber_factor_y).max(1e-9);
        let b = self.cornering_stiffness(fz.max(1.0)) / (self.shape_y * d);
        (b, self.shape_y, d, self.curvature)
    }

    /// Lateral force [N] at slip angle `alpha_rad`, load `fz` and camber, with
    /// the peak derated by `derate` in [0, 1].
    #[inline]
    pub fn fy(&self, alpha_rad: f64, fz: f64, camber_deg: f64, derate: f64) -> f64 {
        if fz <= 0.0 {
            return 0.0;
        }
        let (b, c, d, e) = self.lateral_coefficients(fz, camber_deg);
        derate * magic_formula(alpha_rad, b, c, d, e)
    }

    /// Slip angle of peak lateral force [rad] at load `fz`.
    #[inline]
    pub fn peak_slip_angle(&self, fz: f64, camber_deg: f64) -> f64 {
        let (b, _, _, _) = self.lateral_coefficients(fz.max(1.0), camber_deg);
        self.peak_bx / b
    }

    /// Longitudinal force [N] at slip ratio `kappa`, for channels and tests.
    pub fn fx(&self, kappa: f64, fz: f64, camber_deg: f64) -> f64 {
        if fz <= 0.0 {
            return 0.0;
        }
        let d = self.fx_max(fz, camber_deg).max(1e-9);
        let b = self.slip_stiffness(fz.max(1.0)) / (self.shape_x * d);
        magic_formula(kappa, b, self.shape_x, d, self.curvature)
    }

    /// Friction-ellipse derate of the lateral peak for a longitudinal force
    /// `fx`: `Fy_avail/Fy_max = (1 - |Fx/Fx_max|^n)^(1/n)`; 0 when `fx` exceeds
    /// the longitudinal peak.
    #[inline]
    pub fn ellipse_derate(&self, fx: f64, fx_max: f64) -> f64 {
        if fx_max <= 0.0 {
            return if fx == 0.0 { 1.0 } else { 0.0 };
        }
        let u = (fx / fx_max).abs();
        if u >= 1.0 {
            return 0.0;
        }
        let n = self.ellipse_n;
        if n == 2.0 {
            (1.0 - u * u).sqrt()
        } else {
            (1.0 - u.powf(n)).powf(1.0 / n)
        }
    }
}

/// Why a tyre's data is not usable over the loads the car gives it
/// ([`TyreParams::check_load_range`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoadRangeFault {
    /// `C(Fz) = c0 Fz + c1 Fz^2` stops increasing at `load_n` (its maximum,
    /// `-c0/(2 c1)`), inside the range: above it more load would give less
    /// stiffness and, soon after, a negative one.
    StiffnessStopsIncreasing { load_n: f64 },
    /// The peak-grip slip angle at `load_n` is `peak_deg`, outside
    /// [`PEAK_SLIP_RANGE_DEG`].
    PeakSlip { load_n: f64, peak_deg: f64 },
}

/// Peak-grip slip angles a tyre may have anywhere in its load range [deg],
/// exclusive: published tyres of every class peak between about 3 deg
/// (stiff radial slicks) and 12 deg (road tyres at high load); outside
/// (2, 20) the data is a typo or a fit used far outside its loads.
pub const PEAK_SLIP_RANGE_DEG: (f64, f64) = (2.0, 20.0);

/// How many times the static wheel load a tyre's data must cover: the
/// outer tyre of a car at 1.5 g with load transfer and downforce reaches
/// about twice its static load, 2.5x leaves a margin.
pub const LOAD_RANGE_FACTOR: f64 = 2.5;

impl TyreParams {
    /// Check that the tyre's curves make sense from zero up to `max_load_n`
    /// (at its optimum pressure and camber): the cornering stiffness
    /// `C(Fz)` positive and increasing (so `dC/dFz = c0 + 2 c1 Fz > 0`,
    /// which with `C(0) = 0` also makes it positive), and the peak-grip slip
    /// angle `alpha* = x*/B` (`B = C(Fz)/(C_shape D)`, `x*` the Magic
    /// Formula's peak, Pacejka eq. 4.49) inside [`PEAK_SLIP_RANGE_DEG`] at
    /// 40 loads evenly spread over `(0, max_load_n]`.
    pub fn check_load_range(&self, max_load_n: f64) -> Result<(), LoadRangeFault> {
        let [c0, c1] = self.cornering_stiffness_per_rad;
        if c1 < 0.0 {
            let top = -c0 / (2.0 * c1);
            if top < max_load_n {
                return Err(LoadRangeFault::StiffnessStopsIncreasing { load_n: top });
            }
        }
        let t = self.at_pressure(self.optimum_pressure_bar);
        let n = 40;
        for i in 1..=n {
            let fz = max_load_n * i as f64 / n as f64;
            let peak_deg = t.peak_slip_angle(fz, self.optimum_camber_deg).to_degrees();
            let (lo, hi) = PEAK_SLIP_RANGE_DEG;
            if !(peak_deg > lo && peak_deg < hi) {
                return Err(LoadRangeFault::PeakSlip {
                    load_n: fz,
                    peak_deg,
                });
            }
        }
        Ok(())
    }
}
