//! Tyre forces in the time domain, from the car's tyre model
//! ([`crate::car::tyre::Tyre`]: load-sensitive friction, `C(F_z)`, the
//! Magic Formula and the friction ellipse).

use super::lanes::{Four, Lanes, Portable};
use crate::car::Tyre;
use crate::car::tyre::{magic_formula, magic_formula_peak_slip};

/// Forces of one tyre in its wheel axes [N] and its longitudinal peak.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TyreForce {
    pub fx: f64,
    pub fy: f64,
    pub fx_max: f64,
}

/// The forces of four tyres lane by lane (FL, FR, RL, RR) [N]: what
/// [`FourTyres::forces`] gives, each field one vector of four.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FourForces {
    pub fx: [f64; 4],
    pub fy: [f64; 4],
    pub fx_max: [f64; 4],
}

/// The normalised pure-slip curve of a Magic Formula,
/// `g(s) = F(s x_pk)/D = sin(C atan(u - E (u - atan u)))` with
/// `u = s (B x)_pk`: it depends on the shape `C` and curvature `E` only
/// (the load, camber and pressure move `D` and `x_pk`), so it is
/// tabulated once per axle from [`magic_formula`] and read by cubic
/// (Catmull-Rom) interpolation on `z = s/(1+s)`, which maps all slips
/// `s >= 0` into `[0, 1)`. With 1024 intervals the table agrees with the
/// formula to better than 1e-7 of `D` (tested), and saves the two
/// transcendental functions per curve and tyre that would otherwise
/// dominate the model's cost. Each interval keeps its cubic's four
/// coefficients (32 kB a curve; a run reads a few neighbouring
/// intervals, so the lines it touches stay in the first-level cache),
/// computed once from the four neighbouring values as the interpolation
/// would: the same numbers, three loads and a Horner step instead of
/// a dozen operations per read.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitCurve {
    /// Interval `i` (from `z = i/N` to `(i + 1)/N`): `[a, b, c, d]` of
    /// `((a t + b) t + c) t + d`, `t` in `[0, 1]`.
    coef: Box<[[f64; 4]; UNIT_CURVE_N]>,
}

/// Intervals of a [`UnitCurve`] table.
const UNIT_CURVE_N: usize = 1024;

impl UnitCurve {
    pub fn new(shape: f64, curvature: f64, peak_bx: f64) -> UnitCurve {
        let n = UNIT_CURVE_N as f64;
        let g = |z: f64| {
            let s = if z >= 1.0 { 1e15 } else { z / (1.0 - z) };
            magic_formula(s * peak_bx, 1.0, shape, 1.0, curvature)
        };
        // `g` at `z = (i - 1)/N`, `i = 0..=N+2` (one point of padding each side).
        let mut values: Vec<f64> = (0..=UNIT_CURVE_N + 1)
            .map(|i| g((i as f64 - 1.0) / n))
            .collect();
        // Beyond z = 1 (s = infinity) continue linearly.
        let last = values[UNIT_CURVE_N + 1];
        let prev = values[UNIT_CURVE_N];
        values.push(2.0 * last - prev);
        let mut coef = Box::new([[0.0; 4]; UNIT_CURVE_N]);
        for (i, c) in coef.iter_mut().enumerate() {
            let v = &values[i..i + 4];
            // Catmull-Rom through v[1] (at i) and v[2] (at i + 1).
            *c = [
                -0.5 * v[0] + 1.5 * v[1] - 1.5 * v[2] + 0.5 * v[3],
                v[0] - 2.5 * v[1] + 2.0 * v[2] - 0.5 * v[3],
                0.5 * (v[2] - v[0]),
                v[1],
            ];
        }
        UnitCurve { coef }
    }

    /// `g(s)` for `s >= 0`.
    #[inline]
    pub fn at(&self, s: f64) -> f64 {
        self.at_z(s / (1.0 + s))
    }

    /// `g` at `z = s/(1+s)` in `[0, 1]` (one division for all the curves
    /// read at the same slip).
    #[inline]
    pub fn at_z(&self, z: f64) -> f64 {
        let (i, t) = interval(z);
        let [a, b, c, d] = self.coef[i];
        ((a * t + b) * t + c) * t + d
    }
}

/// The interval of `z` in `[0, 1]` and the position `t` in it.
#[inline(always)]
fn interval(z: f64) -> (usize, f64) {
    let x = z * UNIT_CURVE_N as f64;
    // Through u32: one conversion instruction each way (usize's take
    // several on x86-64 without AVX-512); `z` is in [0, 1].
    let i = (x as u32).min(UNIT_CURVE_N as u32 - 1);
    (i as usize, x - f64::from(i))
}

/// An axle's longitudinal and lateral [`UnitCurve`]s interleaved, each
/// interval's eight coefficients in one 64-byte line: both curves are
/// read at the same `z`, so one interval look-up and one cache line serve
/// the two reads (the same coefficients and arithmetic as two `at_z`).
#[derive(Debug, Clone, PartialEq)]
pub struct CurvePair {
    coef: Box<[[f64; 8]; UNIT_CURVE_N]>,
}

impl CurvePair {
    pub fn new(long: &UnitCurve, lat: &UnitCurve) -> CurvePair {
        let mut coef = Box::new([[0.0; 8]; UNIT_CURVE_N]);
        for (i, c) in coef.iter_mut().enumerate() {
            c[..4].copy_from_slice(&long.coef[i]);
            c[4..].copy_from_slice(&lat.coef[i]);
        }
        CurvePair { coef }
    }

    /// `(long.at_z(z), lat.at_z(z))`.
    #[inline(always)]
    pub fn at_z(&self, z: f64) -> (f64, f64) {
        let (i, t) = interval(z);
        let [a, b, c, d, e, f, g, h] = self.coef[i];
        (((a * t + b) * t + c) * t + d, ((e * t + f) * t + g) * t + h)
    }
}

/// A tyre with its normalised longitudinal and lateral curves.
#[derive(Debug, Clone, PartialEq)]
pub struct TyreCurves {
    pub tyre: Tyre,
    /// `(B x)` at the peak of the longitudinal curve (the lateral one is `tyre.peak_bx`).
    pub peak_bx_long: f64,
    /// `(B x)_pk C` of each curve: the peak slip is this times `D` over the slope.
    k_long: f64,
    k_lat: f64,
    pub long: UnitCurve,
    pub lat: UnitCurve,
}

impl TyreCurves {
    pub fn new(tyre: &Tyre) -> TyreCurves {
        let peak_bx_long = magic_formula_peak_slip(1.0, tyre.shape_x, tyre.curvature);
        TyreCurves {
            tyre: *tyre,
            peak_bx_long,
            k_long: peak_bx_long * tyre.shape_x,
            k_lat: tyre.peak_bx * tyre.shape_y,
            long: UnitCurve::new(tyre.shape_x, tyre.curvature, peak_bx_long),
            lat: UnitCurve::new(tyre.shape_y, tyre.curvature, tyre.peak_bx),
        }
    }
}

/// Combined-slip forces of one tyre with slip ratio `kappa` and slip angle
/// `alpha` [rad] at load `fz` and camber, by normalised slip (the
/// "similarity" method, Pacejka, *Tyre and Vehicle Dynamics*, 3rd ed.,
/// sec. 4.3.2; Bakker, Nyborg & Pacejka 1987):
///
/// `s_x = kappa/kappa_pk`, `s_y = alpha/alpha_pk`,
/// `s = (|s_x|^n + |s_y|^n)^(1/n)` with the car's ellipse exponent `n`;
/// `F_x = (s_x/s) F_x0(s kappa_pk)`, `F_y = (s_y/s) F_y0(s alpha_pk)`,
///
/// where `F_x0`, `F_y0` are the car's pure-slip Magic-Formula curves (as
/// [`Tyre::fx`], [`Tyre::fy`]: peak `D = mu(F_z) F_z` times the camber
/// factor, slope at the origin `C(F_z)`), read through their
/// [`UnitCurve`]s, and `kappa_pk`, `alpha_pk` their peak slips. Pure slip
/// gives the pure curves exactly; combined, the resultant stays inside the
/// friction ellipse `|F_x/F_x,max|^n + |F_y/F_y,max|^n <= 1` and reaches it
/// at the peak; a locked wheel (`kappa = -1`) keeps little lateral force.
#[inline]
pub fn combined_mf(c: &TyreCurves, kappa: f64, alpha: f64, fz: f64, camber_deg: f64) -> TyreForce {
    if fz <= 0.0 {
        return TyreForce::default();
    }
    let t = &c.tyre;
    let fx_max = t.fx_max(fz, camber_deg);
    let dx = fx_max.max(1e-9);
    let dy = t.fy_max(fz, camber_deg).max(1e-9);
    let fz1 = fz.max(1.0);
    let (cx, cy) = (t.slip_stiffness(fz1), t.cornering_stiffness(fz1));
    // Peak slips x_pk = (B x)_pk / B with B = slope/(C D), so
    // s = x / x_pk = x slope / ((B x)_pk C D); one division for both.
    let (px, py) = (c.k_long * dx, c.k_lat * dy);
    let inv = 1.0 / (px * py);
    let sx = kappa * cx * py * inv;
    let sy = alpha * cy * px * inv;
    let s = if t.ellipse_n == 2.0 {
        (sx * sx + sy * sy).sqrt()
    } else {
        (sx.abs().powf(t.ellipse_n) + sy.abs().powf(t.ellipse_n)).powf(1.0 / t.ellipse_n)
    };
    if s < 1e-12 {
        // Both slips vanish: the slopes at the origin.
        return TyreForce {
            fx: cx * kappa,
            fy: cy * alpha,
            fx_max,
        };
    }
    // 1/s and z = s/(1+s) from one division.
    let q = 1.0 / (s * (1.0 + s));
    let inv_s = (1.0 + s) * q;
    let z = s * s * q;
    TyreForce {
        fx: dx * sx * inv_s * c.long.at_z(z),
        fy: dy * sy * inv_s * c.lat.at_z(z),
        fx_max,
    }
}

/// The four tyres of a car (FL, FR, RL, RR) laid out lane by lane, so
/// that [`FourTyres::forces`] evaluates [`combined_mf`] for all four at
/// once in straight-line code the compiler turns into vector instructions
/// (the divisions and square roots of the four tyres overlap instead of
/// waiting on each other). The laws are the car's own ([`Tyre::mu_y_at`],
/// [`Tyre::mu_x_at`], the camber factors, `C(F_z)`, [`Tyre::fx_max`],
/// [`Tyre::fy_max`]); `tests` checks the result against [`combined_mf`].
#[derive(Debug, Clone, PartialEq)]
pub struct FourTyres {
    mu_x: [f64; 4],
    mu_y: [f64; 4],
    sens_x: [f64; 4],
    sens_y: [f64; 4],
    fz0: [f64; 4],
    camber_opt: [f64; 4],
    camber_sens_y: [f64; 4],
    camber_sens_x: [f64; 4],
    c_alpha: [[f64; 4]; 2],
    c_kappa: [[f64; 4]; 2],
    /// The floors `0.1 mu` and `0.01 C_1` (the same products the law
    /// would form, once).
    mu_x_floor: [f64; 4],
    mu_y_floor: [f64; 4],
    c_alpha_floor: [f64; 4],
    c_kappa_floor: [f64; 4],
    k_long: [f64; 4],
    k_lat: [f64; 4],
    /// Every tyre has the plain ellipse (`n = 2`), the fast path.
    circle: bool,
    axles: [TyreCurves; 2],
    /// Each axle's two curves interleaved (the fast path's reads).
    pairs: [CurvePair; 2],
}

impl FourTyres {
    pub fn new(front: &Tyre, rear: &Tyre) -> FourTyres {
        let axles = [TyreCurves::new(front), TyreCurves::new(rear)];
        let lane = |f: &dyn Fn(&TyreCurves) -> f64| {
            [f(&axles[0]), f(&axles[0]), f(&axles[1]), f(&axles[1])]
        };
        FourTyres {
            mu_x: lane(&|c| c.tyre.mu_x),
            mu_y: lane(&|c| c.tyre.mu_y),
            sens_x: lane(&|c| c.tyre.load_sensitivity_per_n * c.tyre.mu_x / c.tyre.mu_y),
            sens_y: lane(&|c| c.tyre.load_sensitivity_per_n),
            fz0: lane(&|c| c.tyre.nominal_load_n),
            camber_opt: lane(&|c| c.tyre.camber_opt_deg),
            camber_sens_y: lane(&|c| c.tyre.camber_sens_y),
            camber_sens_x: lane(&|c| c.tyre.camber_sens_x),
            c_alpha: [lane(&|c| c.tyre.c_alpha[0]), lane(&|c| c.tyre.c_alpha[1])],
            c_kappa: [lane(&|c| c.tyre.c_kappa[0]), lane(&|c| c.tyre.c_kappa[1])],
            mu_x_floor: lane(&|c| 0.1 * c.tyre.mu_x),
            mu_y_floor: lane(&|c| 0.1 * c.tyre.mu_y),
            c_alpha_floor: lane(&|c| 0.01 * c.tyre.c_alpha[0]),
            c_kappa_floor: lane(&|c| 0.01 * c.tyre.c_kappa[0]),
            k_long: lane(&|c| c.k_long),
            k_lat: lane(&|c| c.k_lat),
            circle: front.ellipse_n == 2.0 && rear.ellipse_n == 2.0,
            pairs: [0, 1].map(|a| CurvePair::new(&axles[a].long, &axles[a].lat)),
            axles,
        }
    }

    /// The axle's tyre with its curves (0 front, 1 rear).
    pub fn axle(&self, i: usize) -> &TyreCurves {
        &self.axles[i]
    }

    /// [`combined_mf`] for the four tyres, and their slip stiffnesses
    /// `C_x(max(F_z, 1 N))` (the wheel-spin rates need them; the forces
    /// compute them anyway).
    #[inline(always)]
    pub fn forces(
        &self,
        kappa: [f64; 4],
        alpha: [f64; 4],
        fz: [f64; 4],
        camber_deg: [f64; 4],
    ) -> (FourForces, [f64; 4]) {
        let l = Portable;
        let (f, cx) = self.forces_with(l, l.load(kappa), l.load(alpha), fz, l.load(camber_deg));
        (
            FourForces {
                fx: f[0].to_array(),
                fy: f[1].to_array(),
                fx_max: f[2].to_array(),
            },
            cx.to_array(),
        )
    }

    /// [`FourTyres::forces`] in the lanes of `l`: `([F_x, F_y, F_x,max], C_x)`.
    /// The same operations in the same order for either backend (so the
    /// same bits); the curve reads are per lane.
    #[inline(always)]
    pub fn forces_with<L: Lanes>(
        &self,
        l: L,
        kappa: L::F,
        alpha: L::F,
        fz: [f64; 4],
        camber_deg: L::F,
    ) -> ([L::F; 3], L::F) {
        if !self.circle {
            let (k, a, c) = (kappa.to_array(), alpha.to_array(), camber_deg.to_array());
            let mut out = FourForces::default();
            let mut stiffness = [0.0; 4];
            for i in 0..4 {
                let cv = &self.axles[i / 2];
                let f = combined_mf(cv, k[i], a[i], fz[i], c[i]);
                (out.fx[i], out.fy[i], out.fx_max[i]) = (f.fx, f.fy, f.fx_max);
                stiffness[i] = cv.tyre.slip_stiffness(fz[i].max(1.0));
            }
            return (
                [l.load(out.fx), l.load(out.fy), l.load(out.fx_max)],
                l.load(stiffness),
            );
        }
        let v = |a: &[f64; 4]| l.load(*a);
        let fzv = l.load(fz);
        let load = fzv.fmax(l.splat(0.0));
        let mu_y =
            (v(&self.mu_y) + v(&self.sens_y) * (load - v(&self.fz0))).fmax(v(&self.mu_y_floor));
        let mu_x =
            (v(&self.mu_x) + v(&self.sens_x) * (load - v(&self.fz0))).fmax(v(&self.mu_x_floor));
        let dc = camber_deg - v(&self.camber_opt);
        let one = l.splat(1.0);
        let cam_y = (one - v(&self.camber_sens_y) * dc * dc).fmax(l.splat(0.3));
        let cam_x = (one - v(&self.camber_sens_x) * camber_deg * camber_deg).fmax(l.splat(0.3));
        let fx_max = mu_x * load * cam_x;
        let dx = fx_max.fmax(l.splat(1e-9));
        let dy = (mu_y * load * cam_y).fmax(l.splat(1e-9));
        let f1 = fzv.fmax(one);
        let cx = (v(&self.c_kappa[0]) * f1 + v(&self.c_kappa[1]) * f1 * f1)
            .fmax(v(&self.c_kappa_floor) * f1);
        let cy = (v(&self.c_alpha[0]) * f1 + v(&self.c_alpha[1]) * f1 * f1)
            .fmax(v(&self.c_alpha_floor) * f1);
        let (px, py) = (v(&self.k_long) * dx, v(&self.k_lat) * dy);
        let inv = one / (px * py);
        let sx = kappa * cx * py * inv;
        let sy = alpha * cy * px * inv;
        let s = (sx * sx + sy * sy).sqrt();
        let si = s.fmax(l.splat(1e-12));
        let q = one / (si * (one + si));
        let inv_s = (one + si) * q;
        let z = si * si * q;
        let (gx, gy) = self.curves_at(l, z);
        let curve_x = dx * sx * inv_s * gx;
        let curve_y = dy * sy * inv_s * gy;
        // The two rare cases per lane: no load, and both slips vanishing
        // (the slopes at the origin).
        let zero = l.splat(0.0);
        let tiny = l.splat(1e-12);
        let fx = fzv.select_le(zero, zero, s.select_lt(tiny, cx * kappa, curve_x));
        let fy = fzv.select_le(zero, zero, s.select_lt(tiny, cy * alpha, curve_y));
        let fm = fzv.select_le(zero, zero, fx_max);
        ([fx, fy, fm], cx)
    }

    /// Both unit curves of each lane's axle at `z` in `[0, 1]` (the front
    /// pair for lanes 0 and 1, the rear for 2 and 3): [`CurvePair::at_z`]
    /// in lanes. The interval `(z N as u32).min(N - 1)` is taken as the
    /// truncation of `z N` clamped to `[0, N - 1]` (the same index for
    /// every `z`, NaN included: NaN and negatives give 0), the position in
    /// it `z N` less the index, then the same Horner steps.
    #[inline(always)]
    fn curves_at<L: Lanes>(&self, l: L, z: L::F) -> (L::F, L::F) {
        let x = z * l.splat(UNIT_CURVE_N as f64);
        let clamped = x
            .fmax(l.splat(0.0))
            .fmin(l.splat((UNIT_CURVE_N - 1) as f64));
        let (i, whole) = clamped.trunc_index();
        let t = x - whole;
        let (f, r) = (&self.pairs[0].coef, &self.pairs[1].coef);
        let [a, b, c, d, e, g, h, k] = l.rows([&f[i[0]], &f[i[1]], &r[i[2]], &r[i[3]]]);
        (((a * t + b) * t + c) * t + d, ((e * t + g) * t + h) * t + k)
    }
}

/// Split an axle's longitudinal force between its two tyres as the
/// quasi-steady model does: brakes (and a locked differential) by tyre
/// capacity, an open differential equally, a limited-slip one blended by
/// its locking `lock` (`None` = brakes).
#[inline]
pub fn split_axle(fx_axle: f64, fx_max: [f64; 2], lock: Option<f64>) -> [f64; 2] {
    crate::vehicle::VehicleModel::tyre_forces(fx_axle, fx_max, lock)
}

/// Lateral force of an axle at slip angle `alpha` (both tyres at the same
/// slip angle, each at its own load and camber) with the tyres' longitudinal
/// forces `fx` derating their lateral peaks by the friction ellipse
/// ([`Tyre::ellipse_derate`]); a longitudinal force beyond a tyre's peak is
/// cut to the peak (the tyre slides). Returns the per-tyre
/// `(fx applied, fy, fx_max)`.
#[inline]
pub fn axle_mf(
    t: &Tyre,
    alpha: f64,
    fz: [f64; 2],
    camber_deg: [f64; 2],
    fx: [f64; 2],
) -> [TyreForce; 2] {
    let one = |i: usize| {
        let fx_max = t.fx_max(fz[i], camber_deg[i]);
        let fx_i = fx[i].clamp(-fx_max, fx_max);
        let derate = t.ellipse_derate(fx_i, fx_max);
        TyreForce {
            fx: fx_i,
            fy: t.fy(alpha, fz[i], camber_deg[i], derate),
            fx_max,
        }
    };
    [one(0), one(1)]
}

/// Camber of the inner and outer tyre to the road [deg] at body roll
/// `roll_deg`: `gamma_out = gamma_0 + (1 - g) phi`, `gamma_in = gamma_0 - (1 - g) phi`
/// (the same rule as the quasi-steady model's).
#[inline]
pub fn cambers(static_deg: f64, gain: f64, roll_deg: f64) -> [f64; 2] {
    let d = (1.0 - gain) * roll_deg;
    [static_deg - d, static_deg + d]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::car::CarSpec;

    fn tyre() -> TyreCurves {
        let car = CarSpec::default_car().build().unwrap();
        TyreCurves::new(&car.tyre_front.at_pressure(1.8))
    }

    #[test]
    fn unit_curve_table_matches_the_formula() {
        for (c, e) in [(1.5, 0.0), (1.65, 0.0), (1.4, 0.5), (1.3, -1.0)] {
            let pk = magic_formula_peak_slip(1.0, c, e);
            let table = UnitCurve::new(c, e, pk);
            let mut worst: f64 = 0.0;
            for i in 0..20000 {
                let s = i as f64 * 1e-3 + (i as f64 * 0.37).sin().abs() * 1e-3;
                let exact = magic_formula(s * pk, 1.0, c, 1.0, e);
                worst = worst.max((table.at(s) - exact).abs());
            }
            assert!(worst < 1e-7, "C {c} E {e}: {worst:e}");
            assert!((table.at(1.0) - 1.0).abs() < 1e-7, "peak at s = 1");
            let far = magic_formula(1e6 * pk, 1.0, c, 1.0, e);
            assert!((table.at(1e6) - far).abs() < 1e-6);
        }
    }

    #[test]
    fn a_curve_pair_reads_its_two_curves() {
        let c = tyre();
        let pair = CurvePair::new(&c.long, &c.lat);
        for k in 0..=20_000 {
            let z = k as f64 / 20_000.0 + if k % 7 == 0 { 1e-9 } else { 0.0 };
            let (x, y) = pair.at_z(z.min(1.0));
            assert_eq!(x.to_bits(), c.long.at_z(z.min(1.0)).to_bits(), "{z}");
            assert_eq!(y.to_bits(), c.lat.at_z(z.min(1.0)).to_bits(), "{z}");
        }
    }

    #[test]
    fn pure_slip_gives_the_pure_curves() {
        let c = tyre();
        let t = &c.tyre;
        for alpha in [-0.2, -0.05, 0.01, 0.08, 0.3] {
            let f = combined_mf(&c, 0.0, alpha, 3500.0, -2.0);
            let pure = t.fy(alpha, 3500.0, -2.0, 1.0);
            assert!((f.fy - pure).abs() < 1e-6 * t.fy_max(3500.0, -2.0));
            assert!(f.fx.abs() < 1e-9);
        }
        for kappa in [-0.5, -0.05, 0.02, 0.1] {
            let f = combined_mf(&c, kappa, 0.0, 3500.0, -2.0);
            let pure = t.fx(kappa, 3500.0, -2.0);
            assert!((f.fx - pure).abs() < 1e-6 * t.fx_max(3500.0, -2.0));
        }
    }

    #[test]
    fn four_tyres_at_once_give_the_single_tyre_forces() {
        let car = CarSpec::embedded("roadster").unwrap().build().unwrap();
        let (f, r) = (
            car.tyre_front.at_pressure(2.0),
            car.tyre_rear.at_pressure(2.5),
        );
        let four = FourTyres::new(&f, &r);
        let (cf, cr) = (TyreCurves::new(&f), TyreCurves::new(&r));
        for (k, a, z, c) in [
            (
                [0.0, 0.01, -0.05, -1.0],
                [0.02, -0.1, 0.0, 0.3],
                [3000.0, 2500.0, 0.0, 4000.0],
                [-1.0, 2.0, 0.0, -3.0],
            ),
            ([0.0; 4], [0.0; 4], [2800.0; 4], [0.0; 4]),
            (
                [0.2, -0.2, 1e-14, 0.03],
                [-0.4, 0.4, 0.0, -0.01],
                [100.0, 9000.0, 2800.0, -5.0],
                [5.0, -5.0, 1.0, 0.0],
            ),
        ] {
            let (got, stiffness) = four.forces(k, a, z, c);
            for i in 0..4 {
                let want = combined_mf(if i < 2 { &cf } else { &cr }, k[i], a[i], z[i], c[i]);
                let tol = 1e-9 * (want.fx_max.abs() + 1.0);
                assert!(
                    (got.fx[i] - want.fx).abs() < tol,
                    "{i}: {got:?} vs {want:?}"
                );
                assert!((got.fy[i] - want.fy).abs() < 1e-9 * (want.fy.abs() + 1e3));
                assert!((got.fx_max[i] - want.fx_max).abs() < tol);
                let t = if i < 2 { &f } else { &r };
                assert!((got.fx_max[i] - t.fx_max(z[i], c[i])).abs() < tol);
                assert_eq!(stiffness[i], t.slip_stiffness(z[i].max(1.0)));
            }
        }
    }

    #[test]
    fn combined_slip_stays_inside_the_ellipse_and_a_locked_wheel_loses_lateral_force() {
        let c = tyre();
        let fz = 4000.0;
        let fy_max = c.tyre.fy_max(fz, 0.0);
        for kappa in [-1.0, -0.3, -0.1, -0.02, 0.0, 0.05, 0.2] {
            for alpha in [0.0, 0.02, 0.06, 0.15, 0.4] {
                let f = combined_mf(&c, kappa, alpha, fz, 0.0);
                let u = (f.fx / f.fx_max).powi(2) + (f.fy / fy_max).powi(2);
                assert!(u <= 1.0 + 1e-9, "kappa {kappa} alpha {alpha}: {u}");
            }
        }
        let locked = combined_mf(&c, -1.0, 0.05, fz, 0.0);
        let rolling = combined_mf(&c, 0.0, 0.05, fz, 0.0);
        assert!(
            locked.fy < 0.2 * rolling.fy,
            "{} vs {}",
            locked.fy,
            rolling.fy
        );
        assert!(locked.fx < -0.4 * locked.fx_max);
    }
}
