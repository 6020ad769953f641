//! Times the per-step all-pairs TBS link budget (gain, P_LoS, path loss, rx power, SINR, rate) at
//! 40 UAVs × 20 TBS and 1000 × 200, single thread, and prints one JSON line per size:
//! `{"uavs":..,"stations":..,"seconds_per_eval":..,"links_per_second":..}`.
//!
//! `--dump PATH` also writes the inputs (config, stations, UAV positions) and the per-link outputs
//! as JSON for `scripts/channel_numpy_ref.py`. `--seconds S` sets the time budget per size (default 1).

use std::time::Instant;

use channel::{ChannelConfig, Corridor, LinkBudget, Station, StationKind, layout_stations};
use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// (UAVs, TBS) sizes: the seed paper's scale (40 UAVs, 20 TBS) and a 25x stress case.
const SIZES: [(usize, usize); 2] = [(40, 20), (1000, 200)];
/// Corridor metres per TBS, so station density matches the scenario (10 TBS over 1.5 km).
const METRES_PER_TBS: f64 = 150.0;
/// Seed of the layout and the UAV positions.
const SEED: u64 = 2024;

#[derive(Serialize)]
struct Case {
    uavs: usize,
    stations: usize,
    tbs: Vec<Station>,
    uav_positions: Vec<[f64; 3]>,
    /// Station-major: `[tbs][uav]`.
    rx_power_dbm: Vec<Vec<f64>>,
    sinr_db: Vec<Vec<f64>>,
    path_loss_db: Vec<Vec<f64>>,
    gain_dbi: Vec<Vec<f64>>,
}

#[derive(Serialize)]
struct Dump {
    config: ChannelConfig,
    cases: Vec<Case>,
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let flag = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let dump_path = flag("--dump");
    let budget_s: f64 =
        flag("--seconds").map_or(1.0, |s| s.parse().expect("--seconds takes a number"));

    let mut cases = Vec::new();
    let mut cfg_out = None;
    for (n_uav, n_tbs) in SIZES {
        let length = METRES_PER_TBS * n_tbs as f64;
        let cfg = ChannelConfig {
            n_tbs,
            ..ChannelConfig::default()
        };
        let stations = layout_stations(
            &cfg,
            &Corridor {
                start: [0.0, -20.0],
                end: [length, -20.0],
            },
            SEED,
        )
        .expect("valid layout");
        let mut rng = ChaCha8Rng::seed_from_u64(SEED ^ n_uav as u64);
        let uavs: Vec<Point3<f64>> = (0..n_uav)
            .map(|_| {
                Point3::new(
                    rng.random_range(0.0..length),
                    rng.random_range(-40.0..0.0),
                    rng.random_range(10.0..300.0),
                )
            })
            .collect();
        let mut lb = LinkBudget::new(&cfg, &stations).expect("valid config");

        // Warm up, then size the repetition count to the time budget.
        let t = Instant::now();
        lb.evaluate(std::hint::black_box(&uavs));
        let once = t.elapsed().as_secs_f64().max(1e-7);
        let reps = ((budget_s / once) as usize).clamp(5, 1_000_000);
        let t = Instant::now();
        for _ in 0..reps {
            lb.evaluate(std::hint::black_box(&uavs));
            std::hint::black_box(lb.link(0, 0));
        }
        let per = t.elapsed().as_secs_f64() / reps as f64;
        println!(
            "{{\"uavs\":{n_uav},\"stations\":{n_tbs},\"seconds_per_eval\":{per:.6e},\"links_per_second\":{:.6e},\"impl\":\"rust\",\"code_path\":\"{}\",\"reps\":{reps}}}",
            (n_uav * n_tbs) as f64 / per,
            lb.code_path()
        );

        if dump_path.is_some() {
            let grid = |f: &dyn Fn(usize, usize) -> f64| {
                (0..n_tbs)
                    .map(|i| (0..n_uav).map(|j| f(i, j)).collect())
                    .collect()
            };
            cases.push(Case {
                uavs: n_uav,
                stations: n_tbs,
                tbs: stations
                    .iter()
                    .filter(|s| s.kind == StationKind::Tbs)
                    .cloned()
                    .collect(),
                uav_positions: uavs.iter().map(|q| [q.x, q.y, q.z]).collect(),
                rx_power_dbm: grid(&|i, j| lb.link(i, j).rx_power_dbm),
                sinr_db: grid(&|i, j| lb.link(i, j).sinr_db),
                path_loss_db: grid(&|i, j| lb.link(i, j).path_loss_db),
                gain_dbi: grid(&|i, j| lb.link(i, j).gain_dbi),
            });
            cfg_out.get_or_insert(ChannelConfig { n_tbs: 0, ..cfg });
        }
    }
    if let Some(path) = dump_path {
        let dump = Dump {
            config: cfg_out.expect("at least one size"),
            cases,
        };
        let file = std::io::BufWriter::new(
            std::fs::File::create(&path).unwrap_or_else(|e| panic!("cannot create {path}: {e}")),
        );
        serde_json::to_writer(file, &dump).expect("dump written");
        eprintln!("wrote {path}");
    }
}
