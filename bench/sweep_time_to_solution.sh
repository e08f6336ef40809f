#!/usr/bin/env bash
# A sweep's throughput, vibrodem against LAMMPS, on this machine:
#   bench/sweep_time_to_solution.sh GAMMA [N ...]
# For each N, vibrodem fills the blade-free paper scene and vibrates it 0.5 s; from that state
#   - LAMMPS (bench/in.container_from_state, the paper's scheme and step) runs as a sweep
#     would: two one-core runs side by side, and one run on two MPI ranks;
#   - vibrodem runs as `vibrodem sweep` does by default: two one-thread runs side by side, at
#     the step sweeps/paper-grid.toml gives that N and Gamma (README: choosing the time step).
# Each prints the machine's simulated seconds per wall second (both runs together), so that
# a grid's time to solution is the sum over its points of duration / that rate. Needs `lmp`
# (Debian lammps), mpirun, and an otherwise idle machine.
set -euo pipefail
cd "$(dirname "$0")/.."
G=${1:?GAMMA}; shift
NS=("$@"); [ ${#NS[@]} -gt 0 ] || NS=(300 700 1300 1600 2000 2600)
command -v lmp >/dev/null || { echo "sweep_time_to_solution: lmp not found (apt-get install lammps)"; exit 2; }
WORK=${WORK:-/tmp/vibrodem-sweep-tts}; mkdir -p "$WORK"
STEPS=20000   # LAMMPS steps at dt = 1.35e-5 s: 0.27 s of vibration
DT=1.35e-5
# the grid's step factor k at (N, Gamma): sweeps/paper-grid.toml's [[when]] rules
k_of() {
  local n=$1
  if [ "$n" -le 1300 ]; then echo 3
  elif [ "$n" = 1600 ]; then [ "$G" = 19.5 ] && echo 2 || echo 3
  elif [ "$n" = 2000 ]; then [ "$G" = 19.5 ] && echo 1 || echo 2
  else echo 1; fi
}
echo "| N | Gamma | LAMMPS 2 x 1 core: sim. s / wall s | LAMMPS 2 MPI ranks | vibrodem k | vibrodem 2 x 1 thread | ratio to LAMMPS's faster |"
echo "|---|---|---|---|---|---|---|"
for N in "${NS[@]}"; do
  SCENE=scenes/paper/blade-free_N${N}_G${G}.toml
  D="$WORK/N${N}_G${G}"; mkdir -p "$D"
  build/vibrodem run "$SCENE" --duration-s 0.5 --out "$D/bed.h5" --threads 1 > "$D/prepare.log"
  K=$(k_of "$N")
  /usr/bin/python3 - "$SCENE" "$D/bed.h5" "$D" "$K" <<'PY'
import re, sys
scene, bed, d, k = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
text = open(scene).read()
text = re.sub(r"^count = .*$", f'initial_state = "{bed}"', text, count=1, flags=re.M)
if k > 1:
    text = re.sub(r"^dt_s = .*$", f'dt_s = {k * 1.35e-5!r}\ncollision = "resolved"', text, count=1, flags=re.M)
    text = re.sub(r"^skin_m = .*$", f"skin_m = {k * 0.5e-3!r}", text, count=1, flags=re.M)
text += '\n[checkpoint]\nevery_s = 0\n'
open(f"{d}/from_state.toml", "w").write(text)
PY
  /usr/bin/python3 bench/state_to_lammps.py "$D/bed.h5" "$D/bed.data"
  lammps() {  # $1: log name, then the launcher
    local log="$D/$1.log"; shift
    OMP_NUM_THREADS=1 "$@" lmp -in "$PWD/bench/in.container_from_state" -var data "$D/bed.data" -var G "$G" \
      -var steps "$STEPS" -log "$log" -screen none
  }
  lammps lmp_a env & pa=$!; lammps lmp_b env & pb=$!; wait $pa $pb
  lammps lmp_mpi mpirun --allow-run-as-root --oversubscribe -np 2
  loop() { awk '/^Loop time of/{print $4}' "$D/$1.log" | tail -1; }
  DUR=$(/usr/bin/python3 -c "print(2 * $STEPS * $DT)")   # vibrodem: twice LAMMPS's simulated time
  for r in a b; do
    build/vibrodem run "$D/from_state.toml" --duration-s "$DUR" --threads 1 --out "$D/vd_$r.h5" > "$D/vd_$r.log" &
  done
  wait
  /usr/bin/python3 - "$N" "$G" "$K" "$STEPS" "$DT" "$DUR" "$(loop lmp_a)" "$(loop lmp_b)" "$(loop lmp_mpi)" "$D" <<'PY'
import sys, h5py
n, g, k, steps, dt, dur = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), float(sys.argv[5]), float(sys.argv[6])
la, lb, lm = map(float, sys.argv[7:10])
d = sys.argv[10]
lammps_pair = steps * dt / la + steps * dt / lb   # two runs side by side: simulated s per wall s
lammps_mpi = steps * dt / lm
vd = sum(dur / h5py.File(f"{d}/vd_{r}.h5")["run"].attrs["loop_wall_s"] for r in "ab")
best = max(lammps_pair, lammps_mpi)
print(f"| {n} | {g} | {lammps_pair:.4g} | {lammps_mpi:.4g} | {k} | {vd:.4g} | {vd / best:.2f} |")
PY
done
