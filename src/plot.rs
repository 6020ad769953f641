//! PNG figures with plotters. The bundled DejaVu Sans is registered as the sans-serif
//! font, so plotting needs no system fonts or fontconfig.

use std::path::Path;
use std::sync::Once;

use anyhow::Context;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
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
    overlay: &Overlay,
) -> anyhow::Result<()> {
    register_font();
    draw_heat_map(path, title, value_label, grid, overlay)
        .map_err(|err| anyhow::anyhow!("{err}"))
        .with_context(|| format!("cannot draw '{}'", path.display()))
}

/// A chart over f64 axes on a PNG.
type F64Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// [`heat_map`] with plotters' errors.
fn draw_heat_map(
    path: &Path,
    title: &str,
    value_label: &str,
    grid: &Grid,
    overlay: &Overlay,
) -> Result<(), Box<dyn std::error::Error>> {
    let cells = Cells::of(grid);
    let root = BitMapBackend::new(path, (HEAT_MAP_PLOT_WIDTH + 120, cells.picture_height()))
        .into_drawing_area();
    root.fill(&WHITE)?;
    let (plot_area, bar_area) = root.split_horizontally(HEAT_MAP_PLOT_WIDTH);
    let range = value_range(grid);
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(cells.x_range(), cells.y_range())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(("sans-serif", 14))
        .draw()?;
    draw_cells(&mut chart, grid, &cells, range)?;
    draw_overlay(&mut chart, overlay, &cells)?;
    draw_colour_bar(&bar_area, value_label, range)?;
    root.present()?;
    Ok(())
}

/// Where a heat map's cells lie: the first and last centres and the cell size (m).
struct Cells {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    dx: f64,
    dy: f64,
}

impl Cells {
    /// The cells of `grid`; a single column or row is 1 m wide.
    fn of(grid: &Grid) -> Cells {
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
        Cells {
            x0,
            x1,
            y0,
            y1,
            dx,
            dy,
        }
    }

    /// The picture's height in pixels.
    fn picture_height(&self) -> u32 {
        // The picture follows the map's shape, so a road running north is not squeezed flat;
        // the margins (title, axes) take about 140 px of the height.
        let aspect = (self.y1 - self.y0) / (self.x1 - self.x0).max(1e-9);
        (HEAT_MAP_PLOT_WIDTH as f64 * aspect + 140.0).clamp(360.0, 1400.0) as u32
    }

    /// The x axis: the outer edges of the first and last cells.
    fn x_range(&self) -> std::ops::Range<f64> {
        self.x0 - self.dx / 2.0..self.x1 + self.dx / 2.0
    }

    /// The y axis: the outer edges of the first and last cells.
    fn y_range(&self) -> std::ops::Range<f64> {
        self.y0 - self.dy / 2.0..self.y1 + self.dy / 2.0
    }
}

/// The range the colours span: the finite values' extent, widened to ±1 around a single value.
fn value_range(grid: &Grid) -> (f64, f64) {
    let finite = grid
        .values
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite());
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo < hi {
        (lo, hi)
    } else {
        (lo - 1.0, lo + 1.0)
    }
}

/// The viridis colour of `v` on the range `(lo, hi)`, clamped at its ends.
fn viridis(v: f64, (lo, hi): (f64, f64)) -> RGBColor {
    let t = ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
    ViridisRGB::get_color(t)
}

/// Fills every cell with its value's colour, grey where it has none.
fn draw_cells(
    chart: &mut F64Chart<'_, '_>,
    grid: &Grid,
    cells: &Cells,
    range: (f64, f64),
) -> Result<(), Box<dyn std::error::Error>> {
    let (dx, dy) = (cells.dx, cells.dy);
    chart.draw_series(grid.ys.iter().enumerate().flat_map(|(iy, &y)| {
        grid.xs.iter().enumerate().map(move |(ix, &x)| {
            let v = grid.values[iy][ix];
            let fill = if v.is_finite() {
                viridis(v, range)
            } else {
                RGBColor(200, 200, 200)
            };
            Rectangle::new(
                [(x - dx / 2.0, y - dy / 2.0), (x + dx / 2.0, y + dy / 2.0)],
                fill.filled(),
            )
        })
    }))?;
    Ok(())
}

/// Draws the roads, and the marks within a cell of the map.
fn draw_overlay(
    chart: &mut F64Chart<'_, '_>,
    overlay: &Overlay,
    cells: &Cells,
) -> Result<(), Box<dyn std::error::Error>> {
    let Cells {
        x0,
        x1,
        y0,
        y1,
        dx,
        dy,
    } = *cells;
    for &(from, to) in &overlay.roads {
        chart.draw_series(LineSeries::new([from, to], BLACK.stroke_width(2)))?;
    }
    chart.draw_series(
        overlay
            .marks
            .iter()
            .filter(|(x, y)| (x0 - dx..=x1 + dx).contains(x) && (y0 - dy..=y1 + dy).contains(y))
            .map(|&(x, y)| Circle::new((x, y), 5, RED.filled())),
    )?;
    Ok(())
}

/// Draws the colour bar of `range` with its axis labelled `value_label`.
fn draw_colour_bar(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    value_label: &str,
    range: (f64, f64),
) -> Result<(), Box<dyn std::error::Error>> {
    let (lo, hi) = range;
    let mut bar = ChartBuilder::on(area)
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
        Rectangle::new([(0.0, a), (1.0, b)], viridis(0.5 * (a + b), range).filled())
    }))?;
    Ok(())
}

/// Width of a heat map's plot area in pixels; its colour bar takes 120 more.
const HEAT_MAP_PLOT_WIDTH: u32 = 1080;

/// What a heat map draws over its cells: the roads, as line segments, and the stations.
#[derive(Clone, Debug, Default)]
pub struct Overlay {
    /// Road pieces as ((x, y), (x, y)) in metres.
    pub roads: Vec<((f64, f64), (f64, f64))>,
    /// Station positions (x, y) in metres, drawn as red dots.
    pub marks: Vec<(f64, f64)>,
}

/// One line of a chart with its error band: `(x, y, half_width)` points.
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points, ascending in x.
    pub points: Vec<(f64, f64, f64)>,
}

/// Writes a line chart with shaded error bands and a legend.
pub fn line_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> anyhow::Result<()> {
    register_font();
    draw_line_chart(path, title, x_label, y_label, series)
        .map_err(|err| anyhow::anyhow!("{err}"))
        .with_context(|| format!("cannot draw '{}'", path.display()))
}

/// [`line_chart`] with plotters' errors.
fn draw_line_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), Box<dyn std::error::Error>> {
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let (x0, x1, y0, y1) = data_bounds(series);
    let pad = ((y1 - y0) * 0.08).max(1e-6);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    for (index, line) in series.iter().enumerate() {
        draw_line(&mut chart, Palette99::pick(index).to_rgba(), line)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .position(SeriesLabelPosition::LowerRight)
        .draw()?;
    root.present()?;
    Ok(())
}

/// A band half-width, or 0 where it is not finite.
fn finite_or_zero(h: f64) -> f64 {
    if h.is_finite() { h } else { 0.0 }
}

/// The axes' extent `(x0, x1, y0, y1)` over the finite points and their bands.
fn data_bounds(series: &[Series]) -> (f64, f64, f64, f64) {
    let all = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y, h) in all {
        let h = finite_or_zero(h);
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y - h);
            y1 = y1.max(y + h);
        }
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    (x0, x1, y0, y1)
}

/// The outline of a series' error band: along its upper edge and back along its lower.
fn band_outline(line: &Series) -> Vec<(f64, f64)> {
    line.points
        .iter()
        .map(|&(x, y, h)| (x, y + finite_or_zero(h)))
        .chain(
            line.points
                .iter()
                .rev()
                .map(|&(x, y, h)| (x, y - finite_or_zero(h))),
        )
        .collect()
}

/// Draws one series in `colour`: band, line with a legend entry, and points when few.
fn draw_line(
    chart: &mut F64Chart<'_, '_>,
    colour: RGBAColor,
    line: &Series,
) -> Result<(), Box<dyn std::error::Error>> {
    chart.draw_series(std::iter::once(Polygon::new(
        band_outline(line),
        colour.mix(0.18).filled(),
    )))?;
    chart
        .draw_series(LineSeries::new(
            line.points.iter().map(|&(x, y, _)| (x, y)),
            colour.stroke_width(2),
        ))?
        .label(line.label.clone())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(3)));
    if line.points.len() <= 12 {
        chart.draw_series(
            line.points
                .iter()
                .map(|&(x, y, _)| Circle::new((x, y), 4, colour.filled())),
        )?;
    }
    Ok(())
}
