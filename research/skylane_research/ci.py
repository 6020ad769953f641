"""Mean and 95% confidence half-width, shared by the results scripts (Student t for
small samples, the normal quantile beyond 30 degrees of freedom)."""

import math
import statistics

# Student t 97.5% quantiles for 1-30 degrees of freedom.
T975 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201,
        2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074,
        2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042]


def t975(df: float) -> float:
    """The Student t 97.5% quantile at df degrees of freedom (rounded down, at least 1)."""
    return T975[max(1, math.floor(df)) - 1] if df <= len(T975) else 1.96


def mean_ci(values):
    """(mean, half-width); NaN values are left out, and one value has no interval (NaN)."""
    values = [v for v in values if not math.isnan(v)]
    n = len(values)
    if n == 0:
        return math.nan, math.nan
    mean = statistics.fmean(values)
    if n < 2:
        return mean, math.nan
    return mean, t975(n - 1) * statistics.stdev(values) / math.sqrt(n)


def welch_ci(a, b):
    """Mean of a − b and its 95% half-width (Welch–Satterthwaite degrees of freedom)."""
    va, vb = statistics.variance(a) / len(a), statistics.variance(b) / len(b)
    df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    return statistics.fmean(a) - statistics.fmean(b), t975(df) * math.sqrt(va + vb)
