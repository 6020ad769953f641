//! One frame of an env, top down: the roads, the stations and the UAVs coloured by what
//! serves them, for `render_mode="rgb_array"`.

use channel::{Roads, Station, StationKind};
use plotters::prelude::*;

use crate::sim::Episode;

/// A UAV as the frame draws it.
#[derive(Clone, Debug)]
pub struct UavMark {
    /// Position (m).
    pub x: f64,
    /// Position (m).
    pub y: f64,
    /// What serves it; `None` in outage.
    pub serving: Option<StationKind>,
}

/// The UAVs flying in `episode`.
pub fn marks(episode: &Episode) -> Vec<UavMark> {
    episode
        .swarm()
        .all()
        .iter()
        .filter_map(|uav| {
            let state = uav.state.as_ref()?;
            Some(UavMark {
                x: state.x,
                y: state.y,
                serving: uav.radio.as_ref().and_then(|radio| radio.serving_kind),
            })
        })
        .collect()
}

/// Draws the frame into an RGB buffer of `height x width x 3` bytes.
pub fn frame(
    roads: &Roads,
    stations: &[Station],
    uavs: &[UavMark],
    width: u32,
    height: u32,
) -> anyhow::Result<Vec<u8>> {
    if width < 64 || height < 64 {
        anyhow::bail!("a frame needs at least 64 x 64 pixels, got {width} x {height}");
    }
    let mut buffer = vec![0u8; (width * height * 3) as usize];
    draw(&mut buffer, roads, stations, uavs, (width, height))
        .map_err(|err| anyhow::anyhow!("cannot draw the frame: {err}"))?;
    Ok(buffer)
}

fn draw(
    buffer: &mut [u8],
    roads: &Roads,
    stations: &[Station],
    uavs: &[UavMark],
    size: (u32, u32),
) -> Result<(), Box<dyn std::error::Error>> {
    let root = BitMapBackend::with_buffer(buffer, size).into_drawing_area();
    root.fill(&WHITE)?;
    let ([x0, y0], [x1, y1]) = roads.bounds();
    // A margin of a tenth of the larger side keeps stations beside the road in view.
    let pad = 0.1 * (x1 - x0).max(y1 - y0).max(1.0);
    let mut chart = ChartBuilder::on(&root)
        .margin(8)
        .build_cartesian_2d((x0 - pad)..(x1 + pad), (y0 - pad)..(y1 + pad))?;
    for (a, b) in roads.segments() {
        chart.draw_series(LineSeries::new(
            [(a[0], a[1]), (b[0], b[1])],
            RGBColor(150, 150, 150).stroke_width(3),
        ))?;
    }
    let towers = stations.iter().filter(|s| s.kind == StationKind::Tbs);
    chart.draw_series(
        towers.map(|s| TriangleMarker::new((s.position.x, s.position.y), 7, BLACK.filled())),
    )?;
    chart.draw_series(
        uavs.iter()
            .map(|uav| Circle::new((uav.x, uav.y), 4, serving_colour(uav.serving).filled())),
    )?;
    root.present()?;
    Ok(())
}

/// Blue under a TBS, orange under the HAPS, red in outage.
fn serving_colour(serving: Option<StationKind>) -> RGBColor {
    match serving {
        Some(StationKind::Tbs) => RGBColor(20, 90, 200),
        Some(StationKind::Haps) => RGBColor(240, 140, 0),
        None => RGBColor(210, 30, 30),
    }
}
