//! Structured box meshes of trilinear hexahedra (the paper's Fig. 1 and Fig. 4 bodies).
//!
//! A mesh is the tensor product of three increasing coordinate lists. Node `(i, j, k)`
//! has number `i + nx (j + ny k)` with `nx = x.len()`, `ny = y.len()`.
use crate::error::{invalid, Result};

/// One of the six faces of the box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Face {
    XMin,
    XMax,
    YMin,
    YMax,
    ZMin,
    ZMax,
}

impl Face {
    /// The axis normal to the face (0 = x, 1 = y, 2 = z).
    pub fn axis(self) -> usize {
        match self {
            Face::XMin | Face::XMax => 0,
            Face::YMin | Face::YMax => 1,
            Face::ZMin | Face::ZMax => 2,
        }
    }
    /// +1 for the max faces, -1 for the min faces: the sign of the outward normal.
    pub fn sign(self) -> f64 {
        match self {
            Face::XMax | Face::YMax | Face::ZMax => 1.0,
            _ => -1.0,
        }
    }
    /// The two in-plane axes (s, t) of the face, in increasing axis order.
    pub fn plane_axes(self) -> [usize; 2] {
        match self.axis() {
            0 => [1, 2],
            1 => [0, 2],
            _ => [0, 1],
        }
    }
    pub fn parse(name: &str) -> Option<Face> {
        Some(match name {
            "xmin" => Face::XMin,
            "xmax" => Face::XMax,
            "ymin" => Face::YMin,
            "ymax" => Face::YMax,
            "zmin" => Face::ZMin,
            "zmax" => Face::ZMax,
            _ => return None,
        })
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct BoxMesh {
    /// Node coordinates along x, y and z, each strictly increasing.
    pub axes: [Vec<f64>; 3],
}

/// Bytes a box mesh of `elements = [nx, ny, nz]` needs at least to assemble its
/// stiffness (576 triplets of 24 bytes per element), or an error when the counts
/// overflow: checked before any coordinate is allocated.
pub fn assembly_bytes(elements: [usize; 3]) -> Result<u64> {
    let what = "elements";
    let n = crate::sizes::product(
        what,
        crate::sizes::product(what, elements[0], elements[1])?,
        elements[2],
    )?;
    Ok(crate::sizes::product(what, n, 576 * 24)? as u64)
}

impl BoxMesh {
    pub fn new(x: Vec<f64>, y: Vec<f64>, z: Vec<f64>) -> Result<Self> {
        for (name, a) in ["x", "y", "z"].iter().zip([&x, &y, &z]) {
            if a.len() < 2 {
                return invalid!(
                    &name,
                    "mesh axis {name} needs at least 2 coordinates (1 element), got {}",
                    a.len()
                );
            }
            crate::error::check_finite(name, a)?;
            if let Some(i) = a.windows(2).position(|w| w[1] <= w[0]) {
                return invalid!(&name, "mesh axis {name} is not strictly increasing: {name}[{i}] = {} >= {name}[{}] = {}",
                    a[i], i + 1, a[i + 1]
                );
            }
        }
        Ok(BoxMesh { axes: [x, y, z] })
    }

    /// Nodes per axis.
    pub fn dims(&self) -> [usize; 3] {
        [self.axes[0].len(), self.axes[1].len(), self.axes[2].len()]
    }
    pub fn n_nodes(&self) -> usize {
        let [a, b, c] = self.dims();
        a * b * c
    }
    pub fn n_elements(&self) -> usize {
        let [a, b, c] = self.dims();
        (a - 1) * (b - 1) * (c - 1)
    }
    pub fn node(&self, ijk: [usize; 3]) -> usize {
        let [nx, ny, _] = self.dims();
        ijk[0] + nx * (ijk[1] + ny * ijk[2])
    }
    pub fn node_ijk(&self, node: usize) -> [usize; 3] {
        let [nx, ny, _] = self.dims();
        [node % nx, (node / nx) % ny, node / (nx * ny)]
    }
    pub fn coords(&self, node: usize) -> [f64; 3] {
        let [i, j, k] = self.node_ijk(node);
        [self.axes[0][i], self.axes[1][j], self.axes[2][k]]
    }

    /// The eight nodes of element `(i, j, k)` in the usual hex8 order: the face at
    /// z_k counter-clockwise from (x_i, y_j), then the face at z_{k+1}.
    pub fn element_nodes(&self, e: [usize; 3]) -> [usize; 8] {
        let [i, j, k] = e;
        let n = |a, b, c| self.node([a, b, c]);
        [
            n(i, j, k),
            n(i + 1, j, k),
            n(i + 1, j + 1, k),
            n(i, j + 1, k),
            n(i, j, k + 1),
            n(i + 1, j, k + 1),
            n(i + 1, j + 1, k + 1),
            n(i, j + 1, k + 1),
        ]
    }
    /// Element indices `(i, j, k)`, x fastest.
    pub fn elements(&self) -> impl Iterator<Item = [usize; 3]> + '_ {
        let [nx, ny, nz] = self.dims();
        let (ex, ey) = (nx - 1, ny - 1);
        (0..ex * ey * (nz - 1)).map(move |e| [e % ex, (e / ex) % ey, e / (ex * ey)])
    }

    /// Index along the face's normal axis of the layer of nodes on `face`.
    pub fn face_layer(&self, face: Face) -> usize {
        if face.sign() > 0.0 {
            self.dims()[face.axis()] - 1
        } else {
            0
        }
    }
    /// All nodes on a face.
    pub fn face_nodes(&self, face: Face) -> Vec<usize> {
        let [sa, ta] = face.plane_axes();
        let d = self.dims();
        let mut out = Vec::with_capacity(d[sa] * d[ta]);
        for b in 0..d[ta] {
            for a in 0..d[sa] {
                let mut ijk = [0; 3];
                ijk[face.axis()] = self.face_layer(face);
                ijk[sa] = a;
                ijk[ta] = b;
                out.push(self.node(ijk));
            }
        }
        out
    }
}

/// `n` equal intervals on `[a, b]`.
pub fn uniform(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|i| a + (b - a) * i as f64 / n as f64).collect()
}

/// `n` intervals on `[a, b]` whose lengths grow geometrically from `first` at `a`
/// (a first interval longer than the mean gives shrinking intervals).
pub fn geometric(a: f64, b: f64, n: usize, first: f64) -> Result<Vec<f64>> {
    let len = b - a;
    if n == 0 || !(len > 0.0) || !(first > 0.0) || first * n as f64 > len * (n as f64) * 2.0 {
        return invalid!("grading", "geometric grading: need n >= 1, b > a and first > 0 (n = {n}, [{a}, {b}], first = {first})");
    }
    // Solve first * (q^n - 1)/(q - 1) = len for the growth ratio q by bisection.
    let total = |q: f64| {
        if (q - 1.0).abs() < 1e-12 {
            first * n as f64
        } else {
            first * (q.powi(n as i32) - 1.0) / (q - 1.0)
        }
    };
    let (mut lo, mut hi) = (1e-6, 10.0);
    if total(hi) < len {
        return invalid!(
            "grading",
            "geometric grading: first interval {first} too small to span {len} in {n} intervals"
        );
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if total(mid) < len {
            lo = mid
        } else {
            hi = mid
        }
    }
    let q = 0.5 * (lo + hi);
    let mut out = Vec::with_capacity(n + 1);
    let mut x = a;
    let mut h = first;
    out.push(a);
    for _ in 0..n {
        x += h;
        h *= q;
        out.push(x);
    }
    *out.last_mut().unwrap() = b;
    Ok(out)
}

/// `n_fine` equal intervals on `[0, patch]`, then `n_coarse` intervals growing
/// geometrically to `length`, the first of them as long as a fine one: the paper's
/// lateral grading of Fig. 1.
pub fn fine_then_graded(
    patch: f64,
    length: f64,
    n_fine: usize,
    n_coarse: usize,
) -> Result<Vec<f64>> {
    if !(patch > 0.0 && length > patch) || n_fine == 0 {
        return invalid!(
            "fine_then_graded",
            "need 0 < patch < length and n_fine >= 1 (patch = {patch}, length = {length})"
        );
    }
    let mut axis = uniform(0.0, patch, n_fine);
    if n_coarse > 0 {
        let tail = geometric(patch, length, n_coarse, patch / n_fine as f64)?;
        axis.extend_from_slice(&tail[1..]);
    } else {
        return invalid!("fine_then_graded", "n_coarse must be >= 1 to reach length {length}");
    }
    Ok(axis)
}

/// The punch body (Sect. 5.1, Fig. 1): the quarter of a `size`^3 block (the paper:
/// 1 m) whose top face z = 0 carries the 0.1 x 0.1 m contact patch at the corner
/// x = y = 0, covered by `patch` x `patch` uniform elements; `outer` elements grade
/// outward from the patch to `size` along x and y, and `depth` elements grade from
/// the patch's element size at z = 0 down to z = -size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PunchMesh {
    pub size: f64,
    pub patch: usize,
    pub outer: usize,
    pub depth: usize,
}

impl PunchMesh {
    /// The paper's 20 x 20 x 20 mesh of the 1 m block, 10 x 10 elements on the patch.
    pub const PAPER: PunchMesh = PunchMesh { size: 1.0, patch: 10, outer: 10, depth: 20 };

    pub fn build(&self) -> Result<BoxMesh> {
        let side = self.patch.saturating_add(self.outer);
        crate::sizes::require(
            "mesh",
            &format!("the punch mesh of {side} x {side} x {} elements", self.depth),
            assembly_bytes([side, side, self.depth])?,
        )?;
        let lateral = fine_then_graded(0.1, self.size, self.patch, self.outer)?;
        let depth = geometric(0.0, self.size, self.depth, 0.1 / self.patch as f64)?;
        let z: Vec<f64> = depth.iter().rev().map(|d| -d).collect();
        BoxMesh::new(lateral.clone(), lateral, z)
    }
}

/// The paper's block body (Sect. 5.2, Fig. 4): the quarter 0.1 m cube, `n` elements a side.
pub fn paper_block_mesh(n: usize) -> Result<BoxMesh> {
    let a = uniform(0.0, 0.1, n);
    BoxMesh::new(a.clone(), a.clone(), a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;

    #[test]
    fn rejects_bad_axes() {
        let e = BoxMesh::new(vec![0.0, 1.0], vec![0.0, 0.5, 0.5], vec![0.0, 1.0]).unwrap_err();
        assert_eq!(e.key(), Some("y"), "{e}");
        let e = BoxMesh::new(vec![], vec![0.0, 1.0], vec![0.0, 1.0]).unwrap_err();
        assert_eq!(e.key(), Some("x"), "{e}");
        let e = BoxMesh::new(vec![0.0, f64::NAN], vec![0.0, 1.0], vec![0.0, 1.0]).unwrap_err();
        assert!(matches!(&e, Error::NonFinite { key, .. } if key == "x[1]"), "{e}");
    }

    #[test]
    fn paper_punch_mesh_layout() {
        let m = PunchMesh::PAPER.build().unwrap();
        assert_eq!(m.dims(), [21, 21, 21]);
        let x = &m.axes[0];
        for i in 0..=10 {
            assert!((x[i] - 0.01 * i as f64).abs() < 1e-15);
        }
        assert!(
            (x[11] - x[10] - 0.01).abs() < 1e-12,
            "first coarse interval continues the fine size"
        );
        assert_eq!(*x.last().unwrap(), 1.0);
        let z = &m.axes[2];
        assert_eq!((z[0], z[20]), (-1.0, 0.0));
        assert!(
            (z[20] - z[19] - 0.01).abs() < 1e-12,
            "depth grades to the patch size at the contact face"
        );
        assert!(
            z.windows(3).all(|w| w[2] - w[1] <= w[1] - w[0] + 1e-15),
            "depth intervals shrink toward z = 0"
        );
    }

    #[test]
    fn element_nodes_are_counter_clockwise() {
        let m =
            BoxMesh::new(uniform(0.0, 1.0, 2), uniform(0.0, 1.0, 3), uniform(0.0, 1.0, 4)).unwrap();
        let n = m.element_nodes([1, 2, 3]);
        let c: Vec<_> = n.iter().map(|&k| m.coords(k)).collect();
        assert_eq!(c[0], [0.5, 2.0 / 3.0, 0.75]);
        assert_eq!(c[2], [1.0, 1.0, 0.75]);
        assert_eq!(c[6], [1.0, 1.0, 1.0]);
        assert_eq!(m.n_elements(), 24);
        assert_eq!(m.face_nodes(Face::ZMax).len(), 12);
    }
}
