//! The progress line of a run on stderr: redrawn in place on a terminal, every 10 %
//! otherwise; the setup and resume lines before it.
use fretting::run::{Event, Run};
use std::io::{IsTerminal, Write};
use std::time::Instant;

pub struct Progress {
    quiet: bool,
    resumed: bool,
    start: Instant,
    last: Instant,
    tty: bool,
    decile: usize,
    /// Increments at the last line shown.
    shown: Option<usize>,
    /// The place in the program where this session started (a resumed run's checkpoint).
    first: usize,
    /// Whether the contact at the patch's edge was reported.
    edge_told: bool,
}

impl Progress {
    pub fn new(quiet: bool, resumed: bool) -> Progress {
        Progress {
            quiet,
            resumed,
            start: Instant::now(),
            last: Instant::now(),
            tty: std::io::stderr().is_terminal(),
            decile: 0,
            shown: None,
            first: 0,
            edge_told: false,
        }
    }

    pub fn event(&mut self, run: &Run, event: Event) {
        if self.quiet {
            return;
        }
        match event {
            Event::Start => {
                let m = &run.scene.model;
                let _ = writeln!(
                    std::io::stderr(),
                    "{}: {} condensed to {} contact nodes in {:.2} s; {} increments",
                    run.scene.file.title,
                    m.describe_body(),
                    m.surface.len(),
                    run.setup_seconds,
                    run.schedule.len()
                );
                if self.resumed {
                    let _ = writeln!(
                        std::io::stderr(),
                        "resumed at increment {} of {}",
                        run.next,
                        run.schedule.len()
                    );
                }
                self.start = Instant::now();
                self.first = run.next;
            }
            Event::Increment(step) => {
                let n = run.solver.summary().edge_contact;
                if n > 0 && !self.edge_told {
                    self.edge_told = true;
                    if self.tty {
                        let _ = writeln!(std::io::stderr());
                    }
                    let _ = writeln!(std::io::stderr(), "warning: at increment {} the contact reaches {n} nodes of the patch's edge: the patch may cut it off (enlarge contact.region)", step.number);
                }
                self.show(run, false)
            }
            Event::Stop => self.show(run, true),
        }
    }

    fn show(&mut self, run: &Run, force: bool) {
        let (done, total) = (run.next, run.schedule.len());
        let decile = 10 * done / total.max(1);
        let due =
            if self.tty { self.last.elapsed().as_secs_f64() > 0.2 } else { decile > self.decile };
        if !(due || force) || (force && !self.tty && self.shown == Some(done)) {
            return;
        }
        self.shown = Some(done);
        self.last = Instant::now();
        self.decile = decile;
        let frac = done as f64 / total.max(1) as f64;
        let bar: String =
            (0..30).map(|k| if (k as f64) < 30.0 * frac { '#' } else { '.' }).collect();
        let cycles = run.scene.program.cycles();
        let cycle = run.cycle_of(done.saturating_sub(1));
        let t = &run.totals;
        let per = if t.increments > 0 { t.iterations as f64 / t.increments as f64 } else { 0.0 };
        let elapsed = self.start.elapsed().as_secs_f64();
        let eta = eta(elapsed, self.first, done, total);
        let cyc = if cycles > 0 { format!(" cycle {cycle}/{cycles}") } else { String::new() };
        let krylov = if t.krylov_iterations > 0 {
            format!(
                ", Krylov {:.1} it/Newton it",
                t.krylov_iterations as f64 / t.iterations.max(1) as f64
            )
        } else {
            String::new()
        };
        let chord = if t.chord_steps > 0 {
            format!(", chord {:.2} steps/inc", t.chord_steps as f64 / t.increments.max(1) as f64)
        } else {
            String::new()
        };
        let edge = match run.solver.summary().edge_contact {
            0 => String::new(),
            n => format!(" | WARNING contact at the patch edge ({n} nodes)"),
        };
        let line = format!("[{bar}] {:5.1}%{cyc} increment {done}/{total} | Newton {per:.2} it/inc{krylov}{chord} | {elapsed:.1} s, ETA {eta:.0} s{edge}", 100.0 * frac);
        let mut err = std::io::stderr();
        if self.tty {
            let _ = write!(err, "\r{line}\x1b[K");
            if force {
                let _ = writeln!(err);
            }
        } else {
            let _ = writeln!(err, "{line}");
        }
    }
}

/// Seconds to the end at the pace of this session: `elapsed` seconds took the run from
/// increment `first` to `done` of `total` (jumped cycles count as passed).
fn eta(elapsed: f64, first: usize, done: usize, total: usize) -> f64 {
    match done.saturating_sub(first) {
        0 => 0.0,
        passed => elapsed / passed as f64 * total.saturating_sub(done) as f64,
    }
}

#[cfg(test)]
mod tests {
    use super::eta;

    #[test]
    fn eta_counts_only_this_sessions_pace() {
        // A fresh run: 10 of 100 increments in 5 s leaves 45 s.
        assert_eq!(eta(5.0, 0, 10, 100), 45.0);
        // Resumed at 6033 of 8000, one increment in 4.8 s: 1966 more take 9436.8 s (the
        // whole run's share would give 2 s).
        assert!((eta(4.8, 6033, 6034, 8000) - 4.8 * 1966.0).abs() < 1e-9);
        assert_eq!(eta(3.0, 50, 50, 100), 0.0);
        assert_eq!(eta(3.0, 0, 100, 100), 0.0);
    }
}
