"""Mean and 95% confidence half-width, shared by the results scripts: the exact Student t
quantile, the one `skylane summary` (statrs) uses, so one data set never gets two
intervals from the Rust and the Python side."""

import math
import statistics

# The regularised incomplete beta's continued fraction: enough terms for df up to ~10^8
# (it needs about sqrt(df) of them), stopped once a term changes it by under EPS.
MAX_TERMS = 100_000
EPS = 1e-15
TINY = 1e-300


def beta_fraction(a: float, b: float, x: float) -> float:
    """The continued fraction of I_x(a, b) (modified Lentz), for x < (a + 1) / (a + b + 2)."""
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1)
    d = 1.0 / (d if abs(d) > TINY else TINY)
    h = d
    for m in range(1, MAX_TERMS):
        for numerator in (m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
                          -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))):
            d = 1.0 + numerator * d
            d = 1.0 / (d if abs(d) > TINY else TINY)
            c = 1.0 + numerator / c
            c = c if abs(c) > TINY else TINY
            h *= d * c
        if abs(d * c - 1.0) < EPS:
            return h
    raise ArithmeticError(f"the incomplete beta's fraction did not converge at a={a}, b={b}")


def incomplete_beta(a: float, b: float, x: float) -> float:
    """The regularised incomplete beta function I_x(a, b), for 0 <= x <= 1."""
    if x <= 0.0 or x >= 1.0:
        return 0.0 if x <= 0.0 else 1.0
    log_front = (math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b)
                 + a * math.log(x) + b * math.log1p(-x))
    if x < (a + 1) / (a + b + 2):
        return math.exp(log_front) * beta_fraction(a, b, x) / a
    # The fraction converges on the other side: I_x(a, b) = 1 - I_{1-x}(b, a).
    return 1.0 - math.exp(log_front) * beta_fraction(b, a, 1.0 - x) / b


def t_cdf(t: float, df: float) -> float:
    """P(T <= t) for Student's t with df > 0 degrees of freedom."""
    tail = 0.5 * incomplete_beta(df / 2, 0.5, df / (df + t * t))
    return 1.0 - tail if t > 0 else tail


def t975(df: float) -> float:
    """The exact Student t 97.5% quantile at df > 0 degrees of freedom (fractional ones
    too, as Welch's are), by bisection on the CDF; NaN for df <= 0 or NaN."""
    if not df > 0:
        return math.nan
    low, high = 0.0, 1.0
    while t_cdf(high, df) < 0.975:  # df 1 needs 12.7; smaller df, more
        low, high = high, 2 * high
    for _ in range(200):
        mid = (low + high) / 2
        if mid in (low, high):  # no float between them: as exact as a double gets
            break
        low, high = (mid, high) if t_cdf(mid, df) < 0.975 else (low, mid)
    return (low + high) / 2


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
