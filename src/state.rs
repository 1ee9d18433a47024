//! The state of the contact surface at a converged increment `t_k` (what eqs 5-7
//! carry from one increment to the next) and what the last increment did.
use crate::bulk::LoadResponse;
use crate::checkpoint::{Reader, Writer};
use crate::error::{invalid, Result};
use crate::laws::Status;
use crate::newton::NewtonReport;

/// Position of the rigid foundation at the end of an increment (m): `d_n` towards the
/// body (indentation), `d_t`, `d_o` along the nodes' tangential directions.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Foundation {
    pub d_n: f64,
    pub d_t: f64,
    pub d_o: f64,
}

/// How one of the foundation's directions (n, t, o) is driven to the end of an
/// increment: to a position (m, as `Foundation`), or by a force (N) the rig applies to
/// the foundation, its position then an unknown of the increment. The normal force
/// pushes the foundation towards the body (the contact balances it: `sum P_n = F`); a
/// tangential force pulls it along t or o (`sum P_t = -Q`: a positive Q moves the
/// foundation along +t, as a positive `d_t` does).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    Position(f64),
    Force(f64),
}

impl Foundation {
    /// The position (d_n, d_t, d_o) (m).
    pub fn position(self) -> [f64; 3] {
        [self.d_n, self.d_t, self.d_o]
    }
    /// Every direction driven to this position.
    pub fn drive(self) -> [Drive; 3] {
        [Drive::Position(self.d_n), Drive::Position(self.d_t), Drive::Position(self.d_o)]
    }
}

/// What one increment did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepReport {
    pub newton: NewtonReport,
    /// Increments actually solved (1 unless the step was cut).
    pub substeps: usize,
    pub open: usize,
    pub stick: usize,
    pub slip: usize,
    /// Friction work of the increment, `sum P_T . ū` over the slipping nodes (J).
    pub dissipation: f64,
    /// Volume worn in the increment, `sum I_i Δw_i = k sum P_n |ū|` (m^3).
    pub worn_volume: f64,
    /// Of `worn_volume`, the part worn by nodes open at the start of their backward-Euler
    /// step (m^3): the paper's contact entry (`stepping::Entry::Increment`) wears their
    /// slip over the whole step, an error of the time step.
    pub entry_worn_volume: f64,
    /// The paper's wear rule (`stepping::WearRule::Implicit`, eq. 4 at the end's `P_n`)
    /// against the trapezoidal rule at the same solutions (m^3): the leading term of its
    /// time error, `k |ū_i| (P_n,1 - P_n,0) / 2` per node (a node opening in the
    /// increment: `-k |ū_i| P_n,0 / 2`, as if it opened at the end; each backward-Euler
    /// step of a cut or sub-divided increment on its own). 0 under the trapezoidal rule.
    pub rule_excess: f64,
    /// Adaptive stepping's estimate of `worn_volume`'s time error (m^3): `|ΔV_n - ΔV_2n|`
    /// of the last step-doubling check of this increment (for an unchecked increment,
    /// that of its phase's last check); 0 under fixed stepping.
    pub worn_volume_error: f64,
}

impl StepReport {
    /// The open, stick and slip counts of the increment's statuses.
    pub fn count_statuses(&mut self, status: &[Status]) {
        self.open = status.iter().filter(|x| **x == Status::Open).count();
        self.stick = status.iter().filter(|x| **x == Status::Stick).count();
        self.slip = status.iter().filter(|x| **x == Status::Slip).count();
    }

    /// Adds the later increment `r` to these (a step of several increments): counts,
    /// work and volumes summed, the residual and the statuses `r`'s.
    pub fn add(&mut self, r: &StepReport) {
        self.newton.add(&r.newton);
        self.substeps += r.substeps;
        (self.open, self.stick, self.slip) = (r.open, r.stick, r.slip);
        self.dissipation += r.dissipation;
        self.worn_volume += r.worn_volume;
        self.entry_worn_volume += r.entry_worn_volume;
        self.rule_excess += r.rule_excess;
        self.worn_volume_error += r.worn_volume_error;
    }
}

/// The converged state at `t_k`.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    pub time: f64,
    pub increments: usize,
    /// Contact forces (P_n, P_t, P_o) per node (N).
    pub p: Vec<f64>,
    /// Rigid-mode amplitudes α of a body held only by the contact (m; empty otherwise).
    pub alpha: Vec<f64>,
    /// Frame displacements (u_n, u_t, u_o) per node (m).
    pub u: Vec<f64>,
    /// Tangential displacement relative to the foundation, `u_T - d_T` (m).
    pub slip_ref: Vec<[f64; 2]>,
    /// Wear gap w_i (m).
    pub wear: Vec<f64>,
    /// Slip increment ū of the last increment per node (m).
    pub last_slip: Vec<[f64; 2]>,
    /// Accumulated slip path `sum |ū|` per node (m).
    pub slip_path: Vec<f64>,
    /// Total friction work (J).
    pub dissipation: f64,
    pub status: Vec<Status>,
    pub foundation: Foundation,
    /// What the last increment's external load did at the surface.
    pub external: LoadResponse,
    pub last: StepReport,
}

impl State {
    /// Writes the state into a checkpoint (`checkpoint::Writer`).
    pub fn write(&self, w: &mut Writer) {
        w.f64(self.time).usize(self.increments).f64(self.dissipation);
        w.f64s(&self.foundation.position());
        let l = &self.last;
        for x in [
            l.newton.iterations,
            l.newton.line_search_reductions,
            l.newton.max_active_rows,
            l.newton.krylov_iterations,
            l.newton.chord_steps,
            l.substeps,
            l.open,
            l.stick,
            l.slip,
        ] {
            w.usize(x);
        }
        w.f64s(&[
            l.newton.residual,
            l.dissipation,
            l.worn_volume,
            l.entry_worn_volume,
            l.rule_excess,
            l.worn_volume_error,
        ]);
        for v in [
            &self.p,
            &self.alpha,
            &self.u,
            &self.external.u,
            &self.external.balance,
            &self.wear,
            &self.slip_path,
        ] {
            w.f64s(v);
        }
        for v in [&self.slip_ref, &self.last_slip] {
            w.f64s(v.as_flattened());
        }
        self.status.iter().for_each(|x| {
            w.u64(*x as u64);
        });
    }

    /// Reads a state of `n_nodes` contact nodes and `n_rigid` rigid modes from a
    /// checkpoint, validated.
    pub fn read(r: &mut Reader, n_nodes: usize, n_rigid: usize) -> Result<State> {
        let (time, increments, dissipation) =
            (r.f64("time")?, r.count("increments", usize::MAX)?, r.f64("dissipation")?);
        // What a converged state cannot hold, whatever its bytes' checksum says.
        if time < 0.0 || dissipation < 0.0 {
            return invalid!("checkpoint", "a negative time ({time} s) or friction work ({dissipation} J): not a state this library wrote");
        }
        let f = r.f64s("foundation", 3)?;
        let mut last = StepReport::default();
        let counts: Vec<usize> =
            (0..9).map(|_| r.count("a step count", usize::MAX)).collect::<Result<_>>()?;
        [
            last.newton.iterations,
            last.newton.line_search_reductions,
            last.newton.max_active_rows,
            last.newton.krylov_iterations,
            last.newton.chord_steps,
            last.substeps,
            last.open,
            last.stick,
            last.slip,
        ] = counts.try_into().unwrap();
        let l = r.f64s("last step", 6)?;
        (
            last.newton.residual,
            last.dissipation,
            last.worn_volume,
            last.entry_worn_volume,
            last.rule_excess,
            last.worn_volume_error,
        ) = (l[0], l[1], l[2], l[3], l[4], l[5]);
        let n3 = crate::sizes::product("checkpoint", 3, n_nodes)?;
        let p = r.f64s("P", n3)?;
        // Normal forces are compressive to the tolerance the state was solved to: at a
        // tension P_n < 0 the normal row of H is P_n itself (open) or the penetration's
        // r g_n below it (closed), so |P_n| <= |H|_2, the residual Newton accepted
        // (with a paper-theta tolerance, tens of mN in Fig. 3); a millionth of the
        // largest force covers round-off.
        if last.newton.residual < 0.0 {
            return invalid!("checkpoint", "a negative residual ({})", last.newton.residual);
        }
        let largest = p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let bound = last.newton.residual.max(1e-6 * largest);
        if let Some(i) = p.iter().step_by(3).position(|pn| *pn < -bound) {
            return invalid!(
                "checkpoint",
                "node {i} pulls on the foundation (P_n = {}): not a state this library wrote",
                p[3 * i]
            );
        }
        let alpha = r.f64s("alpha", n_rigid)?;
        let u = r.f64s("u", n3)?;
        let external = LoadResponse {
            u: r.f64s("external u", n3)?,
            balance: r.f64s("external balance", n_rigid)?,
        };
        let wear = r.f64s("wear", n_nodes)?;
        if let Some(i) = wear.iter().position(|w| *w < 0.0) {
            return invalid!("checkpoint", "wear gap of node {i} is negative ({})", wear[i]);
        }
        let slip_path = r.f64s("slip path", n_nodes)?;
        if let Some(i) = slip_path.iter().position(|w| *w < 0.0) {
            return invalid!("checkpoint", "slip path of node {i} is negative ({})", slip_path[i]);
        }
        let pairs = |v: Vec<f64>| v.chunks(2).map(|c| [c[0], c[1]]).collect::<Vec<_>>();
        let slip_ref = pairs(r.f64s("slip reference", 2 * n_nodes)?);
        let last_slip = pairs(r.f64s("last slip", 2 * n_nodes)?);
        let status = (0..n_nodes)
            .map(|i| match r.u64()? {
                0 => Ok(Status::Open),
                1 => Ok(Status::Stick),
                2 => Ok(Status::Slip),
                x => invalid!("checkpoint", "node {i} has an unknown contact status {x}"),
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(State {
            time,
            increments,
            p,
            alpha,
            u,
            slip_ref,
            wear,
            last_slip,
            slip_path,
            dissipation,
            status,
            foundation: Foundation { d_n: f[0], d_t: f[1], d_o: f[2] },
            external,
            last,
        })
    }
}
