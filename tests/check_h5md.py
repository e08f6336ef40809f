#!/usr/bin/python3
"""The H5MD writer's output as Python readers see it.

    check_h5md.py WRITE_SAMPLE_H5MD PLOT_PY WORKDIR

Runs write_sample_h5md, then (a) walks the file with h5py, reading every dataset and checking
shapes and the H5MD attributes, (b) opens the snapshots with MDAnalysis's H5MD reader and
compares positions, (c) parses the XDMF companion and checks every dataset it names exists
with the dimensions it claims and each frame's view is that frame, (d) runs tools/plot.py on the file (twice, as two runs) and on
a file with nothing to plot.
"""
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np

N, SNAPSHOTS, SAMPLES = 50, 5, 2000


def fail(msg):
    sys.exit(f"check_h5md: {msg}")


def expected_positions(k):
    i = np.arange(N, dtype=float)
    return np.stack([0.01 * np.cos(i + 0.1 * k), 0.01 * np.sin(i + 0.1 * k), 0.001 * i + 0.0001 * k], axis=1)


def check_h5py(path):
    datasets = {}
    units = []

    def visit(name, obj):
        if "unit" in obj.attrs:
            units.append(name)
        if isinstance(obj, h5py.Dataset):
            datasets[name] = obj[()]  # reads it whole: every dataset must be readable

    with h5py.File(path, "r") as f:
        f.visititems(visit)
        if list(f["h5md"].attrs["version"]) != [1, 1]:
            fail(f"h5md version {f['h5md'].attrs['version']}")
        for group, attrs in (("h5md/author", ["name"]), ("h5md/creator", ["name", "version"]),
                             ("parameters", ["scene_file", "scene_toml", "engine_version"])):
            for a in attrs:
                if a not in f[group].attrs:
                    fail(f"/{group} lacks attribute {a}")
        box = f["particles/grains/box"]
        if box.attrs["dimension"] != 3 or [b.decode() for b in box.attrs["boundary"]] != ["none"] * 3:
            fail(f"box attributes {dict(box.attrs)}")
        if "unit_si" not in f["particles/grains/position/value"].attrs:
            fail("position/value has no unit_si")
    if units:
        fail(f"`unit` attributes (MDAnalysis rejects unknown ones): {units}")
    shapes = {name: d.shape for name, d in datasets.items()}
    want = {}
    for e in ("position", "velocity", "spin"):
        want[f"particles/grains/{e}/value"] = (SNAPSHOTS, N, 3)
        want[f"particles/grains/{e}/step"] = (SNAPSHOTS,)
        want[f"particles/grains/{e}/time"] = (SNAPSHOTS,)
    for e in ("radius", "mass", "material"):
        want[f"particles/grains/{e}"] = (N,)
    for s in ("theta_c", "theta_s", "probe_theta"):
        want[f"observables/{s}/value"] = (SAMPLES,)
    want["observables/energy_budget/value"] = (SAMPLES, 4)
    for s in ("theta_c", "theta_s", "probe_theta", "energy_budget"):
        want[f"observables/{s}/step"] = (SAMPLES,)
        want[f"observables/{s}/time"] = (SAMPLES,)
    want["results/msd/theta_c/lag_s"] = (40,)
    want["results/spectrum/omega_c/power"] = (40,)
    for name, shape in want.items():
        if shapes.get(name) != shape:
            fail(f"{name}: shape {shapes.get(name)}, expected {shape}")
    for k in range(SNAPSHOTS):
        # libm and numpy may round cos and sin differently in the last bit
        if not np.allclose(datasets["particles/grains/position/value"][k], expected_positions(k), rtol=1e-14, atol=1e-17):
            fail(f"h5py: snapshot {k} positions differ")
    if datasets["particles/grains/position/step"].dtype != np.int64:
        fail("step is not int64")
    print(f"check_h5md: h5py read {len(datasets)} datasets, shapes as expected")


def check_mdanalysis(path):
    import warnings

    warnings.simplefilter("ignore", DeprecationWarning)
    import MDAnalysis as mda

    u = mda.Universe.empty(N, trajectory=True)
    u.load_new(path, format="H5MD", convert_units=False)
    if len(u.trajectory) != SNAPSHOTS:
        fail(f"MDAnalysis: {len(u.trajectory)} frames, expected {SNAPSHOTS}")
    with h5py.File(path, "r") as f:
        times = f["particles/grains/position/time"][()]
    for k, ts in enumerate(u.trajectory):
        # MDAnalysis holds coordinates in float32
        if not np.allclose(ts.positions, expected_positions(k), rtol=1e-6, atol=1e-9):
            fail(f"MDAnalysis: frame {k} positions differ")
        if ts.velocities is None or ts.velocities.shape != (N, 3):
            fail(f"MDAnalysis: frame {k} has no velocities")
        if not np.isclose(ts.time, times[k]):
            fail(f"MDAnalysis: frame {k} time {ts.time}, expected {times[k]}")
    print(f"check_h5md: MDAnalysis read {len(u.trajectory)} frames of {N} grains")


def dims(item):
    return tuple(int(d) for d in item.get("Dimensions").split())


def check_hdf_item(item, xdmf_dir, f_cache):
    file_name, dataset = item.text.strip().split(":", 1)
    h5_path = os.path.join(xdmf_dir, file_name)
    if h5_path not in f_cache:
        f_cache[h5_path] = h5py.File(h5_path, "r")
    f = f_cache[h5_path]
    if dataset not in f:
        fail(f"XDMF names {dataset}, absent from {h5_path}")
    if f[dataset].shape != dims(item):
        fail(f"XDMF: {dataset} has shape {f[dataset].shape}, XDMF says {dims(item)}")
    return f[dataset].shape


def check_xdmf(xdmf_path):
    root = ET.parse(xdmf_path).getroot()  # well-formed, or this raises
    xdmf_dir = os.path.dirname(os.path.abspath(xdmf_path))
    cache = {}
    try:
        collection = root.find("Domain/Grid")
        if collection.get("CollectionType") != "Temporal":
            fail("XDMF: the outer grid is not a temporal collection")
        grids = collection.findall("Grid")
        if len(grids) != SNAPSHOTS:
            fail(f"XDMF: {len(grids)} grids, expected {SNAPSHOTS}")
        for k, grid in enumerate(grids):
            topo = grid.find("Topology")
            if topo.get("TopologyType") != "Polyvertex" or int(topo.get("NumberOfElements")) != N:
                fail(f"XDMF grid {k}: topology {topo.attrib}")
            if grid.find("Geometry").get("GeometryType") != "XYZ":
                fail(f"XDMF grid {k}: geometry is not XYZ")
            names = {a.get("Name") for a in grid.findall("Attribute")}
            if names != {"radius_m", "velocity_m_s"}:
                fail(f"XDMF grid {k}: attributes {names}")
            for item in grid.iter("DataItem"):
                if item.get("ItemType") not in (None, "Uniform"):
                    fail(f"XDMF grid {k}: a {item.get('ItemType')} item (ParaView 5.11's XDMF 3 reader reads them as empty)")
                check_hdf_item(item, xdmf_dir, cache)
            # each frame's view is that frame of the H5MD datasets
            f = next(iter(cache.values()))
            for what in ("position", "velocity"):
                if not np.array_equal(f[f"xdmf/frame_{k}/{what}"][()], f[f"particles/grains/{what}/value"][k]):
                    fail(f"XDMF grid {k}: /xdmf/frame_{k}/{what} is not frame {k} of {what}")
    finally:
        for f in cache.values():
            f.close()
    print(f"check_h5md: XDMF well-formed, {SNAPSHOTS} grids naming existing datasets, each its frame")


def check_plot(plot_py, path, work):
    second = os.path.join(work, "second_run.h5")
    with open(path, "rb") as src, open(second, "wb") as dst:
        dst.write(src.read())
    out = os.path.join(work, "plots")
    subprocess.run([sys.executable, plot_py, path, second, "--out", out], check=True)
    for png in ("msd.png", "theta.png", "probe_theta.png", "spectrum.png", "displacements.png", "energy_budget.png"):
        p = os.path.join(out, png)
        with open(p, "rb") as f:
            if f.read(8) != b"\x89PNG\r\n\x1a\n":
                fail(f"{p} is not a PNG")
    # a file with none of the conventional names: every figure skipped, no error
    empty = os.path.join(work, "empty.h5")
    with h5py.File(empty, "w") as f:
        f.create_group("h5md")
    empty_out = os.path.join(work, "plots_empty")
    run = subprocess.run([sys.executable, plot_py, empty, "--out", empty_out], check=True,
                         capture_output=True, text=True)
    if os.listdir(empty_out) or run.stdout.count("skipped") != 6:
        fail(f"plot.py on an empty file: {os.listdir(empty_out)}, {run.stdout}")
    print("check_h5md: plot.py wrote 6 PNGs, and skipped all 6 on an empty file")


def main():
    writer, plot_py, work = sys.argv[1:4]
    os.makedirs(work, exist_ok=True)
    path, xdmf = os.path.join(work, "sample.h5"), os.path.join(work, "sample.xdmf")
    subprocess.run([writer, path, xdmf], check=True)
    check_h5py(path)
    check_mdanalysis(path)
    check_xdmf(xdmf)
    check_plot(plot_py, path, work)


if __name__ == "__main__":
    main()
