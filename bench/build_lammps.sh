#!/usr/bin/env bash
# Build LAMMPS with the SPH package (and MPI) from Debian's own `lammps` source
# package, once, and cache the binary outside the repository.
#
#   bench/build_lammps.sh            # builds if needed, prints the binary's path last
#
# Env:
#   PFSPH_LAMMPS_CACHE  path of the cached binary (default $HOME/.cache/pfsph/lammps/lmp)
#   PFSPH_LAMMPS_JOBS   parallel compile jobs (default 2)
#   PFSPH_LAMMPS_KEEP   1 = keep the unpacked source and build tree (~390 MB) after a
#                       successful build (default: removed; the downloaded tarballs stay)
#   PFSPH_LAMMPS_VARIANT  "stock" (default) or "wendland": the SPH pair styles patched to
#                       spec §2-3's Wendland C2 kernel and a Tait exponent from
#                       PFSPH_LMP_GAMMA, with run-time kernel switches for experiments,
#                       and fix sph given pfsph's start-up damping (PFSPH_LMP_DAMP_STEPS,
#                       PFSPH_LMP_DAMP_FACTOR; validation/lammps/patch_sph_wendland.py), cached
#                       as lmp-wendland beside the stock binary; for `make validate
#                       STUDY=lammps-cross-check`, never for the benchmark
#
# Why: Debian 12's packaged `lmp` has no SPH package (its debian/rules still uses the
# pre-2021 -DPKG_USER-SPH name), see shared/notes/lammps-baseline.md.
# A second call is a no-op when the cached binary exists and accepts `atom_style sph`.
set -euo pipefail

VARIANT="${PFSPH_LAMMPS_VARIANT:-stock}"
case "$VARIANT" in
    stock) LMP="${PFSPH_LAMMPS_CACHE:-$HOME/.cache/pfsph/lammps/lmp}" ;;
    wendland) LMP="${PFSPH_LAMMPS_CACHE:-$HOME/.cache/pfsph/lammps/lmp-wendland}" ;;
    *) echo "build_lammps: PFSPH_LAMMPS_VARIANT must be stock or wendland, not '$VARIANT'" >&2; exit 2 ;;
esac
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
JOBS="${PFSPH_LAMMPS_JOBS:-2}"
CACHE_DIR="$(dirname "$LMP")"
WORK="$CACHE_DIR/work"

log() { echo "build_lammps: $*" >&2; }

# Does the binary at $1 run `atom_style sph`?
lmp_has_sph() {
    local bin="$1" tmp
    [[ -x "$bin" ]] || return 1
    tmp="$(mktemp -d)"
    printf 'units si\natom_style sph\n' > "$tmp/in.check"
    if (cd "$tmp" && "$bin" -in in.check -log none -echo none -screen out.txt >/dev/null 2>&1) \
        && ! grep -q ERROR "$tmp/out.txt"; then
        rm -rf "$tmp"; return 0
    fi
    rm -rf "$tmp"; return 1
}

# The patched variant must carry the current patch (its run-time switches), not an older one.
lmp_is_current() {
    lmp_has_sph "$1" || return 1
    [[ "$VARIANT" != wendland ]] || grep -qa PFSPH_LMP_DAMP_STEPS "$1"
}

if lmp_is_current "$LMP"; then
    log "cached binary OK: $LMP"
    echo "$LMP"
    exit 0
fi

mkdir -p "$CACHE_DIR"
# One build at a time (several sessions may call `make bench` together).
exec 9>"$CACHE_DIR/.build.lock"
if ! flock -n 9; then
    log "another build holds $CACHE_DIR/.build.lock; waiting"
    flock 9
    if lmp_is_current "$LMP"; then log "built by the other process: $LMP"; echo "$LMP"; exit 0; fi
fi

SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi

# --- build prerequisites -------------------------------------------------------------
need=()
for p in libopenmpi-dev openmpi-bin dpkg-dev cmake g++ make; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
done

# --- deb-src entry for bookworm main (same mirror as the deb entry) -------------------
have_src=0
if grep -rqsE '^(Types:.*deb-src|deb-src )' /etc/apt/sources.list /etc/apt/sources.list.d/ ; then
    have_src=1
fi
updated=0
if [[ $have_src -eq 0 ]]; then
    uri="http://deb.debian.org/debian"
    suite="bookworm"
    if [[ -f /etc/apt/sources.list.d/debian.sources ]]; then
        u="$(awk '/^URIs:/{print $2; exit}' /etc/apt/sources.list.d/debian.sources)"
        s="$(awk '/^Suites:/{print $2; exit}' /etc/apt/sources.list.d/debian.sources)"
        [[ -n "$u" ]] && uri="$u"
        [[ -n "$s" ]] && suite="$s"
    fi
    log "adding deb-src entry ($uri $suite main)"
    $SUDO tee /etc/apt/sources.list.d/pfsph-debian-src.sources >/dev/null <<SRC
Types: deb-src
URIs: $uri
Suites: $suite
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
SRC
    $SUDO apt-get update -qq; updated=1
fi
if [[ ${#need[@]} -gt 0 ]]; then
    [[ $updated -eq 1 ]] || $SUDO apt-get update -qq
    log "installing ${need[*]}"
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need[@]}"
fi

# --- fetch and unpack Debian's source -------------------------------------------------
mkdir -p "$WORK"
src="$(find "$WORK" -maxdepth 1 -mindepth 1 -type d -name 'lammps-*' ! -name '*-wendland*' | head -n1)"
if [[ -z "$src" || ! -f "$src/cmake/CMakeLists.txt" ]]; then
    log "fetching Debian source package lammps"
    (cd "$WORK" && apt-get source -qq lammps)
    src="$(find "$WORK" -maxdepth 1 -mindepth 1 -type d -name 'lammps-*' ! -name '*-wendland*' | head -n1)"
fi
[[ -f "$src/cmake/CMakeLists.txt" ]] || { log "no cmake/CMakeLists.txt in $src"; exit 1; }

# --- the patched variant builds from a patched copy of the source ----------------------
bdir="$WORK/build"
if [[ "$VARIANT" == wendland ]]; then
    psrc="$src-wendland"
    if [[ ! -f "$psrc/cmake/CMakeLists.txt" ]] || ! grep -q PFSPH_LMP_DAMP_STEPS "$psrc/src/SPH/fix_sph.cpp"; then
        rm -rf -- "$psrc" "$psrc.tmp"   # (a .tmp is what an interrupted patch left)
        cp -a "$src" "$psrc.tmp"
        /usr/bin/python3 "$HERE/../validation/lammps/patch_sph_wendland.py" "$psrc.tmp" >&2
        mv "$psrc.tmp" "$psrc"
    fi
    src="$psrc"
    bdir="$WORK/build-wendland"
fi

# --- configure and build (static lmp, so the cached binary stands alone) --------------
log "configuring $src -> $bdir"
cmake -S "$src/cmake" -B "$bdir" \
    -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_FLAGS="-O2 -g0" \
    -DBUILD_MPI=ON -DBUILD_OMP=ON -DBUILD_SHARED_LIBS=OFF \
    -DPKG_SPH=ON \
    -DWITH_JPEG=OFF -DWITH_PNG=OFF -DWITH_GZIP=OFF -DWITH_FFMPEG=OFF \
    -DBUILD_DOC=OFF -DBUILD_TOOLS=OFF -DENABLE_TESTING=OFF >"$WORK/cmake.log" 2>&1 \
    || { tail -n 40 "$WORK/cmake.log" >&2; exit 1; }
log "compiling with -j$JOBS (about 7-8 min on 2 cores); log: $WORK/make.log"
cmake --build "$bdir" -j"$JOBS" >"$WORK/make.log" 2>&1 \
    || { tail -n 40 "$WORK/make.log" >&2; exit 1; }

cp "$bdir/lmp" "$LMP.tmp" && mv "$LMP.tmp" "$LMP"
if ! lmp_has_sph "$LMP"; then
    log "built $LMP but it does not accept atom_style sph"; exit 1
fi
if [[ "${PFSPH_LAMMPS_KEEP:-0}" != 1 ]]; then
    rm -rf -- "$bdir" "$src"
fi
log "built $LMP"
echo "$LMP"
