//! A symmetric stiffness matrix handed over in compressed sparse row form (a legacy
//! FE code's `K`), validated entry by entry: index base, ranges, finiteness, duplicate
//! entries and symmetry. What the C ABI receives goes through here, and Rust callers
//! can use it the same way.
use crate::error::{invalid, Error, Result};
use faer::sparse::{SparseColMat, Triplet};

/// Which part of the symmetric matrix the arrays hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Storage {
    /// Both triangles: the matrix must be symmetric (checked).
    Full,
    /// Only the upper triangle (col >= row).
    Upper,
}

/// Two entries `K[i][j]` and `K[j][i]` of a "full" matrix differ by more than this
/// fraction of `sqrt(|K_ii K_jj|)`: round-off of a symmetric assembly stays far below.
pub const SYMMETRY_TOLERANCE: f64 = 1e-10;

/// A validated symmetric matrix (both triangles stored, column-major).
#[derive(Debug, Clone)]
pub struct SymmetricCsr {
    k: SparseColMat<usize, f64>,
}

/// A hint for an index that is off by one in the direction of the other base.
fn base_hint(value: i64, base: i64, n: usize) -> &'static str {
    match base {
        0 if value == n as i64 => " (the indices look 1-based: pass index_base = 1)",
        1 if value == 0 => " (the indices look 0-based: pass index_base = 0)",
        _ => "",
    }
}

impl SymmetricCsr {
    /// Checks `row_ptr` (`n + 1` entries from `index_base`, not decreasing) and returns
    /// the number of stored entries it announces, before any of them is read.
    pub fn stored_entries(n: usize, row_ptr: &[i64], index_base: i64) -> Result<usize> {
        if n == 0 || row_ptr.len() != n + 1 {
            return invalid!("row_ptr", "K needs n_dofs >= 1 and row_ptr of n_dofs + 1 = {} entries, got n_dofs = {n} and {} entries", n + 1, row_ptr.len());
        }
        if row_ptr[0] != index_base {
            return invalid!(
                "row_ptr[0]",
                "row_ptr[0] = {} must equal index_base = {index_base}{}",
                row_ptr[0],
                base_hint(row_ptr[0], index_base, 0).replace("indices", "arrays")
            );
        }
        if let Some(r) = row_ptr.windows(2).position(|w| w[1] < w[0]) {
            return invalid!(
                format!("row_ptr[{r}]"),
                "row_ptr decreases at row {r}: row_ptr[{r}] = {} > row_ptr[{}] = {}",
                row_ptr[r],
                r + 1,
                row_ptr[r + 1]
            );
        }
        let nnz = (row_ptr[n] - row_ptr[0]) as u128;
        if nnz > (n as u128) * (n as u128) {
            return invalid!(
                "row_ptr",
                "row_ptr announces {nnz} entries, more than the {n} x {n} matrix has"
            );
        }
        Ok(nnz as usize)
    }

    /// Validates the CSR arrays of an `n x n` symmetric matrix (`storage` says which
    /// triangles they hold; indices from `index_base`, 0 or 1).
    pub fn from_raw(
        n: usize,
        row_ptr: &[i64],
        col_idx: &[i64],
        values: &[f64],
        storage: Storage,
        index_base: i64,
    ) -> Result<SymmetricCsr> {
        if index_base != 0 && index_base != 1 {
            return invalid!("index_base", "index_base = {index_base} must be 0 or 1");
        }
        let nnz = Self::stored_entries(n, row_ptr, index_base)?;
        if col_idx.len() != nnz || values.len() != nnz {
            return invalid!(
                "col_idx",
                "row_ptr announces {nnz} entries, col_idx has {} and values {}",
                col_idx.len(),
                values.len()
            );
        }
        crate::sizes::require("row_ptr", "K", (nnz as u64).saturating_mul(2 * 24))?;
        let mut entries: Vec<(usize, usize, f64)> = Vec::with_capacity(nnz);
        for r in 0..n {
            for e in (row_ptr[r] - index_base) as usize..(row_ptr[r + 1] - index_base) as usize {
                let c = col_idx[e] - index_base;
                if c < 0 || c >= n as i64 {
                    return invalid!(format!("col_idx[{e}]"), "col_idx[{e}] = {} is out of range for {n} DOFs with index_base {index_base}{}", col_idx[e], base_hint(col_idx[e], index_base, n));
                }
                let v = values[e];
                if !v.is_finite() {
                    return Err(Error::NonFinite { key: format!("values[{e}]"), value: v });
                }
                let c = c as usize;
                if storage == Storage::Upper && c < r {
                    return invalid!(format!("col_idx[{e}]"), "storage is the upper triangle but entry {e}, K[{r}][{c}], lies below the diagonal");
                }
                entries.push((r, c, v));
            }
        }
        entries.sort_unstable_by_key(|e| (e.0, e.1));
        if let Some(w) = entries.windows(2).find(|w| (w[0].0, w[0].1) == (w[1].0, w[1].1)) {
            return invalid!("col_idx", "K[{}][{}] is stored twice", w[0].0, w[0].1);
        }
        if storage == Storage::Full {
            Self::check_symmetric(n, &entries)?;
        }
        let mut trip = Vec::with_capacity(2 * nnz);
        for &(r, c, v) in &entries {
            if storage == Storage::Full || r == c {
                trip.push(Triplet::new(r, c, v));
            } else {
                trip.push(Triplet::new(r, c, v));
                trip.push(Triplet::new(c, r, v));
            }
        }
        let k = SparseColMat::try_new_from_triplets(n, n, &trip)
            .map_err(|e| Error::invalid("K", format!("{e:?}")))?;
        Ok(SymmetricCsr { k })
    }

    /// The worst pair `K[i][j]`, `K[j][i]` of a full matrix (`entries` sorted by row, column).
    fn check_symmetric(n: usize, entries: &[(usize, usize, f64)]) -> Result<()> {
        let find = |r: usize, c: usize| {
            entries.binary_search_by_key(&(r, c), |e| (e.0, e.1)).ok().map(|k| entries[k].2)
        };
        let mut diag = vec![0.0f64; n];
        for &(r, c, v) in entries {
            if r == c {
                diag[r] = v.abs();
            }
        }
        let mut worst: Option<(f64, usize, usize, f64, f64)> = None;
        for &(r, c, v) in entries {
            if r == c {
                continue;
            }
            let other = find(c, r).unwrap_or(0.0);
            let scale = (diag[r] * diag[c]).sqrt().max(v.abs()).max(other.abs());
            let rel = (v - other).abs() / scale.max(f64::MIN_POSITIVE);
            if rel > SYMMETRY_TOLERANCE && worst.is_none_or(|w| rel > w.0) {
                worst = Some((rel, r, c, v, other));
            }
        }
        match worst {
            None => Ok(()),
            Some((rel, r, c, v, other)) => invalid!("values", "K is not symmetric: K[{r}][{c}] = {v:e} but K[{c}][{r}] = {other:e} (relative difference {rel:.2e}, the worst pair); pass only the upper triangle with upper = 1 if that is what the arrays hold"
            ),
        }
    }

    /// The matrix with both triangles (faer, column-major).
    pub fn matrix(&self) -> faer::sparse::SparseColMatRef<'_, usize, f64> {
        self.k.as_ref()
    }

    pub fn n(&self) -> usize {
        self.k.nrows()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [[4, 1, 0], [1, 5, 2], [0, 2, 6]].
    fn full() -> (Vec<i64>, Vec<i64>, Vec<f64>) {
        (vec![0, 2, 5, 7], vec![0, 1, 0, 1, 2, 1, 2], vec![4.0, 1.0, 1.0, 5.0, 2.0, 2.0, 6.0])
    }

    #[test]
    fn full_and_upper_storage_give_the_same_matrix() {
        let (rp, ci, v) = full();
        let a = SymmetricCsr::from_raw(3, &rp, &ci, &v, Storage::Full, 0).unwrap();
        let b = SymmetricCsr::from_raw(
            3,
            &[1, 3, 5, 6],
            &[1, 2, 2, 3, 3],
            &[4.0, 1.0, 5.0, 2.0, 6.0],
            Storage::Upper,
            1,
        )
        .unwrap();
        assert_eq!(a.matrix().to_dense(), b.matrix().to_dense());
    }

    #[test]
    fn refuses_what_would_be_silently_wrong() {
        let (rp, ci, mut v) = full();
        v[2] = 1.5;
        let e = SymmetricCsr::from_raw(3, &rp, &ci, &v, Storage::Full, 0).unwrap_err().to_string();
        assert!(e.contains("not symmetric") && e.contains("K[1][0]") && e.contains("worst"), "{e}");
        // A lower triangle flagged as full: the upper entries are missing.
        let e = SymmetricCsr::from_raw(
            3,
            &[0, 1, 3, 5],
            &[0, 0, 1, 1, 2],
            &[4.0, 1.0, 5.0, 2.0, 6.0],
            Storage::Full,
            0,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("not symmetric"), "{e}");
        let e = SymmetricCsr::from_raw(
            3,
            &[0, 2, 3, 4],
            &[0, 0, 1, 2],
            &[4.0, 4.0, 5.0, 6.0],
            Storage::Upper,
            0,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("K[0][0] is stored twice"), "{e}");
        // 1-based column indices passed with index_base 0.
        let e = SymmetricCsr::from_raw(2, &[0, 1, 2], &[1, 2], &[1.0, 1.0], Storage::Upper, 0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("col_idx[1] = 2") && e.contains("look 1-based"), "{e}");
        let e = SymmetricCsr::from_raw(2, &[0, 1, 2], &[0, 1], &[1.0, 1.0], Storage::Upper, 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("row_ptr[0] = 0") && e.contains("0-based"), "{e}");
        let e = SymmetricCsr::stored_entries(2, &[0, 5, 9], 0).unwrap_err().to_string();
        assert!(e.contains("more than"), "{e}");
        let e =
            SymmetricCsr::from_raw(1, &[0, 1], &[0], &[f64::NAN], Storage::Upper, 0).unwrap_err();
        assert!(matches!(e, Error::NonFinite { .. }), "{e}");
    }
}
