#!/usr/bin/env python3
# SPDX-License-Identifier: Zlib
"""Where the bits of an FBA stream go (issue 10): decodes FILE.fba with the spec model
tests/golden/fba_ref.py (independent of the C encoder) and charges every bit to a category.

    fba_breakdown.py FILE.fba [FRAMES]     bits per frame by category (FRAMES: divide by this
                                           many source frames; default: the decoded frames)
    fba_breakdown.py --md NAME SETTING FILE.fba FRAMES
                                           the same as one Markdown row (bench/fba_bits.c)

Categories: start codes and their next_start_code stuffing; inter header (0 01 0); intra header
(the fixed fields, the masks); range tables (flags, markers, codes); intra values (ideal:
log2 n per symbol, uniform); inter values (ideal: -log2 p under the adaptive model, spec 7);
segment overhead (the arithmetic coder's real bits minus the ideal ones: flush, rounding,
stuffing); viseme/expression def bits; the end code with its stuffing.
"""
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../tests/golden"))
import fba_ref as R  # noqa: E402


def breakdown(data):
    r = R.Reader(data)
    cat = {}
    add = lambda k, v: cat.__setitem__(k, cat.get(k, 0) + v)
    assert r.raw(32) in (0x1BA, 0x101)
    add("object start", 32)
    q = None
    mask = set()
    ranges = {}
    recon = {}
    models = {}
    nframes = nintra = 0
    while True:
        p0 = r.pos
        v, p = r.peek_aligned32()
        if v == 0x1B1:
            add("end code", p + 32 - p0)
            break
        if v in (0x1BB, 0x103):
            r.pos = p + 32
            add("start codes", r.pos - p0)
        h0 = r.pos
        intra = r.raw(1)
        assert r.raw(2) == 1
        if intra:
            if r.raw(1):
                r.raw(13)
            if r.raw(1):
                r.raw(18)
        if r.raw(1):
            while r.raw(4) == 15:
                pass
        nframes += 1
        if intra:
            nintra += 1
            q = r.raw(5)
            m0 = r.pos
            mask = set()
            for g in range(1, 11):
                assert r.raw(1) == 1
                t = r.raw(2)
                idx = range(R.MASK_INDEX[g - 1], R.MASK_INDEX[g])
                if t == 3:
                    mask |= {i + 1 for i in idx}
                elif t in (1, 2):
                    for i in idx:
                        if r.raw(1):
                            mask.add(i + 1)
            add("intra mask", r.pos - m0)
            r.raw(1)
            assert r.raw(1) == 0
            add("intra header", r.pos - h0 - (r.pos - m0))
            t0 = r.pos
            flags = [r.raw(1) for _ in range(4)]
            s = q or 1
            if not ranges:
                for n, (qp, ir, pr) in R.FAPS.items():
                    ranges[n] = [ir // s, -(ir // s), pr // s, -(pr // s)]
            for t in range(4):
                if not flags[t]:
                    continue
                j = 0
                tt0 = r.pos
                for i in range(2, 68):
                    if i in R.MASK_INDEX:
                        j = 0
                    if j % 4 == 0:
                        assert r.raw(1) == 1
                    if i + 1 in mask:
                        vv = r.raw(5) * 60 // s
                        ranges[i + 1][t] = vv if t % 2 == 0 else -vv
                    j += 1
                add(("intra max", "intra min", "inter max", "inter min")[t] + " table", r.pos - tt0)
            add("range tables", r.pos - t0)
            add("tables sent", sum(flags))
            models = {}
        else:
            add("inter header", r.pos - h0)
        for key, subs in ((1, (0, 1, 2)), (2, (3, 4, 5, 6))):
            if key not in mask:
                continue
            s0 = r.pos
            ad = R.ArithDec(r)
            ideal = 0.0
            for sub in subs:
                lo, hi = R.sub_range(sub, q, not intra)
                step = q if sub in (2, 4, 6) else 0
                n = hi - lo + 1
                if intra:
                    lv = ad.decode_uniform(n) + lo
                    ideal += math.log2(n)
                    recon[("s", sub)] = lv * step if step else lv
                else:
                    m = models.setdefault(("s", sub), R.Model(n))
                    k = ad.decode(m.cumul)
                    ideal += math.log2(m.cumul[0] / (m.cumul[k] - m.cumul[k + 1]))
                    m.update(k)
                    recon[("s", sub)] += (k + lo) * step if step else (k + lo)
            ad.done()
            add("intra values" if intra else "inter values", ideal)
            add("segment overhead", r.pos - s0 - ideal)
            d0 = r.pos
            r.raw(1) if key == 1 else (r.raw(1), r.raw(1))
            add("def bits", r.pos - d0)
        s0 = r.pos
        ad = R.ArithDec(r)
        ideal = 0.0
        for n in range(3, 69):
            if n not in mask:
                continue
            step = R.FAPS[n][0] * q
            if intra:
                lo, hi = ranges[n][1], ranges[n][0]
                lv = ad.decode_uniform(hi - lo + 1) + lo
                ideal += math.log2(hi - lo + 1)
                recon[n] = lv * step if step else lv
            else:
                lo, hi = ranges[n][3], ranges[n][2]
                m = models.setdefault(n, R.Model(hi - lo + 1))
                k = ad.decode(m.cumul)
                ideal += math.log2(m.cumul[0] / (m.cumul[k] - m.cumul[k + 1]))
                m.update(k)
                recon[n] += (k + lo) * step if step else (k + lo)
        ad.done()
        add("intra values" if intra else "inter values", ideal)
        add("segment overhead", r.pos - s0 - ideal)
        add("masked FAPs (intra frames)" if intra else "masked FAPs (inter frames)", len(mask))
    cat["frames"], cat["intra frames"] = nframes, nintra
    return cat


MD_KEYS = ("start codes", "intra header", "intra mask", "range tables", "intra values", "inter header",
           "inter values", "segment overhead", "def bits")


def md_row(name, setting, data, nframes):
    """One Markdown row: bits per source frame by category, the object start and end code apart."""
    cat = breakdown(data)
    per = lambda k: cat.get(k, 0) / nframes
    cells = ["%.1f" % per(k) for k in MD_KEYS]
    ends = (cat.get("object start", 0) + cat.get("end code", 0)) / nframes
    total = sum(per(k) for k in MD_KEYS) + ends
    print("| %s | %s | %d | %s | %.1f | %.1f |" % (name, setting, cat["intra frames"], " | ".join(cells), ends, total))


def main():
    if len(sys.argv) == 6 and sys.argv[1] == "--md":  # --md NAME SETTING FILE.fba FRAMES
        md_row(sys.argv[2], sys.argv[3], open(sys.argv[4], "rb").read(), int(sys.argv[5]))
        return
    if len(sys.argv) not in (2, 3):
        print(__doc__)
        sys.exit(2)
    data = open(sys.argv[1], "rb").read()
    cat = breakdown(data)
    n = int(sys.argv[2]) if len(sys.argv) == 3 else cat["frames"]
    total = 0.0
    print("%s: %d frames (%d intra), %d bytes" % (os.path.basename(sys.argv[1]), cat["frames"],
                                                  cat["intra frames"], len(data)))
    for k in ("start codes", "intra header", "intra mask", "range tables", "intra values",
              "inter header", "inter values", "segment overhead", "def bits"):
        if k in cat:
            total += cat[k]
            print("  %-18s %8.1f bits  %6.1f bits/frame" % (k, cat[k], cat[k] / n))
    print("  %-18s %8.1f bits  %6.1f bits/frame (object start and end code not counted: %d)" %
          ("total", total, total / n, cat.get("object start", 0) + cat.get("end code", 0)))
    print("  tables: " + ", ".join("%s %d" % (k, cat[k]) for k in sorted(cat) if k.endswith(" table")))
    print("  tables sent %d; masked FAPs per intra frame %.1f, per inter frame %.1f" % (
        cat.get("tables sent", 0), cat.get("masked FAPs (intra frames)", 0) / max(1, cat["intra frames"]),
        cat.get("masked FAPs (inter frames)", 0) / max(1, cat["frames"] - cat["intra frames"])))


if __name__ == "__main__":
    main()
