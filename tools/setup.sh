#!/usr/bin/env bash
# Installs what a fresh Debian 12 machine lacks to build and test vibrodem (run as root).
# The python3-* packages serve tools/plot.py, tools/paper_figures.py (scipy: the onset's
# statistics) and the H5MD check (tests/check_h5md.py); strace, the kill-and-resume test
# (tests/test_kill_resume.sh). With --slurm, also Slurm and munge, for the Slurm test suite
# (ctest -L slurm), which starts a one-node Slurm on loopback; with --paraview, ParaView's
# pvpython, for the XDMF suite (ctest -L paraview); with --fuzz, clang 14 and libFuzzer, for
# the fuzz targets (fuzz/, a build of CMAKE_BUILD_TYPE=Fuzz, ctest -L fuzz).
set -euo pipefail
packages=(g++ cmake make libgtest-dev libgmock-dev libbenchmark-dev
          libeigen3-dev libxsimd-dev libhdf5-dev libtomlplusplus-dev libcli11-dev libfmt-dev
          python3-h5py python3-mdanalysis python3-matplotlib python3-scipy strace)
for option in "$@"; do
  case $option in
    --slurm) packages+=(slurm-wlm munge) ;;
    --paraview) packages+=(paraview python3-paraview) ;;
    --fuzz) packages+=(clang-14 libfuzzer-14-dev libomp-14-dev) ;;
    *) echo "setup: unknown option $option (allowed: --slurm, --paraview, --fuzz)" >&2; exit 2 ;;
  esac
done
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
echo "setup: all build dependencies present"
