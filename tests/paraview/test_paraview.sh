#!/usr/bin/env bash
# The XDMF companions that `vibrodem run` and `vibrodem fill` write, opened by ParaView's own
# default reader (pvpython, headless): every snapshot, the radius and the velocity.
#   tests/paraview/test_paraview.sh VIBRODEM SOURCE_DIR WORK_DIR
set -euo pipefail
VIBRODEM=$1; SRC=$2; WORK=$3
rm -rf "$WORK"; mkdir -p "$WORK"
# the paper's N = 300 bed with the blade, 0.2 s with a snapshot every 0.05 s
sed -e 's/^duration_s = .*/duration_s = 0.2/' "$SRC/scenes/paper-blade/blade_N300_G39.8.toml" > "$WORK/bed.toml"
printf '\n[observers]\nsnapshot_every_s = 0.05\n' >> "$WORK/bed.toml"
"$VIBRODEM" run "$WORK/bed.toml" --out "$WORK/run.h5" > "$WORK/run.log"
"$VIBRODEM" fill "$WORK/bed.toml" --out "$WORK/fill.h5" > "$WORK/fill.log"
pvpython "$SRC/tests/paraview/check_paraview.py" "$WORK/run.xdmf" "$WORK/run.h5" 5
pvpython "$SRC/tests/paraview/check_paraview.py" "$WORK/fill.xdmf" "$WORK/fill.h5" 1
echo "PASS"
