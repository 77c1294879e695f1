#!/usr/bin/env bash
# Set up a fresh machine for this project: Debian packages, then a virtualenv in .venv
# with the project and its test tools. Idempotent; safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."

need_apt=()
ldconfig -p 2>/dev/null | grep -q 'libtbb.so.12' || need_apt+=(libtbb12)   # ecospy (second FMI host)
command -v gcc >/dev/null 2>&1 || need_apt+=(gcc)                         # compiles fmi_shim/status_shim.c
if [ ${#need_apt[@]} -gt 0 ]; then
    sudo_cmd=""
    [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
    echo "setup: installing Debian packages: ${need_apt[*]}"
    $sudo_cmd apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq "${need_apt[@]}"
fi

python=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$python" -m venv .venv
.venv/bin/python -m pip install -q --disable-pip-version-check -e '.[test]'
echo "setup: ready (.venv/bin/python)"
