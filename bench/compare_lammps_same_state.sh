#!/usr/bin/env bash
# vibrodem and LAMMPS from the same filled, fluidized bed, one after the other:
#   bench/compare_lammps_same_state.sh [N] [GAMMA] [STEPS]
# vibrodem fills the paper scene and vibrates it for 0.5 s (a whole number of periods); that
# state is run on by vibrodem (1 and 2 threads, observers off) and, converted by
# bench/state_to_lammps.py, by LAMMPS (bench/in.container_from_state: one core, two MPI
# ranks), STEPS steps each; and by vibrodem with the resolved scheme at 2 dt and 3 dt (their
# errors against Verlet's at dt: bench/results/speed_error_*.md; 2 dt is at it within the
# bed's noise) for the same simulated time, on the runner's pick of 1 or 2 threads
# (--threads 0: at N = 300 one thread is faster), against the faster LAMMPS run. Prints
# grain-steps/s and the ratios, and, from the one-core and one-thread runs, the bed's mean
# height and kinetic energy per grain over the STEPS (the same state, the same physics but
# for LAMMPS's apex disk: they must agree to within the bed's fluctuations). Needs `lmp`
# (Debian lammps), mpirun, and an otherwise idle machine.
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-2600}; G=${2:-39.8}; STEPS=${3:-20000}
command -v lmp >/dev/null || { echo "compare_lammps_same_state: lmp not found (apt-get install lammps)"; exit 2; }
WORK=${WORK:-/tmp/vibrodem-same-state}; mkdir -p "$WORK"
SCENE=scenes/paper/blade-free_N${N}_G${G}.toml
[ -f "$SCENE" ] || { echo "compare_lammps_same_state: no scene $SCENE"; exit 2; }
build/vibrodem run "$SCENE" --duration-s 0.5 --out "$WORK/bed.h5" > "$WORK/prepare.log"
# the same scene from that state, for STEPS steps, without observers
DURATION=$(/usr/bin/python3 -c "print($STEPS * 1.35e-5)")
/usr/bin/python3 - "$SCENE" "$WORK/bed.h5" "$WORK/from_state.toml" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
text = re.sub(r"^count = .*$", f'initial_state = "{sys.argv[2]}"', text, count=1, flags=re.M)
text += '\n[observers]\nrun = ["bed"]\nsample_every_steps = 100\nsnapshot_every_s = 0\n\n[checkpoint]\nevery_s = 0\n'
open(sys.argv[3], "w").write(text)
# the same at 2 dt and 3 dt with the resolved scheme, the skin scaled with the step as
# Scene::with_time_step does
skin = float(re.search(r"^skin_m = ([^\s#]+)", text, flags=re.M).group(1))
for factor in (2, 3):
    resolved = re.sub(r"^dt_s = .*$", f'dt_s = {factor * 1.35e-5!r}\ncollision = "resolved"', text, count=1, flags=re.M)
    resolved = re.sub(r"^skin_m = .*$", f"skin_m = {factor * skin!r}", resolved, count=1, flags=re.M)
    open(sys.argv[3].replace(".toml", f"_resolved{factor}.toml"), "w").write(resolved)
PY
vibro() {
  build/vibrodem run "$WORK/from_state.toml" --duration-s "$DURATION" --threads "$1" --out "$WORK/vibro$1.h5" > "$WORK/vibro$1.log"
  /usr/bin/python3 -c "import h5py; print(h5py.File('$WORK/vibro$1.h5')['run'].attrs['grain_steps_per_s'])"
}
/usr/bin/python3 bench/state_to_lammps.py "$WORK/bed.h5" "$WORK/bed.data"
lammps() {
  local log="$WORK/lammps_$1.log"
  local args=(-in "$PWD/bench/in.container_from_state" -var data "$WORK/bed.data" -var G "$G" -var steps "$STEPS" -log "$log" -screen none)
  if [ "$1" = 1 ]; then OMP_NUM_THREADS=1 lmp "${args[@]}"
  else OMP_NUM_THREADS=1 mpirun --allow-run-as-root --oversubscribe -np 2 lmp "${args[@]}"; fi
  awk '/^Loop time of/{print $12 * $9 / $4}' "$log" | tail -1
}
l1=$(lammps 1); l2=$(lammps 2); v1=$(vibro 1); v2=$(vibro 2)
resolved() {
  build/vibrodem run "$WORK/from_state_resolved$1.toml" --duration-s "$DURATION" --threads 0 --out "$WORK/vibro_r$1.h5" > "$WORK/vibro_r$1.log"
  /usr/bin/python3 -c "import h5py; print(h5py.File('$WORK/vibro_r$1.h5')['run'].attrs['grain_steps_per_s'])"
}
r2=$(resolved 2); r3=$(resolved 3)
lammps_means=$(awk '/^MEANS/{print $3, $5}' "$WORK/lammps_1.log" | tail -1)
vibro_means=$(/usr/bin/python3 -c "
import h5py
o = h5py.File('$WORK/vibro1.h5')['observables']
print(o['mean_height/value'][()].mean(), o['kinetic_energy/value'][()][:, 0].mean())")
/usr/bin/python3 - "$N" "$G" "$STEPS" "$l1" "$l2" "$v1" "$v2" $lammps_means $vibro_means "$r2" "$r3" <<'PY'
import sys
n, g, steps = sys.argv[1:4]
l1, l2, v1, v2, lh, lk, vh, vk, r2, r3 = map(float, sys.argv[4:14])
cpu = next((x.split(':', 1)[1].strip() for x in open('/proc/cpuinfo') if x.startswith('model name')), '?')
print(f"machine: {cpu}; N = {n}, Gamma = {g}; both from one vibrodem bed after 0.5 s of vibration, {steps} steps each")
print("| | 1 core | 2 cores |")
print("|---|---|---|")
print(f"| LAMMPS grain-steps/s | {l1:.3g} | {l2:.3g} (MPI) |")
print(f"| vibrodem grain-steps/s | {v1:.3g} | {v2:.3g} (OpenMP) |")
print(f"| ratio | {v1/l1:.2f} | {v2/l2:.2f} |")
for factor, r in ((2, r2), (3, r3)):
    print(f"| vibrodem resolved at {factor} dt, 1 or 2 threads (simulated time against LAMMPS's faster at dt) | | {r:.3g} ({factor * r / max(l1, l2):.2f}x) |")
print(f"bed over the run: mean height above the apex LAMMPS {lh*1e3:.3f} mm, vibrodem {vh*1e3:.3f} mm; "
      f"kinetic energy per grain (translational) LAMMPS {lk:.4g} J, vibrodem {vk:.4g} J")
PY
