#!/usr/bin/env bash
# The Slurm backend against the real scheduler: a one-node Slurm (slurm-wlm and munge, on
# loopback, in a temporary directory, as root) runs a three-point sweep end to end; one task
# is sent SIGTERM mid-run (scancel --signal=TERM), checkpoints, requeues itself and resumes;
# every point must end done, the resumed one with two runs in its log, and the summary must
# list them. Everything started is stopped and removed at the end.
#   tests/slurm/test_slurm_sweep.sh VIBRODEM
set -euo pipefail
VIBRODEM=$(readlink -f "$1")
for c in slurmctld slurmd sbatch squeue scancel munged; do
  command -v "$c" >/dev/null || { echo "test_slurm_sweep: $c not found (tools/setup.sh --slurm)"; exit 1; }
done
[ "$(id -u)" = 0 ] || { echo "test_slurm_sweep: needs root (the daemons run as root)"; exit 1; }

DIR=$(mktemp -d /tmp/vd-slurm.XXXXXX)
chmod 755 "$DIR"
cleanup() {
  set +e
  [ -n "${SLURM_CONF:-}" ] && scancel --quiet --user=root 2>/dev/null
  for p in slurmd slurmctld munged; do
    [ -f "$DIR/$p.pid" ] && kill "$(cat "$DIR/$p.pid")" 2>/dev/null
  done
  sleep 1
  rm -rf "$DIR"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; for f in "$DIR"/log/*.log; do echo "== $f"; tail -20 "$f"; done; exit 1; }

# munge, with a key and socket of its own (the host's /etc/munge stays untouched)
mkdir -p "$DIR/munge" "$DIR/state" "$DIR/spool" "$DIR/log"
chmod 700 "$DIR/munge"
dd if=/dev/urandom of="$DIR/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$DIR/munge/munge.key"
SOCK="$DIR/munge/munge.socket"
munged --force --key-file="$DIR/munge/munge.key" --socket="$SOCK" --pid-file="$DIR/munged.pid" \
  --log-file="$DIR/log/munged.log" --seed-file="$DIR/munge/seed" 2>/dev/null
munge -n -S "$SOCK" | unmunge -S "$SOCK" | grep -q "STATUS: *Success" || fail "munge does not work"

HOST=$(hostname -s)
MEM=$(( $(free -m | awk '/^Mem:/ {print $2}') * 9 / 10 ))
export SLURM_CONF="$DIR/slurm.conf"
cat > "$SLURM_CONF" <<EOF
ClusterName=vdtest
SlurmctldHost=$HOST(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
AuthInfo=socket=$SOCK
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
JobRequeue=1
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$MEM State=UNKNOWN
PartitionName=local Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for i in $(seq 60); do
  [ "$(sinfo -h -o %t 2>/dev/null)" = idle ] && break
  sleep 1
done
[ "$(sinfo -h -o %t)" = idle ] || fail "the node did not come up idle: $(sinfo -h -o %t)"

# three small blade points, each a few seconds of wall time, checkpointed often
cat > "$DIR/base.toml" <<'EOF'
[scene]
name = "slurm"
seed = 1
[container]
radius_m = 0.02
height_m = 0.04
funnel_depth_m = 0.005
material = "plexiglas"
[vibration]
frequency_hz = 200.0
gamma = 30.0
[blade]
z_bottom_m = 0.006
[grains]
count = 150
diameter_m = 0.004
density_kg_m3 = 8057.2
material = "steel"
[materials.steel]
youngs_modulus_pa = 210e6
poisson_ratio = 0.293
[materials.plexiglas]
youngs_modulus_pa = 33e6
poisson_ratio = 0.370
[[contact]]
between = ["steel", "steel"]
kn_pa = 153e6
kt_pa = 355e6
gamma_n_per_s_m = 3e4
gamma_t_per_s_m = 1e4
mu = 0.5
[[contact]]
between = ["steel", "plexiglas"]
kn_pa = 61.1e6
kt_pa = 132e6
gamma_n_per_s_m = 3e7
gamma_t_per_s_m = 1e5
mu = 0.5
[time]
dt_s = 1.35e-5
duration_s = 6.0
[output]
status_every_s = 0.2
[checkpoint]
every_s = 0.5
[observers]
snapshot_every_s = 0.0
EOF
cat > "$DIR/sweep.toml" <<'EOF'
[sweep]
name = "slurm-test"
base = "base.toml"
[axes]
"scene.seed" = [1, 2, 3]
EOF
OUT="$DIR/sweep"
"$VIBRODEM" sweep "$DIR/sweep.toml" --out "$OUT" --backend slurm --jobs 2 --submit | tee "$DIR/submit.txt"
JOB=$(cat "$OUT/slurm/job_id")
grep -q -- "--cpus-per-task=1" "$OUT/slurm/sweep.sbatch" || fail "no --cpus-per-task in the script"
grep -q -- "--time=" "$OUT/slurm/sweep.sbatch" || fail "no time limit in the script"
POINT="$OUT/points/seed=2"

# wait until task 1 (seed=2) is past its first checkpoint, then SIGTERM it through Slurm
for i in $(seq 120); do
  if [ -f "$POINT/progress" ] && [ -f "$POINT/run.h5.checkpoint" ]; then break; fi
  sleep 0.5
done
[ -f "$POINT/run.h5.checkpoint" ] || fail "task 1 wrote no checkpoint in 60 s"
echo "--- squeue while running"
squeue -r -j "$JOB" -o "%i %T %R" || true
"$VIBRODEM" sweep --status "$OUT"
scancel --signal=TERM "${JOB}_1"
echo "scancel --signal=TERM ${JOB}_1 sent"

# all three done, within 5 min
for i in $(seq 300); do
  n=$(cat "$OUT"/points/*/status 2>/dev/null | grep -c -x done || true)
  [ "$n" = 3 ] && break
  sleep 1
done
echo "--- status at the end"
"$VIBRODEM" sweep --status "$OUT" | tee "$DIR/status.txt"
grep -q "3 done, 0 running, 0 pending, 0 failed" "$DIR/status.txt" || fail "not every point is done"
echo "--- the interrupted point's log"
grep -E "^== |requeue|terminated|resumed from" "$POINT/log.txt"
grep -q "terminated at t = " "$POINT/log.txt" || fail "seed=2 was not stopped by the SIGTERM"
grep -q "requeue: scontrol requeue ${JOB}_1" "$POINT/log.txt" || fail "seed=2 did not requeue itself"
grep -q "resumed from" "$POINT/log.txt" || fail "seed=2 did not resume from its checkpoint"
[ ! -f "$POINT/run.h5.checkpoint" ] || fail "the checkpoint of the finished point is left"
"$VIBRODEM" summary "$OUT"
[ "$(grep -c ',done,' "$OUT/summary.csv")" = 3 ] || fail "summary.csv does not list three done points"
echo "PASS: three points done through Slurm, one of them terminated, requeued and resumed"
