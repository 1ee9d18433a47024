//! PNG plots: those of a run directory, rendered from the CSV files the run wrote (so
//! they can be redrawn after a resumed or finished run): pressure and wear-gap profiles
//! along the symmetry line t = t_min, colour maps of both over the contact surface at
//! the last output, and the evolution of maximum pressure and worn volume; and the one
//! line/point chart behind them, which the examples' studies use too.
use fretting::error::{Error, Result};
use fretting::output::{column, plots};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

static FONT: Once = Once::new();

/// DejaVu Sans is embedded: a machine without fonts still gets labelled plots.
fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

fn err<E: std::fmt::Debug>(what: &Path) -> impl FnOnce(E) -> Error + '_ {
    move |e| Error::invalid(what.display(), format!("plotting: {e:?}"))
}

thread_local! {
    /// The pixels of this thread's pictures, reused from one to the next: fresh memory is
    /// dear (a page fault per 4 kB), and each picture is 2.5 MB.
    static PIXELS: std::cell::RefCell<Vec<u8>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Draws a picture of `(width, height)` pixels with `draw` in memory and writes it to
/// `path` as an RGB PNG (the Paeth filter on every row, the png crate's default compression:
/// its fast one; choosing the filter per row took a third of the plots' CPU for 17 % smaller files).
fn png(
    path: &Path,
    (w, h): (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend, Shift>) -> Result<()>,
) -> Result<()> {
    PIXELS.with_borrow_mut(|rgb| {
        rgb.clear();
        rgb.resize(3 * w as usize * h as usize, 0);
        {
            let root = BitMapBackend::with_buffer(rgb, (w, h)).into_drawing_area();
            draw(&root)?;
            root.present().map_err(err(path))?;
        }
        let file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
        let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_filter(png::FilterType::Paeth);
        encoder.set_adaptive_filter(png::AdaptiveFilterType::NonAdaptive);
        let mut writer = encoder.write_header().map_err(err(path))?;
        writer.write_image_data(rgb).map_err(err(path))?;
        writer.finish().map_err(err(path))
    })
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
        let rows =
            lines.map(|l| l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect()).collect();
        Ok(Table { names, rows })
    }
    fn col(&self, name: &str) -> Result<Vec<f64>> {
        let k = self
            .names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| Error::invalid(name, "column missing"))?;
        Ok(self.rows.iter().map(|r| r.get(k).copied().unwrap_or(f64::NAN)).collect())
    }
}

/// The in-plane coordinates of a surface table: the two of x, y, z that vary over the
/// surface (a face of a box or the half-space's z = 0), with their names.
fn in_plane(tab: &Table) -> Result<([Vec<f64>; 2], [&'static str; 2])> {
    let mut varying = Vec::new();
    let mut fixed = Vec::new();
    for (name, col) in [("x", column::X), ("y", column::Y), ("z", column::Z)] {
        let v = tab.col(col)?;
        let (lo, hi) =
            v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(*x), b.max(*x)));
        if hi > lo {
            varying.push((v, name))
        } else {
            fixed.push((v, name))
        }
    }
    // A single row or node of the grid varies along fewer: fill up with fixed ones.
    let mut found = varying;
    found.extend(fixed.into_iter().take(2usize.saturating_sub(found.len())));
    match <[_; 2]>::try_from(found) {
        Ok([(a, na), (b, nb)]) => Ok(([a, b], [na, nb])),
        Err(f) => Err(Error::invalid(
            "history.csv",
            format!("the contact surface varies along {} coordinates, not 2", f.len()),
        )),
    }
}

/// A log axis's label at `v` = log10 of the value: `1e6` at a power of ten, else two
/// significant digits (`2.5e6`), so that ticks inside a decade differ.
fn power_label(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        return format!("1e{:.0}", v.round());
    }
    let x = 10f64.powf(v);
    let e = x.log10().floor();
    format!("{:.1}e{:.0}", x / 10f64.powf(e), e)
}

/// The scale and unit that put the largest magnitude of `values` (SI, in `si`: "m",
/// "Pa", "N" or "m³") between 1 and 1000: µm for a 0.4 mm patch, MPa for a pressure.
fn unit(values: impl Iterator<Item = f64>, si: &str) -> (f64, String) {
    let top = values.fold(0.0f64, |m, v| if v.is_finite() { m.max(v.abs()) } else { m });
    let choices: &[(f64, &str)] = match si {
        "m" => &[(1e9, "nm"), (1e6, "µm"), (1e3, "mm"), (1.0, "m")],
        "Pa" => &[(1.0, "Pa"), (1e-3, "kPa"), (1e-6, "MPa"), (1e-9, "GPa")],
        "N" => &[(1e3, "mN"), (1.0, "N"), (1e-3, "kN"), (1e-6, "MN")],
        _ => &[(1e18, "µm³"), (1e9, "mm³"), (1e6, "cm³"), (1.0, "m³")],
    };
    // The largest unit in which the top value is at least 1 (the smallest for zero); a
    // volume's units are 1e9 apart, so 0.001 mm³ reads better than 1e6 µm³.
    let least = if choices[0].1 == "µm³" { 1e-3 } else { 1.0 };
    let pick = choices.iter().rev().find(|(f, _)| top * f >= least).unwrap_or(&choices[0]);
    (pick.0, pick.1.to_string())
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
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if log {
        return if hi > lo { (lo, hi) } else { (lo - 0.5, hi + 0.5) };
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 * hi.abs().max(1e-30) };
    (lo.min(0.0) - if lo < 0.0 { pad } else { 0.0 }, hi + pad)
}

/// A spacing no wider than that of the ticks plotters draws over [lo, hi] (at most
/// about a dozen): 1, 2 or 5 times a power of ten, for a twenty-fifth of the range.
fn tick_step(lo: f64, hi: f64) -> f64 {
    let raw = (hi - lo).abs() / 25.0;
    if !(raw > 0.0 && raw.is_finite()) {
        return 1.0;
    }
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * p).find(|s| *s >= raw).unwrap_or(10.0 * p)
}

/// A tick label with as many digits as ticks `step` apart need to differ: plain
/// decimals for steps of 1e-4 and more and values below 1e5, scientific notation otherwise (a worn
/// volume of 1e-15 m³ gets 2.0e-15, 4.0e-15, ... instead of a row of "0.0").
fn tick_label(v: f64, step: f64) -> String {
    if v.abs() < 1e-9 * step {
        return "0".into();
    }
    let top = v.abs().max(step);
    // Plain decimals for the whole axis when its step needs at most four of them.
    if step >= 1e-4 && top < 1e5 {
        let decimals = (-step.log10().floor()).max(0.0) as usize;
        format!("{v:.decimals$}")
    } else {
        let digits = (top.log10().floor() - step.log10().floor()).max(0.0) as usize;
        format!("{v:.digits$e}")
    }
}

/// Viridis-like colour for `x` in [0, 1].
fn colour(x: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let x = x.clamp(0.0, 1.0) * 4.0;
    let k = (x.floor() as usize).min(3);
    let f = x - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let m = |p: f64, q: f64| (p + (q - p) * f) as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(127, 127, 127),
];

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
    let series: Vec<(&str, Vec<(f64, f64)>)> = series
        .iter()
        .map(|(name, pts)| {
            (
                name.as_str(),
                pts.iter()
                    .filter(|p| !c.log || (p.0 > 0.0 && p.1 > 0.0))
                    .map(|p| (map(p.0), map(p.1)))
                    .collect(),
            )
        })
        .collect();
    if c.log && series.iter().all(|s| s.1.is_empty()) {
        return Err(Error::invalid(path.display(), "plotting: no positive points"));
    }
    png(path, (1100, 750), |root| {
        root.fill(&WHITE).map_err(err(path))?;
        let (top, body) = root.split_vertically(if c.caption.is_empty() { 40 } else { 60 });
        top.draw(&Text::new(c.title.to_string(), (20, 8), ("sans-serif", 22)))
            .map_err(err(path))?;
        top.draw(&Text::new(c.caption.to_string(), (20, 36), ("sans-serif", 14)))
            .map_err(err(path))?;
        let pad = |(lo, hi): (f64, f64)| if c.log { (lo - 0.2, hi + 0.3) } else { (lo, hi) };
        let (x0, x1) = pad(range(series.iter().flat_map(|s| s.1.iter().map(|p| p.0)), c.log));
        let (y0, y1) = pad(range(series.iter().flat_map(|s| s.1.iter().map(|p| p.1)), c.log));
        // The legend goes to the right of the plot, never over the data.
        let legend = series.len() > 1 || !series.first().is_some_and(|s| s.0.is_empty());
        let longest = series.iter().map(|s| s.0.chars().count()).max().unwrap_or(0);
        let width = if legend { (60 + 8 * longest as u32).clamp(120, 360) } else { 0 };
        let (plot_area, legend_area) = body.split_horizontally(1100 - width);
        let mut chart = ChartBuilder::on(&plot_area)
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err(path))?;
        let power = |v: &f64| power_label(*v);
        // Counts (cycles, increments) over a short range: no labels between whole numbers.
        let counts = !c.log
            && x1 - x0 < 10.0
            && series.iter().flat_map(|s| &s.1).all(|p| p.0.fract() == 0.0);
        let x_step = if counts { 1.0 } else { tick_step(x0, x1) };
        let y_step = tick_step(y0, y1);
        let (x_plain, y_plain) =
            (move |v: &f64| tick_label(*v, x_step), move |v: &f64| tick_label(*v, y_step));
        type Label<'a> = &'a dyn Fn(&f64) -> String;
        let (xf, yf): (Label, Label) = if c.log { (&power, &power) } else { (&x_plain, &y_plain) };
        let mut mesh = chart.configure_mesh();
        // plotters' grey grid (black at 10 % over white, at 20 % over that for the bold
        // lines) in the opaque greys it blends to: the same pixels to one grey level but at
        // crossings, drawn without blending, which took a sixth of a small scene's run.
        mesh.bold_line_style(RGBColor(185, 185, 185)).light_line_style(RGBColor(231, 231, 231));
        mesh.x_desc(c.x)
            .y_desc(c.y)
            .label_style(("sans-serif", 15))
            .x_label_formatter(xf)
            .y_label_formatter(yf);
        if c.log {
            // At least five labels on an axis, also one that spans less than a decade.
            let labels = |span: f64| ((span.ceil() as usize) + 1).max(6);
            mesh.x_labels(labels(x1 - x0)).y_labels(labels(y1 - y0));
        } else if counts {
            mesh.x_labels((x1 - x0).floor() as usize + 1);
        }
        mesh.draw().map_err(err(path))?;
        for (k, (name, pts)) in series.iter().enumerate() {
            let col = PALETTE[k % PALETTE.len()];
            if c.lines {
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), col.stroke_width(2)))
                    .map_err(err(path))?;
            }
            if c.points {
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 4, col.filled())))
                    .map_err(err(path))?;
            }
            if legend {
                let y = 30 + 24 * k as i32;
                let line = PathElement::new(vec![(5, y), (30, y)], col.stroke_width(2));
                legend_area.draw(&line).map_err(err(path))?;
                if c.points {
                    legend_area.draw(&Circle::new((17, y), 4, col.filled())).map_err(err(path))?;
                }
                let text = Text::new(name.to_string(), (38, y - 8), ("sans-serif", 14));
                legend_area.draw(&text).map_err(err(path))?;
            }
        }
        Ok(())
    })
}

/// Line plot of several labelled series (linear axes).
fn lines(
    path: &Path,
    title: &str,
    xdesc: &str,
    ydesc: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<()> {
    chart(path, &Chart { title, x: xdesc, y: ydesc, lines: true, ..Default::default() }, series)
}

/// Colour map of nodal `values` (in `unit`) on the node grid of the in-plane
/// coordinates (s, t), whose axis labels are `axes`, drawn to scale, with a colour bar.
fn map(
    path: &Path,
    title: &str,
    unit: &str,
    (s, t): (&[f64], &[f64]),
    axes: [String; 2],
    values: &[f64],
) -> Result<()> {
    let (s0, s1) = range(s.iter().copied(), false);
    let (t0, t1) = range(t.iter().copied(), false);
    // To scale: the plot area's height follows the patch's aspect (within 1:4 and 4:1).
    let (area, margins) = (600.0, (130.0, 115.0));
    let aspect = ((t1 - t0) / (s1 - s0)).clamp(0.25, 4.0);
    let (w, h) = if aspect <= 1.0 { (area, area * aspect) } else { (area / aspect, area) };
    let (width, height) = ((w + margins.0) as u32, (h + margins.1) as u32);
    png(path, (width + 120, height.max(300)), |root| {
        root.fill(&WHITE).map_err(err(path))?;
        let (main, bar) = root.split_horizontally(width);
        let (v0, v1) = (
            values.iter().copied().fold(f64::INFINITY, f64::min),
            values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
        let scale = |v: f64| if v1 > v0 { (v - v0) / (v1 - v0) } else { 0.5 };
        let mut chart = ChartBuilder::on(&main)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(s0..s1, t0..t1)
            .map_err(err(path))?;
        let [sx, tx] = axes;
        let (s_step, t_step) = (tick_step(s0, s1), tick_step(t0, t1));
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(sx.as_str())
            .y_desc(tx.as_str())
            .label_style(("sans-serif", 15))
            .x_label_formatter(&|v| tick_label(*v, s_step))
            .y_label_formatter(&|v| tick_label(*v, t_step))
            .draw()
            .map_err(err(path))?;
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
        let v_step = tick_step(v0, v1);
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .label_style(("sans-serif", 13))
            .y_label_formatter(&|v| tick_label(*v, v_step))
            .draw()
            .map_err(err(path))?;
        let n = 100;
        cb.draw_series((0..n).map(|k| {
            let (a, b) =
                (v0 + (v1 - v0) * k as f64 / n as f64, v0 + (v1 - v0) * (k + 1) as f64 / n as f64);
            Rectangle::new([(0.0, a), (1.0, b)], colour((k as f64 + 0.5) / n as f64).filled())
        }))
        .map_err(err(path))?;
        Ok(())
    })
}

fn lock<T>(m: &std::sync::Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// One plot to draw: it writes its PNG and returns the file's path.
type Job = Box<dyn FnOnce() -> Result<PathBuf> + Send>;

/// Draws the plots on every core (each PNG is independent; PNG filtering and
/// compression dominate), returning the files in the order of `jobs`.
fn render_all(jobs: Vec<Job>) -> Result<Vec<PathBuf>> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(jobs.len());
    let queue = std::sync::Mutex::new(jobs.into_iter().enumerate());
    let done = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let Some((k, job)) = lock(&queue).next() else { break };
                let result = job();
                lock(&done).push((k, result));
            });
        }
    });
    let mut done = done.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner);
    done.sort_by_key(|(k, _)| *k);
    done.into_iter().map(|(_, r)| r).collect()
}

/// Renders every plot of the run in `dir`; `ramp` picks the ramp of the cycle whose
/// outputs the profiles compare (None: the last output's). Returns the files written.
pub fn render(dir: &Path, ramp: Option<usize>) -> Result<Vec<PathBuf>> {
    register_font();
    let snaps = snapshots(dir)?;
    if snaps.is_empty() {
        return Ok(Vec::new());
    }
    let chosen = chosen(&snaps, ramp);
    let hist = Table::read(&dir.join("history.csv"))?;
    // A run without wear gets no wear plots: they would be empty.
    let worn = hist.col(column::WORN_VOLUME)?.iter().any(|v| *v > 0.0);
    let mut jobs = profile_jobs(dir, &chosen, worn)?;
    jobs.extend(map_jobs(dir, &chosen, worn)?);
    jobs.extend(evolution_jobs(dir, &hist, worn)?);
    jobs.extend(loop_job(dir, &hist)?);
    jobs.extend(crack_initiation_job(dir)?);
    render_all(jobs)
}

/// A snapshot: its output number, cycle and label.
type Snapshot = (usize, usize, String);

/// The outputs the profiles compare: those at the end of ramp `ramp` of each cycle (or
/// the last output's ramp) beside the ones outside cycles; at most eight, spread evenly,
/// always the first and the last.
fn chosen(snaps: &[Snapshot], ramp: Option<usize>) -> Vec<&Snapshot> {
    // "cycle 5 (end of ramp 3)": the ramp's number (none for a segment's end).
    let ramp_of = |label: &str| {
        label.split_once("ramp ").and_then(|(_, x)| x.trim_end_matches(')').parse::<usize>().ok())
    };
    let wanted = ramp.or_else(|| ramp_of(&snaps.last().unwrap().2));
    let mut chosen: Vec<&Snapshot> =
        snaps.iter().filter(|s| s.1 == 0 || ramp_of(&s.2) == wanted).collect();
    if chosen.is_empty() {
        chosen = snaps.iter().collect();
    }
    if chosen.len() > 8 {
        let n = chosen.len();
        chosen = (0..8).map(|k| chosen[k * (n - 1) / 7]).collect();
    }
    chosen
}

/// The surface table of output `k`.
fn surface(dir: &Path, k: usize) -> Result<Table> {
    Table::read(&dir.join(format!("surface_{k:05}.csv")))
}

/// The pressure and (`worn`) wear profiles along the symmetry line of the chosen outputs.
fn profile_jobs(dir: &Path, chosen: &[&Snapshot], worn: bool) -> Result<Vec<Job>> {
    // Per output: its label and the (s, pressure, wear) of the nodes on the line (SI).
    let mut lines_of = Vec::new();
    let mut axes = ["x", "y"];
    for (k, _, label) in chosen {
        let tab = surface(dir, *k)?;
        let ([s, t], names) = in_plane(&tab)?;
        axes = names;
        let t_min = t.iter().copied().fold(f64::INFINITY, f64::min);
        let (p, w) = (tab.col(column::PRESSURE)?, tab.col(column::WEAR)?);
        let on_line: Vec<[f64; 3]> =
            (0..s.len()).filter(|&i| t[i] == t_min).map(|i| [s[i], p[i], w[i]]).collect();
        lines_of.push((label.clone(), on_line));
    }
    let all = |k: usize| lines_of.iter().flat_map(move |(_, l)| l.iter().map(move |r| r[k]));
    let (fs, us) = unit(all(0), "m");
    let mut jobs: Vec<Job> = Vec::new();
    for (name, title, what, k, si) in [
        (plots::PRESSURE_PROFILE, "Contact pressure along the symmetry line", "pressure", 1, "Pa"),
        (plots::WEAR_PROFILE, "Wear gap along the symmetry line", "wear gap", 2, "m"),
    ]
    .into_iter()
    .take(if worn { 2 } else { 1 })
    {
        let (f, u) = unit(all(k), si);
        let series: Vec<(String, Vec<(f64, f64)>)> = lines_of
            .iter()
            .map(|(label, l)| (label.clone(), l.iter().map(|r| (r[0] * fs, r[k] * f)).collect()))
            .collect();
        let path = dir.join(name);
        let (xdesc, ydesc) = (format!("{} ({us})", axes[0]), format!("{what} ({u})"));
        jobs.push(Box::new(move || lines(&path, title, &xdesc, &ydesc, &series).map(|_| path)));
    }
    Ok(jobs)
}

/// Maps of the last plotted output (the wear gap's when `worn`), and the pressure of the
/// first one to set beside it (how wear or running-in changed the contact).
fn map_jobs(dir: &Path, chosen: &[&Snapshot], worn: bool) -> Result<Vec<Job>> {
    let mut jobs: Vec<Job> = Vec::new();
    let (first, _, first_label) = chosen.first().unwrap();
    let (last, _, label) = chosen.last().unwrap();
    let mut maps = vec![
        (*last, label, plots::PRESSURE_MAP, "Contact pressure", "Pa", column::PRESSURE),
        (*last, label, plots::WEAR_MAP, "Wear gap", "m", column::WEAR),
    ];
    maps.truncate(if worn { 2 } else { 1 });
    if first != last {
        let p = (plots::PRESSURE_MAP_FIRST, "Contact pressure", "Pa", column::PRESSURE);
        maps.push((*first, first_label, p.0, p.1, p.2, p.3));
    }
    for (k, label, name, title, si, col) in maps {
        let tab = surface(dir, k)?;
        let ([s, t], axes) = in_plane(&tab)?;
        let path = dir.join(name);
        let (v, (f, u)) = (tab.col(col)?, unit(tab.col(col)?.into_iter(), si));
        let v: Vec<f64> = v.into_iter().map(|x| x * f).collect();
        let (fl, ul) = unit(s.iter().chain(&t).copied(), "m");
        let [s, t] = [s, t].map(|c| c.into_iter().map(|x| x * fl).collect::<Vec<f64>>());
        let title = format!("{title}, {label}");
        jobs.push(Box::new(move || {
            map(&path, &title, &u, (&s, &t), axes.map(|a| format!("{a} ({ul})")), &v).map(|_| path)
        }));
    }
    Ok(jobs)
}

/// The largest pressure and the worn volume over the run: per cycle where the program
/// cycles, else per increment (the worn volume when `worn`).
fn evolution_jobs(dir: &Path, hist: &Table, worn_at_all: bool) -> Result<Vec<Job>> {
    let mut jobs: Vec<Job> = Vec::new();
    let (cycle, inc) = (hist.col(column::CYCLE)?, hist.col(column::INCREMENT)?);
    let (pmax, worn) = (hist.col(column::MAX_PRESSURE)?, hist.col(column::WORN_VOLUME)?);
    let cycles = cycle.iter().any(|c| *c > 0.0);
    let xdesc = if cycles { "cycles" } else { "increment" };
    // In cyclic programs the maximum pressure swings within each cycle: one point per
    // cycle at its peak over the cycle, the worn volume at the cycle's end.
    let per_cycle = |y: &[f64], peak: bool| -> Vec<(f64, f64)> {
        let mut out = std::collections::BTreeMap::<i64, f64>::new();
        for (c, v) in cycle.iter().zip(y).filter(|(c, _)| **c > 0.0) {
            let e = out.entry(*c as i64).or_insert(*v);
            *e = if peak { e.max(*v) } else { *v };
        }
        out.into_iter().map(|(c, v)| (c as f64, v)).collect()
    };
    for (name, title, what, y, si, peak) in [
        (
            plots::MAX_PRESSURE_EVOLUTION,
            "Maximum contact pressure",
            "max pressure",
            &pmax,
            "Pa",
            true,
        ),
        (plots::WORN_VOLUME_EVOLUTION, "Worn volume", "worn volume", &worn, "m³", false),
    ]
    .into_iter()
    .take(if worn_at_all { 2 } else { 1 })
    {
        let path = dir.join(name);
        let (f, u) = unit(y.iter().copied(), si);
        let ydesc = format!("{what} ({u})");
        let pts: Vec<(f64, f64)> = match cycles {
            true => per_cycle(y, peak).into_iter().map(|(a, b)| (a, b * f)).collect(),
            false => inc.iter().zip(y.iter()).map(|(a, b)| (*a, b * f)).collect(),
        };
        let label = if cycles && peak {
            "peak of each cycle"
        } else if cycles {
            "end of each cycle"
        } else {
            ""
        };
        jobs.push(Box::new(move || {
            chart(
                &path,
                &Chart {
                    title,
                    x: xdesc,
                    y: &ydesc,
                    lines: true,
                    points: cycles && pts.len() <= 60,
                    ..Default::default()
                },
                &[(label.to_string(), pts)],
            )
            .map(|_| path)
        }));
    }
    Ok(jobs)
}

/// A fretting loop's elastic branch drawn with fewer increments than this is warned about.
const LOOP_BRANCH: usize = 5;

/// The increments after the loop's first stroke reversal (in position) until the force
/// has covered 95 % of its change over the stroke that follows: the elastic branch.
fn elastic_branch(pts: &[(f64, f64)]) -> usize {
    let dir = |k: usize| (pts[k + 1].0 - pts[k].0).signum();
    let Some(rev) =
        (1..pts.len().saturating_sub(1)).find(|&k| dir(k) != dir(k - 1) && dir(k) != 0.0)
    else {
        return usize::MAX;
    };
    let end =
        (rev + 1..pts.len()).find(|&k| k + 1 == pts.len() || dir(k) != dir(rev)).unwrap_or(rev);
    let (f0, f1) = (pts[rev].1, pts[end].1);
    (rev..=end)
        .find(|&k| (pts[k].1 - f0).abs() >= 0.95 * (f1 - f0).abs())
        .map_or(usize::MAX, |k| k - rev)
}

/// The fretting loop: the force the rig applies to the foundation along t (the negative
/// of the body's friction force on it) against the foundation's position, for the
/// first, a middle and the last cycle; none without cycles or tangential motion.
fn loop_job(dir: &Path, hist: &Table) -> Result<Option<Job>> {
    let cycle = hist.col(column::CYCLE)?;
    let (d_t, f_t) = (hist.col(column::D_T)?, hist.col(column::TANGENTIAL_FORCE_T)?);
    let last_cycle = cycle.iter().fold(0.0f64, |a, b| a.max(*b)) as i64;
    let cycles = cycle.iter().any(|c| *c > 0.0);
    if !(cycles && d_t.iter().any(|d| *d != 0.0)) {
        return Ok(None);
    }
    let (scale, unit_f) = unit(f_t.iter().copied(), "N");
    let (scale_d, unit_d) = unit(d_t.iter().copied(), "m");
    let mut picked = vec![1, (last_cycle + 1) / 2, last_cycle];
    picked.dedup();
    let series: Vec<(String, Vec<(f64, f64)>)> = picked
        .iter()
        .map(|&c| {
            // The cycle's increments, closed by the last increment before it.
            let rows: Vec<usize> = (0..cycle.len())
                .filter(|&i| {
                    cycle[i] as i64 == c || (i + 1 < cycle.len() && cycle[i + 1] as i64 == c)
                })
                .collect();
            let pts = rows.iter().map(|&i| (d_t[i] * scale_d, -f_t[i] * scale)).collect();
            (format!("cycle {c}"), pts)
        })
        .collect();
    let path = dir.join(plots::FRETTING_LOOP);
    let y = format!("force the rig applies along t ({unit_f})");
    let x = format!("foundation position d_t ({unit_d})");
    let branch = series.last().map_or(usize::MAX, |(_, pts)| elastic_branch(pts));
    let title = match branch < LOOP_BRANCH {
        true => format!("Fretting loop (modelled part): its elastic branch has {branch} increments, too few to draw it (use more per stroke)"),
        false => "Fretting loop (modelled part)".to_string(),
    };
    Ok(Some(Box::new(move || {
        chart(
            &path,
            &Chart { title: &title, x: &x, y: &y, lines: true, ..Default::default() },
            &series,
        )
        .map(|_| path)
    })))
}

/// How the crack-initiation site moves (`[output.fatigue]`): fatigue.csv's largest
/// Smith–Watson–Topper parameter and its site's distance from the axis, and the largest
/// Ruiz parameter, against the cycle, each over its first row's; none without rows.
fn crack_initiation_job(dir: &Path) -> Result<Option<Job>> {
    let rows = fretting::output::fatigue_rows(dir)?;
    let Some(first) = rows.first().copied() else { return Ok(None) };
    let radius = |[x, y, _]: [f64; 3]| x.hypot(y);
    let (swt0, r0) = (first.swt.0, radius(first.swt.1));
    let over = |v: f64, v0: f64| if v0 > 0.0 { v / v0 } else { 0.0 };
    let mut series = vec![
        (
            format!("largest SWT / cycle {}'s ({swt0:.2e} Pa)", first.cycle),
            rows.iter().map(|r| (r.cycle as f64, over(r.swt.0, swt0))).collect(),
        ),
        (
            format!("its site's r / cycle {}'s ({r0:.2e} m)", first.cycle),
            rows.iter().map(|r| (r.cycle as f64, over(radius(r.swt.1), r0))).collect(),
        ),
    ];
    if let Some((ruiz0, _)) = first.ruiz {
        let ruiz = |r: &fretting::output::FatigueRow| r.ruiz.map_or(0.0, |v| v.0);
        series.push((
            format!("largest Ruiz FDP / cycle {}'s ({ruiz0:.2e} Pa² m)", first.cycle),
            rows.iter().map(|r| (r.cycle as f64, over(ruiz(r), ruiz0))).collect(),
        ));
    }
    let path = dir.join(plots::CRACK_INITIATION);
    Ok(Some(Box::new(move || {
        let c = Chart {
            title: "Crack initiation: the largest SWT parameter and its site, Ruiz's FDP",
            x: "cycle",
            y: "over the first evaluated cycle's",
            lines: true,
            points: true,
            ..Default::default()
        };
        chart(&path, &c, &series).map(|_| path)
    })))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Units from the data: a 0.4 mm patch in µm, 692 MPa in MPa, 15 N in N, 7.9e-15 m³
    /// in µm³; a loop whose force jumps in two increments of a ten-increment stroke has
    /// an elastic branch of 2, one that rises over 6 has 6.
    #[test]
    fn units_follow_the_data_and_the_loop_branch_is_counted() {
        assert_eq!(unit([-4e-4, 2e-4].into_iter(), "m"), (1e6, "µm".to_string()));
        assert_eq!(unit([6.92e8].into_iter(), "Pa"), (1e-6, "MPa".to_string()));
        assert_eq!(unit([-15.0].into_iter(), "N"), (1.0, "N".to_string()));
        assert_eq!(unit([7.9e-15].into_iter(), "m³"), (1e18, "µm³".to_string()));
        // 4.7e-12 m³ reads 0.0047 mm³, not 4.7e6 µm³.
        assert_eq!(unit([4.7e-12].into_iter(), "m³"), (1e9, "mm³".to_string()));
        assert_eq!(unit([0.0].into_iter(), "m"), (1e9, "nm".to_string()));
        let stroke = |rise: usize| -> Vec<(f64, f64)> {
            let out = (0..=10).map(|k| (k as f64, 1.0));
            let back = (1..=10)
                .map(move |k| (10.0 - k as f64, 1.0 - 2.0 * (k as f64 / rise as f64).min(1.0)));
            out.chain(back).collect()
        };
        assert_eq!(elastic_branch(&stroke(2)), 2);
        assert_eq!(elastic_branch(&stroke(6)), 6);
    }

    /// Log labels: powers of ten plain, ticks inside a decade with two digits.
    #[test]
    fn log_labels_inside_a_decade_differ() {
        assert_eq!(power_label(6.0), "1e6");
        assert_eq!(power_label(2e6f64.log10()), "2.0e6");
        assert_eq!(power_label(5e-9f64.log10()), "5.0e-9");
        assert_ne!(power_label(6.1), power_label(6.2));
    }

    /// Tick labels tell ticks apart at every scale, and plain decimals stay plain.
    #[test]
    fn tick_labels_differ_for_small_and_large_values() {
        for (lo, hi) in [
            (0.0, 1e-15),
            (0.0, 3.7e-9),
            (1.0e-6, 1.0e-6 + 1e-12),
            (0.0, 0.01),
            (0.0, 420.0),
            (0.0, 2.5e8),
            (-1e-12, 1e-12),
        ] {
            let step = tick_step(lo, hi);
            let ticks: Vec<f64> = (0..)
                .map(|k| (lo / step).ceil() * step + k as f64 * step)
                .take_while(|v| *v <= hi)
                .collect();
            assert!(ticks.len() >= 3, "{lo}..{hi}: {ticks:?}");
            let labels: Vec<String> = ticks.iter().map(|v| tick_label(*v, step)).collect();
            let mut distinct = labels.clone();
            distinct.dedup();
            assert_eq!(distinct.len(), labels.len(), "{lo}..{hi}: {labels:?}");
        }
        assert_eq!(tick_label(0.4, tick_step(0.0, 1.0)), "0.40");
        assert_eq!(tick_label(2e-15, tick_step(0.0, 1e-14)), "2.0e-15");
        assert_eq!(tick_label(150.0, tick_step(0.0, 420.0)), "150");
    }
}
