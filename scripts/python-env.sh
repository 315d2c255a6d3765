#!/usr/bin/env bash
# Create/refresh the project's Python virtual environment in ./.venv.
#
# Usage:
#   source scripts/python-env.sh   # ensure .venv is up to date and activate it
#   bash scripts/python-env.sh     # ensure .venv is up to date (no activation)
#
# The venv is created with `python3 -m venv` when it is missing or broken.
# requirements.txt (the pinned third-party packages) is installed, then the
# project itself (pyproject.toml: the package pendulum_fmu in python/ and its
# command pendulum-fmu) editable, without dependencies and without build
# isolation, so nothing but the pins is fetched.  Both happen only when
# requirements.txt or pyproject.toml changed since the last install:
# .venv/.requirements.sha256 holds the hash of the two files (plus the
# interpreter version) of the last successful install.
# Environment: PYTHON selects the interpreter used to create the venv
# (default python3).  After running, VENV_PYTHON names the venv's python.
# `python3 -m venv` needs ensurepip, which Debian and Ubuntu ship in the
# separate package python3-venv: run as root (and apt-get there), this script
# installs it; otherwise it stops with one line that says what to install.

# ensurepip for `$1 -m venv`: there, or Debian's python3-venv installed by
# apt-get when running as root; else one line that says what to install.
_pyenv_ensurepip() {
    local py=$1 pkg
    "$py" -c 'import ensurepip' >/dev/null 2>&1 && return 0
    # Debian's python3-venv serves the default python3; another version has its own package.
    pkg=python3-venv
    if [ "$("$py" -c 'import sys; print(sys.version_info[:2])')" != \
         "$(python3 -c 'import sys; print(sys.version_info[:2])' 2>/dev/null)" ]; then
        pkg="python$("$py" -c 'import sys; print("%d.%d" % sys.version_info[:2])')-venv"
    fi
    if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "python-env: $py has no ensurepip (needed by -m venv): installing $pkg (apt-get)" >&2
        { DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 install -y -q --no-install-recommends "$pkg" ||
            { apt-get -o DPkg::Lock::Timeout=600 update -q && DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 install -y -q --no-install-recommends "$pkg"; }
        } >/dev/null 2>&1
        "$py" -c 'import ensurepip' >/dev/null 2>&1 && return 0
        echo "python-env: apt-get install $pkg failed: install it, then run this again" >&2
        return 1
    fi
    echo "python-env: $py cannot create a venv (no ensurepip): install Debian's $pkg (sudo apt-get install $pkg)" >&2
    return 1
}

_pyenv_main() {
    local root venv py req project stamp want have
    root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)" || return 1
    venv="$root/.venv"
    req="$root/requirements.txt"
    project="$root/pyproject.toml"
    stamp="$venv/.requirements.sha256"
    py="${PYTHON:-python3}"

    if [ ! -f "$req" ] || [ ! -f "$project" ]; then
        echo "python-env: $req or $project not found" >&2
        return 1
    fi

    # (Re)create the venv when it is missing or its interpreter no longer runs.
    if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c 'import sys' >/dev/null 2>&1; then
        command -v "$py" >/dev/null 2>&1 \
            || { echo "python-env: $py not found: install Python 3 (Debian package python3)" >&2; return 1; }
        _pyenv_ensurepip "$py" || return 1
        echo "python-env: creating $venv" >&2
        rm -rf "$venv"
        "$py" -m venv "$venv" || { rm -rf "$venv"; echo "python-env: '$py -m venv' failed" >&2; return 1; }
    fi

    want="$( { cat "$req" "$project"; "$venv/bin/python" -c 'import sys; print(sys.version)'; } \
        | sha256sum | cut -d' ' -f1)"
    have="$(cat "$stamp" 2>/dev/null || true)"
    if [ "$want" != "$have" ]; then
        echo "python-env: installing $req into $venv" >&2
        rm -f "$stamp"
        "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req" \
            || { echo "python-env: pip install failed" >&2; return 1; }
        echo "python-env: installing the project (pendulum_fmu, editable)" >&2
        "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
            --no-deps --no-build-isolation -e "$root" \
            || { echo "python-env: pip install -e $root failed" >&2; return 1; }
        echo "$want" > "$stamp"
    fi

    VENV_PYTHON="$venv/bin/python"
    export VENV_PYTHON
    return 0
}

if [ "${BASH_SOURCE[0]}" != "$0" ]; then
    # sourced: keep the caller's shell options, activate on success
    if _pyenv_main; then
        # shellcheck disable=SC1091
        . "$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/.venv/bin/activate"
        unset -f _pyenv_main _pyenv_ensurepip
    else
        unset -f _pyenv_main _pyenv_ensurepip
        return 1
    fi
else
    _pyenv_main
    exit $?
fi
