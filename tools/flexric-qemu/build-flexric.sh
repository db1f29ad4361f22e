#!/usr/bin/env bash
# Build FlexRIC's nearRT-RIC, its service-model plugins and the C KPM monitor
# xApp from a FlexRIC checkout the caller supplies, out of tree.
#
#   tools/flexric-qemu/build-flexric.sh SRC BUILD
#
# SRC   a FlexRIC checkout (openaicellular/flexric; docs/e2-interop.md names
#       the commit this was run against). Nothing is fetched: bring your own.
# BUILD an out-of-tree build directory (created). The plugins are installed
#       under BUILD/install/lib/flexric/, which run.sh passes to the RIC with -p,
#       so nothing is written to /usr/local.
#
# Build type: FlexRIC's default (Debug), so every assert() of its decoders is
# live: the point is that our PDUs pass the asserting build. KPM is v03.00,
# the version our node speaks. The optional xApp language bindings (SWIG) and
# FlexRIC's unit tests are off: they are not needed and need more packages.
#
# Needs (Debian): cmake build-essential clang libblocksruntime-dev (clang's -fblocks) libsctp-dev libpcre2-dev libsqlite3-dev
set -euo pipefail

if [ $# -ne 2 ]; then
  echo "usage: $0 FLEXRIC_SRC BUILD_DIR" >&2
  exit 2
fi
src=$(cd "$1" && pwd)
mkdir -p "$2"
build=$(cd "$2" && pwd)

[ -f "$src/CMakeLists.txt" ] && [ -d "$src/src/ric" ] || {
  echo "error: $src does not look like a FlexRIC checkout" >&2
  exit 2
}

# FlexRIC's xApp library compiles SQLite's amalgamation from
# src/xApp/db/sqlite3/sqlite3.c. Some mirrors of the repository leave that
# 9 MB file out; then an empty unit stands in for it and the xApps link the
# system's libsqlite3 instead (same API; the header FlexRIC ships is used).
extra_libs=""
amalg="$src/src/xApp/db/sqlite3/sqlite3.c"
stub_mark="stand-in: SQLite comes from the system libsqlite3"
if [ ! -s "$amalg" ]; then
  echo "note: $amalg missing: linking the system libsqlite3 instead" >&2
  printf '/* %s (build-flexric.sh) */\n' "$stub_mark" >"$amalg"
fi
if grep -q "$stub_mark" "$amalg"; then
  extra_libs="-lsqlite3"
fi

# Compiler: clang unless CC says otherwise. FlexRIC's eq.h turns a check on
# function pointers into a _Static_assert under GCC, which GCC 12 (Debian 12's)
# rejects as "not constant" in kpm_ran_function_def.c; under clang the same
# macro is a run-time assert.
export CC=${CC:-clang}
jobs=${JOBS:-2}
cmake -S "$src" -B "$build" \
  -DKPM_VERSION=KPM_V3_00 \
  -DE2AP_VERSION=E2AP_V2 \
  -DXAPP_MULTILANGUAGE=OFF \
  -DUNIT_TEST=FALSE \
  -DCMAKE_INSTALL_PREFIX="$build/install" \
  -DCMAKE_C_STANDARD_LIBRARIES="$extra_libs -lm"

# The build type must stay Debug (asserts on): refuse a cache that says else.
bt=$(sed -n 's/^CMAKE_BUILD_TYPE:[A-Z]*=//p' "$build/CMakeCache.txt")
if [ "$bt" != "Debug" ]; then
  echo "error: CMAKE_BUILD_TYPE is '$bt', not Debug: FlexRIC's asserts would be off" >&2
  exit 1
fi

# Only what the scenario runs: the RIC, the monitor and the service-model
# plugins the RIC loads (every one FlexRIC installs; the RIC dlopens them all).
sms="mac_sm rlc_sm pdcp_sm slice_sm tc_sm gtp_sm kpm_sm rc_sm"
# shellcheck disable=SC2086
nice make -C "$build" -j"$jobs" nearRT-RIC xapp_kpm_moni $sms
cmake --install "$build" >/dev/null

for f in examples/ric/nearRT-RIC examples/xApp/c/monitor/xapp_kpm_moni \
         install/lib/flexric/libkpm_sm.so; do
  [ -e "$build/$f" ] || { echo "error: $build/$f was not built" >&2; exit 1; }
done
echo "built: $build/examples/ric/nearRT-RIC, $build/examples/xApp/c/monitor/xapp_kpm_moni, plugins in $build/install/lib/flexric/"
