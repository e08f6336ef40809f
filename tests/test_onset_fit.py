#!/usr/bin/python3
"""tools/onset_stats.fit_onset against pours drawn from a known onset: four Gammas whose beds
reach a packing fraction at different N (as ours do). Drawn with one threshold in phi, the fit
recovers it within its interval, prefers phi to N, and finds no need of a threshold per Gamma;
drawn with one threshold in N, it prefers N and finds the per-Gamma thresholds in phi. And
tools/onset_stats.window_anova on pours of one process and of their own states."""
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tools"))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import onset_stats as pf  # noqa: E402
from checks import check, finish  # noqa: E402

rng = np.random.default_rng(2026)


def pours(threshold_in, centre, width, pours_a_point=4):
    """(gamma, phi %, N, turned) at N = 1000-2400; phi(N) falls with Gamma by 2 points a step"""
    out = []
    for k, gamma in enumerate((19.5, 26.8, 30.6, 39.8)):
        for n in range(1000, 2500, 100):
            phi = 20 + 10 * (n - 1000) / 700 - 2.0 * k
            x = phi if threshold_in == "phi" else n
            p_turn = 1 / (1 + np.exp(-(x - centre) / width))
            out += [(gamma, phi, float(n), float(rng.random() < p_turn)) for _ in range(pours_a_point)]
    return out


by_phi = pours("phi", 35.0, 0.8)
one_phi, per_phi, stat_phi, dof, p_phi = pf.fit_onset(by_phi, 1)
one_n, per_n, stat_n, _, p_n = pf.fit_onset(by_phi, 2)
check(one_phi["interval"][0] <= 35.0 <= one_phi["interval"][1],
      f"one phi_c: 35 within {one_phi['interval'][0]:.2f}-{one_phi['interval'][1]:.2f} (fit {one_phi['threshold']:.2f})")
check(one_phi["log_likelihood"] > one_n["log_likelihood"] + 5,
      f"drawn in phi, phi fits better: logL {one_phi['log_likelihood']:.1f} against N's {one_n['log_likelihood']:.1f}")
check(p_phi > 0.01, f"drawn in phi, no threshold per Gamma needed in phi: p = {p_phi:.2g}")
check(p_n < 0.001, f"drawn in phi, N needs a threshold per Gamma: p = {p_n:.2g}")
check(dof == 3, f"four Gammas: 3 extra thresholds ({dof})")

by_n = pours("N", 1700.0, 40.0)
one_phi, _, _, _, p_phi = pf.fit_onset(by_n, 1)
one_n, _, _, _, p_n = pf.fit_onset(by_n, 2)
check(one_n["interval"][0] <= 1700 <= one_n["interval"][1],
      f"one N_c: 1700 within {one_n['interval'][0]:.0f}-{one_n['interval'][1]:.0f}")
check(one_n["log_likelihood"] > one_phi["log_likelihood"] + 5,
      f"drawn in N, N fits better: logL {one_n['log_likelihood']:.1f} against phi's {one_phi['log_likelihood']:.1f}")
check(p_n > 0.01 and p_phi < 0.001, f"drawn in N, phi needs a threshold per Gamma (p = {p_phi:.2g}), N does not ({p_n:.2g})")

# window_anova: pours of one process (each window's exponent 1.2 +- 0.2) reject "the same
# process" at 5 % in 5 % of trials (within 3 binomial standard deviations of 2000 trials);
# pours of their own states (1.1 and 1.8, windows +- 0.15, as at Gamma = 19.5, N = 1300) are
# told apart
trials = 2000
rejected = sum(pf.window_anova(list(rng.normal(1.2, 0.2, (3, 3))))["p"] < 0.05 for _ in range(trials))
band = 3 * np.sqrt(0.05 * 0.95 / trials)
check(abs(rejected / trials - 0.05) < band, f"one process: rejected in {rejected / trials:.3f} of trials (0.05 +- {band:.3f})")
own = pf.window_anova([rng.normal(1.1, 0.15, 3), rng.normal(1.8, 0.15, 3)])
check(own["p"] < 0.01 and abs(own["within_sd"] - 0.15) < 0.12, f"own states: F = {own['F']:.1f}, p = {own['p']:.2g}")
check(pf.window_anova([[1.0, 1.1], [1.2]]) is None, "pours of unequal window counts: no test")

# fit_exponent_step: exponents rising by 0.9 over phi = 35 % (width 1 point), scattered by
# 0.15, at N = 1000-2400 as pours() places them: the common centre found in phi within its
# interval (narrower than the 10 points of phi spanned: the width trades against the centre)
# and no centre per Gamma needed; in N, a centre per Gamma needed
g, phi, n, e = [], [], [], []
for k, gamma in enumerate((19.5, 26.8, 30.6, 39.8)):
    for count in range(1000, 2500, 100):
        p = 20 + 10 * (count - 1000) / 700 - 2.0 * k
        for _ in range(2):
            g.append(gamma), phi.append(p), n.append(float(count))
            e.append(1 + 0.9 / (1 + np.exp(-(p - 35) / 1.0)) + rng.normal(0, 0.15))
one, per, f_phi, dof, p_phi = pf.fit_exponent_step(g, phi, e)
check(one["interval"][0] <= 35 <= one["interval"][1] and one["interval"][1] - one["interval"][0] < 4,
      f"exponent in phi: centre {one['centre']:.2f} ({one['interval'][0]:.2f}-{one['interval'][1]:.2f})")
_, _, f_n, _, p_n = pf.fit_exponent_step(g, n, e)
check(p_phi > 0.01 and p_n < 0.001, f"exponent: phi needs no centre per Gamma (p = {p_phi:.2g}), N does (p = {p_n:.2g})")
finish()
