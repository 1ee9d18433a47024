//! The numeric factorisation `K_p = L L^T` behind the condensation (Sect. 4.2): multifrontal
//! on the supernodal elimination tree of faer's symbolic factorisation, into faer's layout
//! of the factor (so faer's solves and the condensation's reading of `L_cc` use it as is).
//!
//! Each supernode `s` (columns `c`, rows below them `r`, its pattern) gathers its columns
//! of `K_p` and its children's update matrices into its block `[L_11; L_21]` of the factor,
//! factors `L_11 L_11^T`, solves `L_21 = F_21 L_11^-T` and passes the update
//! `F_22 - L_21 L_21^T` (its pattern's rows and columns) to its parent. Children's updates
//! to the parent's own pattern are added after its product, so no update matrix is
//! zeroed. The subtrees of a supernode are independent: they are factored on every core
//! (rayon), which a left-looking factorisation, reading all of a supernode's descendants,
//! cannot do. A front needs only its children's updates, not their blocks of the factor:
//! the blocks of supernodes before `keep_from` are worked in buffers that later fronts
//! reuse, and dropped (the condensation onto the contact surface keeps only the supernodes
//! of the contact DOFs, ordered last).
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
use faer::linalg::matmul::triangular::{matmul, BlockStructure};
use faer::reborrow::*;
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use faer::sparse::SparseColMatRef;
use faer::{Accum, MatMut, Par};
use rayon::prelude::*;
use std::sync::Mutex;

/// When work goes to every core: a supernode whose subtree costs more flops than `subtree`
/// has its children factored in parallel, and one whose own dense work costs more than
/// `front` has its dense kernels split across cores.
#[derive(Clone, Copy)]
struct Parallel {
    subtree: f64,
    front: f64,
}

/// Measured on the paper's punch (2 cores, a scratch build): `subtree` at 1e8 and 1e9 and
/// `front` from 2e7 to 1e12 gave the same times within noise.
const PARALLEL: Parallel = Parallel { subtree: 1e8, front: 2e8 };

/// The elimination tree of the supernodes and the lower triangle of `P K_p P^T`.
struct Tree<'a> {
    /// Supernode `s` holds the columns `begin[s]..begin[s + 1]`.
    begin: Vec<usize>,
    pattern: Vec<&'a [usize]>,
    children: Vec<Vec<usize>>,
    /// Flops of each supernode's subtree.
    flops: Vec<f64>,
    /// `P K_p P^T`, lower triangle, by columns (rows unsorted).
    a_ptr: Vec<usize>,
    a_row: Vec<usize>,
    a_val: Vec<f64>,
    /// The first supernode whose block of the factor is kept.
    keep_from: usize,
    parallel: Parallel,
}

/// Dense work of a supernode of `c` columns and `r` rows below them.
fn front_flops(c: usize, r: usize) -> f64 {
    let (c, r) = (c as f64, r as f64);
    c * c * c / 3.0 + c * c * r + c * r * r
}

/// The factor's values in faer's supernodal layout of `symbolic` from supernode
/// `keep_from` on (the values of supernodes `keep_from..`, starting at that supernode's
/// offset in the layout; `keep_from = 0`: the whole factor), for the upper triangle
/// `k_upper` of `K_p` and the elimination order whose inverse is `inv` (`inv[old] = new`),
/// and the flops of its dense work. `Err(j)`: the pivot of column `j` (in elimination
/// order) is not positive.
pub(crate) fn factorize(
    symbolic: &SymbolicSupernodalCholesky<usize>,
    inv: &[usize],
    k_upper: SparseColMatRef<'_, usize, f64>,
    keep_from: usize,
) -> Result<(Vec<f64>, f64), usize> {
    factorize_with(symbolic, inv, k_upper, keep_from, PARALLEL)
}

fn factorize_with(
    symbolic: &SymbolicSupernodalCholesky<usize>,
    inv: &[usize],
    k_upper: SparseColMatRef<'_, usize, f64>,
    keep_from: usize,
    parallel: Parallel,
) -> Result<(Vec<f64>, f64), usize> {
    let n = k_upper.nrows();
    let ns = symbolic.n_supernodes();
    let mut begin = symbolic.supernode_begin().to_vec();
    begin.push(symbolic.supernode_end().last().copied().unwrap_or(0));
    let (row_ptr, rows) = (symbolic.col_ptr_for_row_idx(), symbolic.row_idx());
    let pattern: Vec<&[usize]> = (0..ns).map(|s| &rows[row_ptr[s]..row_ptr[s + 1]]).collect();
    let mut of_col = vec![0; n];
    for s in 0..ns {
        of_col[begin[s]..begin[s + 1]].fill(s);
    }
    // A supernode's parent holds the first row of its pattern, and comes after it.
    let mut children = vec![Vec::new(); ns];
    let mut flops: Vec<f64> =
        (0..ns).map(|s| front_flops(begin[s + 1] - begin[s], pattern[s].len())).collect();
    let mut roots = Vec::new();
    let total = flops.iter().sum();
    for s in 0..ns {
        match pattern[s].first() {
            Some(&row) => {
                let p = of_col[row];
                children[p].push(s);
                flops[p] += flops[s];
            }
            None => roots.push(s),
        }
    }
    // P K_p P^T's lower triangle from K_p's upper one.
    let mut a_ptr = vec![0usize; n + 1];
    let entries = || {
        (0..n).flat_map(|j| {
            k_upper
                .row_idx_of_col(j)
                .zip(k_upper.val_of_col(j))
                .map(move |(i, &v)| (inv[i].max(inv[j]), inv[i].min(inv[j]), v))
        })
    };
    entries().for_each(|(_, col, _)| a_ptr[col + 1] += 1);
    for j in 0..n {
        a_ptr[j + 1] += a_ptr[j];
    }
    let mut next = a_ptr.clone();
    let (mut a_row, mut a_val) = (vec![0; a_ptr[n]], vec![0.0; a_ptr[n]]);
    entries().for_each(|(row, col, v)| {
        a_row[next[col]] = row;
        a_val[next[col]] = v;
        next[col] += 1;
    });
    let val_ptr = symbolic.col_ptr_for_val();
    let keep_from = keep_from.min(ns);
    let tree = Tree { begin, pattern, children, flops, a_ptr, a_row, a_val, keep_from, parallel };
    let mut values = crate::sizes::zeros(symbolic.len_val() - val_ptr[keep_from]);
    {
        let mut rest: &mut [f64] = &mut values;
        let blocks: Vec<Mutex<&mut [f64]>> = (keep_from..ns)
            .map(|s| {
                let (block, tail) =
                    std::mem::take(&mut rest).split_at_mut(val_ptr[s + 1] - val_ptr[s]);
                rest = tail;
                Mutex::new(block)
            })
            .collect();
        let pool = Pool(Mutex::new(Vec::new()));
        for &root in &roots {
            let update = tree.front(root, &blocks, &pool)?;
            pool.give(update);
        }
    }
    Ok((values, total))
}

impl Tree<'_> {
    /// Factors the subtree of `s` into `blocks` (those of the kept supernodes, from
    /// `keep_from`) and returns `s`'s update matrix (its pattern's rows and columns,
    /// column-major, lower triangle).
    fn front(
        &self,
        s: usize,
        blocks: &[Mutex<&mut [f64]>],
        pool: &Pool,
    ) -> Result<Vec<f64>, usize> {
        let kids = &self.children[s];
        let updates: Vec<Vec<f64>> = if self.flops[s] > self.parallel.subtree && kids.len() > 1 {
            kids.par_iter().map(|&k| self.front(k, blocks, pool)).collect::<Result<_, _>>()?
        } else {
            kids.iter().map(|&k| self.front(k, blocks, pool)).collect::<Result<_, _>>()?
        };
        let (s0, s1) = (self.begin[s], self.begin[s + 1]);
        let (c, pat) = (s1 - s0, self.pattern[s]);
        let (r, m) = (pat.len(), s1 - s0 + pat.len());
        // The front's row of each global row: its columns, then its pattern.
        let local = |i: usize| {
            if i < s1 {
                i - s0
            } else {
                c + pat.binary_search(&i).expect("a row of K in its column's supernode pattern")
            }
        };
        let mut guard = s
            .checked_sub(self.keep_from)
            .map(|b| blocks[b].lock().unwrap_or_else(|e| e.into_inner()));
        let mut scratch = if guard.is_some() { Vec::new() } else { pool.take_zeroed(m * c) };
        let v: &mut [f64] = match guard.as_mut() {
            Some(block) => block,
            None => &mut scratch,
        };
        debug_assert_eq!(v.len(), m * c, "block of supernode {s}");
        for j in s0..s1 {
            let col = &mut v[(j - s0) * m..(j - s0 + 1) * m];
            for k in self.a_ptr[j]..self.a_ptr[j + 1] {
                col[local(self.a_row[k])] += self.a_val[k];
            }
        }
        // Each child's pattern in this front's rows (both sorted: a merge).
        let locs: Vec<Rows> = kids
            .iter()
            .map(|&k| {
                let mut q = 0;
                Rows::new(
                    self.pattern[k]
                        .iter()
                        .map(|&row| {
                            if row < s1 {
                                row - s0
                            } else {
                                while pat[q] != row {
                                    q += 1;
                                }
                                c + q
                            }
                        })
                        .collect(),
                )
            })
            .collect();
        // Children's updates to this front's columns, before its factorisation.
        for (update, loc) in updates.iter().zip(&locs) {
            let rc = loc.at.len();
            for (b, &lb) in loc.at.iter().enumerate().take_while(|(_, &lb)| lb < c) {
                loc.add_column(&mut v[lb * m..(lb + 1) * m], &update[b * rc..(b + 1) * rc], b, 0);
            }
        }
        let par = if front_flops(c, r) > self.parallel.front { Par::rayon(0) } else { Par::Seq };
        let mut block = MatMut::from_column_major_slice_mut(v, m, c);
        let (mut l11, mut l21) = block.rb_mut().split_at_row_mut(c);
        let mut mem = MemBuffer::new(cholesky_in_place_scratch::<f64>(c, par, Default::default()));
        cholesky_in_place(
            l11.rb_mut(),
            Default::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .map_err(|e| match e {
            faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index } => s0 + index,
        })?;
        faer::linalg::triangular_solve::solve_lower_triangular_in_place(
            l11.rb(),
            l21.rb_mut().transpose_mut(),
            par,
        );
        // This front's update, then the children's to its pattern.
        let mut update = pool.take(r * r);
        if r > 0 {
            let u = MatMut::from_column_major_slice_mut(&mut update, r, r);
            matmul(
                u,
                BlockStructure::TriangularLower,
                Accum::Replace,
                l21.rb(),
                BlockStructure::Rectangular,
                l21.rb().transpose(),
                BlockStructure::Rectangular,
                -1.0,
                par,
            );
        }
        drop(guard);
        pool.give(scratch);
        for (child, loc) in updates.into_iter().zip(&locs) {
            let rc = loc.at.len();
            for (b, &lb) in loc.at.iter().enumerate().skip_while(|(_, &lb)| lb < c) {
                loc.add_column(
                    &mut update[(lb - c) * r..(lb - c + 1) * r],
                    &child[b * rc..(b + 1) * rc],
                    b,
                    c,
                );
            }
            pool.give(child);
        }
        Ok(update)
    }
}

/// Where a child's update goes in its parent's front: the front's row of each of the
/// child's rows (`at`, increasing), and for each, the end of the run of consecutive
/// rows it is in (`run_end`): a run is added as one slice, in vector registers.
struct Rows {
    at: Vec<usize>,
    run_end: Vec<usize>,
}

impl Rows {
    fn new(at: Vec<usize>) -> Rows {
        let mut run_end = vec![at.len(); at.len()];
        for a in (0..at.len().saturating_sub(1)).rev() {
            run_end[a] = if at[a + 1] == at[a] + 1 { run_end[a + 1] } else { a + 1 };
        }
        Rows { at, run_end }
    }

    /// Adds column `b` of the child's update (`src`, its lower triangle: rows `b..`) to
    /// `dst`, the front's column it goes to, whose row `at[a] - shift` takes row `a`. The
    /// same sums as row by row (`1 * x` is `x`).
    fn add_column(&self, dst: &mut [f64], src: &[f64], b: usize, shift: usize) {
        let mut a = b;
        while a < self.at.len() {
            let (end, first) = (self.run_end[a], self.at[a] - shift);
            crate::kernels::axpy(&mut dst[first..first + end - a], &src[a..end], 1.0);
            a = end;
        }
    }
}

/// Update matrices of finished fronts, for reuse by later ones (their contents are
/// overwritten, never read).
struct Pool(Mutex<Vec<Vec<f64>>>);

impl Pool {
    /// A buffer of `len` values: the smallest free one that is long enough, else a new
    /// one, and then the free ones, all too short for it, are released.
    fn take(&self, len: usize) -> Vec<f64> {
        let mut free = self.0.lock().unwrap_or_else(|e| e.into_inner());
        let fits = free
            .iter()
            .enumerate()
            .filter(|(_, b)| b.capacity() >= len)
            .min_by_key(|(_, b)| b.capacity())
            .map(|(i, _)| i);
        let mut buffer = match fits {
            Some(i) => free.swap_remove(i),
            None => {
                free.clear();
                drop(free);
                crate::sizes::zeros(len)
            }
        };
        buffer.resize(len, 0.0);
        buffer
    }
    /// `take`, filled with zeros.
    fn take_zeroed(&self, len: usize) -> Vec<f64> {
        let mut buffer = self.take(len);
        buffer.fill(0.0);
        buffer
    }
    fn give(&self, buffer: Vec<f64>) {
        if buffer.capacity() == 0 {
            return;
        }
        self.0.lock().unwrap_or_else(|e| e.into_inner()).push(buffer);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laws::tests::Lcg;
    use faer::sparse::linalg::cholesky::{
        factorize_symbolic_cholesky, supernodal::SupernodalLltRef, CholeskySymbolicParams,
        SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    };
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::{SparseColMat, Triplet};
    use faer::{Mat, Side};

    /// A random sparse SPD matrix (`seed`; upper triangle stored): a chain, a grid or random
    /// pairs of couplings, diagonally dominant; and a random elimination order's symbolic
    /// factorisation.
    fn case(seed: u64) -> (SparseColMat<usize, f64>, SymbolicCholesky<usize>) {
        let mut rng = Lcg(seed * 104729 + 3);
        let n = 1 + (seed as usize * 37) % 150;
        let mut pairs = Vec::new();
        match seed % 3 {
            0 => pairs.extend((1..n).map(|j| (j - 1, j))),
            1 => {
                let w = 1 + (seed as usize % 9);
                pairs.extend(
                    (0..n)
                        .flat_map(|j| [(j, j + 1), (j, j + w), (j, j + w + 1)])
                        .filter(|&(_, j)| j < n),
                );
            }
            _ => pairs.extend(
                (0..4 * n)
                    .map(|_| {
                        (
                            (rng.next().abs() * n as f64) as usize % n,
                            (rng.next().abs() * n as f64) as usize % n,
                        )
                    })
                    .filter(|(i, j)| i < j),
            ),
        }
        let mut diag = vec![1.0; n];
        let mut t = Vec::new();
        for (i, j) in pairs {
            let v = rng.next();
            t.push(Triplet::new(i, j, v));
            diag[i] += v.abs();
            diag[j] += v.abs();
        }
        t.extend(
            diag.iter().enumerate().map(|(i, d)| Triplet::new(i, i, d * (1.0 + rng.next().abs()))),
        );
        let k = SparseColMat::try_new_from_triplets(n, n, &t).unwrap();
        let mut fwd: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            fwd.swap(i, (rng.next().abs() * (i + 1) as f64) as usize % (i + 1));
        }
        let mut inv = vec![0; n];
        fwd.iter().enumerate().for_each(|(new, &old)| inv[old] = new);
        let perm = faer::perm::PermRef::new_checked(&fwd, &inv, n);
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let symbolic = factorize_symbolic_cholesky(
            k.symbolic(),
            Side::Upper,
            SymmetricOrdering::Custom(perm),
            params,
        )
        .unwrap();
        (k, symbolic)
    }

    fn supernodal(symbolic: &SymbolicCholesky<usize>) -> &SymbolicSupernodalCholesky<usize> {
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else {
            panic!("supernodal forced")
        };
        sn
    }

    /// The dense L of a supernodal factor.
    fn dense_l(sn: &SymbolicSupernodalCholesky<usize>, values: &[f64]) -> Mat<f64> {
        let n = sn.nrows();
        let llt = SupernodalLltRef::new(sn, values);
        let mut l = Mat::zeros(n, n);
        for s in 0..sn.n_supernodes() {
            let node = llt.supernode(s);
            let v = node.val();
            let rows: Vec<usize> = (node.start()..node.start() + v.ncols())
                .chain(node.pattern().iter().copied())
                .collect();
            for c in 0..v.ncols() {
                for (r, &row) in rows.iter().enumerate().skip(c) {
                    l[(row, node.start() + c)] = v[(r, c)];
                }
            }
        }
        l
    }

    /// Property (240 seeded cases; a failure names its seed): `L L^T = P K P^T` to 1e-13 of
    /// `K`'s largest entry (rounding of n <= 150 terms of size at most it), for every
    /// tree shape, sequentially and with every supernode's work on every core; and the
    /// parallel factor is bit-identical from run to run (checkpointed runs resume exactly).
    #[test]
    fn the_factor_multiplies_back_to_the_permuted_matrix() {
        let everywhere = Parallel { subtree: 0.0, front: 0.0 };
        for seed in 0..240u64 {
            let (k, symbolic) = case(seed);
            let (sn, n) = (supernodal(&symbolic), k.nrows());
            let inv = symbolic.perm().unwrap().arrays().1;
            let mut pkp = Mat::zeros(n, n);
            for j in 0..n {
                for (&i, &v) in k.symbolic().row_idx_of_col_raw(j).iter().zip(k.val_of_col(j)) {
                    pkp[(inv[i], inv[j])] = v;
                    pkp[(inv[j], inv[i])] = v;
                }
            }
            let scale = k.val().iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let (values, flops) = factorize_with(sn, inv, k.as_ref(), 0, PARALLEL)
                .unwrap_or_else(|j| panic!("seed {seed}: pivot {j}"));
            assert!(flops >= n as f64 / 3.0, "seed {seed}: {flops} flops for n = {n}");
            let l = dense_l(sn, &values);
            let err = (&l * l.transpose() - &pkp).norm_max();
            assert!(
                err <= 1e-13 * scale,
                "seed {seed} (n = {n}): |L L^T - P K P^T| = {err:e} of {scale:e}"
            );
            let (par, _) = factorize_with(sn, inv, k.as_ref(), 0, everywhere).unwrap();
            let l_par = dense_l(sn, &par);
            let err = (&l_par * l_par.transpose() - &pkp).norm_max();
            assert!(
                err <= 1e-13 * scale,
                "seed {seed} (n = {n}), in parallel: {err:e} of {scale:e}"
            );
            assert!(
                factorize_with(sn, inv, k.as_ref(), 0, everywhere).unwrap().0 == par,
                "seed {seed}: two parallel runs differ"
            );
        }
    }

    /// Property (240 seeded cases): keeping only the supernodes from `keep_from` on (any
    /// of them, the others worked in reused buffers) gives exactly the whole factor's
    /// values of those supernodes, in sequence and in parallel.
    /// A child's column is added run by run to the rows it goes to, as row by row would
    /// (the same sums to the bit), over random increasing row maps.
    #[test]
    fn a_column_is_added_run_by_run_as_row_by_row() {
        for seed in 0..200u64 {
            let mut rng = Lcg(seed);
            // Uniform on [0, 1).
            let mut u = || (rng.next() + 1.0) / 2.0;
            let len = 1 + (u() * 40.0) as usize;
            let mut at = Vec::with_capacity(len);
            let mut row = (u() * 3.0) as usize;
            for _ in 0..len {
                at.push(row);
                row += if u() < 0.7 { 1 } else { 2 + (u() * 4.0) as usize };
            }
            let rows = Rows::new(at.clone());
            let src: Vec<f64> = (0..len).map(|_| u() - 0.5).collect();
            let (b, shift) = ((u() * len as f64) as usize, at[0].min(1));
            let start: Vec<f64> = (0..row).map(|_| u()).collect();
            let (mut runs, mut one_by_one) = (start.clone(), start);
            rows.add_column(&mut runs, &src, b, shift);
            for a in b..len {
                one_by_one[at[a] - shift] += src[a];
            }
            assert!(
                runs.iter().zip(&one_by_one).all(|(x, y)| x.to_bits() == y.to_bits()),
                "seed {seed}: at {at:?} from {b}"
            );
        }
    }

    #[test]
    fn the_kept_supernodes_are_those_of_the_whole_factor() {
        for seed in 0..240u64 {
            let (k, symbolic) = case(seed);
            let sn = supernodal(&symbolic);
            let inv = symbolic.perm().unwrap().arrays().1;
            let (ns, val_ptr) = (sn.n_supernodes(), sn.col_ptr_for_val());
            let keep_from = (seed as usize * 7) % (ns + 1);
            for parallel in [PARALLEL, Parallel { subtree: 0.0, front: 0.0 }] {
                let (whole, _) = factorize_with(sn, inv, k.as_ref(), 0, parallel).unwrap();
                let (tail, _) = factorize_with(sn, inv, k.as_ref(), keep_from, parallel).unwrap();
                assert!(
                    tail == whole[val_ptr[keep_from]..],
                    "seed {seed}: supernodes {keep_from}..{ns}"
                );
            }
        }
    }

    /// Property (120 seeded cases): a matrix made indefinite at one column fails at that
    /// column's place in the elimination (the columns before it form a principal submatrix of
    /// the SPD original, so their pivots are positive), in sequence and in parallel.
    #[test]
    fn a_matrix_that_is_not_positive_definite_names_its_first_bad_pivot() {
        for seed in 0..120u64 {
            let (k, symbolic) = case(seed);
            let (sn, n) = (supernodal(&symbolic), k.nrows());
            let inv = symbolic.perm().unwrap().arrays().1;
            let bad = (seed as usize * 31) % n;
            let mut k = k;
            let (col_ptr, rows) =
                (k.symbolic().col_ptr().to_vec(), k.symbolic().row_idx().to_vec());
            let at = (col_ptr[bad]..col_ptr[bad + 1]).find(|&p| rows[p] == bad).unwrap();
            k.val_mut()[at] = -1.0;
            for parallel in [PARALLEL, Parallel { subtree: 0.0, front: 0.0 }] {
                let keep_from = seed as usize % (sn.n_supernodes() + 1);
                assert_eq!(
                    factorize_with(sn, inv, k.as_ref(), keep_from, parallel).map(|_| ()),
                    Err(inv[bad]),
                    "seed {seed}"
                );
            }
        }
    }
}
