#!/usr/bin/env bash
# Set up sdfc on a fresh Debian/Ubuntu machine and run one task.
#
#   ./bootstrap.sh showcase   # install what is missing, render scenes/showcase.json to showcase.png
#   ./bootstrap.sh test       # install what is missing, run the whole test suite
#
# Installs, only when missing: Mesa's EGL and llvmpipe, glslang-tools and
# Chromium (the tests open the html export in it headless) with apt, as root
# or through sudo, then a virtual environment in .venv with sdfc and its test
# dependencies.  Afterwards `. .venv/bin/activate` puts `sdfc` on PATH.
set -euo pipefail
cd "$(dirname "$0")"

APT_PACKAGES=(libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri libgbm1 glslang-tools chromium
              fonts-dejavu-core)

apt_install() {
    local missing=()
    for pkg in "$@"; do
        dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" \
            || missing+=("$pkg")
    done
    [ ${#missing[@]} -eq 0 ] && return 0
    echo "bootstrap: installing ${missing[*]}" >&2
    local sudo=""
    [ "$(id -u)" -ne 0 ] && sudo="sudo"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
        "${missing[@]}" >/dev/null
}

setup() {
    apt_install "${APT_PACKAGES[@]}"
    if ! python3 -c "import venv, ensurepip" 2>/dev/null; then
        apt_install python3-venv
    fi
    local stamp=.venv/.sdfc-installed
    local want
    want="$(sha256sum pyproject.toml | cut -d' ' -f1)"
    if [ ! -x .venv/bin/python ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
        echo "bootstrap: creating .venv and installing sdfc" >&2
        python3 -m venv .venv
        .venv/bin/python -m pip install -q --upgrade pip
        .venv/bin/python -m pip install -q -e '.[test]'
        echo "$want" > "$stamp"
    fi
}

case "${1:-}" in
    showcase)
        setup
        .venv/bin/sdfc render scenes/showcase.json -o showcase.png
        ;;
    test)
        setup
        shift
        status=0
        # One worker per core (at most 4): half the time on 2 cores, since
        # most tests wait on Python, the GL compiler or a subprocess.
        .venv/bin/python -m pytest -q -n auto --maxprocesses 4 "$@" || status=$?
        if [ "$status" -eq 5 ]; then
            echo "bootstrap: pytest collected no tests" >&2
            exit 1
        fi
        exit "$status"
        ;;
    *)
        sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'
        exit 2
        ;;
esac
