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

fn register_font() {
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
    let (t0, t1) = (
        traj.t.first().copied().unwrap_or(0.0),
        traj.t.last().copied().unwrap_or(1.0).max(1e-6),
    );
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &c in &cols {
        for v in traj.column(c).filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !(lo < hi) {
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
    for (k, &c) in cols.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        let points = traj.t.iter().copied().zip(traj.column(c));
        chart.draw_series(LineSeries::new(points, color.stroke_width(1)))?;
    }
    Ok(())
}
