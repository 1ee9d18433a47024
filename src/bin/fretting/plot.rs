//! PNG plots: those of a run directory, rendered from the CSV files the run wrote (so
//! they can be redrawn after a resumed or finished run): pressure and wear-gap profiles
//! along the symmetry line t = t_min, colour maps of both over the contact surface at
//! the last output, and the evolution of maximum pressure and worn volume; and the one
//! line/point chart behind them, which the examples' studies use too.
use fretting::error::{Error, Result};
use fretting::output::{column, plots};
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

static FONT: Once = Once::new();

/// DejaVu Sans is embedded: a machine without fonts still gets labelled plots.
fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

fn err<E: std::fmt::Debug>(what: &Path) -> impl FnOnce(E) -> Error + '_ {
    move |e| Error::InvalidInput(format!("plotting {}: {e:?}", what.display()))
}

/// A CSV table: header names and numeric columns (non-numbers read as NaN).
struct Table {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn read(path: &Path) -> Result<Table> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let mut lines = text.lines();
        let names = lines.next().unwrap_or("").split(',').map(str::to_string).collect();
        let rows = lines.map(|l| l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect()).collect();
        Ok(Table { names, rows })
    }
    fn col(&self, name: &str) -> Result<Vec<f64>> {
        let k = self.names.iter().position(|n| n == name).ok_or_else(|| Error::InvalidInput(format!("column {name} missing")))?;
        Ok(self.rows.iter().map(|r| r.get(k).copied().unwrap_or(f64::NAN)).collect())
    }
}

/// The snapshots of the run: index, cycle and label.
fn snapshots(dir: &Path) -> Result<Vec<(usize, usize, String)>> {
    let path = dir.join("snapshots.csv");
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    Ok(text
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.splitn(5, ',').collect();
            Some((f.first()?.parse().ok()?, f.get(2)?.parse().ok()?, f.get(4)?.to_string()))
        })
        .collect())
}

/// The axis range of `values`: from 0 (or below the least) to above the largest; on a
/// log axis (values already log10) exactly the data's range.
fn range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (lo, hi) = values.filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if log {
        return if hi > lo { (lo, hi) } else { (lo - 0.5, hi + 0.5) };
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 * hi.abs().max(1e-30) };
    (lo.min(0.0) - if lo < 0.0 { pad } else { 0.0 }, hi + pad)
}

/// Viridis-like colour for `x` in [0, 1].
fn colour(x: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0), (253.0, 231.0, 37.0)];
    let x = x.clamp(0.0, 1.0) * 4.0;
    let k = (x.floor() as usize).min(3);
    let f = x - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let m = |p: f64, q: f64| (p + (q - p) * f) as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

const PALETTE: [RGBColor; 8] = [RGBColor(31, 119, 180), RGBColor(255, 127, 14), RGBColor(44, 160, 44), RGBColor(214, 39, 40), RGBColor(148, 103, 189), RGBColor(140, 86, 75), RGBColor(227, 119, 194), RGBColor(23, 190, 207)];

/// How `chart` draws.
#[derive(Debug, Clone, Copy, Default)]
pub struct Chart<'a> {
    pub title: &'a str,
    /// A line under the title (e.g. machine and commit); empty for none.
    pub caption: &'a str,
    pub x: &'a str,
    pub y: &'a str,
    /// Logarithmic axes (points with a non-positive coordinate are left out).
    pub log: bool,
    /// Draw each series as a line, as points, or both.
    pub lines: bool,
    pub points: bool,
}

/// A chart of labelled series. Log axes are drawn as linear axes of log10 of the data
/// with the ticks labelled in powers of ten.
pub fn chart(path: &Path, c: &Chart, series: &[(String, Vec<(f64, f64)>)]) -> Result<()> {
    register_font();
    let map = |v: f64| if c.log { v.log10() } else { v };
    let series: Vec<(&str, Vec<(f64, f64)>)> =
        series.iter().map(|(name, pts)| (name.as_str(), pts.iter().filter(|p| !c.log || (p.0 > 0.0 && p.1 > 0.0)).map(|p| (map(p.0), map(p.1))).collect())).collect();
    if c.log && series.iter().all(|s| s.1.is_empty()) {
        return Err(Error::InvalidInput(format!("plotting {}: no positive points", path.display())));
    }
    let root = BitMapBackend::new(path, (1100, 750)).into_drawing_area();
    root.fill(&WHITE).map_err(err(path))?;
    let (top, body) = root.split_vertically(if c.caption.is_empty() { 40 } else { 60 });
    top.draw(&Text::new(c.title.to_string(), (20, 8), ("sans-serif", 22))).map_err(err(path))?;
    top.draw(&Text::new(c.caption.to_string(), (20, 36), ("sans-serif", 14))).map_err(err(path))?;
    let pad = |(lo, hi): (f64, f64)| if c.log { (lo - 0.2, hi + 0.3) } else { (lo, hi) };
    let (x0, x1) = pad(range(series.iter().flat_map(|s| s.1.iter().map(|p| p.0)), c.log));
    let (y0, y1) = pad(range(series.iter().flat_map(|s| s.1.iter().map(|p| p.1)), c.log));
    let mut chart = ChartBuilder::on(&body).margin(15).x_label_area_size(45).y_label_area_size(80).build_cartesian_2d(x0..x1, y0..y1).map_err(err(path))?;
    let power = |v: &f64| format!("1e{:.0}", v);
    let plain = |v: &f64| format!("{v}");
    let fmt: &dyn Fn(&f64) -> String = if c.log { &power } else { &plain };
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(c.x).y_desc(c.y).label_style(("sans-serif", 15)).x_label_formatter(fmt).y_label_formatter(fmt);
    if c.log {
        mesh.x_labels(((x1 - x0).ceil() as usize + 1).max(2)).y_labels(((y1 - y0).ceil() as usize + 1).max(2));
    }
    mesh.draw().map_err(err(path))?;
    for (k, (name, pts)) in series.iter().enumerate() {
        let col = PALETTE[k % PALETTE.len()];
        if c.lines {
            let s = chart.draw_series(LineSeries::new(pts.iter().copied(), col.stroke_width(2))).map_err(err(path))?;
            if !c.points {
                s.label(*name).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
            }
        }
        if c.points {
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 4, col.filled())))
                .map_err(err(path))?
                .label(*name)
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, col.filled()));
        }
    }
    if series.len() > 1 || !series.first().is_some_and(|s| s.0.is_empty()) {
        chart.configure_series_labels().position(SeriesLabelPosition::UpperRight).background_style(WHITE.mix(0.85)).border_style(BLACK).label_font(("sans-serif", 14)).draw().map_err(err(path))?;
    }
    root.present().map_err(err(path))
}

/// Line plot of several labelled series (linear axes).
fn lines(path: &Path, title: &str, xdesc: &str, ydesc: &str, series: &[(String, Vec<(f64, f64)>)]) -> Result<()> {
    chart(path, &Chart { title, x: xdesc, y: ydesc, lines: true, ..Default::default() }, series)
}

/// Colour map of nodal `values` on the (s, t) node grid, with a colour bar.
fn map(path: &Path, title: &str, unit: &str, s: &[f64], t: &[f64], values: &[f64]) -> Result<()> {
    let root = BitMapBackend::new(path, (820, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(err(path))?;
    let (main, bar) = root.split_horizontally(700);
    let (s0, s1) = range(s.iter().copied(), false);
    let (t0, t1) = range(t.iter().copied(), false);
    let (v0, v1) = (values.iter().copied().fold(f64::INFINITY, f64::min), values.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    let scale = |v: f64| if v1 > v0 { (v - v0) / (v1 - v0) } else { 0.5 };
    let mut chart = ChartBuilder::on(&main)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(s0..s1, t0..t1)
        .map_err(err(path))?;
    chart.configure_mesh().disable_mesh().x_desc("s (m)").y_desc("t (m)").label_style(("sans-serif", 15)).draw().map_err(err(path))?;
    // Each node colours its tributary rectangle (midpoints to its neighbours).
    let mut ss: Vec<f64> = s.to_vec();
    let mut ts: Vec<f64> = t.to_vec();
    for v in [&mut ss, &mut ts] {
        v.sort_by(f64::total_cmp);
        v.dedup();
    }
    let cell = |axis: &[f64], x: f64| -> (f64, f64) {
        let k = axis.iter().position(|a| *a == x).unwrap_or(0);
        let lo = if k > 0 { 0.5 * (axis[k - 1] + x) } else { x };
        let hi = if k + 1 < axis.len() { 0.5 * (axis[k + 1] + x) } else { x };
        (lo, hi)
    };
    chart
        .draw_series(s.iter().zip(t).zip(values).map(|((&a, &b), &v)| {
            let (sl, sh) = cell(&ss, a);
            let (tl, th) = cell(&ts, b);
            Rectangle::new([(sl, tl), (sh, th)], colour(scale(v)).filled())
        }))
        .map_err(err(path))?;
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(60)
        .margin_bottom(60)
        .y_label_area_size(70)
        .caption(unit, ("sans-serif", 16))
        .build_cartesian_2d(0.0..1.0, v0.min(v1)..v1.max(v0 + 1e-300))
        .map_err(err(path))?;
    cb.configure_mesh().disable_mesh().disable_x_axis().label_style(("sans-serif", 13)).draw().map_err(err(path))?;
    let n = 100;
    cb.draw_series((0..n).map(|k| {
        let (a, b) = (v0 + (v1 - v0) * k as f64 / n as f64, v0 + (v1 - v0) * (k + 1) as f64 / n as f64);
        Rectangle::new([(0.0, a), (1.0, b)], colour((k as f64 + 0.5) / n as f64).filled())
    }))
    .map_err(err(path))?;
    root.present().map_err(err(path))
}

/// Renders every plot of the run in `dir`; `ramp` picks the ramp of the cycle whose
/// outputs the profiles compare (None: the last output's). Returns the files written.
pub fn render(dir: &Path, ramp: Option<usize>) -> Result<Vec<PathBuf>> {
    register_font();
    let mut written = Vec::new();
    let snaps = snapshots(dir)?;
    if snaps.is_empty() {
        return Ok(written);
    }
    let surface = |k: usize| Table::read(&dir.join(format!("surface_{k:05}.csv")));
    let ramp_of = |label: &str| label.rsplit(' ').next().and_then(|x| x.parse::<usize>().ok());
    let wanted = ramp.or_else(|| ramp_of(&snaps.last().unwrap().2));
    let mut chosen: Vec<&(usize, usize, String)> = snaps.iter().filter(|s| s.1 == 0 || ramp_of(&s.2) == wanted).collect();
    if chosen.is_empty() {
        chosen = snaps.iter().collect();
    }
    // At most eight curves, spread evenly, always the first and the last.
    if chosen.len() > 8 {
        let n = chosen.len();
        chosen = (0..8).map(|k| chosen[k * (n - 1) / 7]).collect();
    }
    let mut pressure = Vec::new();
    let mut wear = Vec::new();
    for (k, _, label) in &chosen {
        let tab = surface(*k)?;
        let (s, t) = (tab.col(column::S)?, tab.col(column::T)?);
        let t_min = t.iter().copied().fold(f64::INFINITY, f64::min);
        let on_line: Vec<usize> = (0..s.len()).filter(|&i| t[i] == t_min).collect();
        let (p, w) = (tab.col(column::PRESSURE)?, tab.col(column::WEAR)?);
        pressure.push((label.clone(), on_line.iter().map(|&i| (s[i], p[i] * 1e-6)).collect()));
        wear.push((label.clone(), on_line.iter().map(|&i| (s[i], w[i] * 1e6)).collect()));
    }
    for (name, title, ydesc, series) in [
        (plots::PRESSURE_PROFILE, "Contact pressure along the symmetry line", "pressure (MPa)", &pressure),
        (plots::WEAR_PROFILE, "Wear gap along the symmetry line", "wear gap (µm)", &wear),
    ] {
        let path = dir.join(name);
        lines(&path, title, "s (m)", ydesc, series)?;
        written.push(path);
    }
    let (last, _, label) = chosen.last().unwrap();
    let tab = surface(*last)?;
    let (s, t) = (tab.col(column::S)?, tab.col(column::T)?);
    for (name, title, unit, col, f) in [(plots::PRESSURE_MAP, "Contact pressure", "MPa", column::PRESSURE, 1e-6), (plots::WEAR_MAP, "Wear gap", "µm", column::WEAR, 1e6)] {
        let path = dir.join(name);
        let v: Vec<f64> = tab.col(col)?.into_iter().map(|x| x * f).collect();
        map(&path, &format!("{title}, {label}"), unit, &s, &t, &v)?;
        written.push(path);
    }
    // Evolution: against cycles where the program cycles, else against increments.
    let hist = Table::read(&dir.join("history.csv"))?;
    let (cycle, inc) = (hist.col(column::CYCLE)?, hist.col(column::INCREMENT)?);
    let (pmax, worn) = (hist.col(column::MAX_PRESSURE)?, hist.col(column::WORN_VOLUME)?);
    let cycles = cycle.iter().any(|c| *c > 0.0);
    let mut count = std::collections::BTreeMap::<i64, usize>::new();
    cycle.iter().for_each(|c| *count.entry(*c as i64).or_default() += 1);
    let mut seen = std::collections::BTreeMap::<i64, usize>::new();
    let x: Vec<f64> = (0..cycle.len())
        .map(|i| {
            let c = cycle[i] as i64;
            let pos = seen.entry(c).or_default();
            *pos += 1;
            match (cycles, c) {
                (false, _) => inc[i],
                (true, 0) => f64::NAN,
                (true, c) => (c - 1) as f64 + *pos as f64 / count[&c] as f64,
            }
        })
        .collect();
    let xdesc = if cycles { "cycles" } else { "increment" };
    for (name, title, ydesc, y, f) in [
        (plots::MAX_PRESSURE_EVOLUTION, "Maximum contact pressure", "max pressure (MPa)", &pmax, 1e-6),
        (plots::WORN_VOLUME_EVOLUTION, "Worn volume", "worn volume (mm³)", &worn, 1e9),
    ] {
        let path = dir.join(name);
        let pts: Vec<(f64, f64)> = x.iter().zip(y.iter()).filter(|(a, _)| a.is_finite()).map(|(a, b)| (*a, b * f)).collect();
        lines(&path, title, xdesc, ydesc, &[(String::new(), pts)])?;
        written.push(path);
    }
    Ok(written)
}
