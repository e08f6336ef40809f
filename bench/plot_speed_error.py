#!/usr/bin/python3
"""Plots the CSV of bench/speed_error: throughput (simulated seconds per hour) against each
error measure, one point per time step, one line per collision scheme.
Usage: plot_speed_error.py speed_error.csv out.png"""
import csv
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = list(csv.DictReader(open(sys.argv[1])))
schemes = sorted({r["scheme"] for r in rows}, reverse=True)
measures = [("pair_e_err_01_max", "largest |1-e error| grain-grain 0.1 m/s"),
            ("wall_e_err_01_mean", "|1-e bias| grain-wall 0.1 m/s"),
            ("pair_tc_err_01", "|contact time error| grain-grain"),
            ("floor_ke_err_03_mean", "|KE out bias| vibrating floor 0.3 m/s"),
            ("oblique_loss_err_20_mean", "|loss bias| oblique grain-grain 20 deg"),
            ("oblique_loss_err_b2_mean", "|loss bias| grain-grain over impact parameters"),
            ("chain_ke_err_01_mean", "|KE out bias| three-body chain"),
            ("dissipation_drift", "|dissipation rate drift| vs dt/4"),
            ("ke_drift", "|KE drift| vs dt/4"), ("height_drift", "|mean height drift| vs dt/4")]
measures = [(k, t) for k, t in measures if k in rows[0]]  # older CSVs lack some columns
fig, axes = plt.subplots(4, 3, figsize=(12, 13))
for ax, (key, title) in zip(axes.flat, measures):
    for scheme in schemes:
        mine = [r for r in rows if r["scheme"] == scheme]
        speed = [float(r["sim_s_per_hour"]) for r in mine]
        err = [abs(float(r[key])) for r in mine]
        ax.loglog(speed, err, "o-", label=scheme)
        for x, y, r in zip(speed, err, mine):
            ax.annotate(f'{float(r["dt_factor"]):g} dt', (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
    ax.set_xlabel("simulated s per wall hour")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
for ax in axes.flat[len(measures):]:
    ax.set_visible(False)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=120)
