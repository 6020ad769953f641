//! PNG figures with plotters. The bundled DejaVu Sans is registered as the sans-serif
//! font, so plotting needs no system fonts or fontconfig.

use std::path::Path;
use std::sync::Once;

use anyhow::Context;
use plotters::prelude::*;

static FONT: Once = Once::new();

/// Registers the bundled font once per process.
pub fn register_font() {
    FONT.call_once(|| {
        // The font is compiled in; a failure here is a broken build, not user input.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../assets/DejaVuSans.ttf"),
        );
    });
}

/// A regular grid of values to draw as a heat map.
pub struct Grid {
    /// Cell centres along x (m), ascending.
    pub xs: Vec<f64>,
    /// Cell centres along y (m), ascending.
    pub ys: Vec<f64>,
    /// `values[iy][ix]`.
    pub values: Vec<Vec<f64>>,
}

/// Writes `grid` as a heat map PNG with a colour bar; `marks` are drawn as labelled dots
/// (the stations).
pub fn heat_map(
    path: &Path,
    title: &str,
    value_label: &str,
    grid: &Grid,
    marks: &[(f64, f64)],
) -> anyhow::Result<()> {
    register_font();
    let draw = || -> Result<(), Box<dyn std::error::Error>> {
        let root = BitMapBackend::new(path, (1200, 520)).into_drawing_area();
        root.fill(&WHITE)?;
        let (plot_area, bar_area) = root.split_horizontally(1080);
        let (x0, x1) = (grid.xs[0], *grid.xs.last().unwrap_or(&grid.xs[0]));
        let (y0, y1) = (grid.ys[0], *grid.ys.last().unwrap_or(&grid.ys[0]));
        let dx = if grid.xs.len() > 1 {
            grid.xs[1] - grid.xs[0]
        } else {
            1.0
        };
        let dy = if grid.ys.len() > 1 {
            grid.ys[1] - grid.ys[0]
        } else {
            1.0
        };
        let finite = grid
            .values
            .iter()
            .flatten()
            .copied()
            .filter(|v| v.is_finite());
        let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        let (lo, hi) = if lo < hi {
            (lo, hi)
        } else {
            (lo - 1.0, lo + 1.0)
        };
        let colour = |v: f64| {
            let t = ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
            ViridisRGB::get_color(t)
        };
        let mut chart = ChartBuilder::on(&plot_area)
            .caption(title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0 - dx / 2.0..x1 + dx / 2.0, y0 - dy / 2.0..y1 + dy / 2.0)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x along the corridor (m)")
            .y_desc("y (m)")
            .label_style(("sans-serif", 14))
            .draw()?;
        chart.draw_series(grid.ys.iter().enumerate().flat_map(|(iy, &y)| {
            grid.xs.iter().enumerate().map(move |(ix, &x)| {
                let v = grid.values[iy][ix];
                let fill = if v.is_finite() {
                    colour(v)
                } else {
                    RGBColor(200, 200, 200)
                };
                Rectangle::new(
                    [(x - dx / 2.0, y - dy / 2.0), (x + dx / 2.0, y + dy / 2.0)],
                    fill.filled(),
                )
            })
        }))?;
        chart.draw_series(
            marks
                .iter()
                .filter(|(x, y)| (x0 - dx..=x1 + dx).contains(x) && (y0 - dy..=y1 + dy).contains(y))
                .map(|&(x, y)| Circle::new((x, y), 5, RED.filled())),
        )?;
        let mut bar = ChartBuilder::on(&bar_area)
            .margin_top(48)
            .margin_bottom(52)
            .margin_right(8)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..1.0, lo..hi)?;
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(value_label)
            .label_style(("sans-serif", 14))
            .draw()?;
        let steps = 100;
        bar.draw_series((0..steps).map(|i| {
            let a = lo + (hi - lo) * i as f64 / steps as f64;
            let b = lo + (hi - lo) * (i + 1) as f64 / steps as f64;
            Rectangle::new([(0.0, a), (1.0, b)], colour(0.5 * (a + b)).filled())
        }))?;
        root.present()?;
        Ok(())
    };
    draw()
        .map_err(|err| anyhow::anyhow!("{err}"))
        .with_context(|| format!("cannot draw '{}'", path.display()))
}
