//! The statuses a converged increment reports: those an instant after its end.
//! Backward Euler (eq. 5) calls a node sticking at `t_{k+1}` only if it stuck over the
//! whole increment (`ū = 0`), so a stick zone that grows inside an increment is shown
//! lagging by up to one increment (Spence's c/a first order in the increment,
//! `docs/method.md`, "The stick zone against the increment"). A probe increment of
//! `PROBE` of the last one, solved from the converged state and discarded, tells which
//! of its slipping nodes stick from `t_{k+1}` on; forces, slips and wear are the
//! increment's.
use super::{Solver, Statuses};
use crate::bulk::LoadResponse;
use crate::laws::Status;
use crate::newton::{Frozen, Tolerance};
use crate::state::{Drive, State};

/// The probe's load change, as a fraction of the increment's (small against the
/// increment, so that the stick zone moves little in it; large against Newton's
/// tolerance, so that a slip of the probe is not round-off).
const PROBE: f64 = 1e-2;

/// The probe's Newton resolves the change of the forces it causes (about `PROBE` times
/// the increment's) to this fraction of it, not to the increment's tolerance: it only
/// has to tell the statuses (measured: `docs/contact-speed.md`).
const PROBE_RESOLUTION: f64 = 1e-3;

impl Solver {
    /// Marks as sticking the nodes of `end` (reached from `self.state` with `external`
    /// and `drive`) that slip in the increment and stick in its continuation by `PROBE`.
    /// The probe is Newton alone, without wear (its wear is of order `PROBE` and would
    /// be discarded), from `end`'s forces extrapolated along the increment, with chord
    /// steps on the increment's last system `frozen`. A probe that does not converge leaves the increment's statuses.
    pub(super) fn probe_statuses(
        &self,
        end: &mut State,
        external: &LoadResponse,
        drive: [Drive; 3],
        frozen: Option<&Frozen>,
    ) {
        if self.options.statuses == Statuses::Increment
            || self.tribology.mu == 0.0
            || !end.status.contains(&Status::Slip)
        {
            return;
        }
        let (target, target_drive) = self.between(&self.state, external, drive, 1.0 + PROBE);
        let data = self.increment_data(end, &target, target_drive);
        let inc = data.increment(&target);
        // Newton starts from the increment's forces carried on along their change over
        // it, by the probe's share of the load.
        let mut x = self.start_forces(end, None, &data.forced);
        let before = self.start_forces(&self.state, None, &data.forced);
        x.iter_mut().zip(&before).for_each(|(v, b)| *v += PROBE * (*v - b));
        let unworn = super::increment::worn_by(&self.laws, 0.0);
        let opts = self.probe_newton(end);
        let c = self.compliance(&data);
        let Ok(probe) = self.newton_with(c, &unworn, &inc, &mut x, frozen, &opts) else {
            return;
        };
        for (s, p) in end.status.iter_mut().zip(&probe.status) {
            if *s == Status::Slip && *p == Status::Stick {
                *s = Status::Stick;
            }
        }
    }

    /// The Newton options of the probe from `end`: a relative tolerance loosened to
    /// `PROBE_RESOLUTION` of the probe's share of the increment's force change (never
    /// tighter than the increment's own).
    fn probe_newton(&self, end: &State) -> crate::newton::NewtonOptions {
        let mut o = self.options.newton;
        if let Tolerance::Relative(t) = o.tolerance {
            let norm = |v: &mut dyn Iterator<Item = f64>| v.map(|x| x * x).sum::<f64>().sqrt();
            let change = norm(&mut end.p.iter().zip(&self.state.p).map(|(a, b)| a - b));
            let size = norm(&mut end.p.iter().copied());
            if size > 0.0 {
                o.tolerance = Tolerance::Relative(t.max(PROBE_RESOLUTION * PROBE * change / size));
            }
        }
        o
    }
}
