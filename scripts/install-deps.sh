#!/usr/bin/env bash
# The one place that lists pfsph's dependencies (Debian 12 packages).
# Installs only what is missing; safe to run repeatedly. Needs root (or sudo) when
# something is missing.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config   # compiler and build system
  libtomlplusplus-dev                 # case files (TOML)
  libcli11-dev                        # command line
  libfmt-dev                          # formatting
  nlohmann-json3-dev                  # run.json / analysis JSON
  libgtest-dev googletest             # unit tests
  python3 python3-numpy python3-matplotlib  # validation scripts and plots
  python3-scipy                       # validation: sparse solve of the axisymmetric Richards reference
  libopenmpi-dev openmpi-bin          # several processes (mpirun -np N pfsph run); the LAMMPS benchmark
)
# Optional groups, requested by argument: `install-deps.sh bench` also installs what the
# LAMMPS side-by-side benchmark needs.
if [[ "${1:-}" == "bench" ]]; then
  PACKAGES+=(dpkg-dev libbenchmark-dev)
fi

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "install-deps: installing ${missing[*]}"
  SUDO=""
  [[ $(id -u) -ne 0 ]] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
