//! Results of a run in a directory: `history.csv` (one row per increment), per output
//! point `surface_NNNNN.csv` and `surface_NNNNN.vtu` (the contact surface; with
//! `output.body`, also `body_NNNNN.vtu`, the deformed body), `surface.pvd` /
//! `body.pvd` (ParaView series), `snapshots.csv` (the index) and `checkpoint.bin`.
//! The writers take plain views (the surface, the state, the body and its
//! displacement), as the readers of these files (the plots) use the column names
//! defined here. Units SI: m, N, Pa, J, s.
use crate::error::{invalid, Error, Result};
use crate::fe::Body;
use crate::halfspace::stress::{scalars, Stress, StressField};
use crate::laws::Status;
use crate::program::Step;
use crate::state::State;
use crate::summary::SurfaceSummary;
use crate::surface::ContactSurface;
use std::fmt::Write as _;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Column names of the files, shared by the writers and whoever reads them.
pub mod column {
    pub const INCREMENT: &str = "increment";
    pub const CYCLE: &str = "cycle";
    pub const RAMP: &str = "ramp";
    pub const STICK_AREA: &str = "stick_area_m2";
    pub const X: &str = "x_m";
    pub const Y: &str = "y_m";
    pub const Z: &str = "z_m";
    pub const PRESSURE: &str = "pressure_Pa";
    pub const WEAR: &str = "wear_m";
    pub const MAX_PRESSURE: &str = "max_pressure_Pa";
    pub const WORN_VOLUME: &str = "worn_volume_m3";
    /// The volume the increment wore (`StepReport::worn_volume`; a jump's is not an increment's).
    pub const WORN_VOLUME_INCREMENT: &str = "worn_volume_increment_m3";
    pub const NORMAL_FORCE: &str = "normal_force_N";
    pub const D_N: &str = "d_n_m";
    pub const D_T: &str = "d_t_m";
    pub const TANGENTIAL_FORCE_T: &str = "tangential_force_t_N";
    /// The part of the body the model is (1, 1/2, 1/4 with symmetry planes): forces,
    /// areas, volumes and work are the modelled part's; divide by it for the full body.
    pub const MODELLED_FRACTION: &str = "modelled_fraction";
    /// Nodes of the patch's edge in contact (the patch may cut the contact off).
    pub const EDGE_CONTACT: &str = "edge_contact_nodes";
    /// Connected clusters of contact nodes and the rms of the worn surface (`summary::Topography`).
    pub const CLUSTERS: &str = "contact_clusters";
    pub const WORN_RMS: &str = "worn_surface_rms_m";
    /// history.csv before the load amplitudes (one `<pattern>_amplitude` column each).
    pub const HISTORY_HEAD: [&str; 7] = [INCREMENT, CYCLE, RAMP, "time_s", D_N, D_T, "d_o_m"];
    /// history.csv after the load amplitudes.
    pub const HISTORY_TAIL: [&str; 24] = [
        MODELLED_FRACTION,
        NORMAL_FORCE,
        TANGENTIAL_FORCE_T,
        "tangential_force_o_N",
        "force_x_N",
        "force_y_N",
        "force_z_N",
        MAX_PRESSURE,
        "contact_area_m2",
        STICK_AREA,
        CLUSTERS,
        WORN_RMS,
        EDGE_CONTACT,
        WORN_VOLUME,
        "max_wear_m",
        WORN_VOLUME_INCREMENT,
        "dissipation_increment_J",
        "dissipation_total_J",
        "newton_iterations",
        "line_search_reductions",
        "krylov_iterations",
        "chord_steps",
        "substeps",
        "seconds",
    ];
    /// surface_NNNNN.csv.
    pub const SURFACE: [&str; 21] = [
        "node",
        X,
        Y,
        Z,
        "weight_m2",
        "gap0_m",
        PRESSURE,
        "P_n_N",
        "P_t_N",
        "P_o_N",
        "traction_t_Pa",
        "traction_o_Pa",
        "u_n_m",
        "u_t_m",
        "u_o_m",
        "slip_t_m",
        "slip_o_m",
        "slip_path_m",
        WEAR,
        "gap_m",
        "status",
    ];
    /// The stresses below the surface as a table (`output::stress_csv`, Python's
    /// `Result.stresses`): a point of the box, the tensor, the scalars of
    /// stresses_NNNNN.vtu.
    pub const STRESSES: [&str; 12] = [
        X,
        Y,
        "depth_m",
        "sxx_Pa",
        "syy_Pa",
        "szz_Pa",
        "syz_Pa",
        "sxz_Pa",
        "sxy_Pa",
        "von_mises_Pa",
        "max_shear_Pa",
        "max_principal_Pa",
    ];
    /// cycles.csv (`output::write_cycles`).
    pub const CYCLES: [&str; 10] = [
        CYCLE,
        "regime",
        MODELLED_FRACTION,
        "normal_force_at_q_star_N",
        "q_star_N",
        "q_star_over_mu_p",
        "delta_star_m",
        "energy_J",
        "min_stick_share",
        MAX_PRESSURE,
    ];
    /// fatigue.csv (`output::append_fatigue`): per evaluated cycle, each criterion's
    /// largest value on the stresses' box and where (Fatemi–Socie's empty without its
    /// constants; Ruiz's on the surface, in Pa² m).
    pub const FATIGUE: [&str; 13] = [
        CYCLE,
        "max_swt_Pa",
        "swt_x_m",
        "swt_y_m",
        "swt_depth_m",
        "max_fatemi_socie",
        "fatemi_socie_x_m",
        "fatemi_socie_y_m",
        "fatemi_socie_depth_m",
        "max_ruiz_fdp_Pa2m",
        "ruiz_x_m",
        "ruiz_y_m",
        "ruiz_depth_m",
    ];
    /// snapshots.csv.
    pub const SNAPSHOTS: [&str; 5] = ["index", INCREMENT, CYCLE, "time_s", "label"];
}

/// The PNG plots the program draws into a run directory.
pub mod plots {
    pub const PRESSURE_PROFILE: &str = "pressure_profile.png";
    pub const WEAR_PROFILE: &str = "wear_profile.png";
    pub const PRESSURE_MAP: &str = "pressure_map.png";
    /// The pressure map of the first plotted output (when there are several).
    pub const PRESSURE_MAP_FIRST: &str = "pressure_map_first.png";
    pub const WEAR_MAP: &str = "wear_map.png";
    pub const MAX_PRESSURE_EVOLUTION: &str = "max_pressure_evolution.png";
    pub const WORN_VOLUME_EVOLUTION: &str = "worn_volume_evolution.png";
    /// The tangential force against the foundation's tangential position, per cycle:
    /// the fretting loop a rig records (cyclic programs with tangential motion).
    pub const FRETTING_LOOP: &str = "fretting_loop.png";
    /// fatigue.csv's largest Smith–Watson–Topper parameter, its site's distance from the
    /// axis and the largest Ruiz parameter against the cycle, each over its first row's
    /// (`[output.fatigue]`).
    pub const CRACK_INITIATION: &str = "crack_initiation.png";
    pub const ALL: [&str; 9] = [
        PRESSURE_PROFILE,
        WEAR_PROFILE,
        PRESSURE_MAP,
        PRESSURE_MAP_FIRST,
        WEAR_MAP,
        MAX_PRESSURE_EVOLUTION,
        WORN_VOLUME_EVOLUTION,
        FRETTING_LOOP,
        CRACK_INITIATION,
    ];
}

/// Whether `name` is a file that a run writes into its directory (those an older run
/// leaves are removed before a new run writes there, so that two runs never mix).
pub fn is_run_file(name: &str) -> bool {
    const FIXED: [&str; 10] = [
        "history.csv",
        "cycles.csv",
        "snapshots.csv",
        "summary.txt",
        "checkpoint.bin",
        "checkpoint.bin.tmp",
        "surface.pvd",
        "body.pvd",
        "stresses.pvd",
        "fatigue.csv",
    ];
    let numbered = |prefix: &str, exts: &[&str]| {
        name.strip_prefix(prefix).and_then(|r| r.split_once('.')).is_some_and(|(n, e)| {
            n.len() == 5 && n.bytes().all(|b| b.is_ascii_digit()) && exts.contains(&e)
        })
    };
    FIXED.contains(&name)
        || plots::ALL.contains(&name)
        || numbered("surface_", &["csv", "vtu"])
        || numbered("body_", &["vtu"])
        || numbered("stresses_", &["vtu"])
}

/// The files in `dir` that a run wrote, and the names of the others (empty lists when
/// `dir` does not exist).
pub fn survey(dir: &Path) -> Result<(Vec<PathBuf>, Vec<String>)> {
    let entries = match fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((vec![], vec![])),
        Err(e) => return Err(Error::io(dir, e)),
    };
    let (mut ours, mut others) = (vec![], vec![]);
    for entry in entries {
        let entry = entry.map_err(|e| Error::io(dir, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if name == LOCK {
            continue;
        }
        if is_run_file(&name) && entry.file_type().is_ok_and(|t| t.is_file()) {
            ours.push(entry.path());
        } else {
            others.push(name);
        }
    }
    others.sort();
    Ok((ours, others))
}

/// A cyclic run's state at the end of one ramp of a cycle, read from its history.csv.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleEnd {
    pub cycle: usize,
    pub increment: usize,
    /// Of the modelled part (`column::MODELLED_FRACTION` of the body): N, Pa, m^2, m^3.
    pub normal_force: f64,
    pub max_pressure: f64,
    pub stick_area: f64,
    pub worn_volume: f64,
}

/// The columns `names` of every row of the history.csv of the run in `dir`, in the
/// order written; a missing column or a cell that is not a number is refused by name.
pub fn history_columns(dir: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    let path = dir.join("history.csv");
    let text = fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let at = names
        .iter()
        .map(|name| {
            header
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| Error::invalid(path.display(), format!("no column {name}")))
        })
        .collect::<Result<Vec<_>>>()?;
    lines
        .enumerate()
        .map(|(n, line)| {
            let f: Vec<&str> = line.split(',').collect();
            at.iter()
                .zip(names)
                .map(|(&k, name)| {
                    f.get(k).and_then(|x| x.parse::<f64>().ok()).ok_or_else(|| {
                        Error::invalid(
                            path.display(),
                            format!("line {}: column {name} is not a number", n + 2),
                        )
                    })
                })
                .collect()
        })
        .collect()
}

/// cycles.csv: one row per computed cycle (`regime::Cycle`), of the modelled part
/// (`fraction` of the body, as in history.csv).
pub fn write_cycles(dir: &Path, cycles: &[crate::regime::Cycle], fraction: f64) -> Result<()> {
    let mut text = column::CYCLES.join(",") + "\n";
    for c in cycles {
        text += &format!(
            "{},{},{fraction:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}\n",
            c.cycle,
            c.regime.name().replace(' ', "_"),
            c.normal_force,
            c.q_star,
            c.q_ratio,
            c.delta_star,
            c.energy,
            c.stick_share,
            c.max_pressure
        );
    }
    let path = dir.join("cycles.csv");
    fs::write(&path, text).map_err(|e| Error::io(&path, e))
}

/// A row of fatigue.csv: the cycle, and each criterion's largest value with its place
/// `[x, y, depth]` (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FatigueRow {
    pub cycle: usize,
    pub swt: (f64, [f64; 3]),
    pub fatemi_socie: Option<(f64, [f64; 3])>,
    pub ruiz: Option<(f64, [f64; 3])>,
}

impl FatigueRow {
    /// The row as fatigue.csv's line (`column::FATIGUE`).
    fn line(&self) -> String {
        let cells = |v: Option<(f64, [f64; 3])>| match v {
            Some((v, [x, y, z])) => format!("{v:e},{x:e},{y:e},{z:e}"),
            None => ",,,".to_string(),
        };
        let (swt, fs, ruiz) = (cells(Some(self.swt)), cells(self.fatemi_socie), cells(self.ruiz));
        format!("{},{swt},{fs},{ruiz}\n", self.cycle)
    }

    /// The row of cycle `cycle`'s criteria.
    pub fn of(cycle: usize, c: &crate::fatigue::CriticalField) -> FatigueRow {
        let value = |v: &[crate::fatigue::Critical]| c.largest(v.iter().map(|x| x.value));
        FatigueRow {
            cycle,
            swt: value(&c.swt),
            fatemi_socie: c.fatemi_socie.as_deref().map(value),
            ruiz: c.ruiz.as_ref().map(|r| c.largest(r.iter().copied())),
        }
    }
}

/// Appends `row` to `dir/fatigue.csv` (its header first when the file is new).
pub fn append_fatigue(dir: &Path, row: &FatigueRow) -> Result<()> {
    let path = dir.join("fatigue.csv");
    let head = if path.exists() { String::new() } else { column::FATIGUE.join(",") + "\n" };
    let text = head + &row.line();
    let mut f = fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .map_err(|e| Error::io(&path, e))?;
    std::io::Write::write_all(&mut f, text.as_bytes()).map_err(|e| Error::io(&path, e))
}

/// The rows of `dir/fatigue.csv` (none when there is no such file); a damaged file is
/// refused naming it.
pub fn fatigue_rows(dir: &Path) -> Result<Vec<FatigueRow>> {
    let path = dir.join("fatigue.csv");
    if !path.exists() {
        return Ok(vec![]);
    }
    let text = fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    let damaged = |line: usize| -> Result<FatigueRow> {
        invalid!("fatigue.csv", "{}: line {line} is not a row of the criteria", path.display())
    };
    let mut lines = text.lines();
    if lines.next() != Some(column::FATIGUE.join(",").as_str()) {
        return damaged(1).map(|r| vec![r]);
    }
    lines
        .enumerate()
        .map(|(k, line)| {
            let cells: Vec<&str> = line.split(',').collect();
            let num = |i: usize| cells.get(i).and_then(|c| c.parse::<f64>().ok());
            let at = |i: usize| Some((num(i)?, [num(i + 1)?, num(i + 2)?, num(i + 3)?]));
            let cycle = cells.first().and_then(|c| c.parse().ok());
            match (cycle, at(1), cells.len() == column::FATIGUE.len()) {
                (Some(cycle), Some(swt), true) => {
                    Ok(FatigueRow { cycle, swt, fatemi_socie: at(5), ruiz: at(9) })
                }
                _ => damaged(k + 2),
            }
        })
        .collect()
}

/// Keeps the rows of `dir/fatigue.csv` of the cycles before `cycle` (a run resumed
/// there evaluates the others again).
pub fn keep_fatigue_before(dir: &Path, cycle: usize) -> Result<()> {
    let rows = fatigue_rows(dir)?;
    if rows.is_empty() {
        return Ok(());
    }
    let mut text = column::FATIGUE.join(",") + "\n";
    rows.iter().filter(|r| r.cycle < cycle).for_each(|r| text += &r.line());
    let path = dir.join("fatigue.csv");
    fs::write(&path, text).map_err(|e| Error::io(&path, e))
}

/// The state at the end of ramp `ramp` (0 for the first) of every cycle in the
/// history.csv of the run in `dir`, in cycle order. The program writes each cycle once;
/// of a cycle written more than once the rows written last count.
pub fn cycle_ends(dir: &Path, ramp: usize) -> Result<Vec<CycleEnd>> {
    let wanted = [
        column::INCREMENT,
        column::CYCLE,
        column::RAMP,
        column::NORMAL_FORCE,
        column::MAX_PRESSURE,
        column::STICK_AREA,
        column::WORN_VOLUME,
    ];
    // The rows in groups of one ramp of one cycle: (cycle, ramp, rows, the last row).
    let mut groups: Vec<(usize, usize, usize, CycleEnd)> = Vec::new();
    for v in history_columns(dir, &wanted)? {
        let (cycle, r) = (v[1] as usize, v[2] as usize);
        let row = CycleEnd {
            cycle,
            increment: v[0] as usize,
            normal_force: v[3],
            max_pressure: v[4],
            stick_area: v[5],
            worn_volume: v[6],
        };
        match groups.last_mut() {
            Some(g) if (g.0, g.1) == (cycle, r) => (g.2, g.3) = (g.2 + 1, row),
            _ => groups.push((cycle, r, 1, row)),
        }
    }
    // The last group may be an interrupted run's unfinished ramp: it counts when it
    // has as many rows as the same ramp of the cycle before.
    let complete = |k: usize| {
        k + 1 < groups.len()
            || groups[..k]
                .iter()
                .rev()
                .find(|g| g.1 == groups[k].1)
                .is_some_and(|g| g.2 == groups[k].2)
    };
    let mut ends = std::collections::BTreeMap::new();
    for (k, g) in groups.iter().enumerate() {
        if g.0 > 0 && g.1 == ramp && complete(k) {
            ends.insert(g.0, g.3);
        }
    }
    Ok(ends.into_values().collect())
}

/// One output point.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    pub index: usize,
    pub increment: usize,
    pub cycle: usize,
    pub time: f64,
    pub label: String,
}

/// Where the files of a run stood (`Output::mark`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mark {
    history_bytes: u64,
    folder: Folder,
}

/// What a run folder holds, as a checkpoint records it: the rows of `history.csv` and
/// the snapshots. A resume checks the folder against it (`Output::open`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Folder {
    pub rows: usize,
    pub snapshots: usize,
}

/// The files of a run directory.
pub struct Output {
    pub dir: PathBuf,
    pub snapshots: Vec<Snapshot>,
    /// `column::MODELLED_FRACTION` of every row.
    fraction: f64,
    history: fs::File,
    /// The rows written to `history.csv`.
    rows: usize,
    /// Whether the snapshots include the body (`body.pvd`), the stresses below the
    /// surface (`stresses.pvd`).
    bodies: bool,
    stresses: bool,
    /// The folder's lock (`lock`), held while the run writes it.
    _lock: fs::File,
}

/// The run folder's lock file: an OS file lock on it is held by the run that writes the
/// folder and released when that run ends or dies.
pub const LOCK: &str = "run.lock";

/// Locks the run folder `dir` (created if need be) for one run: a second run into it,
/// another process or this one, is refused by name while the first holds it.
pub fn lock(dir: &Path) -> Result<fs::File> {
    fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let path = dir.join(LOCK);
    let file = fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| Error::io(&path, e))?;
    use std::os::unix::io::AsRawFd as _;
    // SAFETY: flock on the descriptor of a file this function owns; no memory is shared.
    if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } == 0 {
        return Ok(file);
    }
    match std::io::Error::last_os_error() {
        e if e.raw_os_error() == Some(libc::EWOULDBLOCK) => invalid!("--out", "--out {}: another run is writing into this folder (it holds {LOCK}); wait for it to end, or choose another folder", dir.display()),
        e => Err(Error::io(&path, e)),
    }
}

impl Output {
    /// Opens `dir` for a run with load patterns `patterns`: fresh, or (`resume`: the
    /// increments already done and what the checkpoint says the folder holds) keeping
    /// the rows and snapshots up to there, after checking that they are all there
    /// (`resumed`).
    pub fn open(
        dir: &Path,
        patterns: &[String],
        fraction: f64,
        resume: Option<(usize, Folder)>,
        lock: fs::File,
    ) -> Result<Output> {
        fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let hpath = dir.join("history.csv");
        let header = column::HISTORY_HEAD
            .iter()
            .map(|c| c.to_string())
            .chain(patterns.iter().map(|p| format!("{p}_amplitude")))
            .chain(column::HISTORY_TAIL.iter().map(|c| c.to_string()))
            .collect::<Vec<_>>()
            .join(",");
        let (kept, snapshots) = match resume {
            Some((done, folder)) => resumed(dir, &header, done, folder)?,
            None => (format!("{header}\n"), vec![]),
        };
        fs::write(&hpath, kept).map_err(|e| Error::io(&hpath, e))?;
        let history =
            fs::OpenOptions::new().append(true).open(&hpath).map_err(|e| Error::io(&hpath, e))?;
        let bodies = resume.is_some() && dir.join("body.pvd").exists();
        let stresses = resume.is_some() && dir.join("stresses.pvd").exists();
        let rows = resume.map_or(0, |(_, f)| f.rows);
        Ok(Output {
            dir: dir.to_path_buf(),
            snapshots,
            fraction,
            history,
            rows,
            bodies,
            stresses,
            _lock: lock,
        })
    }

    /// What the folder holds now.
    pub fn folder(&self) -> Folder {
        Folder { rows: self.rows, snapshots: self.snapshots.len() }
    }

    /// Appends the history row of the increment `step` that led to `state` on
    /// `surface`; `global`: the resultant in global coordinates
    /// (`Solver::force_global`); `seconds` is the run's solve time so far.
    pub fn record(
        &mut self,
        step: &Step,
        surface: &ContactSurface,
        state: &State,
        (summary, global): (&SurfaceSummary, [f64; 3]),
        seconds: f64,
    ) -> Result<()> {
        let topo = crate::summary::Topography::of(surface, state, summary);
        let f = state.foundation;
        let mut line = format!(
            "{},{},{},{:e},{:e},{:e},{:e}",
            step.number, step.cycle, step.ramp, state.time, f.d_n, f.d_t, f.d_o
        );
        for a in &step.to.amplitudes {
            write!(line, ",{a:e}").unwrap();
        }
        let (s, l) = (summary, &state.last);
        writeln!(
            line,
            ",{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{:e},{},{:e},{:e},{:e},{:e},{:e},{},{},{},{},{},{:.6}",
            self.fraction, s.force[0], s.force[1], s.force[2], global[0], global[1], global[2], s.max_pressure, s.contact_area, s.stick_area, topo.clusters, topo.worn_rms, s.edge_contact, s.worn_volume, s.max_wear, l.worn_volume, s.dissipation_step, s.dissipation_total,
            l.newton.iterations, l.newton.line_search_reductions, l.newton.krylov_iterations, l.newton.chord_steps, l.substeps, seconds
        )
        .unwrap();
        self.history
            .write_all(line.as_bytes())
            .map_err(|e| Error::io(self.dir.join("history.csv"), e))?;
        self.rows += 1;
        Ok(())
    }

    /// Writes the fields at `state` as the snapshot of `step`; `body` is the FE body
    /// with its displacement on the free DOFs when the run writes it too.
    pub fn snapshot(
        &mut self,
        step: &Step,
        surface: &ContactSurface,
        state: &State,
        body: Option<(&Body, &[f64])>,
        stresses: Option<&StressField>,
    ) -> Result<()> {
        let index = self.snapshots.last().map_or(0, |s| s.index + 1);
        let label = if step.cycle > 0 {
            format!("cycle {} (end of ramp {})", step.cycle, step.ramp + 1)
        } else {
            format!("end of segment {}", step.ramp + 1)
        };
        let snap =
            Snapshot { index, increment: step.number, cycle: step.cycle, time: state.time, label };
        let name = |kind: &str, ext: &str| self.dir.join(format!("{kind}_{index:05}.{ext}"));
        write_file(&name("surface", "csv"), &surface_csv(surface, state))?;
        write_file(&name("surface", "vtu"), &surface_vtu(surface, state))?;
        self.snapshots.push(snap);
        if let Some((body, u)) = body {
            write_file(&name("body", "vtu"), &body_vtu(body, u))?;
            self.bodies = true;
        }
        if let Some(f) = stresses {
            write_file(&name("stresses", "vtu"), &stress_vtu(f))?;
            self.stresses = true;
        }
        self.write_index()
    }

    /// The series files: snapshots.csv and the ParaView collections of the snapshots.
    fn write_index(&self) -> Result<()> {
        write_file(&self.dir.join("surface.pvd"), &pvd(&self.snapshots, "surface"))?;
        if self.bodies {
            write_file(&self.dir.join("body.pvd"), &pvd(&self.snapshots, "body"))?;
        }
        if self.stresses {
            write_file(&self.dir.join("stresses.pvd"), &pvd(&self.snapshots, "stresses"))?;
        }
        let mut idx = column::SNAPSHOTS.join(",") + "\n";
        for s in &self.snapshots {
            writeln!(idx, "{},{},{},{:e},{}", s.index, s.increment, s.cycle, s.time, s.label)
                .unwrap();
        }
        write_file(&self.dir.join("snapshots.csv"), &idx)
    }

    /// Where the files stand now, for `take_back`.
    pub fn mark(&self) -> Result<Mark> {
        let bytes =
            self.history.metadata().map_err(|e| Error::io(self.dir.join("history.csv"), e))?.len();
        Ok(Mark { history_bytes: bytes, folder: self.folder() })
    }

    /// Removes the rows and snapshots written since `mark`: the increments of a state
    /// that was taken back (a cycle-jumping check cycle that rejected its jump).
    pub fn take_back(&mut self, mark: Mark) -> Result<()> {
        self.history
            .set_len(mark.history_bytes)
            .map_err(|e| Error::io(self.dir.join("history.csv"), e))?;
        self.rows = mark.folder.rows;
        if self.snapshots.len() > mark.folder.snapshots {
            self.snapshots.truncate(mark.folder.snapshots);
            self.write_index()?;
        }
        Ok(())
    }

    /// Writes `checkpoint.bin` atomically (temporary file, then rename).
    pub fn checkpoint(&mut self, bytes: &[u8]) -> Result<()> {
        self.history.flush().map_err(|e| Error::io(&self.dir, e))?;
        let tmp = self.dir.join("checkpoint.bin.tmp");
        fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, e))?;
        fs::rename(&tmp, self.dir.join("checkpoint.bin")).map_err(|e| Error::io(&tmp, e))
    }
}

impl Mark {
    /// What the folder held at the mark.
    pub fn folder(&self) -> Folder {
        self.folder
    }
}

/// A resumed folder's history up to increment `done` and its snapshots, checked against
/// what the checkpoint says it holds (`folder`): `history.csv` with this version's
/// header and `folder.rows` rows of numbers up to `done`, `snapshots.csv` listing
/// `folder.snapshots` snapshots numbered from 0, each with its surface file. Anything
/// missing, unreadable or short is refused by name: a resume must not continue a history
/// with rows gone, or write a snapshot over another's file.
fn resumed(
    dir: &Path,
    header: &str,
    done: usize,
    folder: Folder,
) -> Result<(String, Vec<Snapshot>)> {
    let damaged = |path: &Path, what: String| -> Result<(String, Vec<Snapshot>)> {
        invalid!(path.display(), "{what}; the checkpoint says {} history rows and {} snapshots up to increment {done}. Start the run afresh with --force", folder.rows, folder.snapshots)
    };
    let hpath = dir.join("history.csv");
    if !hpath.is_file() {
        return damaged(&hpath, "missing".into());
    }
    let old = crate::sizes::read_bounded(
        &hpath,
        crate::sizes::run_file_limit(),
        "history.csv",
        "a history read back",
    )?;
    let Ok(old) = String::from_utf8(old) else { return damaged(&hpath, "not text (UTF-8)".into()) };
    if old.lines().next().is_some_and(|h| h != header) {
        return invalid!(hpath.display(), "its columns are not this version's (written by another fretting?); continue the run with the version that started it, or start it afresh with --force");
    }
    let width = header.split(',').count();
    let mut kept = format!("{header}\n");
    let mut rows = 0;
    for (n, line) in old.lines().enumerate().skip(1) {
        let k = line.split(',').next().and_then(|x| x.parse::<usize>().ok());
        if k.is_none_or(|k| k > done) {
            continue;
        }
        if line.split(',').count() != width || line.split(',').any(|x| x.parse::<f64>().is_err()) {
            return damaged(&hpath, format!("line {} is not a row of {width} numbers", n + 1));
        }
        kept.push_str(line);
        kept.push('\n');
        rows += 1;
    }
    if rows != folder.rows {
        return damaged(&hpath, format!("it holds {rows} rows up to increment {done}"));
    }
    let snapshots = resumed_snapshots(dir, done)?;
    let ipath = dir.join("snapshots.csv");
    if snapshots.len() != folder.snapshots {
        return damaged(
            &ipath,
            format!("it lists {} snapshots up to increment {done}", snapshots.len()),
        );
    }
    if let Some(s) = snapshots.iter().enumerate().find(|(k, s)| s.index != *k).map(|(_, s)| s) {
        return damaged(&ipath, format!("its snapshot {} is out of order", s.index));
    }
    if let Some(s) =
        snapshots.iter().find(|s| !dir.join(format!("surface_{:05}.csv", s.index)).is_file())
    {
        return damaged(&dir.join(format!("surface_{:05}.csv", s.index)), "missing".into());
    }
    Ok((kept, snapshots))
}

/// The snapshots `snapshots.csv` lists up to increment `done` (none when it is missing:
/// `resumed` compares their count with the checkpoint's).
fn resumed_snapshots(dir: &Path, done: usize) -> Result<Vec<Snapshot>> {
    let path = dir.join("snapshots.csv");
    let Ok(idx) = fs::read_to_string(&path) else { return Ok(vec![]) };
    let mut out = vec![];
    for (n, line) in idx.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.splitn(5, ',').collect();
        let parsed = match f[..] {
            [index, increment, cycle, time, label] => {
                match (index.parse(), increment.parse(), cycle.parse(), time.parse()) {
                    (Ok(index), Ok(increment), Ok(cycle), Ok(time)) => {
                        Some(Snapshot { index, increment, cycle, time, label: label.to_string() })
                    }
                    _ => None,
                }
            }
            _ => None,
        };
        match parsed {
            Some(s) if s.increment <= done => out.push(s),
            Some(_) => {}
            None => return invalid!(path.display(), "line {} is not a snapshot (index, increment, cycle, time, label); start the run afresh with --force", n + 1),
        }
    }
    Ok(out)
}

fn write_file(path: &Path, text: &str) -> Result<()> {
    fs::write(path, text).map_err(|e| Error::io(path, e))
}

/// Per contact node: coordinates x, y, z, weight, initial gap, contact force and
/// traction in the node's frame (n, t, o), displacement, last slip increment, slip path, wear
/// gap and status.
pub fn surface_csv(surf: &ContactSurface, st: &State) -> String {
    let mut out = column::SURFACE.join(",") + "\n";
    for i in 0..surf.len() {
        let x = surf.xyz[i];
        let w = surf.weights[i];
        let (p, u) = (&st.p[3 * i..3 * i + 3], &st.u[3 * i..3 * i + 3]);
        let status = match st.status[i] {
            Status::Open => "open",
            Status::Stick => "stick",
            Status::Slip => "slip",
        };
        writeln!(
            out,
            "{i},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{status}",
            x[0], x[1], x[2], w, surf.gaps[i], p[0] / w, p[0], p[1], p[2], p[1] / w, p[2] / w, u[0], u[1], u[2],
            st.last_slip[i][0], st.last_slip[i][1], st.slip_path[i], st.wear[i],
            // The gap now (the KKT's): g0 + w - d_n - u_n, <= 0 where in contact.
            surf.gaps[i] + st.wear[i] - st.foundation.d_n - u[0]
        )
        .unwrap();
    }
    out
}

fn data_array(out: &mut String, name: &str, comps: usize, values: impl Iterator<Item = f64>) {
    writeln!(out, "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"ascii\">").unwrap();
    for v in values {
        write!(out, "{v:e} ").unwrap();
    }
    out.push_str("\n</DataArray>\n");
}

/// The VTK cell type of a cell of `len` vertices: vertex, triangle, quad, hexahedron.
fn vtk_type(len: usize) -> u8 {
    match len {
        1 => 1,
        3 => 5,
        4 => 9,
        8 => 12,
        _ => unreachable!("no VTK cell of {len} vertices is written"),
    }
}

/// An unstructured grid of `cells` (each's type from its vertex count) on `points`.
fn vtu(points: &[[f64; 3]], cells: &[Vec<usize>], point_data: &str) -> String {
    let mut out = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n");
    writeln!(out, "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">", points.len(), cells.len())
        .unwrap();
    out.push_str("<PointData>\n");
    out.push_str(point_data);
    out.push_str("</PointData>\n<Points>\n");
    data_array(&mut out, "coordinates_m", 3, points.iter().flatten().copied());
    out.push_str(
        "</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n",
    );
    for c in cells {
        for n in c {
            write!(out, "{n} ").unwrap();
        }
    }
    out.push_str("\n</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    let mut off = 0;
    for c in cells {
        off += c.len();
        write!(out, "{off} ").unwrap();
    }
    out.push_str("\n</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for c in cells {
        write!(out, "{} ", vtk_type(c.len())).unwrap();
    }
    out.push_str("\n</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    out
}

/// The contact surface as quads on its node grid (undeformed positions) with the
/// fields as point data; vectors in global axes.
pub fn surface_vtu(surf: &ContactSurface, st: &State) -> String {
    let [ns, nt] = surf.grid;
    let mut cells = Vec::new();
    for b in 0..nt.saturating_sub(1) {
        for a in 0..ns.saturating_sub(1) {
            let k = a + ns * b;
            cells.push(vec![k, k + 1, k + 1 + ns, k + ns]);
        }
    }
    let nodes = SurfaceNodes { xyz: &surf.xyz, frames: &surf.frames, weights: &surf.weights };
    facets_vtu(nodes, &cells, st)
}

/// Contact nodes as a VTU needs them: undeformed positions (m), frames (rows n, t,
/// o) and weights `I_i` (m^2).
#[derive(Clone, Copy)]
pub struct SurfaceNodes<'a> {
    pub xyz: &'a [[f64; 3]],
    pub frames: &'a [[[f64; 3]; 3]],
    pub weights: &'a [f64],
}

/// Contact nodes on `cells` (triangles and quads of node indices) with the state's
/// fields as point data, vectors in global axes: a scene's grid (`surface_vtu`) or a
/// host's facets (the Python package's CalculiX runs).
pub fn facets_vtu(nodes: SurfaceNodes, cells: &[Vec<usize>], st: &State) -> String {
    let SurfaceNodes { xyz, frames, weights } = nodes;
    let global = |v: &[f64], i: usize| -> [f64; 3] {
        std::array::from_fn(|x| (0..3).map(|a| frames[i][a][x] * v[a]).sum())
    };
    let n = xyz.len();
    let mut pd = String::new();
    data_array(&mut pd, "pressure_Pa", 1, (0..n).map(|i| st.p[3 * i] / weights[i]));
    data_array(&mut pd, "wear_gap_m", 1, st.wear.iter().copied());
    data_array(&mut pd, "status_open0_stick1_slip2", 1, st.status.iter().map(|x| *x as u8 as f64));
    data_array(
        &mut pd,
        "traction_on_body_Pa",
        3,
        (0..n).flat_map(|i| global(&st.p[3 * i..3 * i + 3], i).map(|v| -v / weights[i])),
    );
    data_array(
        &mut pd,
        "displacement_m",
        3,
        (0..n).flat_map(|i| global(&st.u[3 * i..3 * i + 3], i)),
    );
    data_array(
        &mut pd,
        "slip_increment_m",
        3,
        (0..n).flat_map(|i| global(&[0.0, st.last_slip[i][0], st.last_slip[i][1]], i)),
    );
    data_array(&mut pd, "slip_path_m", 1, st.slip_path.iter().copied());
    vtu(xyz, cells, &pd)
}

/// The whole body with its displacement `u` on the free DOFs (full-field recovery, eq. 1).
pub fn body_vtu(body: &Body, u: &[f64]) -> String {
    let mesh = &body.mesh;
    let points: Vec<[f64; 3]> = (0..mesh.n_nodes()).map(|n| mesh.coords(n)).collect();
    let cells: Vec<Vec<usize>> = mesh.elements().map(|e| mesh.element_nodes(e).to_vec()).collect();
    let stresses = body.nodal_stresses(u);
    let u = body.expand(u);
    let mut pd = String::new();
    data_array(&mut pd, "displacement_m", 3, u.into_iter());
    stress_arrays(&mut pd, &stresses);
    vtu(&points, &cells, &pd)
}

/// The point data of stresses (Voigt order xx, yy, zz, yz, xz, xy): the tensor in
/// ParaView's order (XX, YY, ZZ, XY, YZ, XZ) and `scalars`.
fn stress_arrays(pd: &mut String, st: &[Stress]) {
    data_array(pd, "stress_Pa", 6, st.iter().flat_map(|s| [s[0], s[1], s[2], s[5], s[3], s[4]]));
    let scalars: Vec<[f64; 3]> = st.iter().map(|s| scalars(*s)).collect();
    for (k, name) in ["von_mises_Pa", "max_shear_Pa", "max_principal_Pa"].into_iter().enumerate() {
        data_array(pd, name, 1, scalars.iter().map(|v| v[k]));
    }
}

/// The stresses of a box below the surface as CSV (`column::STRESSES`): one row per
/// point, x fastest, then y, then depth.
pub fn stress_csv(f: &StressField) -> String {
    let mut out = column::STRESSES.join(",") + "\n";
    for (p, s) in f.points().zip(&f.stress) {
        let v = scalars(*s);
        let row = [p[0], p[1], p[2], s[0], s[1], s[2], s[3], s[4], s[5], v[0], v[1], v[2]];
        let cells: Vec<String> = row.iter().map(|x| format!("{x:e}")).collect();
        writeln!(out, "{}", cells.join(",")).unwrap();
    }
    out
}

/// The stresses below the surface on their box (`[output.stresses]`): hexahedra between
/// the points (x, y, -depth), the stress tensor (ParaView's order XX, YY, ZZ, XY, YZ,
/// XZ), von Mises' stress, the largest shear (Tresca's, half the principal range) and
/// the largest principal stress as point data.
pub fn stress_vtu(f: &StressField) -> String {
    let (nx, ny, nz) = (f.x.len(), f.y.len(), f.z.len());
    let points: Vec<[f64; 3]> = f.points().map(|[x, y, z]| [x, y, -z]).collect();
    let id = |a: usize, b: usize, k: usize| a + nx * (b + ny * k);
    let mut cells = Vec::new();
    for k in 0..nz.saturating_sub(1) {
        for b in 0..ny.saturating_sub(1) {
            for a in 0..nx.saturating_sub(1) {
                let q = |k| [id(a, b, k), id(a + 1, b, k), id(a + 1, b + 1, k), id(a, b + 1, k)];
                cells.push([q(k + 1), q(k)].concat());
            }
        }
    }
    if cells.is_empty() {
        cells = (0..points.len()).map(|i| vec![i]).collect();
    }
    let mut pd = String::new();
    stress_arrays(&mut pd, &f.stress);
    vtu(&points, &cells, &pd)
}

fn pvd(snaps: &[Snapshot], kind: &str) -> String {
    series_pvd(snaps.iter().map(|s| (s.time, s.index)), kind)
}

/// A ParaView series of `kind_NNNNN.vtu` files, each (time, NNNNN).
pub fn series_pvd(files: impl Iterator<Item = (f64, usize)>, kind: &str) -> String {
    let mut out = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n",
    );
    for (time, index) in files {
        writeln!(
            out,
            "<DataSet timestep=\"{time:e}\" group=\"\" part=\"0\" file=\"{kind}_{index:05}.vtu\"/>"
        )
        .unwrap();
    }
    out.push_str("</Collection>\n</VTKFile>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/outputs.md (`fretting help outputs`) names every column of every file a
    /// run writes, every plot and every VTU field: a column added without its line
    /// there fails here.
    #[test]
    fn the_outputs_page_names_every_column_and_plot() {
        let page = include_str!("../docs/outputs.md");
        let vtu = ["pressure_Pa", "wear_gap_m", "traction_on_body_Pa", "displacement_m"];
        let vtu = vtu.into_iter().chain(["slip_increment_m", "slip_path_m"]);
        let vtu = vtu.chain(["stress_Pa", "von_mises_Pa", "max_shear_Pa", "max_principal_Pa"]);
        let names = column::HISTORY_HEAD.iter().chain(&column::HISTORY_TAIL);
        let names = names.chain(&column::SURFACE).chain(&column::CYCLES).chain(&column::FATIGUE);
        let names = names.chain(&column::STRESSES);
        let names = names.chain(&column::SNAPSHOTS).chain(&plots::ALL).copied();
        for name in names.chain(vtu).chain(["status_open0_stick1_slip2"]) {
            assert!(page.contains(name), "docs/outputs.md does not name {name}");
        }
    }

    /// A history with the columns `cycle_ends` reads, rows (increment, cycle, ramp, worn volume).
    fn history(name: &str, rows: &[(usize, usize, usize, f64)]) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("fretting-cycle-ends-{name}-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let mut text = String::from(
            "increment,cycle,ramp,normal_force_N,max_pressure_Pa,stick_area_m2,worn_volume_m3\n",
        );
        for (i, c, r, w) in rows {
            writeln!(text, "{i},{c},{r},1e3,2e6,1e-4,{w:e}").unwrap();
        }
        fs::write(dir.join("history.csv"), text).unwrap();
        dir
    }

    /// Each cycle's ramp end is its last row; a cycle written again (a resumed or
    /// re-computed one) counts as written last; an unfinished last ramp and the rows
    /// outside cycles (cycle 0) do not count.
    #[test]
    fn cycle_ends_take_each_ramps_last_row() {
        let rows = [
            (1, 0, 0, 0.0),
            (2, 1, 0, 1.0),
            (3, 1, 0, 2.0),
            (4, 1, 1, 2.5),
            (5, 2, 0, 3.0),
            (6, 2, 0, 4.0),
            (7, 2, 1, 4.5),
            (5, 2, 0, 3.1),
            (6, 2, 0, 4.1),
            (7, 2, 1, 4.6),
            (8, 3, 0, 5.0),
        ];
        let dir = history("ends", &rows);
        let first: Vec<(usize, usize, f64)> = cycle_ends(&dir, 0)
            .unwrap()
            .iter()
            .map(|e| (e.cycle, e.increment, e.worn_volume))
            .collect();
        assert_eq!(first, [(1, 3, 2.0), (2, 6, 4.1)]);
        let second: Vec<(usize, f64)> =
            cycle_ends(&dir, 1).unwrap().iter().map(|e| (e.cycle, e.worn_volume)).collect();
        assert_eq!(second, [(1, 2.5), (2, 4.6)]);
        // Cycle 3's first ramp complete: as many rows as cycle 2's.
        let complete = history("complete", &[&rows[..], &[(9, 3, 0, 6.0)]].concat());
        assert_eq!(
            cycle_ends(&complete, 0).unwrap().last().map(|e| (e.cycle, e.worn_volume)),
            Some((3, 6.0))
        );
        for d in [dir, complete] {
            fs::remove_dir_all(d).ok();
        }
    }

    /// A history without a column, or with a row that is not numbers, is refused by name.
    #[test]
    fn cycle_ends_refuse_a_malformed_history() {
        let dir = history("bad", &[(1, 1, 0, 1.0)]);
        let text = fs::read_to_string(dir.join("history.csv")).unwrap();
        fs::write(dir.join("history.csv"), text.replace("stick_area_m2", "stick")).unwrap();
        assert!(cycle_ends(&dir, 0).unwrap_err().to_string().contains("no column stick_area_m2"));
        fs::write(dir.join("history.csv"), text.replace("1e-4", "x")).unwrap();
        assert!(cycle_ends(&dir, 0)
            .unwrap_err()
            .to_string()
            .contains("line 2: column stick_area_m2 is not a number"));
        fs::remove_dir_all(&dir).ok();
        assert!(cycle_ends(&dir, 0).is_err());
    }

    /// A resume keeps the rows up to the checkpoint's increment, and refuses a history
    /// of other columns (another version's) untouched rather than append rows that do
    /// not fit its header; a folder that lacks what the checkpoint says it holds (the
    /// history missing, not text, a row deleted or mangled, the snapshots' index or a
    /// snapshot's file missing) is refused naming the file.
    #[test]
    fn a_resume_keeps_the_rows_before_it_and_refuses_a_damaged_folder() {
        let dir =
            std::env::temp_dir().join(format!("fretting-output-resume-{}", std::process::id()));
        fs::remove_dir_all(&dir).ok();
        drop(Output::open(&dir, &[], 1.0, None, lock(&dir).unwrap()).unwrap());
        let header = fs::read_to_string(dir.join("history.csv")).unwrap();
        let width = header.trim_end().split(',').count();
        let row = |k: usize| format!("{k}{}\n", ",0".repeat(width - 1));
        let rows = |ks: &[usize]| header.clone() + &ks.iter().map(|k| row(*k)).collect::<String>();
        let open = |done: usize, rows: usize, snapshots: usize| {
            Output::open(
                &dir,
                &[],
                1.0,
                Some((done, Folder { rows, snapshots })),
                lock(&dir).unwrap(),
            )
        };
        fs::write(dir.join("history.csv"), rows(&[1, 2, 3])).unwrap();
        drop(open(2, 2, 0).unwrap());
        assert_eq!(fs::read_to_string(dir.join("history.csv")).unwrap(), rows(&[1, 2]));
        let refused = |what: &str, expect: &str, open: &dyn Fn() -> Result<Output>| {
            let e = open().err().unwrap_or_else(|| panic!("{what}: resumed")).to_string();
            assert!(e.contains(expect), "{what}: {e}");
        };
        fs::write(dir.join("history.csv"), rows(&[1, 3])).unwrap();
        refused("a row deleted", "history.csv: it holds 2 rows up to increment 3", &|| {
            open(3, 3, 0)
        });
        fs::write(dir.join("history.csv"), rows(&[1]) + "2,x\n").unwrap();
        refused("a row mangled", "line 3 is not a row", &|| open(2, 2, 0));
        fs::write(dir.join("history.csv"), [0xff, 0xfe, b'\n']).unwrap();
        refused("not text", "not text", &|| open(1, 1, 0));
        fs::remove_file(dir.join("history.csv")).unwrap();
        refused("history missing", "history.csv: missing", &|| open(1, 1, 0));
        fs::write(dir.join("history.csv"), rows(&[1])).unwrap();
        refused("index missing", "snapshots.csv: it lists 0 snapshots", &|| open(1, 1, 1));
        let index = column::SNAPSHOTS.join(",") + "\n0,1,0,1e0,end of segment 1\n";
        fs::write(dir.join("snapshots.csv"), index).unwrap();
        refused("surface missing", "surface_00000.csv: missing", &|| open(1, 1, 1));
        let older = header.replace(&format!(",{}", column::WORN_VOLUME_INCREMENT), "") + &row(1);
        fs::write(dir.join("history.csv"), &older).unwrap();
        refused("another version", "history.csv: its columns are not this version's", &|| {
            open(1, 1, 0)
        });
        assert_eq!(fs::read_to_string(dir.join("history.csv")).unwrap(), older);
        fs::remove_dir_all(&dir).ok();
    }
}
