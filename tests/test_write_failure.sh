#!/usr/bin/env bash
# A run whose output outgrows the space it may use (the file-size limit stands in for a full
# disk: with SIGXFSZ ignored, growing past it fails with EFBIG as growing past a full disk
# fails with ENOSPC) stops with exit status 4 and one line naming the file and the cause; no
# crash. The output is then whole: h5py opens it, every element's step, time and value have
# the same length, and it holds the snapshots up to the stop.
#   tests/test_write_failure.sh VIBRODEM SOURCE_DIR WORK_DIR
set -uo pipefail
VIBRODEM=$1; SRC=$2; WORK=$3
rm -rf "$WORK"; mkdir -p "$WORK"
# 2 s of N = 300 with a snapshot every 0.01 s: about 7.5 MB of output
sed -e 's/^duration_s = .*/duration_s = 2.0/' "$SRC/scenes/paper-blade/blade_N300_G39.8.toml" > "$WORK/bed.toml"
printf '\n[observers]\nsnapshot_every_s = 0.01\n' >> "$WORK/bed.toml"
for limit_kib in 64 10240; do
  out="$WORK/run_$limit_kib.h5"
  (trap '' XFSZ; ulimit -f $limit_kib; exec "$VIBRODEM" run "$WORK/bed.toml" --out "$out") > "$WORK/run_$limit_kib.log" 2>&1
  rc=$?
  tail -1 "$WORK/run_$limit_kib.log"
  [ "$rc" = 4 ] || { echo "FAIL: limit $limit_kib KiB: exit status $rc, expected 4"; exit 1; }
  grep -q "error: writing $out: .*File too large" "$WORK/run_$limit_kib.log" ||
    { echo "FAIL: limit $limit_kib KiB: the message names no file or cause"; exit 1; }
  /usr/bin/python3 - "$out" "$limit_kib" <<'PY' || exit 1
import sys
import h5py
path, limit_kib = sys.argv[1], int(sys.argv[2])
with h5py.File(path, "r") as f:
    elements = []
    def check(name, obj):
        if isinstance(obj, h5py.Group) and "step" in obj and "value" in obj:
            lengths = {k: obj[k].shape[0] for k in ("step", "time", "value")}
            if len(set(lengths.values())) != 1:
                sys.exit(f"FAIL: {path}: {name} has step, time, value of lengths {lengths}")
            obj["value"][...]
            elements.append(name)
    f.visititems(check)
    frames = f["particles/grains/position/value"].shape[0] if "particles/grains/position" in f else 0
# under 64 KiB nothing but the header fits; under 10 MiB (8 MiB held ahead), part of the run
if limit_kib > 1024 and frames < 10:
    sys.exit(f"FAIL: {path}: {frames} snapshots kept under a {limit_kib} KiB limit")
print(f"{path}: readable, {len(elements)} elements, {frames} snapshots")
PY
done
echo "PASS"
