//! Cycle jumping: when the wear per cycle changes slowly, the wear gap `w̄`, the slip
//! path and the dissipation are carried over `J` cycles at the rate of the last computed
//! cycle (Euler in the cycle count), and with them the contact forces, displacements and
//! slip references, so that the next cycle starts near the equilibrium of the advanced
//! wear gap (from the forces of the old one, its re-equilibration slipped and wore: the
//! check and settle cycles of the half-space fretting-wear scene wore up to 2.9 times a
//! cycle computed in sequence). The next cycle is computed in full to check: with its
//! rate `r'` the jump is corrected to the trapezoidal rule, `w̄ += J/2 (r' - r)`, and
//! `J/2 max|r' - r|` over the largest wear gap estimates the error of the Euler jump. A
//! jump whose estimate exceeds the tolerance is taken back and retried smaller, down to
//! none (the cycles then go on in sequence); the next jump's size follows the estimate
//! (the trapezoidal error grows as `J^2`). No jump is made until two cycles say that one
//! of a single cycle would be within the tolerance (`may_jump`): running-in, whose rate
//! still changes fast, is computed cycle by cycle. The next jump goes from the cycle
//! after the check cycle, at its rate, judged against the check cycle's.
use crate::state::State;

/// What a cycle changed: per node the wear gap and slip path, the dissipation and the time.
#[derive(Debug, Clone, PartialEq)]
pub struct Rates {
    pub wear: Vec<f64>,
    pub slip_path: Vec<f64>,
    pub dissipation: f64,
    pub time: f64,
    /// The contact forces, displacements and slip references, carried along so that the
    /// state after a jump is near the equilibrium of its wear gap.
    pub p: Vec<f64>,
    pub u: Vec<f64>,
    pub slip_ref: Vec<[f64; 2]>,
}

impl Rates {
    /// The change from `start` to `end` (one cycle).
    pub fn between(start: &State, end: &State) -> Rates {
        let diff = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x - y).collect();
        Rates {
            wear: diff(&end.wear, &start.wear),
            slip_path: diff(&end.slip_path, &start.slip_path),
            dissipation: end.dissipation - start.dissipation,
            time: end.time - start.time,
            p: diff(&end.p, &start.p),
            u: diff(&end.u, &start.u),
            slip_ref: end
                .slip_ref
                .iter()
                .zip(&start.slip_ref)
                .map(|(a, b)| [a[0] - b[0], a[1] - b[1]])
                .collect(),
        }
    }

    /// `state` advanced by `cycles` times these rates (the wear gap and slip path never
    /// decrease, the normal forces stay compressive).
    pub fn advance(&self, state: &State, cycles: f64) -> State {
        let mut s = state.clone();
        s.wear.iter_mut().zip(&self.wear).for_each(|(w, r)| *w += cycles * r.max(0.0));
        s.slip_path.iter_mut().zip(&self.slip_path).for_each(|(w, r)| *w += cycles * r.max(0.0));
        s.dissipation += cycles * self.dissipation;
        s.time += cycles * self.time;
        s.p.iter_mut().zip(&self.p).for_each(|(v, r)| *v += cycles * r);
        s.p.iter_mut().step_by(3).for_each(|v| *v = v.max(0.0));
        s.u.iter_mut().zip(&self.u).for_each(|(v, r)| *v += cycles * r);
        s.slip_ref.iter_mut().zip(&self.slip_ref).for_each(|(v, r)| {
            v[0] += cycles * r[0];
            v[1] += cycles * r[1];
        });
        s
    }
}

/// The controller's verdict on a check cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Check {
    /// `J/2 max|r' - r|` over the largest wear gap.
    pub error: f64,
    pub accepted: bool,
    /// The size of the next jump (or of the retry when not accepted: 0 for none).
    pub next: usize,
}

/// Judges a jump of `size` cycles made at the rate `before` by the check cycle's rate
/// `after`, at the wear gaps `wear` (the end of the check cycle), against `tolerance`.
pub fn check(size: usize, before: &Rates, after: &Rates, wear: &[f64], tolerance: f64) -> Check {
    let top = wear.iter().fold(0.0f64, |m, w| m.max(w.abs()));
    let change = before.wear.iter().zip(&after.wear).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let error = if top > 0.0 { 0.5 * size as f64 * change / top } else { 0.0 };
    let accepted = error <= tolerance;
    // The estimate grows as J^2 (a rate change ~ J over J cycles): the next size from
    // its square root, with a margin, growing by at most 2.
    let factor = if error > 0.0 { (0.9 * (tolerance / error).sqrt()).min(2.0) } else { 2.0 };
    let next = ((size as f64 * factor).floor() as usize).max(1);
    Check { error, accepted, next: if accepted { next } else { next.min(size - 1) } }
}

/// Whether a jump may go from a cycle of rate `after` that followed one of rate `before`
/// in sequence: a jump of a single cycle at `after` would be within `tolerance` by
/// `check`'s estimate (wear gaps `wear`).
pub fn may_jump(before: &Rates, after: &Rates, wear: &[f64], tolerance: f64) -> bool {
    check(1, before, after, wear, tolerance).accepted
}

/// The fewest cycles computed of a segment of `repeat` cycles with outputs every
/// `every`-th under cycle jumps: two in sequence before the first jump (`may_jump`),
/// then per jump its check cycle and the cycle after it, the jumps growing by at most 2
/// from a single cycle (`check`) and ending short of the next output cycle (whose check
/// cycle may be it). Cost estimates bound a run from below with it; a rate that keeps
/// changing computes more.
pub fn fewest_cycles(repeat: usize, every: usize) -> usize {
    let (mut done, mut computed, mut size) = (repeat.min(2), repeat.min(2), 1);
    while done < repeat {
        let next_output = ((done / every.max(1) + 1) * every.max(1)).min(repeat);
        let jump = size.min(next_output - (done + 1));
        let after = if jump == 0 { 1 } else { (repeat - done - jump).min(2) };
        (done, computed) = (done + jump + after, computed + after);
        size = if jump == 0 { size } else { 2 * size };
    }
    computed
}

/// The check cycle's end state corrected from the Euler jump to the trapezoidal rule.
pub fn correct(end: &State, size: usize, before: &Rates, after: &Rates) -> State {
    let half = 0.5 * size as f64;
    let mut s = end.clone();
    s.wear
        .iter_mut()
        .zip(after.wear.iter().zip(&before.wear))
        .for_each(|(w, (a, b))| *w = (*w + half * (a - b)).max(0.0));
    s.slip_path
        .iter_mut()
        .zip(after.slip_path.iter().zip(&before.slip_path))
        .for_each(|(w, (a, b))| *w = (*w + half * (a - b)).max(0.0));
    s.dissipation += half * (after.dissipation - before.dissipation);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rates(w: &[f64]) -> Rates {
        Rates {
            wear: w.to_vec(),
            slip_path: w.to_vec(),
            dissipation: w.iter().sum(),
            time: 20.0,
            p: vec![],
            u: vec![],
            slip_ref: vec![],
        }
    }

    /// 500 cycles, one output at the end: 2, then 2 per jump of 1, 2, ..., 128 (255
    /// cycles, done at 273), and one of 226 before the last: 19. Outputs every 100th cycle cut
    /// the jumps short of cycles 100, 200, ...; a billion cycles take 61.
    #[test]
    fn the_fewest_cycles_grow_with_the_log_of_the_cycles() {
        assert_eq!([0, 1, 2, 3, 4, 5].map(|n| fewest_cycles(n, n)), [0, 1, 2, 3, 3, 4]);
        assert_eq!(fewest_cycles(500, 500), 19);
        assert!(fewest_cycles(500, 100) > 20 && fewest_cycles(500, 100) < 40);
        assert_eq!(fewest_cycles(1_000_000_000, 1_000_000_000), 61);
    }

    #[test]
    fn a_constant_rate_is_exact_and_the_jump_doubles() {
        let r = rates(&[1e-9, 2e-9]);
        let c = check(8, &r, &r, &[1e-6, 2e-6], 1e-3);
        assert_eq!(c, Check { error: 0.0, accepted: true, next: 16 });
    }

    #[test]
    fn a_changing_rate_shrinks_or_rejects_the_jump() {
        let (a, b) = (rates(&[1e-9, 2e-9]), rates(&[1e-9, 1e-9]));
        // J/2 |Δr| / w_max = 50 * 1e-9 / 1e-6 = 0.05
        let c = check(100, &a, &b, &[1e-6, 1e-6], 1e-2);
        assert!(!c.accepted && (c.error - 0.05).abs() < 1e-12 && c.next == 40, "{c:?}");
        let c = check(100, &a, &b, &[1e-6, 1e-6], 0.1);
        assert!(c.accepted && c.next == 127, "{c:?}");
        // A jump of one cycle is judged like any other: beyond the tolerance it is
        // taken back and none is made (0.5 * 1e-9 / 1e-6 = 5e-4).
        let c = check(1, &a, &b, &[1e-6, 1e-6], 1e-4);
        assert!(!c.accepted && c.next == 0, "{c:?}");
        assert!(!may_jump(&a, &b, &[1e-6, 1e-6], 1e-4) && may_jump(&a, &b, &[1e-6, 1e-6], 1e-3));
    }
}
