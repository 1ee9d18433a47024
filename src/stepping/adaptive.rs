//! Increments halved when they fail (`SolverOptions::max_cuts`) and refined where their
//! wear-time error exceeds `SolverOptions::wear_tolerance`.
use super::{Solver, Start, SHIFT_SIGN};
use crate::bulk::LoadResponse;
use crate::error::Result;
use crate::newton::Frozen;
use crate::state::{Drive, State, StepReport};
use crate::summary::SurfaceSummary;

/// Halvings of one increment the wear-error control may make (64 sub-increments).
const ADAPTIVE_DEPTH: usize = 6;

impl Solver {
    /// Solves to (`external`, `drive`) from `s`, halving the increment up to `cuts` times
    /// (the halves start from the converged forces, not from `start`).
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
        let adaptive = self.options.wear_tolerance.filter(|_| self.wears());
        let Some(tol) = adaptive else {
            return match self.solve_increment(s, external, drive, start, report, jacobian) {
                Ok(()) => Ok(()),
                Err(e) if cuts == 0 => Err(e),
                Err(_) => self.cut(s, external, drive, cuts, report, jacobian),
            };
        };
        // Adaptive increments keep `s` as the start of their checks. The checks solve
        // more than they keep: the increment's wear, work and statuses are those of the
        // accepted path, added to what the report held before (Newton's counts are all of it).
        let (before, volume, work) = (s.clone(), report.worn_volume, report.dissipation);
        let mut one = s.clone();
        match self.solve_increment(&mut one, external, drive, start, report, jacobian) {
            Ok(()) => {
                self.refine(s, one, external, drive, tol, ADAPTIVE_DEPTH, report, jacobian)?;
                report.worn_volume = volume
                    + s.wear
                        .iter()
                        .zip(&before.wear)
                        .zip(&self.weights)
                        .map(|((a, b), w)| w * (a - b))
                        .sum::<f64>();
                report.dissipation = work + s.dissipation - before.dissipation;
                report.count_statuses(&s.status);
                Ok(())
            }
            Err(e) if cuts == 0 => Err(e),
            Err(_) => self.cut(s, external, drive, cuts, report, jacobian),
        }
    }

    /// The increment from `s` to the target as two halves, each allowed `cuts - 1` more halvings.
    fn cut(
        &self,
        s: &mut State,
        external: &LoadResponse,
        drive: [Drive; 3],
        cuts: usize,
        report: &mut StepReport,
        jacobian: &mut Option<Frozen>,
    ) -> Result<()> {
        let (mid, mid_drive) = self.between(s, external, drive, 0.5);
        self.advance(s, &mid, mid_drive, cuts - 1, None, report, jacobian)?;
        self.advance(s, external, drive, cuts - 1, None, report, jacobian)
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
        let (f0, sum) = (s.foundation, SurfaceSummary::of(s, &self.weights, &self.patch_edge));
        let position = [f0.d_n, f0.d_t, f0.d_o];
        let mid_drive: [Drive; 3] = std::array::from_fn(|k| match drive[k] {
            Drive::Position(v) => Drive::Position(position[k] + theta * (v - position[k])),
            // The rig's force balances the contact's resultant (`SHIFT_SIGN`).
            Drive::Force(v) => {
                let f0 = SHIFT_SIGN[k] * sum.force[k];
                Drive::Force(f0 + theta * (v - f0))
            }
        });
        (mid, mid_drive)
    }

    /// Adaptive increments (`SolverOptions::wear_tolerance`): `one` is `s` taken to the
    /// target in one step; two half steps check it. Where their wear gaps differ by
    /// more than `tol` of the largest wear-gap increment, each half is refined the same
    /// way (at most `depth` more halvings); otherwise the two halves are taken. Halves
    /// that do not converge leave the single step, which did.
    #[allow(clippy::too_many_arguments)]
    fn refine(
        &self,
        s: &mut State,
        one: State,
        external: &LoadResponse,
        drive: [Drive; 3],
        tol: f64,
        depth: usize,
        report: &mut StepReport,
        jacobian: &mut Option<Frozen>,
    ) -> Result<()> {
        let (mid, mid_drive) = self.between(s, external, drive, 0.5);
        let mut half = s.clone();
        let halves = self
            .solve_increment(&mut half, &mid, mid_drive, None, report, jacobian)
            .and_then(|()| {
                let mut two = half.clone();
                self.solve_increment(&mut two, external, drive, None, report, jacobian)
                    .map(|()| two)
            });
        let Ok(two) = halves else {
            *s = one;
            return Ok(());
        };
        let scale = two.wear.iter().zip(&s.wear).fold(0.0f64, |m, (a, b)| m.max(a - b));
        let error = one.wear.iter().zip(&two.wear).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        if error <= tol * scale || depth == 0 {
            *s = two;
            return Ok(());
        }
        self.refine(s, half, &mid, mid_drive, tol, depth - 1, report, jacobian)?;
        let mut rest = s.clone();
        self.solve_increment(&mut rest, external, drive, None, report, jacobian)?;
        self.refine(s, rest, external, drive, tol, depth - 1, report, jacobian)
    }
}
