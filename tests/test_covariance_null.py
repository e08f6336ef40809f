#!/usr/bin/python3
"""tools/covariance_null.py against what is known of two random walks: C = rho B exactly; for
independent walks the surrogate test rejects at its nominal rate and its null does not narrow
with the walks' length; for strongly coupled walks it rejects."""
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tools"))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import covariance_null as cn  # noqa: E402
from checks import check, finish  # noqa: E402

rng = np.random.default_rng(2026)


def walks(n, ratio, coupling):
    """two random walks of n samples whose increments correlate at `coupling`; x spreads
    `ratio` times as far as y"""
    a, b = rng.standard_normal(n), rng.standard_normal(n)
    return ratio * np.cumsum(coupling * a + np.sqrt(1 - coupling ** 2) * b), np.cumsum(a)


# C = rho * B is an identity, and B bounds C
x, y = walks(1000, 0.3, 0.5)
c, rho, b = cn.covariance(x, y), cn.path_correlation(x, y), cn.amplitude_bound(x, y)
check(abs(c - rho * b) < 1e-12 and abs(c) <= b, f"C = rho B: {c:.6f} = {rho:.6f} x {b:.6f}")

# independent walks: p uniform. 300 tests: the fraction in [0.25, 0.75] is 0.5 +- 0.029 and
# the fraction below 0.05 is 0.05 +- 0.013; both within 3.5 sigma
p = np.array([cn.null_test(*walks(500, 0.3, 0.0), count=199, seed=i)["p"] for i in range(300)])
middle, low = np.mean((p > 0.25) & (p < 0.75)), np.mean(p < 0.05)
check(abs(middle - 0.5) < 0.10, f"independent walks: fraction of p in (0.25, 0.75) {middle:.3f} (0.5 +- 0.10)")
check(abs(low - 0.05) < 0.045, f"independent walks: rejection rate at 5 % {low:.3f} (0.05 +- 0.045)")

# the null of C is the same for walks 4 times longer (self-similar), that of the increments'
# correlation at a fixed lag narrows about 2 times; 60 walks each
def nulls(n):
    r = [cn.null_test(*walks(n, 1.0, 0.0), count=199, seed=i, lags=(5,)) for i in range(60)]
    return np.mean([t["q95"] for t in r]), np.mean([t["incr_5_q95"] for t in r])


short, long = nulls(500), nulls(2000)
check(abs(short[0] - long[0]) < 0.08, f"null of C, 95 % quantile: {short[0]:.3f} at 500 samples, {long[0]:.3f} at 2000")
check(1.6 < short[1] / long[1] < 2.5, f"null of the increments' correlation narrows {short[1] / long[1]:.2f} times (2)")

# strongly coupled walks (increments' correlation 0.97): rejected at 5 % in most runs
p = np.array([cn.null_test(*walks(500, 1.0, 0.97), count=199, seed=i)["p"] for i in range(60)])
check(np.mean(p < 0.05) > 0.8, f"coupled walks: rejection rate at 5 % {np.mean(p < 0.05):.2f} (> 0.8)")

finish()
