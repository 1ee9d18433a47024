//! The KKT conditions of eqs (2)-(3) checked at a state: what the tests and the
//! studies measure a solution by.
use super::Solver;
use crate::laws::{length, Status};

/// Worst KKT violations (N, m, m, N, -).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Kkt {
    /// max(-P_n).
    pub negative_pressure: f64,
    /// max(u_n - g - w): penetration into the foundation.
    pub penetration: f64,
    /// max |P_n (u_n - g - w)| / max P_n: the gap where force acts.
    pub complementarity: f64,
    /// max(|P_T| - mu P_n).
    pub friction_excess: f64,
    /// At slipping nodes, max |P_T - mu P_n ū/|ū|| / (mu P_n): maximum dissipation, eq. (3).
    pub misalignment: f64,
}

impl Solver {
    /// Worst violations of the KKT conditions of eqs (2)-(3) at the current state.
    pub fn kkt(&self) -> Kkt {
        let s = &self.state;
        let mut k = Kkt::default();
        let nc = self.n_nodes();
        let pmax = (0..nc).map(|i| s.p[3 * i].abs()).fold(0.0, f64::max);
        let d = s.foundation.position();
        for i in 0..nc {
            let pn = s.p[3 * i];
            let gap = self.gaps[i] - self.foundation_at(i, d)[0] + s.wear[i];
            let pen = s.u[3 * i] - gap; // > 0 is penetration
            k.negative_pressure = k.negative_pressure.max(-pn);
            k.penetration = k.penetration.max(pen);
            k.complementarity =
                k.complementarity.max((pn * pen).abs() / pmax.max(f64::MIN_POSITIVE));
            let pt = length(s.p[3 * i + 1], s.p[3 * i + 2]);
            k.friction_excess = k.friction_excess.max(pt - self.tribology.mu * pn.max(0.0));
            // Eq. (3) at a slipping node: P_T = mu P_n ū / |ū|.
            let sl = s.last_slip[i];
            let sn = length(sl[0], sl[1]);
            if s.status[i] == Status::Slip && sn > 0.0 && self.tribology.mu > 0.0 {
                let c = self.tribology.mu * pn / sn;
                let dev = length(s.p[3 * i + 1] - c * sl[0], s.p[3 * i + 2] - c * sl[1]);
                k.misalignment = k.misalignment.max(dev / (self.tribology.mu * pn));
            }
        }
        k
    }
}
