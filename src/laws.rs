//! The tribological laws of one contact node: Signorini with the implicit Archard
//! wear term (eq. 9), Coulomb's disc (eq. 10), and their generalised Jacobian
//! (eq. 12, as restated in `docs/method.md`).
//!
//! Per node the unknowns are `P = (P_n, P_t, P_o)` and the frame displacements enter
//! as the normal displacement `u_n` and the slip increment `ū = (ū_t, ū_o)`.

/// How the contact forces enter the laws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Formulation {
    /// The paper's augmented Lagrangian (eqs 9, 10): `P` inside the projections, exact
    /// Signorini and Coulomb at the solution for any `r`.
    #[default]
    AugmentedLagrangian,
    /// Pure penalty regularisation (what commercial codes offer): `P_n = r (u_n - gap)_+`
    /// and the tangential trial `P_T^k + r ū` from the last converged force; the
    /// penetration `P_n / r` and the elastic stick slip are errors of the model.
    Penalty,
    /// The paper's predecessor (Strömberg 1997, after Alart and Curnier): the same
    /// laws, with the projections instead of `P` in the equilibrium equations, so the
    /// displacements stay unknowns of Newton (`newton::solve_projected`).
    ProjectedEquilibrium,
}

/// Constants of one node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeLaw {
    /// Augmentation parameter `r_i` (N/m).
    pub r: f64,
    /// Friction coefficient `mu`.
    pub mu: f64,
    /// `k / I_i` (1/N): Archard's coefficient over the node's weight.
    pub kappa: f64,
    /// Wear gap per metre of slip that does not depend on this increment's `P_n`
    /// (`stepping::WearRule::Trapezoidal`: `kappa/2` times the start's `P_n`, with
    /// `kappa` halved; 0 for the paper's rule). The increment wears
    /// `(kappa P_n + wear_per_slip) |ū|`.
    pub wear_per_slip: f64,
    /// Which of (n, t, o) carry an unknown (a direction normal to a symmetry plane does not).
    pub free: [bool; 3],
    pub formulation: Formulation,
}

/// `sqrt(a^2 + b^2)`: forces and displacements never come near overflow, against which
/// glibc's `hypot` guards at a cost (`docs/solver-measurements.md`).
pub(crate) fn length(a: f64, b: f64) -> f64 {
    (a * a + b * b).sqrt()
}

/// Contact status of a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Open = 0,
    Stick = 1,
    Slip = 2,
}

/// `H_i` at a state, and which branch of eq. (12) applies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    pub h: [f64; 3],
    /// Argument of the normal projection, eq. (9): `a_i = P_n + r (u_n - w̄ - κ P_n s - g)`.
    pub a: f64,
    /// Trial tangential force `τ = P_T + r ū`.
    pub tau: [f64; 2],
    /// `s = |ū|`.
    pub s: f64,
    pub status: Status,
}

/// `∂H_i/∂(u_n, ū_t, ū_o)` (`a`) and `∂H_i/∂P_i` (`b`), rows (n, t, o).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jacobian {
    pub a: [[f64; 3]; 3],
    pub b: [[f64; 3]; 3],
}

impl Jacobian {
    /// Row `k` is `-dP_k` alone: its Newton update is `z_k = H_k` (open node rows).
    pub fn is_trivial_row(&self, k: usize) -> bool {
        self.a[k] == [0.0; 3] && (0..3).all(|c| self.b[k][c] == if c == k { -1.0 } else { 0.0 })
    }
    /// Row `k` is `a_kk du_k` alone, so J's row is `-a_kk` times W's row: stick rows and
    /// contact rows without wear of the augmented Lagrangian (`newton::active`'s reduced
    /// direction solves for them at once).
    pub fn is_compliance_row(&self, k: usize) -> bool {
        self.b[k] == [0.0; 3]
            && self.a[k][k] != 0.0
            && (0..3).all(|c| c == k || self.a[k][c] == 0.0)
    }
}

impl NodeLaw {
    /// `H_i` of eq. (8): normal row `-P_n + (a)_+`, tangential rows `-P_T + Proj(τ)`
    /// onto the disc of radius `mu (P_n)_+`. `gap` is `g_i(t) + w̄_i`.
    /// `ū` with the components that carry no unknown (symmetry directions) set to zero.
    pub fn free_slip(&self, slip: [f64; 2]) -> [f64; 2] {
        [if self.free[1] { slip[0] } else { 0.0 }, if self.free[2] { slip[1] } else { 0.0 }]
    }

    /// `trial_t` is the last converged tangential force (used by `Formulation::Penalty`).
    pub fn evaluate(
        &self,
        p: [f64; 3],
        u_n: f64,
        slip: [f64; 2],
        gap: f64,
        trial_t: [f64; 2],
    ) -> Evaluation {
        let slip = self.free_slip(slip);
        let s = length(slip[0], slip[1]);
        let (base_n, base_t) = match self.formulation {
            Formulation::AugmentedLagrangian | Formulation::ProjectedEquilibrium => {
                (p[0], [p[1], p[2]])
            }
            Formulation::Penalty => (0.0, trial_t),
        };
        let a = base_n + self.r * (u_n - gap - (self.kappa * p[0] + self.wear_per_slip) * s);
        let tau = [base_t[0] + self.r * slip[0], base_t[1] + self.r * slip[1]];
        let radius = self.mu * p[0].max(0.0);
        let tn = length(tau[0], tau[1]);
        let proj = if tn <= radius { tau } else { [radius * tau[0] / tn, radius * tau[1] / tn] };
        let status = if (p[0] <= 0.0 || self.formulation == Formulation::Penalty) && a <= 0.0 {
            Status::Open
        } else if tn <= radius {
            Status::Stick
        } else {
            Status::Slip
        };
        let mut h = [-p[0] + a.max(0.0), -p[1] + proj[0], -p[2] + proj[1]];
        for k in 0..3 {
            if !self.free[k] {
                h[k] = 0.0;
            }
        }
        Evaluation { h, a, tau, s, status }
    }

    /// The first contact condition that `(P, u_n, ū)` violates by more than `tol_f` (N)
    /// in force or `tol_u` (m) in displacement, checked directly rather than through
    /// `H`: `P_n >= 0`; no penetration of the worn gap `gap + (k/I) P_n |ū| - u_n`;
    /// complementarity (a loaded node is closed); Coulomb `|P_T| <= mu P_n`; a slipping
    /// node's `P_T` at the cone along `ū` (within the angle `tol_u / |ū|` that the
    /// tolerance leaves), which also excludes slip inside the cone. The pure penalty form, whose
    /// penetration is its model, is checked against its own laws (`|H| <= tol_f`).
    pub fn violation(
        &self,
        p: [f64; 3],
        u_n: f64,
        slip: [f64; 2],
        gap: f64,
        trial_t: [f64; 2],
        (tol_f, tol_u): (f64, f64),
    ) -> Option<String> {
        let slip = self.free_slip(slip);
        if self.formulation == Formulation::Penalty {
            let h = self.evaluate(p, u_n, slip, gap, trial_t).h;
            let hn = h.iter().map(|x| x * x).sum::<f64>().sqrt();
            return (hn > tol_f)
                .then(|| format!("the penalty laws are off by {hn:.3e} N (bound {tol_f:.3e} N)"));
        }
        let s = length(slip[0], slip[1]);
        let pn = p[0];
        let open = gap + (self.kappa * pn.max(0.0) + self.wear_per_slip) * s - u_n;
        let pt = [p[1], p[2]];
        let ptn = length(pt[0], pt[1]);
        let cone = self.mu * pn.max(0.0);
        if pn < -tol_f {
            return Some(format!("P_n = {pn:.6e} N is negative"));
        }
        if open < -tol_u {
            return Some(format!(
                "penetrates the foundation by {:.3e} m (bound {tol_u:.3e} m) with P_n = {pn:.6e} N",
                -open
            ));
        }
        if pn > tol_f && open > tol_u {
            return Some(format!("is open by {open:.3e} m but carries P_n = {pn:.6e} N"));
        }
        if ptn > cone + tol_f {
            return Some(format!("|P_T| = {ptn:.6e} N exceeds mu P_n = {cone:.6e} N"));
        }
        if s > tol_u && pn > tol_f {
            let dev = length(pt[0] - cone * slip[0] / s, pt[1] - cone * slip[1] / s);
            if dev > tol_f + 2.0 * cone * tol_u / s {
                return Some(format!("slips by {s:.3e} m but P_T = ({:.6e}, {:.6e}) N is {dev:.3e} N away from mu P_n along the slip", pt[0], pt[1]));
            }
        }
        None
    }

    /// The substituted Jacobian of eq. (12) at `e = self.evaluate(p, ..)`.
    pub fn jacobian(&self, p: [f64; 3], slip: [f64; 2], e: &Evaluation) -> Jacobian {
        let (r, mu) = (self.r, self.mu);
        let mut a = [[0.0; 3]; 3];
        let mut b = [[0.0; 3]; 3];
        // ∂(base)/∂P of the projections' arguments: 1 (augmented Lagrangian) or 0 (penalty).
        let own = if self.formulation == Formulation::Penalty { 0.0 } else { 1.0 };
        // Normal row: I_> (a > 0) with W_+ (s > 0) or W_0 (s = 0, |ū| term dropped); I_< and I_= give -dP_n.
        if e.a > 0.0 {
            a[0][0] = r;
            b[0][0] = own - 1.0 - r * self.kappa * e.s;
            if e.s > 0.0 {
                // (The paper's term first, rounded as before the trapezoidal rule's was added.)
                let c = -r * self.kappa * p[0] / e.s - r * self.wear_per_slip / e.s;
                a[0][1] = c * slip[0];
                a[0][2] = c * slip[1];
            }
        } else {
            b[0][0] = -1.0;
        }
        // Tangential rows.
        let radius = mu * p[0].max(0.0);
        let tn = length(e.tau[0], e.tau[1]);
        if p[0] <= 0.0 || mu == 0.0 {
            // J_- / K sets and frictionless nodes: the disc has radius zero, so the
            // projection is 0 whatever τ (also at τ = 0, where the stick branch's r dū
            // would be the derivative of a disc that does not exist) and the row is -dP_T.
            b[1][1] = -1.0;
            b[2][2] = -1.0;
        } else if tn <= radius {
            // Stick (J_< and J_=): r dū (and -dP_T for the penalty form).
            a[1][1] = r;
            a[2][2] = r;
            b[1][1] = own - 1.0;
            b[2][2] = own - 1.0;
        } else {
            // Slip (J_>): -dP_T + mu τ̂ dP_n + (mu P_n/|τ|)(I - τ̂ τ̂^T)(own dP_T + r dū).
            let th = [e.tau[0] / tn, e.tau[1] / tn];
            let c = mu * p[0] / tn;
            for i in 0..2 {
                b[1 + i][0] = mu * th[i];
                for j in 0..2 {
                    let q = c * ((i == j) as u8 as f64 - th[i] * th[j]);
                    b[1 + i][1 + j] = own * q - (i == j) as u8 as f64;
                    a[1 + i][1 + j] = r * q;
                }
            }
        }
        for k in 0..3 {
            if !self.free[k] {
                a[k] = [0.0; 3];
                b[k] = [0.0; 3];
                b[k][k] = -1.0;
            }
            for row in 0..3 {
                if !self.free[k] {
                    a[row][k] = 0.0;
                    if row != k {
                        b[row][k] = 0.0;
                    }
                }
            }
        }
        Jacobian { a, b }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Deterministic pseudo-random numbers in [-1, 1) (also `newton::active`'s tests).
    pub(crate) struct Lcg(pub(crate) u64);
    impl Lcg {
        pub(crate) fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    /// Each branch of eq. (12) against central differences of `H` at random states away
    /// from the non-smooth sets, relative 1e-6.
    #[test]
    fn jacobian_matches_central_differences_on_every_branch() {
        let mut rng = Lcg(7);
        let mut seen = std::collections::HashSet::new();
        let mut seen_penalty = std::collections::HashSet::new();
        let mut checked = 0;
        for trial in 0..4000 {
            let formulation = if trial % 7 == 3 {
                Formulation::Penalty
            } else {
                Formulation::AugmentedLagrangian
            };
            let law = NodeLaw {
                r: 1e8 * (1.0 + rng.next().abs()),
                mu: [0.0, 0.3, 1.0][trial % 3],
                kappa: [0.0, 1e-9, 3e-7][(trial / 3) % 3],
                wear_per_slip: [0.0, 1e-3][trial % 2],
                free: [true, true, trial % 5 != 0],
                formulation,
            };
            let trial_t = [3e3 * rng.next(), 3e3 * rng.next()];
            let p = [1e4 * rng.next(), 3e3 * rng.next(), 3e3 * rng.next()];
            let slip = [3e-5 * rng.next(), 3e-5 * rng.next()];
            let u_n = 1e-4 * rng.next();
            let gap = 1e-4 * rng.next();
            let e = law.evaluate(p, u_n, slip, gap, trial_t);
            let radius = law.mu * p[0].max(0.0);
            let tn = length(e.tau[0], e.tau[1]);
            // Stay away from the kinks: |a|, |P_n|, ||τ| - radius| and s not small.
            if e.a.abs() < 1e2 || p[0].abs() < 1e2 || (tn - radius).abs() < 1e2 || e.s < 1e-7 {
                continue;
            }
            let branch = (e.a > 0.0, p[0] > 0.0, tn <= radius, law.kappa > 0.0, law.free[2]);
            if formulation == Formulation::Penalty {
                seen_penalty.insert((e.a > 0.0, tn <= radius));
            }
            seen.insert(branch);
            let jac = law.jacobian(p, slip, &e);
            let x0 = [u_n, slip[0], slip[1], p[0], p[1], p[2]];
            for v in 0..6 {
                let h = if v < 3 { 1e-11 } else { 1e-3 };
                let eval = |x: [f64; 6]| {
                    law.evaluate([x[3], x[4], x[5]], x[0], [x[1], x[2]], gap, trial_t).h
                };
                let mut xp = x0;
                let mut xm = x0;
                xp[v] += h;
                xm[v] -= h;
                let (hp, hm) = (eval(xp), eval(xm));
                for row in 0..3 {
                    let fd = (hp[row] - hm[row]) / (2.0 * h);
                    let an = if v < 3 { jac.a[row][v] } else { jac.b[row][v - 3] };
                    if !law.free[row] || (v < 3 && !law.free[v]) || (v >= 3 && !law.free[v - 3]) {
                        continue;
                    }
                    let scale = if v < 3 { law.r } else { 1.0 };
                    assert!(
                        (fd - an).abs() <= 1e-6 * scale.max(an.abs()),
                        "branch {branch:?} row {row} var {v}: fd {fd} vs analytic {an}"
                    );
                    checked += 1;
                }
            }
        }
        // Contact with stick and slip, with and without wear, plus open nodes, were hit.
        for b in [
            (true, true, true, true, true),
            (true, true, false, true, true),
            (true, true, false, false, true),
            (false, false, false, false, true),
            (true, true, false, true, false),
        ] {
            assert!(seen.contains(&b), "branch {b:?} never sampled; seen {seen:?}");
        }
        assert!(checked > 10_000);
        assert!(
            seen_penalty.contains(&(true, true)) && seen_penalty.contains(&(true, false)),
            "penalty branches {seen_penalty:?}"
        );
    }

    /// The acceptance check names each broken condition and passes a solution of H = 0.
    #[test]
    fn violations_are_detected_condition_by_condition() {
        let law = NodeLaw {
            r: 1e9,
            mu: 0.5,
            kappa: 0.0,
            wear_per_slip: 0.0,
            free: [true; 3],
            formulation: Formulation::AugmentedLagrangian,
        };
        // Forces to 1e-3 N, displacements to 1e-3 N / r.
        let tols = (1e-3, 1e-3 / law.r);
        // Stick in contact: gap closed, |P_T| < mu P_n, no slip.
        assert_eq!(law.violation([100.0, 10.0, 0.0], 1e-6, [0.0, 0.0], 1e-6, [0.0; 2], tols), None);
        // Slip: P_T = mu P_n along the slip.
        assert_eq!(
            law.violation([100.0, 30.0, 40.0], 1e-6, [3e-7, 4e-7], 1e-6, [0.0; 2], tols),
            None
        );
        let cases = [
            ([-1.0, 0.0, 0.0], 0.0, [0.0, 0.0], 1e-6, "negative"),
            ([100.0, 0.0, 0.0], 1e-6 + 1e-9, [0.0, 0.0], 1e-6, "penetrates"),
            ([100.0, 0.0, 0.0], 1e-6 - 1e-9, [0.0, 0.0], 1e-6, "open"),
            ([100.0, 60.0, 0.0], 1e-6, [1e-7, 0.0], 1e-6, "exceeds"),
            ([100.0, 0.0, 50.0], 1e-6, [1e-7, 0.0], 1e-6, "away from mu P_n"),
            ([100.0, 10.0, 0.0], 1e-6, [1e-7, 0.0], 1e-6, "away from mu P_n"),
        ];
        for (p, u_n, slip, gap, word) in cases {
            let v = law.violation(p, u_n, slip, gap, [0.0; 2], tols).unwrap_or_default();
            assert!(v.contains(word), "{p:?}: '{v}' should say '{word}'");
        }
        // Worn gap: the wear of this increment opens it (kappa P_n s).
        let worn = NodeLaw { kappa: 1e-5, ..law };
        let (p, s) = ([100.0, 30.0, 40.0], [3e-7, 4e-7]);
        let gap_after = 1e-6 + worn.kappa * 100.0 * 5e-7;
        assert_eq!(worn.violation(p, gap_after, s, 1e-6, [0.0; 2], tols), None);
        assert!(worn.violation(p, 1e-6, s, 1e-6, [0.0; 2], tols).unwrap().contains("open"));
    }

    #[test]
    fn open_node_rows_are_trivial() {
        let law = NodeLaw {
            r: 1e8,
            mu: 0.3,
            kappa: 0.0,
            wear_per_slip: 0.0,
            free: [true; 3],
            formulation: Formulation::AugmentedLagrangian,
        };
        let p = [-5.0, 1.0, 2.0];
        let e = law.evaluate(p, -1e-3, [0.0, 0.0], 0.0, [0.0; 2]);
        assert_eq!(e.status, Status::Open);
        assert_eq!(e.h, [5.0, -1.0, -2.0]);
        let j = law.jacobian(p, [0.0, 0.0], &e);
        assert!((0..3).all(|k| j.is_trivial_row(k)));
    }
}
