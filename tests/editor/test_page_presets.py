#!/usr/bin/env python3
# SPDX-License-Identifier: Zlib
"""test-editor, part 3: the page of a tool rebuilt with a user preset (test_table_row.sh).

    test_page_presets.py TOOL TREE OUT_DIR SCRIPT_CHECK

TOOL was built in TREE, whose tables/expressions.csv has the paper's 8 rows and one user preset
(id 8). The page that `TOOL editor` writes must list the preset in the preset controls, offer
"new preset, id 9" and "replace id 8 (NAME)" for the tables row (no paper id), write a row with
id 8 when "replace" is chosen, show exactly `TOOL fap --preset NAME` when the preset is loaded, and
export it as an `expr NAME` script line that the demo's parser (SCRIPT_CHECK, built in TREE) reads.
"""
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cdp import Browser  # noqa: E402
from test_editor import (FAILURES, check, check_row_choices, compare_with_tool, run_tool,  # noqa: E402
                         set_control, table_expression_names)


def main():
    tool, tree, out_dir, script_check = sys.argv[1:5]
    names = table_expression_names(os.path.join(tree, "tables", "expressions.csv"))
    assert len(names) == 9, f"the scratch tree has one user preset: {names}"
    name = names[8]
    page = os.path.abspath(os.path.join(out_dir, "editor-preset.html"))
    run_tool(tool, ["editor", "-o", page])
    with Browser(timeout=60.0) as b:
        b.call("Page.navigate", url="file://" + page)
        b.wait_for("window.pepfapEditorReady === true || /failed|no WebAssembly/.test((document.getElementById('status') || {}).textContent)",
                   "the editor to start")
        if not check(b.eval("window.pepfapEditorReady === true"), "rebuilt page starts"):
            return
        check_row_choices(b, names, f"rebuilt with preset '{name}'")
        set_control(b, "export-row-id", 8, "input")
        row = b.eval("document.getElementById('export-row').value")
        note = b.eval("document.getElementById('export-row-note').textContent")
        check(row.startswith(f"8,{name},") and "in place of row 8" in note,
              f"'replace id 8' writes a row with id 8 and the preset's own name: {row[:40]!r} ({note})")
        set_control(b, "export-row-id", 9, "input")
        row = b.eval("document.getElementById('export-row').value")
        check(row.startswith("9,my_expression,"), f"'new preset, id 9' writes id 9 with the export name: {row[:40]!r}")

        set_control(b, "preset-a", 8, "input")
        set_control(b, "preset-b", 0, "input")
        set_control(b, "preset-weight", 0)
        set_control(b, "preset-intensity", 100)
        compare_with_tool(b, tool, ["--preset", name], f"the user preset '{name}' loaded on the page")
        line = b.eval("document.getElementById('export-script').value")
        check(line.startswith(f"expr {name} in "), f"it exports as an expr line: {line!r}")
        r = subprocess.run([script_check, line], capture_output=True, text=True, timeout=120)
        check(r.returncode == 0, f"the demo's parser (rebuilt) accepts {line!r} ({r.stderr.strip()})")


if __name__ == "__main__":
    try:
        main()
    except Exception as e:  # a broken harness is a failure, not a crash without a verdict
        FAILURES.append(f"{type(e).__name__}: {e}")
        print("FAIL", FAILURES[-1])
    if FAILURES:
        print(f"test-editor (rebuilt page): {len(FAILURES)} check(s) failed")
        sys.exit(1)
    print("test-editor (rebuilt page): all checks passed")
