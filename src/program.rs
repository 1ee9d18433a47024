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

impl Segment {
    /// The segment's ramps: the one ramp, or one cycle's.
    pub fn ramps(&self) -> &[Ramp] {
        match self {
            Segment::Ramp(r) => std::slice::from_ref(r),
            Segment::Cycles { ramps, .. } => ramps,
        }
    }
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
        let position = self.foundation.position();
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
        for r in s.ramps() {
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

/// The program's increments, counted without overflow (a step's number must fit).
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
        count_increments(&segments)?;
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

    /// The fewest increments a run computes under cycle jumps with outputs every
    /// `every`-th cycle: the ramps and `jump::fewest_cycles` of each cycles segment.
    pub fn fewest_increments(&self, every: usize) -> usize {
        let of = |ramps: &[Ramp]| ramps.iter().map(|r| r.increments).sum::<usize>();
        self.segments
            .iter()
            .map(|s| match s {
                Segment::Ramp(r) => r.increments,
                Segment::Cycles { repeat, ramps } => {
                    crate::jump::fewest_cycles(*repeat, every) * of(ramps)
                }
            })
            .sum()
    }

    /// The mean distance the foundation's position-driven tangential directions travel
    /// per increment (m): the straight path between each ramp's targets, over every
    /// cycle, divided by all increments (a force-driven ramp travels an unknown
    /// distance and counts none).
    pub fn travel_per_increment(&self) -> f64 {
        let mut at = [0.0, 0.0];
        let mut travel = 0.0;
        let path = |ramps: &[Ramp], at: &mut [f64; 2]| {
            let mut sum = 0.0;
            for target in ramps.iter().filter_map(|r| r.tangential) {
                sum += (target[0] - at[0]).hypot(target[1] - at[1]);
                *at = target;
            }
            sum
        };
        for s in &self.segments {
            match s {
                Segment::Ramp(r) => travel += path(std::slice::from_ref(r), &mut at),
                // The first cycle from where the program is, the others from its end.
                Segment::Cycles { repeat, ramps } => {
                    travel += path(ramps, &mut at);
                    travel += (repeat - 1) as f64 * path(ramps, &mut at);
                }
            }
        }
        travel / self.len().max(1) as f64
    }

    /// The program's increments, generated as they are asked for (`Schedule`).
    pub fn schedule(&self) -> Schedule {
        Schedule::of(self)
    }
}

/// A ramp's place in the program: its first increment, and the points it starts from
/// in the first cycle of its segment and in the later ones (the same but for the time).
#[derive(Debug, Clone, PartialEq)]
struct Piece {
    ramp: Ramp,
    /// The ramp's first increment (from 0) inside its segment's cycle.
    offset: usize,
    start: [Point; 2],
    index: usize,
    last_of_cycle: bool,
}

/// A segment: `repeat` cycles (1 for a ramp) of `pieces`, from its increment `first`.
#[derive(Debug, Clone, PartialEq)]
struct Block {
    first: usize,
    repeat: usize,
    per_cycle: usize,
    /// The cycle number before the segment's first cycle; None outside cycles.
    cycle_base: Option<usize>,
    /// The length of one cycle (s).
    period: f64,
    pieces: Vec<Piece>,
    /// Whether its first cycle continues the last cycle of the segment before (the same
    /// ramps and increments): its steps start from that cycle's (`Schedule::same_phase`).
    continues: bool,
}

/// The increments of a program, each made when it is asked for: memory and setup
/// grow with the program's segments and ramps, not with its increments.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    blocks: Vec<Block>,
    len: usize,
}

impl Schedule {
    fn of(program: &Program) -> Schedule {
        let mut at = Point {
            time: 0.0,
            foundation: Foundation::default(),
            force: [None; 3],
            amplitudes: vec![0.0; program.n_patterns],
        };
        let (mut blocks, mut first, mut cycle_base) = (Vec::<Block>::new(), 0, 0);
        for s in &program.segments {
            let (repeat, ramps, cycles) = match s {
                Segment::Ramp(r) => (1, std::slice::from_ref(r), false),
                Segment::Cycles { repeat, ramps } => (*repeat, ramps.as_slice(), true),
            };
            let t0 = at.time;
            let mut pieces: Vec<Piece> = vec![];
            let mut offset = 0;
            for (j, r) in ramps.iter().enumerate() {
                let start = at.clone();
                at = ramp_end(r, &start);
                let last_of_cycle = !cycles || j + 1 == ramps.len();
                pieces.push(Piece {
                    ramp: r.clone(),
                    offset,
                    start: [start.clone(), start],
                    index: j,
                    last_of_cycle,
                });
                offset += r.increments;
            }
            let period = at.time - t0;
            // The later cycles start where the first ended.
            for p in pieces.iter_mut() {
                let s = at.clone();
                p.start[1] = Point { time: p.start[1].time + period, ..s };
                at = ramp_end(&p.ramp, &p.start[1]);
            }
            at = Point { time: t0 + repeat as f64 * period, ..at };
            let continues = cycles
                && blocks.last().is_some_and(|b| {
                    b.cycle_base.is_some()
                        && b.pieces.len() == pieces.len()
                        && b.pieces.iter().zip(&pieces).all(|(a, p)| {
                            a.ramp.increments == p.ramp.increments
                                && step_dt(&a.ramp) == step_dt(&p.ramp)
                        })
                });
            blocks.push(Block {
                first,
                repeat,
                per_cycle: offset,
                cycle_base: cycles.then_some(cycle_base),
                period,
                pieces,
                continues,
            });
            first += repeat * offset;
            if cycles {
                cycle_base += repeat;
            }
        }
        Schedule { blocks, len: first }
    }

    /// Total number of increments.
    pub fn len(&self) -> usize {
        self.len
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The block of increment `k` (from 0) and `k`'s cycle (from 0) and place in it.
    fn locate(&self, k: usize) -> Option<(usize, usize, usize)> {
        if k >= self.len {
            return None;
        }
        let b = self.blocks.partition_point(|b| b.first <= k) - 1;
        let local = k - self.blocks[b].first;
        let per = self.blocks[b].per_cycle;
        Some((b, local / per, local % per))
    }

    /// Increment `k` (from 0), None beyond the program.
    pub fn get(&self, k: usize) -> Option<Step> {
        let (b, c, r) = self.locate(k)?;
        let block = &self.blocks[b];
        let j = block.pieces.partition_point(|p| p.offset <= r) - 1;
        let piece = &block.pieces[j];
        let start = match c {
            0 => piece.start[0].clone(),
            _ => Point {
                time: piece.start[1].time + (c - 1) as f64 * block.period,
                ..piece.start[1].clone()
            },
        };
        let (i, n) = (r - piece.offset + 1, piece.ramp.increments);
        Some(Step {
            number: k + 1,
            dt: step_dt(&piece.ramp),
            to: ramp_point(&piece.ramp, &start, i),
            cycle: block.cycle_base.map_or(0, |base| base + c + 1),
            ramp: if block.cycle_base.is_some() { piece.index } else { b },
            ramp_end: i == n,
            cycle_end: i == n && piece.last_of_cycle,
        })
    }

    /// Every increment in order.
    pub fn iter(&self) -> impl Iterator<Item = Step> + '_ {
        (0..self.len).filter_map(|k| self.get(k))
    }

    /// The time at the program's end (s).
    pub fn end_time(&self) -> f64 {
        self.len.checked_sub(1).and_then(|k| self.get(k)).map_or(0.0, |s| s.to.time)
    }

    /// For increment `k` of a cycle after the first, the increment at the same phase of
    /// the previous cycle: Newton starts from its converged forces.
    pub fn same_phase(&self, k: usize) -> Option<usize> {
        let (b, c, _) = self.locate(k)?;
        let block = &self.blocks[b];
        block.cycle_base?;
        (c > 0 || block.continues).then(|| k - block.per_cycle)
    }

    /// Whether a later increment starts from increment `k` (`same_phase`).
    pub fn is_referenced(&self, k: usize) -> bool {
        self.locate(k).is_some_and(|(b, c, _)| {
            let block = &self.blocks[b];
            block.cycle_base.is_some()
                && (c + 1 < block.repeat || self.blocks.get(b + 1).is_some_and(|n| n.continues))
        })
    }
}

/// The length of each of a ramp's increments (s; default one second each).
fn step_dt(r: &Ramp) -> f64 {
    let n = r.increments;
    r.duration.unwrap_or(n as f64) / n as f64
}

/// Where ramp `r` from `start` ends.
fn ramp_end(r: &Ramp, start: &Point) -> Point {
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
    end.time = start.time + step_dt(r) * r.increments as f64;
    end
}

/// The end of increment `k` (from 1) of ramp `r` from `start`.
fn ramp_point(r: &Ramp, start: &Point, k: usize) -> Point {
    let end = ramp_end(r, start);
    let n = r.increments;
    if k == n {
        return end;
    }
    let s = k as f64 / n as f64;
    let lerp = |a: f64, b: f64| a + (b - a) * s;
    Point {
        time: start.time + step_dt(r) * k as f64,
        foundation: Foundation {
            d_n: lerp(start.foundation.d_n, end.foundation.d_n),
            d_t: lerp(start.foundation.d_t, end.foundation.d_t),
            d_o: lerp(start.foundation.d_o, end.foundation.d_o),
        },
        force: std::array::from_fn(|d| {
            end.force[d].map(|f| lerp(start.force[d].unwrap_or(0.0), f))
        }),
        amplitudes: start
            .amplitudes
            .iter()
            .zip(&end.amplitudes)
            .map(|(a, b)| lerp(*a, *b))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_travel_per_increment_follows_the_tangential_targets_through_every_cycle() {
        let to = |increments, t| Ramp { increments, tangential: Some(t), ..Default::default() };
        let indent = Ramp { increments: 4, indentation: Some(1e-5), ..Default::default() };
        // 3 cycles 0 -> (3, 4) -> (-3, -4) -> 0 (5 + 10 + 5 m each) after an indentation.
        let cycle = vec![to(1, [3.0, 4.0]), to(2, [-3.0, -4.0]), to(1, [0.0, 0.0])];
        let segments = vec![Segment::Ramp(indent), Segment::Cycles { repeat: 3, ramps: cycle }];
        let p = Program::new(segments, &[]).unwrap();
        let travel = 3.0 * 20.0 / 16.0;
        assert!((p.travel_per_increment() - travel).abs() < 1e-12 * travel);
        // A force-driven ramp travels an unknown distance: none counted.
        let force =
            Ramp { increments: 2, tangential_force: Some([1.0, 0.0]), ..Default::default() };
        let p = Program::new(vec![Segment::Ramp(force)], &[]).unwrap();
        assert_eq!(p.travel_per_increment(), 0.0);
    }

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
        let s: Vec<Step> = p.schedule().iter().collect();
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
        let s: Vec<Step> = p.schedule().iter().collect();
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

    /// The schedule's phases: every increment of a cycle after the first (also the first
    /// cycle of a segment that repeats the segment before) starts from the same phase of
    /// the cycle before, at the same load and a cycle's time later; `is_referenced` is
    /// exactly the set `same_phase` points to; a billion cycles cost what three do.
    #[test]
    fn cycles_start_from_the_same_phase_of_the_cycle_before() {
        let up = Ramp { increments: 3, indentation: Some(1.0), ..Default::default() };
        let down = Ramp { increments: 2, indentation: Some(0.0), ..Default::default() };
        let cycles = |repeat| Segment::Cycles { repeat, ramps: vec![up.clone(), down.clone()] };
        let hold = Segment::Ramp(Ramp {
            increments: 1,
            tangential: Some([0.5, 0.0]),
            ..Default::default()
        });
        let p = Program::new(vec![hold.clone(), cycles(3), cycles(2)], &[]).unwrap();
        let s = p.schedule();
        let steps: Vec<Step> = s.iter().collect();
        assert_eq!(steps.len(), p.len());
        for (k, st) in steps.iter().enumerate() {
            assert_eq!(st.number, k + 1);
            if let Some(j) = s.same_phase(k) {
                let (a, b) = (&steps[j], st);
                assert_eq!((a.ramp, a.dt, a.cycle + 1), (b.ramp, b.dt, b.cycle), "step {k}");
                assert_eq!(a.to.foundation, b.to.foundation, "step {k}");
                assert!((b.to.time - a.to.time - 5.0).abs() < 1e-12, "step {k}");
            }
            let referenced = (0..steps.len()).any(|j| s.same_phase(j) == Some(k));
            assert_eq!(s.is_referenced(k), referenced, "step {k}");
        }
        assert_eq!(s.same_phase(1), None, "the first cycle of the first segment");
        assert_eq!(s.same_phase(16), Some(11), "the second segment continues the first");
        assert_eq!(s.end_time(), 26.0);
        let huge = Program::new(vec![hold, cycles(1_000_000_000)], &[]).unwrap().schedule();
        assert_eq!(huge.blocks.len(), 2);
        let last = huge.get(huge.len() - 1).unwrap();
        assert_eq!(
            (last.cycle, last.cycle_end, last.to.foundation.d_n),
            (1_000_000_000, true, 0.0)
        );
        assert!(huge.get(huge.len()).is_none());
    }
}
