//! Increments halved when they fail (`SolverOptions::max_cuts`) and adaptive increments
//! (`Stepping::Adaptive`): a program increment taken in `n` equal sub-steps, checked by
//! step doubling against `2n` from the same start where its `Plan` asks.
use super::{Solver, Start};
use crate::bulk::LoadResponse;
use crate::error::Result;
use crate::newton::Frozen;
use crate::state::{Drive, State, StepReport};

/// Sub-steps a checked increment may reach (six doublings).
const MAX_SUBSTEPS: usize = 64;

/// The share of a gross-slip increment's wear below which a worn-volume difference
/// does not count against the accuracy (`Solver::disagreement`). Before a run has worn,
/// its mean per increment is no scale: an indentation's inward slips wear many orders
/// below its cycles (the running-in scene: 8e-24 m^3 over its first ramp, 2e-14 over
/// the run), and against their own wear alone step doubling sub-divided them to
/// `MAX_SUBSTEPS` (half that run's time). Partial slip wears a few per cent of gross
/// slip and more, far above this share.
const WEAR_FLOOR: f64 = 1e-3;

/// How an increment is taken under `Stepping::Adaptive`: in `substeps` equal sub-steps,
/// and whether step doubling checks it (and so sets `substeps` for the next increment
/// at the same phase of a load cycle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    pub substeps: usize,
    pub check: bool,
    /// Whether the last check kept the sub-steps it was given (a load program checks an
    /// unsettled phase again in the next cycle).
    pub settled: bool,
    /// The last check's estimate of the worn volume's error in this increment (m^3):
    /// `|ΔV_n - ΔV_2n|` for the `n` sub-steps the check chose.
    pub worn_volume_error: f64,
}

impl Default for Plan {
    /// An increment not taken before: checked, from one sub-step.
    fn default() -> Self {
        Plan { substeps: 1, check: true, settled: false, worn_volume_error: 0.0 }
    }
}

impl Solver {
    /// Solves to (`external`, `drive`) from `s`, halving the increment up to `cuts` times
    /// (the halves start from the converged forces, not from `start`): a failed target
    /// becomes two halves, each allowed one halving fewer, kept on a stack (the first
    /// half on top) rather than in recursion, so that no count of cuts deepens the stack.
    /// `jacobian` receives the last system Newton factored, if any.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn advance(
        &self,
        s: &mut State,
        external: &LoadResponse,
        drive: [Drive; 3],
        cuts: usize,
        start: Option<Start>,
        report: &mut StepReport,
        jacobian: &mut Option<Frozen>,
    ) -> Result<()> {
        match self.solve_increment(s, external, drive, start, report, jacobian) {
            Ok(()) => return Ok(()),
            Err(e) if cuts == 0 => return Err(e),
            Err(_) => {}
        }
        let mut pending = vec![];
        self.halve(s, external.clone(), drive, cuts, &mut pending);
        while let Some((target, d, c)) = pending.pop() {
            match self.solve_increment(s, &target, d, None, report, jacobian) {
                Ok(()) => {}
                Err(e) if c == 0 => return Err(e),
                Err(_) => self.halve(s, target, d, c, &mut pending),
            }
        }
        Ok(())
    }

    /// Replaces the failed target (`target`, `drive`, with `cuts` halvings left) by its
    /// two halves from `s` on the stack `pending`, each with `cuts - 1`.
    fn halve(
        &self,
        s: &State,
        target: LoadResponse,
        drive: [Drive; 3],
        cuts: usize,
        pending: &mut Vec<(LoadResponse, [Drive; 3], usize)>,
    ) {
        let (mid, mid_drive) = self.between(s, &target, drive, 0.5);
        pending.push((target, drive, cuts - 1));
        pending.push((mid, mid_drive, cuts - 1));
    }

    /// The load a fraction `theta` of the way from `s` (its last converged position or
    /// resultant) to the target (beyond it for `theta > 1`).
    pub(super) fn between(
        &self,
        s: &State,
        external: &LoadResponse,
        drive: [Drive; 3],
        theta: f64,
    ) -> (LoadResponse, [Drive; 3]) {
        let mid = s.external.between(external, theta);
        let (f0, rig) = (s.foundation, self.rig_force(s));
        let position = f0.position();
        let mid_drive: [Drive; 3] = std::array::from_fn(|k| match drive[k] {
            Drive::Position(v) => Drive::Position(position[k] + theta * (v - position[k])),
            Drive::Force(v) => Drive::Force(rig[k] + theta * (v - rig[k])),
        });
        (mid, mid_drive)
    }

    /// `n` equal sub-steps from `s` to the target (each allowed `cuts` halvings; Newton
    /// starts from `start` only when `n = 1`).
    #[allow(clippy::too_many_arguments)]
    fn advance_in(
        &self,
        s: &mut State,
        external: &LoadResponse,
        drive: [Drive; 3],
        n: usize,
        start: Option<Start>,
        report: &mut StepReport,
        jacobian: &mut Option<Frozen>,
    ) -> Result<()> {
        let from = s.clone();
        for j in 1..n {
            let (to, to_drive) = self.between(&from, external, drive, j as f64 / n as f64);
            self.advance(s, &to, to_drive, self.options.max_cuts, None, report, jacobian)?;
        }
        let start = start.filter(|_| n == 1);
        self.advance(s, external, drive, self.options.max_cuts, start, report, jacobian)
    }

    /// The increment from `s` as `plan` says (`Stepping::Adaptive`). Unchecked: in
    /// `plan.substeps` sub-steps. Checked: step doubling from `m = substeps / 2` (a merge
    /// first) up: `m` and `2m` sub-steps from `s`; where they agree within `accuracy`
    /// (`Solver::disagreement`) the `2m` solution is kept and `plan.substeps = m`, else
    /// `m` doubles (at most `MAX_SUBSTEPS`). A sub-division that fails counts as
    /// disagreeing. The report is the kept solution's, with every solve's Newton counts.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn advance_planned(
        &self,
        s: &mut State,
        external: &LoadResponse,
        drive: [Drive; 3],
        accuracy: f64,
        plan: &mut Plan,
        start: Option<Start>,
        report: &mut StepReport,
        jacobian: &mut Option<Frozen>,
    ) -> Result<()> {
        if !plan.check {
            self.advance_in(s, external, drive, plan.substeps, start, report, jacobian)?;
            report.worn_volume_error = plan.worn_volume_error;
            return Ok(());
        }
        let from = s.clone();
        let mut newton = crate::newton::NewtonReport::default();
        let mut solve = |n: usize, jacobian: &mut Option<Frozen>| {
            let (mut end, mut r) = (from.clone(), StepReport::default());
            let done = self.advance_in(&mut end, external, drive, n, start, &mut r, jacobian);
            newton.add(&r.newton);
            done.map(|()| (end, r))
        };
        let mut m = (plan.substeps / 2).max(1);
        let mut coarse = solve(m, jacobian);
        loop {
            let fine = solve(2 * m, jacobian);
            let last = 2 * m >= MAX_SUBSTEPS;
            let Ok((end, r)) = fine else {
                if last {
                    // Of a step no sub-division solves, the coarsest failure (the kind
                    // the step itself fails with, as under fixed stepping).
                    return coarse.and(fine).map(|_| ());
                }
                if coarse.is_ok() {
                    coarse = fine;
                }
                m *= 2;
                continue;
            };
            let (error, volume_error) = match &coarse {
                Ok((c, rc)) => (
                    self.disagreement(s, (c, rc), (&end, &r)),
                    (rc.worn_volume - r.worn_volume).abs(),
                ),
                Err(_) => (f64::INFINITY, r.worn_volume.abs()),
            };
            if error <= accuracy || last {
                let substeps = if error <= accuracy { m } else { 2 * m };
                *plan = Plan {
                    substeps,
                    check: true,
                    settled: substeps == plan.substeps,
                    worn_volume_error: volume_error,
                };
                *s = end;
                report.add(&StepReport { newton, worn_volume_error: volume_error, ..r });
                return Ok(());
            }
            (coarse, m) = (Ok((end, r)), 2 * m);
        }
    }

    /// How far two solutions of the same increment from `s` disagree, relative: the
    /// worn volume of the increment against the largest of its own, the run's mean per
    /// increment so far and `WEAR_FLOOR` of the wear of `b`'s normal forces sliding the
    /// program's travel per increment (eq. 7 in gross slip), the normal force (eq. 1's
    /// resultant) against its own, and the tangential forces node by node against all
    /// of `b`'s forces (`|ΔP_T|_2 / |P|_2`). These are the state's memory: a node that
    /// sticks keeps its traction into later increments and cycles, so an error there
    /// wears later increments where each increment's own wear agrees (a coarse
    /// indentation's locked-in tractions wore the first cycle 5 % more).
    fn disagreement(
        &self,
        s: &State,
        (a, ra): (&State, &StepReport),
        (b, rb): (&State, &StepReport),
    ) -> f64 {
        let worn: f64 = s.wear.iter().zip(&self.weights).map(|(w, i)| w * i).sum();
        let mean = worn / s.increments.max(1) as f64;
        let sliding: f64 = (0..self.n_nodes())
            .map(|i| self.weights[i] * self.laws[i].kappa * b.p[3 * i].max(0.0))
            .sum::<f64>()
            * self.options.travel_per_increment;
        let scale = rb.worn_volume.abs().max(mean).max(WEAR_FLOOR * sliding);
        let volume =
            if scale > 0.0 { (ra.worn_volume - rb.worn_volume).abs() / scale } else { 0.0 };
        let force = |x: &State| (0..self.n_nodes()).map(|i| x.p[3 * i]).sum::<f64>();
        let (fa, fb) = (force(a), force(b));
        let normal = if fb.abs() > 0.0 { (fa - fb).abs() / fb.abs() } else { 0.0 };
        volume.max(normal).max(tangential_change(&a.p, &b.p))
    }
}

/// `|a_T - b_T|_2 / |b|_2` of two force vectors (P_n, P_t, P_o per node; 0 when `b` is zero).
fn tangential_change(a: &[f64], b: &[f64]) -> f64 {
    let diff: f64 = a
        .chunks(3)
        .zip(b.chunks(3))
        .map(|(x, y)| (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2))
        .sum();
    let scale: f64 = b.iter().map(|v| v * v).sum();
    if scale > 0.0 {
        (diff / scale).sqrt()
    } else {
        0.0
    }
}
