#!/usr/bin/env bash
# vibrodem next to LAMMPS on the same machine, one after the other, same scene:
#   bench/compare_lammps.sh [N] [GAMMA] [LAMMPS_STEPS]
# LAMMPS: the reference deck's run_bench.sh in $LAMMPS_DIR (Debian lammps: fill + 1 s of vibration, then timed
# steps), on one core and on two MPI ranks; vibrodem: build/bench/bench_engine end-to-end
# (fill + 0.3 s of vibration, then timed steps) on 1 and 2 threads. Prints grain-steps/s and
# the ratios. Needs `apt-get install lammps` and an otherwise idle machine.
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-2600}; G=${2:-39.8}; STEPS=${3:-20000}
LAMMPS_DIR=${LAMMPS_DIR:?set LAMMPS_DIR to the directory of the LAMMPS reference deck (run_bench.sh)}
command -v lmp >/dev/null || { echo "compare_lammps: lmp not found (apt-get install lammps)"; exit 2; }
G10=$(/usr/bin/python3 -c "print(round($G*10))")
lammps1=$("$LAMMPS_DIR/run_bench.sh" "$N" "$G" "$STEPS" serial | awk '/particle-steps\/s:/{print $2}')
lammps2=$("$LAMMPS_DIR/run_bench.sh" "$N" "$G" "$STEPS" mpi2 | awk '/particle-steps\/s:/{print $2}')
vibro() {
  build/bench/bench_engine --benchmark_filter="BM_EndToEnd/$N/$G10/$1/0/1/" --benchmark_format=json 2>/dev/null |
    /usr/bin/python3 -c "import json,sys; print(json.load(sys.stdin)['benchmarks'][0]['grain_steps_per_s'])"
}
vibro1=$(vibro 1); vibro2=$(vibro 2)
/usr/bin/python3 - "$N" "$G" "$lammps1" "$lammps2" "$vibro1" "$vibro2" <<'PY'
import sys
n, g = sys.argv[1], sys.argv[2]
l1, l2, v1, v2 = map(float, sys.argv[3:7])
cpu = next((x.split(':', 1)[1].strip() for x in open('/proc/cpuinfo') if x.startswith('model name')), '?')
print(f"machine: {cpu}; N = {n}, Gamma = {g}")
print(f"| | 1 core | 2 cores |")
print(f"|---|---|---|")
print(f"| LAMMPS grain-steps/s | {l1:.3g} | {l2:.3g} (MPI) |")
print(f"| vibrodem grain-steps/s | {v1:.3g} | {v2:.3g} (OpenMP) |")
print(f"| ratio | {v1/l1:.2f} | {v2/l2:.2f} |")
print(f"paper run (6.9e11 grain-steps at N = 2600): LAMMPS {6.9e11/l2/3600:.1f} h on 2 cores, vibrodem {6.9e11/v2/3600:.2f} h at the same dt")
PY
