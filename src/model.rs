//! A finite-element fretting model: body, contact surface and named load patterns,
//! and the paper's punch model (Sect. 5.1).
use crate::condense::Condensation;
use crate::error::Result;
use crate::fe::{Body, Material, Support};
use crate::mesh::{Face, PunchMesh};
use crate::stepping::{Solver, SolverOptions, Tribology};
use crate::surface::{ContactSurface, Profile};

/// A named external load: consistent nodal forces on the free DOFs at amplitude 1.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadPattern {
    pub name: String,
    pub force: Vec<f64>,
}

#[derive(Debug, Clone)]
pub struct Model {
    pub body: Body,
    pub surface: ContactSurface,
    pub patterns: Vec<LoadPattern>,
}

impl Model {
    /// The paper's punch problem: the quarter 1 m block, steel, bottom fixed, symmetry
    /// planes x = 0 and y = 0, the 0.1 x 0.1 m patch at the corner of the top face
    /// z = 0 under a rigid punch of the given profile (`PunchMesh::PAPER` for Fig. 1).
    pub fn punch(profile: Profile, mesh: PunchMesh) -> Result<Model> {
        let mesh = mesh.build()?;
        let supports = vec![Support::Fixed(Face::ZMin), Support::Symmetry(Face::XMin), Support::Symmetry(Face::YMin)];
        let surface = ContactSurface::on_face(&mesh, Face::ZMax, [[0.0, 0.1], [0.0, 0.1]], profile)?;
        let body = Body::new(mesh, Material::steel(), supports)?;
        Ok(Model { body, surface, patterns: vec![] })
    }

    /// Condenses K onto the contact surface.
    pub fn condense(&self) -> Result<Condensation> {
        let k = self.body.stiffness()?;
        let dofs = self.surface.nodes.iter().map(|&n| self.body.node_dofs(n)).collect();
        let order = self.body.dof_order(&self.body.mesh.nested_dissection());
        Condensation::new(k.as_ref(), dofs, self.surface.frames.clone(), Some(&order), self.body.rigid_modes())
    }

    /// The step solver of this model, with its load patterns.
    pub fn solver(&self, tribology: Tribology, options: SolverOptions) -> Result<Solver> {
        let mut s = Solver::new(self.condense()?, self.surface.gaps.clone(), self.surface.weights.clone(), tribology, options)?;
        for p in &self.patterns {
            s.add_load_pattern(&p.force)?;
        }
        Ok(s)
    }
}
