#!/usr/bin/env bash
# A run killed (SIGKILL, no chance to clean up) at the moments its output is most fragile
# resumes with --resume-or-start to the uninterrupted run's results, bit for bit. strace
# injects the kill at a chosen write: the last of the output's flush before each checkpoint
# (there, a kill before HDF5 rewrites its superblock leaves metadata beyond the allocation
# the old one records), and the last writes of the run (results, final state, XDMF views,
# made in a copy), and the renames that put them in place.
#   tests/test_kill_resume.sh VIBRODEM SOURCE_DIR WORK_DIR
set -uo pipefail
VIBRODEM=$1; SRC=$2; WORK=$3
rm -rf "$WORK"; mkdir -p "$WORK"; cd "$WORK" || exit 1
command -v strace > /dev/null || { echo "FAIL: strace is missing (tools/setup.sh installs it)"; exit 1; }
# 300 grains, 10 s with a checkpoint every 2 s
sed -e 's/^count = .*/count = 300/' -e 's/^duration_s = .*/duration_s = 10.0/' \
    "$SRC/scenes/paper-blade/blade_N1300_G39.8.toml" > bed.toml
printf '\n[checkpoint]\nevery_s = 2.0\n' >> bed.toml
"$VIBRODEM" run bed.toml --out ref.h5 --threads 1 > ref.log 2>&1 || { echo "FAIL: the reference run failed"; exit 1; }
# every pwrite64 of a traced run, in order, with the file it writes (-y)
strace -qq -y -e trace=pwrite64 -o writes.trace "$VIBRODEM" run bed.toml --out traced.h5 --threads 1 > traced.log 2>&1 ||
  { echo "FAIL: the traced run failed"; exit 1; }
mapfile -t files < <(sed -nE 's/^pwrite64\([0-9]+<([^>]*)>.*/\1/p' writes.trace)
total=${#files[@]}
# the output's superblock rewrites once a checkpoint exists, the last write of the output's
# flush before each checkpoint, and the last two writes of the run (into the copy)
mapfile -t offsets < <(sed -nE 's/.*, ([0-9]+)\) += [0-9]+$/\1/p' writes.trace)
[ "${#offsets[@]}" = "$total" ] || { echo "FAIL: cannot read the trace's offsets"; exit 1; }
superblock=(); flush_ends=(); last_out=0; in_checkpoint=0; checkpoints=0
for i in "${!files[@]}"; do
  case ${files[$i]} in
    */traced.h5)
      last_out=$((i + 1)); in_checkpoint=0
      [ "${offsets[$i]}" = 0 ] && [ "$checkpoints" -gt 0 ] && superblock+=($((i + 1))) ;;
    */traced.h5.checkpoint.part)
      if [ "$in_checkpoint" = 0 ]; then flush_ends+=("$last_out"); checkpoints=$((checkpoints + 1)); fi
      in_checkpoint=1 ;;
  esac
done
[ "$total" -gt 50 ] && [ "$checkpoints" -ge 3 ] && [ "${#superblock[@]}" -ge 1 ] ||
  { echo "FAIL: the trace shows $total writes, $checkpoints checkpoints, ${#superblock[@]} superblock rewrites after one"; exit 1; }
# resumes out.h5 with --resume-or-start and compares every dataset with the uninterrupted ref.h5
resumes_bitwise() {  # what the run was killed at
  "$VIBRODEM" run bed.toml --out out.h5 --threads 1 --resume-or-start > resumed.log 2>&1 ||
    { echo "FAIL: killed at $1, the run did not resume:"; tail -2 resumed.log; return 1; }
  /usr/bin/python3 - ref.h5 out.h5 "$1" <<'PY' || return 1
import sys
import h5py
import numpy as np
ref, got = (h5py.File(p, "r") for p in sys.argv[1:3])
names = []
ref.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) and n.split("/")[0] in ("results", "state", "observables", "particles") else None)
differ = [n for n in names if n not in got or not np.array_equal(ref[n][()], got[n][()], equal_nan=True)]
if len(names) < 30 or differ:
    sys.exit(f"FAIL: killed at {sys.argv[3]}, resumed: {len(differ)} of {len(names)} datasets differ: {differ[:3]}")
PY
  echo "killed at $1 ($(grep -oE 'resumed from [^ ]+ at t = [0-9.]+|starting afresh' resumed.log | head -1)): bitwise the uninterrupted run"
}
targets=("${superblock[@]:0:3}" "${flush_ends[@]:1:2}" $((total - 1)) "$total")
checked=0
for n in "${targets[@]}"; do
  rm -f out.h5 out.h5.* out.xdmf
  strace -qq -o /dev/null -e trace=pwrite64 -e inject=pwrite64:signal=SIGKILL:when=$n \
    "$VIBRODEM" run bed.toml --out out.h5 --threads 1 > killed.log 2>&1
  rc=$?
  [ "$rc" = 137 ] || { echo "FAIL: write $n of $total: the run was not killed there (exit $rc)"; exit 1; }
  resumes_bitwise "write $n of $total" || exit 1
  checked=$((checked + 1))
done
# the renames that put the last writes in place: killed at each, an XDMF that exists names
# only views its output holds (ParaView could open it), and the resume ends bitwise as above
strace -qq -e trace=rename -o renames.trace "$VIBRODEM" run bed.toml --out r.h5 --threads 1 > /dev/null 2>&1 ||
  { echo "FAIL: the run tracing renames failed"; exit 1; }
mapfile -t renames < <(grep -n 'rename(' renames.trace | sed -nE 's/^([0-9]+):.*rename\("r\.(h5\.final|xdmf)\.part".*/\1/p')
[ "${#renames[@]}" = 2 ] || { echo "FAIL: expected the renames of the final copy and the XDMF, found ${#renames[@]}"; exit 1; }
for n in "${renames[@]}"; do
  rm -f out.h5 out.h5.* out.xdmf.part  # the last out.xdmf left: a fresh start must not keep it
  strace -qq -o /dev/null -e trace=rename -e inject=rename:signal=SIGKILL:when=$n \
    "$VIBRODEM" run bed.toml --out out.h5 --threads 1 > killed.log 2>&1
  [ "$?" = 137 ] || { echo "FAIL: rename $n: the run was not killed there"; exit 1; }
  if [ -e out.xdmf ]; then
    /usr/bin/python3 - out.xdmf out.h5 <<'PY' || exit 1
import re, sys
import h5py
views = re.findall(r":/(xdmf/frame_[0-9]+/\w+)<", open(sys.argv[1]).read())
missing = [v for v in views if v not in h5py.File(sys.argv[2], "r")]
if not views or missing:
    sys.exit(f"FAIL: killed at a rename, {sys.argv[1]} names {len(missing)} views {sys.argv[2]} lacks")
PY
  fi
  resumes_bitwise "rename $n" || exit 1
  [ -s out.xdmf ] || { echo "FAIL: killed at rename $n, resumed: no out.xdmf"; exit 1; }
  checked=$((checked + 1))
done
[ -z "$(ls ./*.part 2>/dev/null)" ] || { echo "FAIL: half-written files left: $(ls ./*.part)"; exit 1; }
echo "PASS ($checked kills)"
