//! PNG figures with plotters. The bundled DejaVu Sans is registered as the sans-serif
//! font, so plotting needs no system fonts or fontconfig.

use std::path::Path;
use std::sync::Once;

use anyhow::Context;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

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
        // Whole metres: a map spans hundreds of them, and "3400.0" only adds noise.
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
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

/// How an axis is ticked and labelled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    /// Whole numbers (UAVs, stations, episodes, steps): ticks on integers, labelled without
    /// a decimal point, since "5.0 UAVs" reads as a measurement.
    Count,
    /// Any value: ticks at 1, 2 or 5 × 10^k, with as many decimals as that step needs.
    Real,
}

/// One axis of a line chart.
#[derive(Clone, Debug)]
pub struct Axis {
    /// The axis' description.
    pub label: String,
    /// How it is ticked.
    pub scale: Scale,
    /// Where to tick; empty chooses from the range. A grid ticks its own values, so each
    /// point sits on a labelled tick.
    pub at: Vec<f64>,
}

impl Axis {
    /// An axis ticked from its range.
    pub fn new(label: &str, scale: Scale) -> Axis {
        Axis {
            label: label.to_string(),
            scale,
            at: Vec::new(),
        }
    }
}

/// What a line chart says around its data.
#[derive(Clone, Debug)]
pub struct ChartText {
    /// The title line.
    pub title: String,
    /// The line under it: what the data is (traffic, stations, episodes). Wrapped at its
    /// "; " separators where it is wider than the picture.
    pub subtitle: String,
    /// The x axis.
    pub x: Axis,
    /// The y axis.
    pub y: Axis,
}

/// About this many ticks on an axis ticked from its range.
const TICKS: f64 = 8.0;

/// An axis' ticks and the decimals their labels take.
#[derive(Clone, Debug, PartialEq)]
pub struct Ticks {
    /// Tick positions, ascending.
    pub values: Vec<f64>,
    /// Decimals of every label.
    decimals: usize,
}

impl Ticks {
    /// About [`TICKS`] ticks over `lo..=hi` at a step of 1, 2 or 5 × 10^k (at least 1 on a
    /// count axis).
    pub fn over(lo: f64, hi: f64, scale: Scale) -> Ticks {
        let raw = ((hi - lo) / TICKS).max(f64::MIN_POSITIVE);
        // The step is mantissa × 10^k with an integer k, so the decimals follow from k
        // exactly instead of from a rounded logarithm of the step.
        let mut k = raw.log10().floor() as i32;
        let mut mantissa = match raw / 10f64.powi(k) {
            m if m <= 1.0 => 1.0,
            m if m <= 2.0 => 2.0,
            m if m <= 5.0 => 5.0,
            _ => {
                k += 1;
                1.0
            }
        };
        if scale == Scale::Count && k < 0 {
            (k, mantissa) = (0, 1.0);
        }
        let step = mantissa * 10f64.powi(k);
        let first = (lo / step - 1e-9).ceil() as i64;
        let last = (hi / step + 1e-9).floor() as i64;
        Ticks {
            values: (first..=last).map(|i| i as f64 * step).collect(),
            decimals: usize::try_from(-k).unwrap_or(0),
        }
    }

    /// Ticks at `values` (a grid's own x values), labelled with the decimals they need.
    pub fn at(values: &[f64], scale: Scale) -> Ticks {
        let exact = |d: usize| {
            values.iter().all(|v| {
                let scaled = v * 10f64.powi(d as i32);
                (scaled - scaled.round()).abs() < 1e-6
            })
        };
        let decimals = match scale {
            Scale::Count => 0,
            Scale::Real => (0..=3).find(|&d| exact(d)).unwrap_or(3),
        };
        Ticks {
            values: values.to_vec(),
            decimals,
        }
    }

    /// The label of the tick at `value`.
    pub fn label(&self, value: f64) -> String {
        let text = format!("{value:.*}", self.decimals);
        // Rounding a tiny negative value must not print "-0".
        match text.strip_prefix('-') {
            Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
            _ => text,
        }
    }

    /// Every tick's label, in order.
    pub fn labels(&self) -> Vec<String> {
        self.values.iter().map(|&v| self.label(v)).collect()
    }
}

/// An axis' drawn range and ticks for data over `lo..=hi`, drawn `pad` wider on each
/// side. Its own tick values where it has them; else a count axis ticks whole numbers
/// within the data (so no "-1 episodes" in the padding), widened so that a narrow range
/// still gets two ticks, and a real axis ticks anywhere on the drawn range.
fn axis_range(lo: f64, hi: f64, pad: f64, axis: &Axis) -> (f64, f64, Ticks) {
    let (draw_lo, draw_hi) = (lo - pad, hi + pad);
    let at: Vec<f64> = axis
        .at
        .iter()
        .copied()
        .filter(|v| (draw_lo..=draw_hi).contains(v))
        .collect();
    if !at.is_empty() {
        return (draw_lo, draw_hi, Ticks::at(&at, axis.scale));
    }
    match axis.scale {
        Scale::Count => {
            let (lo, hi) = (lo.floor(), hi.ceil().max(lo.floor() + 1.0));
            (lo - pad, hi + pad, Ticks::over(lo, hi, Scale::Count))
        }
        Scale::Real => (draw_lo, draw_hi, Ticks::over(draw_lo, draw_hi, Scale::Real)),
    }
}

/// Writes a line chart with shaded error bands, a subtitle under its title, and its legend
/// below the plot area, where it cannot cover a point.
pub fn line_chart(path: &Path, text: &ChartText, series: &[Series]) -> anyhow::Result<()> {
    register_font();
    draw_line_chart(path, text, series)
        .map_err(|err| anyhow::anyhow!("{err}"))
        .with_context(|| format!("cannot draw '{}'", path.display()))
}

/// Width of a line chart in pixels.
const CHART_WIDTH: u32 = 1000;
/// Height of a line chart's plot area (with its axes) in pixels.
const CHART_HEIGHT: u32 = 560;
/// Side margin of a line chart's header and legend in pixels.
const SIDE: u32 = 24;
/// Height of one subtitle or legend line in pixels.
const LINE: u32 = 22;
/// Font size of subtitles, legends and tick labels.
const SMALL: f64 = 15.0;

/// An f64 axis ticked and labelled by its [`Ticks`].
struct TickedAxis {
    /// The mapping onto pixels.
    range: RangedCoordf64,
    /// Where the ticks sit and how they read.
    ticks: Ticks,
}

impl TickedAxis {
    /// The axis over `lo..hi` with `ticks`.
    fn new(lo: f64, hi: f64, ticks: Ticks) -> TickedAxis {
        TickedAxis {
            range: (lo..hi).into(),
            ticks,
        }
    }
}

impl Ranged for TickedAxis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.range.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        // Bold lines at the ticks only: light lines between them would need labels too.
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.values.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.range.range()
    }
}

impl ValueFormatter<f64> for TickedAxis {
    fn format_ext(&self, value: &f64) -> String {
        self.ticks.label(*value)
    }
}

/// A chart over two ticked f64 axes on a PNG.
type LineChart<'a, 'b> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<TickedAxis, TickedAxis>>;

/// [`line_chart`] with plotters' errors.
fn draw_line_chart(
    path: &Path,
    text: &ChartText,
    series: &[Series],
) -> Result<(), Box<dyn std::error::Error>> {
    let subtitle = wrap(&text.subtitle, CHART_WIDTH - 2 * SIDE)?;
    let legend = Legend::of(series, CHART_WIDTH - 2 * SIDE)?;
    let header = 40 + LINE * subtitle.len() as u32 + 6;
    let height = header + CHART_HEIGHT + legend.height();
    let root = BitMapBackend::new(path, (CHART_WIDTH, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let (head, rest) = root.split_vertically(header);
    let (plot, foot) = rest.split_vertically(CHART_HEIGHT);
    draw_header(&head, &text.title, &subtitle)?;
    draw_plot(&plot, text, series)?;
    legend.draw(&foot, series)?;
    root.present()?;
    Ok(())
}

/// `text` split at its "; " separators into lines no wider than `width` pixels.
fn wrap(text: &str, width: u32) -> Result<Vec<String>, Box<dyn std::error::Error>> {
    let font = ("sans-serif", SMALL).into_font();
    let mut lines: Vec<String> = Vec::new();
    for part in text.split("; ").filter(|p| !p.is_empty()) {
        match lines.last_mut() {
            Some(line) if font.box_size(&format!("{line}; {part}"))?.0 <= width => {
                line.push_str("; ");
                line.push_str(part);
            }
            _ => lines.push(part.to_string()),
        }
    }
    Ok(lines)
}

/// Draws the title and the subtitle's lines, centred.
fn draw_header(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    title: &str,
    subtitle: &[String],
) -> Result<(), Box<dyn std::error::Error>> {
    let centre = (CHART_WIDTH / 2) as i32;
    let anchor = Pos::new(HPos::Center, VPos::Top);
    let title_style = ("sans-serif", 24).into_font().color(&BLACK).pos(anchor);
    area.draw_text(title, &title_style, (centre, 10))?;
    let style = ("sans-serif", SMALL)
        .into_font()
        .color(&RGBColor(70, 70, 70))
        .pos(anchor);
    for (n, line) in subtitle.iter().enumerate() {
        area.draw_text(line, &style, (centre, 42 + (LINE * n as u32) as i32))?;
    }
    Ok(())
}

/// Draws the axes, the mesh and every series on `area`.
fn draw_plot(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    text: &ChartText,
    series: &[Series],
) -> Result<(), Box<dyn std::error::Error>> {
    let (x0, x1, y0, y1) = data_bounds(series);
    // Point markers at the ends of the x range would be cut in half by the axes.
    let marked = series.iter().any(|s| s.points.len() <= MARKED_POINTS);
    let xpad = if marked { (x1 - x0) * 0.03 } else { 0.0 };
    let ypad = ((y1 - y0) * 0.08).max(1e-6);
    let (x0, x1, xt) = axis_range(x0, x1, xpad, &text.x);
    let (y0, y1, yt) = axis_range(y0, y1, ypad, &text.y);
    let mut chart = ChartBuilder::on(area)
        .margin_left(16)
        .margin_right(24)
        .margin_top(4)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(TickedAxis::new(x0, x1, xt), TickedAxis::new(y0, y1, yt))?;
    chart
        .configure_mesh()
        .x_desc(text.x.label.as_str())
        .y_desc(text.y.label.as_str())
        .label_style(("sans-serif", SMALL))
        .bold_line_style(RGBColor(225, 225, 225))
        .draw()?;
    for (index, line) in series.iter().enumerate() {
        draw_line(&mut chart, colour_of(index), line)?;
    }
    Ok(())
}

/// Series with at most this many points get a marker at each.
const MARKED_POINTS: usize = 12;

/// The colour of the `index`-th series, in the plot and in its legend.
fn colour_of(index: usize) -> RGBAColor {
    Palette99::pick(index).to_rgba()
}

/// The legend's grid: one entry per series, in as many columns as the widest label allows.
struct Legend {
    /// Entries per row.
    columns: usize,
    /// Width of a column in pixels.
    column_width: u32,
    /// Rows of entries.
    rows: usize,
}

/// Space between the x axis' description and the legend in pixels.
const LEGEND_TOP: u32 = 8;

/// Width of a legend entry's swatch (band, line and marker) and its gap to the label.
const SWATCH: u32 = 40;

impl Legend {
    /// The grid that fits the labels of `series` into `width` pixels.
    fn of(series: &[Series], width: u32) -> Result<Legend, Box<dyn std::error::Error>> {
        let font = ("sans-serif", SMALL).into_font();
        let mut widest = 0;
        for line in series {
            widest = widest.max(font.box_size(&line.label)?.0);
        }
        let column_width = widest + SWATCH + 28;
        let columns = ((width / column_width) as usize).clamp(1, series.len().max(1));
        Ok(Legend {
            columns,
            column_width,
            rows: series.len().div_ceil(columns),
        })
    }

    /// The legend's height in pixels, with its margins.
    fn height(&self) -> u32 {
        LEGEND_TOP + LINE * self.rows as u32 + 12
    }

    /// Draws each series' swatch and label, row by row, centred on `area`.
    fn draw(
        &self,
        area: &DrawingArea<BitMapBackend<'_>, Shift>,
        series: &[Series],
    ) -> Result<(), Box<dyn std::error::Error>> {
        let used = self.column_width * self.columns.min(series.len()) as u32;
        let left = (CHART_WIDTH.saturating_sub(used) / 2).max(SIDE) as i32;
        let style = ("sans-serif", SMALL)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        for (index, line) in series.iter().enumerate() {
            let colour = colour_of(index);
            let x = left + (self.column_width * (index % self.columns) as u32) as i32;
            let y = (LEGEND_TOP + LINE * (index / self.columns) as u32 + LINE / 2) as i32;
            area.draw(&Rectangle::new(
                [(x, y - 7), (x + 28, y + 7)],
                colour.mix(0.18).filled(),
            ))?;
            area.draw(&PathElement::new(
                vec![(x, y), (x + 28, y)],
                colour.stroke_width(3),
            ))?;
            if line.points.len() <= MARKED_POINTS {
                area.draw(&Circle::new((x + 14, y), 4, colour.filled()))?;
            }
            area.draw_text(&line.label, &style, (x + SWATCH as i32, y))?;
        }
        Ok(())
    }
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

/// Draws one series in `colour`: band, line, and points when few.
fn draw_line(
    chart: &mut LineChart<'_, '_>,
    colour: RGBAColor,
    line: &Series,
) -> Result<(), Box<dyn std::error::Error>> {
    chart.draw_series(std::iter::once(Polygon::new(
        band_outline(line),
        colour.mix(0.18).filled(),
    )))?;
    chart.draw_series(LineSeries::new(
        line.points.iter().map(|&(x, y, _)| (x, y)),
        colour.stroke_width(2),
    ))?;
    if line.points.len() <= MARKED_POINTS {
        chart.draw_series(
            line.points
                .iter()
                .map(|&(x, y, _)| Circle::new((x, y), 4, colour.filled())),
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_count_axis_is_ticked_on_whole_numbers_without_decimals() {
        let ticks = Ticks::over(5.0, 40.0, Scale::Count);
        assert_eq!(
            ticks.labels(),
            ["5", "10", "15", "20", "25", "30", "35", "40"]
        );
        // A narrow count range still ticks whole numbers, never 5.5.
        let narrow = Ticks::over(5.0, 7.0, Scale::Count);
        assert_eq!(narrow.labels(), ["5", "6", "7"]);
        let grid = Ticks::at(&[5.0, 10.0, 20.0], Scale::Count);
        assert_eq!(grid.labels(), ["5", "10", "20"]);
    }

    #[test]
    fn a_real_axis_takes_the_decimals_of_its_step() {
        assert_eq!(
            Ticks::over(0.0, 0.16, Scale::Real).labels(),
            [
                "0.00", "0.02", "0.04", "0.06", "0.08", "0.10", "0.12", "0.14", "0.16"
            ]
        );
        assert_eq!(
            Ticks::over(-2.0, 20.0, Scale::Real).labels(),
            ["0", "5", "10", "15", "20"]
        );
        assert_eq!(Ticks::at(&[0.5, 1.0], Scale::Real).labels(), ["0.5", "1.0"]);
        assert_eq!(
            Ticks::over(-0.001, 0.001, Scale::Real).label(-1e-12),
            "0.0000"
        );
    }

    #[test]
    fn a_count_axis_widens_to_whole_numbers() {
        let axis = Axis::new("steps", Scale::Count);
        let (lo, hi, ticks) = axis_range(29.6, 30.2, 0.0, &axis);
        assert_eq!((lo, hi), (29.0, 31.0));
        assert_eq!(ticks.labels(), ["29", "30", "31"]);
        // The padding around the data gets no ticks of its own: no episode -1.
        let episodes = Axis::new("training episode", Scale::Count);
        let (lo, _, ticks) = axis_range(0.0, 6.0, 0.2, &episodes);
        assert_eq!(lo, -0.2);
        assert_eq!(ticks.labels(), ["0", "1", "2", "3", "4", "5", "6"]);
        let grid = Axis {
            at: vec![5.0, 10.0, 20.0],
            ..Axis::new("UAVs", Scale::Count)
        };
        assert_eq!(
            axis_range(5.0, 20.0, 0.5, &grid).2.labels(),
            ["5", "10", "20"]
        );
    }
}
