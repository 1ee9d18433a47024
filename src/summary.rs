//! The surface's scalars, computed in one place for every output (history.csv,
//! summary.txt, `FrettingInfo`, the FMU's outputs).
use crate::laws::Status;
use crate::state::State;

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SurfaceSummary {
    /// Resultant contact force, the sum over nodes of (P_n, P_t, P_o) in the frames (N).
    pub force: [f64; 3],
    /// Largest `P_n / I_i` (Pa), and the contact node where it is.
    pub max_pressure: f64,
    pub max_pressure_node: usize,
    /// Area of the nodes in contact (`P_n / I_i > CONTACT_THRESHOLD` times the largest
    /// pressure) and of the sticking ones, `sum I_i` (m^2).
    pub contact_area: f64,
    pub stick_area: f64,
    /// Worn volume `sum I_i w_i` (m^3) and the largest wear gap (m).
    pub worn_volume: f64,
    pub max_wear: f64,
    /// Friction work of the last increment and in total (J).
    pub dissipation_step: f64,
    pub dissipation_total: f64,
    /// Nodes open, sticking and slipping.
    pub open: usize,
    pub stick: usize,
    pub slip: usize,
    /// Nodes in contact on the patch's edge (`ContactSurface::edge`): the contact may
    /// be cut off by the patch, the forces too small.
    pub edge_contact: usize,
}

/// A node is in contact when its pressure exceeds this fraction of the largest one:
/// converged forces of open nodes are round-off of the largest (1e-16 to 1e-12 of it)
/// and must not flicker in and out of the contact area.
pub const CONTACT_THRESHOLD: f64 = 1e-9;

impl SurfaceSummary {
    /// The summary of `state` on a surface of node weights `weights` (m^2) whose
    /// nodes `edge` lie on the patch's edge.
    pub fn of(state: &State, weights: &[f64], edge: &[bool]) -> SurfaceSummary {
        let mut s = SurfaceSummary {
            dissipation_step: state.last.dissipation,
            dissipation_total: state.dissipation,
            ..Default::default()
        };
        for (i, w) in weights.iter().enumerate() {
            if state.p[3 * i] / w > s.max_pressure {
                (s.max_pressure, s.max_pressure_node) = (state.p[3 * i] / w, i);
            }
        }
        for (i, &w) in weights.iter().enumerate() {
            let p = &state.p[3 * i..3 * i + 3];
            for a in 0..3 {
                s.force[a] += p[a];
            }
            if s.in_contact(p[0], w) {
                s.contact_area += w;
                s.edge_contact += edge[i] as usize;
            }
            s.worn_volume += state.wear[i] * w;
            s.max_wear = s.max_wear.max(state.wear[i]);
            match state.status[i] {
                Status::Open => s.open += 1,
                Status::Stick => {
                    s.stick += 1;
                    s.stick_area += w;
                }
                Status::Slip => s.slip += 1,
            }
        }
        s
    }

    /// Whether a node of normal force `p_n` (N) and weight `weight` (m^2) is in contact:
    /// its pressure above `CONTACT_THRESHOLD` times this summary's largest.
    pub fn in_contact(&self, p_n: f64, weight: f64) -> bool {
        self.max_pressure > 0.0 && p_n / weight > CONTACT_THRESHOLD * self.max_pressure
    }
}

/// The contact's clusters and the worn surface, for rough contacts and running-in.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Topography {
    /// Connected groups of nodes in contact (`SurfaceSummary::in_contact`), neighbours
    /// along the grid's rows and columns (a periodic grid's wrap-around is not joined).
    pub clusters: usize,
    /// The rms of the worn surface about its mean, area-weighted over the patch: the
    /// heights `-(roughness + w)` (m; the smooth profile left out).
    pub worn_rms: f64,
}

impl Topography {
    pub fn of(
        surface: &crate::surface::ContactSurface,
        state: &State,
        summary: &SurfaceSummary,
    ) -> Topography {
        let n = surface.len();
        let [ns, nt] = surface.grid;
        let contact: Vec<bool> =
            (0..n).map(|i| summary.in_contact(state.p[3 * i], surface.weights[i])).collect();
        let mut seen = vec![false; n];
        let mut clusters = 0;
        if ns * nt == n {
            for start in 0..n {
                if !contact[start] || seen[start] {
                    continue;
                }
                clusters += 1;
                seen[start] = true;
                let mut stack = vec![start];
                while let Some(i) = stack.pop() {
                    let (a, b) = (i % ns, i / ns);
                    let neighbours = [
                        (a > 0).then(|| i - 1),
                        (a + 1 < ns).then(|| i + 1),
                        (b > 0).then(|| i - ns),
                        (b + 1 < nt).then(|| i + ns),
                    ];
                    for j in neighbours.into_iter().flatten() {
                        if contact[j] && !seen[j] {
                            seen[j] = true;
                            stack.push(j);
                        }
                    }
                }
            }
        }
        let area: f64 = surface.weights.iter().sum();
        let height = |i: usize| -(surface.roughness[i] + state.wear[i]);
        let mean = (0..n).map(|i| surface.weights[i] * height(i)).sum::<f64>() / area;
        let worn_rms =
            ((0..n).map(|i| surface.weights[i] * (height(i) - mean).powi(2)).sum::<f64>() / area)
                .sqrt();
        Topography { clusters, worn_rms }
    }
}

#[cfg(test)]
mod topography_tests {
    use super::*;

    /// On a 5 x 4 grid, contact at nodes {0, 1, 5}, {7} (it touches 1 only diagonally)
    /// and {13, 14, 19} is three clusters. The worn surface's rms: uniform wear leaves
    /// a flat surface at rms 0; wear w on the area fraction f (the two left columns) gives
    /// w sqrt(f (1 - f)), the rms of a two-level surface.
    #[test]
    fn clusters_and_worn_rms() {
        let surface = crate::surface::ContactSurface::half_space(
            [[0.0, 4.0], [0.0, 3.0]],
            [4, 3],
            crate::surface::Profile::Flat,
            [false, false],
        )
        .unwrap();
        let model = crate::model::Model::half_space(
            surface.clone(),
            crate::fe::Material::steel(),
            [false, false],
            crate::halfspace::Choice::Dense,
        );
        let mut state = model
            .solver(crate::stepping::Tribology { mu: 0.0, wear: 0.0 }, Default::default())
            .unwrap()
            .state()
            .clone();
        for i in [0, 1, 5, 7, 13, 14, 19] {
            state.p[3 * i] = surface.weights[i];
        }
        let summary = SurfaceSummary::of(&state, &surface.weights, &surface.edge);
        assert_eq!(Topography::of(&surface, &state, &summary).clusters, 3);
        state.wear.iter_mut().for_each(|w| *w = 1e-6);
        assert!(Topography::of(&surface, &state, &summary).worn_rms < 1e-20);
        let left: Vec<bool> = (0..surface.len()).map(|i| i % 5 <= 1).collect();
        for i in 0..surface.len() {
            state.wear[i] = if left[i] { 1e-6 } else { 0.0 };
        }
        let f = (0..surface.len()).filter(|&i| left[i]).map(|i| surface.weights[i]).sum::<f64>()
            / surface.area();
        let rms = Topography::of(&surface, &state, &summary).worn_rms;
        assert!((rms - 1e-6 * (f * (1.0 - f)).sqrt()).abs() < 1e-18, "{rms} vs f = {f}");
    }
}
