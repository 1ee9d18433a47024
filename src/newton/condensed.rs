//! The paper's formulation (Sect. 4.2): Newton on the contact forces `x = (P, α)`, the
//! displacements condensed out (`u_c = u_ext - W P + G α`), with chord steps from an
//! earlier increment's factored system.
use super::active::Frozen;
use super::{
    contact_displacement, direction_displacement, evaluate_all, gmres, iterate_to, lu_solve, norm,
    start, zero_constrained, Compliance, Converged, Evaluations, Formulation, Increment,
    NewtonOptions, NewtonReport, Termination, Workspace,
};
use crate::error::Failure;
use crate::laws::NodeLaw;
use faer::Mat;

/// Start of a body held only by the contact (rigid modes, no node in contact yet): the
/// frictionless bonded solution, every node's normal gap closed and the load balanced,
/// `W_nn P_n - G_n α = u_ext,n - gap`, `G_n^T P_n = R^T F`. Without it every node is
/// open and the generalised Jacobian is singular in `α`.
/// Columns of `G` without a normal part (a force-driven tangential direction of the
/// foundation) keep their start.
fn bonded_start(c: Compliance, inc: &Increment, x: &mut [f64]) {
    let nc = inc.gap.len();
    let modes: Vec<usize> =
        (0..inc.balance.len()).filter(|&j| (0..nc).any(|i| c.g[(3 * i, j)] != 0.0)).collect();
    let Some(w) = c.w.dense() else {
        if modes.len() == 1 && projected_start(c, inc, x, modes[0]) {
            return;
        }
        return bonded_start_operator(c, inc, x, &modes);
    };
    let m = modes.len();
    let k = nc + m;
    let mut a = Mat::<f64>::zeros(k, k);
    let mut rhs = Mat::<f64>::zeros(k, 1);
    for i in 0..nc {
        for j in 0..nc {
            a[(i, j)] = w[(3 * i, 3 * j)];
        }
        for (jj, &j) in modes.iter().enumerate() {
            a[(i, nc + jj)] = -c.g[(3 * i, j)];
            a[(nc + jj, i)] = c.g[(3 * i, j)];
        }
        rhs[(i, 0)] = inc.u_ext[3 * i] - inc.gap[i];
    }
    for (jj, &j) in modes.iter().enumerate() {
        rhs[(nc + jj, 0)] = inc.balance[j];
    }
    let sol = lu_solve(a.as_mut(), rhs.as_ref());
    if (0..k).all(|r| sol[(r, 0)].is_finite()) {
        x[..3 * nc].iter_mut().for_each(|v| *v = 0.0);
        for i in 0..nc {
            x[3 * i] = sol[(i, 0)];
        }
        for (jj, &j) in modes.iter().enumerate() {
            x[3 * nc + j] = sol[(nc + jj, 0)];
        }
    }
}

/// Most projected-CG iterations of `projected_start`.
const PROJECTED_ITERATIONS: usize = 200;

/// `bonded_start` on an operator W with one rigid mode `j` of normal column `g` (a
/// force-driven approach): the frictionless normal contact itself, `P_n >= 0`,
/// `W_nn P_n - g α - b >= 0` with `b = u_ext,n - gap`, complementary, `g^T P_n = F`,
/// by Polonsky and Keer's projected conjugate gradients (1999): on the contact set the
/// residual less its `g` share (α by least squares) is minimised along conjugate
/// directions, pressures that turn negative are dropped, penetrating nodes enter with
/// a steepest-descent step (the directions restart), and the pressures are scaled to
/// the load. Newton then starts on the right contact set instead of every node bonded.
/// False (`x` untouched) where it does not converge or the load is not compressive.
fn projected_start(c: Compliance, inc: &Increment, x: &mut [f64], j: usize) -> bool {
    let nc = inc.gap.len();
    let g: Vec<f64> = (0..nc).map(|i| c.g[(3 * i, j)]).collect();
    let load = inc.balance[j];
    let gsum: f64 = g.iter().sum();
    if !(load > 0.0) || g.iter().any(|v| *v < 0.0) || !(gsum > 0.0) {
        return false;
    }
    let buffers = std::cell::RefCell::new((vec![0.0; 3 * nc], vec![0.0; 3 * nc]));
    let w_nn = |v: &[f64]| -> Vec<f64> {
        let (z, wz) = &mut *buffers.borrow_mut();
        z.iter_mut().for_each(|x| *x = 0.0);
        wz.iter_mut().for_each(|x| *x = 0.0);
        (0..nc).for_each(|i| z[3 * i] = v[i]);
        c.apply_w(z, 1.0, wz);
        (0..nc).map(|i| wz[3 * i]).collect()
    };
    let b: Vec<f64> = (0..nc).map(|i| inc.u_ext[3 * i] - inc.gap[i]).collect();
    // Start: the load spread over the free nodes.
    let mut p: Vec<f64> = g.iter().map(|gi| if *gi > 0.0 { load / gsum } else { 0.0 }).collect();
    let (mut t, mut g_old, mut restart) = (vec![0.0; nc], 1.0, true);
    for _ in 0..PROJECTED_ITERATIONS {
        let r: Vec<f64> = w_nn(&p).iter().zip(&b).map(|(u, bi)| u - bi).collect();
        let on: Vec<bool> = p.iter().map(|v| *v > 0.0).collect();
        let alpha = share_of(&r, &on, &g);
        let res: Vec<f64> = (0..nc).map(|i| r[i] - alpha * g[i]).collect();
        let g_now: f64 = (0..nc).filter(|&i| on[i]).map(|i| res[i] * res[i]).sum();
        let beta = if restart { 0.0 } else { g_now / g_old };
        for i in 0..nc {
            t[i] = if on[i] { res[i] + beta * t[i] } else { 0.0 };
        }
        g_old = g_now;
        let q = w_nn(&t);
        let q_share = share_of(&q, &on, &g);
        let (num, den) = (0..nc)
            .filter(|&i| on[i])
            .fold((0.0, 0.0), |(a, d), i| (a + res[i] * t[i], d + (q[i] - q_share * g[i]) * t[i]));
        let tau = if den > 0.0 { num / den } else { 0.0 };
        let before = p.clone();
        for i in 0..nc {
            if on[i] {
                p[i] = (p[i] - tau * t[i]).max(0.0);
            }
        }
        // Penetrating nodes off the set enter; the directions then restart.
        restart = false;
        for i in 0..nc {
            if !on[i] && g[i] > 0.0 && res[i] < 0.0 {
                p[i] = -tau.max(0.0) * res[i];
                restart = true;
            }
        }
        let carried: f64 = p.iter().zip(&g).map(|(pi, gi)| pi * gi).sum();
        if !(carried > 0.0) || !carried.is_finite() {
            return false;
        }
        p.iter_mut().for_each(|v| *v *= load / carried);
        // Converged when the pressures move by 1e-8 of the mean load per node.
        let change: f64 = p.iter().zip(&before).map(|(a, b)| (a - b).abs()).sum();
        if change <= 1e-8 * load / gsum * nc as f64 {
            let r: Vec<f64> = w_nn(&p).iter().zip(&b).map(|(u, bi)| u - bi).collect();
            let on: Vec<bool> = p.iter().map(|v| *v > 0.0).collect();
            x[..3 * nc].iter_mut().for_each(|v| *v = 0.0);
            (0..nc).for_each(|i| x[3 * i] = p[i]);
            x[3 * nc + j] = share_of(&r, &on, &g);
            return true;
        }
    }
    false
}

/// The share of `v` along the load column `g` on the nodes `on`, by least squares:
/// `sum g v / sum g^2` (the approach α of a residual).
fn share_of(v: &[f64], on: &[bool], g: &[f64]) -> f64 {
    let (num, den) = (0..v.len())
        .filter(|&i| on[i])
        .fold((0.0, 0.0), |(a, d), i| (a + g[i] * v[i], d + g[i] * g[i]));
    if den > 0.0 {
        num / den
    } else {
        0.0
    }
}

/// `bonded_start` on an operator W (the FFT half-spaces): the system `[[W_nn, -G_n],
/// [G_n^T, 0]] (P_n, α) = (u_ext,n - gap, R^T F)` by GMRES, preconditioned by its block
/// LU with W's approximate inverse M (Schur complement `G_n^T M G_n`, m x m). The
/// saddle form also covers a periodic W, singular on the mean that α carries. Left as
/// it is when GMRES does not converge (Newton then starts from the last forces).
fn bonded_start_operator(c: Compliance, inc: &Increment, x: &mut [f64], modes: &[usize]) {
    let nc = inc.gap.len();
    let m = modes.len();
    let buffers = std::cell::RefCell::new((vec![0.0; 3 * nc], vec![0.0; 3 * nc]));
    // W_nn v, or M v (W's approximate inverse, or the diagonal's).
    let normal = |v: &[f64], out: &mut [f64], inverse: bool| {
        let (z, wz) = &mut *buffers.borrow_mut();
        z.iter_mut().for_each(|x| *x = 0.0);
        wz.iter_mut().for_each(|x| *x = 0.0);
        (0..nc).for_each(|i| z[3 * i] = v[i]);
        if !inverse {
            c.apply_w(z, 1.0, wz);
        } else if !c.approximate_inverse(z, wz) {
            (0..nc).for_each(|i| wz[3 * i] = z[3 * i] / c.w.block(i)[0][0]);
        }
        (0..nc).for_each(|i| out[i] = wz[3 * i]);
    };
    let g = |a: usize, i: usize| c.g[(3 * i, modes[a])];
    let gn: Vec<Vec<f64>> = (0..m).map(|a| (0..nc).map(|i| g(a, i)).collect()).collect();
    let minus_gn: Vec<Vec<f64>> = gn.iter().map(|col| col.iter().map(|v| -v).collect()).collect();
    let inverse = |v: &[f64], out: &mut [f64]| normal(v, out, true);
    let border = gmres::Bordered::new(minus_gn, gn, inverse);
    if border.singular() {
        return;
    }
    let apply = |v: &[f64], out: &mut [f64]| {
        normal(&v[..nc], &mut out[..nc], false);
        for a in 0..m {
            (0..nc).for_each(|i| out[i] -= g(a, i) * v[nc + a]);
            out[nc + a] = (0..nc).map(|i| g(a, i) * v[i]).sum();
        }
    };
    let precondition = |v: &[f64], out: &mut [f64]| border.apply(v, out, inverse);
    let rhs: Vec<f64> = (0..nc)
        .map(|i| inc.u_ext[3 * i] - inc.gap[i])
        .chain(modes.iter().map(|&j| inc.balance[j]))
        .collect();
    let r = gmres::gmres(
        apply,
        precondition,
        &rhs,
        gmres::GmresParams { restart: 80, max_cycles: 20, tolerance: 1e-10 },
    );
    if r.converged && r.x.iter().all(|v| v.is_finite()) {
        x[..3 * nc].iter_mut().for_each(|v| *v = 0.0);
        (0..nc).for_each(|i| x[3 * i] = r.x[i]);
        for (b, &j) in modes.iter().enumerate() {
            x[3 * nc + j] = r.x[nc + b];
        }
    }
}

/// At most this many chord steps an increment.
const MAX_CHORD_STEPS: usize = 10;

/// A chord step is taken when it brings `|H|` below this fraction of its value.
const CHORD_CONTRACTION: f64 = 0.5;

/// Solves `H(P, α) = 0` from the start `x = (P, α)` (3 per node, then one per rigid
/// mode; updated in place on success), with the buffers of `ws`.
///
/// With `frozen`, the factored system of an earlier increment (the same phase of the
/// previous load cycle), the increment first takes chord steps `x += z`, `J_f z = -H`:
/// each costs two triangular solves instead of an assembly and an LU, and is taken only
/// if it halves `|H|` (at most `MAX_CHORD_STEPS`). The first step that does not hands
/// over to the paper's Newton iteration from the last iterate. Convergence is the same
/// termination test either way.
pub fn solve(
    c: Compliance,
    laws: &[NodeLaw],
    inc: &Increment,
    x: &mut [f64],
    opts: &NewtonOptions,
    frozen: Option<&Frozen>,
    ws: &mut Workspace,
) -> Result<Converged, Box<Failure>> {
    let (n, nx) = (3 * laws.len(), 3 * laws.len() + inc.balance.len());
    debug_assert_eq!(x.len(), nx);
    zero_constrained(laws, x);
    if nx > n && (0..laws.len()).all(|i| x[3 * i] <= 0.0) {
        bonded_start(c, inc, x);
    }
    let test = Termination { tolerance: opts.tolerance, scale: start(c, laws, inc, x) };
    let u = contact_displacement(c, inc.u_ext, x);
    evaluate_all(laws, c, inc, x, &u, &mut ws.evals);
    ws.x_trial.resize(nx, 0.0);
    ws.u_trial.resize(n, 0.0);
    ws.direction.reset();
    let chord = frozen.filter(|_| opts.chord_steps);
    let iterate = Condensed { c, laws, inc, x, u, du: vec![], ws, forcing: 1e-2, chord };
    iterate_to(iterate, &test, opts)
}

/// The iterate of `solve`: `x = (P, α)`, its `u_c` and the evaluations in `ws`.
struct Condensed<'a, 'b> {
    c: Compliance<'b>,
    laws: &'a [NodeLaw],
    inc: &'a Increment<'b>,
    x: &'a mut [f64],
    u: Vec<f64>,
    /// The change of `u_c` along the direction.
    du: Vec<f64>,
    ws: &'a mut Workspace,
    /// The Krylov solve's least forcing term (see `direction`).
    forcing: f64,
    /// The system for chord steps, until the first chord step that is not taken.
    chord: Option<&'a Frozen>,
}

impl Formulation for Condensed<'_, '_> {
    fn residual(&self) -> f64 {
        self.ws.evals.norm()
    }
    fn force_norm(&self) -> f64 {
        norm(&self.x[..3 * self.laws.len()])
    }
    fn recheck(&mut self) -> f64 {
        self.u = contact_displacement(self.c, self.inc.u_ext, self.x);
        evaluate_all(self.laws, self.c, self.inc, self.x, &self.u, &mut self.ws.evals);
        self.ws.evals.norm()
    }
    fn shortcut(&mut self, report: &mut NewtonReport) -> bool {
        if let Some(f) = self.chord.filter(|_| report.chord_steps < MAX_CHORD_STEPS) {
            if self.chord_step(f) {
                report.chord_steps += 1;
                return true;
            }
        }
        self.chord = None;
        false
    }
    // Inexact Newton: the Krylov solve of a matrix-free direction to a relative residual
    // of `forcing` (1e-2 to start), relaxed to what brings |H| to a tenth of the
    // termination bound when that is looser, and tightened a hundredfold for the rest of
    // the increment whenever the line search had to cut a step more than three times
    // (`take_trial`; the alternatives measured: `docs/solver-measurements.md`).
    fn direction(&mut self, report: &mut NewtonReport, bound: f64, hnorm: f64) -> bool {
        let Workspace { direction: d, evals, .. } = &mut *self.ws;
        d.forcing = (0.1 * bound / hnorm).clamp(self.forcing, 0.1);
        let na = d.direction(self.c, self.laws, self.inc, self.x, &self.u, evals);
        report.max_active_rows = report.max_active_rows.max(na);
        report.krylov_iterations += d.krylov_iterations;
        if d.z.iter().any(|v| !v.is_finite()) {
            return false;
        }
        self.du = d.du.take().unwrap_or_else(|| direction_displacement(self.c, &d.z));
        true
    }
    fn trial(&mut self, alpha: f64) -> f64 {
        let Workspace { direction: d, trial, x_trial, u_trial, .. } = &mut *self.ws;
        for (t, (a, z)) in x_trial.iter_mut().zip(self.x.iter().zip(&d.z)) {
            *t = a + alpha * z;
        }
        for (t, (a, du)) in u_trial.iter_mut().zip(self.u.iter().zip(&self.du)) {
            *t = a + alpha * du;
        }
        evaluate_all(self.laws, self.c, self.inc, x_trial, u_trial, trial);
        0.5 * trial.norm().powi(2)
    }
    fn take_trial(&mut self, reductions: usize) {
        if reductions > 3 {
            self.forcing = (self.forcing * 1e-2).max(1e-12);
        }
        self.take();
    }
    fn evaluations(&self) -> &Evaluations {
        &self.ws.evals
    }
    fn converged(self, report: NewtonReport, threshold: f64) -> Converged {
        Converged {
            report,
            status: self.ws.evals.nodes.iter().map(|e| e.status).collect(),
            u: self.u,
            threshold,
            jacobian: self.ws.direction.factored.take(),
        }
    }
}

impl Condensed<'_, '_> {
    /// The trial becomes the iterate.
    fn take(&mut self) {
        let ws = &mut *self.ws;
        self.x.copy_from_slice(&ws.x_trial);
        std::mem::swap(&mut self.u, &mut ws.u_trial);
        std::mem::swap(&mut ws.evals, &mut ws.trial);
    }

    /// A chord step with the system `f`: taken (the iterate updated) when it brings `|H|`
    /// below `CHORD_CONTRACTION` of its value.
    fn chord_step(&mut self, f: &Frozen) -> bool {
        let Workspace { direction: d, evals, .. } = &mut *self.ws;
        if !d.chord(f, self.c, evals) || d.z.iter().any(|v| !v.is_finite()) {
            return false;
        }
        let du = d.du.take().unwrap_or_else(|| direction_displacement(self.c, &d.z));
        let Workspace { direction: d, trial, x_trial, u_trial, evals } = &mut *self.ws;
        x_trial.iter_mut().zip(self.x.iter().zip(&d.z)).for_each(|(t, (a, z))| *t = a + z);
        u_trial.iter_mut().zip(self.u.iter().zip(&du)).for_each(|(t, (a, d))| *t = a + d);
        evaluate_all(self.laws, self.c, self.inc, x_trial, u_trial, trial);
        if !(trial.norm() <= CHORD_CONTRACTION * evals.norm()) {
            return false;
        }
        self.take();
        true
    }
}
