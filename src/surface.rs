//! The potential contact surface (Sect. 2): contact nodes, their unit frames
//! (n, t, o), initial gaps `g_i` from the punch profile, and trapezoidal weights `I_i`.
use crate::error::{invalid, Result};
use crate::mesh::{BoxMesh, Face};

/// Initial gap `g(s, t)` (m) between the undeformed surface and the rigid foundation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Profile {
    Flat,
    /// `c (s^2 + t^2)`: a sphere of radius `R = 1 / (2c)` (the paper's Hertz punch, c = 5e-3).
    Paraboloid { c: f64 },
    /// `c (s^2 + t^2)^2` (the paper's second punch, c = 0.75).
    RadialQuartic { c: f64 },
    /// `c (s^4 + t^4)` (the paper's third punch, c = 0.75).
    SquareQuartic { c: f64 },
}

impl Profile {
    pub fn gap(&self, s: f64, t: f64) -> f64 {
        match *self {
            Profile::Flat => 0.0,
            Profile::Paraboloid { c } => c * (s * s + t * t),
            Profile::RadialQuartic { c } => c * (s * s + t * t).powi(2),
            Profile::SquareQuartic { c } => c * (s.powi(4) + t.powi(4)),
        }
    }
    /// The paper's punch number 1, 2 or 3 (Sect. 5.1).
    pub fn paper_punch(number: usize) -> Result<Profile> {
        match number {
            1 => Ok(Profile::Paraboloid { c: 5e-3 }),
            2 => Ok(Profile::RadialQuartic { c: 0.75 }),
            3 => Ok(Profile::SquareQuartic { c: 0.75 }),
            _ => invalid!("the paper has punches 1, 2 and 3, not {number}"),
        }
    }
}

/// Contact nodes with the data of eqs (2)-(4).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSurface {
    /// Mesh node of each contact node.
    pub nodes: Vec<usize>,
    /// In-plane coordinates (s, t) of each node (m).
    pub st: Vec<[f64; 2]>,
    /// Unit directions of each node, rows n (towards the foundation), t, o.
    pub frames: Vec<[[f64; 3]; 3]>,
    /// Initial gaps `g_i` (m).
    pub gaps: Vec<f64>,
    /// Trapezoidal weights `I_i` (m^2).
    pub weights: Vec<f64>,
    /// Nodes per row along s and t: node `a + ns b` sits at (s_a, t_b).
    pub grid: [usize; 2],
    /// Undeformed position of each node (m).
    pub xyz: Vec<[f64; 3]>,
    /// Nodes on a side of the patch beyond which the body's surface goes on (not a
    /// symmetry plane, not the edge of the body's face): contact reaching them may be
    /// cut off by the patch (`Solver::set_patch_edge`).
    pub edge: Vec<bool>,
}

impl ContactSurface {
    /// The nodes of `face` inside the rectangle `region = [[s0, s1], [t0, t1]]` of the
    /// face's in-plane axes (for z faces s = x, t = y). The region's edges must lie on
    /// node lines. Frames: n is the outward normal of the face, t the s axis, o = n x t.
    pub fn on_face(mesh: &BoxMesh, face: Face, region: [[f64; 2]; 2], profile: Profile) -> Result<Self> {
        let [sa, ta] = face.plane_axes();
        let mut idx = [vec![], vec![]];
        // Per axis, whether the patch's low and high sides lie inside the face.
        let mut inner = [[false; 2]; 2];
        for (d, (&axis, r)) in [sa, ta].iter().zip(region.iter()).enumerate() {
            let coords = &mesh.axes[axis];
            let (lo, hi) = (coords[0], *coords.last().unwrap());
            let tol = 1e-9 * (hi - lo);
            if !(r[0] < r[1]) {
                return invalid!("contact patch [{}, {}] along axis {} is empty or inverted: the lower bound must be below the upper", r[0], r[1], ["x", "y", "z"][axis]);
            }
            if r[0] < lo - tol || r[1] > hi + tol {
                return invalid!(
                    "contact patch [{}, {}] along axis {} lies outside face {face:?}, which spans [{lo}, {hi}]",
                    r[0], r[1], ["x", "y", "z"][axis]
                );
            }
            for end in r {
                if !coords.iter().any(|c| (c - end).abs() <= tol) {
                    return invalid!("contact patch edge {end} along axis {} is not on a node line of the mesh", ["x", "y", "z"][axis]);
                }
            }
            idx[d] = (0..coords.len()).filter(|&i| coords[i] >= r[0] - tol && coords[i] <= r[1] + tol).collect();
            inner[d] = [r[0] > lo + tol, r[1] < hi - tol];
        }
        let mut n = [0.0; 3];
        n[face.axis()] = face.sign();
        let mut t = [0.0; 3];
        t[sa] = 1.0;
        let o = [n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0]];
        let trapezoid = |axis: usize, ids: &[usize]| -> Vec<f64> {
            let c = &mesh.axes[axis];
            (0..ids.len())
                .map(|k| {
                    let left = if k > 0 { c[ids[k]] - c[ids[k - 1]] } else { 0.0 };
                    let right = if k + 1 < ids.len() { c[ids[k + 1]] - c[ids[k]] } else { 0.0 };
                    0.5 * (left + right)
                })
                .collect()
        };
        // Trapezoidal rule, integration points at the nodes (Sect. 5). A node on the
        // patch edge gets half its interior tributary length; where that edge is a
        // symmetry plane this is exactly right, because the node of the full model is
        // split by the plane and the modelled half carries half its area (and force).
        let (ws, wt) = (trapezoid(sa, &idx[0]), trapezoid(ta, &idx[1]));
        let mut surf = ContactSurface { nodes: vec![], st: vec![], frames: vec![], gaps: vec![], weights: vec![], grid: [idx[0].len(), idx[1].len()], xyz: vec![], edge: vec![] };
        let side = |k: usize, n: usize, inner: [bool; 2]| (k == 0 && inner[0]) || (k + 1 == n && inner[1]);
        for (b, &j) in idx[1].iter().enumerate() {
            for (a, &i) in idx[0].iter().enumerate() {
                let mut ijk = [0; 3];
                ijk[face.axis()] = mesh.face_layer(face);
                ijk[sa] = i;
                ijk[ta] = j;
                let (s, tt) = (mesh.axes[sa][i], mesh.axes[ta][j]);
                surf.nodes.push(mesh.node(ijk));
                surf.xyz.push(mesh.coords(mesh.node(ijk)));
                surf.st.push([s, tt]);
                surf.frames.push([n, t, o]);
                surf.gaps.push(profile.gap(s, tt));
                surf.weights.push(ws[a] * wt[b]);
                surf.edge.push(side(a, idx[0].len(), inner[0]) || side(b, idx[1].len(), inner[1]));
            }
        }
        Ok(surf)
    }

    /// The surface z = 0 of a half-space: a uniform grid of `elements` intervals over
    /// `region` (x, y), frames and weights as for the top face of an FE body; `nodes`
    /// numbers the grid. Every side of the patch is its edge but the low sides on the
    /// symmetry planes x = 0, y = 0 flagged in `symmetry`.
    pub fn half_space(region: [[f64; 2]; 2], elements: [usize; 2], profile: Profile, symmetry: [bool; 2]) -> Result<Self> {
        if elements.contains(&0) || region.iter().any(|r| !(r[0] < r[1]) || !r[0].is_finite() || !r[1].is_finite()) {
            return invalid!("half-space patch needs increasing finite bounds and >= 1 element per axis, got {region:?}, {elements:?}");
        }
        let mesh = BoxMesh::new(crate::mesh::uniform(region[0][0], region[0][1], elements[0]), crate::mesh::uniform(region[1][0], region[1][1], elements[1]), vec![-1.0, 0.0])?;
        let mut surf = ContactSurface::on_face(&mesh, Face::ZMax, region, profile)?;
        surf.nodes = (0..surf.len()).collect();
        let [ns, nt] = surf.grid;
        for (k, e) in surf.edge.iter_mut().enumerate() {
            let (a, b) = (k % ns, k / ns);
            *e = (a == 0 && !symmetry[0]) || a + 1 == ns || (b == 0 && !symmetry[1]) || b + 1 == nt;
        }
        Ok(surf)
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
    pub fn area(&self) -> f64 {
        self.weights.iter().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::PunchMesh;

    #[test]
    fn paper_patch_weights_frames_and_gaps() {
        let mesh = PunchMesh::PAPER.build().unwrap();
        for number in 1..=3 {
            let profile = Profile::paper_punch(number).unwrap();
            let s = ContactSurface::on_face(&mesh, Face::ZMax, [[0.0, 0.1], [0.0, 0.1]], profile).unwrap();
            assert_eq!(s.len(), 121);
            assert!((s.area() - 0.01).abs() < 1e-15, "weights sum to the patch area");
            // Corner node at the symmetry axis: a quarter of an interior node's weight.
            assert!((s.weights[0] - 0.25e-4).abs() < 1e-18 && (s.weights[1] - 0.5e-4).abs() < 1e-18 && (s.weights[12] - 1e-4).abs() < 1e-18);
            for i in 0..s.len() {
                let f = s.frames[i];
                for a in 0..3 {
                    for b in 0..3 {
                        let dot: f64 = (0..3).map(|c| f[a][c] * f[b][c]).sum();
                        assert!((dot - (a == b) as u8 as f64).abs() < 1e-15, "frame orthonormal");
                    }
                }
                let x = mesh.coords(s.nodes[i]);
                assert_eq!(x[2], 0.0);
                assert_eq!([x[0], x[1]], s.st[i]);
                assert_eq!(s.gaps[i], profile.gap(x[0], x[1]));
            }
        }
        let p = Profile::paper_punch(1).unwrap();
        assert!((p.gap(0.1, 0.0) - 5e-5).abs() < 1e-18);
        assert!((Profile::paper_punch(3).unwrap().gap(0.1, 0.1) - 1.5e-4).abs() < 1e-15);
        assert!(Profile::paper_punch(4).is_err());
    }

    #[test]
    fn rejects_patch_outside_face_or_off_node_lines() {
        let mesh = PunchMesh::PAPER.build().unwrap();
        let e = ContactSurface::on_face(&mesh, Face::ZMax, [[0.0, 1.5], [0.0, 0.1]], Profile::Flat).unwrap_err();
        assert!(e.to_string().contains("outside face"), "{e}");
        let e = ContactSurface::on_face(&mesh, Face::ZMax, [[0.0, 0.105], [0.0, 0.1]], Profile::Flat).unwrap_err();
        assert!(e.to_string().contains("not on a node line"), "{e}");
        let e = ContactSurface::on_face(&mesh, Face::ZMax, [[0.1, 0.0], [0.0, 0.1]], Profile::Flat).unwrap_err();
        assert!(e.to_string().contains("empty or inverted"), "{e}");
        let e = ContactSurface::on_face(&mesh, Face::ZMax, [[0.0, 0.1], [0.05, 0.05]], Profile::Flat).unwrap_err();
        assert!(e.to_string().contains("empty or inverted"), "{e}");
    }

    #[test]
    fn patch_edge_is_where_the_surface_goes_on() {
        // The paper's patch: the sides x = 0 and y = 0 lie on the face's edges (symmetry
        // planes), x = 0.1 and y = 0.1 inside the 1 m face.
        let mesh = PunchMesh::PAPER.build().unwrap();
        let s = ContactSurface::on_face(&mesh, Face::ZMax, [[0.0, 0.1], [0.0, 0.1]], Profile::Flat).unwrap();
        for (i, st) in s.st.iter().enumerate() {
            assert_eq!(s.edge[i], (st[0] - 0.1).abs() < 1e-12 || (st[1] - 0.1).abs() < 1e-12, "node {i} at {st:?}");
        }
        assert_eq!(s.edge.iter().filter(|e| **e).count(), 21);
        // A patch covering the whole face (the paper's block) has no edge.
        let block = crate::mesh::paper_block_mesh(2).unwrap();
        let s = ContactSurface::on_face(&block, Face::ZMin, [[0.0, 0.1], [0.0, 0.1]], Profile::Flat).unwrap();
        assert!(s.edge.iter().all(|e| !e));
        // A half-space: every side but the symmetry planes.
        let h = ContactSurface::half_space([[0.0, 1.0], [-1.0, 1.0]], [4, 4], Profile::Flat, [true, false]).unwrap();
        let expect: Vec<bool> = h.st.iter().map(|st| st[0] == 1.0 || st[1].abs() == 1.0).collect();
        assert_eq!(h.edge, expect);
        let all = ContactSurface::half_space([[0.0, 1.0], [0.0, 1.0]], [4, 4], Profile::Flat, [false, false]).unwrap();
        assert_eq!(all.edge.iter().filter(|e| **e).count(), 16);
    }

    #[test]
    fn bottom_face_frame_points_down() {
        let mesh = crate::mesh::paper_block_mesh(2).unwrap();
        let s = ContactSurface::on_face(&mesh, Face::ZMin, [[0.0, 0.1], [0.0, 0.1]], Profile::Flat).unwrap();
        assert_eq!(s.frames[0], [[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]);
    }
}
