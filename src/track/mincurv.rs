//! Minimum-curvature racing line (Heilmeier et al. 2019, "Minimum curvature
//! trajectory planning and control for an autonomous race car", Vehicle
//! System Dynamics 58(10)).
//!
//! The line is the reference (centre) line moved sideways along its unit
//! normals: `r_i = p_i + alpha_i n_i`, `alpha_i` positive to the left. With
//! the parameter derivative `r'_i` held at the current linearisation point,
//! the curvature at node `i`,
//!
//! ```text
//!   kappa_i = (x'_i y''_i - y'_i x''_i) / |r'_i|^3 = a_i . r''_i,
//!   a_i = (-y'_i, x'_i) / |r'_i|^3,
//! ```
//!
//! is linear in the offsets because `r''_i = r_{i+1} - 2 r_i + r_{i-1}` is.
//! (Heilmeier's paper takes `r''` from the cubic spline through the nodes,
//! `T m = 6 D r` with the (1 4 1) tridiagonal `T`; we use the second
//! difference, i.e. `T` replaced by `6 I`, which keeps the Hessian
//! pentadiagonal so the QP is solved in `O(n)` per iteration instead of
//! with dense `O(n^3)` algebra; on the ~3 m node spacing the two agree to the
//! order of `h^2 kappa''`.) The quadratic program
//!
//! ```text
//!   minimise   sum_i w_i kappa_i(alpha)^2 + eps |alpha|^2
//!   subject to -w_right_i + c <= alpha_i <= w_left_i - c,
//!   c = vehicle_width / 2 + margin,
//! ```
//!
//! with `w_i` the reference line's node spacing (so the sum approximates
//! `integral kappa^2 ds_ref` along the reference, as in Heilmeier's
//! formulation; see [`reference_spacing`]) is convex; it is solved by the primal-dual active-set method (Hintermüller,
//! Ito & Kunisch 2003, a semismooth Newton method for bound constraints) on
//! the banded normal equations. Because `a_i` was frozen at the
//! linearisation point, the QP is re-linearised about the new line and
//! solved again (Heilmeier's "iterative" variant) until the offsets move
//! less than 1 cm or the exact objective improves by less than 0.2 %, at
//! most [`MAX_OUTER_ITERATIONS`] times; the best iterate by the exact
//! (non-linearised) objective is returned (one iteration that made it
//! worse does not stop the loop; [`STALL_ITERATIONS`] in a row do).

use super::numeric::SymBand;

/// Fractions of a QP step tried when the whole step does not lower the
/// exact objective.
pub const DAMPING: [f64; 3] = [0.5, 0.25, 0.1];
/// Outer re-linearisation iterations at most.
pub const MAX_OUTER_ITERATIONS: usize = 8;
/// Outer iterations in a row that do not lower the exact objective
/// after which the search stops.
pub const STALL_ITERATIONS: usize = 2;
/// Primal-dual active-set iterations before the projected Newton method
/// takes over.
pub const PDAS_ITERATIONS: usize = 10;
/// Projected-Newton iterations at most per QP (after the primal-dual
/// active-set method).
pub const PROJECTED_NEWTON_ITERATIONS: usize = 200;
/// The projected Newton method stops when the projected, diagonally
/// scaled gradient step is shorter than this [m].
pub const PROJECTED_GRADIENT_TOLERANCE_M: f64 = 1e-7;

/// Result of the optimisation.
#[derive(Debug, Clone)]
pub struct MinCurvature {
    /// Lateral offsets along the normals [m], positive to the left.
    pub alpha_m: Vec<f64>,
    /// Outer iterations done.
    pub iterations: usize,
    /// Whether every QP's active set converged.
    pub converged: bool,
}

/// Minimum-curvature offsets for reference points `p` with unit left
/// normals `normal` and bounds `lo <= alpha <= hi` (`lo <= 0 <= hi` is not
/// required). `closed` makes the node sequence cyclic.
pub fn optimise(
    p: &[[f64; 2]],
    normal: &[[f64; 2]],
    lo: &[f64],
    hi: &[f64],
    closed: bool,
) -> MinCurvature {
    optimise_from(p, normal, lo, hi, closed, None)
}

/// [`optimise`] started from the offsets `start` (clamped into the bounds)
/// instead of the reference line: a re-solve with slightly tightened bounds
/// then needs one or two linearisations instead of a full run.
pub fn optimise_from(
    p: &[[f64; 2]],
    normal: &[[f64; 2]],
    lo: &[f64],
    hi: &[f64],
    closed: bool,
    start: Option<&[f64]>,
) -> MinCurvature {
    optimise_weighted(p, normal, lo, hi, closed, start, None)
}

/// [`optimise_from`] with node `i`'s curvature weighted by `scale[i]` on
/// top of its reference spacing: `minimise sum_i scale_i w_i kappa_i^2`
/// (the minimum-time line weights curvature by what it costs in time).
pub fn optimise_weighted(
    p: &[[f64; 2]],
    normal: &[[f64; 2]],
    lo: &[f64],
    hi: &[f64],
    closed: bool,
    start: Option<&[f64]>,
    scale: Option<&[f64]>,
) -> MinCurvature {
    let n = p.len();
    let weight = |i: usize| reference_spacing(p, i, closed) * scale.map_or(1.0, |s| s[i]);
    let mut alpha: Vec<f64> = (0..n)
        .map(|i| {
            start
                .and_then(|s| s.get(i))
                .copied()
                .unwrap_or(0.0)
                .clamp(lo[i], hi[i])
        })
        .collect();
    if n < 5 {
        return MinCurvature {
            alpha_m: alpha,
            iterations: 0,
            converged: true,
        };
    }
    let mut converged = true;
    let mut iterations = 0;
    let mut best = (objective(p, normal, &alpha, closed, &weight), alpha.clone());
    let mut stalled = 0;
    for _ in 0..MAX_OUTER_ITERATIONS {
        iterations += 1;
        let (h, f) = assemble_weighted(p, normal, &alpha, closed, &weight);
        let (mut next, ok) = box_qp(&h, &f, lo, hi, closed, &alpha);
        converged &= ok;
        let mut j = objective(p, normal, &next, closed, &weight);
        // The linearisation holds for small moves only: when the whole
        // step does not lower the exact objective, shorter ones along it
        // may (Heilmeier et al. damp their first iterations likewise).
        for t in DAMPING {
            if j < best.0 {
                break;
            }
            let trial: Vec<f64> = alpha
                .iter()
                .zip(&next)
                .map(|(a, b)| a + t * (b - a))
                .collect();
            let jt = objective(p, normal, &trial, closed, &weight);
            if jt < j {
                (next, j) = (trial, jt);
            }
        }
        let change = next
            .iter()
            .zip(&alpha)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        alpha = next;
        let gain = (best.0 - j) / best.0.max(1e-300);
        if j < best.0 {
            best = (j, alpha.clone());
            stalled = 0;
        } else {
            stalled += 1;
        }
        // Converged when the offsets settle, or when re-linearising no
        // longer buys 0.2 % of the objective (the remaining motion is along
        // nearly cost-free directions such as a line drifting across a
        // straight), or when [`STALL_ITERATIONS`] re-linearisations in a
        // row found nothing better: started at (or next to) the optimum,
        // the frozen-tangent step circles the exact optimum without
        // reaching it (each such QP costs as much as a whole cold solve).
        if change < 0.01
            || (iterations > 1 && (0.0..2e-3).contains(&gain))
            || stalled >= STALL_ITERATIONS
        {
            break;
        }
    }
    let alpha = best.1;
    MinCurvature {
        alpha_m: alpha,
        iterations,
        converged,
    }
}

/// One step of a descent method on another objective `J(alpha)` (the
/// minimum-time line: the lap time), with this module's curvature
/// Hessian as the metric: the minimiser of the local model
///
/// ```text
///   grad . (x - alpha) + 1/2 (x - alpha)^T M (x - alpha),   lo <= x <= hi,
///   M = sum_i mu_i w_i g_i g_i^T + diag(nu),
/// ```
///
/// where `w_i g_i g_i^T` is node `i`'s term of the Hessian of `sum w_i
/// kappa_i^2 / 2` linearised at `alpha`. The metric makes the step a
/// smooth change of the line: bending node `i` costs `mu_i`, a plain
/// sideways shift `nu_i` (a trust region in the curvature norm, its size
/// set per node). Returns the new offsets and whether the QP met its
/// optimality conditions.
#[allow(clippy::too_many_arguments)]
pub fn metric_step(
    p: &[[f64; 2]],
    normal: &[[f64; 2]],
    alpha: &[f64],
    grad: &[f64],
    mu: &[f64],
    nu: &[f64],
    lo: &[f64],
    hi: &[f64],
    closed: bool,
) -> (Vec<f64>, bool) {
    let n = p.len();
    let x0: Vec<f64> = (0..n).map(|i| alpha[i].clamp(lo[i], hi[i])).collect();
    if n < 5 {
        return (x0, true);
    }
    let (mut h, _) = assemble_weighted(p, normal, &x0, closed, &|i| {
        mu[i] * reference_spacing(p, i, closed)
    });
    for (i, v) in nu.iter().enumerate() {
        h.add(i, 0, *v);
    }
    let hx = h.mul(&x0);
    let f: Vec<f64> = (0..n).map(|i| grad[i] - hx[i]).collect();
    box_qp(&h, &f, lo, hi, closed, &x0)
}

/// The offsets nearest `alpha` inside `lo..hi` in the metric of
/// [`metric_step`] (`mu` on bending, `nu` on shifting, uniform):
/// `minimise 1/2 (x - alpha)^T M (x - alpha)`. Where a bound moved
/// inwards the line bends away smoothly over the neighbouring nodes
/// instead of folding at the clamped ones.
#[allow(clippy::too_many_arguments)]
pub fn project(
    p: &[[f64; 2]],
    normal: &[[f64; 2]],
    alpha: &[f64],
    mu: f64,
    nu: f64,
    lo: &[f64],
    hi: &[f64],
    closed: bool,
) -> Vec<f64> {
    let n = p.len();
    let x0: Vec<f64> = (0..n).map(|i| alpha[i].clamp(lo[i], hi[i])).collect();
    if n < 5 {
        return x0;
    }
    let (mut h, _) = assemble_weighted(p, normal, alpha, closed, &|i| {
        mu * reference_spacing(p, i, closed)
    });
    for i in 0..n {
        h.add(i, 0, nu);
    }
    let f: Vec<f64> = h.mul(alpha).iter().map(|v| -v).collect();
    box_qp(&h, &f, lo, hi, closed, &x0).0
}

/// The exact (not linearised) discrete objective `sum |r'_i| kappa_i^2`.
fn objective(
    p: &[[f64; 2]],
    nrm: &[[f64; 2]],
    alpha: &[f64],
    closed: bool,
    weight: &dyn Fn(usize) -> f64,
) -> f64 {
    let n = p.len();
    let r: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            [
                p[i][0] + alpha[i] * nrm[i][0],
                p[i][1] + alpha[i] * nrm[i][1],
            ]
        })
        .collect();
    let range = if closed { 0..n } else { 1..n - 1 };
    range
        .map(|i| {
            let (im, ip) = ((i + n - 1) % n, (i + 1) % n);
            let d1 = [(r[ip][0] - r[im][0]) / 2.0, (r[ip][1] - r[im][1]) / 2.0];
            let d2 = [
                r[ip][0] - 2.0 * r[i][0] + r[im][0],
                r[ip][1] - 2.0 * r[i][1] + r[im][1],
            ];
            let len = d1[0].hypot(d1[1]).max(1e-9);
            let k = (d1[0] * d2[1] - d1[1] * d2[0]) / len.powi(3);
            weight(i) * k * k
        })
        .sum()
}

/// The weight `w_i` of node `i`: the reference line's node spacing
/// `|p_{i+1} - p_{i-1}| / 2`, so the sum approximates `integral kappa^2
/// ds_ref` along the *reference*. (Weighting by the line's own spacing,
/// `integral kappa^2 ds`, makes curvature cheaper on the inside of a
/// corner, where the line is shorter than the reference: the optimum then
/// bends harder at the apex, which costs lap time. Heilmeier et al. use
/// the reference's uniform node spacing too.)
fn reference_spacing(p: &[[f64; 2]], i: usize, closed: bool) -> f64 {
    let n = p.len();
    let (im, ip) = if closed {
        ((i + n - 1) % n, (i + 1) % n)
    } else {
        (i.saturating_sub(1), (i + 1).min(n - 1))
    };
    let d = (p[ip][0] - p[im][0]).hypot(p[ip][1] - p[im][1]);
    d / (ip as f64 - im as f64).abs().clamp(1.0, 2.0)
}

/// Pentadiagonal (cyclic when closed) symmetric Hessian stored per row as
/// offsets -2..=2.
struct Penta {
    n: usize,
    closed: bool,
    /// `rows[i][d + 2]` = `H(i, i + d)`.
    rows: Vec<[f64; 5]>,
}

impl Penta {
    fn neighbour(&self, i: usize, d: isize) -> Option<usize> {
        let j = i as isize + d;
        if self.closed {
            Some(j.rem_euclid(self.n as isize) as usize)
        } else if j >= 0 && (j as usize) < self.n {
            Some(j as usize)
        } else {
            None
        }
    }

    fn add(&mut self, i: usize, d: isize, v: f64) {
        self.rows[i][(d + 2) as usize] += v;
    }

    /// `H x`. Interior rows without index arithmetic (the product is
    /// the QP's innermost kernel: every projected-Newton step and every
    /// line-search trial takes one); the terms are summed in the same
    /// order on every row, so the result does not depend on the path.
    fn mul(&self, x: &[f64]) -> Vec<f64> {
        let n = self.n;
        let mut y = vec![0.0; n];
        let edge = |i: usize| -> f64 {
            let mut s = 0.0;
            for d in -2..=2isize {
                if let Some(j) = self.neighbour(i, d) {
                    s += self.rows[i][(d + 2) as usize] * x[j];
                }
            }
            s
        };
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = if i >= 2 && i + 2 < n {
                let r = &self.rows[i];
                let w = &x[i - 2..i + 3];
                r[0] * w[0] + r[1] * w[1] + r[2] * w[2] + r[3] * w[3] + r[4] * w[4]
            } else {
                edge(i)
            };
        }
        y
    }
}

/// Hessian `H = sum w_i g_i g_i^T + eps I` and gradient `f = sum w_i c_i
/// g_i` of `sum w_i (c_i + g_i . alpha)^2 / 2`, linearised at `alpha0`,
/// with node `i`'s weight `weight(i)`.
fn assemble_weighted(
    p: &[[f64; 2]],
    nrm: &[[f64; 2]],
    alpha0: &[f64],
    closed: bool,
    weight: &dyn Fn(usize) -> f64,
) -> (Penta, Vec<f64>) {
    let n = p.len();
    let r: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            [
                p[i][0] + alpha0[i] * nrm[i][0],
                p[i][1] + alpha0[i] * nrm[i][1],
            ]
        })
        .collect();
    let mut h = Penta {
        n,
        closed,
        rows: vec![[0.0; 5]; n],
    };
    let mut f = vec![0.0; n];
    let rows: Box<dyn Iterator<Item = usize>> = if closed {
        Box::new(0..n)
    } else {
        Box::new(1..n - 1)
    };
    for i in rows {
        let im = (i + n - 1) % n;
        let ip = (i + 1) % n;
        let d1 = [(r[ip][0] - r[im][0]) / 2.0, (r[ip][1] - r[im][1]) / 2.0];
        let len = d1[0].hypot(d1[1]).max(1e-9);
        let a = [-d1[1] / len.powi(3), d1[0] / len.powi(3)];
        let dot = |v: [f64; 2]| a[0] * v[0] + a[1] * v[1];
        // kappa_i = c + g_m alpha_{i-1} + g_0 alpha_i + g_p alpha_{i+1}
        let c = dot([
            p[ip][0] - 2.0 * p[i][0] + p[im][0],
            p[ip][1] - 2.0 * p[i][1] + p[im][1],
        ]);
        let g = [dot(nrm[im]), -2.0 * dot(nrm[i]), dot(nrm[ip])];
        let idx = [im, i, ip];
        let w = weight(i);
        for u in 0..3 {
            f[idx[u]] += w * c * g[u];
            for v in 0..3 {
                let d = v as isize - u as isize;
                h.add(idx[u], d, w * g[u] * g[v]);
            }
        }
    }
    let mean_diag = h.rows.iter().map(|r| r[2]).sum::<f64>() / n as f64;
    let eps = 1e-6 * mean_diag.max(1e-12);
    for i in 0..n {
        h.add(i, 0, eps);
    }
    (h, f)
}

/// Solve the equality-constrained subproblem: `x_i` fixed to `bound_i` on
/// the working set, `H x + f = 0` on the free rows.
fn solve_fixed(h: &Penta, f: &[f64], fixed: &[Option<f64>], closed: bool) -> Option<Vec<f64>> {
    let n = h.n;
    let mut a = if closed {
        SymBand::new_cyclic(n, 2)
    } else {
        SymBand::new(n, 2)
    };
    let mut rhs = vec![0.0; n];
    for i in 0..n {
        if let Some(v) = fixed[i] {
            a.add(i, i, 1.0);
            rhs[i] = v;
            continue;
        }
        rhs[i] = -f[i];
        for d in -2..=2isize {
            let Some(j) = h.neighbour(i, d) else { continue };
            let hij = h.rows[i][(d + 2) as usize];
            match fixed[j] {
                Some(v) => rhs[i] -= hij * v,
                // Each free pair once (the band stores both triangles in one entry).
                None if d >= 0 => a.add(i, j, hij),
                None => {}
            }
        }
    }
    a.factor().map(|ch| ch.solve(&rhs))
}

/// `min 1/2 x^T H x + f^T x, lo <= x <= hi`.
///
/// First the primal-dual active-set method (Hintermüller, Ito & Kunisch
/// 2003), which usually identifies the optimal active set in a few
/// iterations but can cycle (the Hessian is not an M-matrix); if it has
/// not settled after [`PDAS_ITERATIONS`], Bertsekas' projected Newton
/// method ([`projected_newton`]), which decreases the objective
/// monotonically, finishes from the clamped iterate. Every iteration is
/// one banded solve. Returns the solution and whether the optimality
/// conditions were met.
fn box_qp(
    h: &Penta,
    f: &[f64],
    lo: &[f64],
    hi: &[f64],
    closed: bool,
    x0: &[f64],
) -> (Vec<f64>, bool) {
    let n = h.n;
    let mut fixed: Vec<Option<f64>> = (0..n)
        .map(|i| {
            if x0[i] >= hi[i] {
                Some(hi[i])
            } else if x0[i] <= lo[i] {
                Some(lo[i])
            } else {
                None
            }
        })
        .collect();
    let c = h.rows.iter().map(|r| r[2]).sum::<f64>() / n as f64;
    let mut x = x0.to_vec();
    for _ in 0..PDAS_ITERATIONS {
        let Some(sol) = solve_fixed(h, f, &fixed, closed) else {
            break;
        };
        x = sol;
        let hx = h.mul(&x);
        let mut changed = false;
        for i in 0..n {
            let lam = if fixed[i].is_some() {
                -(hx[i] + f[i])
            } else {
                0.0
            };
            let new = if lam + c * (x[i] - hi[i]) > 0.0 {
                Some(hi[i])
            } else if lam + c * (x[i] - lo[i]) < 0.0 {
                Some(lo[i])
            } else {
                None
            };
            if new != fixed[i] {
                changed = true;
                fixed[i] = new;
            }
        }
        if !changed {
            return (x, true);
        }
    }
    projected_newton(h, f, lo, hi, closed, &x)
}

/// `1/2 x^T H x + f^T x`.
fn quad(h: &Penta, f: &[f64], x: &[f64]) -> f64 {
    let hx = h.mul(x);
    x.iter()
        .zip(&hx)
        .zip(f)
        .map(|((xi, hi), fi)| xi * (0.5 * hi + fi))
        .sum()
}

/// Bertsekas' projected Newton method for `min 1/2 x^T H x + f^T x` on a
/// box (D. P. Bertsekas, "Projected Newton methods for optimization
/// problems with simple constraints", SIAM J. Control Optim. 20(2), 1982):
/// variables within `eps` of a bound with the gradient pushing outwards
/// are held, the others take the Newton step of the reduced system (one
/// banded Cholesky), held ones a diagonally scaled gradient step, and the
/// step is projected onto the box and halved until it decreases the
/// objective (Armijo). Many bounds enter or leave per iteration, so it
/// finishes in tens of factorisations where a primal active-set method
/// needs one per bound; it decreases the objective monotonically. Returns
/// the solution and whether the projected gradient vanished.
fn projected_newton(
    h: &Penta,
    f: &[f64],
    lo: &[f64],
    hi: &[f64],
    closed: bool,
    x0: &[f64],
) -> (Vec<f64>, bool) {
    let n = h.n;
    let diag: Vec<f64> = h.rows.iter().map(|r| r[2].max(1e-300)).collect();
    let mut x: Vec<f64> = (0..n).map(|i| x0[i].clamp(lo[i], hi[i])).collect();
    let mut q = quad(h, f, &x);
    for _ in 0..PROJECTED_NEWTON_ITERATIONS {
        let g: Vec<f64> = h.mul(&x).iter().zip(f).map(|(a, b)| a + b).collect();
        // Projected (diagonally scaled) gradient step: its size measures
        // optimality and sets the band of "nearly active" bounds.
        let pg = (0..n)
            .map(|i| ((x[i] - g[i] / diag[i]).clamp(lo[i], hi[i]) - x[i]).abs())
            .fold(0.0, f64::max);
        if pg < PROJECTED_GRADIENT_TOLERANCE_M {
            return (x, true);
        }
        let eps = pg.min(1e-3);
        let held: Vec<bool> = (0..n)
            .map(|i| (x[i] <= lo[i] + eps && g[i] > 0.0) || (x[i] >= hi[i] - eps && g[i] < 0.0))
            .collect();
        let fixed: Vec<Option<f64>> = (0..n).map(|i| held[i].then_some(x[i])).collect();
        let Some(target) = solve_fixed(h, f, &fixed, closed) else {
            return (x, false);
        };
        let d: Vec<f64> = (0..n)
            .map(|i| {
                if held[i] {
                    -g[i] / diag[i]
                } else {
                    target[i] - x[i]
                }
            })
            .collect();
        let mut t = 1.0;
        loop {
            let trial: Vec<f64> = (0..n)
                .map(|i| (x[i] + t * d[i]).clamp(lo[i], hi[i]))
                .collect();
            let qt = quad(h, f, &trial);
            let decrease: f64 = (0..n).map(|i| g[i] * (x[i] - trial[i])).sum();
            if qt <= q - 1e-4 * decrease.max(0.0) && qt <= q {
                x = trial;
                q = qt;
                break;
            }
            t *= 0.5;
            if t < 1e-6 {
                // No decrease along the projected arc: stationary to
                // working precision.
                return (x, true);
            }
        }
    }
    (x, false)
}
