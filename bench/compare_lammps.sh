#!/usr/bin/env bash
# vibrodem next to LAMMPS on the same machine, one after the other, same scene:
#   bench/compare_lammps.sh [N] [GAMMA] [LAMMPS_STEPS]
# LAMMPS: ../shared/lammps/run_bench.sh (Debian lammps, fill + 1 s vibration, then timed
# steps); vibrodem: build/bench/bench_engine end-to-end (fill + 0.3 s vibration, then timed
# steps). Prints both grain-steps/s and their ratio. Needs `apt-get install lammps`.
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-2600}; G=${2:-39.8}; STEPS=${3:-20000}
LAMMPS_DIR=${LAMMPS_DIR:-../shared/lammps}
command -v lmp >/dev/null || { echo "compare_lammps: lmp not found (apt-get install lammps)"; exit 2; }
G10=$(/usr/bin/python3 -c "print(round($G*10))")
lammps=$("$LAMMPS_DIR/run_bench.sh" "$N" "$G" "$STEPS" serial | awk '/particle-steps\/s:/{print $2}')
vibro=$(build/bench/bench_engine --benchmark_filter="BM_EndToEnd/$N/$G10/1/" --benchmark_format=json 2>/dev/null |
        /usr/bin/python3 -c "import json,sys; print(json.load(sys.stdin)['benchmarks'][0]['grain_steps_per_s'])")
/usr/bin/python3 - "$N" "$G" "$lammps" "$vibro" <<'PY'
import sys, platform
n, g, l, v = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
cpu = next((x.split(':',1)[1].strip() for x in open('/proc/cpuinfo') if x.startswith('model name')), platform.processor())
print(f"machine: {cpu}, N = {n}, Gamma = {g}, one core each")
print(f"LAMMPS   grain-steps/s: {l:.4g}")
print(f"vibrodem grain-steps/s: {v:.4g}")
print(f"ratio vibrodem / LAMMPS: {v/l:.2f}")
PY
