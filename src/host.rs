//! A host's solver: a `Solver` and how the foundation is driven between the host's
//! steps, built from a host's own K and stepped one call at a time, as a legacy FE
//! code or a script does. The C ABI's handle and the Python package's `Solver` are
//! shells over it: the checks of a host's arrays, the drive and the checkpoint that
//! carries it live here once.
use crate::bulk::Bulk;
use crate::condense::Condensation;
use crate::csr::SymmetricCsr;
use crate::error::{invalid, Error, Result};
use crate::state::{Drive, Foundation, StepReport};
use crate::stepping::{Load, Solver, SolverOptions, Tribology};

/// A contact node's frame, rows (n, t, o) in global coordinates.
pub type Frame = [[f64; 3]; 3];

/// How a host's K is ordered for its factorisation.
#[derive(Clone, Copy)]
pub enum Order<'a> {
    /// Approximate minimum degree on K's pattern.
    Amd,
    /// Nested dissection by each DOF's node position (m).
    Positions(&'a [[f64; 3]]),
    /// The elimination order and symbolic factorisation of an earlier solver of a K of
    /// the same pattern and contact DOFs (only the numeric factorisation is redone).
    Like(&'a Solver),
}

pub struct Host {
    pub solver: Solver,
    /// How each foundation direction (n, t, o) is driven in the next steps.
    pub drive: [Drive; 3],
}

impl Host {
    /// The host of `solver`, the foundation at rest.
    pub fn new(solver: Solver) -> Host {
        Host { solver, drive: Foundation::default().drive() }
    }

    /// A solver of the host's K (N/m) with the contact nodes' DOFs `node_dofs`, their
    /// `frames`, `gaps` (m) and `weights` I_i (m^2): K condensed onto the contact
    /// (eq. 1), ordered by `order`.
    #[allow(clippy::too_many_arguments)]
    pub fn from_stiffness(
        k: &SymmetricCsr,
        node_dofs: Vec<[Option<usize>; 3]>,
        frames: Vec<Frame>,
        gaps: Vec<f64>,
        weights: Vec<f64>,
        tribology: Tribology,
        options: SolverOptions,
        order: Order,
    ) -> Result<Host> {
        let n = k.n();
        check_counts(n, node_dofs.len(), "n_dofs")?;
        tribology.validate()?;
        let bulk = match order {
            Order::Amd => Condensation::new(k.matrix(), node_dofs, frames, None, vec![])?,
            Order::Positions(xyz) => {
                if xyz.len() != n {
                    return invalid!(
                        "dof_positions",
                        "{} DOF positions for {n} DOFs: give one per DOF",
                        xyz.len()
                    );
                }
                let order = crate::ordering::nested_dissection(k.matrix().symbolic(), xyz)?;
                Condensation::new(k.matrix(), node_dofs, frames, Some(&order), vec![])?
            }
            Order::Like(like) => {
                let Bulk::Fe(like) = like.bulk() else {
                    return invalid!(
                        "analysis_of",
                        "analysis_of is a half-space solver: it has no K to share an analysis with"
                    );
                };
                Condensation::new_like(like, k.matrix(), node_dofs, frames, vec![])
                    .map_err(|e| e.context("analysis_of"))?
            }
        };
        Ok(Host::new(Solver::new(Bulk::Fe(bulk), gaps, weights, tribology, options)?))
    }

    /// Every direction of the foundation driven to the position `d` = (d_n, d_t, d_o)
    /// (m) for the next steps.
    pub fn set_foundation(&mut self, d: [f64; 3]) -> Result<()> {
        for (name, v) in ["d_n", "d_t", "d_o"].iter().zip(d) {
            crate::error::finite(&format!("foundation.{name}"), v)?;
        }
        self.drive = Foundation { d_n: d[0], d_t: d[1], d_o: d[2] }.drive();
        Ok(())
    }

    /// The foundation's own frame for the next steps: `n` the body's outward normal it
    /// faces, `t` its first tangent (unit, orthogonal; o = n x t), global coordinates;
    /// None: along each contact node's own frame (`Solver::set_foundation_frame`).
    pub fn set_foundation_frame(&mut self, frame: Option<([f64; 3], [f64; 3])>) -> Result<()> {
        let frame = frame.map(|(n, t)| [n, t, crate::surface::cross(n, t)]);
        self.solver.set_foundation_frame(frame)
    }

    /// Direction 0 (n), 1 (t) or 2 (o) driven by `drive` for the next steps.
    pub fn set_drive(&mut self, direction: i64, drive: Drive) -> Result<()> {
        if !(0..3).contains(&direction) {
            return invalid!(
                "direction",
                "direction = {direction}: use 0 (normal), 1 (t) or 2 (o)"
            );
        }
        let (Drive::Position(v) | Drive::Force(v)) = drive;
        crate::error::finite("value", v)?;
        self.drive[direction as usize] = drive;
        Ok(())
    }

    /// One step of `dt` (s) to the external load `f` on K's DOFs (N; None: no load) at
    /// its end, the foundation driven as set. On failure the state is untouched.
    pub fn step(&mut self, dt: f64, f: Option<&[f64]>) -> Result<&StepReport> {
        let Some(f) = f else {
            let zero = vec![0.0; self.solver.n_patterns()];
            return self.solver.step_driven(dt, Load::Patterns(&zero), self.drive, None);
        };
        self.check_force(f.len())?;
        self.solver.step_driven(dt, Load::Force(f), self.drive, None)
    }

    /// An external load of `n` entries fits K's DOFs.
    pub fn check_force(&self, n: usize) -> Result<()> {
        let dofs = self.solver.bulk().n_dofs();
        if n != dofs {
            return invalid!("F", "F has length {n}, the solver has {dofs} DOFs");
        }
        Ok(())
    }

    /// One step of `dt` (s) to the amplitudes `a` of the model's load patterns.
    pub fn step_loads(&mut self, dt: f64, a: &[f64]) -> Result<&StepReport> {
        self.check_amplitudes(a.len())?;
        self.solver.step_driven(dt, Load::Patterns(a), self.drive, None)
    }

    /// `n` amplitudes fit the model's load patterns.
    pub fn check_amplitudes(&self, n: usize) -> Result<()> {
        let patterns = self.solver.n_patterns();
        if n != patterns {
            return invalid!(
                "n_amplitudes",
                "{n} amplitudes given, the model has {patterns} load patterns"
            );
        }
        Ok(())
    }

    /// A checkpoint: the solver state and the drive set for the next step (per
    /// direction its kind, 0 position or 1 force, and value).
    pub fn save(&self) -> Vec<u8> {
        let extra: Vec<f64> = self
            .drive
            .iter()
            .flat_map(|d| match d {
                Drive::Position(v) => [0.0, *v],
                Drive::Force(v) => [1.0, *v],
            })
            .collect();
        self.solver.save(&extra)
    }

    /// Restores a checkpoint of `save` made on a solver of the same surface.
    pub fn restore(&mut self, bytes: &[u8]) -> Result<()> {
        let f = self.solver.restore(bytes, 6)?;
        self.set_saved_drive(&f);
        Ok(())
    }

    /// Carries a checkpoint of `save` made on another body with the same contact nodes
    /// (`Solver::carry`: the host's K after its geometry changed), with its drive.
    pub fn carry(&mut self, bytes: &[u8]) -> Result<()> {
        let f = self.solver.carry(bytes, 6)?;
        self.set_saved_drive(&f);
        Ok(())
    }

    fn set_saved_drive(&mut self, f: &[f64]) {
        self.drive = std::array::from_fn(|k| {
            if f[2 * k] == 1.0 {
                Drive::Force(f[2 * k + 1])
            } else {
                Drive::Position(f[2 * k + 1])
            }
        });
    }
}

/// `nc` contact nodes on a K of `n` DOFs or rows (the count's name `n_name`: "n_dofs"
/// or "n_rows"): every contact node moves its own free DOF towards the foundation, and
/// their dense compliance W must fit in memory.
pub fn check_counts(n: usize, nc: usize, n_name: &str) -> Result<()> {
    if nc > n {
        let unit = if n_name == "n_rows" { "row" } else { "DOF" };
        return invalid!(
            "n_contact",
            "n_contact = {nc} exceeds {n_name} = {n}: every contact node needs a {unit} of its own"
        );
    }
    crate::sizes::require(
        "n_contact",
        &format!("W of n_contact = {nc} nodes"),
        crate::sizes::dense_bytes("W", 3 * nc)?,
    )
}

/// The contact nodes' DOFs from a host's rows `raw[nc][3]` (the argument `name`) of
/// indices into `n` DOFs (`what`: "DOFs" or "rows") with index base `base`; a value
/// below `base` is a constrained component.
pub fn node_dofs(
    raw: &[i64],
    name: &str,
    n: usize,
    base: i64,
    what: &str,
) -> Result<Vec<[Option<usize>; 3]>> {
    raw.chunks_exact(3)
        .enumerate()
        .map(|(i, row)| {
            let mut d = [None; 3];
            for x in 0..3 {
                let v = row[x].saturating_sub(base);
                if v >= n as i64 {
                    let hint = if base == 0 && v == n as i64 {
                        " (the indices look 1-based: pass index_base = 1)"
                    } else {
                        ""
                    };
                    return Err(Error::invalid(format!("{name}[{i}][{x}]"), format!("{name}[{i}][{x}] = {} is out of range for {n} {what} with index_base {base}{hint}", row[x])));
                }
                d[x] = (v >= 0).then_some(v as usize);
            }
            Ok(d)
        })
        .collect()
}

/// Points from a host's rows `raw[n][3]` (x, y, z).
pub fn points(raw: &[f64]) -> Vec<[f64; 3]> {
    raw.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

/// The frames of a host's rows `raw[nc][3][3]` (n, t, o per node).
pub fn frames(raw: &[f64]) -> Vec<Frame> {
    raw.chunks_exact(9)
        .map(|f| std::array::from_fn(|a| std::array::from_fn(|c| f[3 * a + c])))
        .collect()
}

/// A scene model's body as a host gives it (`fretting_export_punch`, the Python
/// package's `export_model`): K and the contact nodes' DOFs, frames, gaps and weights.
pub struct HostArrays {
    /// K (N/m), both triangles: its column arrays are the row arrays of the same matrix.
    pub k: faer::sparse::SparseColMat<usize, f64>,
    pub node_dofs: Vec<[Option<usize>; 3]>,
    pub frames: Vec<Frame>,
    pub gaps: Vec<f64>,
    pub weights: Vec<f64>,
}

impl HostArrays {
    /// `node_dofs` as a host's rows: the DOF index, -1 for a constrained component.
    pub fn raw_node_dofs(&self) -> impl Iterator<Item = i64> + '_ {
        self.node_dofs.iter().flatten().map(|d| d.map_or(-1, |d| d as i64))
    }

    /// The arrays of `model`'s FE body (`what`: the caller, for the error) against a
    /// rigid foundation; its load patterns are not part of them (the host's `F` is).
    pub fn of(model: &crate::model::Model, what: &str) -> Result<HostArrays> {
        let body = model.fe_body(what)?;
        if model.counter.is_some() {
            return invalid!("counter-body", "{what}: the model's elastic counter-body adds its compliance to the contact; a host's K is the body's alone (use a rigid counter-body)");
        }
        let s = &model.surface;
        Ok(HostArrays {
            k: body.stiffness()?,
            node_dofs: s.nodes.iter().map(|&node| body.node_dofs(node)).collect(),
            frames: s.frames.clone(),
            gaps: s.gaps.clone(),
            weights: s.weights.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::condense::Condensed;

    /// One contact node on a diagonal compliance of 1e-9 m/N, frames (z, x, y).
    fn one_node() -> Host {
        node_of(1e-9)
    }

    /// One contact node on a diagonal compliance of `c` m/N, frames (z, x, y).
    fn node_of(c: f64) -> Host {
        let w = [c, 0.0, 0.0, 0.0, c, 0.0, 0.0, 0.0, c];
        let frame = [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let matrix = faer::MatRef::from_row_major_slice(&w, 3, 3);
        let c = Condensation::of_condensed(
            matrix,
            Condensed::Compliance,
            vec![[Some(0), Some(1), Some(2)]],
            vec![frame],
        )
        .unwrap();
        let tribology = Tribology { mu: 0.3, wear: 0.0 };
        let solver = Solver::new(Bulk::Fe(c), vec![0.0], vec![1e-4], tribology, Default::default());
        Host::new(solver.unwrap())
    }

    #[test]
    fn node_dofs_name_the_entry_and_hint_at_a_one_based_host() {
        let d = node_dofs(&[0, 1, 2, 3, -1, 4], "node_dofs", 5, 0, "DOFs").unwrap();
        assert_eq!(d, vec![[Some(0), Some(1), Some(2)], [Some(3), None, Some(4)]]);
        let e = node_dofs(&[1, 2, 5], "contact_dofs", 5, 0, "DOFs").unwrap_err();
        assert_eq!(e.key(), Some("contact_dofs[0][2]"));
        assert!(e.to_string().contains("look 1-based"), "{e}");
        assert_eq!(check_counts(2, 3, "n_dofs").unwrap_err().key(), Some("n_contact"));
    }

    #[test]
    fn the_drive_is_checked_and_carried_by_the_checkpoint() {
        let mut h = one_node();
        assert_eq!(h.set_drive(3, Drive::Position(0.0)).unwrap_err().key(), Some("direction"));
        assert_eq!(h.set_drive(-1, Drive::Position(0.0)).unwrap_err().key(), Some("direction"));
        assert_eq!(h.set_drive(1, Drive::Force(f64::NAN)).unwrap_err().key(), Some("value"));
        assert_eq!(
            h.set_foundation([0.0, f64::INFINITY, 0.0]).unwrap_err().key(),
            Some("foundation.d_t")
        );
        h.set_foundation([1e-6, 0.0, 0.0]).unwrap();
        h.step(1.0, None).unwrap();
        // P_n = d_n / W_nn = 1e-6 / 1e-9 N.
        assert!((h.solver.summary().force[0] - 1e3).abs() < 1e-6);
        h.set_drive(1, Drive::Force(2.0)).unwrap();
        let saved = h.save();
        h.set_foundation([0.0; 3]).unwrap();
        h.restore(&saved).unwrap();
        assert_eq!(h.drive, [Drive::Position(1e-6), Drive::Force(2.0), Drive::Position(0.0)]);
        assert_eq!(h.check_force(2).unwrap_err().key(), Some("F"));
        assert_eq!(h.step_loads(1.0, &[1.0]).unwrap_err().key(), Some("n_amplitudes"));
    }

    /// A state carried onto another body of the same contact nodes goes on there;
    /// `restore` refuses it, and `carry` refuses a state of other nodes.
    #[test]
    fn a_state_is_carried_onto_a_changed_body() {
        let mut a = one_node();
        a.set_foundation([1e-6, 0.0, 0.0]).unwrap();
        a.step(1.0, None).unwrap();
        let saved = a.save();
        let mut b = node_of(2e-9);
        let e = b.restore(&saved).unwrap_err();
        assert!(e.to_string().contains("different model"), "{e}");
        b.carry(&saved).unwrap();
        assert_eq!(b.solver.state().p, a.solver.state().p);
        assert_eq!(b.drive, [Drive::Position(1e-6), Drive::Position(0.0), Drive::Position(0.0)]);
        b.step(1.0, None).unwrap();
        assert!((b.solver.summary().force[0] - 5e2).abs() < 1e-6);
        let w = [1e-9, 0.0, 0.0, 0.0, 1e-9, 0.0, 0.0, 0.0, 1e-9];
        let frame = [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let block = faer::Mat::<f64>::from_fn(6, 6, |r, c| {
            if r / 3 == c / 3 {
                w[3 * (r % 3) + c % 3]
            } else {
                0.0
            }
        });
        let c = Condensation::of_condensed(
            block.as_ref(),
            Condensed::Compliance,
            vec![[Some(0), Some(1), Some(2)], [Some(3), Some(4), Some(5)]],
            vec![frame, frame],
        )
        .unwrap();
        let tribology = Tribology { mu: 0.3, wear: 0.0 };
        let two =
            Solver::new(Bulk::Fe(c), vec![0.0; 2], vec![1e-4; 2], tribology, Default::default());
        let mut two = Host::new(two.unwrap());
        assert!(two.carry(&saved).is_err());
        assert_eq!(two.solver.state().p, vec![0.0; 6]);
    }
}
