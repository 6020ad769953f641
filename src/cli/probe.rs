//! `skylane channel` (link-budget probe) and `skylane coverage` (coverage map): the radio
//! model on its own, without SUMO.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use nalgebra::Point3;

use super::config::load;
use crate::scenario::Scenario;
use crate::session::{radio_engine, scenario_roads};

/// Output format of the probe.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum ProbeFormat {
    /// `{"stations": [...], "links": [...]}`.
    Json,
    /// The links as CSV.
    Csv,
}

/// Arguments of `skylane channel`.
#[derive(clap::Args, Debug)]
pub struct ChannelArgs {
    /// Scenario directory or file (its [channel] section and network are used).
    #[arg(long, default_value = "sumo-scenarios/aerial-highway")]
    pub scenario: PathBuf,
    /// CSV with columns uav,x,y,z (metres, network coordinates).
    #[arg(long)]
    pub positions: PathBuf,
    /// Use the mean HAPS fading |h|^2 = 1 instead of a Rician draw.
    #[arg(long)]
    pub no_fading: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t = ProbeFormat::Json)]
    pub format: ProbeFormat,
    /// Seed of the station layout (unless the scenario sets channel.tbs_layout_seed) and
    /// fading; overrides the scenario's episode.seed.
    #[arg(long)]
    pub seed: Option<u64>,
}

/// Arguments of `skylane coverage`.
#[derive(clap::Args, Debug)]
pub struct CoverageArgs {
    /// Scenario directory or file.
    #[arg(long, default_value = "sumo-scenarios/aerial-highway")]
    pub scenario: PathBuf,
    /// Altitude of the map (m).
    #[arg(long, default_value_t = 100.0)]
    pub altitude: f64,
    /// Grid cell size (m).
    #[arg(long, default_value_t = 20.0)]
    pub cell: f64,
    /// How far the map reaches beyond the network's extent on every side (m).
    #[arg(long, default_value_t = 400.0)]
    pub half_width: f64,
    /// Seed of the station layout (unless the scenario sets channel.tbs_layout_seed);
    /// overrides the scenario's episode.seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory for coverage.png and coverage.csv.
    #[arg(long, default_value = "runs/coverage")]
    pub out: PathBuf,
}

/// The scenario's roads and a radio engine over its stations laid out from `seed` (the
/// scenario's episode.seed when `None`).
fn engine_for(
    scenario: &Scenario,
    seed: Option<u64>,
) -> anyhow::Result<(channel::Roads, channel::RadioEngine)> {
    let roads = scenario_roads(scenario)?;
    let seed = seed.unwrap_or(scenario.episode.seed);
    let engine = radio_engine(scenario, &roads, seed)?;
    Ok((roads, engine))
}

#[derive(serde::Deserialize)]
struct PositionRow {
    uav: String,
    x: f64,
    y: f64,
    z: f64,
}

fn read_positions(path: &Path) -> anyhow::Result<Vec<(String, Point3<f64>)>> {
    let mut reader = csv::Reader::from_path(path)
        .with_context(|| format!("cannot read positions '{}'", path.display()))?;
    let mut positions = Vec::new();
    for (index, row) in reader.deserialize::<PositionRow>().enumerate() {
        let line = index + 2;
        let row = row.map_err(|err| {
            anyhow::anyhow!(
                "{}:{line}: {err} (expected columns uav,x,y,z)",
                path.display()
            )
        })?;
        if ![row.x, row.y, row.z].iter().all(|v| v.is_finite()) {
            bail!(
                "{}:{line}: position of '{}' is not finite",
                path.display(),
                row.uav
            );
        }
        positions.push((row.uav, Point3::new(row.x, row.y, row.z)));
    }
    if positions.is_empty() {
        bail!("{}: no positions", path.display());
    }
    Ok(positions)
}

/// Runs `skylane channel`.
pub fn channel(args: ChannelArgs) -> anyhow::Result<()> {
    let scenario = load(&args.scenario)?;
    let positions = read_positions(&args.positions)?;
    let (_, mut engine) = engine_for(&scenario, args.seed)?;
    engine.set_fading(!args.no_fading);
    let links = engine.probe(&positions);
    let stdout = std::io::stdout();
    match args.format {
        ProbeFormat::Json => {
            let stations: Vec<serde_json::Value> =
                engine.stations().iter().map(station_json).collect();
            serde_json::to_writer_pretty(
                stdout.lock(),
                &serde_json::json!({ "stations": stations, "links": links }),
            )?;
            println!();
        }
        ProbeFormat::Csv => {
            let mut writer = csv::Writer::from_writer(stdout.lock());
            for link in &links {
                writer.serialize(link)?;
            }
            writer.flush()?;
        }
    }
    Ok(())
}

fn station_json(s: &channel::Station) -> serde_json::Value {
    serde_json::json!({
        "id": s.id,
        "kind": s.kind.to_string(),
        "x": s.position.x,
        "y": s.position.y,
        "z": s.position.z,
        "sector0_azimuth_deg": s.sector0_azimuth_deg,
        "downtilt_deg": s.downtilt_deg,
        "n_elements": s.n_elements,
        "tx_power_dbm": s.tx_power_dbm,
    })
}

/// Runs `skylane coverage`.
pub fn coverage(args: CoverageArgs) -> anyhow::Result<()> {
    if !(args.altitude.is_finite() && args.altitude >= 0.0) {
        bail!("--altitude must be a non-negative number of metres");
    }
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !(positive(args.cell) && positive(args.half_width)) {
        bail!("--cell and --half-width must be positive");
    }
    let scenario = load(&args.scenario)?;
    crate::trace::prepare_out_dir(&args.out)?;
    let (roads, engine) = engine_for(&scenario, args.seed)?;
    let axis = |from: f64, to: f64| -> Vec<f64> {
        let n = ((to - from) / args.cell).floor() as usize + 1;
        (0..n).map(|i| from + args.cell * i as f64).collect()
    };
    let ([x0, y0], [x1, y1]) = roads.bounds();
    let margin = args.half_width;
    let xs = axis(x0 - margin, x1 + margin);
    let ys = axis(y0 - margin, y1 + margin);
    let csv_path = args.out.join("coverage.csv");
    let CoverageValues { tbs, haps_range } =
        write_coverage_csv(&csv_path, &engine, &xs, &ys, args.altitude)?;
    let overlay = crate::plot::Overlay {
        roads: roads
            .segments()
            .map(|(a, b)| ((a[0], a[1]), (b[0], b[1])))
            .collect(),
        marks: engine
            .stations()
            .iter()
            .filter(|s| s.kind == channel::StationKind::Tbs)
            .map(|s| (s.position.x, s.position.y))
            .collect(),
    };
    let png = args.out.join("coverage.png");
    crate::plot::heat_map(
        &png,
        // The HAPS SNR barely varies over a few km, so the map shows the terrestrial layer
        // and the title the HAPS one.
        &format!(
            "Best terrestrial SINR at {} m (black: roads, red: stations); HAPS SNR {:.1} to {:.1} dB",
            args.altitude, haps_range.0, haps_range.1
        ),
        "best TBS SINR (dB)",
        &crate::plot::Grid {
            xs,
            ys,
            values: tbs,
        },
        &overlay,
    )?;
    println!("wrote {} and {}", png.display(), csv_path.display());
    Ok(())
}

/// What the coverage map shows: the best terrestrial SINR per cell (rows by y) and the
/// range of the HAPS SNR.
struct CoverageValues {
    tbs: Vec<Vec<f64>>,
    haps_range: (f64, f64),
}

/// Writes coverage.csv over the grid `xs` x `ys` at `altitude`.
fn write_coverage_csv(
    path: &Path,
    engine: &channel::RadioEngine,
    xs: &[f64],
    ys: &[f64],
    altitude: f64,
) -> anyhow::Result<CoverageValues> {
    let mut writer = csv::Writer::from_path(path)
        .with_context(|| format!("cannot create '{}'", path.display()))?;
    writer.write_record([
        "x",
        "y",
        "z",
        "best_tbs_sinr_db",
        "haps_snr_db",
        "best_sinr_db",
    ])?;
    let mut values = vec![vec![0.0; xs.len()]; ys.len()];
    let mut haps_range = (f64::INFINITY, f64::NEG_INFINITY);
    for (iy, &y) in ys.iter().enumerate() {
        for (ix, &x) in xs.iter().enumerate() {
            let (tbs, haps) = engine.coverage_at(Point3::new(x, y, altitude));
            values[iy][ix] = tbs;
            haps_range = (haps_range.0.min(haps), haps_range.1.max(haps));
            writer
                .write_record([x, y, altitude, tbs, haps, tbs.max(haps)].map(|v| v.to_string()))?;
        }
    }
    writer.flush()?;
    Ok(CoverageValues {
        tbs: values,
        haps_range,
    })
}
