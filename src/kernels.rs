//! The vector kernel that the factorisation's extend-add and the solver's dense `W z`
//! share. It uses 4-wide registers where the CPU has AVX2: the program is built for any
//! x86-64, whose vectors are 2 wide. Each entry gets its own product and sum, with no
//! fused multiply-add, so the values are the same on every CPU.

/// `out += s w`.
#[inline]
pub(crate) fn axpy(out: &mut [f64], w: &[f64], s: f64) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2.
        return unsafe { axpy_avx2(out, w, s) };
    }
    axpy_plain(out, w, s)
}

#[inline(always)]
fn axpy_plain(out: &mut [f64], w: &[f64], s: f64) {
    for (o, wc) in out.iter_mut().zip(w) {
        *o += wc * s;
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn axpy_avx2(out: &mut [f64], w: &[f64], s: f64) {
    axpy_plain(out, w, s)
}
