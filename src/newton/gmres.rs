//! Restarted GMRES with right preconditioning, on operators given as closures
//! (`y = A x` and `y = M^-1 x`), so that the matrix may be dense, sparse or matrix-free.

/// Parameters of a solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmresParams {
    /// Krylov vectors per cycle.
    pub restart: usize,
    /// Cycles before giving up.
    pub max_cycles: usize,
    /// Stop when `|b - A x| <= tolerance |b|`.
    pub tolerance: f64,
}

impl Default for GmresParams {
    fn default() -> Self {
        GmresParams { restart: 60, max_cycles: 10, tolerance: 1e-12 }
    }
}

/// The outcome of a solve.
#[derive(Debug, Clone, PartialEq)]
pub struct GmresResult {
    pub x: Vec<f64>,
    /// Products with `A`.
    pub iterations: usize,
    /// `|b - A x| / |b|` at `x` (recomputed, not the recurrence's estimate).
    pub relative_residual: f64,
    pub converged: bool,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// Solves `A x = b` from `x = 0`.
pub fn gmres(
    apply: impl Fn(&[f64], &mut [f64]),
    precondition: impl Fn(&[f64], &mut [f64]),
    b: &[f64],
    params: GmresParams,
) -> GmresResult {
    let k = b.len();
    let restart = params.restart.max(1);
    let b_norm = norm(b);
    let mut x = vec![0.0; k];
    if b_norm == 0.0 {
        return GmresResult { x, iterations: 0, relative_residual: 0.0, converged: true };
    }
    let mut iterations = 0;
    let mut r = vec![0.0; k];
    let mut w = vec![0.0; k];
    let mut mz = vec![0.0; k];
    let residual = |x: &[f64], r: &mut [f64]| {
        apply(x, r);
        r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
        norm(r)
    };
    let mut h = vec![0.0; (restart + 1) * restart];
    let at = |row: usize, col: usize| row + (restart + 1) * col;
    for _cycle in 0..params.max_cycles {
        let beta = residual(&x, &mut r);
        if beta <= params.tolerance * b_norm {
            return GmresResult {
                x,
                iterations,
                relative_residual: beta / b_norm,
                converged: true,
            };
        }
        let mut v: Vec<Vec<f64>> = vec![r.iter().map(|ri| ri / beta).collect()];
        h.iter_mut().for_each(|x| *x = 0.0);
        let (mut cs, mut sn) = (vec![0.0; restart], vec![0.0; restart]);
        let mut g = vec![0.0; restart + 1];
        g[0] = beta;
        let mut used = 0;
        for it in 0..restart {
            precondition(&v[it], &mut mz);
            apply(&mz, &mut w);
            iterations += 1;
            for (a, va) in v.iter().enumerate() {
                let d = dot(&w, va);
                h[at(a, it)] = d;
                w.iter_mut().zip(va).for_each(|(wi, vi)| *wi -= d * vi);
            }
            let wn = norm(&w);
            h[at(it + 1, it)] = wn;
            for a in 0..it {
                let t = cs[a] * h[at(a, it)] + sn[a] * h[at(a + 1, it)];
                h[at(a + 1, it)] = -sn[a] * h[at(a, it)] + cs[a] * h[at(a + 1, it)];
                h[at(a, it)] = t;
            }
            let d = h[at(it, it)].hypot(h[at(it + 1, it)]);
            if d == 0.0 {
                return GmresResult {
                    x,
                    iterations,
                    relative_residual: f64::NAN,
                    converged: false,
                };
            }
            cs[it] = h[at(it, it)] / d;
            sn[it] = h[at(it + 1, it)] / d;
            h[at(it, it)] = d;
            h[at(it + 1, it)] = 0.0;
            g[it + 1] = -sn[it] * g[it];
            g[it] *= cs[it];
            used = it + 1;
            if g[it + 1].abs() <= params.tolerance * b_norm || wn == 0.0 {
                break;
            }
            v.push(w.iter().map(|wi| wi / wn).collect());
        }
        // Back substitution for the Krylov coefficients, then x += M^-1 V y.
        let mut y = vec![0.0; used];
        for a in (0..used).rev() {
            y[a] = (g[a] - (a + 1..used).map(|c| h[at(a, c)] * y[c]).sum::<f64>()) / h[at(a, a)];
        }
        let mut update = vec![0.0; k];
        for (ya, va) in y.iter().zip(&v) {
            update.iter_mut().zip(va).for_each(|(u, vi)| *u += ya * vi);
        }
        precondition(&update, &mut mz);
        x.iter_mut().zip(&mz).for_each(|(xi, zi)| *xi += zi);
    }
    let rel = residual(&x, &mut r) / b_norm;
    GmresResult {
        x,
        iterations,
        relative_residual: rel,
        converged: rel <= params.tolerance.max(1e-10),
    }
}

/// The block-LU preconditioner of a bordered system `[[A, B], [C^T, 0]]` (the balance
/// rows of rigid modes or force-driven directions, m of them) from an approximate
/// inverse M of `A`: `y_P = M v_P`, `y_b = S^-1 (v_b - C^T y_P)` with the Schur
/// complement `S = -C^T M B` (m x m), then `y_P -= M B y_b`. A singular S makes every
/// border value NaN (the direction is then refused).
pub(crate) struct Bordered {
    /// `M B`, one column per border.
    mb: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>,
    s_inverse: nalgebra::DMatrix<f64>,
}

impl Bordered {
    /// From the columns of `B` and `C` (length n each) and `m_apply(v, out)`: `out = M v`.
    pub fn new(
        b: Vec<Vec<f64>>,
        c: Vec<Vec<f64>>,
        m_apply: impl Fn(&[f64], &mut [f64]),
    ) -> Bordered {
        let mb: Vec<Vec<f64>> = b
            .iter()
            .map(|col| {
                let mut out = vec![0.0; col.len()];
                m_apply(col, &mut out);
                out
            })
            .collect();
        let m = mb.len();
        let s = nalgebra::DMatrix::<f64>::from_fn(m, m, |a, k| -dot(&c[a], &mb[k]));
        let s_inverse =
            s.try_inverse().unwrap_or_else(|| nalgebra::DMatrix::from_element(m, m, f64::NAN));
        Bordered { mb, c, s_inverse }
    }

    /// Whether the Schur complement could not be inverted.
    pub fn singular(&self) -> bool {
        self.s_inverse.iter().any(|v| !v.is_finite())
    }

    /// `out = P^-1 v` for `v = (v_P, v_b)`, with `m_apply` as in `new`.
    pub fn apply(&self, v: &[f64], out: &mut [f64], m_apply: impl Fn(&[f64], &mut [f64])) {
        let n = v.len() - self.mb.len();
        m_apply(&v[..n], &mut out[..n]);
        if self.mb.is_empty() {
            return;
        }
        let t = nalgebra::DVector::<f64>::from_fn(self.mb.len(), |a, _| {
            v[n + a] - dot(&self.c[a], &out[..n])
        });
        let y = &self.s_inverse * t;
        for (k, mbk) in self.mb.iter().enumerate() {
            for (o, x) in out[..n].iter_mut().zip(mbk) {
                *o -= x * y[k];
            }
            out[n + k] = y[k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    /// GMRES with a diagonal preconditioner solves a W-like system (a smooth dense
    /// kernel plus a diagonal) to the LU solution.
    #[test]
    fn gmres_matches_lu() {
        let k = 300;
        let j = Mat::<f64>::from_fn(k, k, |r, c| {
            let (x, y) = (r as f64 * 0.01, c as f64 * 0.01);
            let w = 1.0 / (0.005 + (x - y).abs());
            if r == c {
                2.0 + w
            } else {
                -0.3 * w
            }
        });
        let b: Vec<f64> = (0..k).map(|r| (r as f64 * 0.37).sin()).collect();
        let apply = |x: &[f64], y: &mut [f64]| {
            (0..k).for_each(|r| y[r] = (0..k).map(|c| j[(r, c)] * x[c]).sum())
        };
        let precondition = |x: &[f64], y: &mut [f64]| (0..k).for_each(|r| y[r] = x[r] / j[(r, r)]);
        let res = gmres(apply, precondition, &b, GmresParams::default());
        assert!(res.converged && res.relative_residual <= 1e-11, "{res:?}");
        let lu =
            crate::newton::lu_solve(j.clone().as_mut(), Mat::from_fn(k, 1, |r, _| b[r]).as_ref());
        let err = (0..k).map(|r| (res.x[r] - lu[(r, 0)]).abs()).fold(0.0, f64::max);
        let scale = (0..k).map(|r| lu[(r, 0)].abs()).fold(0.0, f64::max);
        assert!(err <= 1e-9 * scale, "{err} vs {scale}");
    }
}
