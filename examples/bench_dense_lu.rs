//! faer's dense LU with partial pivoting and one solve, on one thread, at the sizes of
//! Newton's systems `J_NN z = rhs` (Fig. 3 about 122 rows, the block of Fig. 4-5 about
//! 260), in double and in single precision: the floor of an increment's linear algebra
//! and what a single-precision factorisation with refinement in double could gain.
//! The matrix is diagonally dominant (4 on the diagonal, off-diagonal entries in
//! [-0.5, 0.5)); prints per size the best of 3 rounds of 2000 factorisations.
//!
//!     cargo run --release --example bench_dense_lu [-- N...]   (default 60 122 240 364)
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::prelude::*;
use faer::Mat;
use std::time::Instant;

/// `rhs <- j^-1 rhs`, `j` overwritten by its factors.
fn lu_solve<T: faer::traits::ComplexField>(mut j: faer::MatMut<'_, T>, rhs: faer::MatMut<'_, T>) {
    let n = j.nrows();
    let (mut fwd, mut bwd) = (vec![0usize; n], vec![0usize; n]);
    let mut mem = MemBuffer::new(factor::lu_in_place_scratch::<usize, T>(
        n,
        n,
        faer::Par::Seq,
        Default::default(),
    ));
    let (_, perm) = factor::lu_in_place(
        j.rb_mut(),
        &mut fwd,
        &mut bwd,
        faer::Par::Seq,
        MemStack::new(&mut mem),
        Default::default(),
    );
    let mut mem = MemBuffer::new(solve::solve_in_place_scratch::<usize, T>(n, 1, faer::Par::Seq));
    solve::solve_in_place_with_conj(
        j.rb(),
        j.rb(),
        perm,
        faer::Conj::No,
        rhs,
        faer::Par::Seq,
        MemStack::new(&mut mem),
    );
}

/// Best seconds per factorisation and solve of `a` converted by `convert`, over 3 rounds.
fn best<T: faer::traits::ComplexField>(a: &Mat<f64>, convert: impl Fn(f64) -> T, one: T) -> f64 {
    let (n, reps) = (a.nrows(), 2000);
    (0..3)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..reps {
                let mut j = Mat::<T>::from_fn(n, n, |r, c| convert(a[(r, c)]));
                let mut b = Mat::<T>::from_fn(n, 1, |_, _| one.clone());
                lu_solve(j.as_mut(), b.as_mut());
                std::hint::black_box(&b);
            }
            t.elapsed().as_secs_f64() / reps as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut sizes: Vec<usize> =
        std::env::args().skip(1).map(|a| a.parse()).collect::<Result<_, _>>()?;
    if sizes.is_empty() {
        sizes = vec![60, 122, 240, 364];
    }
    println!("rows | f64 LU + solve us | f32 LU + solve us | f64 / f32");
    for n in sizes {
        let a = Mat::<f64>::from_fn(n, n, |i, j| {
            if i == j {
                4.0
            } else {
                ((i * 7 + j * 13) % 17) as f64 / 17.0 - 0.5
            }
        });
        let (d, s) = (best(&a, |v| v, 1.0f64), best(&a, |v| v as f32, 1.0f32));
        println!("{n} | {:.1} | {:.1} | {:.2}", d * 1e6, s * 1e6, d / s);
    }
    Ok(())
}
