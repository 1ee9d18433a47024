//! The body's mirror symmetry, used to factorise `K` in two halves (Sect. 4.2's
//! condensation, made cheaper; `docs/method.md`).
//!
//! A box mesh whose x and y axes are equal, with supports that map onto themselves when x
//! and y are swapped, has a stiffness `K` that commutes with that swap `R` (node
//! `(i, j, k)` to `(j, i, k)`, components `u_x` and `u_y` exchanged; the material is
//! isotropic). In the basis `Q_s` of the vectors `R` keeps (`(e_d + e_Rd)/√2`, or `e_d`
//! where `Rd = d`) and `Q_a` of those it reverses (`(e_d - e_Rd)/√2`), `K` is block
//! diagonal, so `K^-1 = Q_s K_s^-1 Q_s^T + Q_a K_a^-1 Q_a^T` with `K_s = Q_s^T K Q_s` and
//! `K_a = Q_a^T K Q_a`, each of about half the DOFs. Nested dissection's work grows as the
//! square of the DOFs on such meshes: on the paper's punch the two blocks cost 2.9e9 and
//! 2.7e9 flops against 1.3e10 for `K`, and they are factorised one on each core. Only `K`
//! need be symmetric: the loads, the contact nodes and their frames may be anything.
use crate::error::{invalid, Result};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Mat, MatMut, MatRef};

/// The swap `R` on the free DOFs of a body, with the DOFs' node positions (m), from which
/// the blocks' elimination orders are made.
#[derive(Debug, Clone, PartialEq)]
pub struct Mirror {
    /// `image[d]`: the DOF `R` maps DOF `d` to.
    image: Vec<usize>,
    positions: Vec<[f64; 3]>,
}

impl Mirror {
    /// The mirror of `image` (an involution of the DOFs) with the DOFs' `positions`.
    pub fn new(image: Vec<usize>, positions: Vec<[f64; 3]>) -> Result<Mirror> {
        let n = image.len();
        if positions.len() != n {
            return invalid!("mirror", "{} DOF positions for {n} DOFs", positions.len());
        }
        if let Some(d) = (0..n).find(|&d| image[d] >= n || image[image[d]] != d) {
            return invalid!(
                "mirror",
                "DOF {d} maps to {}, which does not map back (the mirror must swap DOFs in pairs)",
                image[d]
            );
        }
        Ok(Mirror { image, positions })
    }

    pub fn n_dofs(&self) -> usize {
        self.image.len()
    }

    /// Whether `k` (both triangles stored) commutes with the mirror, probed with one
    /// pseudo-random vector `x`: `K R x = R K x` to round-off (1e-10 of `|K x|`). A
    /// `K` that does not commute fails for almost every `x`.
    pub(crate) fn commutes_with(&self, k: SparseColMatRef<'_, usize, f64>) -> bool {
        let n = self.image.len();
        if k.nrows() != n || k.ncols() != n {
            return false;
        }
        // A fixed sequence (Weyl): the probe and so the outcome are reproducible.
        let x: Vec<f64> = (0..n)
            .map(|i| ((i as f64 * 0.618_033_988_749_895).fract() - 0.5) * (1.0 + (i % 7) as f64))
            .collect();
        let rx: Vec<f64> = (0..n).map(|i| x[self.image[i]]).collect();
        // K x and K R x in one pass over K.
        let (mut kx, mut krx) = (vec![0.0; n], vec![0.0; n]);
        for j in 0..n {
            let (xj, rxj) = (x[j], rx[j]);
            for (i, a) in k.row_idx_of_col(j).zip(k.val_of_col(j)) {
                kx[i] += a * xj;
                krx[i] += a * rxj;
            }
        }
        let scale = kx.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        (0..n).all(|i| (krx[i] - kx[self.image[i]]).abs() <= 1e-10 * scale)
    }

    /// The symmetric basis `Q_s` and the antisymmetric one `Q_a`.
    pub(crate) fn bases(&self) -> [Basis; 2] {
        let n = self.image.len();
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let mut bases = [Basis::empty(n), Basis::empty(n)];
        // Each pair once, from its first DOF: a node's DOFs stay consecutive and at its
        // position (the nested dissection splits them as one vertex).
        for d in (0..n).filter(|&d| self.image[d] >= d) {
            let r = self.image[d];
            if r == d {
                bases[0].push([(d, 1.0), (d, 0.0)], self.positions[d]);
            } else {
                bases[0].push([(d, h), (r, h)], self.positions[d]);
                bases[1].push([(d, h), (r, -h)], self.positions[d]);
            }
        }
        bases
    }
}

/// An orthonormal set of vectors on the DOFs of `K`, each combining one DOF or a pair:
/// the DOFs of one block of `K`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Basis {
    /// Per vector: its DOFs and coefficients (one DOF: the second term's coefficient is 0).
    terms: Vec<[(usize, f64); 2]>,
    /// Per DOF of `K`: the vector holding it and its coefficient there (`usize::MAX`: none).
    of: Vec<(usize, f64)>,
    /// The node position of each vector's first DOF (m).
    pub positions: Vec<[f64; 3]>,
}

impl Basis {
    fn empty(n: usize) -> Basis {
        Basis { terms: Vec::new(), of: vec![(usize::MAX, 0.0); n], positions: Vec::new() }
    }

    fn push(&mut self, terms: [(usize, f64); 2], position: [f64; 3]) {
        let p = self.terms.len();
        terms.iter().filter(|t| t.1 != 0.0).for_each(|&(d, c)| self.of[d] = (p, c));
        self.terms.push(terms);
        self.positions.push(position);
    }

    /// The number of vectors (DOFs of the block).
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// The vector holding DOF `d` of `K` and its coefficient there, if any.
    pub fn of(&self, d: usize) -> Option<(usize, f64)> {
        let (p, c) = self.of[d];
        (p != usize::MAX).then_some((p, c))
    }

    /// The terms of vector `p` that carry a coefficient.
    fn terms(&self, p: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.terms[p].iter().copied().filter(|t| t.1 != 0.0)
    }

    /// The upper triangle's pattern of the block `Q^T K Q` (column pointers and rows, each
    /// column's unsorted: nothing downstream needs them sorted, and sorting them was an
    /// eighth of the analysis) from the pattern of `K`, both triangles stored.
    pub fn upper_pattern(&self, k: SymbolicSparseColMatRef<'_, usize>) -> (Vec<usize>, Vec<usize>) {
        let mut col_ptr = Vec::with_capacity(self.len() + 1);
        let mut rows = Vec::with_capacity(k.compute_nnz() / 4 + self.len());
        let mut seen = vec![usize::MAX; self.len()];
        col_ptr.push(0);
        for q in 0..self.len() {
            for (j, _) in self.terms(q) {
                for i in k.row_idx_of_col(j) {
                    let p = self.of[i].0;
                    if p <= q && std::mem::replace(&mut seen[p], q) != q {
                        rows.push(p);
                    }
                }
            }
            col_ptr.push(rows.len());
        }
        (col_ptr, rows)
    }

    /// The values of `Q^T K Q`'s upper triangle on its pattern (`upper_pattern` of `k`'s
    /// pattern); `None` when `k` has an entry outside it.
    pub fn upper_values(
        &self,
        k: SparseColMatRef<'_, usize, f64>,
        col_ptr: &[usize],
        rows: &[usize],
    ) -> Option<Vec<f64>> {
        if col_ptr.len() != self.len() + 1 || k.ncols() != self.of.len() {
            return None;
        }
        let mut values = crate::sizes::zeros(rows.len());
        let mut at = vec![usize::MAX; self.len()];
        for q in 0..self.len() {
            let range = col_ptr[q]..col_ptr[q + 1];
            range.clone().for_each(|e| at[rows[e]] = e);
            for (j, cj) in self.terms(q) {
                for (i, v) in k.row_idx_of_col(j).zip(k.val_of_col(j)) {
                    let (p, ci) = self.of[i];
                    if p > q {
                        continue;
                    }
                    let e = at[p];
                    if !range.contains(&e) || rows[e] != p {
                        return None;
                    }
                    values[e] += ci * cj * v;
                }
            }
        }
        Some(values)
    }

    /// `Q^T b` for every column of `b` (rows: the DOFs of `K`).
    pub fn restrict(&self, b: MatRef<'_, f64>) -> Mat<f64> {
        Mat::from_fn(self.len(), b.ncols(), |p, c| self.terms(p).map(|(d, x)| x * b[(d, c)]).sum())
    }

    /// `b += Q y` for every column.
    pub fn add_extended(&self, y: MatRef<'_, f64>, mut b: MatMut<'_, f64>) {
        for c in 0..y.ncols() {
            for p in 0..self.len() {
                self.terms(p).for_each(|(d, x)| b[(d, c)] += x * y[(p, c)]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::{Body, Material, Support};
    use crate::laws::tests::Lcg;
    use crate::mesh::{geometric, BoxMesh, Face};

    fn body() -> Body {
        let axis = vec![0.0, 0.05, 0.1, 0.3, 1.0];
        let mesh = BoxMesh::new(axis.clone(), axis, geometric(-1.0, 0.0, 5, 0.1).unwrap()).unwrap();
        Body::new(
            mesh,
            Material::steel(),
            vec![
                Support::Fixed(Face::ZMin),
                Support::Symmetry(Face::XMin),
                Support::Symmetry(Face::YMin),
            ],
        )
        .unwrap()
    }

    /// The bases are orthonormal and together span every DOF; the block values equal
    /// `Q^T K Q` computed densely, and the coupling `Q_s^T K Q_a` of the two blocks is
    /// round-off (K commutes with the swap to the last bits of its element matrices).
    #[test]
    fn the_blocks_of_k_in_the_mirrors_bases() {
        let body = body();
        let mirror = body.mirror().expect("equal axes and swapped supports");
        let k = body.stiffness().unwrap();
        let n = body.n_free;
        let [s, a] = mirror.bases();
        assert_eq!(s.len() + a.len(), n);
        let dense = |b: &Basis| {
            Mat::<f64>::from_fn(n, b.len(), |d, p| {
                b.terms(p).filter(|t| t.0 == d).map(|t| t.1).sum()
            })
        };
        let q = faer::concat![[dense(&s), dense(&a)]];
        let qtq = q.transpose() * &q;
        assert!(
            (0..n).all(|i| (0..n).all(|j| (qtq[(i, j)] - (i == j) as u8 as f64).abs() < 1e-15)),
            "orthonormal"
        );
        let kd = k.to_dense();
        let scale = (0..n).map(|i| kd[(i, i)]).fold(0.0, f64::max);
        let blocks = q.transpose() * &kd * &q;
        for i in 0..s.len() {
            for j in s.len()..n {
                assert!(
                    blocks[(i, j)].abs() <= 1e-14 * scale,
                    "coupling [{i}][{j}] = {:e}",
                    blocks[(i, j)]
                );
            }
        }
        for (b, offset) in [(&s, 0), (&a, s.len())] {
            let (col_ptr, rows) = b.upper_pattern(k.symbolic());
            let values = b.upper_values(k.as_ref(), &col_ptr, &rows).unwrap();
            for q in 0..b.len() {
                for e in col_ptr[q]..col_ptr[q + 1] {
                    let exact = blocks[(offset + rows[e], offset + q)];
                    assert!(
                        (values[e] - exact).abs() <= 1e-13 * scale,
                        "block entry ({}, {q}): {} vs {exact}",
                        rows[e],
                        values[e]
                    );
                }
            }
            // Every entry of the dense block's upper triangle above round-off is in the pattern.
            let stored: usize = col_ptr[b.len()];
            let needed = (0..b.len())
                .flat_map(|q| (0..=q).map(move |p| (p, q)))
                .filter(|&(p, q)| blocks[(offset + p, offset + q)].abs() > 1e-12 * scale)
                .count();
            assert!(needed <= stored, "{needed} entries needed, {stored} stored");
        }
    }

    /// Restricting to the blocks and extending back is the identity, over random vectors.
    #[test]
    fn restriction_and_extension_are_inverse() {
        let body = body();
        let mirror = body.mirror().unwrap();
        let n = body.n_free;
        for seed in 0..20u64 {
            let mut rng = Lcg(seed + 11);
            let b = Mat::<f64>::from_fn(n, 1 + seed as usize % 3, |_, _| rng.next());
            let mut back = Mat::<f64>::zeros(n, b.ncols());
            for basis in mirror.bases() {
                basis.add_extended(basis.restrict(b.as_ref()).as_ref(), back.as_mut());
            }
            let err = (0..n)
                .flat_map(|i| (0..b.ncols()).map(move |c| (i, c)))
                .map(|(i, c)| (back[(i, c)] - b[(i, c)]).abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-14, "seed {seed}: {err:e}");
        }
    }

    /// A pattern that lacks an entry of K is refused, and so is a map that is no involution.
    #[test]
    fn refuses_a_pattern_without_ks_entries_and_a_map_that_is_no_mirror() {
        let body = body();
        let mirror = body.mirror().unwrap();
        let k = body.stiffness().unwrap();
        let [s, _] = mirror.bases();
        let (col_ptr, mut rows) = s.upper_pattern(k.symbolic());
        let last = col_ptr[s.len()] - 1;
        rows[last] = rows[last - 1];
        assert!(s.upper_values(k.as_ref(), &col_ptr, &rows).is_none());
        let e = Mirror::new(vec![1, 2, 0], vec![[0.0; 3]; 3]).unwrap_err().to_string();
        assert!(e.contains("DOF 0 maps to 1, which does not map back"), "{e}");
        let e = Mirror::new(vec![0], vec![]).unwrap_err().to_string();
        assert!(e.contains("0 DOF positions for 1 DOFs"), "{e}");
    }
}
