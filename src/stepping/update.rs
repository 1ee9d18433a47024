//! The internal variables after a converged increment (eq. 7): wear gap, slip path,
//! friction work and slip reference, and the step's wear-time error terms.
use super::increment::{Data, Solved};
use super::{unturned, Solver, WearRule, SHIFT_SIGN};
use crate::laws::{length, Status};
use crate::newton::Increment;
use crate::state::{Foundation, State, StepReport};

impl Solver {
    /// Eq. (7) and the internal-variable updates of `s` after the converged, accepted
    /// increment `solved`, back in the caller's frames; the increment's wear, work and
    /// counts go to `report`.
    pub(super) fn update(
        &self,
        s: &mut State,
        data: &Data,
        inc: &Increment,
        solved: Solved,
        report: &mut StepReport,
    ) {
        let (nc, turn) = (self.n_nodes(), &self.turns);
        let Solved { mut x, u_c, status, laws, share, exits, g } = solved;
        let mut alpha = x.split_off(3 * nc);
        let shifts = alpha.split_off(self.bulk.n_rigid());
        let mut d = data.position;
        // Newton's u_c includes the shifts (the slips are taken from it); the body's own
        // displacement, stored, does not.
        let mut u = u_c.clone();
        for (col, &(k, _)) in data.forced.iter().enumerate() {
            let gcol = g.col_as_slice(self.bulk.n_rigid() + col);
            u.iter_mut().zip(gcol).for_each(|(v, gk)| *v -= gk * shifts[col]);
            d[k] = SHIFT_SIGN[k] * shifts[col];
        }
        let foundation = Foundation { d_n: d[0], d_t: d[1], d_o: d[2] };
        let mut p = x;
        for i in 0..nc {
            let slip = laws[i].free_slip(inc.slip(&u_c, i));
            let sn = length(slip[0], slip[1]);
            let dw = (laws[i].kappa * p[3 * i].max(0.0)
                + exits.as_ref().map_or(1.0, |e| e[i]) * laws[i].wear_per_slip)
                * sn;
            // The share of the increment in contact (`Entry`).
            let f = share.as_ref().map_or(1.0, |f| f[i]);
            self.wear_time_errors(i, s.p[3 * i], p[3 * i], dw, sn, report);
            s.wear[i] += dw;
            s.slip_path[i] += f * sn;
            report.worn_volume += self.weights[i] * dw;
            let slipping = (status[i] == Status::Slip).then_some(f);
            let p_t = [p[3 * i + 1], p[3 * i + 2]];
            let work = self.friction_work(i, laws[i].mu, dw, slipping, p_t, slip);
            report.dissipation += work;
            s.dissipation += work;
            s.last_slip[i] = unturned(turn[i], slip);
            for v in [&mut p, &mut u] {
                [v[3 * i + 1], v[3 * i + 2]] = unturned(turn[i], [v[3 * i + 1], v[3 * i + 2]]);
            }
            let at = self.foundation_at(i, d);
            s.slip_ref[i] = [u[3 * i + 1] - at[1], u[3 * i + 2] - at[2]];
        }
        report.substeps += 1;
        report.count_statuses(&status);
        s.p = p;
        s.alpha = alpha;
        s.u = u;
        s.status = status;
        s.foundation = foundation;
    }

    /// Node `i`'s friction work in the increment, eq. (3): only slipping nodes dissipate
    /// (at sticking ones ū is zero up to round-off, which would give work of either
    /// sign), over their share in contact (`slipping`, None for a node that does not
    /// slip). The trapezoidal rule's: `mu` times the mean `P_n` along the slip, as the wear
    /// `dw` is `k` times it (the start's `P_T` may point against a slip reversed in the
    /// increment).
    fn friction_work(
        &self,
        i: usize,
        mu: f64,
        dw: f64,
        slipping: Option<f64>,
        p_t: [f64; 2],
        slip: [f64; 2],
    ) -> f64 {
        match (self.options.wear_rule, slipping) {
            (WearRule::Trapezoidal, _) if self.laws[i].kappa > 0.0 => mu * dw / self.laws[i].kappa,
            (_, Some(f)) => f * (p_t[0] * slip[0] + p_t[1] * slip[1]),
            _ => 0.0,
        }
    }

    /// Node `i`'s share of the step's `entry_worn_volume` and `rule_excess`
    /// (`StepReport`), from its normal force at the step's start `p0` and end `p1`, its
    /// wear `dw` and slip length `slip`: each backward-Euler step (a cut half, an adaptive
    /// sub-step) judged on its own.
    fn wear_time_errors(
        &self,
        i: usize,
        p0: f64,
        p1: f64,
        dw: f64,
        slip: f64,
        report: &mut StepReport,
    ) {
        let w = self.weights[i];
        if p0 <= 0.0 {
            report.entry_worn_volume += w * dw;
        }
        if self.options.wear_rule != WearRule::Implicit {
            return;
        }
        if p1 > 0.0 {
            report.rule_excess += w * dw * (p1 - p0.max(0.0)) / (2.0 * p1);
        } else if p0 > 0.0 {
            report.rule_excess -= w * 0.5 * self.laws[i].kappa * p0 * slip;
        }
    }
}
