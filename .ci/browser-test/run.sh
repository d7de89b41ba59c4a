#!/usr/bin/env bash
# Browser test of `veer drive` in a real Chromium (Debian's package, headless), driven by
# playwright-core from the committed package-lock.json. No browser download.
#   .ci/browser-test/run.sh [PATH_TO_VEER]   (default: builds target/release/veer)
# Writes target/browser-test/drive.png (screenshot) and the drive recordings beside it.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"

if [ ! -x /usr/bin/chromium ]; then
  if [ "$(id -u)" != 0 ]; then
    echo "browser-test: /usr/bin/chromium is missing and installing it needs root" >&2
    exit 1
  fi
  echo "browser-test: installing Debian's chromium"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi

if [ -n "${1:-}" ]; then
  bin="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
else
  (cd "$root" && cargo build --release --locked -q -p veer-cli)
  bin="$root/target/release/veer"
fi
test -x "$bin" || { echo "browser-test: no veer binary at $bin" >&2; exit 1; }

cd "$here"
PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error
VEER_BIN="$bin" OUT_DIR="$root/target/browser-test" node drive.test.mjs
