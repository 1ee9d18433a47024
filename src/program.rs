//! Load programs: the history of the foundation's motion and of the load-pattern
//! amplitudes, as ramps (linear in each increment; a hold is a ramp with no target)
//! and cycles of ramps. The solver is rate independent, so a ramp sequence traces the
//! same path as any smooth history through the same turning points.
use crate::error::{invalid, Result};
use crate::state::{Drive, Foundation};

/// One linear segment: in `increments` equal increments over `duration` seconds to the
/// targets; `None` keeps a quantity where it is.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Ramp {
    pub increments: usize,
    /// Length in seconds (default: one second per increment).
    pub duration: Option<f64>,
    /// Foundation indentation `d_n` at the end (m).
    pub indentation: Option<f64>,
    /// Foundation tangential displacements `(d_t, d_o)` at the end (m).
    pub tangential: Option<[f64; 2]>,
    /// Instead of `indentation`: the normal force on the foundation at the end (N,
    /// towards the body), the indentation then solved for (`Drive::Force`).
    pub normal_force: Option<f64>,
    /// Instead of `tangential`: the tangential forces `(Q_t, Q_o)` at the end (N).
    pub tangential_force: Option<[f64; 2]>,
    /// Load-pattern amplitudes at the end, by pattern index.
    pub loads: Vec<(usize, f64)>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Segment {
    Ramp(Ramp),
    /// `repeat` times the ramps in order.
    Cycles {
        repeat: usize,
        ramps: Vec<Ramp>,
    },
}

/// Where the loading is at the end of an increment.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    pub time: f64,
    /// The position of the position-driven directions.
    pub foundation: Foundation,
    /// The force (N) of each force-driven direction (n, t, o); `None`: position-driven.
    pub force: [Option<f64>; 3],
    pub amplitudes: Vec<f64>,
}

impl Point {
    /// How each of the foundation's directions is driven to this point.
    pub fn drive(&self) -> [Drive; 3] {
        let position = [self.foundation.d_n, self.foundation.d_t, self.foundation.d_o];
        std::array::from_fn(|k| self.force[k].map_or(Drive::Position(position[k]), Drive::Force))
    }
}

/// One increment of a program, with its place in it.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Increment number, from 1.
    pub number: usize,
    pub dt: f64,
    pub to: Point,
    /// Cycle number from 1 inside a `Cycles` segment, 0 outside.
    pub cycle: usize,
    /// Index of the ramp inside its cycle (or of the segment outside cycles).
    pub ramp: usize,
    /// The last increment of its ramp: an output point.
    pub ramp_end: bool,
    /// The last increment of its cycle (or a ramp outside cycles).
    pub cycle_end: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    pub segments: Vec<Segment>,
    pub n_patterns: usize,
}

impl Ramp {
    /// Refuses a ramp (at the scene key `at`) without increments, with a bad duration, a
    /// direction driven both ways, an unknown load pattern or a target not finite (the
    /// first named by its key).
    fn check(&self, at: &str, patterns: &[String]) -> Result<()> {
        if self.increments == 0 {
            return invalid!(format!("{at}.increments"), "must be >= 1");
        }
        if let Some(d) = self.duration {
            if !(d > 0.0) || !d.is_finite() {
                return invalid!(format!("{at}.duration"), "must be positive, got {d}");
            }
        }
        if self.indentation.is_some() && self.normal_force.is_some()
            || self.tangential.is_some() && self.tangential_force.is_some()
        {
            return invalid!(at, "a direction is driven by a position or by a force, not both (indentation or normal-force, tangential or tangential-force)");
        }
        if let Some((i, _)) = self.loads.iter().find(|l| l.0 >= patterns.len()) {
            return invalid!(
                format!("{at}.loads"),
                "load pattern {i} does not exist ({} defined)",
                patterns.len()
            );
        }
        let mut targets: Vec<(String, Vec<f64>)> = vec![
            ("indentation".into(), self.indentation.into_iter().collect()),
            ("tangential".into(), self.tangential.into_iter().flatten().collect()),
            ("normal-force".into(), self.normal_force.into_iter().collect()),
            ("tangential-force".into(), self.tangential_force.into_iter().flatten().collect()),
        ];
        targets
            .extend(self.loads.iter().map(|&(i, v)| (format!("loads.{}", patterns[i]), vec![v])));
        for (name, v) in &targets {
            crate::error::check_finite(&format!("{at}.{name}"), v)?;
        }
        Ok(())
    }

    /// Whether each direction (normal, t, o) is driven by force (`Some(true)`), by
    /// position (`Some(false)`) or left as it was (`None`).
    fn drives(&self) -> [Option<bool>; 3] {
        let by_force = [
            self.normal_force.is_some(),
            self.tangential_force.is_some(),
            self.tangential_force.is_some(),
        ];
        let by_position =
            [self.indentation.is_some(), self.tangential.is_some(), self.tangential.is_some()];
        std::array::from_fn(|d| match (by_force[d], by_position[d]) {
            (true, _) => Some(true),
            (false, true) => Some(false),
            _ => None,
        })
    }
}

/// A direction may start force-driven from rest, not switch between position and
/// force: the force (or position) at the switch is only known once the run is there.
fn check_drives(segments: &[Segment]) -> Result<()> {
    let mut mode: [Option<bool>; 3] = [None; 3];
    let names = ["normal", "tangential (t)", "tangential (o)"];
    let by = |force: bool| if force { "force" } else { "position" };
    for (k, s) in segments.iter().enumerate() {
        let ramps = match s {
            Segment::Ramp(r) => std::slice::from_ref(r),
            Segment::Cycles { ramps, .. } => ramps.as_slice(),
        };
        for r in ramps {
            for (d, now) in r.drives().into_iter().enumerate() {
                match (mode[d], now) {
                    (Some(a), Some(b)) if a != b => {
                        return invalid!(
                            format!("program[{k}]"),
                            "the {} direction is driven by {} before and by {} here; a direction keeps one drive through the program",
                            names[d], by(a), by(b)
                        )
                    }
                    (None, Some(b)) => mode[d] = Some(b),
                    _ => {}
                }
            }
        }
    }
    Ok(())
}

/// The program's increments (it is expanded into them, `steps`), counted without
/// overflow before anything is allocated.
fn count_increments(segments: &[Segment]) -> Result<usize> {
    let mut total = 0usize;
    for (k, s) in segments.iter().enumerate() {
        let what = format!("program[{k}]");
        let n = match s {
            Segment::Ramp(r) => r.increments,
            Segment::Cycles { repeat, ramps } => {
                let per = ramps.iter().try_fold(0usize, |a, r| a.checked_add(r.increments));
                crate::sizes::product(
                    &what,
                    *repeat,
                    per.ok_or_else(|| {
                        crate::error::Error::invalid(&what, "the increments per cycle overflow")
                    })?,
                )?
            }
        };
        total = total.checked_add(n).ok_or_else(|| {
            crate::error::Error::invalid("program", "the load program's increments overflow")
        })?;
    }
    Ok(total)
}

impl Program {
    /// The program of `segments` over the load patterns named `patterns`.
    pub fn new(segments: Vec<Segment>, patterns: &[String]) -> Result<Program> {
        if segments.is_empty() {
            return invalid!("program", "the load program is empty");
        }
        check_drives(&segments)?;
        for (k, s) in segments.iter().enumerate() {
            match s {
                Segment::Ramp(r) => r.check(&format!("program[{k}]"), patterns)?,
                Segment::Cycles { repeat, ramps } => {
                    if *repeat == 0 || ramps.is_empty() {
                        return invalid!(
                            format!("program[{k}]"),
                            "cycles need repeat >= 1 and at least one ramp"
                        );
                    }
                    for (j, r) in ramps.iter().enumerate() {
                        r.check(&format!("program[{k}].ramps[{j}]"), patterns)?;
                    }
                }
            }
        }
        let total = count_increments(&segments)?;
        let per_step = std::mem::size_of::<Step>() + 8 * patterns.len();
        crate::sizes::require(
            "program",
            &format!("the load program's {total} increments"),
            crate::sizes::product("program", total, per_step)? as u64,
        )?;
        Ok(Program { segments, n_patterns: patterns.len() })
    }

    /// Total number of increments.
    pub fn len(&self) -> usize {
        self.segments
            .iter()
            .map(|s| match s {
                Segment::Ramp(r) => r.increments,
                Segment::Cycles { repeat, ramps } => {
                    repeat * ramps.iter().map(|r| r.increments).sum::<usize>()
                }
            })
            .sum()
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Total number of cycles.
    pub fn cycles(&self) -> usize {
        self.segments
            .iter()
            .map(|s| if let Segment::Cycles { repeat, .. } = s { *repeat } else { 0 })
            .sum()
    }

    /// Every increment in order, from rest (foundation and amplitudes zero at t = 0).
    pub fn steps(&self) -> Vec<Step> {
        let mut out = Vec::with_capacity(self.len());
        let mut at = Point {
            time: 0.0,
            foundation: Foundation::default(),
            force: [None; 3],
            amplitudes: vec![0.0; self.n_patterns],
        };
        let mut cycle_base = 0;
        for (k, s) in self.segments.iter().enumerate() {
            match s {
                Segment::Ramp(r) => ramp_steps(r, &mut at, 0, k, true, &mut out),
                Segment::Cycles { repeat, ramps } => {
                    for c in 1..=*repeat {
                        for (j, r) in ramps.iter().enumerate() {
                            ramp_steps(
                                r,
                                &mut at,
                                cycle_base + c,
                                j,
                                j + 1 == ramps.len(),
                                &mut out,
                            );
                        }
                    }
                    cycle_base += repeat;
                }
            }
        }
        out
    }
}

fn ramp_steps(
    r: &Ramp,
    at: &mut Point,
    cycle: usize,
    ramp: usize,
    last_of_cycle: bool,
    out: &mut Vec<Step>,
) {
    let start = at.clone();
    let mut end = start.clone();
    if let Some(d) = r.indentation {
        end.foundation.d_n = d;
    }
    if let Some([t, o]) = r.tangential {
        end.foundation.d_t = t;
        end.foundation.d_o = o;
    }
    // A force-driven direction ramps from its last force (from rest: 0).
    if let Some(f) = r.normal_force {
        end.force[0] = Some(f);
    }
    if let Some([t, o]) = r.tangential_force {
        end.force[1] = Some(t);
        end.force[2] = Some(o);
    }
    for &(i, a) in &r.loads {
        end.amplitudes[i] = a;
    }
    let n = r.increments;
    let dt = r.duration.unwrap_or(n as f64) / n as f64;
    let lerp = |a: f64, b: f64, s: f64| a + (b - a) * s;
    for k in 1..=n {
        let s = k as f64 / n as f64;
        let to = if k == n {
            Point { time: start.time + dt * n as f64, ..end.clone() }
        } else {
            Point {
                time: start.time + dt * k as f64,
                foundation: Foundation {
                    d_n: lerp(start.foundation.d_n, end.foundation.d_n, s),
                    d_t: lerp(start.foundation.d_t, end.foundation.d_t, s),
                    d_o: lerp(start.foundation.d_o, end.foundation.d_o, s),
                },
                force: std::array::from_fn(|d| {
                    end.force[d].map(|f| lerp(start.force[d].unwrap_or(0.0), f, s))
                }),
                amplitudes: start
                    .amplitudes
                    .iter()
                    .zip(&end.amplitudes)
                    .map(|(a, b)| lerp(*a, *b, s))
                    .collect(),
            }
        };
        out.push(Step {
            number: out.len() + 1,
            dt,
            to,
            cycle,
            ramp,
            ramp_end: k == n,
            cycle_end: k == n && last_of_cycle,
        });
    }
    *at = out.last().unwrap().to.clone();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cycles_expand_to_increments_through_the_turning_points() {
        let up = Ramp {
            increments: 2,
            indentation: Some(1.0),
            loads: vec![(0, 4.0)],
            ..Default::default()
        };
        let down = Ramp { increments: 2, indentation: Some(0.0), ..Default::default() };
        let p = Program::new(
            vec![
                Segment::Ramp(Ramp {
                    increments: 1,
                    tangential: Some([0.5, 0.0]),
                    ..Default::default()
                }),
                Segment::Cycles { repeat: 3, ramps: vec![up, down] },
            ],
            &["Q".into()],
        )
        .unwrap();
        assert_eq!((p.len(), p.cycles()), (13, 3));
        let s = p.steps();
        assert_eq!(s.len(), 13);
        assert_eq!(s[1].to.foundation.d_n, 0.5);
        assert_eq!(s[1].to.amplitudes, vec![2.0]);
        assert_eq!(s[2].to.foundation.d_n, 1.0);
        assert!(s[2].ramp_end && !s[2].cycle_end && s[4].cycle_end);
        assert_eq!(s[4].to.amplitudes, vec![4.0], "a ramp without a load target holds it");
        assert_eq!(s[12].cycle, 3);
        assert_eq!(s[12].to.foundation.d_t, 0.5);
        assert_eq!(s[12].to.time, 13.0);
        assert_eq!(s.iter().map(|x| x.number).collect::<Vec<_>>(), (1..=13).collect::<Vec<_>>());
    }

    #[test]
    fn rejects_bad_programs() {
        let e = Program::new(vec![], &[]).unwrap_err();
        assert_eq!(e.key(), Some("program"), "{e}");
        let e =
            Program::new(vec![Segment::Ramp(Ramp { increments: 0, ..Default::default() })], &[])
                .unwrap_err();
        assert_eq!(e.key(), Some("program[0].increments"), "{e}");
        let e = Program::new(
            vec![Segment::Ramp(Ramp {
                increments: 1,
                loads: vec![(2, 1.0)],
                ..Default::default()
            })],
            &["Q".into()],
        )
        .unwrap_err();
        assert_eq!(e.key(), Some("program[0].loads"), "{e}");
        let e = Program::new(
            vec![Segment::Ramp(Ramp {
                increments: 1,
                indentation: Some(f64::NAN),
                ..Default::default()
            })],
            &[],
        )
        .unwrap_err();
        assert_eq!(e.key(), Some("program[0].indentation[0]"), "{e}");
    }

    #[test]
    fn force_driven_directions_ramp_from_rest_and_keep_their_drive() {
        let press = Ramp { increments: 2, normal_force: Some(10.0), ..Default::default() };
        let slide = Ramp { increments: 2, tangential: Some([1.0, 0.0]), ..Default::default() };
        let p = Program::new(
            vec![
                Segment::Ramp(press.clone()),
                Segment::Cycles { repeat: 2, ramps: vec![slide.clone()] },
            ],
            &[],
        )
        .unwrap();
        let s = p.steps();
        assert_eq!(
            s[0].to.drive(),
            [Drive::Force(5.0), Drive::Position(0.0), Drive::Position(0.0)]
        );
        assert_eq!(
            s[3].to.drive(),
            [Drive::Force(10.0), Drive::Position(1.0), Drive::Position(0.0)],
            "the force is held"
        );
        let e = Program::new(
            vec![
                Segment::Ramp(press.clone()),
                Segment::Ramp(Ramp {
                    increments: 1,
                    indentation: Some(1e-5),
                    ..Default::default()
                }),
            ],
            &[],
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("normal direction is driven by force before and by position here"),
            "{e}"
        );
        let e = Program::new(
            vec![Segment::Ramp(Ramp {
                increments: 1,
                indentation: Some(1e-5),
                normal_force: Some(1.0),
                ..Default::default()
            })],
            &[],
        )
        .unwrap_err();
        assert!(e.to_string().contains("not both"), "{e}");
        let e = Program::new(
            vec![Segment::Ramp(Ramp {
                increments: 1,
                tangential_force: Some([f64::NAN, 0.0]),
                ..Default::default()
            })],
            &[],
        )
        .unwrap_err();
        assert_eq!(e.key(), Some("program[0].tangential-force[0]"), "{e}");
    }
}
