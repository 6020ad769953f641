"""skylane's research code, run from the checkout: the paper-reproduction driver
(`reproduce`), the Stable-Baselines3 cross-checks (`experiments`), the benchmark helpers of
scripts/bench.sh (`bench`) and the dev tools (`tools`)."""
