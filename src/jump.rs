//! Cycle jumping: when the wear per cycle
//! changes slowly, the wear gap `w̄`, the slip path and the dissipation are carried over
//! `J` cycles at the rate of the last computed cycle (Euler in the cycle count), and
//! the next cycle is computed in full to check: with its rate `r'` the jump is
//! corrected to the trapezoidal rule, `w̄ += J/2 (r' - r)`, and `J/2 max|r' - r|` over
//! the largest wear gap estimates the error of the Euler jump. A jump whose estimate
//! exceeds the tolerance is taken back and retried smaller; the next jump's size
//! follows the estimate (the trapezoidal error grows as `J^2`). The next jump goes from
//! the cycle after the check cycle, at its rate: on the 160 x 160 half-space Fig. 3 the
//! check cycles of a run whose jumps took their rates wore more than cycles computed in
//! sequence, by an excess that grew jump by jump (to 7 %) and that the estimate cannot
//! see, every check cycle sharing it; the cycle after a check cycle carries less of it.
use crate::state::State;

/// What a cycle changed: per node the wear gap and slip path, the dissipation and the time.
#[derive(Debug, Clone, PartialEq)]
pub struct Rates {
    pub wear: Vec<f64>,
    pub slip_path: Vec<f64>,
    pub dissipation: f64,
    pub time: f64,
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
        }
    }

    /// `state` advanced by `cycles` times these rates (the wear gap and slip path never decrease).
    pub fn advance(&self, state: &State, cycles: f64) -> State {
        let mut s = state.clone();
        s.wear.iter_mut().zip(&self.wear).for_each(|(w, r)| *w += cycles * r.max(0.0));
        s.slip_path.iter_mut().zip(&self.slip_path).for_each(|(w, r)| *w += cycles * r.max(0.0));
        s.dissipation += cycles * self.dissipation;
        s.time += cycles * self.time;
        s
    }
}

/// The controller's verdict on a check cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Check {
    /// `J/2 max|r' - r|` over the largest wear gap.
    pub error: f64,
    pub accepted: bool,
    /// The size of the next jump (or of the retry when not accepted).
    pub next: usize,
}

/// Judges a jump of `size` cycles made at the rate `before` by the check cycle's rate
/// `after`, at the wear gaps `wear` (the end of the check cycle), against `tolerance`.
pub fn check(size: usize, before: &Rates, after: &Rates, wear: &[f64], tolerance: f64) -> Check {
    let top = wear.iter().fold(0.0f64, |m, w| m.max(w.abs()));
    let change = before.wear.iter().zip(&after.wear).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let error = if top > 0.0 { 0.5 * size as f64 * change / top } else { 0.0 };
    let accepted = error <= tolerance || size == 1;
    // The estimate grows as J^2 (a rate change ~ J over J cycles): the next size from
    // its square root, with a margin, growing by at most 2.
    let factor = if error > 0.0 { (0.9 * (tolerance / error).sqrt()).min(2.0) } else { 2.0 };
    let next = ((size as f64 * factor).floor() as usize).max(1);
    Check { error, accepted, next: if accepted { next } else { next.min(size - 1).max(1) } }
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
        Rates { wear: w.to_vec(), slip_path: w.to_vec(), dissipation: w.iter().sum(), time: 20.0 }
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
        assert!(
            check(1, &a, &b, &[1e-6, 1e-6], 1e-9).accepted,
            "a jump of one cycle is always taken"
        );
    }
}
