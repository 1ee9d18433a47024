//! Refinement studies: Richardson's extrapolation of a measure computed at three
//! refinements in one constant ratio (elements per side of the patch, increments per
//! cycle), giving the observed order and the limit. Used by `fretting compare` and the
//! studies in `examples/`.

/// Richardson's extrapolation of values `r` at steps h, h/q, h/q^2: the observed order
/// p = ln(d1 / d2) / ln q of the differences d1 = r1 - r0, d2 = r2 - r1, and the limit
/// r2 + d2 / (q^p - 1); `None` unless the differences keep their sign and shrink.
pub fn richardson(r: [f64; 3], q: f64) -> Option<(f64, f64)> {
    let (d1, d2) = (r[1] - r[0], r[2] - r[1]);
    if !(q > 1.0)
        || d1 == 0.0
        || d2 == 0.0
        || d1.signum() != d2.signum()
        || d2.abs() >= d1.abs()
        || !(d1.is_finite() && d2.is_finite())
    {
        return None;
    }
    let p = (d1 / d2).ln() / q.ln();
    Some((p, r[2] + d2 / (q.powf(p) - 1.0)))
}

/// Richardson over the last three of `values` at the refinements `counts` (increments
/// per cycle or elements per side), when those are in one constant ratio above 1.
pub fn extrapolate(counts: &[usize], values: &[f64]) -> Option<(f64, f64)> {
    let k = counts.len().checked_sub(3)?;
    let q = counts[k + 1] as f64 / counts[k] as f64;
    ((counts[k + 2] as f64 / counts[k + 1] as f64 - q).abs() < 1e-12)
        .then(|| richardson([values[k], values[k + 1], values[k + 2]], q))
        .flatten()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sequence r(h) = L + c h^p is extrapolated exactly, for either sign of c.
    #[test]
    fn richardson_recovers_order_and_limit_of_a_power_law() {
        for (l, c, p, q) in
            [(0.7035f64, 0.3, 2.4f64, 2.0f64), (1.0, -2.0, 1.0, 2.0), (5.0, 1e-3, 0.55, 3.0)]
        {
            let r = [0.0, 1.0, 2.0].map(|k: f64| l + c * q.powf(-p * k));
            let (order, limit) = richardson(r, q).unwrap();
            assert!(
                (order - p).abs() < 1e-9 && (limit - l).abs() < 1e-9 * l.abs(),
                "{order} {limit}"
            );
        }
    }

    /// Growing or oscillating differences, a ratio of 1 or unequal ratios give nothing.
    #[test]
    fn richardson_refuses_what_does_not_converge() {
        assert_eq!(richardson([1.0, 2.0, 4.0], 2.0), None);
        assert_eq!(richardson([1.0, 2.0, 1.5], 2.0), None);
        assert_eq!(richardson([1.0, 1.5, 1.75], 1.0), None);
        assert_eq!(richardson([1.0, f64::NAN, 1.75], 2.0), None);
        assert_eq!(extrapolate(&[10, 20, 30], &[1.0, 1.5, 1.75]), None);
        assert_eq!(extrapolate(&[20, 40], &[1.0, 1.5]), None);
        let (p, l) = extrapolate(&[10, 20, 40, 80], &[9.0, 1.0, 1.5, 1.75]).unwrap();
        assert!((p - 1.0).abs() < 1e-12 && (l - 2.0).abs() < 1e-12);
    }
}
