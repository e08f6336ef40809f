#!/usr/bin/env bash
# A run whose output cannot be written (the file-size limit stands in for a full disk: with
# SIGXFSZ ignored, a write past it fails with EFBIG as one past a full disk fails with
# ENOSPC) stops with exit status 4 and one line naming the file and the cause; no crash.
#   tests/test_write_failure.sh VIBRODEM SOURCE_DIR WORK_DIR
set -uo pipefail
VIBRODEM=$1; SRC=$2; WORK=$3
rm -rf "$WORK"; mkdir -p "$WORK"
sed -e 's/^duration_s = .*/duration_s = 1.0/' "$SRC/scenes/paper-blade/blade_N300_G39.8.toml" > "$WORK/bed.toml"
printf '\n[observers]\nsnapshot_every_s = 0.05\n' >> "$WORK/bed.toml"
(trap '' XFSZ; ulimit -f 512; exec "$VIBRODEM" run "$WORK/bed.toml" --out "$WORK/run.h5") > "$WORK/run.log" 2>&1
rc=$?
tail -1 "$WORK/run.log"
[ "$rc" = 4 ] || { echo "FAIL: exit status $rc, expected 4"; exit 1; }
grep -q "error: writing $WORK/run.h5: .*File too large" "$WORK/run.log" || { echo "FAIL: the message names no file or cause"; exit 1; }
echo "PASS"
