#!/usr/bin/env bash
# SPDX-License-Identifier: Zlib
# make test-editor: the editor page in headless Chromium, then the tables-row rebuild test.
#   run.sh TOOL BUILD_DIR SCRIPT_CHECK
# Leaves BUILD_DIR/editor.png (the page after the mouth-corner drag) for a person to look at.
set -euo pipefail
tool=$1 build=$2 script_check=$3
here=$(dirname "$0")
out=$build/editor-test
if ! command -v chromium >/dev/null 2>&1; then
    echo "test-editor: SKIPPED: chromium is not installed (apt-get install chromium); the editor page was NOT tested" >&2
    exit 0
fi
command -v python3 >/dev/null 2>&1 || { echo "test-editor: FAIL: python3 is needed to drive chromium" >&2; exit 1; }
rm -rf "$out" && mkdir -p "$out"
timeout 600 python3 "$here/test_editor.py" "$tool" "$out" "$build/editor.png" "$script_check"
echo "test-editor: screenshot left at $build/editor.png"
timeout 600 bash "$here/test_table_row.sh" "$out"
