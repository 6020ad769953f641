"""Numpy reference for the channel crate's all-pairs TBS link budget (seed paper eqs. 1-9,
TR 36.777 UMa-AV).

Reads the dump written by `cargo run --release -p channel --example bench_links -- --dump PATH`,
recomputes gain, P_LoS, path loss, received power, SINR and rate for every UAV x TBS pair with
plain vectorised numpy (the paper's formulas written literally: azimuth via arctan2 and a wrap per
sector, array factor as sin(N psi) / (sqrt(N) sin psi)), checks agreement with the Rust engine,
and times its own evaluation on the same inputs.

Prints one JSON line per size, same shape as the Rust bench:
  {"uavs":..,"stations":..,"seconds_per_eval":..,"links_per_second":..,"impl":"numpy"}
and one line {"check":..., "max_abs_err_db": {...}}. Exits 1 if any output differs from Rust by
more than --tol dB (default 1e-6).
"""

import argparse
import json
import sys
import time

import numpy as np

SPEED_OF_LIGHT = 299_792_458.0


def link_budget(cfg, stations, uavs):
    """All-pairs link budget. stations: dict of (S,) arrays; uavs: (U, 3). Returns (S, U) arrays."""
    sx, sy, sh = stations["x"][:, None], stations["y"][:, None], stations["z"][:, None]
    ux, uy, uz = uavs[:, 0][None, :], uavs[:, 1][None, :], uavs[:, 2][None, :]
    dx, dy, dz = ux - sx, uy - sy, uz - sh
    d2 = np.hypot(dx, dy)
    d3 = np.maximum(np.sqrt(d2**2 + dz**2), cfg["min_distance_m"])

    # Element gain, eqs. (1)-(3): zeta = atan2(z - h, d2), phi = wrap(beta - alpha_s), best sector.
    zeta = np.degrees(np.arctan2(dz, d2))
    beta = np.degrees(np.arctan2(dy, dx))
    alpha = stations["azimuth"][:, None, None] + np.asarray(cfg["sector_offsets_deg"])[None, None, :]
    phi = (beta[..., None] - alpha + 180.0) % 360.0 - 180.0
    bw = cfg["element_beamwidth_deg"]
    am = cfg["element_max_attenuation_db"]
    a_h = -np.minimum(12.0 * (phi / bw) ** 2, am)
    a_v = -np.minimum(12.0 * (zeta / bw) ** 2, cfg["element_sla_db"])[..., None]
    a_e = (cfg["element_max_gain_dbi"] - np.minimum(-(a_h + a_v), am)).max(axis=-1)

    # Array factor, eq. (4): psi = (pi/2)(sin zeta - sin zeta_d), zeta_d = -downtilt.
    n = stations["n_elements"][:, None]
    psi = np.pi / 2 * (np.sin(np.radians(zeta)) - np.sin(np.radians(-stations["downtilt"]))[:, None])
    sin_psi = np.sin(psi)
    tiny = np.abs(sin_psi) < 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(tiny, np.sqrt(n), np.sin(n * psi) / (np.sqrt(n) * np.where(tiny, 1.0, sin_psi)))
    gain = a_e + 10.0 * np.log10(np.maximum(f**2, cfg["array_gain_floor"]))  # eq. (5)

    # LoS probability, eq. (6), TR 36.777 UMa-AV.
    los = cfg["los"]
    h = np.maximum(uz, los["min_height_m"])
    lh = np.log10(h)
    d1 = np.maximum(los["d1_slope"] * lh - los["d1_offset"], los["d1_min_m"])
    p1 = los["p1_slope"] * lh - los["p1_offset"]
    with np.errstate(divide="ignore", invalid="ignore"):
        far = d1 / d2 + np.exp(-d2 / p1) * (1.0 - d1 / d2)
    p_los = np.where((h > los["full_los_height_m"]) | (d2 <= d1), 1.0, far)

    # Path loss, eq. (7), and received power, eq. (8).
    fspl = 20.0 * np.log10(4.0 * np.pi * d3 * cfg["carrier_freq_hz"] / SPEED_OF_LIGHT)
    path_loss = p_los * (fspl + cfg["eta_los_db"]) + (1.0 - p_los) * (fspl + cfg["eta_nlos_db"])
    rx = stations["tx_power"][:, None] + gain - path_loss

    # SINR, eq. (9), against every other TBS, and the Shannon rate.
    noise_dbm = cfg["noise_psd_dbm_per_hz"] + 10.0 * np.log10(cfg["bandwidth_hz"]) + cfg["noise_figure_db"]
    lin = 10.0 ** (rx / 10.0)
    total = lin.sum(axis=0, keepdims=True)
    sinr = lin / (np.maximum(total - lin, 0.0) + 10.0 ** (noise_dbm / 10.0))
    sinr_db = 10.0 * np.log10(sinr)
    rate = cfg["bandwidth_hz"] / 1e6 * np.log2(1.0 + sinr)
    return {"gain_dbi": gain, "p_los": p_los, "path_loss_db": path_loss, "rx_power_dbm": rx, "sinr_db": sinr_db, "rate_mbps": rate}


def station_arrays(tbs):
    """The dump's stations as one array per attribute, as `link_budget` takes them."""
    return {
        "x": np.array([s["x"] for s in tbs]),
        "y": np.array([s["y"] for s in tbs]),
        "z": np.array([s["z"] for s in tbs]),
        "azimuth": np.array([s["sector0_azimuth_deg"] for s in tbs]),
        "downtilt": np.array([s["downtilt_deg"] for s in tbs]),
        "n_elements": np.array([s["n_elements"] for s in tbs], dtype=float),
        "tx_power": np.array([s["tx_power_dbm"] for s in tbs]),
    }


def main():
    """Checks the numpy link budgets against the dump's, times them, prints the JSON lines."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dump", required=True, help="JSON written by bench_links --dump")
    ap.add_argument("--tol", type=float, default=1e-6, help="max |numpy - rust| in dB (default 1e-6)")
    ap.add_argument("--seconds", type=float, default=1.0, help="timing budget per size (default 1)")
    args = ap.parse_args()

    with open(args.dump) as fh:
        dump = json.load(fh)
    cfg = dump["config"]

    worst = {k: 0.0 for k in ("rx_power_dbm", "sinr_db", "path_loss_db", "gain_dbi")}
    for case in dump["cases"]:
        st = station_arrays(case["tbs"])
        uavs = np.array(case["uav_positions"], dtype=float)
        out = link_budget(cfg, st, uavs)
        for key in worst:
            err = np.max(np.abs(out[key] - np.array(case[key])))
            worst[key] = max(worst[key], float(err))

        t0 = time.perf_counter()
        link_budget(cfg, st, uavs)  # warm-up, also sizes the repetition count
        once = max(time.perf_counter() - t0, 1e-7)
        reps = int(min(max(args.seconds / once, 5), 1_000_000))
        t0 = time.perf_counter()
        for _ in range(reps):
            link_budget(cfg, st, uavs)
        per = (time.perf_counter() - t0) / reps
        n_links = case["uavs"] * case["stations"]
        print(json.dumps({"uavs": case["uavs"], "stations": case["stations"], "seconds_per_eval": per,
                          "links_per_second": n_links / per, "impl": "numpy", "reps": reps}))

    ok = all(v <= args.tol for v in worst.values())
    print(json.dumps({"check": "pass" if ok else "FAIL", "tol_db": args.tol, "max_abs_err_db": worst}))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
