#!/usr/bin/env bash
# Makes sure this machine has the importers the test suite drives besides fmpy,
# libcosim and Wine, installing what is missing where it can:
#
#   Ecos (ecospy, pinned in requirements.txt)  its wheel needs libtbb12 (apt-get)
#   fmi-sim 0.7.0 (rust-fmi's simulator)        cargo install --locked, needs libclang-dev
#   FMU Compliance Checker (fmuCheck.linux64)   built offline from tests/importers/thirdparty/
#                                               with cmake and a C++ compiler (apt-get)
#   fmusim 0.8.0 (the Modelica Association's    built offline by build-fmusim.sh from the
#     simulator and validator)                  project's shared/thirdparty/ beside the clone
#                                               (../shared/thirdparty, or $SHARED_THIRDPARTY),
#                                               with cmake, make, a C compiler and cargo
#   OMSimulator 3.0.0-111 (OpenModelica's       built offline by build-omsimulator.sh from
#     co-simulation engine: its command line    the same shared/thirdparty/, with CMake >= 3.14,
#     and its Python package OMSimulator)       make and g++ (apt-get); its Python API needs
#                                               lxml (pinned in requirements.txt)
#
# The slow builds are cached outside the clone, so that they survive clean clones:
#   ${XDG_CACHE_HOME:-$HOME/.cache}/inverted-pendulum-fmu/fmi-sim-0.7.0-O0/bin/fmi-sim
#   ${XDG_CACHE_HOME:-$HOME/.cache}/inverted-pendulum-fmu/fmucheck-<key>/fmuCheck.linux64
#   ${XDG_CACHE_HOME:-$HOME/.cache}/inverted-pendulum-fmu/fmusim-0.8.0-<key>/fmusim
#   ${XDG_CACHE_HOME:-$HOME/.cache}/inverted-pendulum-fmu/omsimulator-3.0.0-111-<key>/
#     (bin/OMSimulator, lib/x86_64-linux-gnu/OMSimulator/; complete with the stamp .complete)
# where <key> is a hash of the sources and the build script (a change rebuilds it).
# fmusim's sources (3.5 MB: fmusim and fmi-rs with a one-line fix, SUNDIALS, libxml2) stay in
# shared/thirdparty/ rather than in the repository: CI has shared/ beside the clone, and the
# cache key is taken from them, so the repository carries no second copy to keep in step.
# fmusim takes 3 to 10 minutes to build on 2 cores (its crates from crates.io); OMSimulator
# 9 minutes on idle cores, 30 to 50 beside other builds (C++: xerces-c, SUNDIALS, its library).
# fmi-sim is built at opt-level 0 (and no debug info): its dependencies (arrow) then cost
# about 330 s of CPU instead of about 1250 s at cargo install's default opt-level 3, a
# few minutes on 2 cores, and the short runs the tests make stay well under a second each
# (an optimisation level changes no result: no fast-math in Rust). The checker takes
# about a minute. With everything present the script only checks (well under 2 s).
#
# apt-get runs only as root (or through passwordless sudo), and
# `apt-get update` runs at most once, only when an install fails
# (scripts/toolchain-lib.sh). Messages go to stderr.
#
# usage: scripts/importers-toolchain.sh [--check]   (--check: install and build nothing)
#
# Exit status 3 when a build failed although its tools are there (scripts/test
# then fails): a skip is only for a machine that cannot have the tools.
#
# stdout: for each tool that is there, the lines for the tests (scripts/test
# exports them): FMU_REQUIRE_ECOS=1; FMI_SIM=<path> FMU_REQUIRE_FMI_SIM=1;
# FMUCHECK=<path> FMU_REQUIRE_FMUCHECK=1; FMUSIM=<path> FMU_REQUIRE_FMUSIM=1;
# OMSIMULATOR=<its install folder> FMU_REQUIRE_OMSIMULATOR=1.
# A FMU_REQUIRE_* flag turns the test's skip into a failure. Exit status 0
# when all five are there;
# otherwise non-zero, after a loud message naming what is missing (the tests
# of the missing tool then skip with a loud reason).
set -uo pipefail

FMI_SIM_VERSION=0.7.0
FMUSIM_VERSION=0.8.0
OMSIMULATOR_VERSION=3.0.0-111
TOOL=importers-toolchain
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=scripts/toolchain-lib.sh
source "$here/toolchain-lib.sh"  # parses the arguments too
failed=()  # builds that failed although their tools are there: the test command fails
thirdparty="$here/../tests/importers/thirdparty"
cache="${XDG_CACHE_HOME:-$HOME/.cache}/inverted-pendulum-fmu"

# Whether a tool is still to be built: not when it is cached (said) or with --check (then it
# is missing). $1 the check that it runs, $2 its name, $3 its cached path, $4 its name in the
# --check line (default $2).
to_build() {
    if "$1"; then
        say "$2: cached ($3)"
        return 1
    elif $check_only; then
        say "--check: ${4:-$2} is not built; not building it"
        missing+=("$2")
        return 1
    fi
}

# Builds a tool into a fresh folder, moves the product to its cached path and says how it
# went. $1 the check that it runs, $2 its name, $3 its cached path, $4 the product's file
# name in the folder, then the build command, which gets the folder as its last argument.
build_cached() {
    local ok=$1 name=$2 dest=$3 product=$4 out t0=$SECONDS
    shift 4
    out=$(mktemp -d)
    if "$@" "$out" >&2 && [ -x "$out/$product" ]; then
        mkdir -p "$(dirname "$dest")" && mv "$out/$product" "$dest"
    fi
    rm -rf "$out"
    if "$ok"; then
        say "$name: built in $((SECONDS - t0)) s ($dest)"
    else
        failed+=("$name (the build failed)")
    fi
}

# ---- Ecos: libtbb12 -------------------------------------------------------------
tbb_ok() { ldconfig -p 2>/dev/null | grep 'libtbb\.so\.12 ' >/dev/null; }  # no -q: with pipefail, an early exit of grep fails the pipe
if tbb_ok; then
    say "libtbb12 (for ecospy): already installed"
elif apt_install libtbb12 && tbb_ok; then
    say "libtbb12 (for ecospy): installed"
else
    missing+=("libtbb12 for ecospy (Debian package libtbb12): tests/test_ecos.py will be skipped")
fi
tbb_ok && echo "FMU_REQUIRE_ECOS=1"

# ---- fmi-sim ----------------------------------------------------------------------
fmi_sim_root="$cache/fmi-sim-$FMI_SIM_VERSION-O0"
fmi_sim="$fmi_sim_root/bin/fmi-sim"
# (fmi-sim 0.7.0 prints its --version as an error, with exit status 1)
fmi_sim_ok() {
    [ -x "$fmi_sim" ] || return 1
    local v
    v=$("$fmi_sim" --version 2>&1 || true)
    [[ $v == *"fmi-sim $FMI_SIM_VERSION"* ]]
}
libclang_ok() { ls /usr/lib/llvm-*/lib/libclang.so* /usr/lib/*/libclang*.so* >/dev/null 2>&1; }
if ! to_build fmi_sim_ok "fmi-sim $FMI_SIM_VERSION" "$fmi_sim"; then
    :
elif ! command -v cargo >/dev/null 2>&1; then
    missing+=("fmi-sim $FMI_SIM_VERSION (no cargo)")
elif ! { libclang_ok || { apt_install libclang-dev && libclang_ok; }; }; then
    missing+=("fmi-sim $FMI_SIM_VERSION: its build needs libclang (Debian package libclang-dev)")
else
    say "building fmi-sim $FMI_SIM_VERSION (cargo install --locked, opt-level 0; a few minutes)"
    t0=$SECONDS
    log=$(mktemp)
    if CARGO_PROFILE_RELEASE_OPT_LEVEL=0 CARGO_PROFILE_RELEASE_DEBUG=false \
        cargo install fmi-sim --locked --version "=$FMI_SIM_VERSION" --root "$fmi_sim_root" \
        >"$log" 2>&1 && fmi_sim_ok; then
        say "fmi-sim $FMI_SIM_VERSION: built in $((SECONDS - t0)) s ($fmi_sim)"
    else
        say "cargo install fmi-sim failed:"; tail -n 15 "$log" | sed 's/^/    /' >&2
        failed+=("fmi-sim $FMI_SIM_VERSION (cargo install failed)")
    fi
    rm -f "$log"
fi
fmi_sim_ok && printf 'FMI_SIM=%s\nFMU_REQUIRE_FMI_SIM=1\n' "$fmi_sim"

# ---- the FMU Compliance Checker ---------------------------------------------------
sources=("$thirdparty/FMUComplianceChecker.tar.gz" "$thirdparty/fmi-library-2.0.3.bundle"
         "$thirdparty/build-fmucheck.sh")
key=$(cat "${sources[@]}" | sha256sum | cut -c1-16)
fmucheck="$cache/fmucheck-$key/fmuCheck.linux64"
fmucheck_ok() { [ -x "$fmucheck" ] && "$fmucheck" -v >/dev/null 2>&1; }
# The checker needs a CMake 3: FMI Library 2.0.3 reads the LOCATION property of targets and the
# checker adds files as target dependencies (policies CMP0026 and CMP0046, whose old behaviour
# CMake 4 removed; -DCMAKE_POLICY_VERSION_MINIMUM=3.5 only gets past the first error). The first
# cmake on PATH is .venv/bin/cmake, CMake 4 (fmpy 0.3.32 requires cmake>=4.0.3), so a CMake 3 is
# looked for among every cmake on PATH and /usr/bin/cmake (Debian's: 3.25 in bookworm, 3.31 in
# trixie), and put first on PATH for the checker's build.
cmake3() {
    local c
    for c in $(type -ap cmake) /usr/bin/cmake /usr/local/bin/cmake; do
        [[ $("$c" --version 2>/dev/null | head -n 1) == "cmake version 3."* ]] && { echo "$c"; return 0; }
    done
    return 1
}
build_tools_ok() { cmake3 >/dev/null && command -v make >/dev/null && command -v g++ >/dev/null && command -v git >/dev/null; }
# The checker's build, with a CMake 3 first on PATH; $1 the folder it builds in.
build_fmucheck() {
    mkdir "$1/cmake3" && ln -s "$(cmake3)" "$1/cmake3/cmake" &&
        PATH="$1/cmake3:$PATH" bash "$thirdparty/build-fmucheck.sh" "$1"
}
if ! to_build fmucheck_ok "FMU Compliance Checker" "$fmucheck" "the FMU Compliance Checker"; then
    :
elif ! { build_tools_ok || { apt_install cmake build-essential git && build_tools_ok; }; }; then
    missing+=("FMU Compliance Checker: its build needs CMake 3, make, g++ and git (Debian packages cmake, build-essential, git)")
else
    say "building the FMU Compliance Checker from tests/importers/thirdparty/ with $(cmake3) (about a minute)"
    build_cached fmucheck_ok "FMU Compliance Checker" "$fmucheck" fmuCheck.linux64 build_fmucheck
fi
fmucheck_ok && printf 'FMUCHECK=%s\nFMU_REQUIRE_FMUCHECK=1\n' "$fmucheck"

# ---- fmusim -----------------------------------------------------------------------
shared_thirdparty="${SHARED_THIRDPARTY:-$here/../../shared/thirdparty}"
fmusim_sources=("$shared_thirdparty/build-fmusim.sh" "$shared_thirdparty/fmusim-$FMUSIM_VERSION-src.tar.gz"
                "$shared_thirdparty"/sundials-*.tar.gz "$shared_thirdparty"/libxml2-*.tar.gz)
fmusim=""
if ls "${fmusim_sources[@]}" >/dev/null 2>&1; then
    key=$(cat "${fmusim_sources[@]}" | sha256sum | cut -c1-16)
    fmusim="$cache/fmusim-$FMUSIM_VERSION-$key/fmusim"
fi
fmusim_ok() { [ -n "$fmusim" ] && [ -x "$fmusim" ] && [[ $("$fmusim" --version 2>&1) == *"$FMUSIM_VERSION"* ]]; }
fmusim_tools_ok() { command -v cmake >/dev/null && command -v make >/dev/null && command -v cc >/dev/null; }
if [ -z "$fmusim" ]; then
    missing+=("fmusim $FMUSIM_VERSION: its sources are not in $shared_thirdparty (the project's shared/thirdparty/ beside the clone; or set SHARED_THIRDPARTY)")
elif ! to_build fmusim_ok "fmusim $FMUSIM_VERSION" "$fmusim"; then
    :
elif ! command -v cargo >/dev/null 2>&1; then
    missing+=("fmusim $FMUSIM_VERSION (no cargo)")
elif ! { fmusim_tools_ok || { apt_install cmake build-essential && fmusim_tools_ok; }; }; then
    missing+=("fmusim $FMUSIM_VERSION: its build needs cmake, make and a C compiler (Debian packages cmake, build-essential)")
else
    say "building fmusim $FMUSIM_VERSION from $shared_thirdparty (3 to 10 minutes)"
    build_cached fmusim_ok "fmusim $FMUSIM_VERSION" "$fmusim" fmusim \
        bash "$shared_thirdparty/build-fmusim.sh"
fi
fmusim_ok && printf 'FMUSIM=%s\nFMU_REQUIRE_FMUSIM=1\n' "$fmusim"

# ---- OMSimulator --------------------------------------------------------------------
# Built by build-omsimulator.sh straight into its cached folder (CMAKE_INSTALL_PREFIX): the
# product is a tree (bin/, lib/, share/, whose parts find each other by $ORIGIN RUNPATHs and
# relative paths), installed where it is to stay rather than moved. The folder is complete only with
# the stamp .complete, written after the build succeeded: a folder without it is an
# interrupted build, removed and built again. A lock on <folder>.lock keeps a second run
# (another clone's scripts/test) from removing a build under way; it waits for it instead.
omsimulator_sources=("$shared_thirdparty/OMSimulator-$OMSIMULATOR_VERSION-src.tar.gz"
                     "$shared_thirdparty/build-omsimulator.sh")  # in this order: the cache key
omsimulator=""
if ls "${omsimulator_sources[@]}" >/dev/null 2>&1; then
    key=$(cat "${omsimulator_sources[@]}" | sha256sum | cut -c1-16)
    omsimulator="$cache/omsimulator-$OMSIMULATOR_VERSION-$key"
fi
omsimulator_ok() {
    [ -n "$omsimulator" ] && [ -f "$omsimulator/.complete" ] && [ -x "$omsimulator/bin/OMSimulator" ] &&
        [[ $("$omsimulator/bin/OMSimulator" --version 2>&1) == *"OMSimulator v$OMSIMULATOR_VERSION-"* ]]
}
# CMake 3.14 or newer (the first cmake on PATH: .venv/bin/cmake, CMake 4, does), g++ and make.
cmake_3_14() {
    local v
    v=$(cmake --version 2>/dev/null | head -n 1) || return 1
    v=${v#cmake version }
    [[ $v =~ ^([0-9]+)\.([0-9]+) ]] &&
        { [ "${BASH_REMATCH[1]}" -gt 3 ] || { [ "${BASH_REMATCH[1]}" -eq 3 ] && [ "${BASH_REMATCH[2]}" -ge 14 ]; }; }
}
omsimulator_tools_ok() { cmake_3_14 && command -v make >/dev/null && command -v g++ >/dev/null; }
# The build into $omsimulator under its lock; a run that finds the stamp once it holds the
# lock has waited for another's build and builds nothing.
build_omsimulator() {
    local t0=$SECONDS
    mkdir -p "$cache" && exec {lock}>"$omsimulator.lock" && flock "$lock" || return 1
    if ! omsimulator_ok; then
        rm -rf "$omsimulator"
        if bash "$shared_thirdparty/build-omsimulator.sh" "$omsimulator" >&2 &&
            [ -x "$omsimulator/bin/OMSimulator" ]; then
            touch "$omsimulator/.complete"
        else
            rm -rf "$omsimulator"  # no half-built folder left in the cache
        fi
    fi
    exec {lock}>&-
    omsimulator_ok && say "OMSimulator $OMSIMULATOR_VERSION: built in $((SECONDS - t0)) s ($omsimulator)"
}
if [ -z "$omsimulator" ]; then
    missing+=("OMSimulator $OMSIMULATOR_VERSION: its sources are not in $shared_thirdparty (the project's shared/thirdparty/ beside the clone; or set SHARED_THIRDPARTY)")
elif ! to_build omsimulator_ok "OMSimulator $OMSIMULATOR_VERSION" "$omsimulator"; then
    :
elif ! { omsimulator_tools_ok || { apt_install cmake build-essential && omsimulator_tools_ok; }; }; then
    missing+=("OMSimulator $OMSIMULATOR_VERSION: its build needs CMake >= 3.14, make and g++ (Debian packages cmake, build-essential)")
else
    [ -d "$omsimulator" ] && say "OMSimulator: $omsimulator has no stamp .complete (an interrupted build): building it again"
    say "building OMSimulator $OMSIMULATOR_VERSION from $shared_thirdparty (10 to 50 minutes on 2 cores)"
    build_omsimulator || failed+=("OMSimulator $OMSIMULATOR_VERSION (the build failed)")
fi
omsimulator_ok && printf 'OMSIMULATOR=%s\nFMU_REQUIRE_OMSIMULATOR=1\n' "$omsimulator"

# ---- verdict ----------------------------------------------------------------
if [ ${#missing[@]} -eq 0 ] && [ ${#failed[@]} -eq 0 ]; then
    say "OK: Ecos, fmi-sim, the FMU Compliance Checker, fmusim and OMSimulator are there"
    exit 0
fi
[ ${#missing[@]} -eq 0 ] || report_missing "The tests of the missing importers will be skipped."
if [ ${#failed[@]} -gt 0 ]; then
    missing=("${failed[@]}")
    TOOL="$TOOL: BUILD FAILED" report_missing \
        "The build tools are there, so this is a failure, not a skip (see the build's log above)."
    exit 3
fi
exit 1
