#!/usr/bin/python3
"""Plots the paper's figure types from vibrodem H5MD output files.

    /usr/bin/python3 tools/plot.py RUN.h5 [RUN2.h5 ...] --out DIR

Writes into DIR one figure (PNG, 300 dpi, and PDF) per figure type that at least one file has
data for, sized for a journal column, the runs overlaid in one colour each (viridis; each
labelled by the [scene] name in /parameters' scene_toml, else its file name), and says which
figure types it skipped because no file has their data:

  msd             /results/msd/NAME/{lag_s, msd}: log-log, lags up to a tenth of the run, one
                  line style a variable, T and T^2 guides through a stated point
  theta           /observables/theta_c and theta_s against time; Theta_s at the centre of its
                  window (stored at its end: /results/definitions/slow_components holds tau)
  probe_theta     /observables/probe_theta against theta_c (samples matched by step), with
                  C(Theta_c, theta) from /results/covariance
  spectrum        /results/spectrum/NAME/{frequency_hz, power}: log-log, in the file's unit
  displacements   /results/displacements/NAME/{u, density}: Theta_c's and theta_i's, one
                  colour a lag, against a Gaussian, within 6 standard deviations
  energy_budget   /observables/energy_budget: one panel a run, columns named by the value
                  dataset's (or the group's) `columns` attribute

Uses Debian's python3-h5py and python3-matplotlib (Agg backend: no display needed).
"""
import argparse
import math
import os
import sys
import tomllib

import h5py
import matplotlib
import matplotlib.lines

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

COLUMN_IN = 3.4
plt.rcParams.update({"font.size": 8, "axes.labelsize": 8, "legend.fontsize": 6.5, "xtick.labelsize": 7,
                     "ytick.labelsize": 7, "lines.linewidth": 1.0, "savefig.dpi": 300, "legend.frameon": False})
MSD_STYLES = {"theta": ("-", r"probe $\theta$"), "theta_c": ("--", r"$\Theta_c$"), "theta_s": (":", r"$\Theta_s$"),
              "theta_i": ("-.", r"$\theta_i$ (grains)")}


def text(value):
    """An HDF5 string attribute (fixed-length strings arrive as bytes) as str."""
    if isinstance(value, (bytes, np.bytes_)):
        return value.decode("utf-8", "replace")
    return str(value)


def run_label(f, path):
    try:
        scene = tomllib.loads(text(f["parameters"].attrs["scene_toml"]))
        return str(scene["scene"]["name"])
    except (KeyError, tomllib.TOMLDecodeError, TypeError):
        return os.path.basename(path)


def duration_s(f):
    """the run's length; infinite when the file does not say (absent, or 0)"""
    try:
        d = float(f["parameters"].attrs["duration_s"])
    except (KeyError, TypeError, ValueError):
        return math.inf
    return d if d > 0 else math.inf


def series(f, name):
    """(step, time, value) of /observables/NAME, or None."""
    g = f.get(f"observables/{name}")
    if not isinstance(g, h5py.Group) or not all(k in g for k in ("step", "time", "value")):
        return None
    return g["step"][()], g["time"][()], g["value"][()]


def results(f, group, x, y):
    """{NAME: (x, y)} for /results/GROUP/NAME holding datasets x and y."""
    g = f.get(f"results/{group}")
    out = {}
    if isinstance(g, h5py.Group):
        for name, member in g.items():
            if isinstance(member, h5py.Group) and x in member and y in member:
                out[name] = (member[x][()], member[y][()])
    return out


def unit(f, path, default):
    try:
        return text(f[path].attrs["unit_si"])
    except KeyError:
        return default


def legend_above(fig, ax, ncol=2):
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 1.02), ncol=ncol, borderaxespad=0,
                  handlelength=2.2, columnspacing=1.0)


def legend_runs_and_styles(ax, runs, styles):
    """above the data: one entry a run (its colour), then one a variable (its line style)"""
    handles = [matplotlib.lines.Line2D([], [], color=colour, label=label) for label, _, colour in runs]
    handles += [matplotlib.lines.Line2D([], [], color="k", ls=style, label=tex) for style, tex in styles]
    ax.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, 1.02), ncol=min(4, len(handles)),
              borderaxespad=0, handlelength=2.2, columnspacing=1.0)


def plot_msd(runs, fig, ax):
    curves, used, styles = [], [], {}
    for label, f, colour in runs:
        for name, (lag, msd) in sorted(results(f, "msd", "lag_s", "msd").items()):
            if name not in MSD_STYLES:
                continue
            ok = (lag > 0) & (msd > 0) & (lag <= 0.1 * duration_s(f))
            if ok.sum() < 2:
                continue
            style, tex = MSD_STYLES[name]
            ax.loglog(lag[ok], msd[ok], style, color=colour)
            curves.append((lag[ok], msd[ok]))
            styles[name] = (style, tex)
            if (label, f, colour) not in used:
                used.append((label, f, colour))
    if not curves:
        return False
    # T and T^2 through the geometric mean of the curves at a lag they all reach
    lo, hi = max(c[0][0] for c in curves), min(c[0][-1] for c in curves)
    anchor = math.sqrt(lo * hi) if lo < hi else curves[0][0][len(curves[0][0]) // 2]
    y0 = math.exp(np.mean([np.interp(math.log(anchor), np.log(lag), np.log(m)) for lag, m in curves]))
    t = np.geomspace(anchor / 30, anchor * 30, 20)
    for power, style in ((1, (0, (4, 2))), (2, (0, (1, 2)))):
        ax.loglog(t, y0 * (t / anchor) ** power, color="k", ls=style, lw=0.7)
        ax.annotate(f"$T^{power}$" if power > 1 else "$T$", (t[-1], y0 * 30 ** power), fontsize=6, xytext=(2, 0),
                    textcoords="offset points", va="center")
    ax.text(0.98, 0.03, f"guides through ({anchor:.3g} s, {y0:.2g} rad$^2$)", transform=ax.transAxes, ha="right",
            fontsize=5.5, color="0.3")
    ax.set_xlabel("lag T (s), up to a tenth of the run")
    ax.set_ylabel("mean-squared displacement (rad$^2$)")
    legend_runs_and_styles(ax, used, [styles[k] for k in MSD_STYLES if k in styles])
    return True


def slow_tau_s(f):
    try:
        return float(f["results/definitions/slow_components"][0])
    except (KeyError, IndexError, TypeError):
        return 0.0


def plot_theta(runs, fig, ax):
    used = []
    for label, f, colour in runs:
        tau = slow_tau_s(f)
        for name, style, tex, shift in (("theta_c", "-", r"$\Theta_c$", 0.0),
                                        ("theta_s", "--", r"$\Theta_s$ (window centre)", -tau / 2)):
            s = series(f, name)
            if s is not None and s[2].ndim == 1 and len(s[2]):
                ax.plot(s[1] + shift, s[2], style, color=colour)
                if (label, f, colour) not in used:
                    used.append((label, f, colour))
    ax.set_xlabel("t (s)")
    ax.set_ylabel("collective angle (rad)")
    legend_runs_and_styles(ax, used, [("-", r"$\Theta_c$"), ("--", r"$\Theta_s$, at its window's centre")])
    return bool(used)


def plot_probe(runs, fig, ax):
    drawn = False
    for label, f, colour in runs:
        probe, theta_c = series(f, "probe_theta"), series(f, "theta_c")
        if probe is None or theta_c is None:
            continue
        _, i, j = np.intersect1d(probe[0], theta_c[0], return_indices=True)
        if len(i) == 0:
            continue
        c = f.get("results/covariance/C_thetac_theta")
        note = f", C = {float(np.ravel(c[()])[0]):.2f}" if c is not None else ""
        ax.plot(theta_c[2][j] - theta_c[2][j][0], probe[2][i] - probe[2][i][0], "-", lw=0.6, color=colour,
                label=f"{label}{note}")
        drawn = True
    ax.set_xlabel(r"$\Theta_c - \Theta_c(0)$ (rad)")
    ax.set_ylabel(r"probe $\theta - \theta(0)$ (rad)")
    legend_above(fig, ax, ncol=1)
    return drawn


def plot_spectrum(runs, fig, ax):
    used = []
    units = set()
    for label, f, colour in runs:
        for name, (freq, power) in sorted(results(f, "spectrum", "frequency_hz", "power").items()):
            ok = (freq > 0) & (power > 0)
            if ok.any():
                ax.loglog(freq[ok], power[ok], "-" if name == "omega_c" else "--", color=colour)
                units.add(unit(f, f"results/spectrum/{name}/power", "rad2 s-1"))
                if (label, f, colour) not in used:
                    used.append((label, f, colour))
    ax.set_xlabel("f (Hz)")
    u = units.pop() if len(units) == 1 else "rad2 s-1"
    ax.set_ylabel("S(f) (" + u.replace("rad2", "rad$^2$").replace("s-1", "s$^{-1}$") + ")")
    legend_runs_and_styles(ax, used, [("-", r"$\Omega_c$"), ("--", r"$\Omega_s$")])
    return bool(used)


def plot_displacements(runs, out):
    """one row of two panels (Theta_c, theta_i) a run"""
    have = [(label, f, results(f, "displacements", "u", "density")) for label, f, _ in runs]
    have = [h for h in have if h[2]]
    if not have:
        return False
    fig, axes = plt.subplots(len(have), 2, figsize=(COLUMN_IN, 2.0 * len(have) + 0.4), sharey=True, squeeze=False)
    u = np.linspace(-5, 5, 200)
    for row, (label, f, curves) in zip(axes, have):
        for ax, var, tex in zip(row, ("theta_c", "theta_i"), (r"$\Theta_c$", r"$\theta_i$")):
            names = sorted([k for k in curves if k.startswith(var + "_lag")], key=lambda k: int(k.split("lag")[1]))
            for k, name in enumerate(names):
                x, density = curves[name]
                ok = (density > 0) & (np.abs(x) <= 6)
                moments = f[f"results/displacements/{name}/moments"][()] if "moments" in f[f"results/displacements/{name}"] else None
                lag = f"T = {moments[1]:.3g} s" if moments is not None and len(moments) > 1 else name
                ax.plot(x[ok], density[ok], ".", ms=1.5, color=plt.cm.cividis(k / max(1, len(names) - 1)), label=lag)
            ax.plot(u, np.exp(-u * u / 2) / math.sqrt(2 * math.pi), "k-", lw=0.7, label="Gaussian")
            ax.set_yscale("log")
            ax.set_ylim(1e-5, 1)
            ax.set_xlim(-6, 6)
            ax.set_title(f"{label}: {tex}", fontsize=7)
            ax.set_xlabel(r"$(\Delta - \langle\Delta\rangle) / \sigma$")
        row[0].set_ylabel("probability density")
    handles, labels = max((ax.get_legend_handles_labels() for ax in axes[0]), key=lambda hl: len(hl[0]))
    fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 0.98), ncol=5, fontsize=5.5, handletextpad=0.2)
    fig.tight_layout()
    save(fig, out)
    return True


def energy_columns(f, width):
    for obj in (f["observables/energy_budget/value"], f["observables/energy_budget"]):
        if "columns" in obj.attrs:
            names = [text(c) for c in np.atleast_1d(obj.attrs["columns"])]
            if len(names) == width:
                return names
    return [f"column {c}" for c in range(width)]


def energy_figure(runs, out):
    have = [(label, f, series(f, "energy_budget")) for label, f, _ in runs]
    have = [(label, f, s) for label, f, s in have if s is not None and len(s[2])]
    if not have:
        return False
    fig, axes = plt.subplots(len(have), 1, figsize=(COLUMN_IN, 2.2 * len(have) + 0.5), squeeze=False)
    for ax, (label, f, (_, time, value)) in zip(axes[:, 0], have):
        value = value.reshape(len(value), -1)
        names = energy_columns(f, value.shape[1])
        for c, name in enumerate(names):
            ax.plot(time, value[:, c], color=plt.cm.tab10(c), label=name.replace("_", " "))
        ax.set_title(label, fontsize=7)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("energy (J)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 0.98), ncol=3)
    fig.tight_layout()
    save(fig, out)
    return True


def save(fig, png):
    fig.savefig(png, bbox_inches="tight")
    fig.savefig(os.path.splitext(png)[0] + ".pdf", bbox_inches="tight")
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("files", nargs="+", metavar="RUN.h5")
    parser.add_argument("--out", required=True, metavar="DIR")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    files = []
    try:
        for path in args.files:
            try:
                files.append((path, h5py.File(path, "r", locking=False)))
            except OSError as e:
                sys.exit(f"plot.py: {path}: cannot open: {e}")
        labels = [run_label(f, path) for path, f in files]
        # two runs of one scene: tell them apart by file name
        names = [os.path.basename(path) for path, _ in files]
        names = [os.path.basename(os.path.dirname(os.path.abspath(path))) if names.count(n) > 1 else n
                 for n, (path, _) in zip(names, files)]  # run.h5 of sweep points: the point's name
        labels = [name if labels.count(label) > 1 else label for label, name in zip(labels, names)]
        if len(labels) > 1:  # sweep points' names: keep the key=value parts that differ
            parts = [label.split(",") for label in labels]
            common = set.intersection(*(set(p) for p in parts))
            labels = [",".join(x for x in p if x not in common) or label for p, label in zip(parts, labels)]
        colours = [plt.cm.viridis(k / max(1, len(files) - 1) * 0.9) for k in range(len(files))]
        runs = [(label, f, colour) for label, (_, f), colour in zip(labels, files, colours)]
        figures = [
            ("msd.png", plot_msd, "/results/msd/NAME/{lag_s,msd}"),
            ("theta.png", plot_theta, "/observables/theta_c or theta_s"),
            ("probe_theta.png", plot_probe, "/observables/probe_theta with theta_c"),
            ("spectrum.png", plot_spectrum, "/results/spectrum/NAME/{frequency_hz,power}"),
        ]
        for name, draw, needs in figures:
            fig, ax = plt.subplots(figsize=(COLUMN_IN, 2.6))
            path = os.path.join(args.out, name)
            if draw(runs, fig, ax):
                save(fig, path)
                print(f"plot.py: wrote {path}")
            else:
                plt.close(fig)
                print(f"plot.py: skipped {name}: no file has {needs}")
        for name, draw, needs in (("displacements.png", plot_displacements, "/results/displacements/NAME/{u,density}"),
                                  ("energy_budget.png", energy_figure, "/observables/energy_budget")):
            path = os.path.join(args.out, name)
            if draw(runs, path):
                print(f"plot.py: wrote {path}")
            else:
                print(f"plot.py: skipped {name}: no file has {needs}")
    finally:
        for _, f in files:
            f.close()


if __name__ == "__main__":
    main()
