"""Statistics of the blade-free bed's onset of rotation, shared by tools/paper_figures.py and
its tests: where the onset lies (a logistic step in phi or in N, fitted to every pour, as
turned or not or by its exponent itself) and whether a pour's state is its own (Theta_c's
exponent over windows within and between pours).
"""
import math

import numpy as np
import scipy.stats


def logistic_log_likelihood(x, turned, centre, width):
    """log-likelihood of pours that turned (1) or not (0) under P(turn) = 1 / (1 + exp(-(x - centre) / width))"""
    z = np.clip((np.asarray(x) - centre) / width, -50, 50)
    p = 1 / (1 + np.exp(-z))
    y = np.asarray(turned)
    return float(np.sum(y * np.log(p + 1e-300) + (1 - y) * np.log(1 - p + 1e-300)))


def fit_onset(pours, column):
    """maximum-likelihood logistic steps of P(turn) in the variable pours[i][column], for pours
    (gamma, the variables ..., turned 0/1 last): one threshold for every Gamma, and one per Gamma with a
    common width. Returns the two fits (threshold, its 95 % profile interval, width, log-
    likelihood) and the likelihood ratio of the second against the first with its p value"""
    x = np.array([p[column] for p in pours], dtype=float)
    y = np.array([p[-1] for p in pours], dtype=float)
    gammas = sorted({p[0] for p in pours})
    span = float(x.max() - x.min())
    widths = span * np.geomspace(1e-3, 1, 40)
    centres = np.linspace(x.min(), x.max(), 801)
    profile = np.array([max(logistic_log_likelihood(x, y, c, w) for w in widths) for c in centres])
    best = int(np.argmax(profile))
    inside = centres[profile >= profile[best] - 1.92]
    one = {"threshold": float(centres[best]), "interval": (float(inside.min()), float(inside.max())),
           "width": float(max(widths, key=lambda w: logistic_log_likelihood(x, y, centres[best], w))),
           "log_likelihood": float(profile[best])}
    per = {"log_likelihood": -math.inf}
    for w in widths:
        total, thresholds = 0.0, {}
        for g in gammas:
            sel = np.array([p[0] == g for p in pours])
            ll = np.array([logistic_log_likelihood(x[sel], y[sel], c, w) for c in centres])
            k = int(np.argmax(ll))
            total += float(ll[k])
            within = centres[ll >= ll[k] - 1.92]
            thresholds[g] = (float(centres[k]), (float(within.min()), float(within.max())))
        if total > per["log_likelihood"]:
            per = {"log_likelihood": total, "thresholds": thresholds, "width": float(w)}
    stat = max(0.0, 2 * (per["log_likelihood"] - one["log_likelihood"]))
    dof = len(gammas) - 1
    return one, per, stat, dof, (float(scipy.stats.chi2.sf(stat, dof)) if dof >= 1 else math.nan)


def window_anova(pours):
    """One-way analysis of variance of Theta_c's msd exponent over windows of equal length:
    pours is a list of each pour's window exponents (the same count each). Returns the pooled
    standard deviation within a pour, F (the variance between the pours' means over the one
    within, both per degree of freedom), its degrees of freedom and P(F this large | every
    pour the same process). A large F says a pour keeps its state over its run."""
    windows = [np.asarray(w, dtype=float) for w in pours]
    k, n = len(windows), len(windows[0])
    if k < 2 or n < 2 or any(len(w) != n for w in windows) or not all(np.isfinite(w).all() for w in windows):
        return None
    within = float(np.mean([w.var(ddof=1) for w in windows]))
    between = n * float(np.var([w.mean() for w in windows], ddof=1))
    dof = (k - 1, k * (n - 1))
    f = between / within if within > 0 else math.inf
    return {"within_sd": math.sqrt(within), "F": f, "dof": dof, "p": float(scipy.stats.f.sf(f, *dof))}


def _step_least_squares(x, y, centres, width):
    """the best base b and rise a of y = b + a / (1 + exp(-(x - centre) / width)), centres one a
    point; returns (residual sum of squares, b, a)"""
    s = 1 / (1 + np.exp(-np.clip((x - centres) / width, -50, 50)))
    ds, dy = s - s.mean(), y - y.mean()
    var = float(ds @ ds)
    a = float(ds @ dy) / var if var > 0 else 0.0  # a straight-line fit of y on s
    b = float(y.mean()) - a * float(s.mean())
    r = dy - a * ds
    return float(r @ r), b, a


def fit_exponent_step(gammas, x, exponent):
    """Theta_c's exponent itself (not turned or not) against x (phi or N), one pour a point: a
    logistic rise y = b + a s((x - c) / w) with one centre c for every Gamma, against one
    centre per Gamma (b, a, w common), by least squares; an F test of the second against the
    first. Needs no threshold of 'turning'. Returns both fits, F, its degrees of freedom, p."""
    g = np.asarray(gammas, dtype=float)
    x = np.asarray(x, dtype=float)
    y = np.asarray(exponent, dtype=float)
    levels = sorted(set(g.tolist()))
    span = float(x.max() - x.min())
    widths = span * np.geomspace(0.005, 0.5, 30)
    grid = np.linspace(x.min(), x.max(), 241)
    table = np.array([[_step_least_squares(x, y, np.full_like(x, c), w)[0] for w in widths] for c in grid])
    i, j = np.unravel_index(int(np.argmin(table)), table.shape)
    rss1, c1, w1 = float(table[i, j]), float(grid[i]), float(widths[j])
    n, k = len(y), len(levels)
    # the centre's 95 % interval: where the residuals grow by F(1, n - 4) of their variance
    bound = rss1 * (1 + scipy.stats.f.ppf(0.95, 1, n - 4) / (n - 4))
    inside = grid[table.min(axis=1) <= bound]
    one = {"centre": c1, "interval": (float(inside.min()), float(inside.max())), "width": w1, "rss": rss1}
    best2 = (math.inf, None, None)
    for w in widths:  # per-Gamma centres by coordinate descent from the common one
        centres = {lv: c1 for lv in levels}
        for _ in range(3):
            for lv in levels:
                def rss_at(c):
                    trial = {**centres, lv: c}
                    return _step_least_squares(x, y, np.array([trial[v] for v in g]), w)[0]
                centres[lv] = min(grid, key=rss_at)
        rss = _step_least_squares(x, y, np.array([centres[v] for v in g]), w)[0]
        if rss < best2[0]:
            best2 = (rss, dict(centres), w)
    rss2, centres2, w2 = best2
    dof = (k - 1, n - (3 + k))
    f = ((rss1 - rss2) / dof[0]) / (rss2 / dof[1]) if rss2 > 0 and dof[0] > 0 and dof[1] > 0 else math.nan
    per = {"centres": centres2, "width": w2, "rss": rss2}
    return one, per, f, dof, (float(scipy.stats.f.sf(f, *dof)) if math.isfinite(f) else math.nan)
