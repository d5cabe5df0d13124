#!/usr/bin/env bash
# SPDX-License-Identifier: Zlib
# make test-view: the live view server (raw sockets), then the page in headless Chromium fed by
# the demo over a pty pair. Leaves BUILD/view.png (the live page) to look at.
#   run.sh BUILD_DIR
set -euo pipefail
build=$1
here=$(dirname "$0")
command -v python3 >/dev/null 2>&1 || { echo "test-view: FAIL: python3 is needed" >&2; exit 1; }
work=$(mktemp -d "$build/view-test.XXXXXX")
timeout 300 python3 "$here/test_server.py" "$build" "$work"
if ! command -v chromium >/dev/null 2>&1; then
    echo "test-view: SKIPPED the page test: chromium is not installed (apt-get install chromium)" >&2
    exit 0
fi
timeout 300 python3 "$here/test_page.py" "$build" "$work" "$build/view.png"
rm -rf "$work"
echo "test-view: all passed; screenshot left at $build/view.png"
