#!/usr/bin/env python3
# SPDX-License-Identifier: Zlib
"""The expression editor in a real browser (headless Chromium over the DevTools protocol).

    test_editor.py TOOL OUT_DIR SCREENSHOT

Writes the page with `TOOL editor -o`, loads it from file:// (no network), and checks that what a
user does on the page gives exactly what the host tool computes for the same PEPs:
  - dragging the mouth-corner slider (PEP 3.2) with the mouse: F12/F13 in the FAP table equal
    `TOOL fap --pep 3.2=VALUE`, bit for bit, and the page's .fap export is that output byte for
    byte; the face changes, and so do the pixels of the 3-D head (WebGL2 canvas), which stay
    when the value does not change; a screenshot of the smile is left at SCREENSHOT;
  - typed PEP values (one side, symmetry off, coupling off), presets with intensity, a blend:
    the .fap export equals `TOOL fap` with the same options;
  - the decimal -> Q14 rule on awkward inputs (ties, 15+ digits, clamping) matches the tool;
  - importing a .fap file steps through its frames with the values of the file;
  - the serial-demo script line and the tables row are written to OUT_DIR for the rebuild test.
"""
import json
import os
import random
import shlex
import signal
from fractions import Fraction
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cdp import Browser  # noqa: E402

FAILURES = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        FAILURES.append(what)
    return cond


def run_tool(tool, args):
    r = subprocess.run([tool] + args, capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        raise RuntimeError(f"{tool} {' '.join(args)}: exit {r.returncode}: {r.stderr.strip()}")
    return r.stdout


def fap_values(text):
    """{FAP number: value} of the single frame of a .fap text (strict format, as written)."""
    lines = text.split("\n")
    mask = lines[1].split()
    values = lines[2].split()[1:]
    flagged = [n for n in range(1, 69) if mask[n - 1] == "1"]
    assert len(flagged) == len(values), "mask and value line disagree"
    return {n: int(v) for n, v in zip(flagged, values)}


def hundredths(v):
    """Slider position (an integer, hundredths) as exact decimal text, as the page writes it."""
    m = abs(v)
    frac = f"{m % 100:02d}".rstrip("0")
    return ("-" if v < 0 else "") + str(m // 100) + ("." + frac if frac else "")


def page_table(b):
    """{FAP number: value} of the visible rows of the page's FAP table."""
    return {int(k): int(v) for k, v in b.eval("""(() => {
        const out = {};
        for (const tr of document.querySelectorAll('#fap-table tbody tr'))
          if (!tr.hidden) out[tr.id.slice(4)] = tr.cells[2].textContent;
        return out; })()""").items()}


def slider_box(b, element_id):
    return b.eval(f"""(() => {{ const r = document.getElementById({element_id!r}).getBoundingClientRect();
        return [r.left, r.top, r.width, r.height]; }})()""")


def canvas3d(b):
    """[pixels off the background, hash of all pixels] of the 3-D canvas, after the next frame."""
    b.eval("new Promise((ok) => requestAnimationFrame(() => requestAnimationFrame(ok)))")
    b.eval("window.pepfapEditor.face3d() && window.pepfapEditor.face3d().draw()")
    return b.eval("""(() => { const c = document.getElementById('face3d');
        const t = document.createElement('canvas'); t.width = c.width; t.height = c.height;
        const g = t.getContext('2d'); g.drawImage(c, 0, 0);
        const d = g.getImageData(0, 0, t.width, t.height).data; let n = 0, h = 0;
        for (let i = 0; i < d.length; i += 4) {
          if (Math.abs(d[i] - 246) + Math.abs(d[i + 1] - 246) + Math.abs(d[i + 2] - 248) > 12) n++;
          h = (Math.imul(h, 31) + d[i] + 7 * d[i + 1] + 13 * d[i + 2]) >>> 0; }
        return [n, h]; })()""")


def set_box(b, element_id, text):
    """Types into a PEP value box and commits it, as a user pressing Enter does (change event)."""
    b.eval(f"""(() => {{ const e = document.getElementById({element_id!r});
        e.focus(); e.value = {text!r}; e.dispatchEvent(new Event('change')); e.blur(); }})()""")


def set_control(b, element_id, value, event="input"):
    b.eval(f"""(() => {{ const e = document.getElementById({element_id!r});
        e.value = {str(value)!r}; e.dispatchEvent(new Event({event!r})); }})()""")


def page_command(b, tool):
    """The `pepfap fap ...` command line the page shows for its state, with TOOL substituted."""
    words = shlex.split(b.eval("document.getElementById('export-fap-cmd').textContent"))
    assert words[:2] == ["pepfap", "fap"], words
    return words[2:]


def q14(text):
    """The exact decimal -> Q14 rule (round half away from zero of d * 16384, clamped to +-1)."""
    d = Fraction(text)
    q = int(abs(d) * 16384 + Fraction(1, 2))
    return max(-16384, min(16384, -q if d < 0 else q))


def page_peps(b):
    """{(label, side): Q14} of the page's PEP inputs (the value boxes hold exact decimals)."""
    boxes = b.eval("[...document.querySelectorAll('.pep-value')].map(e => [e.id, e.value])")
    out = {}
    for element_id, text in boxes:
        key = element_id[len("pep-"):-len("-value")]
        label, side = (key[:-1], key[-1]) if key[-1] in "LR" else (key, "-")
        out[(label, side)] = q14(text)
    return out


def check_script_line(b, script_check, what):
    """The exported script line, parsed by the serial demo's own parser, moves to the page's PEPs."""
    line = b.eval("document.getElementById('export-script').value")
    note = b.eval("document.getElementById('export-script-note').textContent")
    r = subprocess.run([script_check, line], capture_output=True, text=True, timeout=120)
    if not check(r.returncode == 0, f"{what}: the demo's parser accepts {line!r} ({r.stderr.strip()})"):
        return
    target = {}
    for l in r.stdout.splitlines():
        if not l.startswith("in_ms"):
            label, side, value = l.split()
            target[(label, side)] = int(value)
    want = page_peps(b)
    sym = b.eval("document.getElementById('opt-symmetry').checked")
    if sym:  # the right side follows the left (the boxes show it)
        want = {k: (want[(k[0], "L")] if k[1] == "R" else v) for k, v in want.items()}
    diff = max(abs(target[k] - want[k]) for k in want)
    approx = "rounded by 1/16384" in note
    check(diff == 0 or (approx and diff <= 1),
          f"{what}: the script line moves to the page's PEPs (largest difference {diff} Q14 units{', noted' if approx else ''})")
    return line


def decimal_text(t):
    """The exact decimal text of a fraction whose denominator is a power of 2 (at most 2^15)."""
    scaled = t * 10**15
    assert scaled.denominator == 1
    return f"0.{scaled.numerator:015d}".rstrip("0")


def shave(text):
    """A decimal just below a positive exact decimal text: 0.5 -> 0.4999...9 (33 digits)."""
    return decimal_text_below(Fraction(text))


def decimal_text_below(t):
    return "0." + f"{int(t * 10**33) - 1:033d}"


def script_q14(v):
    """The serial demo's parser (script.c parse_value): v in 1e-4 units -> round(v * 16384 / 10^4)."""
    return (v * 16384 + 5000) // 10000


def script_rule(text):
    """A script value text -> Q14 by the demo parser's rule (4 decimals, a fifth rounds half up)."""
    neg = text.startswith("-")
    whole, _, frac = text.lstrip("+-").partition(".")
    v = int(whole or "0") * 10000 + int((frac + "0000")[:4])
    if len(frac) > 4 and frac[4] >= "5":
        v += 1
    q = script_q14(v)
    return -q if neg else q


def export_fap(b):
    return b.eval("document.getElementById('export-fap').value")


def compare_with_tool(b, tool, args, what):
    expected = run_tool(tool, ["fap"] + args)
    got = export_fap(b)
    same = check(got == expected, f"{what}: page .fap export == `pepfap fap {' '.join(args)}` byte for byte")
    if not same:
        print("  page:", repr(got[:300]))
        print("  tool:", repr(expected[:300]))
    table = page_table(b)
    check(table == fap_values(expected), f"{what}: every value of the page's FAP table == the tool's")
    return expected


def drag_slider_to(b, element_id, fraction):
    """Grabs the thumb of a range slider (wherever it is) and drags it to `fraction` of the track."""
    left, top, width, height = slider_box(b, element_id)
    lo, hi, v = b.eval(f"""(() => {{ const e = document.getElementById({element_id!r});
        return [Number(e.min), Number(e.max), Number(e.value)]; }})()""")
    thumb = 8  # half a thumb: the track runs from left+thumb to left+width-thumb
    x0 = left + thumb + (width - 2 * thumb) * (v - lo) / (hi - lo)
    x1 = left + thumb + (width - 2 * thumb) * fraction
    y = top + height / 2
    b.drag(x0, y, x1)
    return int(b.eval(f"document.getElementById({element_id!r}).value"))


def main():
    tool, out_dir, screenshot, script_check = sys.argv[1:5]
    os.makedirs(out_dir, exist_ok=True)
    page = os.path.abspath(os.path.join(out_dir, "editor.html"))
    run_tool(tool, ["editor", "-o", page])
    check(os.path.getsize(page) > 10000, "pepfap editor -o writes the page")
    with open(page, "rb") as f:
        page_bytes = f.read()
    r = subprocess.run([tool, "editor", "-o", "-"], capture_output=True, timeout=120)
    check(r.returncode == 0 and r.stdout == page_bytes and not r.stderr, "pepfap editor -o - writes the same page to stdout")
    check(b"http://" not in page_bytes.replace(b"http://www.w3.org/", b"") and b"https://" not in page_bytes,
          "the page refers to no network resource")
    r = subprocess.run([tool, "editor", "--help"], capture_output=True, text=True, timeout=120)
    check(r.returncode == 0 and r.stdout.startswith("usage: pepfap editor"), "pepfap editor --help: usage, exit 0")
    r = subprocess.run([tool, "editor", "--bogus"], capture_output=True, text=True, timeout=120)
    check(r.returncode == 2 and r.stderr.startswith("pepfap editor: ") and r.stderr.count("\n") == 1,
          "pepfap editor --bogus: one-line message, exit 2")
    r = subprocess.run([tool, "editor", "-o", os.path.join(out_dir, "no-such-dir", "x.html")],
                       capture_output=True, text=True, timeout=120)
    check(r.returncode == 1 and r.stderr.startswith("pepfap editor: "), "unwritable -o: exit 1")
    shared = os.environ.get("PEPFAP_SHARED") or os.path.abspath("ref")

    with Browser(timeout=60.0) as b:
        b.call("Page.navigate", url="file://" + page)
        b.wait_for("window.pepfapEditorReady === true || /failed|no WebAssembly/.test((document.getElementById('status') || {}).textContent)",
                   "the editor to start")
        status = b.eval("document.getElementById('status').textContent")
        if not check(b.eval("window.pepfapEditorReady === true"), f"page starts (status: {status})"):
            return
        check(b.eval("document.querySelectorAll('#pep-table input[type=range]').length") == 18,
              "18 PEP sliders: 6 brow/eye PEPs per side + 6 single")
        neutral = page_table(b)
        check(len(neutral) == 40 and not any(neutral.values()), "neutral: 40 PEP-driven FAPs shown, all 0")
        neutral_svg = b.eval("document.getElementById('face').innerHTML")
        check("<svg" in neutral_svg, "the face preview is an SVG")
        b.wait_for("window.pepfapEditor3dReady === true || Boolean(window.pepfapEditor3dError)", "the 3-D head to start")
        check(b.eval("window.pepfapEditor3dReady === true"),
              f"the 3-D head starts (WebGL2 + face3d.wasm) ({b.eval('window.pepfapEditor3dError || 0')})")
        neutral_3d = canvas3d(b)
        check(neutral_3d[0] > 20000, f"the 3-D canvas shows a head ({neutral_3d[0]} pixels off the background)")

        # --- the acceptance test: drag PEP 3.2 (mouth corners) with the mouse ---
        v = drag_slider_to(b, "pep-3.2", 0.95)
        value = hundredths(v)
        check(v > 0, f"dragging the 3.2 slider to the right gives a positive PEP ({value})")
        check(b.eval("document.getElementById('pep-3.2-value').value") == value,
              "the value box shows the slider's value")
        expected = compare_with_tool(b, tool, ["--pep", f"3.2={value}"], f"3.2={value} (dragged)")
        faps = fap_values(expected)
        table = page_table(b)
        check(table[12] == faps[12] and table[13] == faps[13],
              f"F12/F13 on the page ({table[12]}, {table[13]}) == pepfap fap --pep 3.2={value} ({faps[12]}, {faps[13]})")
        check(faps[12] > 0 and faps[13] > 0, "the corners go up (raise_*_cornerlip > 0): a smile")
        check(b.eval("document.getElementById('fap-12').classList.contains('moved') && "
                     "document.getElementById('fap-12').classList.contains('changed')"),
              "F12 is highlighted as moved and changed")
        check(not b.eval("document.getElementById('fap-3').classList.contains('moved')"),
              "F3 (not driven by 3.2) is not highlighted")
        smile_svg = b.eval("document.getElementById('face').innerHTML")
        check(smile_svg != neutral_svg, "the face changed")
        smile_3d = canvas3d(b)
        check(smile_3d[1] != neutral_3d[1], "the 3-D head's pixels changed when the slider moved")
        set_box(b, "pep-3.2-value", value)  # the same value again: the same face
        check(canvas3d(b)[1] == smile_3d[1], "the 3-D head's pixels stay when the value does not change")
        r = subprocess.run([tool, "render", "--pep", f"3.2={value}", "-o", "-"], capture_output=True,
                           text=True, timeout=120)
        if "not available in this build" in r.stderr:
            print("NOTE `pepfap render` is not in this build: the face was not compared with it")
        else:
            check(r.returncode == 0 and b.eval("window.pepfapEditor.svg()") == r.stdout,
                  f"the face is the same SVG, byte for byte, as `pepfap render --pep 3.2={value}`")
        check(page_command(b, tool) == ["--pep", f"3.2={value}"], "the page shows the equivalent command")
        line = check_script_line(b, script_check, "3.2 dragged")
        check(line == f"pep 3.2={value} in 0.5 hold 1", f"script line {line!r}")
        b.screenshot(screenshot)
        check(os.path.getsize(screenshot) > 10000, f"screenshot written to {screenshot}")
        left, top, width, height = slider_box(b, "face")
        close_up = os.path.splitext(screenshot)[0] + "-face.png"
        b.screenshot(close_up, clip={"x": left, "y": top, "width": width, "height": height, "scale": 2})
        print(f"     (and a close-up of the face: {close_up})")

        v = drag_slider_to(b, "pep-3.2", 0.2)
        check(v < 0, f"dragging it to the left gives a negative PEP ({hundredths(v)})")
        compare_with_tool(b, tool, ["--pep", f"3.2={hundredths(v)}"], f"3.2={hundredths(v)} (dragged)")

        # --- slider positions through the slider's own input handler (as a drag fires it): the
        # ends, around 0 and +-0.5, and every tenth ---
        bad = []
        positions = sorted(set(range(-100, 101, 10)) | {-99, -51, -49, -1, 1, 5, 49, 51, 99})
        for pos in positions:
            set_control(b, "pep-3.2", pos)
            want = fap_values(run_tool(tool, ["fap", "--pep", f"3.2={hundredths(pos)}"]))
            got = page_table(b)
            if got != want:
                bad.append(pos)
        check(not bad, f"{len(positions)} positions of the 3.2 slider give the FAPs of pepfap fap (bad: {bad[:5]})")

        # --- decimal -> Q14: the page's rule is the tool's rule, on the awkward cases ---
        for text in ["0.5", "-0.37", "0.000030517578125", "-0.000030517578125", "0.0000305175781249",
                     "0.00009155273437500001", "0.123456789012345678", "1", "-1.0", "0.99997"]:
            set_box(b, "pep-3.2-value", text)
            compare_with_tool(b, tool, ["--pep", f"3.2={text}"], f"typed 3.2={text}")

        # --- the module's decimal texts, for every Q14 value from -1 to +1 ---
        texts = b.eval("""(() => { const L = window.pepfapEditor.lib, out = [];
            const text = (n) => new TextDecoder().decode(new Uint8Array(L.memory.buffer, L.ed_out_buf(), n));
            for (let q = -16384; q <= 16384; q++) {
              const a = text(L.ed_format_q14(q));
              const b = text(L.ed_format_script_value(q));
              out.push([a, b, L.ed_export_notes()]);
            }
            return out; })()""")
        bad_format, bad_script = [], []
        reachable = {script_q14(v) for v in range(10001)}
        for q, (text, script_text, notes) in zip(range(-16384, 16385), texts):
            digits = len(text.split(".")[1]) if "." in text else 0
            shorter = any(q14(f"{round(Fraction(q * 10**k, 16384)) / Fraction(10**k)}") == q for k in range(digits))
            if q14(text) != q or digits > 5 or shorter:
                bad_format.append((q, text))
            got = script_rule(script_text)
            if not (got == q or (abs(got - q) == 1 and notes & 2 and abs(q) not in reachable)):
                bad_script.append((q, script_text))
        check(not bad_format, f"every Q14 is shown as the shortest decimal that reads back exactly (bad: {bad_format[:3]})")
        check(not bad_script, f"every Q14 is written for the script parser exactly, or 1 off only where no 4-digit decimal exists (bad: {bad_script[:3]})")
        check(len(reachable) < 16385, f"(the script's 4 decimals reach {len(reachable)} of the 16385 magnitudes)")

        # --- the module's decimal reader against the exact rule: every rounding threshold
        # (2k+1)/32768 written out exactly, just below and just above it, and random decimals ---
        rng = random.Random(7)
        cases = []
        for k in range(0, 16384, 7):
            t = Fraction(2 * k + 1, 32768)
            exact = decimal_text(t)
            cases += [exact, "-" + exact, exact + "000000000000000001", shave(exact)]
        for _ in range(2000):
            digits = rng.randint(1, 22)
            cases.append(("-" if rng.random() < 0.5 else "") + "0." + "".join(rng.choice("0123456789") for _ in range(digits)))
        got = b.eval(f"""(() => {{ const L = window.pepfapEditor.lib, enc = new TextEncoder();
            return {json.dumps(cases)}.map((c) => {{
              const bytes = enc.encode(c);
              new Uint8Array(L.memory.buffer, L.ed_in_buf(), bytes.length).set(bytes);
              return L.ed_parse_q14(bytes.length) < 0 ? null : L.ed_parsed_q14(); }}); }})()""")
        bad = [(c, g, q14(c)) for c, g in zip(cases, got) if g != q14(c)]
        check(not bad, f"{len(cases)} decimals (ties, ties +-1e-33, random up to 22 digits) read as the exact rule says (bad: {bad[:3]})")

        # --- one side, symmetry off, coupling on/off ---
        b.eval("document.getElementById('btn-neutral').click()")
        b.eval("document.getElementById('opt-symmetry').click()")
        check(not b.eval("document.getElementById('pep-1.1R').disabled"), "symmetry off unlocks the right side")
        set_box(b, "pep-1.1L-value", "0.4567")
        set_box(b, "pep-1.1R-value", "-0.25")
        set_box(b, "pep-2.1L-value", "-1")
        set_box(b, "pep-3.1-value", "0.3333")
        set_box(b, "pep-3.3-value", "0.5")
        args = ["--no-symmetry", "--pep", "1.1L=0.4567", "--pep", "1.1R=-0.25", "--pep", "2.1L=-1",
                "--pep", "3.1=0.3333", "--pep", "3.3=0.5"]
        compare_with_tool(b, tool, args, "one-sided brows, closed left lid, coupling on")
        check(sorted(page_command(b, tool)) == sorted(args), "the page's command matches")
        check_script_line(b, script_check, "one-sided state")
        check(b.eval("document.getElementById('pep-4.1-coupled').classList.contains('differs')"),
              "coupling 3.1 -> 4.1 shows a coupled 4.1 that differs from its slider")
        b.eval("document.getElementById('opt-coupling').click()")
        compare_with_tool(b, tool, ["--no-coupling"] + args, "same, coupling off")
        b.eval("document.getElementById('opt-coupling').click()")
        b.eval("document.getElementById('opt-symmetry').click()")
        check(b.eval("document.getElementById('pep-1.1R').disabled"), "symmetry on locks the right side")

        # --- presets, intensity, blend ---
        names = b.eval("[...document.getElementById('preset-a').options].map(o => o.textContent)")
        check(names[:2] == ["neutral", "joy"] and len(names) >= 8, f"presets listed: {names}")
        check_row_choices(b, table_expression_names(), "the shipped tables")
        joy = names.index("joy")
        set_control(b, "preset-a", joy, "input")
        set_control(b, "preset-b", 0, "input")
        set_control(b, "preset-weight", 0)
        set_control(b, "preset-intensity", 60)
        compare_with_tool(b, tool, ["--preset", "joy@0.6"], "preset joy at intensity 0.6")
        line = check_script_line(b, script_check, "joy at 0.6")
        check(line.startswith("expr joy 0.6 "), f"a preset exports as an expr line: {line!r}")
        set_control(b, "preset-intensity", 100)
        compare_with_tool(b, tool, ["--preset", "joy"], "preset joy")
        set_control(b, "preset-a", names.index("anger"), "input")
        set_control(b, "preset-b", names.index("fear"), "input")
        set_control(b, "preset-weight", 35)
        set_control(b, "preset-intensity", 80)
        compare_with_tool(b, tool, page_command(b, tool), "blend anger/fear 0.35 at 0.8, via the page's command")
        line = check_script_line(b, script_check, "blend")
        check(line.startswith("blend anger fear 0.35 0.8 "), f"a blend exports as a blend line: {line!r}")
        set_box(b, "pep-3.4-value", "0.12345")
        check_script_line(b, script_check, "blend, then 3.4 edited by hand")

        # --- exports for the firmware: a serial-demo script line and a tables row ---
        b.eval("document.getElementById('export-name').value = 'editor_test'; "
               "document.getElementById('export-name').dispatchEvent(new Event('input'))")
        row = b.eval("document.getElementById('export-row').value")
        script = b.eval("document.getElementById('export-script').value")
        check(row.startswith("editor_test") or ",editor_test," in row, f"tables row names the preset: {row!r}")
        with open(os.path.join(out_dir, "row.csv"), "w") as f:
            f.write(row.rstrip("\n") + "\n")
        with open(os.path.join(out_dir, "row.fap"), "w") as f:
            f.write(export_fap(b))
        with open(os.path.join(out_dir, "script.txt"), "w") as f:
            f.write(script.rstrip("\n") + "\n")

        # --- a state too long for one script line: the page says so, and the demo's parser agrees ---
        for label in ["1.1", "1.2", "1.3", "2.1", "2.2", "2.3", "3.1", "3.2", "3.3", "3.4", "4.1", "4.2"]:
            set_box(b, f"pep-{label}{'L' if label < '3' else ''}-value", "-0.1234")
        line = b.eval("document.getElementById('export-script').value")
        note = b.eval("document.getElementById('export-script-note').textContent")
        r = subprocess.run([script_check, line], capture_output=True, text=True, timeout=120)
        check(len(line) > 120 and "longer than the 120 characters" in note and r.returncode != 0,
              f"a {len(line)}-character script line is flagged, and the demo's parser refuses it")

        # --- import .fap files and step through them (Xface sample; CRLF/comments/floats/huge values) ---
        for path in [os.path.join(shared, "data", "fap", "xface", "joy.fap"),
                     os.path.join(shared, "data", "fap", "crystal-ttvs", "interpolation_emot.fap"),
                     os.path.abspath("tests/data/greta_single.fap"),    # 69 mask tokens, FAP 1/2 single
                     os.path.abspath("tests/data/standard_fap12.fap"),  # FAP 1/2 as 4 and 6 values
                     os.path.abspath("tests/data/sparse.fap")]:         # out of order, gap, duplicate
            if not check(os.path.exists(path), f"sample file {path}"):
                continue
            frames = read_fap_frames(path)
            if path.endswith("sparse.fap"):  # the reference reader, checked by hand on this file
                check(frames == [{3: 100, 4: 7}, {3: 60}, {}, {3: 5}],
                      "sparse.fap by hand: frame 1's second record wins, frame 2 (a gap) is empty")
            b.call("DOM.enable")
            doc = b.call("DOM.getDocument")
            node = b.call("DOM.querySelector", nodeId=doc["root"]["nodeId"], selector="#import-file")
            b.call("DOM.setFileInputFiles", files=[path], nodeId=node["nodeId"])
            b.wait_for("document.body.classList.contains('importing')", "the import")
            name = os.path.basename(path)
            check(b.eval("Number(document.getElementById('import-frame').max)") == len(frames) - 1,
                  f"import {name}: {len(frames)} frames")
            limits = fap_limits()
            for k in sorted({0, 1, len(frames) // 2, len(frames) - 1} & set(range(len(frames)))):
                set_control(b, "import-frame", k)
                table = page_table(b)
                want = {n: max(limits[n][0], min(limits[n][1], v)) for n, v in frames[k].items() if n >= 3}
                check(table == want, f"import {name}: frame {k}'s FAPs on the page == the file's (clamped to the FAP ranges)")
            b.eval("document.getElementById('import-close').click()")
            check(not b.eval("document.body.classList.contains('importing')"), "back to the PEPs")


def table_expression_names(csv_path="tables/expressions.csv"):
    """The names of tables/expressions.csv's rows, in id order (rows 0..7: the paper's)."""
    with open(csv_path) as f:
        rows = [l.split(",") for l in f if l[:1].isdigit()]
    assert [int(r[0]) for r in rows] == list(range(len(rows))), "ids 0, 1, ... in order"
    return [r[1] for r in rows]


def check_row_choices(b, names, what):
    """The tables-row choices: a new preset at the next free id, then "replace" for the user presets
    only (ids 8..): the generator refuses a row that replaces one of the paper's 8."""
    want = [f"new preset, id {len(names)}"] + [f"replace id {i} ({names[i]})" for i in range(8, len(names))]
    got = b.eval("[...document.getElementById('export-row-id').options].map(o => o.textContent)")
    check(got == want, f"{what}: tables-row choices {got} == {want}")
    check(b.eval("document.getElementById('export-row-id').value") == str(len(names)),
          f"{what}: the tables row is a new preset by default (id {len(names)})")
    listed = b.eval("[...document.getElementById('preset-a').options].map(o => o.textContent)")
    check(listed == names and
          b.eval("[...document.getElementById('preset-b').options].map(o => o.textContent)") == names,
          f"{what}: both preset lists hold every row of tables/expressions.csv, in order")


def read_fap_frames(path):
    """Frames of a .fap file as {FAP: value} (integer file values; FAP 1/2 skipped)."""
    with open(path, newline="") as f:
        lines = [l.strip() for l in f.read().replace("\r\n", "\n").replace("\r", "\n").split("\n")]
    lines = [l for l in lines if l and not l.startswith("#")]
    frames = {}
    for i in range(1, len(lines) - 1, 2):
        mask, vals = lines[i].split(), lines[i + 1].split()
        flagged = [n for n in range(1, 69) if mask[n - 1] != "0"]
        low = len([n for n in flagged if n >= 3])
        greta = len(vals) - 1 == low + (1 in flagged) + (2 in flagged)  # FAP 1/2 as one value each
        k, frame = 1, {}
        for n in flagged:
            if n in (1, 2):
                k += 1 if greta else (4 if n == 1 else 6)
                continue
            x = float(vals[k])
            frame[n] = int(abs(x) + 0.5) * (1 if x >= 0 else -1)
            k += 1
        frames[int(vals[0])] = frame
    return [frames.get(i, {}) for i in range(max(frames) + 1)]


def fap_limits():
    """{FAP: (min, max)}: +-(intra_range * qp), min 0 for unidirectional FAPs (pepfap.h)."""
    out = {}
    with open("tables/fap_table.csv") as f:
        rows = [l.rstrip("\n").split(",") for l in f if l.strip() and not l.startswith("#")]
    head = rows[0]
    for r in rows[1:]:
        d = dict(zip(head, r))
        n, m = int(d["fap"]), int(d["intra_range"]) * int(d["qp"])
        out[n] = (0 if d["ub"] == "U" else -m, m)
    return out


if __name__ == "__main__":
    # `timeout` in run.sh sends SIGTERM: unwind, so the browser this started is closed too.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit("test-editor: FAIL: timed out"))
    try:
        main()
    except Exception as e:  # a broken harness is a failure, not a crash without a verdict
        FAILURES.append(f"{type(e).__name__}: {e}")
        print("FAIL", FAILURES[-1])
    if FAILURES:
        print(f"test-editor: {len(FAILURES)} check(s) failed")
        sys.exit(1)
    print("test-editor: all checks passed")
