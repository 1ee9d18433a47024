//! The predecessor formulation (Strömberg 1997, Sect. 3 of the paper): equilibrium with
//! the projections `Φ = H + P` in place of `P`, condensed: `R_u = r (u_c - u_ext + W Φ)`
//! (scaled to forces by each node's `r`) and `R_P = -P + Φ = H`, both unknowns in one
//! Newton system `[[r (I + W A), r W (B + I)], [A, B]]` of size 6 n_c, solved densely,
//! with the same Armijo search on `½ |R|²`.
use super::{
    contact_displacement, evaluate_all, iterate_to, lu_solve, norm, product, start,
    zero_constrained, Compliance, Converged, Evaluations, Formulation, Increment, NewtonOptions,
    NewtonReport, Termination, Workspace,
};
use crate::error::{Failure, FailureKind};
use crate::laws::NodeLaw;
use faer::prelude::*;
use faer::Mat;

/// Solves the increment in the projected formulation from the forces `x` (updated in
/// place on success). Bodies with rigid modes are not supported; no chord steps.
pub fn solve_projected(
    c: Compliance,
    laws: &[NodeLaw],
    inc: &Increment,
    x: &mut [f64],
    opts: &NewtonOptions,
    ws: &mut Workspace,
) -> Result<Converged, Box<Failure>> {
    let unsupported = |detail: &str| {
        Box::new(Failure { detail: detail.into(), ..Failure::new(FailureKind::Unsupported) })
    };
    if !inc.balance.is_empty() {
        return Err(unsupported("the projected-equilibrium formulation does not handle bodies held only by the contact (rigid modes)"));
    }
    let Some(w) = c.w.dense() else {
        return Err(unsupported(
            "the projected-equilibrium formulation needs a dense W (body.compliance = \"dense\")",
        ));
    };
    zero_constrained(laws, x);
    let test = Termination { tolerance: opts.tolerance, scale: start(c, laws, inc, x) };
    let n = 3 * laws.len();
    let system = System { c, w, laws, inc, n, r: (0..n).map(|row| laws[row / 3].r).collect() };
    // Unknowns y = (u_c, P); the start u_c is the condensed response to P.
    let y: Vec<f64> =
        contact_displacement(c, inc.u_ext, x).into_iter().chain(x[..n].iter().copied()).collect();
    let res = system.residual(&y, &mut ws.evals);
    let iterate = Projected {
        system,
        y,
        res,
        x,
        ws,
        j: Mat::zeros(2 * n, 2 * n),
        z: Mat::zeros(0, 0),
        next: (vec![], vec![]),
        u_checked: vec![],
    };
    iterate_to(iterate, &test, opts)
}

/// The data of the projected system.
struct System<'a, 'b> {
    c: Compliance<'b>,
    w: &'b Mat<f64>,
    laws: &'a [NodeLaw],
    inc: &'a Increment<'b>,
    n: usize,
    /// Per row the node's augmentation `r` (scales `R_u` to forces).
    r: Vec<f64>,
}

impl System<'_, '_> {
    /// `R(y)`, with the laws' evaluations at `y` in `evals`.
    fn residual(&self, y: &[f64], evals: &mut Evaluations) -> Vec<f64> {
        let (n, inc) = (self.n, self.inc);
        evaluate_all(self.laws, self.c, inc, &y[n..], &y[..n], evals);
        let phi: Vec<f64> =
            (0..n).map(|row| evals.nodes[row / 3].h[row % 3] + y[n + row]).collect();
        let wphi = product(self.w.as_ref(), MatRef::from_column_major_slice(&phi, n, 1));
        (0..n)
            .map(|row| self.r[row] * (y[row] - inc.u_ext[row] + wphi[(row, 0)]))
            .chain((0..n).map(|row| evals.nodes[row / 3].h[row % 3]))
            .collect()
    }

    /// The Jacobian of `R` at `y` into `j`.
    fn jacobian(&self, y: &[f64], evals: &Evaluations, j: &mut Mat<f64>) {
        let (n, w, r) = (self.n, self.w, &self.r);
        j.fill(0.0);
        for i in 0..self.laws.len() {
            let q = [y[n + 3 * i], y[n + 3 * i + 1], y[n + 3 * i + 2]];
            let jac = self.laws[i].jacobian(q, self.inc.slip(&y[..n], i), &evals.nodes[i]);
            for a in 0..3 {
                for col in 0..3 {
                    // dR_P/du = A, dR_P/dP = B; dΦ/du = A, dΦ/dP = B + I.
                    j[(n + 3 * i + a, 3 * i + col)] = jac.a[a][col];
                    j[(n + 3 * i + a, n + 3 * i + col)] = jac.b[a][col];
                }
            }
            for row in 0..n {
                for a in 0..3 {
                    let wa = w[(row, 3 * i + a)];
                    if wa == 0.0 {
                        continue;
                    }
                    for col in 0..3 {
                        j[(row, 3 * i + col)] += r[row] * wa * jac.a[a][col];
                        j[(row, n + 3 * i + col)] +=
                            r[row] * wa * (jac.b[a][col] + (a == col) as u8 as f64);
                    }
                }
            }
        }
        for row in 0..n {
            j[(row, row)] += r[row];
        }
    }
}

/// The iterate of `solve_projected`: `y = (u_c, P)` and its residual `R`.
struct Projected<'a, 'b> {
    system: System<'a, 'b>,
    y: Vec<f64>,
    res: Vec<f64>,
    /// The caller's forces, written on convergence.
    x: &'a mut [f64],
    ws: &'a mut Workspace,
    j: Mat<f64>,
    z: Mat<f64>,
    /// The line search's trial `(y, R)`.
    next: (Vec<f64>, Vec<f64>),
    /// `u_c` recomputed from the forces (`recheck`), evaluated in `ws.trial`.
    u_checked: Vec<f64>,
}

impl Formulation for Projected<'_, '_> {
    fn residual(&self) -> f64 {
        norm(&self.res)
    }
    fn force_norm(&self) -> f64 {
        norm(&self.y[self.system.n..])
    }
    fn recheck(&mut self) -> f64 {
        let s = &self.system;
        self.u_checked = contact_displacement(s.c, s.inc.u_ext, &self.y[s.n..]);
        evaluate_all(s.laws, s.c, s.inc, &self.y[s.n..], &self.u_checked, &mut self.ws.trial);
        self.ws.trial.norm()
    }
    fn direction(&mut self, report: &mut NewtonReport, _bound: f64, _hnorm: f64) -> bool {
        let n = self.system.n;
        self.system.jacobian(&self.y, &self.ws.evals, &mut self.j);
        report.max_active_rows = 2 * n;
        let rhs = Mat::from_fn(2 * n, 1, |k, _| -self.res[k]);
        self.z = lu_solve(self.j.as_mut(), rhs.as_ref());
        (0..2 * n).all(|k| self.z[(k, 0)].is_finite())
    }
    fn trial(&mut self, alpha: f64) -> f64 {
        let yt: Vec<f64> = (0..self.y.len()).map(|k| self.y[k] + alpha * self.z[(k, 0)]).collect();
        let rt = self.system.residual(&yt, &mut self.ws.trial);
        let theta = 0.5 * norm(&rt).powi(2);
        self.next = (yt, rt);
        theta
    }
    fn take_trial(&mut self, _reductions: usize) {
        (self.y, self.res) = std::mem::take(&mut self.next);
        std::mem::swap(&mut self.ws.evals, &mut self.ws.trial);
    }
    fn evaluations(&self) -> &Evaluations {
        &self.ws.evals
    }
    fn converged(self, report: NewtonReport, threshold: f64) -> Converged {
        let n = self.system.n;
        self.x[..n].copy_from_slice(&self.y[n..]);
        Converged {
            report,
            u: self.u_checked,
            status: self.ws.trial.nodes.iter().map(|e| e.status).collect(),
            threshold,
            jacobian: None,
        }
    }
}
