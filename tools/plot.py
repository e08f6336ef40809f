#!/usr/bin/python3
"""Plots the paper's figure types from vibrodem H5MD output files.

    /usr/bin/python3 tools/plot.py RUN.h5 [RUN2.h5 ...] --out DIR

Writes into DIR one PNG per figure type that at least one file has data for, overlaying the
runs (each labelled by the [scene] name in /parameters' scene_toml, else its file name), and
says which figure types it skipped because no file has their data. The names it reads are a
convention shared with the runner (README.md, "Output (H5MD)"):

  msd.png            /results/msd/NAME/{lag_s, msd}: log-log, with T and T^2 guide lines
  theta.png          /observables/theta_c and /observables/theta_s: {time, value} against time
  probe_theta.png    /observables/probe_theta against /observables/theta_c (samples matched
                     by step)
  spectrum.png       /results/spectrum/NAME/{frequency_hz, power}: log-log
  displacements.png  /results/displacements/NAME/{u, density}: log y
  energy_budget.png  /observables/energy_budget: value (M x k) against time, one panel per
                     run, columns named by the value dataset's (or the group's) `columns`
                     attribute

Uses Debian's python3-h5py and python3-matplotlib (Agg backend: no display needed).
"""
import argparse
import os
import sys
import tomllib

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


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


def plot_msd(runs, ax):
    drawn = False
    anchor = None
    for label, f in runs:
        for name, (lag, msd) in sorted(results(f, "msd", "lag_s", "msd").items()):
            ok = (lag > 0) & (msd > 0)
            if not ok.any():
                continue
            ax.loglog(lag[ok], msd[ok], marker=".", label=f"{label}: {name}")
            if anchor is None:
                anchor = (lag[ok], msd[ok])
            drawn = True
    if not drawn:
        return False
    lag, msd = anchor
    t = np.geomspace(lag.min(), lag.max(), 50)
    for power, style in ((1, "--"), (2, ":")):
        ax.loglog(t, msd[0] * (t / lag[0]) ** power, "k" + style, lw=0.8, label=f"$\\propto T^{power}$")
    ax.set_xlabel("lag T (s)")
    ax.set_ylabel("mean-squared displacement (rad$^2$)")
    return True


def plot_theta(runs, ax):
    drawn = False
    for label, f in runs:
        for name, tex in (("theta_c", r"$\Theta_c$"), ("theta_s", r"$\Theta_s$")):
            s = series(f, name)
            if s is not None and s[2].ndim == 1 and len(s[2]):
                ax.plot(s[1], s[2], label=f"{label}: {tex}")
                drawn = True
    ax.set_xlabel("t (s)")
    ax.set_ylabel("angle (rad)")
    return drawn


def plot_probe(runs, ax):
    drawn = False
    for label, f in runs:
        probe, theta_c = series(f, "probe_theta"), series(f, "theta_c")
        if probe is None or theta_c is None:
            continue
        _, i, j = np.intersect1d(probe[0], theta_c[0], return_indices=True)
        if len(i) == 0:
            continue
        ax.plot(theta_c[2][j], probe[2][i], ".", ms=2, label=label)
        drawn = True
    ax.set_xlabel(r"$\Theta_c$ (rad)")
    ax.set_ylabel(r"probe $\theta$ (rad)")
    return drawn


def plot_spectrum(runs, ax):
    drawn = False
    for label, f in runs:
        for name, (freq, power) in sorted(results(f, "spectrum", "frequency_hz", "power").items()):
            ok = (freq > 0) & (power > 0)
            if ok.any():
                ax.loglog(freq[ok], power[ok], label=f"{label}: {name}")
                drawn = True
    ax.set_xlabel("f (Hz)")
    ax.set_ylabel("S(f)")
    return drawn


def plot_displacements(runs, ax):
    drawn = False
    for label, f in runs:
        for name, (u, density) in sorted(results(f, "displacements", "u", "density").items()):
            ok = density > 0
            if ok.any():
                ax.semilogy(u[ok], density[ok], marker=".", label=f"{label}: {name}")
                drawn = True
    ax.set_xlabel("displacement / std")
    ax.set_ylabel("probability density")
    return drawn


def energy_columns(f, width):
    for obj in (f["observables/energy_budget/value"], f["observables/energy_budget"]):
        if "columns" in obj.attrs:
            names = [text(c) for c in np.atleast_1d(obj.attrs["columns"])]
            if len(names) == width:
                return names
    return [f"column {c}" for c in range(width)]


def energy_figure(runs, out):
    have = [(label, f, series(f, "energy_budget")) for label, f in runs]
    have = [(label, f, s) for label, f, s in have if s is not None and len(s[2])]
    if not have:
        return False
    fig, axes = plt.subplots(len(have), 1, figsize=(7, 3.5 * len(have)), squeeze=False)
    for ax, (label, f, (_, time, value)) in zip(axes[:, 0], have):
        value = value.reshape(len(value), -1)
        for c, name in enumerate(energy_columns(f, value.shape[1])):
            ax.plot(time, value[:, c], label=name)
        ax.set_title(label)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("energy (J)")
        ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return True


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
                files.append((path, h5py.File(path, "r")))
            except OSError as e:
                sys.exit(f"plot.py: {path}: cannot open: {e}")
        runs = [(run_label(f, path), f) for path, f in files]
        labels = [label for label, _ in runs]
        # two runs of one scene: tell them apart by file name
        runs = [(f"{label} ({os.path.basename(path)})" if labels.count(label) > 1 else label, f)
                for (label, f), (path, _) in zip(runs, files)]
        figures = [
            ("msd.png", plot_msd, "/results/msd/NAME/{lag_s,msd}"),
            ("theta.png", plot_theta, "/observables/theta_c or theta_s"),
            ("probe_theta.png", plot_probe, "/observables/probe_theta with theta_c"),
            ("spectrum.png", plot_spectrum, "/results/spectrum/NAME/{frequency_hz,power}"),
            ("displacements.png", plot_displacements, "/results/displacements/NAME/{u,density}"),
        ]
        for name, draw, needs in figures:
            fig, ax = plt.subplots(figsize=(6, 4.5))
            if draw(runs, ax):
                ax.legend(fontsize="small")
                fig.tight_layout()
                fig.savefig(os.path.join(args.out, name), dpi=120)
                print(f"plot.py: wrote {os.path.join(args.out, name)}")
            else:
                print(f"plot.py: skipped {name}: no file has {needs}")
            plt.close(fig)
        out = os.path.join(args.out, "energy_budget.png")
        if energy_figure(runs, out):
            print(f"plot.py: wrote {out}")
        else:
            print("plot.py: skipped energy_budget.png: no file has /observables/energy_budget")
    finally:
        for _, f in files:
            f.close()


if __name__ == "__main__":
    main()
