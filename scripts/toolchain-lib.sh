# Shared helpers of the toolchain scripts (windows-, aarch64-, macos-, importers-toolchain.sh).
# Source it after setting TOOL (the prefix of every message), with the script's arguments
# still in place: it reads them ([--check] sets check_only=true: install and build nothing;
# -h/--help prints the script's header comment). Messages go to stderr, so that a script's
# stdout carries only its NAME=value lines.
#
#   say TEXT...               one message, prefixed with "$TOOL: "
#   apt_install PACKAGE...    apt-get install, as root or through passwordless sudo;
#                             `apt-get update` runs at most once, only when an install fails
#   rust_target_ensure TRIPLE rustup target add TRIPLE unless it is installed
#   program_ensure NAME PACKAGE CANDIDATE...
#                             the first CANDIDATE (a command or a path) that answers
#                             --version, else apt-get install PACKAGE and look again;
#                             sets program_path, or adds NAME to `missing`
#   missing+=("what")         collect what could not be had
#   report_missing CONSEQUENCE...  the loud banner listing `missing`, then the consequences

say() { echo "$TOOL: $*" >&2; }
missing=()

# ---- the arguments ---------------------------------------------------------------
check_only=false
case "${1:-}" in
    --check) check_only=true ;;
    "") ;;
    -h | --help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    *) echo "$TOOL: unknown argument '$1' (try --help)" >&2; exit 2 ;;
esac

# ---- apt-get, as root or through passwordless sudo -------------------------
as_root=()
can_apt=false
if command -v apt-get >/dev/null 2>&1; then
    if [ "$(id -u)" -eq 0 ]; then
        can_apt=true
    elif command -v sudo >/dev/null 2>&1 && sudo -n true >/dev/null 2>&1; then
        as_root=(sudo -n)
        can_apt=true
    fi
fi
apt_updated=false
apt_install() {
    $can_apt || { say "cannot install $* (apt-get needs root or passwordless sudo)"; return 1; }
    $check_only && { say "--check: not installing $*"; return 1; }
    say "installing $* (apt-get)"
    # Lock::Timeout: wait for another apt-get (scripts/test runs the importers' installs
    # beside the others) rather than fail at once.
    local apt=("${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600)
    local log
    log=$(mktemp)
    if "${apt[@]}" install -y -q --no-install-recommends "$@" >"$log" 2>&1; then
        rm -f "$log"; return 0
    fi
    if ! $apt_updated; then
        say "apt-get install failed; running apt-get update once and retrying"
        apt_updated=true
        "${apt[@]}" update -q >/dev/null 2>&1 ||
            { sleep 20; "${apt[@]}" update -q >/dev/null 2>&1; } || say "apt-get update failed"
        if "${apt[@]}" install -y -q --no-install-recommends "$@" >"$log" 2>&1; then
            rm -f "$log"; return 0
        fi
    fi
    say "apt-get install $* failed:"; tail -n 5 "$log" | sed 's/^/    /' >&2
    rm -f "$log"
    return 1
}

# ---- a Rust target ------------------------------------------------------------
rust_target_ensure() {
    local target=$1
    if ! command -v rustup >/dev/null 2>&1; then
        say "rustup not found: cannot check or add the Rust target $target"
        missing+=("Rust target $target (no rustup)")
    elif rustup target list --installed 2>/dev/null | grep -x "$target" >/dev/null; then  # no -q (pipefail)
        say "Rust target $target: already installed"
    elif $check_only; then
        say "--check: Rust target $target is not installed; not adding it"
        missing+=("Rust target $target")
    else
        say "adding Rust target $target (rustup)"
        if rustup target add "$target" >&2; then
            say "Rust target $target: installed"
        else
            missing+=("Rust target $target (rustup target add failed)")
        fi
    fi
}

# ---- a program from Debian ------------------------------------------------------
first_runnable() {
    local c p
    for c in "$@"; do
        [ -n "$c" ] || continue
        p=$(command -v "$c" 2>/dev/null) || continue
        if "$p" --version >/dev/null 2>&1; then echo "$p"; return 0; fi
    done
    return 1
}
program_ensure() {
    local name=$1 package=$2 how="already installed"
    shift 2
    if ! program_path=$(first_runnable "$@"); then
        how="installed"
        if ! { apt_install "$package" && program_path=$(first_runnable "$@"); }; then
            program_path=""
            missing+=("$name (Debian package $package)")
            return 1
        fi
    fi
    say "$name: $how ($program_path, $("$program_path" --version 2>/dev/null | head -n 1))"
}

# ---- the loud verdict -----------------------------------------------------------
report_missing() {
    {
        echo
        echo "!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!"
        echo "!! $TOOL: MISSING:"
        local m
        for m in "${missing[@]}"; do echo "!!   - $m"; done
        for m in "$@"; do echo "!! $m"; done
        echo "!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!"
        echo
    } >&2
}
