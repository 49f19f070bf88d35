//! Plots (SVG or PNG by extension), drawn with plotters and an embedded font so they
//! render the same everywhere.

use std::path::Path;
use std::sync::Once;

use anyhow::{anyhow, Context};
use grid_model::dynamics::trajectory::Trajectory;
use plotters::coord::Shift;
use plotters::prelude::*;

/// DejaVu Sans (Bitstream Vera licence, see assets/DejaVuSans-LICENSE.txt).
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Registers the embedded font as `sans-serif` (once).
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // Registration fails only on a malformed font, which the embedded one is not.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Something that can be drawn on any plotters backend.
pub trait Figure {
    /// Pixel size.
    fn size(&self) -> (u32, u32);
    /// Draws on `root`.
    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError>
    where
        DB::ErrorType: 'static;
}

/// A drawing error.
pub type PlotError = Box<dyn std::error::Error>;

/// Saves `fig` as SVG or PNG, chosen by the extension of `path`.
pub fn save(path: &Path, fig: &impl Figure) -> anyhow::Result<()> {
    register_font();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let result = match ext.as_deref() {
        Some("svg") => {
            let root = SVGBackend::new(path, fig.size()).into_drawing_area();
            fig.render(&root)
                .and_then(|()| root.present().map_err(Into::into))
        }
        Some("png") => {
            let root = BitMapBackend::new(path, fig.size()).into_drawing_area();
            fig.render(&root)
                .and_then(|()| root.present().map_err(Into::into))
        }
        _ => return Err(anyhow!("plot file must end in .svg or .png")),
    };
    result
        .map_err(|e| anyhow!("{e}"))
        .with_context(|| format!("drawing {}", path.display()))
}

/// One panel: columns whose names start with `prefix`, against time.
pub struct Panel<'a> {
    /// Panel title.
    pub title: &'a str,
    /// Y-axis label.
    pub y_label: &'a str,
    /// Column-name prefix.
    pub prefix: &'a str,
}

/// A trajectory with at most this many samples (decisions, stage ends) gets a marker at every
/// point besides the line: a single sample has no line to show.
pub const MARKED_POINTS: usize = 200;

/// Stacked panels of a trajectory.
pub struct TrajectoryFigure<'a> {
    /// The data.
    pub traj: &'a Trajectory,
    /// Figure title.
    pub title: &'a str,
    /// Panels, top to bottom.
    pub panels: Vec<Panel<'a>>,
}

impl Figure for TrajectoryFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 450 * self.panels.len().max(1) as u32)
    }

    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(self.title, ("sans-serif", 22))?;
        let areas = root.split_evenly((self.panels.len(), 1));
        for (area, panel) in areas.iter().zip(&self.panels) {
            draw_panel(area, self.traj, panel)?;
        }
        Ok(())
    }
}

/// Rotor speeds (top) and bus voltages (bottom) against time.
pub fn trajectory_plot(path: &Path, traj: &Trajectory, title: &str) -> anyhow::Result<()> {
    let fig = TrajectoryFigure {
        traj,
        title,
        panels: vec![
            Panel {
                title: "Rotor speeds",
                y_label: "ω [pu]",
                prefix: "omega_",
            },
            Panel {
                title: "Bus voltages",
                y_label: "V [pu]",
                prefix: "V_",
            },
        ],
    };
    save(path, &fig)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    traj: &Trajectory,
    panel: &Panel<'_>,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let cols: Vec<usize> = (0..traj.names.len())
        .filter(|&c| traj.names[c].starts_with(panel.prefix))
        .collect();
    let (mut t0, mut t1) = (
        traj.t.first().copied().unwrap_or(0.0),
        traj.t.last().copied().unwrap_or(1.0),
    );
    if (t1 - t0).is_nan() || t1 - t0 <= 1e-9 {
        // One sample (one decision): widen the axis around it so its markers show.
        let pad = (t0.abs() * 0.05).max(0.5);
        (t0, t1) = (t0 - pad, t0 + pad);
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &c in &cols {
        for v in traj.column(c).filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if lo.is_nan() || hi.is_nan() || lo >= hi {
        (lo, hi) = (lo.min(0.0) - 0.5, hi.max(0.0) + 0.5);
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        }
    }
    let pad = 0.05 * (hi - lo);
    let mut chart = ChartBuilder::on(area)
        .caption(panel.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(64)
        .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(panel.y_label)
        .label_style(("sans-serif", 13))
        .draw()?;
    let markers = traj.t.len() <= MARKED_POINTS;
    let legend = (2..=12).contains(&cols.len());
    for (k, &c) in cols.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        let points = || {
            traj.t
                .iter()
                .copied()
                .zip(traj.column(c))
                .filter(|(t, v)| t.is_finite() && v.is_finite())
        };
        let series = chart.draw_series(LineSeries::new(points(), color.stroke_width(1)))?;
        if legend {
            series
                .label(traj.names[c].clone())
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, color.filled()));
        }
        if markers {
            chart.draw_series(points().map(|p| Circle::new(p, 4, color.filled())))?;
        }
    }
    if legend {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()?;
    }
    Ok(())
}

/// Finite values of `v`, ascending.
fn finite_sorted(v: &[f64]) -> Vec<f64> {
    let mut v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v
}

/// `lo..hi` widened to a drawable range (a single value or no value gets some width).
fn padded(lo: f64, hi: f64, frac: f64, min_pad: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        let pad = (lo.abs() * 0.05).max(min_pad);
        return (lo - pad, hi + pad);
    }
    let pad = frac * (hi - lo);
    (lo - pad, hi + pad)
}

/// Stacked histograms, one panel per series (`(x label, values)`); non-finite values are
/// left out.
pub struct Histograms {
    /// Figure title.
    pub title: String,
    /// Y-axis label of every panel (what is counted).
    pub y_desc: String,
    /// Panels, top to bottom.
    pub panels: Vec<(String, Vec<f64>)>,
}

impl Figure for Histograms {
    fn size(&self) -> (u32, u32) {
        (900, 60 + 320 * self.panels.len().max(1) as u32)
    }

    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, ("sans-serif", 22))?;
        let areas = root.split_evenly((self.panels.len().max(1), 1));
        for (area, (label, values)) in areas.iter().zip(&self.panels) {
            histogram(area, label, &self.y_desc, values)?;
        }
        Ok(())
    }
}

fn histogram<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    label: &str,
    y_desc: &str,
    values: &[f64],
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let v = finite_sorted(values);
    let (lo, hi) = match (v.first(), v.last()) {
        (Some(&lo), Some(&hi)) => padded(lo, hi, 0.0, 1e-3),
        _ => (0.0, 1.0),
    };
    let bins = 40usize;
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for x in &v {
        let k = (((x - lo) / width).max(0.0) as usize).min(bins - 1);
        counts[k] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(lo..hi, 0.0..top)?;
    chart
        .configure_mesh()
        .x_desc(label)
        .y_desc(y_desc)
        .label_style(("sans-serif", 14))
        .draw()?;
    chart.draw_series(counts.iter().enumerate().map(|(k, &c)| {
        let x0 = lo + k as f64 * width;
        Rectangle::new([(x0, 0.0), (x0 + width, c as f64)], BLUE.mix(0.6).filled())
    }))?;
    Ok(())
}

/// One panel of grouped bars: `values[group][series]` (NaN draws no bar).
pub struct BarPanel {
    /// Y-axis label.
    pub y_desc: String,
    /// Values per group, then per series.
    pub values: Vec<Vec<f64>>,
    /// Decimals of the value labels.
    pub decimals: usize,
}

/// Grouped bar charts sharing groups (x axis) and series (colours, legend), one panel per
/// measure, with the value written above each bar.
pub struct GroupedBars {
    /// Figure title.
    pub title: String,
    /// X-axis label.
    pub x_desc: String,
    /// Group names, left to right.
    pub groups: Vec<String>,
    /// Series names (one bar per series in each group).
    pub series: Vec<String>,
    /// Panels, top to bottom.
    pub panels: Vec<BarPanel>,
}

impl Figure for GroupedBars {
    fn size(&self) -> (u32, u32) {
        let w = (260 + 90 * self.groups.len() * self.series.len().max(1)).clamp(700, 1600);
        (w as u32, 60 + 380 * self.panels.len().max(1) as u32)
    }

    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, ("sans-serif", 20))?;
        let areas = root.split_evenly((self.panels.len().max(1), 1));
        for (area, panel) in areas.iter().zip(&self.panels) {
            self.panel(area, panel)?;
        }
        Ok(())
    }
}

impl GroupedBars {
    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        panel: &BarPanel,
    ) -> Result<(), PlotError>
    where
        DB::ErrorType: 'static,
    {
        let n = self.groups.len().max(1);
        let m = self.series.len().max(1);
        let all: Vec<f64> = finite_sorted(&panel.values.concat());
        let lo = all.first().copied().unwrap_or(0.0).min(0.0);
        let hi = all.last().copied().unwrap_or(1.0).max(0.0);
        let (plo, phi) = padded(lo, hi, 0.15, 1e-3);
        // Bars start at 0: no empty band below 0 when every value is ≥ 0 (nor above when
        // every value is ≤ 0 and some is below).
        let lo = if lo >= 0.0 { 0.0 } else { plo };
        let hi = if hi <= 0.0 && lo < 0.0 { 0.0 } else { phi };
        // Group k is centred on x = k.
        let mut chart = ChartBuilder::on(area)
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), lo..hi)?;
        let groups = self.groups.clone();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(2 * n + 2)
            .x_label_formatter(&|x| {
                let k = x.round();
                if (x - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < groups.len() {
                    groups[k as usize].clone()
                } else {
                    String::new()
                }
            })
            .x_desc(self.x_desc.as_str())
            .y_desc(panel.y_desc.as_str())
            .label_style(("sans-serif", 14))
            .draw()?;
        let w = 0.8 / m as f64;
        for (j, name) in self.series.iter().enumerate() {
            let color = Palette99::pick(j).to_rgba();
            let bars = panel.values.iter().enumerate().filter_map(|(k, row)| {
                let v = *row.get(j)?;
                v.is_finite().then(|| {
                    let x0 = k as f64 - 0.4 + j as f64 * w;
                    Rectangle::new([(x0, 0.0), (x0 + w * 0.9, v)], color.mix(0.75).filled())
                })
            });
            chart
                .draw_series(bars)?
                .label(name.clone())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 12, y + 5)], color.filled())
                });
            let decimals = panel.decimals;
            let labels = panel.values.iter().enumerate().filter_map(|(k, row)| {
                let v = *row.get(j)?;
                v.is_finite().then(|| {
                    let x0 = k as f64 - 0.4 + j as f64 * w;
                    let y = if v >= 0.0 { v + 0.03 * (hi - lo) } else { v };
                    Text::new(format!("{v:.decimals$}"), (x0, y), ("sans-serif", 13))
                })
            });
            chart.draw_series(labels)?;
        }
        chart.draw_series(LineSeries::new(
            [(-0.5, 0.0), (n as f64 - 0.5, 0.0)],
            BLACK.stroke_width(1),
        ))?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
        Ok(())
    }
}

/// Points joined by lines, a marker at each (one point still shows), with a label per point.
pub struct MarkedLine {
    /// Figure title.
    pub title: String,
    /// X-axis label.
    pub x_desc: String,
    /// Y-axis label.
    pub y_desc: String,
    /// Fixed y range (`None`: fitted to the points).
    pub y_range: Option<(f64, f64)>,
    /// `(x, y, label)`, in x order.
    pub points: Vec<(f64, f64, String)>,
}

impl Figure for MarkedLine {
    fn size(&self) -> (u32, u32) {
        (800, 480)
    }

    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, ("sans-serif", 20))?;
        let pts: Vec<(f64, f64)> = self
            .points
            .iter()
            .map(|(x, y, _)| (*x, *y))
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        let xs = finite_sorted(&pts.iter().map(|p| p.0).collect::<Vec<_>>());
        let (x0, x1) = match (xs.first(), xs.last()) {
            (Some(&a), Some(&b)) => padded(a, b, 0.1, 0.025),
            _ => (0.0, 1.0),
        };
        let (y0, y1) = self.y_range.unwrap_or_else(|| {
            let ys = finite_sorted(&pts.iter().map(|p| p.1).collect::<Vec<_>>());
            match (ys.first(), ys.last()) {
                (Some(&a), Some(&b)) => padded(a, b, 0.15, 1e-3),
                _ => (0.0, 1.0),
            }
        });
        let mut chart = ChartBuilder::on(&root)
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc(self.x_desc.as_str())
            .y_desc(self.y_desc.as_str())
            .label_style(("sans-serif", 14))
            .draw()?;
        chart.draw_series(LineSeries::new(pts.iter().copied(), BLUE.stroke_width(2)))?;
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 6, BLUE.filled())))?;
        let dy = 0.04 * (y1 - y0);
        chart.draw_series(
            self.points
                .iter()
                .filter(|(x, y, _)| x.is_finite() && y.is_finite())
                .map(|(x, y, l)| {
                    let y = if *y + 2.0 * dy > y1 {
                        *y - dy
                    } else {
                        *y + 2.0 * dy
                    };
                    Text::new(l.clone(), (*x, y), ("sans-serif", 14))
                }),
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn svg_of(fig: &impl Figure, name: &str) -> String {
        let path =
            std::env::temp_dir().join(format!("gridswitch-plot-{}-{name}.svg", std::process::id()));
        save(&path, fig).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        svg
    }

    #[test]
    fn a_single_decision_draws_a_marker_per_series() {
        let mut traj = Trajectory::new(vec!["V̂ I".into(), "V̂ LS".into()]);
        traj.push(5.0, &[0.8, 0.9]);
        let fig = TrajectoryFigure {
            traj: &traj,
            title: "decisions",
            panels: vec![Panel {
                title: "Estimates",
                y_label: "V̂",
                prefix: "V̂",
            }],
        };
        let svg = svg_of(&fig, "one");
        // Two markers, two legend entries.
        assert_eq!(svg.matches("<circle").count(), 4, "{svg}");
    }

    #[test]
    fn a_dense_trajectory_draws_lines_only() {
        let mut traj = Trajectory::new(vec!["V_1".into()]);
        for k in 0..=MARKED_POINTS {
            traj.push(k as f64 * 0.01, &[1.0 + 1e-3 * k as f64]);
        }
        let fig = TrajectoryFigure {
            traj: &traj,
            title: "dense",
            panels: vec![Panel {
                title: "V",
                y_label: "V [pu]",
                prefix: "V_",
            }],
        };
        let svg = svg_of(&fig, "dense");
        assert_eq!(svg.matches("<circle").count(), 0);
        assert!(svg.contains("<polyline"));
    }

    #[test]
    fn one_point_marked_line_shows_its_marker() {
        let fig = MarkedLine {
            title: "share".into(),
            x_desc: "λ".into(),
            y_desc: "%".into(),
            y_range: Some((0.0, 105.0)),
            points: vec![(1.0, 50.0, "1/2".into())],
        };
        let svg = svg_of(&fig, "line");
        assert_eq!(svg.matches("<circle").count(), 1);
    }
}
