#!/usr/bin/python3
"""Writes the /state of a vibrodem file (fill or run output) as a LAMMPS data file for
atom_style sphere: grains by id with diameter, density, position, velocity and spin, in the
box of the LAMMPS reference deck (in.container). The state must be at a whole vibration period
(the container then sits at its rest position, as LAMMPS's clock starts it).
Usage: state_to_lammps.py STATE.h5 OUT.data"""
import math
import sys

import h5py

with h5py.File(sys.argv[1], "r") as f:
    s = f["state"]
    pos, vel, spin = s["position_m"][()], s["velocity_m_s"][()], s["spin_rad_s"][()]
    radius, mass, ids = s["radius_m"][()], s["mass_kg"][()], s["id"][()]
n = len(ids)
with open(sys.argv[2], "w") as out:
    out.write(f"vibrodem state {sys.argv[1]}\n\n{n} atoms\n1 atom types\n\n")
    out.write("-0.05 0.05 xlo xhi\n-0.05 0.05 ylo yhi\n-0.004 0.052 zlo zhi\n\nAtoms # sphere\n\n")
    for k in range(n):
        d = 2 * radius[k]
        rho = mass[k] / (math.pi / 6 * d ** 3)
        out.write(f"{ids[k] + 1} 1 {d:.17g} {rho:.17g} {pos[k][0]:.17g} {pos[k][1]:.17g} {pos[k][2]:.17g}\n")
    out.write("\nVelocities\n\n")
    for k in range(n):
        out.write(f"{ids[k] + 1} {vel[k][0]:.17g} {vel[k][1]:.17g} {vel[k][2]:.17g} "
                  f"{spin[k][0]:.17g} {spin[k][1]:.17g} {spin[k][2]:.17g}\n")
