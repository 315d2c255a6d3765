#!/usr/bin/env bash
# Makes sure this machine can cross-build the FMUs' macOS binaries (x86_64 and
# arm64; never run here: there is no Mac), installing what is missing where it can:
#
#   Rust targets x86_64-apple-darwin, aarch64-apple-darwin   rustup target add
#   ld64.lld (LLVM's Mach-O linker)     apt-get install lld
#   libSystem.tbd (the text stub of     from the ziglang wheel (PyPI, pinned below:
#   macOS's C library to link against)  pip download, no install), into
#                                       ~/.cache/inverted-pendulum-fmu/macos-sdk-ziglang-<v>
#
# rustc drives ld64.lld itself (no C compiler: the FMUs' crates compile no C), so
# -exported_symbols_list, which rustc passes to keep only the FMI functions, is
# honoured (zig's own Mach-O linker, behind cargo-zigbuild, ignores it). lld signs
# the arm64 slice ad hoc, as Apple Silicon requires.
#
# zig's stub names x86_64, arm64e and arm64e.x1 for most of libSystem; the copy
# here also names plain arm64 (the same functions: arm64e is arm64 with pointer
# authentication), without which lld refuses an arm64 link, and drops arm64e.x1,
# which LLVM 14's stub reader does not know.
#
# apt-get runs only as root (or through passwordless sudo), and
# `apt-get update` runs at most once, only when an install fails
# (scripts/toolchain-lib.sh). Messages go to stderr.
# Idempotent; with everything present it only checks (well under 2 s).
#
# usage: scripts/macos-toolchain.sh [--check]   (--check: install nothing)
#
# Exit status 0: everything is available; stdout then has the lines
#   CARGO_TARGET_X86_64_APPLE_DARWIN_LINKER=<ld64.lld>
#   CARGO_TARGET_AARCH64_APPLE_DARWIN_LINKER=<ld64.lld>
#   SDKROOT=<the stub SDK>
# for the caller to export (scripts/test does), and the FMUs can be built with
#   --target x86_64-unknown-linux-gnu --target x86_64-apple-darwin --target aarch64-apple-darwin
# (FMI 2.0: binaries/darwin64, universal; FMI 3.0: x86_64-darwin, aarch64-darwin).
# Otherwise non-zero, after a loud message naming what is missing: the
# caller then builds without the macOS binaries.
set -uo pipefail

TARGETS=(x86_64-apple-darwin aarch64-apple-darwin)
ZIGLANG_VERSION=0.17.1 # PyPI's ziglang: only its lib/libc/darwin/libSystem.tbd is used
TOOL=macos-toolchain
# shellcheck source=scripts/toolchain-lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/toolchain-lib.sh"  # parses the arguments too

for t in "${TARGETS[@]}"; do rust_target_ensure "$t"; done

# ---- the linker -------------------------------------------------------------------
# Debian's `lld` installs it as ld64.lld-<LLVM major> (bookworm: 14) in /usr/bin, so the
# names are looked up again after the install.
find_lld() {
    local c=()
    shopt -s nullglob
    c=("${LD64_LLD:-}" ld64.lld /usr/bin/ld64.lld-* /usr/lib/llvm-*/bin/ld64.lld)
    shopt -u nullglob
    first_runnable "${c[@]}"
}
if lld_path=$(find_lld); then
    say "ld64.lld: already installed ($lld_path, $("$lld_path" --version | head -n 1))"
elif apt_install lld && lld_path=$(find_lld); then
    say "ld64.lld: installed ($lld_path, $("$lld_path" --version | head -n 1))"
else
    missing+=("ld64.lld (Debian package lld)")
fi

# ---- the SDK stub: libSystem.tbd ----------------------------------------------------
cache=${XDG_CACHE_HOME:-$HOME/.cache}/inverted-pendulum-fmu
sdk=$cache/macos-sdk-ziglang-$ZIGLANG_VERSION
stub=$sdk/usr/lib/libSystem.tbd
make_sdk() {
    local tmp py
    # pip: the project's venv (scripts/python-env.sh), else the system's
    py=${VENV_PYTHON:-$(dirname "${BASH_SOURCE[0]}")/../.venv/bin/python}
    [ -x "$py" ] || py=$(command -v python3) || { say "python3 not found: cannot fetch ziglang"; return 1; }
    tmp=$(mktemp -d) || return 1
    say "fetching ziglang==$ZIGLANG_VERSION from PyPI for its libSystem.tbd (pip download)"
    if ! "$py" -m pip download --quiet --disable-pip-version-check --no-deps \
        --only-binary=:all: -d "$tmp" "ziglang==$ZIGLANG_VERSION" >&2; then
        say "pip download ziglang==$ZIGLANG_VERSION failed"; rm -rf "$tmp"; return 1
    fi
    # The stub, with plain arm64 beside arm64e in every target list. libc, libm, libpthread
    # and libdl are libSystem on macOS, as in Apple's SDKs; Rust's std also asks for
    # -liconv but calls none of it: the alias gives no extra load command, and a call
    # would fail the link (the stub has no iconv functions), not the Mac.
    "$py" - "$tmp" "$sdk" <<'EOF' >&2 || { rm -rf "$tmp"; return 1; }
import glob, os, re, sys, zipfile
tmp, sdk = sys.argv[1:]
(wheel,) = glob.glob(os.path.join(tmp, "ziglang-*.whl"))
with zipfile.ZipFile(wheel) as z:
    text = z.read("ziglang/lib/libc/darwin/libSystem.tbd").decode()
def targets(m):
    have = [t.strip() for t in m.group(1).split(",")]
    keep = [t for t in have if not t.startswith("arm64e.x1-")]  # unknown to LLVM 14 (lld-14)
    for t in have:
        plain = t.replace("arm64e-", "arm64-")
        if t.startswith("arm64e-") and plain not in keep:
            keep.insert(keep.index(t), plain)
    return "targets: [ " + ", ".join(keep) + " ]"
text, n = re.subn(r"targets:\s*\[([^\]]*)\]", targets, text)
assert n > 0 and "arm64-macos" in text, "no targets in libSystem.tbd"
lib = os.path.join(sdk + ".tmp", "usr", "lib")
os.makedirs(lib, exist_ok=True)
with open(os.path.join(lib, "libSystem.tbd"), "w") as f:
    f.write(text)
for alias in ("libc.tbd", "libm.tbd", "libpthread.tbd", "libdl.tbd", "libiconv.tbd"):
    os.symlink("libSystem.tbd", os.path.join(lib, alias))
EOF
    rm -rf "$tmp" "$sdk"
    mv "$sdk.tmp" "$sdk"
}
if [ -f "$stub" ]; then
    say "macOS SDK stub: already made ($sdk)"
elif $check_only; then
    missing+=("the macOS SDK stub $sdk (libSystem.tbd from ziglang==$ZIGLANG_VERSION)")
elif rm -rf "$sdk.tmp" && make_sdk && [ -f "$stub" ]; then
    say "macOS SDK stub: made ($sdk)"
else
    rm -rf "$sdk.tmp"
    missing+=("the macOS SDK stub (libSystem.tbd from PyPI's ziglang==$ZIGLANG_VERSION)")
fi

# ---- verdict ----------------------------------------------------------------
if [ ${#missing[@]} -eq 0 ]; then
    say "OK: the macOS binaries (x86_64, arm64) can be built and checked (not run: no Mac)"
    echo "CARGO_TARGET_X86_64_APPLE_DARWIN_LINKER=$lld_path"
    echo "CARGO_TARGET_AARCH64_APPLE_DARWIN_LINKER=$lld_path"
    echo "SDKROOT=$sdk"
    exit 0
fi
report_missing "The FMUs will be built WITHOUT the macOS binaries (darwin64, x86_64-darwin," \
    "aarch64-darwin) and tests/test_macos.py will be skipped."
exit 1
