//! `fretting compare`: runs of one scene refined in space or in time, side by side per
//! cycle. For each run directory the state at the end of one ramp of every cycle
//! (`fretting::output::cycle_ends`: worn volume, largest pressure, normal force, stick
//! area) goes into `compare.csv` and three charts (worn volume, its distance from the
//! limit or the last run, largest pressure); given the refinement ratio of three
//! runs or more, listed coarse to fine, the observed order and the Richardson limit of
//! the finest three (`fretting::convergence::richardson`) at every cycle all three have.
use crate::plot::{chart, Chart};
use fretting::convergence::richardson;
use fretting::error::{Error, Result};
use fretting::output::{cycle_ends, CycleEnd};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub const CSV: &str = "compare.csv";
pub const WORN_VOLUME: &str = "compare_worn_volume.png";
pub const MAX_PRESSURE: &str = "compare_max_pressure.png";
pub const WORN_VOLUME_ERROR: &str = "compare_worn_volume_error.png";

/// What to compare.
pub struct Options {
    pub dirs: Vec<PathBuf>,
    pub out: PathBuf,
    /// The ramp of each cycle (0 for the first) at whose end the runs are compared.
    pub ramp: usize,
    /// The ratio of successive refinements (elements per side, increments per cycle).
    pub refinement: Option<f64>,
}

/// A run's label in the files: its directory's name, made safe for a CSV header.
fn label(dir: &Path) -> String {
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| dir.display().to_string());
    name.chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '.' { c } else { '_' })
        .collect()
}

/// The per-cycle Richardson order and limit of `value` over the finest three runs.
fn extrapolated(
    ends: &[BTreeMap<usize, CycleEnd>],
    q: f64,
    value: fn(&CycleEnd) -> f64,
) -> BTreeMap<usize, (f64, f64)> {
    let three = &ends[ends.len() - 3..];
    three[2]
        .keys()
        .filter_map(|c| {
            Some((
                *c,
                richardson(
                    [value(three[0].get(c)?), value(three[1].get(c)?), value(three[2].get(c)?)],
                    q,
                )?,
            ))
        })
        .collect()
}

/// Writes `compare.csv` and the charts into `o.out`; returns a table of selected cycles
/// (1, 2, 5, 10, 20, 50, ... and the last that all runs have) for the terminal.
pub fn compare(o: &Options) -> Result<String> {
    check(o)?;
    let c = Comparison::read(o)?;
    std::fs::create_dir_all(&o.out).map_err(|e| Error::io(&o.out, e))?;
    let path = o.out.join(CSV);
    std::fs::write(&path, c.csv()).map_err(|e| Error::io(&path, e))?;
    let at = format!("at the end of ramp {} of each cycle", o.ramp + 1);
    c.charts(&o.out, &at)?;
    c.distance_chart(&o.out, &at)?;
    let mut table = c.table(&at);
    write!(
        table,
        "wrote {}, {}, {}, {}",
        path.display(),
        o.out.join(WORN_VOLUME).display(),
        o.out.join(WORN_VOLUME_ERROR).display(),
        o.out.join(MAX_PRESSURE).display()
    )
    .unwrap();
    Ok(table)
}

/// Refuses fewer than two runs, and a refinement ratio not above 1 or without three runs.
fn check(o: &Options) -> Result<()> {
    if o.dirs.len() < 2 {
        return Err(Error::invalid("DIR", "compare needs two run directories or more"));
    }
    if let Some(q) = o.refinement {
        if !(q > 1.0 && q.is_finite()) {
            return Err(Error::invalid(
                "--refinement",
                format!("{q}: the ratio of successive refinements must be above 1"),
            ));
        }
        if o.dirs.len() < 3 {
            return Err(Error::invalid(
                "--refinement",
                "Richardson's extrapolation needs three runs or more, coarse to fine",
            ));
        }
    }
    Ok(())
}

/// The runs' cycle ends side by side, with the Richardson order and limit per cycle
/// when the refinement ratio is given.
struct Comparison {
    labels: Vec<String>,
    ends: Vec<BTreeMap<usize, CycleEnd>>,
    /// Every cycle some run has.
    cycles: Vec<usize>,
    refinement: Option<f64>,
    worn: BTreeMap<usize, (f64, f64)>,
    pressure: BTreeMap<usize, (f64, f64)>,
}

impl Comparison {
    fn read(o: &Options) -> Result<Comparison> {
        let mut labels: Vec<String> = o.dirs.iter().map(|d| label(d)).collect();
        if (1..labels.len()).any(|k| labels[..k].contains(&labels[k])) {
            labels = (1..=labels.len()).map(|k| format!("run{k}")).collect();
        }
        let mut ends = Vec::new();
        for d in &o.dirs {
            let e = cycle_ends(d, o.ramp)?;
            if e.is_empty() {
                return Err(Error::invalid(
                    d.display(),
                    format!(
                        "no cycle with a ramp {} in its history.csv (compare takes cyclic runs)",
                        o.ramp + 1
                    ),
                ));
            }
            ends.push(e.into_iter().map(|c| (c.cycle, c)).collect::<BTreeMap<_, _>>());
        }
        let q = o.refinement;
        let worn = q.map(|q| extrapolated(&ends, q, |c| c.worn_volume)).unwrap_or_default();
        let pressure = q.map(|q| extrapolated(&ends, q, |c| c.max_pressure)).unwrap_or_default();
        let cycles: Vec<usize> = ends
            .iter()
            .flat_map(|e| e.keys().copied())
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        Ok(Comparison { labels, ends, cycles, refinement: q, worn, pressure })
    }

    /// `compare.csv`: per cycle, each run's worn volume, largest pressure, normal force
    /// and stick area, then the order and limit of the first two.
    fn csv(&self) -> String {
        let mut csv = String::from("cycle");
        for l in &self.labels {
            write!(
                csv,
                ",{l}_worn_volume_m3,{l}_max_pressure_Pa,{l}_normal_force_N,{l}_stick_area_m2"
            )
            .unwrap();
        }
        if self.refinement.is_some() {
            csv.push_str(
                ",order_worn_volume,limit_worn_volume_m3,order_max_pressure,limit_max_pressure_Pa",
            );
        }
        csv.push('\n');
        let cell = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:e}"));
        for c in &self.cycles {
            write!(csv, "{c}").unwrap();
            for e in &self.ends {
                let r = e.get(c);
                for v in [
                    r.map(|r| r.worn_volume),
                    r.map(|r| r.max_pressure),
                    r.map(|r| r.normal_force),
                    r.map(|r| r.stick_area),
                ] {
                    write!(csv, ",{}", cell(v)).unwrap();
                }
            }
            if self.refinement.is_some() {
                let (w, p) = (self.worn.get(c), self.pressure.get(c));
                write!(
                    csv,
                    ",{},{},{},{}",
                    cell(w.map(|x| x.0)),
                    cell(w.map(|x| x.1)),
                    cell(p.map(|x| x.0)),
                    cell(p.map(|x| x.1))
                )
                .unwrap();
            }
            csv.push('\n');
        }
        csv
    }

    /// The charts of the worn volume and the largest pressure over the cycles, with the
    /// Richardson limit as one more line.
    fn charts(&self, out: &Path, at: &str) -> Result<()> {
        for (name, title, y, scale, value, limit) in [
            (
                WORN_VOLUME,
                "Worn volume",
                "worn volume (mm³)",
                1e9,
                (|c: &CycleEnd| c.worn_volume) as fn(&CycleEnd) -> f64,
                &self.worn,
            ),
            (
                MAX_PRESSURE,
                "Largest pressure",
                "largest pressure (MPa)",
                1e-6,
                |c: &CycleEnd| c.max_pressure,
                &self.pressure,
            ),
        ] {
            let mut series: Vec<(String, Vec<(f64, f64)>)> = self
                .labels
                .iter()
                .zip(&self.ends)
                .map(|(l, e)| {
                    (l.clone(), e.values().map(|r| (r.cycle as f64, scale * value(r))).collect())
                })
                .collect();
            if !limit.is_empty() {
                series.push((
                    "Richardson limit of the finest three".into(),
                    limit.iter().map(|(c, (_, v))| (*c as f64, scale * v)).collect(),
                ));
            }
            let title = format!("{title} {at} (modelled part)");
            chart(
                &out.join(name),
                &Chart {
                    title: &title,
                    x: "cycle",
                    y,
                    lines: true,
                    points: self.cycles.len() <= 60,
                    ..Default::default()
                },
                &series,
            )?;
        }
        Ok(())
    }

    /// How far each run's worn volume lies from the limit (or, without one, from the
    /// finest run's), in percent per cycle.
    fn distance_chart(&self, out: &Path, at: &str) -> Result<()> {
        let ends = &self.ends;
        let (reference, against): (BTreeMap<usize, f64>, &str) = match self.refinement {
            Some(_) => {
                (self.worn.iter().map(|(c, (_, l))| (*c, *l)).collect(), "the Richardson limit")
            }
            None => (
                ends[ends.len() - 1].iter().map(|(c, r)| (*c, r.worn_volume)).collect(),
                "the last run",
            ),
        };
        let series: Vec<(String, Vec<(f64, f64)>)> = self
            .labels
            .iter()
            .zip(ends)
            .map(|(l, e)| {
                (
                    l.clone(),
                    reference
                        .iter()
                        .filter_map(|(c, v)| {
                            Some((*c as f64, 100.0 * (e.get(c)?.worn_volume / v - 1.0)))
                        })
                        .collect(),
                )
            })
            .collect();
        let title = format!("Worn volume {at} over {against}");
        let y = format!("worn volume / {against} - 1 (%)");
        chart(
            &out.join(WORN_VOLUME_ERROR),
            &Chart {
                title: &title,
                x: "cycle",
                y: &y,
                lines: true,
                points: true,
                ..Default::default()
            },
            &series,
        )
    }

    /// The terminal's table: cycles 1, 2, 5, 10, 20, 50, ... and the last all runs share.
    fn table(&self, at: &str) -> String {
        let ends = &self.ends;
        let shared: Vec<usize> = self
            .cycles
            .iter()
            .copied()
            .filter(|c| ends.iter().all(|e| e.contains_key(c)))
            .collect();
        let round = |c: usize| [1, 2, 5].iter().any(|m| (0..10).any(|k| c == m * 10usize.pow(k)));
        let mut table = format!("worn volume {at} (m^3)\ncycle");
        for l in &self.labels {
            write!(table, "  {l:>14}").unwrap();
        }
        if self.refinement.is_some() {
            write!(table, "  {:>7}  {:>14}  {:>10}", "order", "limit", "finest +%").unwrap();
        }
        table.push('\n');
        for (k, c) in shared.iter().enumerate() {
            if !round(*c) && k + 1 != shared.len() {
                continue;
            }
            write!(table, "{c:>5}").unwrap();
            for e in ends {
                write!(table, "  {:>14.6e}", e[c].worn_volume).unwrap();
            }
            match self.worn.get(c) {
                Some((p, l)) => write!(
                    table,
                    "  {p:>7.2}  {l:>14.6e}  {:>10.2}",
                    100.0 * (ends[ends.len() - 1][c].worn_volume / l - 1.0)
                )
                .unwrap(),
                None if self.refinement.is_some() => write!(table, "  {:>7}", "-").unwrap(),
                None => {}
            }
            table.push('\n');
        }
        table
    }
}
