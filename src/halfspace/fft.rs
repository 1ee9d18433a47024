//! `W` of the half-space as an operator on a uniform grid: the product `W v` by a
//! zero-padded FFT convolution of the same influence coefficients as the dense `W`
//! (Liu, Wang and Liu's DC-FFT), in O(n log n) time and O(n) memory.
//!
//! A symmetry plane is unfolded: the grid is mirrored across it, the force component
//! normal to the plane reversed in the mirror, so that the images become ordinary
//! sources; a node on the plane appears once, with its half rectangle and its image
//! making one full cell. Every node away from the outer patch edges then carries a
//! full cell `h_x × h_y` centred on it, and `W` restricted to them is a two-level
//! Toeplitz operator: one convolution per pair of components with the kernels of a
//! unit traction on a cell (`u_n = K_nn s_n - K_xn s_t - K_yn s_o`, `u_t = K_xn s_n +
//! K_tt s_t + K_xy s_o`, `u_o = K_yn s_n + K_xy s_t + K_oo s_o`, six spectra). The
//! nodes on the outer edges of the unfolded grid have half (corner: quarter)
//! rectangles: the main convolution counts them as full cells, and the outer half
//! cells are subtracted by one-dimensional FFT convolutions along each edge line (one
//! per output line, kernels of the outer half cell), the corner quarters added back
//! directly: `true = full - half_x - half_y + quarter`, exact to round-off.
use super::{antiderivative, Influence};
use crate::error::{invalid, Result};
use crate::surface::ContactSurface;
use realfft::num_complex::Complex64;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlanner};
use std::ops::Range;
use std::sync::Arc;

/// The spacing `(h_x, h_y)` of a uniform grid of at least 2 x 2 nodes, or None.
pub fn uniform_grid(surface: &ContactSurface) -> Option<(f64, f64)> {
    let [ns, nt] = surface.grid;
    if ns < 2 || nt < 2 || surface.len() != ns * nt {
        return None;
    }
    let xs: Vec<f64> = (0..ns).map(|a| surface.st[a][0]).collect();
    let ys: Vec<f64> = (0..nt).map(|b| surface.st[ns * b][1]).collect();
    let spacing = |c: &[f64]| {
        let h = (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64;
        c.windows(2).all(|w| ((w[1] - w[0]) - h).abs() <= 1e-9 * h).then_some(h)
    };
    Some((spacing(&xs)?, spacing(&ys)?))
}

/// The smallest 2^a 3^b 5^c >= n (FFT lengths rustfft handles fastest).
pub(super) fn smooth(n: usize) -> usize {
    (n..)
        .find(|&m| {
            let mut k = m;
            for p in [2, 3, 5] {
                while k % p == 0 {
                    k /= p;
                }
            }
            k == 1
        })
        .unwrap()
}

/// One axis of the unfolded grid.
#[derive(Debug, Clone, Copy)]
struct Axis {
    /// Nodes of the patch along the axis.
    nodes: usize,
    /// Mirrored across the plane at the first node.
    mirrored: bool,
    /// Sources of the unfolded axis (`2 nodes - 1` when mirrored).
    sources: usize,
    /// Unfolded index of the patch's first node.
    first: usize,
    /// FFT length: outputs `first .. sources` against sources `0 .. sources` without wrap.
    len: usize,
}

impl Axis {
    fn new(nodes: usize, mirrored: bool) -> Axis {
        let sources = if mirrored { 2 * nodes - 1 } else { nodes };
        let first = sources - nodes;
        Axis { nodes, mirrored, sources, first, len: smooth(nodes + sources - 1) }
    }
    /// The offsets `o - s` (in nodes) of every output `o >= first` against every source.
    fn offsets(&self) -> std::ops::RangeInclusive<i64> {
        (self.first as i64 - self.sources as i64 + 1)..=(self.sources as i64 - 1)
    }
    /// Position of an offset in the FFT array.
    fn slot(&self, d: i64) -> usize {
        d.rem_euclid(self.len as i64) as usize
    }
}

/// Buffers of W's products (`FftOperator::scratch`, `PeriodicOperator::scratch`), owned by
/// the step solver, so that solvers sharing one operator run side by side.
#[derive(Default)]
pub struct Scratch {
    pub(super) real: Vec<f64>,
    /// Spectra of the three traction components and of the three displacements,
    /// column-major: `[kx][ky]`.
    pub(super) source: [Vec<Complex64>; 3],
    pub(super) result: [Vec<Complex64>; 3],
    /// The row-major spectrum between the row and the column transforms.
    pub(super) fft: Vec<Complex64>,
}

/// The six kernel components of a unit traction on the rectangle `[ξ0, ξ1] x [η0, η1]`
/// of offsets from the target: nn, tt, oo, xn, yn, xy.
/// The cell `[d h - h/2, d h + h/2]` of the node at offset `d` along an axis of spacing `h`.
fn cell(d: i64, h: f64) -> (f64, f64) {
    (d as f64 * h - 0.5 * h, d as f64 * h + 0.5 * h)
}

/// The outer half cell of an outer line of nodes, in the offset `d` (target minus
/// source) of `cell`: its half `[d h - h/2, d h]` for the last line (`beyond`: the
/// source's cell extends past it by h/2), `[d h, d h + h/2]` for the first.
fn half(d: i64, h: f64, beyond: bool) -> (f64, f64) {
    if beyond {
        (d as f64 * h - 0.5 * h, d as f64 * h)
    } else {
        (d as f64 * h, d as f64 * h + 0.5 * h)
    }
}

fn kernel(inf: &Influence, (ex0, ex1): (f64, f64), (ey0, ey1): (f64, f64)) -> [f64; 6] {
    let (g11, g01, g10, g00) = (
        antiderivative(ex1, ey1),
        antiderivative(ex0, ey1),
        antiderivative(ex1, ey0),
        antiderivative(ex0, ey0),
    );
    let [i1, ixx, iyy, ixy, ixn, iyn]: [f64; 6] =
        std::array::from_fn(|k| g11[k] - g01[k] - g10[k] + g00[k]);
    let super::Constants { nn, t1, t2, coup } = inf.k;
    [nn * i1, t1 * i1 + t2 * ixx, t1 * i1 + t2 * iyy, coup * ixn, coup * iyn, t2 * ixy]
}

/// `scale / max(|k_f|, 1e-3 max |k|)` at every frequency: an approximate inverse's
/// spectrum from a kernel's (its magnitude floored where the kernel nearly vanishes).
pub(crate) fn floored_inverse(k: &[Complex64], scale: f64) -> Vec<f64> {
    let magnitude: Vec<f64> = k.iter().map(|v| v.norm()).collect();
    let floor = 1e-3 * magnitude.iter().fold(0.0f64, |m, v| m.max(*v));
    magnitude.iter().map(|m| scale / m.max(floor)).collect()
}

/// `u = K s` for the kernels `k` (nn, tt, oo, xn, yn, xy) and tractions `s` (n, t, o):
/// `u_n = K_nn s_n - K_xn s_t - K_yn s_o`, `u_t = K_xn s_n + K_tt s_t + K_xy s_o`,
/// `u_o = K_yn s_n + K_xy s_t + K_oo s_o`.
pub(super) fn combine<
    T: Copy + std::ops::Mul<Output = T> + std::ops::Add<Output = T> + std::ops::Sub<Output = T>,
>(
    k: [T; 6],
    s: [T; 3],
) -> [T; 3] {
    let [nn, tt, oo, xn, yn, xy] = k;
    [
        nn * s[0] - xn * s[1] - yn * s[2],
        xn * s[0] + tt * s[1] + xy * s[2],
        yn * s[0] + xy * s[1] + oo * s[2],
    ]
}

/// `r = K s` (`combine`) at every frequency (the grid's spectra, an edge line's), over
/// slices of one length so that the loop runs without bounds checks or branches,
/// compiled for AVX2 where the CPU has it: the
/// same operations in the same order, so the products are identical to the bit, and
/// 10-13 % faster at 160² (`examples/bench_fft_product`; the multiplication was a
/// quarter of an 80² Fig. 3 run's samples).
fn combine_spectra(k: [&[Complex64]; 6], s: [&[Complex64]; 3], r: [&mut [Complex64]; 3]) {
    #[inline(always)]
    fn each(k: [&[Complex64]; 6], s: [&[Complex64]; 3], r: [&mut [Complex64]; 3]) {
        let len = k[0].len();
        let ([nn, tt, oo, xn, yn, xy], [s0, s1, s2]) = (k.map(|v| &v[..len]), s.map(|v| &v[..len]));
        let [r0, r1, r2] = r.map(|v| &mut v[..len]);
        for i in 0..len {
            [r0[i], r1[i], r2[i]] =
                combine([nn[i], tt[i], oo[i], xn[i], yn[i], xy[i]], [s0[i], s1[i], s2[i]]);
        }
    }
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn each_avx2(k: [&[Complex64]; 6], s: [&[Complex64]; 3], r: [&mut [Complex64]; 3]) {
        each(k, s, r)
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has the feature `each_avx2` is compiled for.
        return unsafe { each_avx2(k, s, r) };
    }
    each(k, s, r)
}

/// The outer half cells of the nodes on one outer line of the unfolded grid, removed by
/// a one-dimensional convolution along the line for each output line across it.
struct EdgeLine {
    /// The line runs along x (constant y index `at`) or along y (constant x index `at`).
    along_x: bool,
    at: usize,
    /// Per output line across the edge, the kernel spectra of the outer half cell
    /// (normalised for the inverse), nn, tt, oo, xn, yn, xy.
    kernels: Vec<[Vec<Complex64>; 6]>,
}

/// Runs `f(first_row, a_rows, b_rows)` on the first and the second half of the rows
/// `rows` of `a` (`ra` elements a row) and `b` (`rb` a row), on two threads if `threaded`.
fn both_halves<A: Send, B: Send>(
    a: &mut [A],
    ra: usize,
    b: &mut [B],
    rb: usize,
    rows: Range<usize>,
    threaded: bool,
    f: impl Fn(usize, &mut [A], &mut [B]) + Sync,
) {
    let half = rows.start + rows.len() / 2;
    let (a0, a1) = a[rows.start * ra..rows.end * ra].split_at_mut((half - rows.start) * ra);
    let (b0, b1) = b[rows.start * rb..rows.end * rb].split_at_mut((half - rows.start) * rb);
    if !threaded {
        f(rows.start, a0, b0);
        return f(half, a1, b1);
    }
    let f = &f;
    std::thread::scope(|sc| {
        sc.spawn(move || f(rows.start, a0, b0));
        f(half, a1, b1);
    });
}

/// Transforms of at least this many points share their work between two threads; below,
/// the second thread cost more than it saved (`docs/solver-measurements.md`).
const THREADED: usize = 1 << 20;

/// Columns moved together between the row-major and the column-major spectrum: each
/// row then gives a contiguous run (a transpose by blocks, for the cache).
const BLOCK: usize = 8;

/// Runs `f(first, part)` on `data` split in two at `split`, on two threads if `threaded`.
fn two_parts<T: Send>(
    data: &mut [T],
    split: usize,
    threaded: bool,
    f: impl Fn(usize, &mut [T]) + Sync,
) {
    let (lo, hi) = data.split_at_mut(split);
    if !threaded {
        f(0, lo);
        return f(split, hi);
    }
    let f = &f;
    std::thread::scope(|sc| {
        sc.spawn(move || f(0, lo));
        f(split, hi);
    });
}

/// One-dimensional real transforms of a length.
struct Plan1 {
    r2c: Arc<dyn RealToComplex<f64>>,
    c2r: Arc<dyn ComplexToReal<f64>>,
}

impl Plan1 {
    fn new(planner: &mut RealFftPlanner<f64>, len: usize) -> Plan1 {
        Plan1 { r2c: planner.plan_fft_forward(len), c2r: planner.plan_fft_inverse(len) }
    }
    fn forward(&self, v: &mut [f64], out: &mut [Complex64]) {
        self.r2c.process(v, out).expect("FFT lengths are consistent");
    }
    fn inverse(&self, spec: &mut [Complex64], out: &mut [f64]) {
        spec[0].im = 0.0;
        if out.len() % 2 == 0 {
            spec[spec.len() - 1].im = 0.0;
        }
        self.c2r.process(spec, out).expect("FFT lengths are consistent");
    }
}

/// The FFT operator's peak memory per contact node (bytes), for the estimate made before
/// it is built (`halfspace::memory_estimate`; `docs/method.md` gives the measurement).
pub const BYTES_PER_NODE: u64 = 5400;

/// A corner (unfolded x, y indices) with its quarter cell's kernel at every output node.
type Corner = ((usize, usize), Vec<[f64; 6]>);

/// `W` by FFT convolution (see the module documentation).
pub struct FftOperator {
    x: Axis,
    y: Axis,
    /// `1 / I_j` per node (traction per unit nodal force) and the free directions.
    inverse_weights: Vec<f64>,
    free: Vec<bool>,
    /// Kernel spectra, normalised for the inverse: nn, tt, oo, xn, yn, xy.
    kernels: [Vec<Complex64>; 6],
    /// `approximate_inverse`'s spectra: per component n, t, o, the transforms' scale
    /// over the kernel's magnitude floored at 1e-3 of its largest.
    inverse_spectra: [Vec<f64>; 3],
    /// The four outer lines of the unfolded grid and the one-dimensional plans along x and y.
    edges: Vec<EdgeLine>,
    line_x: Plan1,
    line_y: Plan1,
    /// The four corners (unfolded x, y indices) with their quarter cells' kernels at
    /// every output node.
    corners: Vec<Corner>,
    r2c: Arc<dyn RealToComplex<f64>>,
    c2r: Arc<dyn ComplexToReal<f64>>,
    forward: Arc<dyn Fft<f64>>,
    inverse: Arc<dyn Fft<f64>>,
    /// The transforms run on two threads (grids of `THREADED` points or more).
    threaded: bool,
}

impl FftOperator {
    /// Buffers for this operator's products.
    pub fn scratch(&self) -> Scratch {
        let columns = self.x.len / 2 + 1;
        let zeros = || vec![Complex64::new(0.0, 0.0); columns * self.y.len];
        Scratch {
            real: vec![0.0; self.x.len * self.y.len],
            source: [zeros(), zeros(), zeros()],
            result: [zeros(), zeros(), zeros()],
            fft: zeros(),
        }
    }

    /// The operator of `influence` on the uniform grid of `surface`.
    pub fn new(
        influence: &Influence,
        surface: &ContactSurface,
        symmetry: [bool; 2],
    ) -> Result<FftOperator> {
        let Some((hx, hy)) = uniform_grid(surface) else {
            return invalid!(
                "grid",
                "the FFT half-space needs a uniform grid of at least 2 x 2 nodes"
            );
        };
        let [ns, nt] = surface.grid;
        let (x, y) = (Axis::new(ns, symmetry[0]), Axis::new(nt, symmetry[1]));
        let columns = x.len / 2 + 1;
        let bytes = (x.len * y.len * 8 + 12 * columns * y.len * 16) as u64;
        crate::sizes::require(
            "surface",
            &format!("the FFT half-space on {} x {}", x.len, y.len),
            bytes,
        )?;
        let mut planner = RealFftPlanner::<f64>::new();
        let (r2c, c2r) = (planner.plan_fft_forward(x.len), planner.plan_fft_inverse(x.len));
        let mut cplanner = FftPlanner::<f64>::new();
        let (forward, inverse) =
            (cplanner.plan_fft_forward(y.len), cplanner.plan_fft_inverse(y.len));
        let (line_x, line_y) = (Plan1::new(&mut planner, x.len), Plan1::new(&mut planner, y.len));
        let mut op = FftOperator {
            x,
            y,
            inverse_weights: surface.weights.iter().map(|w| 1.0 / w).collect(),
            free: influence.free.clone(),
            kernels: std::array::from_fn(|_| vec![]),
            inverse_spectra: std::array::from_fn(|_| vec![]),
            edges: vec![],
            line_x,
            line_y,
            corners: vec![],
            r2c,
            c2r,
            forward,
            inverse,
            threaded: x.len * y.len >= THREADED,
        };
        op.kernels = op.kernel_spectra(influence, hx, hy);
        let scale = 1.0 / (op.x.len * op.y.len) as f64;
        op.inverse_spectra =
            std::array::from_fn(|c| floored_inverse(&op.kernels[c], scale * scale));
        op.edges = op.edge_lines(influence, hx, hy);
        op.corners = op.corner_tables(influence, surface, hx, hy);
        Ok(op)
    }

    /// The kernels' spectra: the response to a unit traction on the cell of a node at
    /// offset (dx, dy), from the same antiderivatives as the dense W.
    fn kernel_spectra(&self, influence: &Influence, hx: f64, hy: f64) -> [Vec<Complex64>; 6] {
        let (x, y) = (self.x, self.y);
        let mut arrays: [Vec<f64>; 6] = std::array::from_fn(|_| vec![0.0; x.len * y.len]);
        for dy in y.offsets() {
            for dx in x.offsets() {
                let at = x.slot(dx) + x.len * y.slot(dy);
                for (a, v) in arrays.iter_mut().zip(kernel(influence, cell(dx, hx), cell(dy, hy))) {
                    a[at] = v;
                }
            }
        }
        let norm = 1.0 / (x.len * y.len) as f64;
        let mut s = self.scratch();
        let mut kernels: [Vec<Complex64>; 6] = std::array::from_fn(|_| vec![]);
        for (k, a) in kernels.iter_mut().zip(&arrays) {
            s.real.copy_from_slice(a);
            let Scratch { real, source, fft, .. } = &mut s;
            self.transform(real, &mut source[0], fft, 0..y.len);
            *k = source[0].iter().map(|c| c * norm).collect();
        }
        kernels
    }

    /// The 1D spectra of the outer half cells beyond each outer line of nodes.
    fn edge_lines(&self, influence: &Influence, hx: f64, hy: f64) -> Vec<EdgeLine> {
        let (x, y) = (self.x, self.y);
        let mut edges = vec![];
        for (along_x, at, beyond) in [
            (false, 0, false),
            (false, x.sources - 1, true),
            (true, 0, false),
            (true, y.sources - 1, true),
        ] {
            let (across, along) = if along_x { (y, x) } else { (x, y) };
            let (h_across, h_along) = if along_x { (hy, hx) } else { (hx, hy) };
            let plan = if along_x { &self.line_x } else { &self.line_y };
            let mut kernels = vec![];
            for out in across.first..across.sources {
                let d_across = out as i64 - at as i64;
                let mut lines: [Vec<f64>; 6] = std::array::from_fn(|_| vec![0.0; along.len]);
                for d in along.offsets() {
                    let k = if along_x {
                        kernel(influence, cell(d, h_along), half(d_across, h_across, beyond))
                    } else {
                        kernel(influence, half(d_across, h_across, beyond), cell(d, h_along))
                    };
                    for (l, v) in lines.iter_mut().zip(k) {
                        l[along.slot(d)] = v;
                    }
                }
                let spectra = lines.map(|mut l| {
                    let mut spec = vec![Complex64::new(0.0, 0.0); along.len / 2 + 1];
                    plan.forward(&mut l, &mut spec);
                    spec.iter().map(|c| c / along.len as f64).collect()
                });
                kernels.push(spectra);
            }
            edges.push(EdgeLine { along_x, at, kernels });
        }
        edges
    }

    /// The kernels of the four corners' quarter cells at every node.
    fn corner_tables(
        &self,
        influence: &Influence,
        surface: &ContactSurface,
        hx: f64,
        hy: f64,
    ) -> Vec<Corner> {
        let (x, y) = (self.x, self.y);
        let [ns, nt] = surface.grid;
        let mut corners = vec![];
        for (cx, bx) in [(0, false), (x.sources - 1, true)] {
            for (cy, by) in [(0, false), (y.sources - 1, true)] {
                let mut table = Vec::with_capacity(surface.len());
                for b in 0..nt {
                    for a in 0..ns {
                        let (dx, dy) =
                            ((x.first + a) as i64 - cx as i64, (y.first + b) as i64 - cy as i64);
                        table.push(kernel(influence, half(dx, hx, bx), half(dy, hy, by)));
                    }
                }
                corners.push(((cx, cy), table));
            }
        }
        corners
    }

    /// Forward 2D transform of `real` (rows of `x.len`, `y.len` of them) into `out`
    /// (column-major spectrum), through the row-major buffer `tmp`; rows and columns are
    /// shared between two threads if `threaded`.
    /// Rows outside `rows` are zero and not read (their transforms skipped: the padding
    /// and the grid beyond the contact).
    fn transform(
        &self,
        real: &mut [f64],
        out: &mut [Complex64],
        tmp: &mut [Complex64],
        rows: Range<usize>,
    ) {
        let (mx, my) = (self.x.len, self.y.len);
        let columns = mx / 2 + 1;
        both_halves(real, mx, tmp, columns, rows.clone(), self.threaded, |_, r, t| {
            let mut scratch = vec![Complex64::new(0.0, 0.0); self.r2c.get_scratch_len()];
            for (row, spec) in r.chunks_mut(mx).zip(t.chunks_mut(columns)) {
                self.r2c
                    .process_with_scratch(row, spec, &mut scratch)
                    .expect("FFT lengths are consistent");
            }
        });
        let tmp = &*tmp;
        two_parts(&mut out[..columns * my], (columns / 2) * my, self.threaded, |start, cols| {
            let (first, n) = (start / my, cols.len() / my);
            for b0 in (0..n).step_by(BLOCK) {
                let b1 = (b0 + BLOCK).min(n);
                for k in b0..b1 {
                    cols[k * my..(k * my + rows.start)].fill(Complex64::new(0.0, 0.0));
                    cols[k * my + rows.end..(k + 1) * my].fill(Complex64::new(0.0, 0.0));
                }
                for r in rows.clone() {
                    for (k, v) in
                        tmp[r * columns + first + b0..r * columns + first + b1].iter().enumerate()
                    {
                        cols[(b0 + k) * my + r] = *v;
                    }
                }
            }
            let mut scratch =
                vec![Complex64::new(0.0, 0.0); self.forward.get_inplace_scratch_len()];
            self.forward.process_with_scratch(cols, &mut scratch);
        });
    }

    /// Inverse of `transform`: the spectrum `spec` (destroyed) into the rows `rows` of
    /// `real` (the others are left as they are).
    fn inverse_transform(
        &self,
        spec: &mut [Complex64],
        real: &mut [f64],
        tmp: &mut [Complex64],
        rows: Range<usize>,
    ) {
        let (mx, my) = (self.x.len, self.y.len);
        let columns = mx / 2 + 1;
        two_parts(&mut spec[..columns * my], (columns / 2) * my, self.threaded, |_, cols| {
            let mut scratch =
                vec![Complex64::new(0.0, 0.0); self.inverse.get_inplace_scratch_len()];
            self.inverse.process_with_scratch(cols, &mut scratch);
        });
        let spec = &*spec;
        both_halves(real, mx, tmp, columns, rows, self.threaded, |r0, r, t| {
            let mut scratch = vec![Complex64::new(0.0, 0.0); self.c2r.get_scratch_len()];
            let n = r.len() / mx;
            for b0 in (0..n).step_by(BLOCK) {
                let b1 = (b0 + BLOCK).min(n);
                for c in 0..columns {
                    for (k, v) in spec[c * my + r0 + b0..c * my + r0 + b1].iter().enumerate() {
                        t[(b0 + k) * columns + c] = *v;
                    }
                }
                for k in b0..b1 {
                    let row = &mut t[k * columns..(k + 1) * columns];
                    // The imaginary parts of the DC and Nyquist bins are round-off of a real result.
                    row[0].im = 0.0;
                    if mx % 2 == 0 {
                        row[columns - 1].im = 0.0;
                    }
                    self.c2r
                        .process_with_scratch(row, &mut r[k * mx..(k + 1) * mx], &mut scratch)
                        .expect("FFT lengths are consistent");
                }
            }
        });
    }

    /// The unfolded positions of node j with the signs of its t and o components there.
    fn images(&self, j: usize) -> impl Iterator<Item = (usize, f64, f64)> + '_ {
        let (a, b) = (j % self.x.nodes, j / self.x.nodes);
        let xs = [(self.x.first + a, 1.0), (self.x.first - a, -1.0)];
        let ys = [(self.y.first + b, 1.0), (self.y.first - b, -1.0)];
        let nx = if self.x.mirrored && a > 0 { 2 } else { 1 };
        let ny = if self.y.mirrored && b > 0 { 2 } else { 1 };
        ys.into_iter().take(ny).flat_map(move |(uy, sy)| {
            xs.into_iter().take(nx).map(move |(ux, sx)| (ux + self.x.len * uy, sx, sy))
        })
    }

    /// Spreads component `c` of the nodal values `value(j)` (free directions) onto the
    /// unfolded grid `real`, with their images' signs; returns the rows it wrote into
    /// (the rows of sources are zeroed first; the padding rows are never read).
    fn scatter(&self, real: &mut [f64], c: usize, value: impl Fn(usize) -> f64) -> Range<usize> {
        let mx = self.x.len;
        real[..mx * self.y.sources].fill(0.0);
        let (mut lo, mut hi) = (usize::MAX, 0);
        for j in (0..self.inverse_weights.len()).filter(|&j| self.free[3 * j + c]) {
            let t = value(j);
            if t == 0.0 {
                continue;
            }
            for (at, sx, sy) in self.images(j) {
                real[at] += t * [1.0, sx, sy][c];
                (lo, hi) = (lo.min(at / mx), hi.max(at / mx + 1));
            }
        }
        lo.min(hi)..hi
    }

    /// An approximate inverse of W for preconditioning: `P ≈ W^-1 u` by the circulant of
    /// the unfolded, padded grid, component by component (the normal–tangential
    /// coupling is left out: it bought few Krylov iterations for the full 3 x 3 solve's
    /// extra transforms), the spectrum's magnitude floored at 1e-3 of its largest.
    pub fn approximate_inverse(&self, u: &[f64], out: &mut [f64], s: &mut Scratch) {
        let n = self.inverse_weights.len();
        let (x, y) = (self.x, self.y);
        let Scratch { real, source, fft, .. } = s;
        for c in 0..3 {
            if !(0..n).any(|j| u[3 * j + c] != 0.0) {
                (0..n).for_each(|j| out[3 * j + c] = 0.0);
                continue;
            }
            let rows = self.scatter(real, c, |j| u[3 * j + c]);
            self.transform(real, &mut source[c], fft, rows);
            for (v, d) in source[c].iter_mut().zip(&self.inverse_spectra[c]) {
                *v *= d;
            }
            self.inverse_transform(&mut source[c], real, fft, y.first..y.sources);
            for b in 0..y.nodes {
                for a in 0..x.nodes {
                    let j = a + x.nodes * b;
                    out[3 * j + c] = if self.free[3 * j + c] {
                        real[x.first + a + x.len * (y.first + b)] / self.inverse_weights[j]
                    } else {
                        0.0
                    };
                }
            }
        }
    }

    /// `out += sign W z` for `z` of 3 components per node.
    pub fn apply(&self, z: &[f64], sign: f64, out: &mut [f64], s: &mut Scratch) {
        let n = self.inverse_weights.len();
        let (x, y) = (self.x, self.y);
        let Scratch { real, source, result, fft } = s;
        // Which traction components are present (a frictionless problem has no t, o).
        let present: [bool; 3] =
            std::array::from_fn(|c| (0..n).any(|j| z[3 * j + c] != 0.0 && self.free[3 * j + c]));
        // The tractions on the four outer lines and at the corners, per component.
        let mut lines: Vec<[Vec<f64>; 3]> = self
            .edges
            .iter()
            .map(|e| std::array::from_fn(|_| vec![0.0; if e.along_x { x.len } else { y.len }]))
            .collect();
        let mut corner_t = vec![[0.0; 3]; self.corners.len()];
        for c in 0..3 {
            if !present[c] {
                continue;
            }
            let rows = self.scatter(real, c, |j| z[3 * j + c] * self.inverse_weights[j]);
            for (e, l) in self.edges.iter().zip(lines.iter_mut()) {
                if e.along_x {
                    l[c][..x.sources]
                        .copy_from_slice(&real[x.len * e.at..x.len * e.at + x.sources]);
                } else {
                    (0..y.sources).for_each(|uy| l[c][uy] = real[e.at + x.len * uy]);
                }
            }
            for (k, ((cx, cy), _)) in self.corners.iter().enumerate() {
                corner_t[k][c] = real[cx + x.len * cy];
            }
            self.transform(real, &mut source[c], fft, rows);
        }
        let zero = Complex64::new(0.0, 0.0);
        for (s, _) in source.iter_mut().zip(present).filter(|(_, p)| !p) {
            s.fill(zero);
        }
        combine_spectra(
            self.kernels.each_ref().map(Vec::as_slice),
            source.each_ref().map(Vec::as_slice),
            result.each_mut().map(Vec::as_mut_slice),
        );
        let node = |a: usize, b: usize| a + x.nodes * b;
        for r in 0..3 {
            self.inverse_transform(&mut result[r], real, fft, y.first..y.sources);
            for b in 0..y.nodes {
                for a in 0..x.nodes {
                    let i = node(a, b);
                    if self.free[3 * i + r] {
                        out[3 * i + r] += sign * real[x.first + a + x.len * (y.first + b)];
                    }
                }
            }
        }
        // Outer half cells: subtract, line by line.
        for (e, l) in self.edges.iter().zip(lines.iter_mut()) {
            if l.iter().all(|v| v.iter().all(|t| *t == 0.0)) {
                continue;
            }
            let (plan, along) = if e.along_x { (&self.line_x, x) } else { (&self.line_y, y) };
            let spectra: [Vec<Complex64>; 3] = std::array::from_fn(|c| {
                let mut spec = vec![zero; along.len / 2 + 1];
                plan.forward(&mut l[c], &mut spec);
                spec
            });
            let mut acc: [Vec<Complex64>; 3] =
                std::array::from_fn(|_| vec![zero; along.len / 2 + 1]);
            let mut back = vec![0.0; along.len];
            for (o, k) in e.kernels.iter().enumerate() {
                combine_spectra(
                    k.each_ref().map(Vec::as_slice),
                    spectra.each_ref().map(Vec::as_slice),
                    acc.each_mut().map(Vec::as_mut_slice),
                );
                for r in 0..3 {
                    plan.inverse(&mut acc[r], &mut back);
                    for p in 0..along.nodes {
                        let i = if e.along_x { node(p, o) } else { node(o, p) };
                        if self.free[3 * i + r] {
                            out[3 * i + r] -= sign * back[along.first + p];
                        }
                    }
                }
            }
        }
        // Corner quarters: added back (they were subtracted with both lines).
        for (((_, table), t), _) in self.corners.iter().zip(&corner_t).zip(0..) {
            if *t == [0.0; 3] {
                continue;
            }
            for (i, k) in table.iter().enumerate() {
                let u = combine(*k, *t);
                for r in 0..3 {
                    if self.free[3 * i + r] {
                        out[3 * i + r] += sign * u[r];
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Choice, HalfSpace, Storage};
    use crate::fe::Material;
    use crate::surface::{ContactSurface, Profile};

    /// The FFT product equals the dense W's to 1e-12 of its largest entry, for every
    /// symmetry case, square and oblong grids, with the outer edges loaded or not.
    #[test]
    fn fft_and_dense_products_agree() {
        let mat = Material::new(70e9, 0.33).unwrap();
        let mut worst: f64 = 0.0;
        for (grid, region) in [
            ([4usize, 3usize], [[0.0, 0.04], [0.0, 0.03]]),
            ([6, 6], [[0.0, 0.05], [0.0, 0.05]]),
            ([9, 5], [[0.0, 0.09], [0.0, 0.02]]),
        ] {
            for symmetry in [[false, false], [true, false], [false, true], [true, true]] {
                let surf =
                    ContactSurface::half_space(region, grid, Profile::Flat, symmetry).unwrap();
                let dense = HalfSpace::new(
                    &surf,
                    crate::halfspace::Constants::of(mat),
                    symmetry,
                    Choice::Dense,
                )
                .unwrap();
                let fft = HalfSpace::new(
                    &surf,
                    crate::halfspace::Constants::of(mat),
                    symmetry,
                    Choice::Fft,
                )
                .unwrap();
                let (Storage::Dense(w), Storage::Fft(op)) = (&dense.storage, &fft.storage) else {
                    unreachable!()
                };
                let n = surf.len();
                for (case, edges) in [(0u64, true), (1, false), (2, true)] {
                    // Pseudo-random forces; with `edges` false the outer-edge nodes carry none.
                    let z: Vec<f64> = (0..3 * n)
                        .map(|r| {
                            let (i, c) = (r / 3, r % 3);
                            let x = ((r as u64 + 7) * 2654435761 + case * 97) % 1000;
                            let (a, b) = (i % grid[0].saturating_add(1), i / (grid[0] + 1));
                            let on_edge = a == grid[0]
                                || b == grid[1]
                                || (a == 0 && !symmetry[0])
                                || (b == 0 && !symmetry[1]);
                            if !fft.free[r] || (on_edge && !edges) || (case == 2 && c > 0) {
                                0.0
                            } else {
                                (x as f64 / 500.0 - 1.0) * 1e3
                            }
                        })
                        .collect();
                    let mut a = vec![0.0; 3 * n];
                    op.apply(&z, 1.0, &mut a, &mut op.scratch());
                    let b: Vec<f64> =
                        (0..3 * n).map(|r| (0..3 * n).map(|c| w[(r, c)] * z[c]).sum()).collect();
                    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    let err = a.iter().zip(&b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
                    worst = worst.max(err / scale);
                    assert!(err <= 1e-12 * scale, "grid {grid:?} symmetry {symmetry:?} case {case}: error {err:e} of {scale:e}");
                }
                for i in 0..n {
                    assert_eq!(dense.diagonal[i], fft.diagonal[i]);
                }
            }
        }
        eprintln!("FFT against dense products: worst relative difference {worst:.2e}");
    }

    /// The transforms shared between two threads give the one-thread product and
    /// approximate inverse bit for bit (each row and column transform is the same
    /// computation wherever it runs), with every symmetry case, on a grid small enough
    /// that only the forced flag takes the two-thread path, with sources on the first
    /// four node rows only (the other rows' transforms pruned) and on all of them.
    #[test]
    fn two_threads_give_the_one_thread_product() {
        let mat = Material::new(70e9, 0.33).unwrap();
        for symmetry in [[false, false], [true, false], [false, true], [true, true]] {
            let surf = ContactSurface::half_space(
                [[0.0, 0.09], [0.0, 0.06]],
                [9, 6],
                Profile::Flat,
                symmetry,
            )
            .unwrap();
            let mut fft =
                HalfSpace::new(&surf, crate::halfspace::Constants::of(mat), symmetry, Choice::Fft)
                    .unwrap();
            let n = surf.len();
            let Storage::Fft(op) = &mut fft.storage else { unreachable!() };
            for part in [true, false] {
                // 10 nodes a row: node j lies on row j / 10.
                let z: Vec<f64> = (0..3 * n)
                    .map(|r| {
                        if part && (r / 3) / 10 > 3 {
                            0.0
                        } else {
                            ((r * 37 % 11) as f64 - 5.0) * 1e3
                        }
                    })
                    .collect();
                let mut results = vec![];
                for threaded in [false, true] {
                    op.threaded = threaded;
                    let (mut w, mut v) = (vec![0.0; 3 * n], vec![0.0; 3 * n]);
                    op.apply(&z, 1.0, &mut w, &mut op.scratch());
                    op.approximate_inverse(&z, &mut v, &mut op.scratch());
                    results.push((w, v));
                }
                assert!(
                    results[0].0.iter().any(|v| *v != 0.0),
                    "symmetry {symmetry:?}: a zero product tests nothing"
                );
                assert_eq!(
                    results[0], results[1],
                    "symmetry {symmetry:?}, sources on part of the grid: {part}"
                );
            }
        }
    }
}
