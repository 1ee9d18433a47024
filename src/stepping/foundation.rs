//! The foundation's motion at each contact node. By default the foundation moves
//! along each node's own frame: (d_n, d_t, d_o) close the node's gap by d_n and move
//! the foundation by (d_t, d_o) along its (t, o), which is a rigid translation only where
//! the frames are one. With a frame of its own (`Solver::set_foundation_frame`: rows
//! (N, T, O) in global coordinates, N the body's outward normal it faces) the
//! foundation moves rigidly by `Δ = -d_n N + d_t T + d_o O`, and node i sees
//! `M_i d`: the gap closed by `-n_i·Δ`, the foundation moved by `t_i·Δ`, `o_i·Δ`.
use super::{unturned, Solver, SHIFT_SIGN};
use crate::error::{check_finite, invalid, Result};
use crate::state::State;
use crate::surface::{cross, dot};

/// How far from orthonormal a foundation frame may be (round-off of its three rows).
const ORTHONORMAL: f64 = 1e-9;

impl Solver {
    /// The foundation's own frame, rows (N, T, O) in global coordinates (orthonormal,
    /// right-handed), or None: along each node's own frame (the default).
    pub fn set_foundation_frame(&mut self, frame: Option<[[f64; 3]; 3]>) -> Result<()> {
        let Some(f) = frame else {
            self.foundation_map = None;
            return Ok(());
        };
        check_finite("foundation_frame", f.as_flattened())?;
        for a in 0..3 {
            for b in 0..3 {
                let want = if a == b { 1.0 } else { 0.0 };
                if (dot(f[a], f[b]) - want).abs() > ORTHONORMAL {
                    return invalid!("foundation_frame", "the foundation's frame (N, T, O) must be orthonormal: row {a} . row {b} = {}", dot(f[a], f[b]));
                }
            }
        }
        if dot(cross(f[0], f[1]), f[2]) < 0.0 {
            return invalid!(
                "foundation_frame",
                "the foundation's frame must be right-handed: O = N x T"
            );
        }
        let map = (0..self.n_nodes())
            .map(|i| {
                // In the bulk's frame (n, t', o'); its tangential rows back in the caller's.
                let [bn, bt, bo] = self.bulk.frame(i);
                let m: [[f64; 3]; 3] = [
                    [dot(bn, f[0]), -dot(bn, f[1]), -dot(bn, f[2])],
                    [-dot(bt, f[0]), dot(bt, f[1]), dot(bt, f[2])],
                    [-dot(bo, f[0]), dot(bo, f[1]), dot(bo, f[2])],
                ];
                let mut caller = m;
                for k in 0..3 {
                    [caller[1][k], caller[2][k]] = unturned(self.turns[i], [m[1][k], m[2][k]]);
                }
                caller
            })
            .collect();
        self.foundation_map = Some(map);
        Ok(())
    }

    /// At node i the foundation at `d` (its frame's d_n, d_t, d_o): the gap closed, and
    /// its motion along the node's t and o (the caller's frame).
    pub(super) fn foundation_at(&self, i: usize, d: [f64; 3]) -> [f64; 3] {
        match &self.foundation_map {
            None => d,
            Some(m) => std::array::from_fn(|a| (0..3).map(|k| m[i][a][k] * d[k]).sum()),
        }
    }

    /// At node i the body-side shift per unit β_k = SHIFT_SIGN[k] d_k of a force-driven
    /// direction k (the caller's frame): the foundation's motion reversed in t and o.
    pub(super) fn driven_shift(&self, i: usize, k: usize) -> [f64; 3] {
        let mut e = [0.0; 3];
        e[k] = SHIFT_SIGN[k];
        let [c, t, o] = self.foundation_at(i, e);
        [c, -t, -o]
    }

    /// The force the rig applies along each direction of the foundation at the state `s`
    /// (N): the one a force drive prescribes. Along each node's own frame `sum P_n`,
    /// `-sum P_t`, `-sum P_o`.
    pub fn rig_force(&self, s: &State) -> [f64; 3] {
        let mut f = [0.0; 3];
        for i in 0..self.n_nodes() {
            for (k, fk) in f.iter_mut().enumerate() {
                let v = self.driven_shift(i, k);
                *fk += SHIFT_SIGN[k] * (0..3).map(|a| v[a] * s.p[3 * i + a]).sum::<f64>();
            }
        }
        f
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_foundation_frame_must_be_orthonormal_and_right_handed() {
        let text = "title = \"block\"\n[body]\nyoung = 210e9\npoisson = 0.3\n\
            mesh.x = { segments = [{ to = 0.1, elements = 1 }] }\n\
            mesh.y = { segments = [{ to = 0.1, elements = 1 }] }\n\
            mesh.z = { segments = [{ to = 0.1, elements = 1 }] }\n\
            supports = [{ face = \"zmin\", kind = \"fixed\" }]\n\
            [contact]\nregion = [[0.0, 0.1], [0.0, 0.1]]\nprofile = { kind = \"flat\" }\nmu = 0.3\n\
            [[program]]\nkind = \"ramp\"\nincrements = 1\nindentation = 1e-5\n";
        let scene = crate::scene::Scene::parse(text).unwrap();
        let mut s = scene.model.solver(scene.tribology, scene.options).unwrap();
        let skew = [[0.0, 0.0, 1.0], [1.0, 0.1, 0.0], [0.0, 1.0, 0.0]];
        let left = [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]];
        let nan = [[f64::NAN, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        for f in [skew, left, nan] {
            let e = s.set_foundation_frame(Some(f)).unwrap_err();
            assert!(e.to_string().contains("foundation_frame"), "{e}");
        }
        assert!(s.foundation_map.is_none());
        // The nodes' own frame as the foundation's: the identity map.
        s.set_foundation_frame(Some([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])).unwrap();
        for i in 0..s.n_nodes() {
            assert_eq!(s.foundation_at(i, [1.0, 2.0, 3.0]), [1.0, 2.0, 3.0]);
        }
    }
}
