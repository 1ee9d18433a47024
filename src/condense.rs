//! Static condensation onto the contact surface (Sect. 4.2).
//!
//! With `K` positive definite, `u_c = C K^-1 F - W P`, `W = C K^-1 C^T`. We order the
//! free DOFs of the contact nodes last (interior DOFs by nested dissection, `ordering`, or
//! AMD) and factor `K = L L^T` once (faer's symbolic analysis, our multifrontal numeric
//! factorisation on every core, `multifrontal`): the trailing block `L_cc` of the factor satisfies `L_cc L_cc^T = S`, the Schur
//! complement of `K` on the contact DOFs, and `S^-1 = K^-1` restricted to them. So `W`
//! costs one sparse factorisation and one dense triangular inverse, with no solves. The
//! factor is kept for later solves (`C K^-1 F`, the displacement field) only when asked
//! (`Condensation::with_analysis`); otherwise only the contact DOFs' supernodes are. A `K`
//! that commutes with an x-y mirror (`mirror`) is factorised in the mirror's two blocks,
//! one on each core, and `K^-1` on the contact DOFs is the sum of theirs
//! (`Analysis::mirrored`).
//!
//! A body free to move rigidly (the paper's block on its foundation, `K` only positive
//! semi-definite) is condensed exactly as in `docs/method.md`: one DOF per
//! rigid mode `R` is pinned to give a definite `K_p`; for a balanced load
//! `u = K_p^-1 (F - C^T P) + R α`, and `R^T (F - C^T P) = 0` closes the system. The
//! surface then carries one extra unknown `α` per mode: `u_c = C K_p^-1 F - W P + G α`
//! with `G = C R`.
use crate::bulk::LoadResponse;
use crate::error::{check_finite, Error, Result};
use crate::mirror::{Basis, Mirror};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::reborrow::*;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::{amd, SupernodalThreshold};
use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMatRef, Triplet};
use faer::{Mat, MatMut, Par, Side};
use std::sync::Arc;
use std::time::Instant;

/// A factorised `K` with its contact DOFs ordered last (or its two blocks under a mirror,
/// `mirror`); its values are kept only when the condensation was asked for solves after
/// the setup (`Condensation::with_analysis`).
pub struct Factor {
    analysis: Arc<Analysis>,
    /// The factor's values, one per block of the analysis.
    values: Option<Vec<Vec<f64>>>,
    /// nnz of the factor L (of both blocks under a mirror).
    pub nnz_l: usize,
}

impl Factor {
    /// Solves `K x = b` in place for every column of `b`; refused when the factor was not
    /// kept.
    pub fn solve_in_place(&self, mut b: MatMut<'_, f64>) -> Result<()> {
        let Some(values) = &self.values else {
            return Err(Error::invalid("fields", 
                "the body was condensed onto its contact surface only, without keeping the factorisation of K: its displacement field and its response to a force vector need a model that asks for full fields (scene [output] body = true, load patterns, or the C ABI)",
            ));
        };
        let solve = |block: &Block, values: &[f64], x: MatMut<'_, f64>| {
            let req = block.symbolic.solve_in_place_scratch::<f64>(x.ncols(), Par::Seq);
            let mut mem = MemBuffer::new(req);
            LltRef::new(&block.symbolic, values).solve_in_place_with_conj(
                faer::Conj::No,
                x,
                Par::Seq,
                MemStack::new(&mut mem),
            );
        };
        match &self.analysis.blocks[..] {
            [block @ Block { basis: None, .. }] => solve(block, &values[0], b),
            blocks => {
                // K^-1 b = sum over the blocks of Q K_b^-1 Q^T b.
                let mut x = Mat::<f64>::zeros(b.nrows(), b.ncols());
                for (block, values) in blocks.iter().zip(values) {
                    let basis = block.basis.as_ref().expect("a block of several has a basis");
                    let mut y = basis.restrict(b.rb());
                    solve(block, values, y.as_mut());
                    basis.add_extended(y.as_ref(), x.as_mut());
                }
                b.copy_from(&x);
            }
        }
        Ok(())
    }

    /// Whether the factor's values are kept for solves.
    pub fn is_kept(&self) -> bool {
        self.values.is_some()
    }
}

/// What a condensation needs of `K`'s sparsity pattern alone, and shares with any other of
/// a `K` that differs only in its values (`Condensation::new_like`): the matrices it
/// factorises (`K_p`, or `K`'s two blocks under a mirror), their patterns, elimination
/// orders and symbolic factorisations. Made from the pattern, it can be computed while
/// `K`'s values are assembled (`model::Model::condense`).
pub struct Analysis {
    blocks: Vec<Block>,
    /// The mirror whose blocks these are, if any.
    mirror: Option<Mirror>,
    /// The contact DOFs of `K` in their order and the pinned DOFs.
    contact: Vec<usize>,
    pins: Vec<usize>,
    /// Wall time of its making (s).
    seconds: f64,
}

/// One matrix an analysis factorises: `K_p` itself (`basis` None) or a block `Q^T K Q`
/// of `K` in a mirror's basis `Q`.
struct Block {
    basis: Option<Basis>,
    /// Its upper triangle as factorised: column pointers and row indices.
    col_ptr: Vec<usize>,
    rows: Vec<usize>,
    /// Its DOFs at the contact surface, last in the elimination in this order.
    contact: Vec<usize>,
    symbolic: SymbolicCholesky<usize>,
}

impl Block {
    /// The block of upper-triangle pattern `col_ptr`, `rows` with its contact DOFs
    /// `contact` last and the others in `order` (of all its DOFs) or by AMD.
    fn new(
        basis: Option<Basis>,
        col_ptr: Vec<usize>,
        rows: Vec<usize>,
        contact: Vec<usize>,
        order: Option<&[usize]>,
    ) -> Result<Block> {
        let n = col_ptr.len() - 1;
        let mut slot = vec![usize::MAX; n];
        contact.iter().enumerate().for_each(|(s, &d)| slot[d] = s);
        // Interior DOFs numbered first.
        let mut interior_of = vec![usize::MAX; n];
        let mut interior = Vec::with_capacity(n - contact.len());
        for d in (0..n).filter(|&d| slot[d] == usize::MAX) {
            interior_of[d] = interior.len();
            interior.push(d);
        }
        let upper = SymbolicSparseColMatRef::new_unsorted_checked(n, n, &col_ptr, None, &rows);
        let symbolic =
            symbolic_factorisation(upper, order, &slot, &interior, &interior_of, &contact)?;
        Ok(Block { basis, col_ptr, rows, contact, symbolic })
    }

    /// The values of the block's upper triangle for `k` (`keep`: the entries of `K_p`),
    /// or `None` when `k` is not stored on the pattern the block was made for.
    fn values(
        &self,
        k: SparseColMatRef<'_, usize, f64>,
        keep: &dyn Fn(usize, usize) -> bool,
    ) -> Option<Vec<f64>> {
        if let Some(basis) = &self.basis {
            return basis.upper_values(k, &self.col_ptr, &self.rows);
        }
        let n = k.ncols();
        if self.col_ptr.len() != n + 1 {
            return None;
        }
        let mut vals = Vec::with_capacity(self.rows.len());
        for j in 0..n {
            for (i, v) in k.row_idx_of_col(j).zip(k.val_of_col(j)).filter(|&(i, _)| keep(i, j)) {
                if self.rows.get(vals.len()) != Some(&i) {
                    return None;
                }
                vals.push(*v);
            }
            if self.col_ptr[j + 1] != vals.len() {
                return None;
            }
        }
        Some(vals)
    }

    /// For each contact DOF of `K` (in `contact` order), its place among the block's
    /// contact DOFs and its coefficient there (`None`: the block does not hold it).
    fn contact_terms(&self, contact: &[usize]) -> Vec<Option<(usize, f64)>> {
        let Some(basis) = &self.basis else {
            return (0..contact.len()).map(|s| Some((s, 1.0))).collect();
        };
        let mut place = vec![usize::MAX; basis.len()];
        self.contact.iter().enumerate().for_each(|(t, &p)| place[p] = t);
        contact.iter().map(|&d| basis.of(d).map(|(p, c)| (place[p], c))).collect()
    }
}

/// `f` on every block and its index, the two blocks of a mirror one on each core.
fn on_blocks<T: Send>(blocks: &[Block], f: impl Fn(usize, &Block) -> T + Sync) -> Vec<T> {
    match blocks {
        [a, b] => {
            let (x, y) = rayon::join(|| f(0, a), || f(1, b));
            vec![x, y]
        }
        _ => blocks.iter().enumerate().map(|(i, b)| f(i, b)).collect(),
    }
}

impl Analysis {
    /// The analysis of the symmetric pattern `k` (both triangles or the upper one) for
    /// the contact nodes' DOFs `node_dofs` and the rigid-body modes `rigid` (as for
    /// `Condensation::new`), the interior DOFs in `order` (of all DOFs) or by AMD (`None`).
    pub fn new(
        k: SymbolicSparseColMatRef<'_, usize>,
        node_dofs: &[[Option<usize>; 3]],
        order: Option<&[usize]>,
        rigid: &[Vec<f64>],
    ) -> Result<Arc<Analysis>> {
        let t0 = Instant::now();
        let n = k.nrows();
        check_square(k)?;
        let (slot, contact) = contact_slots(node_dofs, n)?;
        let pins = choose_pins(rigid, &slot, n)?;
        // Upper triangle of K_p: a pinned DOF decoupled, its diagonal kept for scaling.
        let keep = pinned_upper(&pins, n);
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut rows = Vec::with_capacity(k.compute_nnz() / 2 + n);
        col_ptr.push(0);
        for j in 0..n {
            rows.extend(k.row_idx_of_col(j).filter(|&i| keep(i, j)));
            col_ptr.push(rows.len());
        }
        let block = Block::new(None, col_ptr, rows, contact.clone(), order)?;
        Ok(Arc::new(Analysis {
            blocks: vec![block],
            mirror: None,
            contact,
            pins,
            seconds: t0.elapsed().as_secs_f64(),
        }))
    }

    /// The analysis of the pattern `k` (both triangles stored) of a definite `K` that
    /// commutes with `mirror` (`mirror`), for the contact nodes' DOFs `node_dofs`: `K`'s
    /// symmetric and antisymmetric blocks, each ordered by nested dissection.
    pub fn mirrored(
        k: SymbolicSparseColMatRef<'_, usize>,
        node_dofs: &[[Option<usize>; 3]],
        mirror: &Mirror,
    ) -> Result<Arc<Analysis>> {
        let t0 = Instant::now();
        let n = k.nrows();
        check_square(k)?;
        if mirror.n_dofs() != n {
            return Err(Error::invalid(
                "mirror",
                format!("a mirror of {} DOFs for a K of {n}", mirror.n_dofs()),
            ));
        }
        let (_, contact) = contact_slots(node_dofs, n)?;
        let (mut below, mut above) = (0usize, 0usize);
        for j in 0..n {
            k.row_idx_of_col(j).for_each(|i| {
                if i < j {
                    above += 1
                } else if i > j {
                    below += 1
                }
            });
        }
        if below != above {
            return Err(Error::invalid("K", format!("a mirrored analysis needs K's pattern with both triangles stored ({above} entries above the diagonal, {below} below)")));
        }
        let [symmetric, antisymmetric] = mirror.bases();
        // A block without DOFs (a mirror that keeps every DOF) is left out.
        let block = |basis: Basis| -> Result<Option<Block>> {
            if basis.len() == 0 {
                return Ok(None);
            }
            let (col_ptr, rows) = basis.upper_pattern(k);
            let mut seen = vec![false; basis.len()];
            let block_contact: Vec<usize> = contact
                .iter()
                .filter_map(|&d| basis.of(d))
                .map(|(p, _)| p)
                .filter(|&p| !std::mem::replace(&mut seen[p], true))
                .collect();
            let upper = SymbolicSparseColMatRef::new_unsorted_checked(
                basis.len(),
                basis.len(),
                &col_ptr,
                None,
                &rows,
            );
            let order = crate::ordering::nested_dissection(upper, &basis.positions)?;
            Block::new(Some(basis), col_ptr, rows, block_contact, Some(&order)).map(Some)
        };
        let (s, a) = rayon::join(|| block(symmetric), || block(antisymmetric));
        let blocks = [s?, a?].into_iter().flatten().collect();
        Ok(Arc::new(Analysis {
            blocks,
            mirror: Some(mirror.clone()),
            contact,
            pins: Vec::new(),
            seconds: t0.elapsed().as_secs_f64(),
        }))
    }
}

/// Refuses a `K` that is not square and non-empty.
fn check_square(k: SymbolicSparseColMatRef<'_, usize>) -> Result<()> {
    if k.ncols() != k.nrows() || k.nrows() == 0 {
        return Err(Error::invalid(
            "K",
            format!("K must be square and non-empty, got {} x {}", k.nrows(), k.ncols()),
        ));
    }
    Ok(())
}

/// The contact DOFs in node order, each once (a DOF is one component of one node), and
/// each DOF's place among them (`usize::MAX`: an interior DOF).
fn contact_slots(node_dofs: &[[Option<usize>; 3]], n: usize) -> Result<(Vec<usize>, Vec<usize>)> {
    if node_dofs.is_empty() {
        return Err(Error::invalid("node_dofs", "no contact nodes (need >= 1 node)"));
    }
    let mut slot = vec![usize::MAX; n];
    let mut owner = vec![(0, 0); n];
    let mut contact = Vec::new();
    for (i, dofs) in node_dofs.iter().enumerate() {
        for (x, d) in dofs.iter().enumerate() {
            let Some(d) = *d else { continue };
            if d >= n {
                return Err(Error::invalid(
                    format!("node_dofs[{i}]"),
                    format!("contact node {i}: DOF index {d} out of range 0..{n}"),
                ));
            }
            if slot[d] != usize::MAX {
                let (j, y) = owner[d];
                return Err(Error::invalid(format!("node_dofs[{j}]"), format!("DOF {d} is given twice: as component {x} of contact node {i} and as component {y} of contact node {j}")));
            }
            slot[d] = contact.len();
            owner[d] = (i, x);
            contact.push(d);
        }
    }
    Ok((slot, contact))
}

/// Which entries `(i, j)` of K the upper triangle of `K_p` stores: those with `i <= j`,
/// and of a pinned DOF's row and column only its diagonal.
fn pinned_upper(pins: &[usize], n: usize) -> impl Fn(usize, usize) -> bool {
    let mut pinned = vec![false; n];
    pins.iter().for_each(|&d| pinned[d] = true);
    move |i, j| if pinned[i] || pinned[j] { i == j } else { i <= j }
}

/// Timings and sizes of a condensation (seconds, counts).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CondensationStats {
    pub n_dofs: usize,
    pub n_contact_dofs: usize,
    pub nnz_k: usize,
    pub nnz_l: usize,
    /// Floating-point operations of the numeric factorisation (its dense work).
    pub factor_flops: f64,
    /// Making the analysis of K's pattern (`Analysis`; the shared one's for `new_like`).
    pub seconds_ordering: f64,
    pub seconds_factorization: f64,
    pub seconds_compliance: f64,
    /// Whether K was factorised in the two blocks of its x-y mirror (`mirror`).
    pub mirrored: bool,
}

/// The symbolic factorisation of `k_upper` (the upper triangle of `K_p`) with the contact
/// DOFs `contact` last and the interior ones in `order` (of all DOFs) or by AMD.
fn symbolic_factorisation(
    k_upper: SymbolicSparseColMatRef<'_, usize>,
    order: Option<&[usize]>,
    slot: &[usize],
    interior: &[usize],
    interior_of: &[usize],
    contact: &[usize],
) -> Result<SymbolicCholesky<usize>> {
    let n = k_upper.nrows();
    let ni = interior.len();
    let mut fwd = vec![0usize; n];
    if let Some(order) = order {
        let mut seen = vec![false; n];
        if order.len() != n
            || order.iter().any(|&d| d >= n || std::mem::replace(&mut seen[d], true))
        {
            return Err(Error::invalid(
                "order",
                format!("elimination order must be a permutation of the {n} DOFs"),
            ));
        }
        for (slot_new, &d) in order.iter().filter(|&&d| slot[d] == usize::MAX).enumerate() {
            fwd[slot_new] = d;
        }
    } else if ni > 0 {
        let upper_ii: Vec<Triplet<usize, usize, f64>> = (0..n)
            .flat_map(|j| k_upper.row_idx_of_col(j).map(move |i| (i, j)))
            .filter(|&(i, j)| interior_of[i] != usize::MAX && interior_of[j] != usize::MAX)
            .map(|(i, j)| Triplet::new(interior_of[i], interior_of[j], 1.0))
            .collect();
        let kii = SparseColMat::try_new_from_triplets(ni, ni, &upper_ii)
            .map_err(|e| Error::invalid("K", format!("K: {e:?}")))?;
        let (mut p, mut pinv) = (vec![0usize; ni], vec![0usize; ni]);
        let mut mem =
            MemBuffer::new(amd::order_maybe_unsorted_scratch::<usize>(ni, kii.compute_nnz()));
        amd::order_maybe_unsorted(
            &mut p,
            &mut pinv,
            kii.symbolic(),
            amd::Control::default(),
            MemStack::new(&mut mem),
        )
        .map_err(|e| Error::invalid("K", format!("ordering K: {e:?}")))?;
        for (new, old) in p.iter().enumerate() {
            fwd[new] = interior[*old];
        }
    }
    fwd[ni..].copy_from_slice(contact);
    let mut inv = vec![0usize; n];
    for (new, old) in fwd.iter().enumerate() {
        inv[*old] = new;
    }
    let perm = faer::perm::PermRef::new_checked(&fwd, &inv, n);
    let params = CholeskySymbolicParams {
        supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
        ..Default::default()
    };
    factorize_symbolic_cholesky(k_upper, Side::Upper, SymmetricOrdering::Custom(perm), params)
        .map_err(|e| Error::invalid("K", format!("symbolic factorisation of K: {e:?}")))
}

/// Factorises one block of an analysis from the values of its upper triangle, keeping
/// the supernodes from `keep_from` on: the kept values, the flops, and `K_b^-1` on the
/// block's contact DOFs. `Err(j)`: pivot `j` of the elimination is not positive.
fn factor_block(
    block: &Block,
    vals: &[f64],
    keep_from: usize,
) -> std::result::Result<(Vec<f64>, f64, Mat<f64>), usize> {
    let n = block.col_ptr.len() - 1;
    let m = block.contact.len();
    let ni = n - m;
    let k_upper = SparseColMatRef::new(
        SymbolicSparseColMatRef::new_unsorted_checked(n, n, &block.col_ptr, None, &block.rows),
        vals,
    );
    let SymbolicCholeskyRaw::Supernodal(sn) = block.symbolic.raw() else {
        unreachable!("supernodal factorisation forced")
    };
    let (ns, val_ptr) = (sn.n_supernodes(), sn.col_ptr_for_val());
    let inv = block.symbolic.perm().expect("an elimination order is always given").arrays().1;
    let (values, flops) = crate::multifrontal::factorize(sn, inv, k_upper, keep_from)?;
    // Trailing m x m block of L (contact DOFs, in `contact` order), from the kept
    // supernodes' blocks (column-major: the supernode's columns, then its pattern's rows).
    let mut lcc = Mat::<f64>::zeros(m, m);
    let (row_ptr, pattern_rows) = (sn.col_ptr_for_row_idx(), sn.row_idx());
    for s in keep_from..ns {
        let (start, end) = (sn.supernode_begin()[s], sn.supernode_end()[s]);
        if end <= ni {
            continue;
        }
        let rows: Vec<usize> =
            (start..end).chain(pattern_rows[row_ptr[s]..row_ptr[s + 1]].iter().copied()).collect();
        let block = &values[val_ptr[s] - val_ptr[keep_from]..val_ptr[s + 1] - val_ptr[keep_from]];
        for c in start.max(ni) - start..end - start {
            for (r, &row) in rows.iter().enumerate().skip(c) {
                lcc[(row - ni, start + c - ni)] = block[c * rows.len() + r];
            }
        }
    }
    // K_b^-1 on the contact DOFs = (L_cc L_cc^T)^-1 = L_cc^-T L_cc^-1.
    let mut linv = Mat::<f64>::zeros(m, m);
    faer::linalg::triangular_inverse::invert_lower_triangular(
        linv.as_mut(),
        lcc.as_ref(),
        Par::Seq,
    );
    for j in 0..m {
        for i in 0..j {
            linv[(i, j)] = 0.0;
        }
    }
    Ok((values, flops, linv.transpose() * &linv))
}

/// The values of each block of `k` (K_p's upper triangle, or a mirror block's) for a
/// reuse of `analysis`, refused unless `k` has its sparsity pattern, commutes with its
/// mirror and has its contact DOFs and pins.
fn reused_values(
    analysis: &Analysis,
    k: SparseColMatRef<'_, usize, f64>,
    pins: &[usize],
    contact: &[usize],
) -> Result<Vec<Vec<f64>>> {
    let keep = pinned_upper(pins, k.nrows());
    // A mirror's blocks hold K only if K commutes with it: probed beside the values.
    let (values, commutes) = rayon::join(
        || on_blocks(&analysis.blocks, |_, block| block.values(k, &keep)),
        || analysis.mirror.as_ref().is_none_or(|m| m.commutes_with(k)),
    );
    let differs = if values.iter().any(Option::is_none) {
        Some("sparsity pattern (the same entries stored in the same order)")
    } else if !commutes {
        Some("symmetry: it does not commute with the x-y mirror the analysis was made for (the body is not symmetric under swapping x and y)")
    } else if analysis.contact != contact {
        Some("contact DOFs")
    } else {
        (analysis.pins != pins).then_some("rigid-body modes' pinned DOFs")
    };
    match differs {
        Some(what) => Err(Error::invalid("K", format!("K's analysis cannot be reused: this K differs from the one it was made for in its {what}"))),
        None => Ok(values.into_iter().flatten().collect()),
    }
}

/// The first supernode kept of each block's factor: those holding contact columns (the
/// last ones), or all with `keep_factor`; refused when they cannot fit in memory.
fn kept_supernodes(analysis: &Analysis, keep_factor: bool) -> Result<Vec<usize>> {
    let mut kept = 0;
    let keep_from: Vec<usize> = analysis
        .blocks
        .iter()
        .map(|block| {
            let SymbolicCholeskyRaw::Supernodal(sn) = block.symbolic.raw() else {
                unreachable!("supernodal factorisation forced")
            };
            let (ns, ni) = (sn.n_supernodes(), block.col_ptr.len() - 1 - block.contact.len());
            let from = if keep_factor {
                0
            } else {
                (0..ns).find(|&s| sn.supernode_end()[s] > ni).unwrap_or(ns)
            };
            kept += sn.col_ptr_for_val()[ns] - sn.col_ptr_for_val()[from];
            from
        })
        .collect();
    crate::sizes::require(
        "K",
        &format!("the factor of K ({kept} non-zeros kept)"),
        crate::sizes::product("K", kept, 8)? as u64,
    )?;
    Ok(keep_from)
}

/// The blocks' factors gathered: their values, flops and non-zeros, and K^-1 on the
/// contact DOFs (the sum over the blocks of Q K_b^-1 Q^T there); a block that is not
/// positive definite is refused naming its pivot.
#[allow(clippy::type_complexity)] // one tuple of what the caller keeps, named at its let
fn gather_blocks(
    analysis: &Analysis,
    factored: Vec<std::result::Result<(Vec<f64>, f64, Mat<f64>), usize>>,
    contact: &[usize],
    n_pins: usize,
) -> Result<(Vec<Vec<f64>>, f64, usize, Mat<f64>)> {
    let mut factor_values = Vec::with_capacity(factored.len());
    let (mut flops, mut nnz_l) = (0.0, 0);
    let mut kinv_cc = Mat::<f64>::zeros(contact.len(), contact.len());
    for (b, (block, result)) in analysis.blocks.iter().zip(factored).enumerate() {
        let (values, block_flops, kinv) = result.map_err(|column| {
            let which = if block.basis.is_some() { [" of its symmetric block under the x-y mirror", " of its antisymmetric block under the x-y mirror"][b] } else { "" };
            Error::Singular {
                what: "K".into(),
                reason: format!("not positive definite (pivot {column} of the elimination{which} is not positive) once its {n_pins} given rigid-body mode(s) are pinned: the body has an unlisted rigid mode or a bad stiffness"),
            }
        })?;
        let terms = block.contact_terms(contact);
        for (s1, term1) in terms.iter().enumerate() {
            let Some((p1, c1)) = *term1 else { continue };
            for (s2, term2) in terms.iter().enumerate() {
                if let Some((p2, c2)) = *term2 {
                    kinv_cc[(s1, s2)] += c1 * c2 * kinv[(p1, p2)];
                }
            }
        }
        flops += block_flops;
        nnz_l += block.symbolic.len_val();
        factor_values.push(values);
    }
    Ok((factor_values, flops, nnz_l, kinv_cc))
}

/// `W = C K^-1 C^T` (Sect. 4.2) from K^-1 on the contact DOFs, with C's node blocks the
/// frames restricted to free components, and which rows of C are free: a frame
/// direction whose free part is below the normal-constraint tolerance lies along
/// constrained components, carries no unknown, and its row of C is zero.
fn compliance(
    node_dofs: &[[Option<usize>; 3]],
    slot: &[usize],
    frames: &[[[f64; 3]; 3]],
    kinv_cc: &Mat<f64>,
) -> (Mat<f64>, Vec<bool>) {
    let nc = node_dofs.len();
    let mut c_rows: Vec<Vec<(usize, f64)>> = (0..3 * nc)
        .map(|r| {
            let (i, a) = (r / 3, r % 3);
            (0..3)
                .filter_map(|x| node_dofs[i][x].map(|d| (slot[d], frames[i][a][x])))
                .filter(|(_, v)| *v != 0.0)
                .collect()
        })
        .collect();
    let free: Vec<bool> = c_rows
        .iter()
        .map(|r| r.iter().map(|(_, v)| v * v).sum::<f64>() > NORMAL_CONSTRAINT_TOLERANCE.powi(2))
        .collect();
    c_rows.iter_mut().zip(&free).filter(|(_, f)| !**f).for_each(|(r, _)| r.clear());
    let mut w = Mat::<f64>::zeros(3 * nc, 3 * nc);
    for (a, ra) in c_rows.iter().enumerate() {
        for (b, rb) in c_rows.iter().enumerate().skip(a) {
            let mut s = 0.0;
            for &(p, vp) in ra {
                for &(q, vq) in rb {
                    s += vp * kinv_cc[(p, q)] * vq;
                }
            }
            w[(a, b)] = s;
            w[(b, a)] = s;
        }
    }
    (w, free)
}

/// Peak memory (bytes) of condensing a box-mesh body of `n_free` DOFs onto `n_contact`
/// nodes, before anything is assembled: K (73 stored non-zeros per DOF, 16 bytes
/// each), its nested-dissection factor (24 n^(4/3) non-zeros, 0.73 times that in the two
/// blocks of an x-y mirror, `mirrored`; 8 bytes each, times the multifrontal
/// factorisation's working set: 2.1 whole and 1.8 in the mirror's blocks when the factor
/// is kept, `keep_factor`, 1.6 and 1.2 when only its contact DOFs' part is) and the dense
/// W (72 n_c^2). Fitted to the peak resident memory of `examples/bench_condensation.rs`
/// (the fit and its residuals: `docs/solver-measurements.md`).
pub fn memory_estimate(n_free: usize, n_contact: usize, keep_factor: bool, mirrored: bool) -> u64 {
    let n = n_free as f64;
    let (nnz_l, working) = match (mirrored, keep_factor) {
        (false, true) => (1.0, 2.1),
        (false, false) => (1.0, 1.6),
        (true, true) => (0.73, 1.8),
        (true, false) => (0.73, 1.2),
    };
    let bytes = 16.0 * 73.0 * n
        + working * 8.0 * nnz_l * 24.0 * n.powf(4.0 / 3.0)
        + 72.0 * (n_contact as f64).powi(2);
    bytes.min(u64::MAX as f64) as u64
}

/// `K` condensed onto contact nodes: the compliance `W` in the nodes' frames.
pub struct Condensation {
    /// DOFs of K.
    pub n_dofs: usize,
    /// Per contact node, the DOF of K of each global displacement component (x, y, z);
    /// `None` where the component is constrained to zero.
    pub node_dofs: Vec<[Option<usize>; 3]>,
    /// Per contact node, the rows n, t, o of `C` in global components: the caller's
    /// frame, its tangent basis turned where a constrained component lies in the tangent
    /// plane (`tangent_turns`). `W`, `G` and the load responses are in these frames.
    pub frames: Vec<[[f64; 3]; 3]>,
    /// Per contact node `(cos φ, sin φ)` of the turn of the caller's tangent basis:
    /// `t' = cos φ t + sin φ o`, `o' = -sin φ t + cos φ o` (`(1, 0)`: not turned).
    pub tangent_turns: Vec<[f64; 2]>,
    /// `W = C K^-1 C^T`, 3 n_c square, node-major with components (n, t, o) fastest.
    pub w: Mat<f64>,
    /// Whether row `3 i + a` of `C` is non-zero: a frame direction of a node lying in a
    /// constrained (e.g. symmetry) direction carries no unknown.
    pub free: Vec<bool>,
    pub factor: Factor,
    /// Rigid-body modes of `K` on its DOFs (empty for a definite `K`).
    pub rigid: Vec<Vec<f64>>,
    /// The pinned DOF of each rigid mode.
    pub pins: Vec<usize>,
    /// `G = C R`, 3 n_c x (number of rigid modes).
    pub g: Mat<f64>,
    pub stats: CondensationStats,
    /// The host's condensed stiffness, when it gave one (`of_condensed`).
    pub stiffness: Option<Mat<f64>>,
}

impl Condensation {
    /// Condenses the symmetric `K` (both triangles or the upper one stored) onto the
    /// given contact nodes. `order` is an elimination order of all DOFs (e.g. from the
    /// mesh's nested dissection); `None` orders by AMD. `rigid` lists `K`'s rigid-body
    /// modes (empty when `K` is positive definite); the contact surface must restrain each.
    pub fn new(
        k: SparseColMatRef<'_, usize, f64>,
        node_dofs: Vec<[Option<usize>; 3]>,
        frames: Vec<[[f64; 3]; 3]>,
        order: Option<&[usize]>,
        rigid: Vec<Vec<f64>>,
    ) -> Result<Self> {
        let analysis = Analysis::new(k.symbolic(), &node_dofs, order, &rigid)?;
        Self::with_analysis(&analysis, k, node_dofs, frames, rigid, true)
    }

    /// As `new`, for a `K` that differs from `like`'s only in its values: `like`'s
    /// elimination order and symbolic factorisation are reused (the C ABI's repeated
    /// creation for one mesh). Refused unless `k` is stored with `like`'s sparsity pattern
    /// (the same entries in the same order) and has the same contact DOFs and pins.
    pub fn new_like(
        like: &Condensation,
        k: SparseColMatRef<'_, usize, f64>,
        node_dofs: Vec<[Option<usize>; 3]>,
        frames: Vec<[[f64; 3]; 3]>,
        rigid: Vec<Vec<f64>>,
    ) -> Result<Self> {
        Self::with_analysis(&like.factor.analysis, k, node_dofs, frames, rigid, true)
    }

    /// As `new`, on the analysis of `k`'s pattern (`Analysis::new` for the same contact
    /// DOFs and rigid modes, or an earlier condensation's); `keep_factor`: whether the
    /// whole factor is kept for solves (as `new` does), or only for the contact surface:
    /// the blocks of the factor are then dropped as the factorisation goes, but for the
    /// contact DOFs' (`W` and `G` are the same to the bit), and `displacement` and
    /// `load_response` are refused; the factorisation's memory is then its working set,
    /// not the whole factor (`docs/solver-measurements.md`). Refused unless `k` is stored with the analysis's sparsity
    /// pattern (the same entries in the same order) and has its contact DOFs and pins.
    pub fn with_analysis(
        analysis: &Arc<Analysis>,
        k: SparseColMatRef<'_, usize, f64>,
        node_dofs: Vec<[Option<usize>; 3]>,
        frames: Vec<[[f64; 3]; 3]>,
        rigid: Vec<Vec<f64>>,
        keep_factor: bool,
    ) -> Result<Self> {
        let n = k.nrows();
        check_square(k.symbolic())?;
        if node_dofs.len() != frames.len() || node_dofs.is_empty() {
            return Err(Error::invalid(
                "frames",
                format!(
                    "{} contact nodes but {} frames (need >= 1 node)",
                    node_dofs.len(),
                    frames.len()
                ),
            ));
        }
        check_finite("values", k.val())?;
        let (slot, contact) = contact_slots(&node_dofs, n)?;
        let (frames, tangent_turns) = contact_frames(&node_dofs, frames)?;
        crate::sizes::require(
            "node_dofs",
            &format!("W of {} contact nodes", node_dofs.len()),
            crate::sizes::dense_bytes("W", 3 * node_dofs.len())?,
        )?;
        let m = contact.len();
        let pins = choose_pins(&rigid, &slot, n)?;
        let values = reused_values(analysis, k, &pins, &contact)?;
        let nnz_k = k.compute_nnz();
        let analysis = Arc::clone(analysis);
        let t1 = Instant::now();
        let keep_from = kept_supernodes(&analysis, keep_factor)?;
        let factored =
            on_blocks(&analysis.blocks, |b, block| factor_block(block, &values[b], keep_from[b]));
        drop(values);
        let (factor_values, flops, nnz_l, kinv_cc) =
            gather_blocks(&analysis, factored, &contact, pins.len())?;
        let t2 = Instant::now();
        let (w, free) = compliance(&node_dofs, &slot, &frames, &kinv_cc);
        let t3 = Instant::now();
        let stats = CondensationStats {
            n_dofs: n,
            n_contact_dofs: m,
            nnz_k,
            nnz_l,
            factor_flops: flops,
            seconds_ordering: analysis.seconds,
            seconds_factorization: (t2 - t1).as_secs_f64(),
            seconds_compliance: (t3 - t2).as_secs_f64(),
            mirrored: analysis.mirror.is_some(),
        };
        let mut cond = Condensation {
            n_dofs: n,
            node_dofs,
            frames,
            tangent_turns,
            w,
            free,
            factor: Factor { analysis, values: keep_factor.then_some(factor_values), nnz_l },
            rigid,
            pins,
            g: Mat::zeros(0, 0),
            stats,
            stiffness: None,
        };
        cond.set_rigid_response()?;
        Ok(cond)
    }

    /// `G = C R` (eq. 1's rigid-body modes seen by the contact rows), refused when a
    /// mode moves no contact node (`G^T G` singular: nothing restrains it).
    fn set_rigid_response(&mut self) -> Result<()> {
        self.g = Mat::zeros(3 * self.node_dofs.len(), self.rigid.len());
        for (j, r) in self.rigid.iter().enumerate() {
            for (row, v) in self.apply_c(r).into_iter().enumerate() {
                self.g[(row, j)] = if self.free[row] { v } else { 0.0 };
            }
        }
        let gtg = self.g.transpose() * &self.g;
        if !self.rigid.is_empty() && gtg.llt(Side::Lower).is_err() {
            return Err(Error::Singular {
                what: "G^T G".into(),
                reason: "a rigid-body mode of the body moves no contact node: nothing restrains it"
                    .into(),
            });
        }
        Ok(())
    }

    pub fn n_rigid(&self) -> usize {
        self.rigid.len()
    }

    pub fn n_nodes(&self) -> usize {
        self.node_dofs.len()
    }

    /// `C u`: the frame displacements (n, t, o) of every contact node (zero along
    /// directions without an unknown).
    pub fn apply_c(&self, u: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; 3 * self.n_nodes()];
        for (i, dofs) in self.node_dofs.iter().enumerate() {
            for a in 0..3 {
                if self.free[3 * i + a] {
                    out[3 * i + a] =
                        (0..3).filter_map(|x| dofs[x].map(|d| self.frames[i][a][x] * u[d])).sum();
                }
            }
        }
        out
    }

    /// `C^T P`: nodal forces on K's DOFs of contact forces given in the frames.
    pub fn apply_ct(&self, p: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.n_dofs];
        for (i, dofs) in self.node_dofs.iter().enumerate() {
            for x in 0..3 {
                if let Some(d) = dofs[x] {
                    out[d] += (0..3).map(|a| self.frames[i][a][x] * p[3 * i + a]).sum::<f64>();
                }
            }
        }
        out
    }

    /// `C K_p^-1 F` and `R^T F`: what the external load `F` alone does at the surface.
    pub fn load_response(&self, f: &[f64]) -> Result<LoadResponse> {
        let u = self.apply_c(&self.displacement(f, None, &[])?);
        let balance =
            self.rigid.iter().map(|r| r.iter().zip(f).map(|(a, b)| a * b).sum()).collect();
        Ok(LoadResponse { u, balance })
    }

    /// Full displacement `u = K_p^-1 (F - C^T P) + R α` (eq. 1); `P` in the frames, 3 per
    /// node; `alpha` the rigid-mode amplitudes (empty when `K` is definite or for the
    /// pinned part alone).
    pub fn displacement(&self, f: &[f64], p: Option<&[f64]>, alpha: &[f64]) -> Result<Vec<f64>> {
        if f.len() != self.n_dofs {
            return Err(Error::invalid(
                "F",
                format!("load vector F has length {}, K has {} DOFs", f.len(), self.n_dofs),
            ));
        }
        check_finite("F", f)?;
        let mut rhs = Mat::from_fn(self.n_dofs, 1, |i, _| f[i]);
        if let Some(p) = p {
            if p.len() != 3 * self.n_nodes() {
                return Err(Error::invalid(
                    "P",
                    format!(
                        "contact forces P have length {}, expected {}",
                        p.len(),
                        3 * self.n_nodes()
                    ),
                ));
            }
            for (i, v) in self.apply_ct(p).into_iter().enumerate() {
                rhs[(i, 0)] -= v;
            }
        }
        if !alpha.is_empty() && alpha.len() != self.n_rigid() {
            return Err(Error::invalid(
                "alpha",
                format!("{} rigid-mode amplitudes for {} rigid modes", alpha.len(), self.n_rigid()),
            ));
        }
        self.pins.iter().for_each(|&d| rhs[(d, 0)] = 0.0);
        self.factor.solve_in_place(rhs.as_mut())?;
        let mut u: Vec<f64> = (0..self.n_dofs).map(|i| rhs[(i, 0)]).collect();
        for (a, r) in alpha.iter().zip(&self.rigid) {
            u.iter_mut().zip(r).for_each(|(x, y)| *x += a * y);
        }
        Ok(u)
    }
}

/// What a host's condensed matrix on its retained DOFs is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Condensed {
    /// The condensed stiffness (Schur complement of K on the retained DOFs), N/m.
    Stiffness,
    /// Its inverse, the compliance, m/N.
    Compliance,
}

impl Condensation {
    /// The condensation of a host that condensed its body itself (a superelement): the
    /// dense symmetric `matrix` on its `m` retained DOFs, of which `node_dofs` names the
    /// contact nodes' components (others are condensed out here too). It is a `K` of its
    /// own: `W = C S^-1 C^T` as for any K, and a load pattern given as the retained DOFs'
    /// displacements `u_p` acts as the force `S u_p` (`load_response_of_displacement`).
    pub fn of_condensed(
        matrix: faer::MatRef<'_, f64>,
        kind: Condensed,
        node_dofs: Vec<[Option<usize>; 3]>,
        frames: Vec<[[f64; 3]; 3]>,
    ) -> Result<Self> {
        let m = matrix.nrows();
        if matrix.ncols() != m || m == 0 {
            return Err(Error::invalid(
                "condensed",
                format!(
                    "the condensed matrix must be square and non-empty, got {m} x {}",
                    matrix.ncols()
                ),
            ));
        }
        let scale = (0..m).map(|i| matrix[(i, i)].abs()).fold(0.0, f64::max);
        let mut worst = (0.0, 0, 0);
        for j in 0..m {
            for i in 0..m {
                let v = matrix[(i, j)];
                if !v.is_finite() {
                    return Err(Error::NonFinite { key: format!("condensed[{i}][{j}]"), value: v });
                }
                let d = (v - matrix[(j, i)]).abs();
                if d > worst.0 {
                    worst = (d, i, j);
                }
            }
        }
        if worst.0 > 1e-9 * scale {
            let (d, i, j) = worst;
            return Err(Error::invalid("condensed", format!("the condensed matrix is not symmetric: [{i}][{j}] and [{j}][{i}] differ by {d:e} (largest diagonal {scale:e})")));
        }
        let sym = Mat::<f64>::from_fn(m, m, |i, j| 0.5 * (matrix[(i, j)] + matrix[(j, i)]));
        // A stiffness is factorised (and a not positive definite one refused) by the
        // condensation itself; a compliance is inverted first.
        let stiffness = match kind {
            Condensed::Stiffness => sym,
            Condensed::Compliance => {
                let llt = sym.llt(Side::Lower).map_err(|e| Error::Singular {
                    what: "the condensed compliance".into(),
                    reason: format!("not positive definite ({e:?})"),
                })?;
                faer::linalg::solvers::DenseSolveCore::inverse(&llt)
            }
        };
        let triplets: Vec<Triplet<usize, usize, f64>> = (0..m)
            .flat_map(|j| (0..m).map(move |i| (i, j)))
            .map(|(i, j)| Triplet::new(i, j, stiffness[(i, j)]))
            .collect();
        let k = SparseColMat::try_new_from_triplets(m, m, &triplets)
            .map_err(|e| Error::invalid("condensed", format!("condensed matrix: {e:?}")))?;
        let mut c = Condensation::new(k.as_ref(), node_dofs, frames, None, vec![])
            .map_err(|e| e.context("condensed"))?;
        c.stiffness = Some(stiffness);
        Ok(c)
    }

    /// The response to a load pattern given as the displacements `u` of the retained
    /// DOFs of a condensed host's matrix (`of_condensed`): the force `S u`.
    pub fn load_response_of_displacement(&self, u: &[f64]) -> Result<LoadResponse> {
        let Some(s) = &self.stiffness else {
            return Err(Error::invalid("patterns", "load patterns as displacements need a condensed matrix (`fretting_create_condensed`); give this body forces"));
        };
        if u.len() != s.nrows() {
            return Err(Error::invalid(
                "patterns",
                format!(
                    "a load pattern of {} displacements for {} retained DOFs",
                    u.len(),
                    s.nrows()
                ),
            ));
        }
        check_finite("u", u)?;
        let f: Vec<f64> =
            (0..s.nrows()).map(|i| (0..s.ncols()).map(|j| s[(i, j)] * u[j]).sum()).collect();
        self.load_response(&f)
    }
}

/// A constrained global component of a contact node may lie in the node's tangent
/// plane (a symmetry plane through the normal) but not along its normal within this
/// cosine: the contact force would then not be unique (the support takes any part of it).
pub const NORMAL_CONSTRAINT_TOLERANCE: f64 = 1e-6;

/// A node's frame: rows n, t, o.
type Frame = [[f64; 3]; 3];

/// Checks the frames (finite, orthonormal; left- or right-handed) and the constrained
/// components against them, and turns the tangent basis of every node with one
/// constrained component in its tangent plane so that a frame axis lies along it: that
/// axis then has a zero row in `C` and carries no unknown, exactly like the symmetry
/// directions of an axis-aligned frame (`docs/method.md`). Without the turn the node's
/// three frame rows act on two free components: `W` is singular on the node, the stick
/// Jacobian too, and the contact force is not determined.
fn contact_frames(
    node_dofs: &[[Option<usize>; 3]],
    frames: Vec<Frame>,
) -> Result<(Vec<Frame>, Vec<[f64; 2]>)> {
    let mut out = Vec::with_capacity(frames.len());
    let mut turns = Vec::with_capacity(frames.len());
    for (i, f) in frames.into_iter().enumerate() {
        check_finite(&format!("frames[{i}]"), f.as_flattened())?;
        for a in 0..3 {
            for b in 0..3 {
                let dot: f64 = (0..3).map(|c| f[a][c] * f[b][c]).sum();
                if (dot - (a == b) as u8 as f64).abs() > 1e-9 {
                    return Err(Error::invalid(
                        format!("frames[{i}]"),
                        format!(
                            "frame of contact node {i} is not orthonormal (rows {a}.{b} = {dot})"
                        ),
                    ));
                }
            }
        }
        let constrained: Vec<usize> = (0..3).filter(|&x| node_dofs[i][x].is_none()).collect();
        if constrained.len() == 3 {
            return Err(Error::invalid(format!("node_dofs[{i}]"), format!("contact node {i} has all three components constrained: it cannot move towards the foundation")));
        }
        for &x in &constrained {
            if f[0][x].abs() > NORMAL_CONSTRAINT_TOLERANCE {
                return Err(Error::invalid(format!("frames[{i}]"), format!(
                    "contact node {i}: its normal n = ({:.6}, {:.6}, {:.6}) has the component {:.3e} along the constrained global direction {} (node_dofs[{i}][{x}] is constrained), so the support would take an undetermined part of the contact force; a constrained component must lie in the node's tangent plane (a symmetry plane containing n)",
                    f[0][0], f[0][1], f[0][2], f[0][x], ["x", "y", "z"][x]
                )));
            }
        }
        // One constrained direction e in the tangent plane: turn (t, o) so that the
        // nearer of the two lies along e (no turn when one already does).
        let (c, s) = match constrained[..] {
            [x] => {
                let (ct, co) = (f[1][x], f[2][x]);
                let phi = if ct.abs() >= co.abs() { (co / ct).atan() } else { -(ct / co).atan() };
                if phi == 0.0 {
                    (1.0, 0.0)
                } else {
                    (phi.cos(), phi.sin())
                }
            }
            _ => (1.0, 0.0),
        };
        let turned = [
            f[0],
            std::array::from_fn(|k| c * f[1][k] + s * f[2][k]),
            std::array::from_fn(|k| -s * f[1][k] + c * f[2][k]),
        ];
        out.push(turned);
        turns.push([c, s]);
    }
    Ok((out, turns))
}

/// One non-contact DOF per rigid mode, chosen by pivoting so that the pinned values
/// `R[pins, :]` form a non-singular matrix (then `K_p` is definite).
fn choose_pins(rigid: &[Vec<f64>], slot: &[usize], n: usize) -> Result<Vec<usize>> {
    let mut res: Vec<Vec<f64>> = rigid.to_vec();
    let mut pins = Vec::with_capacity(rigid.len());
    for j in 0..res.len() {
        if res[j].len() != n {
            return Err(Error::invalid(
                format!("rigid_modes[{j}]"),
                format!("rigid mode {j} has length {}, K has {n} DOFs", res[j].len()),
            ));
        }
        check_finite(&format!("rigid_modes[{j}]"), &res[j])?;
        let (d, v) = (0..n)
            .filter(|&d| slot[d] == usize::MAX)
            .map(|d| (d, res[j][d]))
            .fold((usize::MAX, 0.0f64), |b, c| if c.1.abs() > b.1.abs() { c } else { b });
        let scale = res[j].iter().fold(0.0f64, |a, x| a.max(x.abs()));
        if d == usize::MAX || v.abs() <= 1e-9 * scale {
            return Err(Error::invalid(
                format!("rigid_modes[{j}]"),
                format!("rigid mode {j} is zero or a combination of the others"),
            ));
        }
        for k in j + 1..res.len() {
            let f = res[k][d] / v;
            let (head, tail) = res.split_at_mut(k);
            tail[0].iter_mut().zip(&head[j]).for_each(|(x, y)| *x -= f * y);
        }
        pins.push(d);
    }
    Ok(pins)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::{Body, Material, Support};
    use crate::mesh::{geometric, BoxMesh, Face};
    use crate::surface::{ContactSurface, Profile};

    fn small_problem() -> (Body, ContactSurface, SparseColMat<usize, f64>) {
        let mesh = BoxMesh::new(
            vec![0.0, 0.1, 0.2, 0.5],
            vec![0.0, 0.1, 0.2, 0.6],
            geometric(-0.6, 0.0, 4, 0.3).unwrap(),
        )
        .unwrap();
        let body = Body::new(
            mesh.clone(),
            Material::new(210e9, 0.3).unwrap(),
            vec![
                Support::Fixed(Face::ZMin),
                Support::Symmetry(Face::XMin),
                Support::Symmetry(Face::YMin),
            ],
        )
        .unwrap();
        let surf =
            ContactSurface::on_face(&mesh, Face::ZMax, [[0.0, 0.2], [0.0, 0.2]], Profile::Flat)
                .unwrap();
        let k = body.stiffness().unwrap();
        (body, surf, k)
    }

    fn condense(body: &Body, surf: &ContactSurface, k: &SparseColMat<usize, f64>) -> Condensation {
        let dofs = surf.nodes.iter().map(|&n| body.node_dofs(n)).collect();
        Condensation::new(k.as_ref(), dofs, surf.frames.clone(), None, vec![]).unwrap()
    }

    #[test]
    fn a_hosts_condensed_stiffness_or_compliance_gives_the_same_surface() {
        use faer::prelude::*;
        let (body, surf, k) = small_problem();
        let cond = condense(&body, &surf, &k);
        // The host's superelement: the Schur complement of K on the contact DOFs (rows in
        // the order of the contact nodes' free components), computed densely.
        let dofs: Vec<[Option<usize>; 3]> = surf.nodes.iter().map(|&n| body.node_dofs(n)).collect();
        let retained: Vec<usize> = dofs.iter().flatten().flatten().copied().collect();
        let m = retained.len();
        let kd = k.to_dense();
        let inv = kd.partial_piv_lu().solve(Mat::<f64>::identity(kd.nrows(), kd.nrows()));
        let compliance = Mat::<f64>::from_fn(m, m, |i, j| inv[(retained[i], retained[j])]);
        let schur = compliance.partial_piv_lu().solve(Mat::<f64>::identity(m, m));
        let mut row = 0;
        let rows: Vec<[Option<usize>; 3]> = dofs
            .iter()
            .map(|d| {
                d.map(|x| {
                    x.map(|_| {
                        row += 1;
                        row - 1
                    })
                })
            })
            .collect();
        let f: Vec<f64> = (0..k.nrows()).map(|d| if d % 5 == 0 { 1e4 } else { 0.0 }).collect();
        let u_ext = cond.displacement(&f, None, &[]).unwrap();
        let u_p: Vec<f64> = retained.iter().map(|&d| u_ext[d]).collect();
        for (kind, mat) in [(Condensed::Stiffness, &schur), (Condensed::Compliance, &compliance)] {
            let c =
                Condensation::of_condensed(mat.as_ref(), kind, rows.clone(), surf.frames.clone())
                    .unwrap();
            let scale = cond.w[(0, 0)].abs().max(cond.w[(2, 2)].abs());
            for i in 0..cond.w.nrows() {
                for j in 0..cond.w.ncols() {
                    assert!(
                        (c.w[(i, j)] - cond.w[(i, j)]).abs() <= 1e-9 * scale,
                        "{kind:?} W[{i}][{j}]: {} vs {}",
                        c.w[(i, j)],
                        cond.w[(i, j)]
                    );
                }
            }
            let (a, b) =
                (cond.load_response(&f).unwrap(), c.load_response_of_displacement(&u_p).unwrap());
            let big = a.u.iter().fold(0.0f64, |x, y| x.max(y.abs()));
            assert!(
                a.u.iter().zip(&b.u).all(|(x, y)| (x - y).abs() <= 1e-9 * big),
                "{kind:?}: load response"
            );
        }
        // Refusals: not symmetric, NaN, indefinite, and a pattern of the wrong size.
        let mut bad = schur.clone();
        bad[(0, 1)] *= 1.001;
        let e = Condensation::of_condensed(
            bad.as_ref(),
            Condensed::Stiffness,
            rows.clone(),
            surf.frames.clone(),
        )
        .err()
        .unwrap();
        assert!(
            e.to_string().contains("not symmetric: [0][1]")
                || e.to_string().contains("not symmetric: [1][0]"),
            "{e}"
        );
        bad = schur.clone();
        bad[(2, 2)] = f64::NAN;
        let e = Condensation::of_condensed(
            bad.as_ref(),
            Condensed::Stiffness,
            rows.clone(),
            surf.frames.clone(),
        )
        .err()
        .unwrap();
        assert_eq!(e.key(), Some("condensed[2][2]"), "{e}");
        let neg = Mat::<f64>::from_fn(m, m, |i, j| -schur[(i, j)]);
        let e = Condensation::of_condensed(
            neg.as_ref(),
            Condensed::Compliance,
            rows.clone(),
            surf.frames.clone(),
        )
        .err()
        .unwrap();
        assert!(
            matches!(&e, Error::Singular { what, .. } if what == "the condensed compliance"),
            "{e}"
        );
        let c = Condensation::of_condensed(
            schur.as_ref(),
            Condensed::Stiffness,
            rows,
            surf.frames.clone(),
        )
        .unwrap();
        assert!(c
            .load_response_of_displacement(&u_p[1..])
            .unwrap_err()
            .to_string()
            .contains("displacements for"));
        assert!(cond
            .load_response_of_displacement(&u_p)
            .unwrap_err()
            .to_string()
            .contains("need a condensed matrix"));
    }

    #[test]
    fn compliance_matches_dense_inverse() {
        use faer::prelude::*;
        let (body, surf, k) = small_problem();
        let cond = condense(&body, &surf, &k);
        let n = body.n_free;
        let kd = k.to_dense();
        let inv = kd.partial_piv_lu().solve(Mat::<f64>::identity(n, n));
        let nc = surf.len();
        let mut c = Mat::<f64>::zeros(3 * nc, n);
        for i in 0..nc {
            for (x, d) in body.node_dofs(surf.nodes[i]).iter().enumerate() {
                if let Some(d) = d {
                    for a in 0..3 {
                        c[(3 * i + a, *d)] = surf.frames[i][a][x];
                    }
                }
            }
        }
        let wd = &c * &inv * c.transpose();
        let scale = (0..3 * nc).map(|i| wd[(i, i)]).fold(0.0, f64::max);
        let mut err: f64 = 0.0;
        for i in 0..3 * nc {
            for j in 0..3 * nc {
                err = err.max((cond.w[(i, j)] - wd[(i, j)]).abs());
                assert_eq!(cond.w[(i, j)], cond.w[(j, i)], "W symmetric");
            }
        }
        assert!(err <= 1e-10 * scale, "W error {err} vs scale {scale}");
        // Symmetry-plane directions carry no unknown: node 0 sits on x = 0 and y = 0.
        assert_eq!(&cond.free[0..3], &[true, false, false]);
        assert_eq!(&cond.free[3..6], &[true, true, false]);
        // W restricted to the free components is positive definite.
        let idx: Vec<usize> = (0..3 * nc).filter(|&r| cond.free[r]).collect();
        let wf = Mat::<f64>::from_fn(idx.len(), idx.len(), |i, j| cond.w[(idx[i], idx[j])]);
        assert!(wf.llt(Side::Lower).is_ok(), "W positive definite on the free components");
    }

    #[test]
    fn nested_dissection_and_amd_give_the_same_compliance() {
        let (body, surf, k) = small_problem();
        let amd = condense(&body, &surf, &k);
        let order =
            crate::ordering::nested_dissection(k.symbolic(), &body.dof_positions()).unwrap();
        let dofs = surf.nodes.iter().map(|&n| body.node_dofs(n)).collect();
        let nd =
            Condensation::new(k.as_ref(), dofs, surf.frames.clone(), Some(&order), vec![]).unwrap();
        let scale = amd.w[(0, 0)];
        for i in 0..amd.w.nrows() {
            for j in 0..amd.w.ncols() {
                assert!((amd.w[(i, j)] - nd.w[(i, j)]).abs() <= 1e-12 * scale);
            }
        }
    }

    #[test]
    fn recovery_satisfies_equilibrium() {
        let (body, surf, k) = small_problem();
        let cond = condense(&body, &surf, &k);
        let f = body.traction_load(Face::ZMax, None, [1e6, -2e6, -5e6]).unwrap();
        let p: Vec<f64> = (0..3 * surf.len())
            .map(|r| if cond.free[r] { 1e3 * ((r * 7 % 11) as f64 - 5.0) } else { 0.0 })
            .collect();
        let u = cond.displacement(&f, Some(&p), &[]).unwrap();
        // K u = F - C^T P
        let ctp = cond.apply_ct(&p);
        let mut ku = vec![0.0; body.n_free];
        for j in 0..body.n_free {
            for (i, v) in k.row_idx_of_col(j).zip(k.val_of_col(j)) {
                ku[i] += v * u[j];
            }
        }
        let scale = f.iter().chain(ctp.iter()).fold(0.0f64, |a, v| a.max(v.abs()));
        for i in 0..body.n_free {
            assert!((ku[i] - f[i] + ctp[i]).abs() <= 1e-9 * scale, "row {i}");
        }
        // and C u = C K^-1 F - W P
        let uf = cond.load_response(&f).unwrap().u;
        let cu = cond.apply_c(&u);
        for r in 0..3 * surf.len() {
            let wp: f64 = (0..3 * surf.len()).map(|c| cond.w[(r, c)] * p[c]).sum();
            assert!(
                (cu[r] - (uf[r] - wp)).abs()
                    <= 1e-10 * uf.iter().fold(0.0f64, |a, v| a.max(v.abs()))
            );
        }
    }

    /// Another material on the same mesh: `new_like` shares the first condensation's
    /// analysis and gives the bits of a condensation from scratch; another pattern or
    /// other contact DOFs are refused by name.
    #[test]
    fn a_condensation_like_another_reuses_its_analysis() {
        let (body, surf, k) = small_problem();
        let dofs: Vec<_> = surf.nodes.iter().map(|&n| body.node_dofs(n)).collect();
        let first = condense(&body, &surf, &k);
        let soft =
            Body::new(body.mesh.clone(), Material::new(70e9, 0.33).unwrap(), body.supports.clone())
                .unwrap();
        let k2 = soft.stiffness().unwrap();
        let like =
            Condensation::new_like(&first, k2.as_ref(), dofs.clone(), surf.frames.clone(), vec![])
                .unwrap();
        let fresh = Condensation::new(k2.as_ref(), dofs.clone(), surf.frames.clone(), None, vec![])
            .unwrap();
        assert!(Arc::ptr_eq(&like.factor.analysis, &first.factor.analysis));
        assert!(!Arc::ptr_eq(&fresh.factor.analysis, &first.factor.analysis));
        assert_eq!(like.factor.values, fresh.factor.values);
        assert_eq!(like.w, fresh.w);
        assert!(
            like.w[(0, 0)] > 2.5 * first.w[(0, 0)],
            "the softer body's compliance: {} against {}",
            like.w[(0, 0)],
            first.w[(0, 0)]
        );
        // Another mesh: another pattern.
        let (other, other_surf, k3) = {
            let mesh = BoxMesh::new(
                vec![0.0, 0.1, 0.2, 0.5],
                vec![0.0, 0.1, 0.2, 0.6],
                geometric(-0.6, 0.0, 5, 0.3).unwrap(),
            )
            .unwrap();
            let b = Body::new(mesh.clone(), Material::steel(), body.supports.clone()).unwrap();
            let s =
                ContactSurface::on_face(&mesh, Face::ZMax, [[0.0, 0.2], [0.0, 0.2]], Profile::Flat)
                    .unwrap();
            let k = b.stiffness().unwrap();
            (b, s, k)
        };
        let other_dofs = other_surf.nodes.iter().map(|&n| other.node_dofs(n)).collect();
        let e = Condensation::new_like(
            &first,
            k3.as_ref(),
            other_dofs,
            other_surf.frames.clone(),
            vec![],
        )
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains("cannot be reused") && e.contains("sparsity pattern"), "{e}");
        // The same K, its contact nodes in another order.
        let (mut turned, mut frames) = (dofs.clone(), surf.frames.clone());
        turned.swap(0, 1);
        frames.swap(0, 1);
        let e = Condensation::new_like(&first, k.as_ref(), turned, frames, vec![])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("contact DOFs"), "{e}");
    }

    #[test]
    fn semi_definite_body_is_condensed_with_its_rigid_mode() {
        // The paper's block: symmetry planes only, contact on the bottom face.
        let mesh =
            BoxMesh::new(vec![0.0, 0.02, 0.05], vec![0.0, 0.03, 0.05], vec![0.0, 0.01, 0.03, 0.05])
                .unwrap();
        let body = Body::new(
            mesh.clone(),
            Material::steel(),
            vec![Support::Symmetry(Face::XMin), Support::Symmetry(Face::YMin)],
        )
        .unwrap();
        let surf =
            ContactSurface::on_face(&mesh, Face::ZMin, [[0.0, 0.05], [0.0, 0.05]], Profile::Flat)
                .unwrap();
        let k = body.stiffness().unwrap();
        let dofs = surf.nodes.iter().map(|&n| body.node_dofs(n)).collect();
        let cond =
            Condensation::new(k.as_ref(), dofs, surf.frames.clone(), None, body.rigid_modes())
                .unwrap();
        assert_eq!(cond.n_rigid(), 1);
        let f = body.traction_load(Face::ZMax, None, [0.0, 0.0, -1e8]).unwrap();
        let resp = cond.load_response(&f).unwrap();
        // Balanced contact forces: any normal distribution scaled to G^T P = R^T F.
        let nc = surf.len();
        let mut p: Vec<f64> = (0..3 * nc)
            .map(|r| {
                if cond.free[r] {
                    ((r * 5 % 7) as f64 + 1.0) * if r % 3 == 0 { 1.0 } else { 0.1 }
                } else {
                    0.0
                }
            })
            .collect();
        let gtp: f64 = (0..3 * nc).map(|r| cond.g[(r, 0)] * p[r]).sum();
        p.iter_mut().for_each(|x| *x *= resp.balance[0] / gtp);
        let alpha = [3e-4];
        let u = cond.displacement(&f, Some(&p), &alpha).unwrap();
        let ctp = cond.apply_ct(&p);
        let mut ku = vec![0.0; body.n_free];
        for j in 0..body.n_free {
            for (i, v) in k.row_idx_of_col(j).zip(k.val_of_col(j)) {
                ku[i] += v * u[j];
            }
        }
        let scale = f.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for i in 0..body.n_free {
            assert!(
                (ku[i] - f[i] + ctp[i]).abs() <= 1e-9 * scale,
                "equilibrium row {i}: {}",
                ku[i] - f[i] + ctp[i]
            );
        }
        let cu = cond.apply_c(&u);
        let umax = cu.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for r in 0..3 * nc {
            let wp: f64 = (0..3 * nc).map(|c| cond.w[(r, c)] * p[c]).sum();
            assert!(
                (cu[r] - (resp.u[r] - wp + cond.g[(r, 0)] * alpha[0])).abs() <= 1e-10 * umax,
                "row {r}"
            );
        }
        // Without the factor: the same W and G to the bit, and solves refused.
        let dofs: Vec<_> = surf.nodes.iter().map(|&n| body.node_dofs(n)).collect();
        let analysis = Analysis::new(k.symbolic(), &dofs, None, &body.rigid_modes()).unwrap();
        let surface = Condensation::with_analysis(
            &analysis,
            k.as_ref(),
            dofs,
            surf.frames.clone(),
            body.rigid_modes(),
            false,
        )
        .unwrap();
        assert!(
            surface.w == cond.w
                && surface.g == cond.g
                && cond.factor.is_kept()
                && !surface.factor.is_kept()
        );
        for e in [
            surface.load_response(&f).unwrap_err(),
            surface.displacement(&f, Some(&p), &alpha).unwrap_err(),
        ] {
            assert!(e.to_string().contains("without keeping the factorisation of K"), "{e}");
        }
    }

    /// A node with its global x constrained and a frame rotated about all axes, x in its
    /// tangent plane: the tangent basis is turned so that one axis lies along x, which
    /// then carries no unknown, and W is positive definite on the other two; with x
    /// tilted out of the tangent plane the model is refused; a DOF given twice too.
    #[test]
    fn constrained_components_in_rotated_frames() {
        let (body, surf, k) = small_problem();
        let mut dofs: Vec<_> = surf.nodes.iter().map(|&n| body.node_dofs(n)).collect();
        let i = 5; // an interior node of the patch: all components free in the body
        assert!(dofs[i].iter().all(|d| d.is_some()));
        dofs[i][0] = None;
        let mut frames = surf.frames.clone();
        let (n, t) = ([0.0, 0.6, 0.8], [0.6, 0.64, -0.48]);
        let o = [n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0]];
        frames[i] = [n, t, o];
        let c = Condensation::new(k.as_ref(), dofs.clone(), frames.clone(), None, vec![]).unwrap();
        let [cs, sn] = c.tangent_turns[i];
        assert!((cs * cs + sn * sn - 1.0).abs() < 1e-15 && sn != 0.0);
        // x lies along the turned o (|o_x| = 0.8 > |t_x| = 0.6): o is not free, t is.
        assert_eq!(&c.free[3 * i..3 * i + 3], &[true, true, false]);
        assert!((c.frames[i][2][0].abs() - 1.0).abs() < 1e-12 && c.frames[i][1][0].abs() < 1e-12);
        let idx: Vec<usize> = (0..c.w.nrows()).filter(|&r| c.free[r]).collect();
        let wf = Mat::<f64>::from_fn(idx.len(), idx.len(), |a, b| c.w[(idx[a], idx[b])]);
        assert!(wf.llt(Side::Lower).is_ok());
        let mut tilted = frames.clone();
        let n = [0.1, 0.6, (1.0f64 - 0.37).sqrt()];
        let t = [n[2], 0.0, -n[0]];
        let tn = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
        let t = t.map(|x| x / tn);
        let o = [n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0]];
        tilted[i] = [n, t, o];
        let e = Condensation::new(k.as_ref(), dofs.clone(), tilted, None, vec![])
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("contact node 5") && e.contains("constrained global direction x"),
            "{e}"
        );
        let mut twice = dofs.clone();
        twice[2][1] = twice[3][1];
        let e =
            Condensation::new(k.as_ref(), twice, frames, None, vec![]).err().unwrap().to_string();
        assert!(
            e.contains("given twice")
                && e.contains("contact node 3")
                && e.contains("contact node 2"),
            "{e}"
        );
    }

    /// Over random x-y symmetric bodies (graded axes, supports that swap, a contact patch
    /// that need not be symmetric, the factor kept or not): the mirror's two blocks give
    /// the W of the whole K to 1e-11 of its largest entry, and the same displacements for
    /// a random load to 1e-11 of the largest (two eliminations in different orders differ
    /// by round-off times K's condition number, up to about 1e4 on these small graded
    /// meshes: seen 2e-13), and refuse
    /// solves without the factor; a K that is not symmetric, or of another pattern, is
    /// refused by name. A failing case prints its seed.
    #[test]
    fn a_mirrors_two_blocks_give_the_whole_ks_surface_and_solves() {
        use crate::laws::tests::Lcg;
        for seed in 0..24u64 {
            let mut rng = Lcg(seed * 7919 + 5);
            let mut axis = vec![0.0];
            for _ in 0..2 + seed as usize % 3 {
                let last = *axis.last().unwrap();
                axis.push(last + 0.05 * (1.5 + rng.next()));
            }
            let depth = geometric(-0.5, 0.0, 2 + seed as usize % 3, 0.05 + 0.03 * rng.next().abs())
                .unwrap();
            let mesh = BoxMesh::new(axis.clone(), axis.clone(), depth).unwrap();
            let supports = match seed % 3 {
                0 => vec![
                    Support::Fixed(Face::ZMin),
                    Support::Symmetry(Face::XMin),
                    Support::Symmetry(Face::YMin),
                ],
                1 => vec![Support::Fixed(Face::ZMin)],
                _ => vec![
                    Support::Fixed(Face::ZMin),
                    Support::Fixed(Face::XMax),
                    Support::Fixed(Face::YMax),
                ],
            };
            let body = Body::new(
                mesh.clone(),
                Material::new(100e9 + 1e11 * rng.next().abs(), 0.2 + 0.1 * rng.next().abs())
                    .unwrap(),
                supports,
            )
            .unwrap();
            let mirror = body
                .mirror()
                .unwrap_or_else(|| panic!("seed {seed}: a symmetric body has its mirror"));
            // Short of the far edges (held fixed in some cases).
            let mut node_line = || {
                axis[1 + (rng.next().abs() * (axis.len() - 2) as f64) as usize % (axis.len() - 2)]
            };
            let (a, b) = (node_line(), node_line());
            let surf =
                ContactSurface::on_face(&mesh, Face::ZMax, [[0.0, a], [0.0, b]], Profile::Flat)
                    .unwrap();
            let k = body.stiffness().unwrap();
            let dofs: Vec<_> = surf.nodes.iter().map(|&n| body.node_dofs(n)).collect();
            let whole =
                Condensation::new(k.as_ref(), dofs.clone(), surf.frames.clone(), None, vec![])
                    .unwrap();
            let keep = seed % 2 == 0;
            let analysis = Analysis::mirrored(k.symbolic(), &dofs, &mirror).unwrap();
            let halves = Condensation::with_analysis(
                &analysis,
                k.as_ref(),
                dofs.clone(),
                surf.frames.clone(),
                vec![],
                keep,
            )
            .unwrap();
            let scale = whole
                .w
                .col_iter()
                .flat_map(|c| c.iter().copied())
                .fold(0.0f64, |x, y| x.max(y.abs()));
            for i in 0..whole.w.nrows() {
                for j in 0..whole.w.ncols() {
                    assert!(
                        (whole.w[(i, j)] - halves.w[(i, j)]).abs() <= 1e-11 * scale,
                        "seed {seed}: W[{i}][{j}] {} vs {}",
                        halves.w[(i, j)],
                        whole.w[(i, j)]
                    );
                }
            }
            assert_eq!(whole.free, halves.free, "seed {seed}");
            assert!(
                halves.stats.factor_flops < whole.stats.factor_flops || body.n_free < 200,
                "seed {seed}: {} flops against {}",
                halves.stats.factor_flops,
                whole.stats.factor_flops
            );
            let f: Vec<f64> = (0..body.n_free).map(|_| 1e5 * rng.next()).collect();
            if keep {
                let (u, v) = (
                    whole.displacement(&f, None, &[]).unwrap(),
                    halves.displacement(&f, None, &[]).unwrap(),
                );
                let big = u.iter().fold(0.0f64, |x, y| x.max(y.abs()));
                assert!(
                    u.iter().zip(&v).all(|(x, y)| (x - y).abs() <= 1e-11 * big),
                    "seed {seed}: displacements"
                );
            } else {
                assert!(
                    halves
                        .load_response(&f)
                        .unwrap_err()
                        .to_string()
                        .contains("without keeping the factorisation"),
                    "seed {seed}"
                );
            }
            // A stiffer half: no longer symmetric.
            let mut skew = k.clone();
            let col = mirror.n_dofs() / 3;
            skew.val_of_col_mut(col).iter_mut().for_each(|v| *v *= 1.5);
            let e = Condensation::with_analysis(
                &analysis,
                skew.as_ref(),
                dofs.clone(),
                surf.frames.clone(),
                vec![],
                keep,
            )
            .err()
            .unwrap()
            .to_string();
            assert!(e.contains("does not commute with the x-y mirror"), "seed {seed}: {e}");
            // Only the upper triangle: refused by the analysis.
            let upper = SparseColMat::<usize, f64>::try_new_from_triplets(
                body.n_free,
                body.n_free,
                &(0..body.n_free)
                    .flat_map(|j| {
                        k.row_idx_of_col(j)
                            .zip(k.val_of_col(j))
                            .filter(move |(i, _)| *i <= j)
                            .map(move |(i, v)| Triplet::new(i, j, *v))
                            .collect::<Vec<_>>()
                    })
                    .collect::<Vec<_>>(),
            )
            .unwrap();
            let e = Analysis::mirrored(upper.symbolic(), &dofs, &mirror).err().unwrap().to_string();
            assert!(e.contains("both triangles stored"), "seed {seed}: {e}");
        }
    }

    /// The identity as a mirror: every DOF its own image, so the antisymmetric block is
    /// empty; the symmetric one is K itself, with the same W.
    #[test]
    fn a_mirror_with_an_empty_block_gives_ks_surface() {
        let (body, surf, k) = small_problem();
        let dofs: Vec<_> = surf.nodes.iter().map(|&n| body.node_dofs(n)).collect();
        let identity = Mirror::new((0..body.n_free).collect(), body.dof_positions()).unwrap();
        let analysis = Analysis::mirrored(k.symbolic(), &dofs, &identity).unwrap();
        let c = Condensation::with_analysis(
            &analysis,
            k.as_ref(),
            dofs,
            surf.frames.clone(),
            vec![],
            true,
        )
        .unwrap();
        let whole = condense(&body, &surf, &k);
        let scale = whole.w[(0, 0)].abs();
        assert!((0..c.w.nrows())
            .all(|i| (0..c.w.ncols())
                .all(|j| (c.w[(i, j)] - whole.w[(i, j)]).abs() <= 1e-12 * scale)));
        let f: Vec<f64> = (0..body.n_free).map(|d| (d % 7) as f64 - 3.0).collect();
        let (u, v) =
            (whole.displacement(&f, None, &[]).unwrap(), c.displacement(&f, None, &[]).unwrap());
        let big = u.iter().fold(0.0f64, |x, y| x.max(y.abs()));
        assert!(u.iter().zip(&v).all(|(x, y)| (x - y).abs() <= 1e-12 * big));
    }

    #[test]
    fn rejects_bad_input() {
        let (body, surf, k) = small_problem();
        let mut dofs: Vec<_> = surf.nodes.iter().map(|&n| body.node_dofs(n)).collect();
        dofs[2][2] = Some(body.n_free + 5);
        let e =
            Condensation::new(k.as_ref(), dofs, surf.frames.clone(), None, vec![]).err().unwrap();
        assert!(e.to_string().contains("out of range"), "{e}");
        let dofs: Vec<_> = surf.nodes.iter().map(|&n| body.node_dofs(n)).collect();
        let mut frames = surf.frames.clone();
        frames[1][0] = [0.0, 0.0, 2.0];
        let e = Condensation::new(k.as_ref(), dofs.clone(), frames, None, vec![]).err().unwrap();
        assert!(e.to_string().contains("not orthonormal"), "{e}");
        // A body with no support: K is singular.
        let free = Body::new(body.mesh.clone(), body.material, vec![]).unwrap();
        let kf = free.stiffness().unwrap();
        let dofs: Vec<_> = surf.nodes.iter().map(|&n| free.node_dofs(n)).collect();
        let e =
            Condensation::new(kf.as_ref(), dofs, surf.frames.clone(), None, vec![]).err().unwrap();
        assert!(matches!(e, Error::Singular { .. }), "{e}");
    }
}
