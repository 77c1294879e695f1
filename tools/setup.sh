#!/usr/bin/env bash
# Set up a fresh machine for this project: Debian packages, then a virtualenv in .venv
# with the project and its test tools. Idempotent; safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."

need_apt=()
ldconfig -p 2>/dev/null | grep -q 'libtbb.so.12' || need_apt+=(libtbb12)   # ecospy (second FMI host)
command -v gcc >/dev/null 2>&1 || need_apt+=(gcc)                         # compiles fmi_shim/status_shim.c
# tests/chost: "another machine" (Debian's own Python with only its numpy and scipy, and
# the shared libpython a C host loads), valgrind, the win64 shim (mingw-w64) and wine
for pkg in python3 libpython3.11 python3-numpy python3-scipy valgrind gcc-mingw-w64-x86-64 wine64 \
           chromium chromium-driver; do  # the last two: tests/cosim/live drives the live page headless
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || need_apt+=("$pkg")
done
if [ ${#need_apt[@]} -gt 0 ]; then
    sudo_cmd=""
    [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
    echo "setup: installing Debian packages: ${need_apt[*]}"
    $sudo_cmd apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${need_apt[@]}" >/dev/null
fi

python=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$python" -m venv .venv
.venv/bin/python -m pip install -q --disable-pip-version-check -e '.[test]'
echo "setup: ready (.venv/bin/python)"
