"""An XDMF companion as ParaView reads it, with the reader ParaView picks for the file.

    pvpython check_paraview.py FILE.xdmf FILE.h5 FRAMES

Checks the reader's time steps against the H5MD file's snapshot times (or the /state time of
a `fill` output), then, at the middle time step, the point count, every position, radius_m and
velocity_m_s against the HDF5 file as h5py reads it.
"""
import sys

import h5py
import numpy as np
from paraview import servermanager
from paraview.simple import OpenDataFile, UpdatePipeline
from vtkmodules.util.numpy_support import vtk_to_numpy

xdmf, h5, frames = sys.argv[1], sys.argv[2], int(sys.argv[3])


def fail(what):
    print(f"FAIL {xdmf}: {what}")
    sys.exit(1)


with h5py.File(h5, "r") as f:
    if "particles/grains/position/value" in f:
        times = f["particles/grains/position/time"][()]
        k = len(times) // 2
        position = f["particles/grains/position/value"][k]
        velocity = f["particles/grains/velocity/value"][k]
        radius = f["particles/grains/radius"][()]
    else:
        times = np.array([f["state"].attrs["time_s"]])
        k = 0
        position = f["state/position_m"][()]
        velocity = f["state/velocity_m_s"][()]
        radius = f["state/radius_m"][()]
if len(times) != frames:
    fail(f"{len(times)} frames in {h5}, expected {frames}")

reader = OpenDataFile(xdmf)
name = reader.GetXMLName()
if name not in ("Xdmf3ReaderS", "Xdmf3ReaderT"):
    fail(f"ParaView picked {name}, not its default XDMF 3 reader")
steps = list(reader.TimestepValues) if frames > 1 else [float(times[0])]
if frames > 1 and not np.allclose(steps, times, rtol=1e-12, atol=0):
    fail(f"time steps {steps}, the file's {list(times)}")
UpdatePipeline(time=float(times[k]), proxy=reader)
data = servermanager.Fetch(reader)
if data.IsA("vtkCompositeDataSet"):
    it = data.NewIterator()
    it.InitTraversal()
    data = it.GetCurrentDataObject()
n = data.GetNumberOfPoints()
if n != len(radius):
    fail(f"{n} points at t = {times[k]} s, the file has {len(radius)} grains")
points = vtk_to_numpy(data.GetPoints().GetData())
arrays = {data.GetPointData().GetArrayName(i): vtk_to_numpy(data.GetPointData().GetArray(i))
          for i in range(data.GetPointData().GetNumberOfArrays())}
if set(arrays) != {"radius_m", "velocity_m_s"}:
    fail(f"point arrays {sorted(arrays)}")
for what, got, want in (("positions", points, position), ("radius_m", arrays["radius_m"], radius),
                        ("velocity_m_s", arrays["velocity_m_s"], velocity)):
    if got.shape != want.shape or not np.array_equal(got, want):
        fail(f"{what} at t = {times[k]} s differ from the file's (shapes {got.shape}, {want.shape})")
print(f"check_paraview: {name} read {xdmf}: {len(steps)} time steps, {n} grains at t = {times[k]:g} s, "
      f"positions, radius_m and velocity_m_s equal to the file's")
