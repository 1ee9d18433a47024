//! Rough surfaces as contact profiles: height maps read from a plain grid (CSV or NumPy
//! `.npy`), sampled bilinearly at the contact nodes, and self-affine random surfaces
//! generated from a power spectrum, reproducible from a seed.
//!
//! A height map `h(x, y)` is the rough body's surface height towards the foundation
//! (asperity tops positive, m). Its gap is `max h - h(x, y)`, added to a smooth profile:
//! the foundation first touches the highest sample at indentation 0.
use crate::error::{invalid, Error, Result};
use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;
use std::path::Path;

/// Height-map files above this many bytes (1 GiB) are refused before they are read in
/// full: `file = "/dev/zero"` read 4.2 GB before running out of memory.
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// Heights `h[j][i]` at `(origin[0] + i spacing[0], origin[1] + j spacing[1])`, m.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightMap {
    pub origin: [f64; 2],
    pub spacing: [f64; 2],
    /// Samples along x and y.
    pub n: [usize; 2],
    /// Row-major: `h[i + n[0] j]`.
    pub h: Vec<f64>,
    max: f64,
}

impl HeightMap {
    pub fn new(
        origin: [f64; 2],
        spacing: [f64; 2],
        n: [usize; 2],
        h: Vec<f64>,
    ) -> Result<HeightMap> {
        if n[0] < 2 || n[1] < 2 || h.len() != n[0] * n[1] {
            return invalid!("heights", "a height map needs at least 2 x 2 samples and nx * ny heights, got {} x {} and {} heights", n[0], n[1], h.len());
        }
        if spacing.iter().any(|s| !(*s > 0.0 && s.is_finite()))
            || origin.iter().any(|o| !o.is_finite())
        {
            return invalid!("spacing", "height map spacing {spacing:?} must be positive and finite, origin {origin:?} finite");
        }
        if let Some(k) = h.iter().position(|v| !v.is_finite()) {
            // heights[row][column]
            let key = format!("heights[{}][{}]", k / n[0], k % n[0]);
            return Err(Error::NonFinite { key, value: h[k] });
        }
        let max = h.iter().copied().fold(f64::MIN, f64::max);
        Ok(HeightMap { origin, spacing, n, h, max })
    }

    /// Reads `path`: `.npy` (a 2-D array of little-endian f8 or f4, C order, rows along
    /// y) or CSV (rows of comma-separated heights, row j at y = origin + j hy).
    pub fn read(path: &Path, origin: [f64; 2], spacing: [f64; 2]) -> Result<HeightMap> {
        let bytes = crate::sizes::read_bounded(path, MAX_FILE_BYTES, "file", "a height map")?;
        let context = |e: Error| e.in_file(path);
        let (n, h) = if path.extension().is_some_and(|e| e == "npy") {
            parse_npy(&bytes)
        } else {
            parse_csv(&bytes)
        }
        .map_err(context)?;
        HeightMap::new(origin, spacing, n, h).map_err(context)
    }

    /// Writes the map as CSV (17 significant digits), rows along y.
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let mut s = String::with_capacity(self.h.len() * 24);
        for row in self.h.chunks(self.n[0]) {
            let line: Vec<String> = row.iter().map(|v| format!("{v:.17e}")).collect();
            s.push_str(&line.join(","));
            s.push('\n');
        }
        std::fs::write(path, s).map_err(|e| Error::io(path, e))
    }

    /// The largest sample (m).
    pub fn max(&self) -> f64 {
        self.max
    }

    /// The rectangle the samples span, `[[x0, x1], [y0, y1]]`.
    pub fn extent(&self) -> [[f64; 2]; 2] {
        std::array::from_fn(|d| {
            [self.origin[d], self.origin[d] + (self.n[d] - 1) as f64 * self.spacing[d]]
        })
    }

    /// Whether `(x, y)` lies on the map (within 1e-9 of a spacing).
    pub fn covers(&self, x: f64, y: f64) -> bool {
        let e = self.extent();
        [x, y].iter().enumerate().all(|(d, &c)| {
            c >= e[d][0] - 1e-9 * self.spacing[d] && c <= e[d][1] + 1e-9 * self.spacing[d]
        })
    }

    /// The bilinear interpolation of the samples at `(x, y)` (clamped onto the map:
    /// check `covers` first); at a sample, the sample itself.
    pub fn at(&self, x: f64, y: f64) -> f64 {
        let cell = |c: f64, d: usize| {
            let u = ((c - self.origin[d]) / self.spacing[d]).clamp(0.0, (self.n[d] - 1) as f64);
            let i = (u.floor() as usize).min(self.n[d] - 2);
            (i, u - i as f64)
        };
        let ((i, fx), (j, fy)) = (cell(x, 0), cell(y, 1));
        let v = |a: usize, b: usize| self.h[a + self.n[0] * b];
        (1.0 - fy) * ((1.0 - fx) * v(i, j) + fx * v(i + 1, j))
            + fy * ((1.0 - fx) * v(i, j + 1) + fx * v(i + 1, j + 1))
    }

    /// The gap of the roughness at `(x, y)`: `max h - h(x, y) >= 0`.
    pub fn gap(&self, x: f64, y: f64) -> f64 {
        self.max - self.at(x, y)
    }
}

fn parse_csv(bytes: &[u8]) -> Result<([usize; 2], Vec<f64>)> {
    let text =
        std::str::from_utf8(bytes).map_err(|_| Error::invalid("heights", "not UTF-8 text"))?;
    let mut h = vec![];
    let mut nx = 0;
    let mut ny = 0;
    for (j, line) in text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let row: Vec<&str> = line.split(',').collect();
        if ny == 0 {
            nx = row.len();
        } else if row.len() != nx {
            return invalid!(
                "heights",
                "line {}: {} values, the first row has {nx}: the grid must be rectangular",
                j + 1,
                row.len()
            );
        }
        for (i, v) in row.iter().enumerate() {
            h.push(v.trim().parse::<f64>().map_err(|_| {
                Error::invalid(
                    "heights",
                    format!("line {}, column {}: {:?} is not a number", j + 1, i + 1, v.trim()),
                )
            })?);
        }
        ny += 1;
    }
    Ok(([nx, ny], h))
}

/// NumPy's format 1.0-3.0: magic, version, header length, a Python dict header, data.
fn parse_npy(b: &[u8]) -> Result<([usize; 2], Vec<f64>)> {
    if b.len() < 10 || &b[..6] != b"\x93NUMPY" {
        return invalid!("npy", "not a NumPy .npy file (no \\x93NUMPY magic)");
    }
    let (len, start) = if b[6] == 1 {
        (u16::from_le_bytes([b[8], b[9]]) as usize, 10)
    } else if b.len() >= 12 {
        (u32::from_le_bytes([b[8], b[9], b[10], b[11]]) as usize, 12)
    } else {
        return invalid!("npy", "truncated .npy header");
    };
    let header = b
        .get(start..start + len)
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or_else(|| Error::invalid("npy", "truncated .npy header"))?;
    let field =
        |key: &str| {
            header.split(&format!("'{key}':")).nth(1).map(str::trim).ok_or_else(|| {
                Error::invalid("npy", format!(".npy header lacks '{key}': {header}"))
            })
        };
    let descr = field("descr")?;
    let size = if descr.starts_with("'<f8'") {
        8
    } else if descr.starts_with("'<f4'") {
        4
    } else {
        return invalid!(
            "npy",
            ".npy dtype {} is not little-endian float64 or float32",
            descr.split(',').next().unwrap_or("")
        );
    };
    if field("fortran_order")?.starts_with("True") {
        return invalid!(
            "npy",
            ".npy array is in Fortran order: save it in C order (rows along y)"
        );
    }
    let shape = field("shape")?;
    let dims: Vec<usize> = shape
        .trim_start_matches('(')
        .split(')')
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| {
            Error::invalid("npy", format!(".npy shape {shape} is not a tuple of sizes"))
        })?;
    let [ny, nx] = dims[..] else {
        return invalid!(
            "npy",
            ".npy array has shape {dims:?}: a height map is 2-D (rows along y)"
        );
    };
    let data = &b[start + len..];
    if data.len() != nx.saturating_mul(ny).saturating_mul(size) {
        return invalid!(
            "npy",
            ".npy data holds {} bytes, shape ({ny}, {nx}) of {size}-byte floats needs {}",
            data.len(),
            nx * ny * size
        );
    }
    let h = if size == 8 {
        data.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect()
    } else {
        data.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap()) as f64).collect()
    };
    Ok(([nx, ny], h))
}

/// A self-affine random surface: power spectrum `C(q) ∝ q^(-2 (1 + H))` for
/// `q_low <= |q| <= q_high` (rad/m), zero elsewhere, Gaussian amplitudes, scaled to
/// the requested rms height or rms slope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelfAffine {
    /// Hurst exponent, 0 < H < 1.
    pub hurst: f64,
    pub rms: Rms,
    pub q_low: f64,
    pub q_high: f64,
    pub seed: u64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rms {
    /// Root mean square of `h - mean h` (m).
    Height(f64),
    /// Root mean square of `|grad h|` by periodic central differences on the grid.
    Slope(f64),
}

impl SelfAffine {
    pub fn validate(&self) -> Result<()> {
        let rms = match self.rms {
            Rms::Height(r) | Rms::Slope(r) => r,
        };
        let valid = self.hurst > 0.0
            && self.hurst < 1.0
            && rms > 0.0
            && rms.is_finite()
            && self.q_low > 0.0
            && self.q_high > self.q_low
            && self.q_high.is_finite();
        if !valid {
            return invalid!("spectrum", "self-affine surface: need 0 < hurst < 1 (got {}), rms > 0 (got {rms}), 0 < q_low < q_high finite (got {}, {})", self.hurst, self.q_low, self.q_high);
        }
        Ok(())
    }

    /// The surface on an `n[0] x n[1]` periodic grid of `spacing` starting at `origin`.
    /// The grid must resolve the spectrum: `q_high` at most the Nyquist wavenumber
    /// `pi / h`, `q_low` at least the grid's fundamental `2 pi / L`.
    pub fn generate(
        &self,
        origin: [f64; 2],
        spacing: [f64; 2],
        n: [usize; 2],
    ) -> Result<HeightMap> {
        self.validate()?;
        if n[0] < 4 || n[1] < 4 {
            return invalid!(
                "samples",
                "a generated surface needs at least 4 x 4 samples, got {n:?}"
            );
        }
        crate::sizes::require(
            "samples",
            &format!("a generated surface of {} x {} samples", n[0], n[1]),
            crate::sizes::product("samples", crate::sizes::product("samples", n[0], n[1])?, 48)?
                as u64,
        )?;
        let nyquist = std::f64::consts::PI / spacing[0].max(spacing[1]);
        let fundamental =
            2.0 * std::f64::consts::PI / (n[0] as f64 * spacing[0]).min(n[1] as f64 * spacing[1]);
        if self.q_high > nyquist * (1.0 + 1e-12) || self.q_low < fundamental * (1.0 - 1e-12) {
            return invalid!("spectrum", "self-affine surface: the grid resolves wavenumbers {fundamental:.4e} to {nyquist:.4e} rad/m, the spectrum asks for {:.4e} to {:.4e}",
                self.q_low, self.q_high
            );
        }
        let (nx, ny) = (n[0], n[1]);
        let mut rng = SplitMix(self.seed);
        let mut field: Vec<Complex64> =
            (0..nx * ny).map(|_| Complex64::new(rng.gaussian(), 0.0)).collect();
        fft2(&mut field, nx, ny, false);
        let q = |k: usize, m: usize, h: f64| {
            let k = if k <= m / 2 { k as f64 } else { k as f64 - m as f64 };
            2.0 * std::f64::consts::PI * k / (m as f64 * h)
        };
        for j in 0..ny {
            for i in 0..nx {
                let qq = q(i, nx, spacing[0]).hypot(q(j, ny, spacing[1]));
                let amp = if qq >= self.q_low && qq <= self.q_high {
                    qq.powf(-(1.0 + self.hurst))
                } else {
                    0.0
                };
                field[i + nx * j] *= amp;
            }
        }
        fft2(&mut field, nx, ny, true);
        let mut h: Vec<f64> = field.iter().map(|c| c.re).collect();
        let mean = h.iter().sum::<f64>() / h.len() as f64;
        h.iter_mut().for_each(|v| *v -= mean);
        let now = match self.rms {
            Rms::Height(_) => rms_height(&h),
            Rms::Slope(_) => rms_slope(&h, n, spacing),
        };
        let want = match self.rms {
            Rms::Height(r) | Rms::Slope(r) => r,
        };
        if !(now > 0.0) {
            return invalid!(
                "spectrum",
                "self-affine surface: no Fourier mode of the grid lies in [{}, {}] rad/m",
                self.q_low,
                self.q_high
            );
        }
        h.iter_mut().for_each(|v| *v *= want / now);
        HeightMap::new(origin, spacing, n, h)
    }
}

/// The rms of `h - mean h`.
pub fn rms_height(h: &[f64]) -> f64 {
    let mean = h.iter().sum::<f64>() / h.len() as f64;
    (h.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / h.len() as f64).sqrt()
}

/// The rms of `|grad h|` by periodic central differences.
pub fn rms_slope(h: &[f64], n: [usize; 2], spacing: [f64; 2]) -> f64 {
    let (nx, ny) = (n[0], n[1]);
    let mut s = 0.0;
    for j in 0..ny {
        for i in 0..nx {
            let dx =
                (h[(i + 1) % nx + nx * j] - h[(i + nx - 1) % nx + nx * j]) / (2.0 * spacing[0]);
            let dy =
                (h[i + nx * ((j + 1) % ny)] - h[i + nx * ((j + ny - 1) % ny)]) / (2.0 * spacing[1]);
            s += dx * dx + dy * dy;
        }
    }
    (s / (nx * ny) as f64).sqrt()
}

/// In-place 2-D FFT of a row-major `nx x ny` field (inverse scaled by 1 / (nx ny)).
pub fn fft2(a: &mut [Complex64], nx: usize, ny: usize, inverse: bool) {
    let mut planner = FftPlanner::<f64>::new();
    let (fx, fy) = if inverse {
        (planner.plan_fft_inverse(nx), planner.plan_fft_inverse(ny))
    } else {
        (planner.plan_fft_forward(nx), planner.plan_fft_forward(ny))
    };
    for row in a.chunks_mut(nx) {
        fx.process(row);
    }
    let mut col = vec![Complex64::new(0.0, 0.0); ny];
    for i in 0..nx {
        (0..ny).for_each(|j| col[j] = a[i + nx * j]);
        fy.process(&mut col);
        (0..ny).for_each(|j| a[i + nx * j] = col[j]);
    }
    if inverse {
        let s = 1.0 / (nx * ny) as f64;
        a.iter_mut().for_each(|v| *v *= s);
    }
}

/// SplitMix64 with Box–Muller normals: reproducible from the seed on every platform.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        ((self.next() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gaussian(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The radially averaged power spectrum of a periodic map: (q, mean |H(q)|^2) per
    /// ring of width dq.
    fn radial_psd(m: &HeightMap) -> Vec<(f64, f64)> {
        let [nx, ny] = m.n;
        let mut a: Vec<Complex64> = m.h.iter().map(|v| Complex64::new(*v, 0.0)).collect();
        fft2(&mut a, nx, ny, false);
        let dq = 2.0 * std::f64::consts::PI / (nx as f64 * m.spacing[0]);
        let mut rings = vec![(0.0, 0usize); nx];
        for j in 0..ny {
            for i in 0..nx {
                let k =
                    |k: usize, n: usize| if k <= n / 2 { k as f64 } else { k as f64 - n as f64 };
                let q = dq * k(i, nx).hypot(k(j, ny));
                let r = (q / dq).round() as usize;
                if r > 0 && r < rings.len() {
                    rings[r].0 += a[i + nx * j].norm_sqr();
                    rings[r].1 += 1;
                }
            }
        }
        rings
            .iter()
            .enumerate()
            .filter(|(_, (_, c))| *c > 0)
            .map(|(r, (s, c))| (r as f64 * dq, s / *c as f64))
            .collect()
    }

    #[test]
    fn generated_spectrum_has_the_requested_slope_and_rms() {
        // 256^2 grid, 1 um spacing; spectrum from 4 to 64 times the fundamental.
        let (n, h) = (256usize, 1e-6);
        let q0 = 2.0 * std::f64::consts::PI / (n as f64 * h);
        for hurst in [0.3, 0.8] {
            let s = SelfAffine {
                hurst,
                rms: Rms::Height(1e-7),
                q_low: 4.0 * q0,
                q_high: 64.0 * q0,
                seed: 42,
            };
            let m = s.generate([0.0, 0.0], [h, h], [n, n]).unwrap();
            assert!((rms_height(&m.h) / 1e-7 - 1.0).abs() < 1e-12, "rms height exact by scaling");
            // Least-squares slope of log PSD against log q inside the band (excluding its
            // edge rings): -2 (1 + H) within 0.1 (256^2 samples: about 40 000 modes, so the
            // ring means scatter by a few per cent).
            let pts: Vec<(f64, f64)> = radial_psd(&m)
                .into_iter()
                .filter(|(q, _)| *q >= 5.0 * q0 && *q <= 60.0 * q0)
                .map(|(q, p)| (q.ln(), p.ln()))
                .collect();
            let (mx, my) = (
                pts.iter().map(|p| p.0).sum::<f64>() / pts.len() as f64,
                pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64,
            );
            let slope = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
                / pts.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
            println!("H = {hurst}: PSD slope {slope:.4} (expected {:.4})", -2.0 * (1.0 + hurst));
            assert!(
                (slope + 2.0 * (1.0 + hurst)).abs() < 0.1,
                "H = {hurst}: PSD slope {slope}, expected {}",
                -2.0 * (1.0 + hurst)
            );
            // Nothing outside the band.
            let outside: f64 = radial_psd(&m)
                .iter()
                .filter(|(q, _)| *q < 3.5 * q0 || *q > 66.0 * q0)
                .map(|p| p.1)
                .sum();
            let inside: f64 = radial_psd(&m).iter().map(|p| p.1).sum();
            assert!(outside < 1e-20 * inside, "power outside the band: {outside} of {inside}");
        }
        let slope = SelfAffine {
            hurst: 0.8,
            rms: Rms::Slope(0.1),
            q_low: 4.0 * q0,
            q_high: 64.0 * q0,
            seed: 1,
        }
        .generate([0.0, 0.0], [h, h], [n, n])
        .unwrap();
        assert!((rms_slope(&slope.h, slope.n, slope.spacing) / 0.1 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn generation_is_reproducible_from_the_seed() {
        let s = SelfAffine {
            hurst: 0.7,
            rms: Rms::Height(1e-6),
            q_low: 2.0 * std::f64::consts::PI / 32e-6,
            q_high: 2.0 * std::f64::consts::PI / 4e-6,
            seed: 9,
        };
        let a = s.generate([0.0, 0.0], [1e-6, 1e-6], [32, 32]).unwrap();
        assert_eq!(a, s.generate([0.0, 0.0], [1e-6, 1e-6], [32, 32]).unwrap());
        assert_ne!(
            a.h,
            SelfAffine { seed: 10, ..s }.generate([0.0, 0.0], [1e-6, 1e-6], [32, 32]).unwrap().h
        );
        let e = SelfAffine { q_high: 1e7, ..s }
            .generate([0.0, 0.0], [1e-6, 1e-6], [32, 32])
            .unwrap_err();
        assert!(e.to_string().contains("the grid resolves"), "{e}");
        assert!(SelfAffine { hurst: 1.2, ..s }.validate().is_err());
    }

    #[test]
    fn bilinear_sampling_and_the_gap() {
        // h = 2 x + 3 y (bilinear data is reproduced exactly).
        let (nx, ny) = (4, 3);
        let h: Vec<f64> = (0..ny)
            .flat_map(|j| (0..nx).map(move |i| 2.0 * (0.1 * i as f64) + 3.0 * (0.2 * j as f64)))
            .collect();
        let m = HeightMap::new([0.0, 0.0], [0.1, 0.2], [nx, ny], h).unwrap();
        for (x, y) in [(0.0, 0.0), (0.05, 0.1), (0.3, 0.4), (0.123, 0.321)] {
            assert!((m.at(x, y) - (2.0 * x + 3.0 * y)).abs() < 1e-14, "({x}, {y})");
        }
        assert!((m.gap(0.3, 0.4) - 0.0).abs() < 1e-15 && (m.gap(0.0, 0.0) - 1.8).abs() < 1e-15);
        assert!(m.covers(0.3, 0.4) && !m.covers(0.31, 0.0) && !m.covers(0.0, -0.01));
        assert_eq!(m.extent(), [[0.0, 0.30000000000000004], [0.0, 0.4]]);
    }

    #[test]
    fn reads_csv_and_npy_and_refuses_bad_files() {
        let dir = std::env::temp_dir().join(format!("fretting-roughness-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // An endless file is read up to the limit only.
        let e = crate::sizes::read_bounded(Path::new("/dev/zero"), 1 << 20, "file", "a height map")
            .unwrap_err();
        assert_eq!(e.key(), Some("file"), "{e}");
        let m = HeightMap::new(
            [0.0, 0.0],
            [1e-6, 2e-6],
            [3, 2],
            vec![1e-7, 2e-7, 3e-7, -1e-7, 0.0, 5e-8],
        )
        .unwrap();
        let csv = dir.join("h.csv");
        m.write_csv(&csv).unwrap();
        assert_eq!(HeightMap::read(&csv, [0.0, 0.0], [1e-6, 2e-6]).unwrap(), m);
        // A .npy of the same heights as numpy.save writes it (format 1.0, '<f8', C order).
        let header = "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }";
        let mut npy = b"\x93NUMPY\x01\x00".to_vec();
        let pad = 64 - (10 + header.len() + 1) % 64;
        let full = format!("{header}{}\n", " ".repeat(pad));
        npy.extend_from_slice(&(full.len() as u16).to_le_bytes());
        npy.extend_from_slice(full.as_bytes());
        m.h.iter().for_each(|v| npy.extend_from_slice(&v.to_le_bytes()));
        let p = dir.join("h.npy");
        std::fs::write(&p, &npy).unwrap();
        assert_eq!(HeightMap::read(&p, [0.0, 0.0], [1e-6, 2e-6]).unwrap(), m);
        let bad = |name: &str, text: &str, want: &str| {
            let f = dir.join(name);
            std::fs::write(&f, text).unwrap();
            let e = HeightMap::read(&f, [0.0, 0.0], [1e-6, 1e-6]).unwrap_err();
            assert!(matches!(&e, Error::InFile { path, .. } if path == &f), "{name}: {e}");
            assert_eq!(e.key(), Some(want), "{name}: {e}");
        };
        bad("ragged.csv", "1,2,3\n4,5\n", "heights");
        bad("nan.csv", "1,2\nnan,4\n", "heights[1][0]");
        bad("word.csv", "1,2\nx,4\n", "heights");
        bad("one.csv", "1,2,3\n", "heights");
        bad("text.npy", "hello", "npy");
        let mut short = npy.clone();
        short.truncate(npy.len() - 8);
        std::fs::write(dir.join("short.npy"), &short).unwrap();
        let e = HeightMap::read(&dir.join("short.npy"), [0.0, 0.0], [1e-6, 1e-6]).unwrap_err();
        assert_eq!(e.key(), Some("npy"), "{e}");
        let e = HeightMap::read(&dir.join("missing.csv"), [0.0, 0.0], [1e-6, 1e-6]).unwrap_err();
        assert!(matches!(&e, Error::Io { path, .. } if path.ends_with("missing.csv")), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
