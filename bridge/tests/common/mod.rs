//! What the bridge's tests share: SUMO's arguments for the bundled corridor flying a
//! fixed-departure parade.

/// `-c` the bundled corridor, `--route-files` the parade of `uavs` UAVs
/// (tests/fixtures/parade), 0.1 s steps and no step log, then `extra`.
pub fn parade_args(uavs: usize, extra: &[&str]) -> Vec<String> {
    let dir = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../sumo-scenarios/aerial-highway"
    );
    let mut args: Vec<String> = vec![
        "-c".into(),
        format!("{dir}/aerial-highway.sumocfg"),
        "--route-files".into(),
        format!("{dir}/../../tests/fixtures/parade/uavs-{uavs}.rou.xml"),
        "--step-length".into(),
        "0.1".into(),
        "--no-step-log".into(),
        "true".into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}
