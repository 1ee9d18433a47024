//! A fretting model: the elastic body (finite elements, or a half-space that is only
//! its surface), the contact surface and named load patterns; the paper's punch
//! model (Sect. 5.1).
use crate::bulk::Bulk;
use crate::condense::{Analysis, Condensation};
use crate::error::{invalid, Result};
use crate::fe::{Body, Material, Support};
use crate::halfspace::{Constants, HalfSpace};
use crate::mesh::{Face, PunchMesh};
use crate::stepping::{Solver, SolverOptions, Tribology};
use crate::surface::{ContactSurface, Profile};
use faer::sparse::{SparseColMat, SymbolicSparseColMatRef};
use std::sync::Arc;

/// A named external load: consistent nodal forces on the free DOFs at amplitude 1.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadPattern {
    pub name: String,
    pub force: Vec<f64>,
}

/// The elastic body behind the contact surface.
#[derive(Debug, Clone, PartialEq)]
pub enum BodyModel {
    Fe(Body),
    /// An elastic half-space z < 0 with optional symmetry planes x = 0, y = 0; its W
    /// dense or an FFT operator as `compliance` says.
    HalfSpace {
        material: Material,
        symmetry: [bool; 2],
        compliance: crate::halfspace::Choice,
    },
}

impl BodyModel {
    pub fn material(&self) -> Material {
        match self {
            BodyModel::Fe(b) => b.material,
            BodyModel::HalfSpace { material, .. } => *material,
        }
    }
    pub fn fe(&self) -> Option<&Body> {
        match self {
            BodyModel::Fe(b) => Some(b),
            BodyModel::HalfSpace { .. } => None,
        }
    }
    /// Rigid-body modes the supports leave free (none for a half-space).
    pub fn rigid_modes(&self) -> usize {
        self.fe().map_or(0, |b| b.rigid_modes().len())
    }
}

#[derive(Debug, Clone)]
pub struct Model {
    pub body: BodyModel,
    pub surface: ContactSurface,
    pub patterns: Vec<LoadPattern>,
    /// The counter-body: rigid (None, the paper's foundation) or an elastic half-space
    /// of this material, whose surface compliance adds to the body's W on the contact
    /// nodes; the foundation's motion is then its far-field motion.
    pub counter: Option<Material>,
    /// Whether the body's full fields are asked for after the setup: its displacement
    /// field, or its response to a force vector given at a step (the C ABI). An FE body
    /// then keeps the factorisation of K (`keeps_factor`); otherwise only the contact
    /// surface's part of it is kept.
    pub full_fields: bool,
}

/// Whether the body is condensed in the two blocks of its x-y mirror (`Model::analysis`):
/// when the mirror maps it onto itself and it cannot move rigidly (the pins of a
/// semi-definite K are not split between blocks).
fn condensed_mirrored(body: &Body) -> bool {
    body.is_mirror_symmetric() && body.rigid_modes().is_empty()
}

impl Model {
    /// The paper's punch problem: the quarter 1 m block, steel, bottom fixed, symmetry
    /// planes x = 0 and y = 0, the 0.1 x 0.1 m patch at the corner of the top face
    /// z = 0 under a rigid punch of the given profile (`PunchMesh::PAPER` for Fig. 1).
    pub fn punch(profile: Profile, mesh: PunchMesh) -> Result<Model> {
        let mesh = mesh.build()?;
        let supports = vec![
            Support::Fixed(Face::ZMin),
            Support::Symmetry(Face::XMin),
            Support::Symmetry(Face::YMin),
        ];
        let surface =
            ContactSurface::on_face(&mesh, Face::ZMax, [[0.0, 0.1], [0.0, 0.1]], profile)?;
        let body = Body::new(mesh, Material::steel(), supports)?;
        Ok(Model {
            body: BodyModel::Fe(body),
            surface,
            patterns: vec![],
            counter: None,
            full_fields: false,
        })
    }

    /// A half-space model of the contact surface `surface` (symmetry planes x = 0, y =
    /// 0 as flagged), no load patterns.
    pub fn half_space(
        surface: ContactSurface,
        material: Material,
        symmetry: [bool; 2],
        compliance: crate::halfspace::Choice,
    ) -> Model {
        Model {
            body: BodyModel::HalfSpace { material, symmetry, compliance },
            surface,
            patterns: vec![],
            counter: None,
            full_fields: false,
        }
    }

    /// The symmetry planes the model is cut along, as (axis, position): x = 0 is (0, 0.0).
    pub fn symmetry_axes(&self) -> Vec<(usize, f64)> {
        match &self.body {
            BodyModel::Fe(b) => b
                .supports
                .iter()
                .filter_map(|s| match s {
                    Support::Symmetry(f) => {
                        let axis = &b.mesh.axes[f.axis()];
                        Some((
                            f.axis(),
                            if f.sign() < 0.0 { axis[0] } else { axis[axis.len() - 1] },
                        ))
                    }
                    Support::Fixed(_) => None,
                })
                .collect(),
            BodyModel::HalfSpace { symmetry, .. } => {
                (0..2).filter(|&a| symmetry[a]).map(|a| (a, 0.0)).collect()
            }
        }
    }

    /// The symmetry planes as text ("x = 0", ...): forces, areas, volumes and work of
    /// the model are those of the modelled part, 1 / 2^k of the full body's for k planes.
    pub fn symmetry_planes(&self) -> Vec<String> {
        self.symmetry_axes().iter().map(|(a, x)| format!("{} = {x}", ["x", "y", "z"][*a])).collect()
    }

    /// Refuses a tangential foundation displacement `[d_t, d_o]` across a symmetry
    /// plane: the mirrored part would slide the other way, which no single foundation does.
    pub fn check_tangential(&self, d: [f64; 2]) -> Result<()> {
        let Some(frame) = self.surface.frames.first() else { return Ok(()) };
        for (a, x0) in self.symmetry_axes() {
            if (d[0] * frame[1][a] + d[1] * frame[2][a]).abs() > 0.0 {
                return invalid!("tangential", "the tangential displacement [{}, {}] m moves the foundation across the symmetry plane {} = {x0}: the mirrored part would slide the other way", d[0], d[1], ["x", "y", "z"][a]);
            }
        }
        Ok(())
    }

    /// The part of the body the model is: 1 / 2^k for k symmetry planes.
    pub fn modelled_fraction(&self) -> f64 {
        0.5f64.powi(self.symmetry_axes().len() as i32)
    }

    /// "half", "quarter" or "eighth" for a model cut by 1, 2 or 3 symmetry planes.
    pub fn modelled_part(&self) -> Option<&'static str> {
        match self.symmetry_axes().len() {
            0 => None,
            k => Some(["half", "quarter", "eighth"][k.min(3) - 1]),
        }
    }

    /// "25620 DOFs" or "a half-space".
    pub fn describe_body(&self) -> String {
        match &self.body {
            BodyModel::Fe(b) => format!("{} DOFs", b.n_free),
            BodyModel::HalfSpace { .. } => "a half-space".into(),
        }
    }

    /// The FE body, or an error naming `what` needs one.
    pub fn fe_body(&self, what: &str) -> Result<&Body> {
        match self.body.fe() {
            Some(b) => Ok(b),
            None => {
                invalid!(&what, "{what} needs a finite-element body, this model is a half-space")
            }
        }
    }

    /// Memory the condensed model takes at its peak (bytes), estimated before anything
    /// is assembled by the bulk's own module (`condense::memory_estimate`,
    /// `halfspace::memory_estimate`).
    pub fn memory_estimate(&self) -> u64 {
        let nc = self.surface.len();
        match &self.body {
            BodyModel::Fe(b) => crate::condense::memory_estimate(
                b.n_free,
                nc,
                self.keeps_factor(),
                condensed_mirrored(b),
            ),
            BodyModel::HalfSpace { compliance, .. } => {
                crate::halfspace::memory_estimate(*compliance, &self.surface)
            }
        }
    }

    /// Whether condensing the FE body keeps the factorisation of K for solves after the
    /// setup: for full fields, or for the load patterns' responses (`C K^-1 F`, taken
    /// when the solver is built).
    pub fn keeps_factor(&self) -> bool {
        self.full_fields || !self.patterns.is_empty()
    }

    /// Reduces the body to the contact surface: condenses K (keeping its factor when
    /// `keeps_factor`), or forms the half-space's W; an elastic counter-body's
    /// compliance is added on the same nodes.
    pub fn condense(&self) -> Result<Bulk> {
        Ok(match &self.body {
            BodyModel::Fe(body) => {
                // K's values are assembled on one core while the other orders its pattern
                // and analyses it.
                let pattern = body.stiffness_pattern()?;
                let (values, analysis) = rayon::join(
                    || body.stiffness_values(pattern.as_ref()),
                    || self.analysis(pattern.as_ref()),
                );
                let k = SparseColMat::new(pattern, values);
                let dofs: Vec<_> = self.surface.nodes.iter().map(|&n| body.node_dofs(n)).collect();
                let mut c = Condensation::with_analysis(
                    &analysis?,
                    k.as_ref(),
                    dofs,
                    self.surface.frames.clone(),
                    body.rigid_modes(),
                    self.keeps_factor(),
                )?;
                if let Some(counter) = self.counter {
                    self.add_counter_body(&mut c, counter)?;
                }
                Bulk::Fe(c)
            }
            BodyModel::HalfSpace { material, symmetry, compliance } => {
                let k = Constants::of(*material);
                let k = self.counter.map_or(k, |m| k.with_counter(m));
                Bulk::HalfSpace(HalfSpace::new(&self.surface, k, *symmetry, *compliance)?)
            }
        })
    }

    /// The analysis of the FE body's K (its `pattern`, both triangles) that `condense`
    /// factorises on: a body its x-y mirror maps onto itself (`mirror`; not one free to
    /// move rigidly) in the mirror's two blocks, one on each core; any other whole, by
    /// nested dissection.
    pub fn analysis(&self, pattern: SymbolicSparseColMatRef<'_, usize>) -> Result<Arc<Analysis>> {
        let body = self.fe_body("condensing K")?;
        let dofs: Vec<_> = self.surface.nodes.iter().map(|&n| body.node_dofs(n)).collect();
        match condensed_mirrored(body).then(|| body.mirror()).flatten() {
            Some(mirror) => Analysis::mirrored(pattern, &dofs, &mirror),
            None => {
                let order = crate::ordering::nested_dissection(pattern, &body.dof_positions())?;
                Analysis::new(pattern, &dofs, Some(&order), &body.rigid_modes())
            }
        }
    }

    /// Adds the surface compliance of an elastic half-space counter-body to the FE
    /// body's condensed W: its kernels are those of a half-space whose surface is the
    /// contact patch, so the patch must be a plane grid of a z = const face with the
    /// frames (n, t, o) = (z, x, y) and symmetry planes through x = 0 or y = 0.
    fn add_counter_body(&self, c: &mut Condensation, counter: Material) -> Result<()> {
        let s = &self.surface;
        let aligned =
            s.frames.iter().all(|f| {
                f[0] == [0.0, 0.0, 1.0] && f[1] == [1.0, 0.0, 0.0] && f[2] == [0.0, 1.0, 0.0]
            }) && c.tangent_turns.iter().all(|t| *t == [1.0, 0.0]);
        if !aligned {
            return invalid!("counter-body", "an elastic counter-body needs the contact on the face zmax (frames n = z, t = x, o = y)");
        }
        let mut symmetry = [false; 2];
        for (axis, x0) in self.symmetry_axes() {
            if axis > 1 || x0 != 0.0 {
                return invalid!("counter-body", "the symmetry plane {} = {x0} is not a plane x = 0 or y = 0 of the contact patch", ["x", "y", "z"][axis]);
            }
            symmetry[axis] = true;
        }
        let hs =
            HalfSpace::new(s, Constants::of(counter), symmetry, crate::halfspace::Choice::Dense)?;
        let crate::halfspace::Storage::Dense(w) = &hs.storage else {
            unreachable!("asked for a dense W")
        };
        for r in 0..w.nrows() {
            for col in 0..w.ncols() {
                if c.free[r] && c.free[col] {
                    c.w[(r, col)] += w[(r, col)];
                }
            }
        }
        Ok(())
    }

    /// The step solver of this model, with its load patterns.
    pub fn solver(&self, tribology: Tribology, options: SolverOptions) -> Result<Solver> {
        self.solver_on(Arc::new(self.condense()?), tribology, options)
    }

    /// As `solver`, but sharing the condensed bulk of `theirs`, the solver of `other`,
    /// when `other` has the same bulk (`same_bulk`): the paper's three punches, or a
    /// study over profiles, friction or wear on one mesh, condense once. Otherwise the
    /// same as `solver`.
    pub fn solver_sharing(
        &self,
        tribology: Tribology,
        options: SolverOptions,
        other: &Model,
        theirs: &Solver,
    ) -> Result<Solver> {
        let bulk =
            if self.same_bulk(other) { theirs.shared_bulk() } else { Arc::new(self.condense()?) };
        self.solver_on(bulk, tribology, options)
    }

    /// Whether `other` condenses to a bulk this model can use: the same body,
    /// counter-body and contact surface but for its gaps (the profile enters only the
    /// gaps), with the factor of K kept if this model needs it.
    pub fn same_bulk(&self, other: &Model) -> bool {
        let shape = |s: &ContactSurface| ContactSurface {
            gaps: Vec::new(),
            roughness: Vec::new(),
            ..s.clone()
        };
        self.body == other.body
            && self.counter == other.counter
            && shape(&self.surface) == shape(&other.surface)
            && (other.keeps_factor() || !self.keeps_factor())
    }

    fn solver_on(
        &self,
        bulk: Arc<Bulk>,
        tribology: Tribology,
        options: SolverOptions,
    ) -> Result<Solver> {
        let mut s = Solver::new(
            bulk,
            self.surface.gaps.clone(),
            self.surface.weights.clone(),
            tribology,
            options,
        )?;
        s.set_patch_edge(&self.surface.edge)?;
        for p in &self.patterns {
            s.add_load_pattern(&p.force)?;
        }
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::Foundation;
    use crate::stepping::Load;

    fn punch(profile: usize, patch: usize) -> Model {
        Model::punch(
            Profile::paper_punch(profile).unwrap(),
            PunchMesh { size: 1.0, patch, outer: 3, depth: 6 },
        )
        .unwrap()
    }

    /// Punch 2 on punch 1's bulk takes the same steps to the bit as on its own
    /// condensation (the factorisation is deterministic, so both bulks are the same
    /// numbers); another mesh or a counter-body condenses anew.
    #[test]
    fn a_model_of_the_same_body_and_surface_shares_the_bulk() {
        let (one, two) = (punch(1, 4), punch(2, 4));
        let (tribology, options) = (Tribology { mu: 0.3, wear: 1e-11 }, SolverOptions::default());
        let first = one.solver(tribology, options).unwrap();
        assert!(two.same_bulk(&one) && one.same_bulk(&two));
        let mut shared = two.solver_sharing(tribology, options, &one, &first).unwrap();
        assert!(
            Arc::ptr_eq(&shared.shared_bulk(), &first.shared_bulk()),
            "shared, not condensed again"
        );
        let mut own = two.solver(tribology, options).unwrap();
        for k in 1..=4 {
            let foundation = Foundation { d_n: 2e-5 * k as f64, d_t: 0.0, d_o: 0.0 };
            shared.step(0.25, Load::Patterns(&[]), foundation).unwrap();
            own.step(0.25, Load::Patterns(&[]), foundation).unwrap();
            assert_eq!(shared.state().p, own.state().p, "increment {k}");
            assert_eq!(shared.state().wear, own.state().wear, "increment {k}");
        }
        let finer = punch(2, 6);
        assert!(!finer.same_bulk(&one));
        let other = finer.solver_sharing(tribology, options, &one, &first).unwrap();
        assert!(!Arc::ptr_eq(&other.shared_bulk(), &first.shared_bulk()) && other.n_nodes() == 49);
        let countered = Model { counter: Some(Material::steel()), ..punch(2, 4) };
        assert!(!countered.same_bulk(&one));
        // Punch 1's bulk dropped the factor of K, which a model with full fields needs.
        let full = Model { full_fields: true, ..punch(2, 4) };
        assert!(!full.same_bulk(&one) && one.same_bulk(&full));
        let with_factor = full.solver_sharing(tribology, options, &one, &first).unwrap();
        assert!(!Arc::ptr_eq(&with_factor.shared_bulk(), &first.shared_bulk()));
    }

    /// The punch's body maps onto itself when x and y swap: it is factorised in the
    /// mirror's two blocks, with fewer flops than K whole; a body with other y axis, or
    /// one free to move rigidly (the block on its foundation), is factorised whole.
    #[test]
    fn a_body_its_mirror_maps_onto_itself_is_factorised_in_two_blocks() {
        let (tribology, options) = (Tribology { mu: 0.3, wear: 0.0 }, SolverOptions::default());
        let stats = |m: &Model| m.solver(tribology, options).unwrap().bulk().fe().unwrap().stats;
        let symmetric = punch(1, 4);
        let body = symmetric.body.fe().unwrap().clone();
        let mut y = body.mesh.axes[1].clone();
        *y.last_mut().unwrap() *= 1.1;
        let mesh =
            crate::mesh::BoxMesh::new(body.mesh.axes[0].clone(), y, body.mesh.axes[2].clone())
                .unwrap();
        let skew = Model {
            body: BodyModel::Fe(Body::new(mesh, body.material, body.supports.clone()).unwrap()),
            ..punch(1, 4)
        };
        let free = Model {
            body: BodyModel::Fe(
                Body::new(
                    body.mesh.clone(),
                    body.material,
                    vec![Support::Symmetry(Face::XMin), Support::Symmetry(Face::YMin)],
                )
                .unwrap(),
            ),
            ..punch(1, 4)
        };
        assert!(body.mirror().is_some() && free.body.fe().unwrap().mirror().is_some());
        let (a, b, c) = (stats(&symmetric), stats(&skew), stats(&free));
        assert!(a.mirrored && !b.mirrored && !c.mirrored);
        assert!(
            a.factor_flops < 0.7 * b.factor_flops,
            "{} flops in two blocks against {} whole",
            a.factor_flops,
            b.factor_flops
        );
    }

    /// The body's displacement field needs the factor of K: a model that asks for full
    /// fields answers (the same surface W to the bit), one that does not refuses, naming
    /// what to ask for.
    #[test]
    fn full_fields_keep_the_factor_and_only_they_answer_for_the_displacement() {
        let (tribology, options) = (Tribology { mu: 0.3, wear: 0.0 }, SolverOptions::default());
        let surface_only = punch(1, 4).solver(tribology, options).unwrap();
        let full = Model { full_fields: true, ..punch(1, 4) }.solver(tribology, options).unwrap();
        let (a, b) = (surface_only.bulk().fe().unwrap(), full.bulk().fe().unwrap());
        assert!(!a.factor.is_kept() && b.factor.is_kept());
        assert!(a.w == b.w, "W does not depend on keeping the factor");
        let f = vec![0.0; a.n_dofs];
        let e = surface_only.displacement(&f).unwrap_err().to_string();
        assert!(
            e.contains("without keeping the factorisation") && e.contains("full fields"),
            "{e}"
        );
        assert_eq!(full.displacement(&f).unwrap().len(), a.n_dofs);
    }
}
