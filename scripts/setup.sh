#!/bin/sh
# Set up armstone in ./.venv: idempotent and quick when nothing changed.
# Installs the package (editable) with its test tools, pinned by requirements.lock.
set -eu
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    if ! "$PY" -m venv .venv 2>/dev/null; then
        # Debian/Ubuntu ship venv separately; install it with the system's package tool.
        if command -v apt-get >/dev/null 2>&1; then
            SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
            $SUDO apt-get update -qq && $SUDO apt-get install -y -qq python3-venv
        fi
        rm -rf .venv
        "$PY" -m venv .venv
    fi
fi
# The report is a web page: its test renders it in Debian's Chromium (headless), driven by playwright.
if [ ! -x /usr/bin/chromium ] && command -v apt-get >/dev/null 2>&1; then
    echo "setup: installing Debian's chromium for the report's browser test"
    SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get install -y -qq chromium >/dev/null 2>&1 || { $SUDO apt-get update -qq && $SUDO apt-get install -y -qq chromium; }
fi
# The MCAP test reads every log with Foxglove's own TypeScript reader (@mcap/core, npm), pinned by
# tests/js/package-lock.json.
if ! command -v npm >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1; then
    echo "setup: installing Debian's nodejs and npm for the MCAP reader test"
    SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get install -y -qq nodejs npm >/dev/null 2>&1 || { $SUDO apt-get update -qq && $SUDO apt-get install -y -qq nodejs npm; }
fi
jswant=$(cat tests/js/package.json tests/js/package-lock.json | sha256sum | cut -d' ' -f1)
jsstamp=tests/js/node_modules/.armstone-installed
if [ ! -f "$jsstamp" ] || [ "$(cat "$jsstamp")" != "$jswant" ]; then
    echo "setup: installing the MCAP reader test's npm packages into tests/js/node_modules"
    npm ci --prefix tests/js --no-audit --no-fund --silent
    echo "$jswant" > "$jsstamp"
fi
want=$(cat pyproject.toml requirements.lock | sha256sum | cut -d' ' -f1)
stamp=.venv/.armstone-installed
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
    echo "setup: installing armstone and its dependencies into .venv (a few minutes the first time)"
    .venv/bin/python -m pip install -q --disable-pip-version-check --upgrade pip
    .venv/bin/python -m pip install -q --disable-pip-version-check -c requirements.lock -e '.[test]'
    echo "$want" > "$stamp"
fi
# Compile the MPC's numba kernels into their cache now (a few seconds), not in the first simulation.
.venv/bin/python -m armstone.control.kernels
.venv/bin/python -m armstone.control.delay_kernels
