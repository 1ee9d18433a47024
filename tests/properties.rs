//! Property-based tests of the promise "an increment that returns OK satisfies the
//! contact laws": thousands of random small models through the Rust API (1 to 8
//! contact nodes on a random SPD `K` with coupling and interior DOFs, random rotated
//! left- and right-handed frames, random constrained components, random gaps and
//! weights, mu 0 to 2, wear 0 to strong, random foundation paths with reversals and
//! random body loads). After every accepted increment the conditions are checked with
//! the displacement the library reports (`Bulk::displacement`, the full field):
//!
//! - equilibrium `K u + Cᵀ P = F` to 1e-9 of `|F| + |Cᵀ P|`;
//! - no penetration: gap `g0 + w - d_n - n·u >= -TOL_U`;
//! - `P_n >= -TOL_F`; complementarity: `P_n > TOL_F` implies `|gap| <= TOL_U`;
//! - Coulomb: `|P_T| <= mu P_n + TOL_F`; a node slipping more than `TOL_U` has
//!   `P_T = mu P_n ū/|ū|` within `TOL_F` and the angle `1e-9 U / |ū|` that Newton's
//!   tolerance leaves; a node strictly inside the cone does not slip;
//! - Archard: `w - w̄ = (k/I) P_n |ū|` with `ū` from the reported displacements, to
//!   `TOL_U`, or in 70 % of the cases (the default) `WearRule::Trapezoidal`'s mean of the
//!   start's and the end's `P_n` (a node that opened: at most that); under the default
//!   `Entry::Interpolated` (70 % of the cases) a node that closed wears at most that (the
//!   share after it touched); wear never negative;
//! - the increment's report adds up to the state's change: worn volume `sum I_i Δw_i`
//!   and friction work, to 1e-9. A quarter of the wearing cases take adaptive
//!   increments (`Stepping::Adaptive`, accuracy 1e-2 to 0.5), 30 % may cut a failed increment; an
//!   increment solved in sub-increments is checked on the state's conditions
//!   (equilibrium, gap, complementarity, cone, wear growing) but not on the slip
//!   direction or Archard over the whole increment, which hold per sub-increment.
//!
//! A third of the cases take Newton's relative tolerance from 1e-12 to 1e-8 (the checks'
//! tolerances below scale with it above 1e-10), and a third the automatic penalty
//! times 1e-12 ... 1e12: their OK steps
//! must satisfy the same laws (displacements to the library's slack, below), and many
//! of their increments fail cleanly instead (Newton's iteration limit, a rejection that
//! names the penalty).
//!
//! `TOL_U = 1e-8 U` and `TOL_F = 1e-8 K_max U` with `U` the case's displacement scale
//! (largest foundation motion or gap) and `K_max` the largest diagonal of K: 100 times
//! Newton's relative tolerance 1e-10, leaving room for the round-off of recovering `u`
//! through `K^-1` (the cases keep cond(K) below about 1e3). Under a penalty `rho = r
//! W_ii < 1`, `TOL_U` grows by `1 / rho`, at most 1e3: the library judges displacements
//! to `tol_f / r`, at most `DISPLACEMENT_SLACK = 1e3` times `tol_f W_ii`.
//! Slip across a constrained direction (a symmetry plane) is not slip of the model and
//! carries no force: the checks project it out, as the library does.
//!
//! An increment that fails must be a clear error with the state unchanged. A checkpoint
//! taken after the first increment, restored into a freshly built solver, continues
//! bit-identically. Models the
//! library must refuse (a constrained component along a node's normal) must be refused
//! with a message naming the node.
//!
//! Seeded and reproducible: `FRETTING_PROPTEST_SEED` (default fixed) and
//! `FRETTING_PROPTEST_CASES` (default 3000; a longer run: 100000). A failing case
//! prints its own seed, the first failing increment and the model's data;
//! `FRETTING_PROPTEST_CASE=<case seed>` reruns that case alone.
// The checks index a node's frames, gaps, forces and wear by one node index, as the laws do.
#![allow(clippy::needless_range_loop)]
mod common;
use common::Rng;
use fretting::bulk::Bulk;
use fretting::condense::Condensation;
use fretting::csr::{Storage, SymmetricCsr};
use fretting::newton::Tolerance;
use fretting::state::{Foundation, State};
use fretting::stepping::{
    Entry, Load, Penalty, Solver, SolverOptions, Stepping, Tribology, WearRule,
};

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
/// `v` minus its components along the unit vectors `along`, normalised.
fn orthogonal(v: [f64; 3], along: &[[f64; 3]]) -> [f64; 3] {
    let mut w = v;
    for a in along {
        let d = dot(w, *a);
        for k in 0..3 {
            w[k] -= d * a[k];
        }
    }
    let n = norm(w);
    w.map(|x| x / n)
}
fn axis(k: usize) -> [f64; 3] {
    let mut e = [0.0; 3];
    e[k] = 1.0;
    e
}

/// A random model and its loading.
#[derive(Debug, Clone)]
struct Case {
    n_dofs: usize,
    /// Dense symmetric K (row-major).
    k: Vec<f64>,
    node_dofs: Vec<[Option<usize>; 3]>,
    frames: Vec<[[f64; 3]; 3]>,
    gaps: Vec<f64>,
    weights: Vec<f64>,
    mu: f64,
    wear: f64,
    /// `WearRule::Trapezoidal` (the default) instead of the paper's implicit rule.
    trapezoidal: bool,
    /// `Entry::Interpolated` (the default) instead of the paper's entry.
    interpolated: bool,
    storage: Storage,
    /// Per increment: foundation and external load (None: no load).
    path: Vec<(Foundation, Option<Vec<f64>>)>,
    /// A constrained component has a part along its node's normal: must be refused.
    must_refuse: Option<usize>,
    scale_u: f64,
    /// Adaptive increments (`Stepping::Adaptive`) and cutting of failed ones.
    stepping: Stepping,
    max_cuts: usize,
    /// The augmentation parameters: the automatic ones times this.
    penalty_factor: f64,
    /// Newton's relative tolerance.
    tolerance: f64,
}

fn case(rng: &mut Rng) -> Case {
    let nc = 1 + rng.below(8);
    let mut node_dofs = vec![];
    let mut frames = vec![];
    let mut n_dofs = 0;
    let mut must_refuse = None;
    for i in 0..nc {
        // Constrained global components: none (60 %), one (30 %), two (10 %).
        let roll = rng.unit();
        let constrained: Vec<usize> = if roll < 0.6 {
            vec![]
        } else if roll < 0.9 {
            vec![rng.below(3)]
        } else {
            let skip = rng.below(3);
            (0..3).filter(|&x| x != skip).collect()
        };
        let e: Vec<[f64; 3]> = constrained.iter().map(|&x| axis(x)).collect();
        // The normal lies in the free subspace (a symmetry plane through it), except in
        // a few cases that the library must refuse.
        let bad = !constrained.is_empty() && rng.chance(0.1);
        let n = if bad {
            rng.normal3()
        } else if e.len() == 2 {
            orthogonal(axis(3 - constrained[0] - constrained[1]), &[]).map(|x| {
                if rng.chance(0.5) {
                    -x
                } else {
                    x
                }
            })
        } else {
            orthogonal(rng.normal3(), &e)
        };
        if bad
            && e.iter().any(|a| dot(*a, n).abs() > fretting::condense::NORMAL_CONSTRAINT_TOLERANCE)
        {
            must_refuse.get_or_insert(i);
        }
        let t = orthogonal(rng.normal3(), &[n]);
        let o = cross(n, t);
        let o = if rng.chance(0.5) { o } else { o.map(|x| -x) };
        frames.push([n, t, o]);
        let mut d = [None; 3];
        for (x, dx) in d.iter_mut().enumerate() {
            if !constrained.contains(&x) {
                *dx = Some(n_dofs);
                n_dofs += 1;
            }
        }
        node_dofs.push(d);
    }
    // Interior DOFs, then shuffle the numbering so contact DOFs are not last.
    n_dofs += rng.below(7);
    let mut perm: Vec<usize> = (0..n_dofs).collect();
    for a in (1..n_dofs).rev() {
        perm.swap(a, rng.below(a + 1));
    }
    for d in node_dofs.iter_mut().flatten().flatten() {
        *d = perm[*d];
    }
    // SPD K = s (A Aᵀ / m + I): coupled, cond(K) below about 1 + m.
    let s = 10f64.powf(rng.range(8.0, 10.0));
    let m = n_dofs;
    let a: Vec<f64> = (0..n_dofs * m).map(|_| rng.range(-1.0, 1.0)).collect();
    let mut k = vec![0.0; n_dofs * n_dofs];
    for r in 0..n_dofs {
        for c in 0..n_dofs {
            let v: f64 = (0..m).map(|j| a[r * m + j] * a[c * m + j]).sum::<f64>() / m as f64;
            k[r * n_dofs + c] = s * (v + if r == c { 1.0 } else { 0.0 });
        }
    }
    let scale_u = 1e-5;
    let gaps = (0..nc).map(|_| rng.range(-0.3, 1.0) * scale_u).collect();
    let weights = (0..nc).map(|_| 10f64.powf(rng.range(-5.0, -3.0))).collect();
    let mu = if rng.chance(0.2) { 0.0 } else { rng.range(0.0, 2.0) };
    // Archard k: none, mild or strong (a wear increment of up to ~10 % of the motion).
    let wear = match rng.below(3) {
        0 => 0.0,
        1 => 10f64.powf(rng.range(-14.0, -11.0)),
        _ => 10f64.powf(rng.range(-11.0, -9.0)),
    };
    let storage = if rng.chance(0.5) { Storage::Full } else { Storage::Upper };
    let trapezoidal = rng.chance(0.7);
    let steps = 5 + rng.below(20);
    let mut f = Foundation::default();
    let mut load: Option<Vec<f64>> = None;
    let mut path = vec![];
    for _ in 0..steps {
        // Random walk with reversals; indentation kept within about twice the gaps.
        f.d_n = (f.d_n + rng.range(-0.6, 1.0) * 0.4 * scale_u).clamp(-0.5 * scale_u, 2.0 * scale_u);
        f.d_t += rng.range(-1.0, 1.0) * 0.5 * scale_u;
        f.d_o += rng.range(-1.0, 1.0) * 0.5 * scale_u;
        if rng.chance(0.3) {
            load = if rng.chance(0.3) {
                None
            } else {
                Some((0..n_dofs).map(|_| rng.range(-1.0, 1.0) * 0.3 * s * scale_u).collect())
            };
        }
        path.push((f, load.clone()));
    }
    // Drawn last, so that the models above are those of the seeds before these options.
    let stepping = match (wear > 0.0 && rng.chance(0.25)).then(|| 10f64.powf(rng.range(-2.0, -0.3)))
    {
        Some(accuracy) => Stepping::Adaptive { accuracy },
        None => Stepping::Fixed,
    };
    let max_cuts = if rng.chance(0.3) { 3 } else { 0 };
    let interpolated = rng.chance(0.7);
    // A third of the cases: the automatic penalty times 1e-12 ... 1e12.
    let penalty_factor =
        if rng.chance(1.0 / 3.0) { 10f64.powf(rng.range(-12.0, 12.0)) } else { 1.0 };
    // A third of the cases: Newton's relative tolerance 1e-12 ... 1e-8 (default 1e-10).
    let tolerance = if rng.chance(1.0 / 3.0) { 10f64.powf(rng.range(-12.0, -8.0)) } else { 1e-10 };
    Case {
        n_dofs,
        k,
        node_dofs,
        frames,
        gaps,
        weights,
        mu,
        wear,
        trapezoidal,
        interpolated,
        storage,
        path,
        must_refuse,
        scale_u,
        stepping,
        max_cuts,
        penalty_factor,
        tolerance,
    }
}

/// The CSR arrays of the case's K (0-based), full or upper as the case says.
fn csr(c: &Case) -> (Vec<i64>, Vec<i64>, Vec<f64>) {
    let (mut rp, mut ci, mut v) = (vec![0i64], vec![], vec![]);
    for r in 0..c.n_dofs {
        for col in 0..c.n_dofs {
            if c.storage == Storage::Full || col >= r {
                ci.push(col as i64);
                v.push(c.k[r * c.n_dofs + col]);
            }
        }
        rp.push(ci.len() as i64);
    }
    (rp, ci, v)
}

fn build(c: &Case) -> fretting::Result<Solver> {
    let (rp, ci, v) = csr(c);
    let k = SymmetricCsr::from_raw(c.n_dofs, &rp, &ci, &v, c.storage, 0)?;
    let cond = Condensation::new(k.matrix(), c.node_dofs.clone(), c.frames.clone(), None, vec![])?;
    let wear_rule = if c.trapezoidal { WearRule::Trapezoidal } else { WearRule::Implicit };
    let entry = if c.interpolated { Entry::Interpolated } else { Entry::Increment };
    // The automatic penalty of a surface of at most 8 nodes is r_i = 1 / W_ii.
    let penalty = match c.penalty_factor {
        1.0 => Penalty::Automatic,
        f => Penalty::ScaleFree(f),
    };
    let mut opts = SolverOptions {
        wear_rule,
        entry,
        stepping: c.stepping,
        max_cuts: c.max_cuts,
        penalty,
        ..Default::default()
    };
    opts.newton.tolerance = Tolerance::Relative(c.tolerance);
    Solver::new(
        Bulk::Fe(cond),
        c.gaps.clone(),
        c.weights.clone(),
        Tribology { mu: c.mu, wear: c.wear },
        opts,
    )
}

/// The node's displacement (n, t, o) in its frame from the full field `u`.
fn frame_displacement(c: &Case, u: &[f64], i: usize) -> [f64; 3] {
    let g: [f64; 3] = std::array::from_fn(|x| c.node_dofs[i][x].map_or(0.0, |d| u[d]));
    c.frames[i].map(|row| dot(row, g))
}

/// Unit tangential direction (in (t, o) components) in which node `i` may slip, when a
/// constrained component lies in its tangent plane.
fn free_tangent(c: &Case, i: usize) -> Option<[f64; 2]> {
    let con: Vec<usize> = (0..3).filter(|&x| c.node_dofs[i][x].is_none()).collect();
    match con.len() {
        1 => {
            let e = axis(con[0]);
            let (ct, co) = (dot(c.frames[i][1], e), dot(c.frames[i][2], e));
            let n = ct.hypot(co);
            Some([-co / n, ct / n])
        }
        _ => None,
    }
}

/// Checks one accepted increment; returns the first violation.
fn check(
    c: &Case,
    s: &Solver,
    k: usize,
    prev_u: &[[f64; 3]],
    prev_d: Foundation,
    prev: &State,
    f_scale: f64,
) -> Result<Vec<[f64; 3]>, String> {
    // Below r W_ii = 1, the library judges displacements to tol_f / r, at most 1e3 times
    // tol_f W_ii (`DISPLACEMENT_SLACK`): the same factor here.
    let slack = (1.0 / c.penalty_factor).clamp(1.0, 1e3) * (c.tolerance / 1e-10).max(1.0);
    let (tol_u, tol_f) =
        (1e-8 * c.scale_u * slack, 1e-8 * f_scale * (c.tolerance / 1e-10).max(1.0));
    // The increment's report adds up to the change of the state: worn volume sum I_i Δw_i
    // and friction work (adaptive and cut increments keep only the accepted path's).
    let (st, r) = (s.state(), &s.state().last);
    let dv: f64 = (0..c.node_dofs.len()).map(|i| c.weights[i] * (st.wear[i] - prev.wear[i])).sum();
    let dd = st.dissipation - prev.dissipation;
    // To round-off: 1e-9 of the change, or of the totals from whose differences it comes.
    let total: f64 = (0..c.node_dofs.len()).map(|i| c.weights[i] * st.wear[i]).sum();
    if (r.worn_volume - dv).abs() > 1e-9 * (dv.abs() + 1e-3 * total) + 1e-300
        || (r.dissipation - dd).abs() > 1e-9 * (dd.abs() + 1e-3 * st.dissipation.abs()) + 1e-300
    {
        return Err(format!("the report's worn volume {:e} m^3 and work {:e} J are not the state's changes {dv:e} m^3 and {dd:e} J", r.worn_volume, r.dissipation));
    }
    // An increment solved in sub-increments obeys the laws in each; over the whole
    // increment only the state's conditions are checked (not slip direction or Archard).
    let whole = r.substeps == 1;
    let (f, load) = &c.path[k];
    let fv = load.clone().unwrap_or_else(|| vec![0.0; c.n_dofs]);
    let u = s.displacement(&fv).map_err(|e| e.to_string())?;
    // Equilibrium K u + Cᵀ P = F.
    let mut r: Vec<f64> = (0..c.n_dofs)
        .map(|a| (0..c.n_dofs).map(|b| c.k[a * c.n_dofs + b] * u[b]).sum::<f64>() - fv[a])
        .collect();
    let mut scale = fv.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for i in 0..c.node_dofs.len() {
        for x in 0..3 {
            if let Some(d) = c.node_dofs[i][x] {
                let ct: f64 = (0..3).map(|a| c.frames[i][a][x] * st.p[3 * i + a]).sum();
                r[d] += ct;
                scale = scale.max(ct.abs());
            }
        }
    }
    if let Some(a) = (0..c.n_dofs).find(|&a| r[a].abs() > 1e-9 * scale.max(1e-300)) {
        return Err(format!("equilibrium row {a}: residual {:e} of {scale:e}", r[a]));
    }
    let mut now = vec![];
    for i in 0..c.node_dofs.len() {
        let un = frame_displacement(c, &u, i);
        now.push(un);
        let (pn, pt) = (st.p[3 * i], [st.p[3 * i + 1], st.p[3 * i + 2]]);
        let w = st.wear[i];
        let gap = c.gaps[i] + w - f.d_n - un[0];
        if gap < -tol_u {
            return Err(format!("node {i} penetrates by {:e} m (P_n = {pn:e})", -gap));
        }
        if pn < -tol_f {
            return Err(format!("node {i} has P_n = {pn:e} < 0"));
        }
        if pn > tol_f && gap > tol_u {
            return Err(format!("node {i} is open by {gap:e} m but carries P_n = {pn:e}"));
        }
        let ptn = pt[0].hypot(pt[1]);
        let cone = c.mu * pn.max(0.0);
        if ptn > cone + tol_f {
            return Err(format!("node {i}: |P_T| = {ptn:e} exceeds mu P_n = {cone:e}"));
        }
        // Slip increment from the reported displacements, relative to the foundation.
        let mut slip = [
            (un[1] - f.d_t) - (prev_u[i][1] - prev_d.d_t),
            (un[2] - f.d_o) - (prev_u[i][2] - prev_d.d_o),
        ];
        if let Some(e) = free_tangent(c, i) {
            let along = slip[0] * e[0] + slip[1] * e[1];
            slip = [along * e[0], along * e[1]];
        } else if (0..3).filter(|&x| c.node_dofs[i][x].is_none()).count() == 2 {
            slip = [0.0, 0.0];
        }
        let sn = slip[0].hypot(slip[1]);
        if std::env::var_os("FRETTING_PROPTEST_DEBUG").is_some() {
            eprintln!(
                "   u reported {un:?} u lib {:?} ext {:?}",
                &st.u[3 * i..3 * i + 3],
                &st.external.u[3 * i..3 * i + 3]
            );
            eprintln!("inc {k} node {i}: pn {pn:e} pt {pt:?} cone {cone:e} slip {slip:?} lib slip {:?} status {:?} gap {gap:e} free {:?}", st.last_slip[i], st.status[i], &s.laws()[i].free);
        }
        if whole && sn > tol_u && pn > tol_f {
            let dev = (pt[0] - cone * slip[0] / sn).hypot(pt[1] - cone * slip[1] / sn);
            // Newton's tolerance leaves the direction of P_T an angle of about
            // (1e-10 U) / |ū| against ū (see laws::NodeLaw::violation).
            if dev > tol_f + cone * 1e-9 * slack * c.scale_u / sn {
                return Err(format!("node {i} slips by {sn:e} m but P_T = {pt:?} is not mu P_n along the slip (deviation {dev:e})"));
            }
        }
        if whole && ptn < cone - tol_f && sn > tol_u {
            return Err(format!(
                "node {i} slips by {sn:e} m inside the friction cone (|P_T| = {ptn:e} < {cone:e})"
            ));
        }
        // Archard with the end's P_n, or the mean of the start's and the end's; a node that
        // opened wears at most its start's half over the increment (the share before it opened).
        let (dw, p0) = (w - prev.wear[i], prev.p[3 * i].max(0.0));
        let archard = c.wear / c.weights[i]
            * if c.trapezoidal { 0.5 * (p0 + pn.max(0.0)) } else { pn.max(0.0) }
            * sn;
        let opened = c.trapezoidal && pn <= tol_f && p0 > tol_f;
        let closed = c.interpolated && pn > tol_f && p0 <= tol_f;
        if w < 0.0
            || dw < -1e-3 * tol_u
            || (whole
                && !(opened || closed)
                && (dw - archard).abs() > 1e-6 * archard + 1e-3 * tol_u)
            || (whole && (opened || closed) && dw > archard * (1.0 + 1e-6) + 1e-3 * tol_u)
        {
            return Err(format!(
                "node {i}: wear gap {w:e} m, increment {dw:e} m, Archard ({}) gives {archard:e} m",
                if c.trapezoidal { "trapezoidal" } else { "implicit" }
            ));
        }
    }
    Ok(now)
}

/// Runs one case; Err is a description of the first broken promise. `kinds` counts
/// the failures of increments by kind.
fn run(
    c: &Case,
    kinds: &mut std::collections::BTreeMap<String, usize>,
) -> Result<(usize, usize), String> {
    let mut s = match build(c) {
        Ok(s) => s,
        Err(e) => {
            return match c.must_refuse {
                Some(i) if e.key() == Some(&format!("frames[{i}]")) => Ok((0, 0)),
                Some(i) => Err(format!("refused, but the error does not name frames[{i}]: {e}")),
                None => Err(format!("a valid model was refused: {e}")),
            };
        }
    };
    if let Some(i) = c.must_refuse {
        return Err(format!(
            "node {i} has a constrained component along its normal, but the model was accepted"
        ));
    }
    let kmax = (0..c.n_dofs).map(|a| c.k[a * c.n_dofs + a]).fold(0.0, f64::max);
    let f_scale = kmax * c.scale_u;
    let mut prev_u = vec![[0.0; 3]; c.node_dofs.len()];
    let mut prev_d = Foundation::default();
    let (mut ok, mut failed) = (0, 0);
    for (k, (f, load)) in c.path.iter().enumerate() {
        let before = s.state().clone();
        let r = match load {
            Some(fv) => s.step(1.0, Load::Force(fv), *f).map(|_| ()),
            None => s.step(1.0, Load::Patterns(&[]), *f).map(|_| ()),
        };
        match r {
            Ok(()) => {
                ok += 1;
                prev_u = check(c, &s, k, &prev_u, prev_d, &before, f_scale)
                    .map_err(|e| format!("increment {k}: {e}"))?;
                prev_d = *f;
            }
            Err(e) => {
                failed += 1;
                if s.state() != &before {
                    return Err(format!("increment {k} failed ({e}) and changed the state"));
                }
                let Some(f) = e.failure() else {
                    return Err(format!(
                        "increment {k} failed with a non-convergence error of the wrong kind: {e}"
                    ));
                };
                *kinds.entry(format!("{:?}", f.kind)).or_default() += 1;
                // Keep going from the untouched state: the next increment starts from it.
            }
        }
    }
    // Checkpoint round trip: restoring the image taken after the first increment and
    // running the rest again ends bit-identical to the run that never stopped.
    let mut again = build(c).map_err(|e| e.to_string())?;
    let mut image = None;
    for (k, (f, load)) in c.path.iter().enumerate() {
        if k == 1 {
            let bytes = again.save(&[]);
            let mut fresh = build(c).map_err(|e| e.to_string())?;
            fresh
                .restore(&bytes, 0)
                .map_err(|e| format!("restoring a checkpoint of this model: {e}"))?;
            if fresh.state() != again.state() {
                return Err("a restored checkpoint differs from the state it was taken of".into());
            }
            image = Some(fresh);
        }
        let step = |s: &mut Solver| match load {
            Some(fv) => s.step(1.0, Load::Force(fv), *f).map(|_| ()),
            None => s.step(1.0, Load::Patterns(&[]), *f).map(|_| ()),
        };
        let r = step(&mut again).is_ok();
        if let Some(fresh) = image.as_mut() {
            if step(fresh).is_ok() != r || fresh.state() != again.state() {
                return Err(format!("increment {k} after a checkpoint round trip differs from the uninterrupted run"));
            }
        }
    }
    if again.state() != s.state() {
        return Err("the same run twice gave different states".into());
    }
    Ok((ok, failed))
}

/// What a share of the cases found.
#[derive(Default)]
struct Tally {
    increments: usize,
    failed: usize,
    refused: usize,
    default_increments: usize,
    default_failed: usize,
    failure_kinds: std::collections::BTreeMap<String, usize>,
    broken: Vec<(u64, String, Case)>,
}

fn tally(seeds: &[u64]) -> Tally {
    let mut t = Tally::default();
    for &case_seed in seeds {
        let c = case(&mut Rng(case_seed));
        match run(&c, &mut t.failure_kinds) {
            Ok((0, 0)) => t.refused += 1,
            Ok((o, f)) => {
                t.increments += o;
                t.failed += f;
                if c.penalty_factor == 1.0 && c.tolerance == 1e-10 {
                    t.default_increments += o;
                    t.default_failed += f;
                }
            }
            Err(e) => t.broken.push((case_seed, e, c)),
        }
    }
    t
}

#[test]
fn every_accepted_increment_satisfies_the_contact_laws() {
    let seed: u64 = std::env::var("FRETTING_PROPTEST_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20261214);
    let cases: usize =
        std::env::var("FRETTING_PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(3000);
    let (mut increments, mut failed, mut refused) = (0, 0, 0);
    let (mut default_increments, mut default_failed) = (0, 0);
    let mut failure_kinds = std::collections::BTreeMap::new();
    let mut broken = vec![];
    let one: Option<u64> =
        std::env::var("FRETTING_PROPTEST_CASE").ok().and_then(|v| v.parse().ok());
    let seeds: Vec<u64> = match one {
        Some(s) => vec![s],
        None => (0..cases)
            .map(|n| seed.wrapping_add(n as u64).wrapping_mul(0x9E3779B97F4A7C15) | 1)
            .collect(),
    };
    // The cases run on every core (each case is independent and seeded on its own), so
    // the one test of this binary does not leave the others idle.
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = seeds.len().div_ceil(threads).max(1);
    let tallies: Vec<_> = std::thread::scope(|scope| {
        let workers: Vec<_> =
            seeds.chunks(chunk).map(|part| scope.spawn(move || tally(part))).collect();
        workers.into_iter().map(|w| w.join().expect("a worker panicked")).collect()
    });
    for t in tallies {
        increments += t.increments;
        failed += t.failed;
        refused += t.refused;
        default_increments += t.default_increments;
        default_failed += t.default_failed;
        broken.extend(t.broken);
        for (k, n) in t.failure_kinds {
            *failure_kinds.entry(k).or_insert(0) += n;
        }
    }
    eprintln!("{cases} random models (seed {seed}): {increments} accepted increments checked, {failed} increments failed cleanly {failure_kinds:?}, {refused} models refused; under the automatic penalty {default_failed} of {} increments failed", default_increments + default_failed);
    let mut kinds = std::collections::BTreeMap::<String, usize>::new();
    for (_, e, _) in &broken {
        let k: String = e
            .split(':')
            .nth(1)
            .unwrap_or(e)
            .split_whitespace()
            .filter(|w| !w.chars().any(|c| c.is_ascii_digit()))
            .take(6)
            .collect::<Vec<_>>()
            .join(" ");
        *kinds.entry(k).or_default() += 1;
    }
    for (k, n) in &kinds {
        eprintln!("  {n} x {k}");
    }
    if one.is_none() && cases >= 100 {
        // The run must have exercised what it checks: most models run (the generator
        // makes about one in seven with a constrained normal component, to be refused;
        // measured 442 of 3000), each for several increments (measured 12.5 per model
        // run), and clean failures stay rare (measured 4 of 37,449 increments).
        let ran = cases - refused;
        assert!(refused > 0 && refused * 4 < cases, "{refused} of {cases} models refused");
        assert!(increments >= 8 * ran, "{increments} increments over {ran} models");
        // Under the automatic penalty; extreme ones fail more (measured below).
        let all = default_increments + default_failed;
        assert!(default_failed * 200 <= all, "{default_failed} of {all} failed");
    }
    if let Some((case_seed, e, c)) = broken.first() {
        panic!(
            "{} of {cases} cases broke a promise; the first (rerun alone with FRETTING_PROPTEST_CASE={case_seed}): {e}\nmodel: {c:?}",
            broken.len()
        );
    }
}
