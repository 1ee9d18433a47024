//! The elastic body (Sect. 2, eq. 1): isotropic linear elasticity on trilinear
//! box elements (the stiffness of 2 x 2 x 2 Gauss quadrature, exact on a box, in
//! closed form), supports, consistent nodal loads and
//! the sparse stiffness `K` with the Dirichlet DOFs eliminated.
use crate::error::{invalid, Result};
use crate::mesh::{BoxMesh, Face};
use faer::sparse::{SparseColMat, SymbolicSparseColMat, SymbolicSparseColMatRef};

/// Isotropic linear elastic material; SI units (Pa).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    pub young: f64,
    pub poisson: f64,
}

impl Material {
    pub fn new(young: f64, poisson: f64) -> Result<Self> {
        if !(young > 0.0) || !young.is_finite() {
            return invalid!("young", "Young's modulus E must be positive and finite, got {young}");
        }
        if !(poisson > -1.0 && poisson <= 0.5) {
            return invalid!("poisson", "Poisson's ratio nu must lie in (-1, 0.5], got {poisson}");
        }
        Ok(Material { young, poisson })
    }
    /// The paper's steel: E = 210 GPa, nu = 0.3.
    pub fn steel() -> Self {
        Material { young: 210e9, poisson: 0.3 }
    }
    pub fn shear_modulus(&self) -> f64 {
        self.young / (2.0 * (1.0 + self.poisson))
    }
    /// Plane-strain modulus `E* = E / (1 - nu^2)` of a half-space against a rigid body.
    pub fn contact_modulus(&self) -> f64 {
        self.young / (1.0 - self.poisson * self.poisson)
    }
    /// Elasticity matrix in Voigt order (xx, yy, zz, yz, xz, xy), engineering shear strains.
    fn elasticity(&self) -> [[f64; 6]; 6] {
        let (e, nu) = (self.young, self.poisson);
        let lam = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
        let mu = e / (2.0 * (1.0 + nu));
        let mut d = [[0.0; 6]; 6];
        for i in 0..3 {
            for j in 0..3 {
                d[i][j] = lam;
            }
            d[i][i] = lam + 2.0 * mu;
            d[i + 3][i + 3] = mu;
        }
        d
    }
}

/// Natural coordinates of the hex8 nodes, in `BoxMesh::element_nodes` order.
const HEX8_NODES: [[f64; 3]; 8] = [
    [-1., -1., -1.],
    [1., -1., -1.],
    [1., 1., -1.],
    [-1., 1., -1.],
    [-1., -1., 1.],
    [1., -1., 1.],
    [1., 1., 1.],
    [-1., 1., 1.],
];

/// Element stiffness of a trilinear box element of edge lengths `h` (m), DOFs
/// node-major in `BoxMesh::element_nodes` order: 2 x 2 x 2 Gauss quadrature is exact
/// on a box, so `K_e` is evaluated in closed form. With the 1D integrals per axis
/// `M = ∫ N_s N_t`, `K = ∫ N_s' N_t'` and `D = ∫ N_s' N_t`, `I_rs(a, b) = ∫ ∂_r N_a
/// ∂_s N_b` is a product of one factor per axis, and `K_e[(a, p), (b, q)] = λ I_pq +
/// μ I_qp + μ δ_pq Σ_r I_rr` (isotropic elasticity).
pub fn box_stiffness(h: [f64; 3], mat: &Material) -> [[f64; 24]; 24] {
    let (e, nu) = (mat.young, mat.poisson);
    let lam = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
    let mu = e / (2.0 * (1.0 + nu));
    // Side of each node along each axis (0 at ξ = -1, 1 at ξ = +1).
    let side = |a: usize, d: usize| (HEX8_NODES[a][d] > 0.0) as usize;
    let sign = [-1.0, 1.0];
    // The factor of axis d in I_rs(a, b).
    let factor = |d: usize, r: usize, s: usize, sa: usize, sb: usize| match (d == r, d == s) {
        (true, true) => sign[sa] * sign[sb] / h[d],
        (true, false) => sign[sa] / 2.0,
        (false, true) => sign[sb] / 2.0,
        (false, false) => h[d] / 6.0 * if sa == sb { 2.0 } else { 1.0 },
    };
    let mut ke = [[0.0; 24]; 24];
    for a in 0..8 {
        for b in 0..8 {
            let mut i = [[0.0; 3]; 3];
            for (r, row) in i.iter_mut().enumerate() {
                for (s, v) in row.iter_mut().enumerate() {
                    *v = (0..3).map(|d| factor(d, r, s, side(a, d), side(b, d))).product();
                }
            }
            let trace = i[0][0] + i[1][1] + i[2][2];
            for p in 0..3 {
                for q in 0..3 {
                    ke[3 * a + p][3 * b + q] =
                        lam * i[p][q] + mu * i[q][p] + if p == q { mu * trace } else { 0.0 };
                }
            }
        }
    }
    ke
}

/// Element stiffness of a trilinear hexahedron, 2 x 2 x 2 Gauss points; DOFs
/// node-major: the isoparametric evaluation, the independent check of `box_stiffness`.
#[cfg(test)]
fn hex8_stiffness(x: &[[f64; 3]; 8], mat: &Material) -> [[f64; 24]; 24] {
    let d = mat.elasticity();
    let g = 1.0 / 3f64.sqrt();
    let mut ke = [[0.0; 24]; 24];
    for gp in 0..8 {
        let xi = [HEX8_NODES[gp][0] * g, HEX8_NODES[gp][1] * g, HEX8_NODES[gp][2] * g];
        // Shape-function derivatives in natural coordinates.
        let mut dn = [[0.0; 3]; 8];
        for (a, na) in HEX8_NODES.iter().enumerate() {
            let f = [1.0 + na[0] * xi[0], 1.0 + na[1] * xi[1], 1.0 + na[2] * xi[2]];
            dn[a] =
                [na[0] * f[1] * f[2] / 8.0, na[1] * f[0] * f[2] / 8.0, na[2] * f[0] * f[1] / 8.0];
        }
        let mut jac = nalgebra::Matrix3::<f64>::zeros();
        for a in 0..8 {
            for r in 0..3 {
                for c in 0..3 {
                    jac[(r, c)] += dn[a][r] * x[a][c];
                }
            }
        }
        let det = jac.determinant();
        let jinv = jac.try_inverse().expect("degenerate hexahedron");
        // Cartesian derivatives dN/dx = J^-1 dN/dxi.
        let mut b = [[0.0; 24]; 6];
        for a in 0..8 {
            let dx: [f64; 3] =
                std::array::from_fn(|r| (0..3).map(|c| jinv[(r, c)] * dn[a][c]).sum());
            let k = 3 * a;
            b[0][k] = dx[0];
            b[1][k + 1] = dx[1];
            b[2][k + 2] = dx[2];
            b[3][k + 1] = dx[2];
            b[3][k + 2] = dx[1];
            b[4][k] = dx[2];
            b[4][k + 2] = dx[0];
            b[5][k] = dx[1];
            b[5][k + 1] = dx[0];
        }
        let mut db = [[0.0; 24]; 6];
        for i in 0..6 {
            for j in 0..24 {
                db[i][j] = (0..6).map(|k| d[i][k] * b[k][j]).sum();
            }
        }
        for i in 0..24 {
            for j in 0..24 {
                ke[i][j] += det * (0..6).map(|k| b[k][i] * db[k][j]).sum::<f64>();
            }
        }
    }
    ke
}

/// A support of the body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Support {
    /// All three displacement components zero on the face.
    Fixed(Face),
    /// Symmetry plane: the displacement normal to the face is zero.
    Symmetry(Face),
}

/// The finite-element body: mesh, material, supports and the free-DOF numbering.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    pub mesh: BoxMesh,
    pub material: Material,
    pub supports: Vec<Support>,
    /// Free-DOF index of each mesh DOF `3 node + component`, `None` where constrained.
    pub dof_map: Vec<Option<usize>>,
    pub n_free: usize,
}

impl Body {
    pub fn new(mesh: BoxMesh, material: Material, supports: Vec<Support>) -> Result<Self> {
        if material.poisson >= 0.5 {
            return invalid!("poisson", "Poisson's ratio nu = {} is incompressible: the displacement hexahedra lock; use nu < 0.5 (the half-space model takes 0.5)", material.poisson);
        }
        let mut fixed = vec![false; 3 * mesh.n_nodes()];
        for s in &supports {
            let (face, comps): (Face, &[usize]) = match s {
                Support::Fixed(f) => (*f, &[0, 1, 2]),
                Support::Symmetry(f) => (*f, std::slice::from_ref(&[0usize, 1, 2][f.axis()])),
            };
            for n in mesh.face_nodes(face) {
                for &c in comps {
                    fixed[3 * n + c] = true;
                }
            }
        }
        let mut n_free = 0;
        let dof_map = fixed
            .iter()
            .map(|&f| {
                if f {
                    None
                } else {
                    n_free += 1;
                    Some(n_free - 1)
                }
            })
            .collect();
        if n_free == 0 {
            return invalid!("supports", "every DOF of the body is constrained");
        }
        Ok(Body { mesh, material, supports, dof_map, n_free })
    }

    /// Free-DOF indices of a node's x, y, z components (`None` where constrained).
    pub fn node_dofs(&self, node: usize) -> [Option<usize>; 3] {
        [self.dof_map[3 * node], self.dof_map[3 * node + 1], self.dof_map[3 * node + 2]]
    }

    /// The number of free DOFs of `node`.
    fn n_node_dofs(&self, node: usize) -> usize {
        self.node_dofs(node).iter().flatten().count()
    }

    /// The halves of the nodes whose columns of K two cores fill side by side: the
    /// first node of the second half, and the number of columns (free DOFs) before it.
    fn node_halves(&self) -> (usize, usize) {
        let half = self.mesh.n_nodes() / 2;
        (half, (0..half).map(|n| self.n_node_dofs(n)).sum())
    }

    /// The position of each free DOF's node (m), for the nested dissection of K.
    pub fn dof_positions(&self) -> Vec<[f64; 3]> {
        let mut xyz = vec![[0.0; 3]; self.n_free];
        for node in 0..self.mesh.n_nodes() {
            for d in self.node_dofs(node).into_iter().flatten() {
                xyz[d] = self.mesh.coords(node);
            }
        }
        xyz
    }

    /// Whether the swap of x and y (`mirror`) maps the body onto itself: equal x and y
    /// axes, and each DOF constrained exactly when its image is (the supports swap with
    /// their faces).
    pub fn is_mirror_symmetric(&self) -> bool {
        let m = &self.mesh;
        m.axes[0] == m.axes[1]
            && (0..m.n_nodes()).all(|a| {
                (0..3).all(|c| {
                    self.dof_map[3 * a + c].is_some()
                        == self.dof_map[3 * self.mirror_node(a) + [1, 0, 2][c]].is_some()
                })
            })
    }

    /// The swap of x and y as a map of the free DOFs (`mirror`), when it maps the body
    /// onto itself (`is_mirror_symmetric`).
    pub fn mirror(&self) -> Option<crate::mirror::Mirror> {
        if !self.is_mirror_symmetric() {
            return None;
        }
        let mut image = vec![0; self.n_free];
        for a in 0..self.mesh.n_nodes() {
            for c in 0..3 {
                if let (Some(d), Some(r)) =
                    (self.dof_map[3 * a + c], self.dof_map[3 * self.mirror_node(a) + [1, 0, 2][c]])
                {
                    image[d] = r;
                }
            }
        }
        crate::mirror::Mirror::new(image, self.dof_positions()).ok()
    }

    /// The node `(j, i, k)` of node `(i, j, k)` (for equal x and y axes).
    fn mirror_node(&self, node: usize) -> usize {
        let [i, j, k] = self.mesh.node_ijk(node);
        self.mesh.node([j, i, k])
    }

    /// The stiffness matrix `K` on the free DOFs, both triangles stored: its values
    /// (`stiffness_values`) on its pattern (`stiffness_pattern`).
    pub fn stiffness(&self) -> Result<SparseColMat<usize, f64>> {
        let pattern = self.stiffness_pattern()?;
        let values = self.stiffness_values(pattern.as_ref());
        Ok(SparseColMat::new(pattern, values))
    }

    /// The nodes around `node` (itself among them) in the order of its column of K, each
    /// with its code `(di + 1) + 3 (dj + 1) + 9 (dk + 1)` of its offset in the mesh.
    fn neighbours(&self, node: usize, mut visit: impl FnMut(usize, usize)) {
        let [nx, ny, nz] = self.mesh.dims();
        let [i, j, k] = self.mesh.node_ijk(node);
        let range = |c: usize, n: usize| c.saturating_sub(1)..(c + 2).min(n);
        for kk in range(k, nz) {
            for jj in range(j, ny) {
                for ii in range(i, nx) {
                    visit(
                        self.mesh.node([ii, jj, kk]),
                        (ii + 1 - i) + 3 * (jj + 1 - j) + 9 * (kk + 1 - k),
                    );
                }
            }
        }
    }

    /// The sparsity pattern of `K` (both triangles): the free DOFs of the 27 nodes around
    /// each node (a box mesh's connectivity), sorted, so that no triplets are sorted and
    /// merged; known before any value (the elimination order needs only it).
    pub fn stiffness_pattern(&self) -> Result<SymbolicSparseColMat<usize>> {
        let e = self.mesh.dims().map(|d| d - 1);
        crate::sizes::require(
            "mesh",
            &format!("assembling K of {} x {} x {} elements", e[0], e[1], e[2]),
            crate::mesh::assembly_bytes(e)?,
        )?;
        // The pattern: column by column (free DOFs are numbered node by node, so the
        // rows of a column are the neighbours' free DOFs in node order). Each column's
        // length is known from the mesh, so the two halves of the nodes fill their
        // columns side by side.
        let mut col_ptr = Vec::with_capacity(self.n_free + 1);
        col_ptr.push(0);
        let mut nnz = 0;
        for node in 0..self.mesh.n_nodes() {
            let mut len = 0;
            self.neighbours(node, |n, _| len += self.n_node_dofs(n));
            for _ in 0..self.n_node_dofs(node) {
                nnz += len;
                col_ptr.push(nnz);
            }
        }
        let mut row_idx = vec![0usize; col_ptr[self.n_free]];
        let fill = |nodes: std::ops::Range<usize>, out: &mut [usize]| {
            let mut at = 0;
            for node in nodes.filter(|&n| self.n_node_dofs(n) > 0) {
                let start = at;
                self.neighbours(node, |n, _| {
                    for d in self.node_dofs(n).iter().flatten() {
                        out[at] = *d;
                        at += 1;
                    }
                });
                let len = at - start;
                for _ in 1..self.n_node_dofs(node) {
                    out.copy_within(start..start + len, at);
                    at += len;
                }
            }
        };
        let (half, columns_below) = self.node_halves();
        let (low, high) = row_idx.split_at_mut(col_ptr[columns_below]);
        rayon::join(|| fill(0..half, low), || fill(half..self.mesh.n_nodes(), high));
        Ok(SymbolicSparseColMat::new_checked(self.n_free, self.n_free, col_ptr, None, row_idx))
    }

    /// `K`'s values on its `pattern` (`stiffness_pattern`), assembled straight into it;
    /// element matrices in closed form (`box_stiffness`). Each node's neighbours start at
    /// offsets of its columns known from the mesh, so no column is searched.
    pub(crate) fn stiffness_values(&self, pattern: SymbolicSparseColMatRef<'_, usize>) -> Vec<f64> {
        let (col_ptr, row_idx) = (pattern.col_ptr(), pattern.row_idx());
        // Per node, the offset in its columns of each neighbour's first free DOF.
        let n_nodes = self.mesh.n_nodes();
        let mut offset = vec![u32::MAX; 27 * n_nodes];
        for node in 0..n_nodes {
            let mut at = 0;
            self.neighbours(node, |n, code| {
                let free = self.n_node_dofs(n);
                if free > 0 {
                    offset[27 * node + code] = at;
                }
                at += free as u32;
            });
        }
        // The code of element node b's offset from element node a (hex8 order).
        const CORNER: [[usize; 3]; 8] = [
            [0, 0, 0],
            [1, 0, 0],
            [1, 1, 0],
            [0, 1, 0],
            [0, 0, 1],
            [1, 0, 1],
            [1, 1, 1],
            [0, 1, 1],
        ];
        let code = |a: usize, b: usize| {
            (0..3).map(|d| (CORNER[b][d] + 1 - CORNER[a][d]) * [1, 3, 9][d]).sum::<usize>()
        };
        let codes: [[usize; 8]; 8] = std::array::from_fn(|a| std::array::from_fn(|b| code(a, b)));
        // The two halves of the nodes assemble their own columns side by side: each
        // takes the elements with a node in its half, and of those the columns it holds.
        let assemble = |nodes_in: std::ops::Range<usize>, out: &mut [f64], base: usize| {
            for el in self.mesh.elements() {
                let nodes = self.mesh.element_nodes(el);
                if !nodes.iter().any(|n| nodes_in.contains(n)) {
                    continue;
                }
                let (x0, x6) = (self.mesh.coords(nodes[0]), self.mesh.coords(nodes[6]));
                let ke =
                    box_stiffness([x6[0] - x0[0], x6[1] - x0[1], x6[2] - x0[2]], &self.material);
                let dofs: [Option<usize>; 24] =
                    std::array::from_fn(|i| self.dof_map[3 * nodes[i / 3] + i % 3]);
                for jl in 0..24 {
                    let a = jl / 3;
                    let Some(c) = dofs[jl].filter(|_| nodes_in.contains(&nodes[a])) else {
                        continue;
                    };
                    for b in 0..8 {
                        // The node's free DOFs are consecutive rows of the column.
                        let Some(first) = (0..3).find_map(|x| dofs[3 * b + x]) else { continue };
                        let p = col_ptr[c] + offset[27 * nodes[a] + codes[a][b]] as usize;
                        debug_assert_eq!(
                            row_idx[p], first,
                            "the pattern holds every element's DOFs"
                        );
                        for x in 0..3 {
                            if let Some(r) = dofs[3 * b + x] {
                                out[p - base + (r - first)] += ke[3 * b + x][jl];
                            }
                        }
                    }
                }
            }
        };
        let mut values = crate::sizes::zeros(row_idx.len());
        let (half, columns_below) = self.node_halves();
        let split = col_ptr[columns_below];
        let (low, high) = values.split_at_mut(split);
        rayon::join(|| assemble(0..half, low, 0), || assemble(half..n_nodes, high, split));
        values
    }

    /// Consistent nodal forces (free-DOF vector) of a uniform traction `t` (Pa, global
    /// axes) on the part of `face` inside the rectangle `region` of the face's (s, t)
    /// coordinates (`None` = the whole face). Each bilinear face quad passes a quarter
    /// of its resultant to each of its nodes, exact for a constant traction.
    pub fn traction_load(
        &self,
        face: Face,
        region: Option<[[f64; 2]; 2]>,
        t: [f64; 3],
    ) -> Result<Vec<f64>> {
        crate::error::check_finite("traction", &t)?;
        let [sa, ta] = face.plane_axes();
        let ax = &self.mesh.axes;
        let inside = |lo: f64, hi: f64, r: [f64; 2]| lo >= r[0] - 1e-12 && hi <= r[1] + 1e-12;
        let mut f = vec![0.0; self.n_free];
        let mut area = 0.0;
        for b in 0..ax[ta].len() - 1 {
            for a in 0..ax[sa].len() - 1 {
                let (s0, s1, t0, t1) = (ax[sa][a], ax[sa][a + 1], ax[ta][b], ax[ta][b + 1]);
                if let Some([rs, rt]) = region {
                    if !(inside(s0, s1, rs) && inside(t0, t1, rt)) {
                        continue;
                    }
                }
                let q = (s1 - s0) * (t1 - t0);
                area += q;
                for (da, db) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let mut ijk = [0; 3];
                    ijk[face.axis()] = self.mesh.face_layer(face);
                    ijk[sa] = a + da;
                    ijk[ta] = b + db;
                    let node = self.mesh.node(ijk);
                    for c in 0..3 {
                        if let Some(d) = self.dof_map[3 * node + c] {
                            f[d] += 0.25 * q * t[c];
                        }
                    }
                }
            }
        }
        if area == 0.0 {
            return invalid!(
                "traction.region",
                "traction region {region:?} covers no element of face {face:?}"
            );
        }
        Ok(f)
    }

    /// The rigid-body modes the supports leave free, on the free DOFs: the combinations
    /// of the three translations and three rotations that vanish on every constrained
    /// DOF (orthonormal). Empty when the supports hold the body; the paper's block on
    /// its foundation keeps one, the translation towards the foundation.
    pub fn rigid_modes(&self) -> Vec<Vec<f64>> {
        let n = self.mesh.n_nodes();
        let (lo, hi) = (self.mesh.coords(0), self.mesh.coords(n - 1));
        let centre: [f64; 3] = std::array::from_fn(|c| 0.5 * (lo[c] + hi[c]));
        let size = (0..3).map(|c| hi[c] - lo[c]).fold(0.0, f64::max);
        // Mode m's component c at a node, rotations scaled by the body size.
        let mode = |node: usize, m: usize, c: usize| -> f64 {
            let x = self.mesh.coords(node);
            let r: [f64; 3] = std::array::from_fn(|k| (x[k] - centre[k]) / size);
            match m {
                0..=2 => (m == c) as u8 as f64,
                _ => {
                    let w: [f64; 3] = std::array::from_fn(|k| (k == m - 3) as u8 as f64);
                    let cross = [
                        w[1] * r[2] - w[2] * r[1],
                        w[2] * r[0] - w[0] * r[2],
                        w[0] * r[1] - w[1] * r[0],
                    ];
                    cross[c]
                }
            }
        };
        // Null space of the constraint rows: eigenvectors of A^T A with zero eigenvalue.
        let mut ata = nalgebra::Matrix6::<f64>::zeros();
        for (dof, d) in self.dof_map.iter().enumerate() {
            if d.is_none() {
                let row: [f64; 6] = std::array::from_fn(|m| mode(dof / 3, m, dof % 3));
                for a in 0..6 {
                    for b in 0..6 {
                        ata[(a, b)] += row[a] * row[b];
                    }
                }
            }
        }
        let eig = nalgebra::SymmetricEigen::new(ata);
        let tol = 1e-10 * eig.eigenvalues.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        (0..6)
            .filter(|&e| eig.eigenvalues[e].abs() <= tol)
            .map(|e| {
                let v = eig.eigenvectors.column(e);
                let mut r = vec![0.0; self.n_free];
                for (dof, d) in self.dof_map.iter().enumerate() {
                    if let Some(i) = d {
                        r[*i] = (0..6).map(|m| v[m] * mode(dof / 3, m, dof % 3)).sum();
                    }
                }
                r
            })
            .collect()
    }

    /// The full nodal displacement field (3 per mesh node) from free-DOF values.
    pub fn expand(&self, u_free: &[f64]) -> Vec<f64> {
        self.dof_map.iter().map(|d| d.map_or(0.0, |i| u_free[i])).collect()
    }

    /// The stresses (Pa; xx, yy, zz, yz, xz, xy) at every mesh node of the displacement
    /// `u_free` on the free DOFs: in each element `σ = D B u_e` at its corners (for a
    /// trilinear element the same as its 2 x 2 x 2 Gauss points' values extrapolated),
    /// averaged over the elements that share a node; on a symmetry plane the shears odd
    /// across it are zero (the mirrored elements' halves of the average). Exact for a
    /// linear displacement field, first order in the element size elsewhere.
    pub fn nodal_stresses(&self, u_free: &[f64]) -> Vec<[f64; 6]> {
        let (u, d, mesh) = (self.expand(u_free), self.material.elasticity(), &self.mesh);
        let mut sum = vec![[0.0; 6]; mesh.n_nodes()];
        let mut count = vec![0.0; mesh.n_nodes()];
        for e in mesh.elements() {
            let nodes = mesh.element_nodes(e);
            let (lo, hi) = (mesh.coords(nodes[0]), mesh.coords(nodes[6]));
            let h: [f64; 3] = std::array::from_fn(|k| hi[k] - lo[k]);
            for (c, corner) in HEX8_NODES.iter().enumerate() {
                let eps = point_strain(&nodes, &u, h, corner);
                for (i, row) in d.iter().enumerate() {
                    sum[nodes[c]][i] += (0..6).map(|k| row[k] * eps[k]).sum::<f64>();
                }
                count[nodes[c]] += 1.0;
            }
        }
        let mut out: Vec<[f64; 6]> =
            sum.iter().zip(&count).map(|(s, &n)| s.map(|v| v / n)).collect();
        for support in &self.supports {
            let Support::Symmetry(face) = support else { continue };
            // The shears with one index along the plane's normal: yz and xz across z,
            // yz and xy across y, xz and xy across x.
            let odd = match face {
                Face::XMin | Face::XMax => [4, 5],
                Face::YMin | Face::YMax => [3, 5],
                Face::ZMin | Face::ZMax => [3, 4],
            };
            for n in mesh.face_nodes(*face) {
                odd.iter().for_each(|&k| out[n][k] = 0.0);
            }
        }
        out
    }
}

/// The strain (Voigt, engineering shears) of a box element of sides `h` with nodes
/// `nodes` at the natural coordinates `xi` under the nodal displacements `u`:
/// `N_a = Π_k (1 + n_ak ξ_k)/2`, so `dN_a/dx_k = n_ak / h_k` times the other two factors.
fn point_strain(nodes: &[usize; 8], u: &[f64], h: [f64; 3], xi: &[f64; 3]) -> [f64; 6] {
    let mut eps = [0.0; 6];
    for (a, na) in HEX8_NODES.iter().enumerate() {
        let f: [f64; 3] = std::array::from_fn(|k| (1.0 + na[k] * xi[k]) / 2.0);
        let dx =
            [na[0] / h[0] * f[1] * f[2], na[1] / h[1] * f[0] * f[2], na[2] / h[2] * f[0] * f[1]];
        let ua = &u[3 * nodes[a]..3 * nodes[a] + 3];
        eps[0] += dx[0] * ua[0];
        eps[1] += dx[1] * ua[1];
        eps[2] += dx[2] * ua[2];
        eps[3] += dx[2] * ua[1] + dx[1] * ua[2];
        eps[4] += dx[2] * ua[0] + dx[0] * ua[2];
        eps[5] += dx[1] * ua[0] + dx[0] * ua[1];
    }
    eps
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{geometric, uniform};

    /// K assembled into its pattern equals the sum of the element matrices assembled
    /// entry by entry (a dense sum here), to round-off, on a graded mesh with supports.
    #[test]
    fn pattern_assembly_equals_the_element_sum() {
        let mesh = BoxMesh::new(
            vec![0.0, 0.1, 0.25],
            geometric(0.0, 0.3, 3, 0.05).unwrap(),
            uniform(-0.2, 0.0, 2),
        )
        .unwrap();
        let body = Body::new(
            mesh,
            Material::steel(),
            vec![Support::Fixed(Face::ZMin), Support::Symmetry(Face::XMin)],
        )
        .unwrap();
        let k = body.stiffness().unwrap().to_dense();
        let mut dense = faer::Mat::<f64>::zeros(body.n_free, body.n_free);
        for e in body.mesh.elements() {
            let nodes = body.mesh.element_nodes(e);
            let x: [[f64; 3]; 8] = std::array::from_fn(|a| body.mesh.coords(nodes[a]));
            let ke = hex8_stiffness(&x, &body.material);
            let dofs: [Option<usize>; 24] =
                std::array::from_fn(|i| body.dof_map[3 * nodes[i / 3] + i % 3]);
            for i in 0..24 {
                for j in 0..24 {
                    if let (Some(r), Some(c)) = (dofs[i], dofs[j]) {
                        dense[(r, c)] += ke[i][j];
                    }
                }
            }
        }
        let scale = (0..body.n_free).map(|i| dense[(i, i)]).fold(0.0, f64::max);
        for r in 0..body.n_free {
            for c in 0..body.n_free {
                assert!((k[(r, c)] - dense[(r, c)]).abs() <= 1e-13 * scale, "K[{r}][{c}]");
            }
        }
    }

    /// The closed-form box stiffness equals the isoparametric 2 x 2 x 2 Gauss one to
    /// round-off on boxes of very different aspect ratios and materials: 2e-13 of the
    /// largest entry (at nu = 0.499 the quadrature sums terms of lambda = 500 mu that
    /// cancel: measured 6.4e-14 there, below 1e-15 elsewhere).
    #[test]
    fn box_stiffness_equals_gauss_quadrature() {
        for (h, nu) in [
            ([1.0, 1.0, 1.0], 0.3),
            ([0.01, 0.37, 2.5], 0.0),
            ([3e-3, 1e-3, 7e-4], 0.499),
            ([0.2, 0.05, 0.1], -0.5),
        ] {
            let mat = Material::new(70e9, nu).unwrap();
            let x: [[f64; 3]; 8] = std::array::from_fn(|a| {
                std::array::from_fn(|d| {
                    0.3 * d as f64 + if HEX8_NODES[a][d] > 0.0 { h[d] } else { 0.0 }
                })
            });
            let (closed, gauss) = (box_stiffness(h, &mat), hex8_stiffness(&x, &mat));
            let scale = gauss.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            for i in 0..24 {
                for j in 0..24 {
                    assert!(
                        (closed[i][j] - gauss[i][j]).abs() <= 2e-13 * scale,
                        "h {h:?} nu {nu}: K[{i}][{j}] {} vs {}",
                        closed[i][j],
                        gauss[i][j]
                    );
                }
            }
        }
    }

    fn solve_dense(k: &faer::Mat<f64>, f: &[f64]) -> Vec<f64> {
        use faer::prelude::*;
        let rhs = faer::Mat::from_fn(k.nrows(), 1, |i, _| f[i]);
        let x = k.partial_piv_lu().solve(&rhs);
        (0..k.nrows()).map(|i| x[(i, 0)]).collect()
    }

    #[test]
    fn material_rejects_bad_values() {
        assert!(Material::new(0.0, 0.3).unwrap_err().to_string().contains("Young"));
        assert!(Material::new(-1.0, 0.3).is_err());
        assert!(Material::new(1.0, 0.6).unwrap_err().to_string().contains("Poisson"));
        let mesh =
            BoxMesh::new(uniform(0.0, 1.0, 1), uniform(0.0, 1.0, 1), uniform(0.0, 1.0, 1)).unwrap();
        assert!(Body::new(mesh, Material::new(1.0, 0.5).unwrap(), vec![])
            .unwrap_err()
            .to_string()
            .contains("incompressible"));
        assert!(Material::new(1.0, -1.0).is_err());
        assert!(Material::new(f64::NAN, 0.3).is_err());
    }

    #[test]
    fn rigid_body_modes_are_in_the_null_space() {
        let mesh = BoxMesh::new(
            vec![0.0, 0.3, 1.0],
            geometric(0.0, 2.0, 3, 0.2).unwrap(),
            uniform(-1.0, 0.0, 2),
        )
        .unwrap();
        let body = Body::new(mesh.clone(), Material::steel(), vec![]).unwrap();
        let k = body.stiffness().unwrap().to_dense();
        let kmax = (0..k.nrows()).map(|i| k[(i, i)].abs()).fold(0.0, f64::max);
        for mode in 0..6 {
            let r: Vec<f64> = (0..mesh.n_nodes())
                .flat_map(|n| {
                    let x = mesh.coords(n);
                    match mode {
                        0..=2 => std::array::from_fn::<f64, 3, _>(|c| (c == mode) as u8 as f64),
                        3 => [0.0, -x[2], x[1]],
                        4 => [x[2], 0.0, -x[0]],
                        _ => [-x[1], x[0], 0.0],
                    }
                })
                .collect();
            let rn = r.iter().map(|v| v * v).sum::<f64>().sqrt();
            let kr = (0..k.nrows())
                .map(|i| (0..k.ncols()).map(|j| k[(i, j)] * r[j]).sum::<f64>())
                .fold(0.0f64, |a, v| a.max(v.abs()));
            assert!(kr <= 1e-12 * kmax * rn, "mode {mode}: |K r| = {kr}");
        }
    }

    #[test]
    fn rigid_modes_left_by_the_supports() {
        let mesh =
            BoxMesh::new(uniform(0.0, 1.0, 2), uniform(0.0, 1.0, 2), uniform(0.0, 1.0, 2)).unwrap();
        let count = |s: Vec<Support>| {
            Body::new(mesh.clone(), Material::steel(), s).unwrap().rigid_modes().len()
        };
        assert_eq!(count(vec![]), 6);
        assert_eq!(count(vec![Support::Fixed(Face::ZMin)]), 0);
        // The paper's block: two symmetry planes leave the translation along z.
        let body = Body::new(
            mesh.clone(),
            Material::steel(),
            vec![Support::Symmetry(Face::XMin), Support::Symmetry(Face::YMin)],
        )
        .unwrap();
        let modes = body.rigid_modes();
        assert_eq!(modes.len(), 1);
        let k = body.stiffness().unwrap().to_dense();
        let z0 = modes[0][body.node_dofs(0)[2].unwrap()];
        assert!(z0.abs() > 0.1);
        for n in 0..mesh.n_nodes() {
            let d = body.node_dofs(n);
            assert!((modes[0][d[2].unwrap()] - z0).abs() < 1e-12, "uniform z translation");
            for c in 0..2 {
                if let Some(i) = d[c] {
                    assert!(modes[0][i].abs() < 1e-12, "no x or y motion");
                }
            }
        }
        let kr = (0..k.nrows())
            .map(|i| (0..k.ncols()).map(|j| k[(i, j)] * modes[0][j]).sum::<f64>().abs())
            .fold(0.0, f64::max);
        assert!(kr <= 1e-12 * k[(0, 0)].abs(), "K r = {kr}");
        // One symmetry plane: translations in the plane and the rotation about its normal.
        assert_eq!(count(vec![Support::Symmetry(Face::ZMin)]), 3);
    }

    #[test]
    fn stiffness_is_symmetric() {
        let mesh =
            BoxMesh::new(uniform(0.0, 1.0, 2), vec![0.0, 0.1, 0.5], uniform(0.0, 1.0, 2)).unwrap();
        let body =
            Body::new(mesh, Material::new(1.0, 0.25).unwrap(), vec![Support::Fixed(Face::ZMin)])
                .unwrap();
        let k = body.stiffness().unwrap().to_dense();
        for i in 0..k.nrows() {
            for j in 0..i {
                assert!((k[(i, j)] - k[(j, i)]).abs() <= 1e-14 * k[(i, i)].abs());
            }
        }
    }

    /// Patch test: uniaxial stress sigma along z on a graded box with symmetry supports
    /// on the three min faces; the exact field u = (-nu s x / E, -nu s y / E, s z / E)
    /// is linear, so trilinear elements must reproduce it to round-off.
    #[test]
    fn uniform_stress_patch_test() {
        let mesh = BoxMesh::new(
            vec![0.0, 0.1, 0.35, 1.0],
            geometric(0.0, 2.0, 4, 0.1).unwrap(),
            vec![0.0, 0.2, 0.3, 0.9, 1.5],
        )
        .unwrap();
        let mat = Material::new(210e9, 0.3).unwrap();
        let sym = vec![
            Support::Symmetry(Face::XMin),
            Support::Symmetry(Face::YMin),
            Support::Symmetry(Face::ZMin),
        ];
        let body = Body::new(mesh.clone(), mat, sym).unwrap();
        let sigma = 50e6;
        let f = body.traction_load(Face::ZMax, None, [0.0, 0.0, sigma]).unwrap();
        let u_free = solve_dense(&body.stiffness().unwrap().to_dense(), &f);
        let u = body.expand(&u_free);
        let mut err: f64 = 0.0;
        let mut scale: f64 = 0.0;
        for n in 0..mesh.n_nodes() {
            let x = mesh.coords(n);
            let exact =
                [-0.3 * sigma * x[0] / 210e9, -0.3 * sigma * x[1] / 210e9, sigma * x[2] / 210e9];
            for c in 0..3 {
                err = err.max((u[3 * n + c] - exact[c]).abs());
                scale = scale.max(exact[c].abs());
            }
        }
        assert!(err <= 1e-10 * scale, "max error {err} against {scale}");
        // The recovered stresses: the uniaxial sigma along z at every node.
        for (n, s) in body.nodal_stresses(&u_free).iter().enumerate() {
            let want = [0.0, 0.0, sigma, 0.0, 0.0, 0.0];
            for k in 0..6 {
                assert!((s[k] - want[k]).abs() < 1e-6 * sigma, "node {n}: {s:?}");
            }
        }
    }

    /// Every linear displacement field (a uniform strain: shears included) gives
    /// `D ε` at every node of a graded mesh, whatever the supports.
    #[test]
    fn nodal_stresses_of_a_uniform_strain_are_d_times_it() {
        let mesh = BoxMesh::new(
            vec![0.0, 0.1, 0.35],
            geometric(0.0, 0.3, 3, 0.05).unwrap(),
            vec![-0.2, -0.05, 0.0],
        )
        .unwrap();
        let mat = Material::new(210e9, 0.3).unwrap();
        let body = Body::new(mesh.clone(), mat, vec![]).unwrap();
        // u = G x with G = the displacement gradient: ε = sym(G), engineering shears.
        let g = [[1e-4, 2e-4, -3e-5], [5e-5, -2e-4, 1e-4], [-7e-5, 3e-5, 4e-4]];
        let u: Vec<f64> = (0..mesh.n_nodes())
            .flat_map(|n| {
                let x = mesh.coords(n);
                (0..3).map(move |i| (0..3).map(|j| g[i][j] * x[j]).sum::<f64>())
            })
            .collect();
        let eps =
            [g[0][0], g[1][1], g[2][2], g[1][2] + g[2][1], g[0][2] + g[2][0], g[0][1] + g[1][0]];
        let d = mat.elasticity();
        let want: Vec<f64> = (0..6).map(|i| (0..6).map(|k| d[i][k] * eps[k]).sum()).collect();
        let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for s in body.nodal_stresses(&u) {
            for k in 0..6 {
                assert!((s[k] - want[k]).abs() < 1e-9 * scale, "{s:?} {want:?}");
            }
        }
    }

    /// A slender cantilever (10 x 1 x 1 m, nu = 0) held by symmetry on x = 0 and y = 0
    /// and one vertical pin, loaded by a pure end moment (normal traction s z on x = L).
    /// Euler-Bernoulli is exact for pure bending with nu = 0: tip deflection
    /// M L^2 / (2 E I). Fully integrated hex8 locks (parasitic shear) and is too stiff
    /// by a factor 1 + c h^2, so we check that the excess stiffness exact/tip - 1 falls
    /// 4x per halving of h (within 2 %) and that Richardson extrapolation of the two
    /// finest meshes gives the analytic deflection to 0.1 %.
    #[test]
    fn cantilever_pure_bending_converges_to_euler_bernoulli() {
        let (len, e, s) = (10.0, 1e9, 1e6);
        let exact = -(s / 12.0) * len * len / (2.0 * e / 12.0);
        let mut tips = vec![];
        for n in [1usize, 2, 4] {
            let mesh = BoxMesh::new(
                uniform(0.0, len, 10 * n),
                uniform(0.0, 1.0, n),
                uniform(-0.5, 0.5, 2 * n),
            )
            .unwrap();
            let sym = vec![Support::Symmetry(Face::XMin), Support::Symmetry(Face::YMin)];
            let body = Body::new(mesh.clone(), Material::new(e, 0.0).unwrap(), sym).unwrap();
            // Consistent nodal forces of the linear traction s z on each bilinear quad of x = L.
            let mut f = vec![0.0; body.n_free];
            let (y, z) = (&mesh.axes[1], &mesh.axes[2]);
            for k in 0..z.len() - 1 {
                let h = z[k + 1] - z[k];
                let (t0, t1) = (s * z[k], s * z[k + 1]);
                for j in 0..y.len() - 1 {
                    let w = 0.5 * (y[j + 1] - y[j]);
                    for (kk, val) in
                        [(k, h * (2.0 * t0 + t1) / 6.0), (k + 1, h * (t0 + 2.0 * t1) / 6.0)]
                    {
                        for jj in [j, j + 1] {
                            f[body.dof_map[3 * mesh.node([10 * n, jj, kk])].unwrap()] += w * val;
                        }
                    }
                }
            }
            let mut k = body.stiffness().unwrap().to_dense();
            let pin = body.dof_map[3 * mesh.node([0, 0, n]) + 2].unwrap();
            for i in 0..body.n_free {
                k[(pin, i)] = 0.0;
                k[(i, pin)] = 0.0;
            }
            k[(pin, pin)] = 1.0;
            f[pin] = 0.0;
            let u = body.expand(&solve_dense(&k, &f));
            tips.push(u[3 * mesh.node([10 * n, 0, n]) + 2]);
        }
        let excess: Vec<f64> = tips.iter().map(|t| exact / t - 1.0).collect();
        assert!(
            (excess[0] / excess[1] - 4.0).abs() < 0.08
                && (excess[1] / excess[2] - 4.0).abs() < 0.08,
            "{excess:?}"
        );
        let stiffness_extrapolated = (4.0 / tips[2] - 1.0 / tips[1]) / 3.0;
        assert!((1.0 / stiffness_extrapolated / exact - 1.0).abs() < 1e-3, "{tips:?} vs {exact}");
    }
}
