//! `W` of a periodic half-space surface: the contact grid is one period (`n_x h_x` by
//! `n_y h_y`, no node repeated) of a surface repeated in x and y, as in Tamaas and in
//! Westergaard's problem. The product `W P` is a two-dimensional DFT of the nodal
//! forces times the Fourier transforms of the point-force kernels (Boussinesq–Cerruti,
//! `halfspace::Constants`): for `q ≠ 0`, `K_nn = 2π nn / q`, `K_tt = 2π (t1 / q + t2
//! q_y² / q³)`, `K_oo = 2π (t1 / q + t2 q_x² / q³)`, `K_xy = -2π t2 q_x q_y / q³` and the
//! coupling `K_xn = -2π i coup q_x / q²` (likewise y), divided by the cell area (the
//! lattice of point forces has Fourier coefficients `P̃ / (N A)`). The mean (`q = 0`)
//! has no compliance: a uniform pressure on a periodic half-space sinks it without
//! bound, so the mean is fixed by the prescribed normal force (force control: the
//! foundation's position is the unknown that carries it).
use super::fft::Scratch;
use super::Constants;
use crate::error::{invalid, Result};
use crate::surface::ContactSurface;
use realfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

pub struct PeriodicOperator {
    nx: usize,
    ny: usize,
    /// Kernel spectra per unit nodal force, normalised for the inverse: nn, tt, oo, xn, yn, xy.
    kernels: [Vec<Complex64>; 6],
    /// The diagonal block of W (the same at every node).
    pub diagonal: [[f64; 3]; 3],
    /// `approximate_inverse`'s spectra per component n, t, o (`fft::floored_inverse`;
    /// the mean mode by the diagonal).
    inverse_spectra: [Vec<f64>; 3],
    fx: Arc<dyn Fft<f64>>,
    ix: Arc<dyn Fft<f64>>,
    fy: Arc<dyn Fft<f64>>,
    iy: Arc<dyn Fft<f64>>,
}

impl PeriodicOperator {
    /// The operator of one period `surface` (a uniform grid, `ContactSurface::periodic`).
    pub fn new(surface: &ContactSurface, k: Constants) -> Result<PeriodicOperator> {
        let [nx, ny] = surface.grid;
        if nx < 2 || ny < 2 || surface.len() != nx * ny {
            return invalid!("grid", "a periodic half-space needs a grid of at least 2 x 2 nodes");
        }
        let (hx, hy) = (surface.st[1][0] - surface.st[0][0], surface.st[nx][1] - surface.st[0][1]);
        let area = hx * hy;
        let (lx, ly) = (nx as f64 * hx, ny as f64 * hy);
        let n = nx * ny;
        let zero = Complex64::new(0.0, 0.0);
        let mut kernels: [Vec<Complex64>; 6] = std::array::from_fn(|_| vec![zero; n]);
        let two_pi = 2.0 * std::f64::consts::PI;
        let wave = |k: usize, len: usize, l: f64| {
            two_pi * (if 2 * k < len { k as f64 } else { k as f64 - len as f64 }) / l
        };
        let norm = 1.0 / (n as f64 * area);
        for b in 0..ny {
            for a in 0..nx {
                let (qx, qy) = (wave(a, nx, lx), wave(b, ny, ly));
                let q = qx.hypot(qy);
                if q == 0.0 {
                    continue;
                }
                let f = a + nx * b;
                let re = |v: f64| Complex64::new(v * norm, 0.0);
                kernels[0][f] = re(two_pi * k.nn / q);
                kernels[1][f] = re(two_pi * (k.t1 / q + k.t2 * qy * qy / q.powi(3)));
                kernels[2][f] = re(two_pi * (k.t1 / q + k.t2 * qx * qx / q.powi(3)));
                kernels[3][f] = Complex64::new(0.0, -two_pi * k.coup * qx / (q * q) * norm);
                kernels[4][f] = Complex64::new(0.0, -two_pi * k.coup * qy / (q * q) * norm);
                kernels[5][f] = re(-two_pi * k.t2 * qx * qy / q.powi(3));
            }
        }
        // The diagonal block: the mean of each (real, even) kernel over the spectrum.
        let mean = |c: usize| kernels[c].iter().map(|v| v.re).sum::<f64>();
        let diagonal = [[mean(0), 0.0, 0.0], [0.0, mean(1), mean(5)], [0.0, mean(5), mean(2)]];
        let scale = 1.0 / (n as f64 * n as f64);
        let inverse_spectra = std::array::from_fn(|c| {
            let mut d = super::fft::floored_inverse(&kernels[c], scale);
            d[0] = scale * n as f64 / diagonal[c][c];
            d
        });
        let mut planner = FftPlanner::new();
        Ok(PeriodicOperator {
            nx,
            ny,
            kernels,
            diagonal,
            inverse_spectra,
            fx: planner.plan_fft_forward(nx),
            ix: planner.plan_fft_inverse(nx),
            fy: planner.plan_fft_forward(ny),
            iy: planner.plan_fft_inverse(ny),
        })
    }

    /// Buffers for this operator's products (the three spectra).
    pub fn scratch(&self) -> Scratch {
        let zeros = || vec![Complex64::new(0.0, 0.0); self.nx * self.ny];
        Scratch { source: [zeros(), zeros(), zeros()], ..Scratch::default() }
    }

    /// The 2-D transform of `g` (x fastest) in place, forward or inverse (unnormalised).
    fn transform(&self, g: &mut [Complex64], forward: bool) {
        let (fx, fy) = if forward { (&self.fx, &self.fy) } else { (&self.ix, &self.iy) };
        for row in g.chunks_mut(self.nx) {
            fx.process(row);
        }
        let mut col = vec![Complex64::new(0.0, 0.0); self.ny];
        for a in 0..self.nx {
            (0..self.ny).for_each(|b| col[b] = g[a + self.nx * b]);
            fy.process(&mut col);
            (0..self.ny).for_each(|b| g[a + self.nx * b] = col[b]);
        }
    }

    /// `out += sign W z` for `z` of 3 components per node.
    pub fn apply(&self, z: &[f64], sign: f64, out: &mut [f64], scratch: &mut Scratch) {
        let s = &mut scratch.source;
        let n = self.nx * self.ny;
        for (c, g) in s.iter_mut().enumerate() {
            (0..n).for_each(|j| g[j] = Complex64::new(z[3 * j + c], 0.0));
            self.transform(g, true);
        }
        let [nn, tt, oo, xn, yn, xy] = &self.kernels;
        for f in 0..n {
            let src = [s[0][f], s[1][f], s[2][f]];
            let u = super::fft::combine([nn[f], tt[f], oo[f], xn[f], yn[f], xy[f]], src);
            (0..3).for_each(|r| s[r][f] = u[r]);
        }
        for (r, g) in s.iter_mut().enumerate() {
            self.transform(g, false);
            (0..n).for_each(|i| out[3 * i + r] += sign * g[i].re);
        }
    }

    /// An approximate inverse for preconditioning: each component divided by its own
    /// kernel (coupling left out), the mean mode by the diagonal.
    pub fn approximate_inverse(&self, u: &[f64], out: &mut [f64], scratch: &mut Scratch) {
        let s = &mut scratch.source;
        let n = self.nx * self.ny;
        for c in 0..3 {
            let g = &mut s[c];
            (0..n).for_each(|j| g[j] = Complex64::new(u[3 * j + c], 0.0));
            self.transform(g, true);
            for (v, d) in g.iter_mut().zip(&self.inverse_spectra[c]) {
                *v *= d;
            }
            self.transform(g, false);
            (0..n).for_each(|j| out[3 * j + c] = g[j].re);
        }
    }
}
