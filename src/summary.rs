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
        let mut s = SurfaceSummary { dissipation_step: state.last.dissipation, dissipation_total: state.dissipation, ..Default::default() };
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
