#!/usr/bin/env python3
# SPDX-License-Identifier: Zlib
"""Independent reference model of the FBA FAP syntax, written from
ref/spec/mpeg4-fap-coding.md (sections quoted in comments) and SPEC.md, NOT from the C code.

It is the "pencil" of the golden-stream derivations in tests/golden/*.md: it prints every field
and every coder step so a reader can follow the bits, and it decodes streams the way the
reference decoder [DEC] does (stuffing filter in the 14-bit look-ahead, spec 14.6).

    fba_ref.py trace GOLDEN      print the derivation of one golden stream (see STREAMS below)
    fba_ref.py decode FILE.fba   decode a stream (plain or with plane start codes), print frames
    fba_ref.py check-rt DIR      decode the random round-trip streams of tests/roundtrip/rt_random.c
                                 and check them against the encoder's input (make test-roundtrip)
    fba_ref.py check-file SRC.fap STREAM.fba Q syntax|default|main [--integrity] [--flagged] [--lr]
                                 a shared .fap file and its `pepfap encode --quant Q` stream: what a
                                 decoder shows is the file's meaning by the quantiser rule
                                 (make test-roundtrip)
    fba_ref.py compare FILE.fba FILE.fap
                                 decode FILE.fba here and compare every coded low-level FAP with
                                 FILE.fap (written by `pepfap decode`): two decoders written
                                 independently must agree on pepfap's bytes (make test-fba-ref)

The FAP table (QP, default ranges) is parsed from the spec's section 2 table itself.
"""
import os
import re
import sys

SHARED = os.environ.get("PEPFAP_SHARED", os.path.join(os.path.dirname(__file__), "../../ref"))

TOP, Q1, Q2, Q3, MAXF = 65535, 16384, 32768, 49152, 16383
MASK_INDEX = [0, 2, 18, 30, 38, 42, 47, 50, 60, 64, 68]  # spec section 4


def fap_table():
    """{fap number: (qp, intra default, inter default)} from spec section 2; ranges rounded up to
    a multiple of 60 as the decoder does (680 -> 720)."""
    text = open(os.path.join(SHARED, "spec/mpeg4-fap-coding.md")).read()
    tab = {}
    for line in text.splitlines():
        m = re.match(r"\| (\d+) \| (\w+) \| (\w+) \| (U|B) \|[^|]*\| (\d+) \| (\d+) \| (\d+)[^|]*\| (\d+) \|", line)
        if m:
            n = int(m.group(1))
            qp, intra, inter = int(m.group(6)), int(m.group(7)), int(m.group(8))
            r60 = lambda v: (v + 59) // 60 * 60
            tab[n] = (qp, r60(intra), r60(inter))
    assert len(tab) == 66, len(tab)
    return tab


FAPS = fap_table()


def lr_pairs():
    """The left/right pairs (left FAP, right FAP) from the names of spec section 2: a name with an
    'l' part (_l_, _l, _lm) and the same name with 'r' in its place (_r_, _r, _rm)."""
    text = open(os.path.join(SHARED, "spec/mpeg4-fap-coding.md")).read()
    names = {}
    for line in text.splitlines():
        m = re.match(r"\| (\d+) \| (\w+) \| (\w+) \| (U|B) \|", line)
        if m:
            names[m.group(2)] = int(m.group(1))
    pairs = []
    for name, n in names.items():
        parts = name.split("_")
        for i, t in enumerate(parts):
            if t in ("l", "lm"):
                other = "_".join(parts[:i] + ["r" if t == "l" else "rm"] + parts[i + 1:])
                if other in names:
                    pairs.append((n, names[other]))
    return sorted(pairs)


LR_PAIRS = lr_pairs()


# ---- bit writer -------------------------------------------------------------------------------
class Writer:
    def __init__(self, log):
        self.bits = []
        self.zero_run = 0
        self.log = log

    def raw(self, value, n, what):
        b = [(value >> (n - 1 - i)) & 1 for i in range(n)]
        self.bits += b
        if self.log is not None:
            self.log.append("raw   %-28s %s" % (what, "".join(map(str, b))))

    def coded(self, b):  # spec 6.4 put_coded_bit
        out = []
        if self.zero_run == 22:
            self.bits.append(1)
            out.append("(stuff 1)")
            self.zero_run = 0
        self.bits.append(b)
        out.append(str(b))
        self.zero_run = self.zero_run + 1 if b == 0 else 0
        return " ".join(out)

    def next_start_code(self, what="next_start_code"):  # spec 5.2
        n = 8 - len(self.bits) % 8
        self.raw((1 << (n - 1)) - 1, n, what)

    def bytes(self):
        b = self.bits + [0] * (-len(self.bits) % 8)
        return bytes(int("".join(map(str, b[i:i + 8])), 2) for i in range(0, len(b), 8))


class ArithEnc:  # spec 6.2 / 6.3
    def __init__(self, w):
        self.w = w
        self.low, self.high, self.pending = 0, TOP, 0
        w.zero_run = 0

    def emit(self, b):
        s = [self.w.coded(b)]
        for _ in range(self.pending):
            s.append(self.w.coded(1 - b))
        self.pending = 0
        return " ".join(s)

    def encode(self, cumul, k, what):
        length = self.high - self.low + 1
        old = (self.low, self.high)
        self.high = self.low - 1 + (length * cumul[k]) // cumul[0]
        self.low = self.low + (length * cumul[k + 1]) // cumul[0]
        steps = []
        while True:
            if self.high < Q2:
                steps.append("emit0[" + self.emit(0) + "]")
            elif self.low >= Q2:
                steps.append("emit1[" + self.emit(1) + "]")
                self.low -= Q2
                self.high -= Q2
            elif self.low >= Q1 and self.high < Q3:
                self.pending += 1
                steps.append("pend")
                self.low -= Q1
                self.high -= Q1
            else:
                break
            self.low = 2 * self.low
            self.high = 2 * self.high + 1
        if self.w.log is not None:
            self.w.log.append("sym   %-28s k=%d of n=%d (cumul[k]=%d cumul[k+1]=%d total=%d) "
                              "low,high %d,%d -> len %d -> %d,%d  %s" % (
                                  what, k, len(cumul) - 1, cumul[k], cumul[k + 1], cumul[0],
                                  old[0], old[1], length,
                                  self.low, self.high, " ".join(steps) or "(no shift)"))

    def flush(self):
        self.pending += 1
        b = 0 if self.low < Q1 else 1
        s = self.emit(b)
        if self.w.log is not None:
            self.w.log.append("flush low=%d %s -> %s ; trailing coded zeros z=%d" % (
                self.low, "< q1: emit 0" if b == 0 else ">= q1: emit 1", s, self.w.zero_run))
        z = self.w.zero_run
        self.low, self.high = 0, TOP
        return z


def uniform(n):
    return [n - j for j in range(n + 1)]


def quant(x, step):  # spec 8.3
    if step == 0:
        return x
    h = step // 2
    if abs(x) <= h:
        return 0
    lv = (abs(x) + h) // step
    return -lv if x < 0 else lv


class Model:  # dense inter table, spec 7
    def __init__(self, n):
        self.cumul = uniform(n)

    def update(self, k):
        c = self.cumul
        n = len(c) - 1
        if c[0] == MAXF:
            freq = [c[j] - c[j + 1] for j in range(n)]
            freq = [(f + 1) // 2 for f in freq]
            for j in range(n - 1, -1, -1):
                c[j] = c[j + 1] + freq[j]
        for j in range(k + 1):
            c[j] += 1


def sub_range(sub, q, inter):  # spec 5.6 with the decoder's B (14.3)
    if sub in (0, 1):
        top = 14
    elif sub in (3, 5):
        top = 6
    else:
        top = 63 if q == 0 else (63 + q // 2) // q
    return (-top if inter else 0), top


# ---- encoder: the subset of SPEC.md -----------------------------------------------------------
class Encoder:
    """frames: dicts {fap number: value} plus optional 'viseme': (s1, s2, blend, def) and
    'expression': (s1, i1, s2, i2, init_face, def)."""

    def __init__(self, q=1, rate=25, start_codes=False, inter_v=None, log=None, intra_codes=None):
        self.q, self.rate, self.sc, self.inter_v = q, rate, start_codes, inter_v
        # intra_codes: {fap: (max code, min code)}, sent as intra max/min tables (spec 5.5) in the
        # intra frames called with tables=True; the decoder holds them in between
        self.intra_codes = intra_codes
        self.w = Writer(log)
        self.w.raw(0x1BA, 32, "fba_object_start_code")
        self.recon = {}
        self.models = {}
        self.log = log

    def note(self, s):
        if self.log is not None:
            self.log.append(s)

    def ranges(self, n, inter):
        s = self.q or 1
        qp, ir, pr = FAPS[n]
        if inter:
            mag = (self.inter_v * 60 if self.inter_v is not None else pr) // s
        elif self.intra_codes is not None:
            vmax, vmin = self.intra_codes[n]
            return -(vmin * 60 // s), vmax * 60 // s
        else:
            mag = ir // s
        return -mag, mag

    def frame(self, f, intra, tables=True):
        w = self.w
        faps = sorted(k for k in f if isinstance(k, int))
        mask = set(faps) | ({1} if "viseme" in f else set()) | ({2} if "expression" in f else set())
        self.note("--- frame (%s), starts at bit %d" % ("intra" if intra else "inter", len(w.bits)))
        if self.sc:
            w.next_start_code()
            w.raw(0x1BB, 32, "fba_object_plane_start_code")
        w.raw(1 if intra else 0, 1, "is_intra")
        w.raw(1, 2, "fba_object_mask (FAP)")
        if intra:
            # SPEC.md 4.1: with the intra tables sent only in some frames (table_period), the
            # frame rate goes with them
            rate = 1 if self.intra_codes is None or tables else 0
            w.raw(rate, 1, "is_frame_rate")
            if rate:
                w.raw(self.rate, 8, "frame_rate")
                w.raw(0, 4, "seconds")
                w.raw(0, 1, "frequency_offset")
            w.raw(0, 1, "is_time_code")
        w.raw(0, 1, "skip_frames")
        if intra:
            w.raw(self.q, 5, "fap_quant")
            for g in range(1, 11):
                idx = range(MASK_INDEX[g - 1], MASK_INDEX[g])
                cnt = sum(1 for i in idx if i + 1 in mask)
                t = 0 if cnt == 0 else (3 if cnt == len(idx) else 1)
                w.raw(1, 1, "marker_bit (group %d)" % g)
                w.raw(t, 2, "fap_mask_type (group %d)" % g)
                if t == 1:
                    v = 0
                    for i in idx:
                        v = 2 * v + (1 if i + 1 in mask else 0)
                    w.raw(v, len(idx), "group_mask (group %d)" % g)
            w.raw(0, 1, "suggested_gender")
            w.raw(0, 1, "coding_type")
            p = 1 if self.inter_v is not None else 0
            it = 1 if self.intra_codes is not None and tables else 0
            w.raw(it, 1, "is_i_new_max")
            w.raw(it, 1, "is_i_new_min")
            w.raw(p, 1, "is_p_new_max")
            w.raw(p, 1, "is_p_new_min")
            if it:
                for t, which in ((0, "intra max"), (1, "intra min")):
                    j = 0
                    for i in range(2, 68):
                        if i in MASK_INDEX:
                            j = 0
                        if j % 4 == 0:
                            w.raw(1, 1, "marker (%s, FAP %d)" % (which, i + 1))
                        if i + 1 in mask:
                            w.raw(self.intra_codes[i + 1][t], 5, "%s FAP %d" % (which, i + 1))
                        j += 1
            if p:
                for which in ("inter max", "inter min"):
                    j = 0
                    for i in range(2, 68):
                        if i in MASK_INDEX:
                            j = 0
                        if j % 4 == 0:
                            w.raw(1, 1, "marker (%s, FAP %d)" % (which, i + 1))
                        if i + 1 in mask:
                            w.raw(self.inter_v, 5, "%s FAP %d" % (which, i + 1))
                        j += 1
            self.models = {}
        zs = []
        if "viseme" in f or "expression" in f:
            for key, subs in (("viseme", (0, 1, 2)), ("expression", (3, 4, 5, 6))):
                if key not in f:
                    continue
                vals = f[key]
                ae = ArithEnc(w)
                self.note("segment %s" % key)
                for pos, sub in enumerate(subs):
                    lo, hi = sub_range(sub, self.q, not intra)
                    step = self.q if sub in (2, 4, 6) else 0
                    v = vals[pos]
                    if intra:
                        lv = quant(v, step)
                    else:
                        lv = quant(v - self.recon[("s", sub)], step)
                    self.recon[("s", sub)] = (self.recon.get(("s", sub), 0) if not intra else 0) + (lv * step if step else lv)
                    n = hi - lo + 1
                    if intra:
                        cm = uniform(n)
                        self.models[("s", sub)] = Model(n) if False else None
                    else:
                        m = self.models.setdefault(("s", sub), Model(n))
                        cm = m.cumul
                    ae.encode(cm, lv - lo, "sub %d value %d level %d" % (sub, v, lv))
                    if not intra:
                        self.models[("s", sub)].update(lv - lo)
                zs.append(ae.flush())
                if key == "viseme":
                    w.raw(vals[3], 1, "viseme_def")
                else:
                    w.raw(vals[4], 1, "init_face")
                    w.raw(vals[5], 1, "expression_def")
        ae = ArithEnc(w)
        self.note("segment low-level")
        for n in faps:
            qp = FAPS[n][0]
            step = qp * self.q
            lo, hi = self.ranges(n, not intra)
            x = f[n]
            if intra:
                lv = quant(x, step)
                self.recon[n] = lv * step if step else lv
                sym = lv - lo
                cm = uniform(hi - lo + 1)
            else:
                d = x - self.recon[n]
                lv = quant(d, step)
                self.recon[n] += lv * step if step else lv
                sym = lv - lo
                m = self.models.setdefault(n, Model(hi - lo + 1))
                cm = m.cumul
            assert lo <= lv <= hi
            ae.encode(cm, sym, "FAP %d value %d level %d" % (n, x, lv))
            if not intra:
                self.models[n].update(sym)
        zs.append(ae.flush())
        return zs

    def end(self):
        self.w.next_start_code()
        self.w.raw(0x1B1, 32, "end code")
        return self.w.bytes()


# ---- decoder in the manner of [DEC] ----------------------------------------------------------
class Reader:
    def __init__(self, data):
        self.bits = [(byte >> (7 - i)) & 1 for byte in data for i in range(8)]
        self.pos = 0
        self.zero_run = 0

    def raw(self, n):
        v = 0
        for _ in range(n):
            v = 2 * v + self.bits[self.pos]
            self.pos += 1
        return v

    def coded(self):  # spec 6.4 get_coded_bit
        b = self.raw(1)
        if self.zero_run == 22:
            if b != 1:
                raise ValueError("stuffing violation at bit %d" % self.pos)
            b = self.raw(1)
            self.zero_run = 1 if b == 0 else 0
        else:
            self.zero_run = self.zero_run + 1 if b == 0 else 0
        return b

    def peek_aligned32(self):  # nextbits_bytealigned
        p = (self.pos | 7) + 1
        if p + 32 > len(self.bits):
            return None, p
        v = 0
        for i in range(32):
            v = 2 * v + self.bits[p + i]
        return v, p


class ArithDec:  # spec 6.5
    def __init__(self, r):
        self.r = r
        r.zero_run = 0
        self.low, self.high, self.code = 0, TOP, 0
        for _ in range(16):
            self.code = 2 * self.code + r.coded()

    def decode(self, cumul):
        length = self.high - self.low + 1
        cum = ((self.code - self.low + 1) * cumul[0] - 1) // length
        k = 1
        while cumul[k] > cum:
            k += 1
        return self._narrow(length, cumul[k - 1], cumul[k], cumul[0], k)

    def decode_uniform(self, n):
        """decode() on the uniform table of n symbols (spec 7: cumul[j] = n - j), without
        building it: the smallest k >= 1 with n - k <= cum is max(1, n - cum)."""
        length = self.high - self.low + 1
        cum = ((self.code - self.low + 1) * n - 1) // length
        k = max(1, n - cum)
        return self._narrow(length, n - k + 1, n - k, n, k)

    def _narrow(self, length, c_km1, c_k, total, k):
        self.high = self.low - 1 + (length * c_km1) // total
        self.low = self.low + (length * c_k) // total
        while True:
            if self.high < Q2:
                pass
            elif self.low >= Q2:
                self.code -= Q2
                self.low -= Q2
                self.high -= Q2
            elif self.low >= Q1 and self.high < Q3:
                self.code -= Q1
                self.low -= Q1
                self.high -= Q1
            else:
                break
            self.low = 2 * self.low
            self.high = 2 * self.high + 1
            self.code = 2 * self.code + self.r.coded()
        return k - 1

    def done(self):
        self.r.pos -= 14  # spec 6.6


def crc16(data):  # CRC-16/CCITT-FALSE (SPEC.md 6): poly 0x1021, init 0xFFFF, no reflection
    c = 0xFFFF
    for b in data:
        c ^= b << 8
        for _ in range(8):
            c = ((c << 1) ^ 0x1021) if c & 0x8000 else c << 1
            c &= 0xFFFF
    return c


def decode(data, integrity=False, info=None):
    """Yields (is_intra, {fap: value}) for every frame; plain and start-code streams, and
    (integrity=True) the integrity frames of SPEC.md 6: plane start code, frame, '1' stuffing to
    the byte boundary (at least one bit), CRC-16 of everything from the start code on.
    info, a dict, receives 'fap_quant' of the last intra frame."""
    r = Reader(data)
    assert r.raw(32) in (0x1BA, 0x101), "no object start code"
    assert crc16(b"123456789") == 0x29B1
    q = None
    mask = set()
    ranges = {}
    recon = {}
    models = {}
    while True:
        if integrity:
            assert r.pos % 8 == 0, "integrity frame not byte-aligned"
            v = r.raw(32)
            if v == 0x1B1:
                return
            assert v == 0x1BB, "integrity: no plane start code at byte %d" % (r.pos // 8 - 4)
            frame_start = r.pos // 8 - 4
        else:
            v, p = r.peek_aligned32()
            if v == 0x1B1:
                return
            if v in (0x1BB, 0x103):
                r.pos = p + 32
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
        if intra:
            q = r.raw(5)
            mask = set()
            for g in range(1, 11):
                assert r.raw(1) == 1, "marker"
                t = r.raw(2)
                idx = range(MASK_INDEX[g - 1], MASK_INDEX[g])
                if t == 3:
                    mask |= {i + 1 for i in idx}
                elif t in (1, 2):
                    for i in idx:
                        if r.raw(1):
                            mask.add(i + 1)
            r.raw(1)
            assert r.raw(1) == 0
            flags = [r.raw(1) for _ in range(4)]
            s = q or 1
            if not ranges:
                for n, (qp, ir, pr) in FAPS.items():
                    ranges[n] = [ir // s, -(ir // s), pr // s, -(pr // s)]
            for t in range(4):
                if not flags[t]:
                    continue
                j = 0
                for i in range(2, 68):
                    if i in MASK_INDEX:
                        j = 0
                    if j % 4 == 0:
                        assert r.raw(1) == 1, "table marker"
                    if i + 1 in mask:
                        vv = r.raw(5) * 60 // s
                        ranges[i + 1][t] = vv if t % 2 == 0 else -vv
                    j += 1
            models = {}
        out = {}
        for key, subs in ((1, (0, 1, 2)), (2, (3, 4, 5, 6))):
            if key not in mask:
                continue
            ad = ArithDec(r)
            vals = []
            for sub in subs:
                lo, hi = sub_range(sub, q, not intra)
                step = q if sub in (2, 4, 6) else 0
                n = hi - lo + 1
                if intra:
                    lv = ad.decode_uniform(n) + lo
                    recon[("s", sub)] = lv * step if step else lv
                else:
                    m = models.setdefault(("s", sub), Model(n))
                    k = ad.decode(m.cumul)
                    m.update(k)
                    lv = k + lo
                    recon[("s", sub)] += lv * step if step else lv
                vals.append(recon[("s", sub)])
            ad.done()
            vals += [r.raw(1)] if key == 1 else [r.raw(1), r.raw(1)]
            out["viseme" if key == 1 else "expression"] = tuple(vals)
        ad = ArithDec(r)
        for n in range(3, 69):
            if n not in mask:
                continue
            step = FAPS[n][0] * q
            if intra:
                lo, hi = ranges[n][1], ranges[n][0]
                lv = ad.decode_uniform(hi - lo + 1) + lo
                recon[n] = lv * step if step else lv
            else:
                lo, hi = ranges[n][3], ranges[n][2]
                m = models.setdefault(n, Model(hi - lo + 1))
                k = ad.decode(m.cumul)
                m.update(k)
                recon[n] += (k + lo) * step if step else (k + lo)
            out[n] = recon[n]
        ad.done()
        if integrity:
            k = 8 - r.pos % 8
            assert r.raw(k) == (1 << k) - 1, "integrity: stuffing is not all '1'"
            crc = crc16(data[frame_start:r.pos // 8])
            assert r.raw(16) == crc, "integrity: CRC mismatch"
        if info is not None:
            info["fap_quant"] = q
        yield intra, out


# ---- round trips: what a decoded frame must be, from the encoder's input (spec 8.3, 8.4) -------
def expect(x, prev, step, intra):
    """intra: dequant(quant(x)); inter (closed loop): prev + dequant(quant(x - prev))."""
    dq = lambda lv: lv * step if step else lv
    return dq(quant(x, step)) if intra else prev + dq(quant(x - prev, step))


def check_rt(directory):
    """The streams rt_random (tests/roundtrip/rt_random.c) wrote: sNNNNN.fba with sNNNNN.txt
    holding, per frame, the encoder's input (X: nudged flag, V=viseme, E=expression, n=value) and
    pepfap's decoder output (D: n=value of every coded low-level FAP). Decodes each stream here and
    checks (1) every given value decodes to the quantiser rule of expect() (nudged frames, SPEC.md
    7: within 2.5 steps), (2) pepfap decoded exactly the same values. Returns the failure count."""
    names = sorted(f[:-4] for f in os.listdir(directory) if f.endswith(".txt"))
    bad = frames = values = 0

    def fail(msg):
        nonlocal bad
        if bad < 20:
            print("check-rt: " + msg)
        bad += 1

    for name in names:
        lines = open(os.path.join(directory, name + ".txt")).read().splitlines()
        head = dict(t.split("=") for t in lines[0].split()[1:])
        q, nfr = int(head["q"]), int(head["frames"])
        data = open(os.path.join(directory, name + ".fba"), "rb").read()
        try:
            got = list(decode(data, integrity=head["integrity"] == "1"))
        except (AssertionError, IndexError, ValueError) as e:
            fail("%s: the spec model cannot decode it: %s" % (name, e))
            continue
        if len(got) == nfr + 1 and not got[-1][1] and got[-1][0]:
            got = got[:-1]  # the empty intra frame appended before the end code (SPEC.md 7)
        if len(got) != nfr:
            fail("%s: %d frames decoded, %d encoded" % (name, len(got), nfr))
            continue
        prev = {}
        for k in range(nfr):
            xs, ds = lines[1 + 2 * k].split(), lines[2 + 2 * k].split()
            nudged = xs[1] == "1"
            intra, vals = got[k]
            if head["profile"] == "0" and not intra:
                fail("%s frame %d: inter frame in an intra-only stream" % (name, k))
            ours = dict((int(a), int(b)) for a, b in (t.split("=") for t in ds[1:]))
            mine = dict((n, v) for n, v in vals.items() if isinstance(n, int))
            if ours != mine:
                diff = sorted(n for n in set(ours) | set(mine) if ours.get(n) != mine.get(n))
                fail("%s frame %d: pepfap and the spec model differ at FAPs %s (pepfap %s, model %s)" % (
                    name, k, diff[:5], [ours.get(n) for n in diff[:5]], [mine.get(n) for n in diff[:5]]))
            for t in xs[2:]:
                key, val = t.split("=")
                if key in ("V", "E"):
                    xv = [int(c) for c in val.split(",")]
                    dv = vals.get("viseme" if key == "V" else "expression")
                    if dv is None:
                        fail("%s frame %d: FAP %s not coded" % (name, k, key))
                        continue
                    subs = (0, 1, 2, 3) if key == "V" else (0, 1, 2, 3, 4, 5)
                    quantised = (2,) if key == "V" else (1, 3)
                    for j in subs:
                        if j in quantised:  # blend / intensity: step fap_quant (spec 5.6)
                            pv = prev.get((key, j), 0)
                            w = expect(xv[j], pv, q, intra)
                            ok = abs(dv[j] - xv[j]) * 2 <= 5 * max(q, 1) if nudged else dv[j] == w
                            prev[(key, j)] = dv[j]
                        else:  # selects (exact, also in inter frames) and the def bits
                            ok = dv[j] == xv[j]
                        if not ok:
                            fail("%s frame %d: %s[%d] = %d for %d" % (name, k, key, j, dv[j], xv[j]))
                    continue
                n, x = int(key), int(val)
                values += 1
                if n not in vals:
                    fail("%s frame %d: FAP %d given, not coded" % (name, k, n))
                    continue
                step = FAPS[n][0] * q
                w = expect(x, prev.get(n, 0), step, intra)
                ok = abs(vals[n] - x) * 2 <= 5 * max(step, 1) if nudged else vals[n] == w
                if not ok:
                    fail("%s frame %d (%s) FAP %d: %d, want %d (x %d, step %d)" % (
                        name, k, "I" if intra else "P", n, vals[n], w, x, step))
            for n, v in vals.items():
                if isinstance(n, int):
                    prev[n] = v
            frames += 1
    print("check-rt: %d streams, %d frames, %d values: %s" % (
        len(names), frames, values, "the spec model agrees" if bad == 0 else "%d FAILURES" % bad))
    return bad


def read_fap(path):
    """A .fap file, read leniently as ../shared/spec/fap-files-and-data.md A.5 says: blank and '#'
    lines skipped, 68 or 69 mask tokens, float values rounded to the nearest integer (ties away
    from zero), FAP 1 / FAP 2 as 4 / 6 tokens (or Greta's single token). Returns the frame rate
    and a list of {fap: value} of the flagged low-level FAPs, frame k = the record numbered k."""
    lines = [l.strip() for l in open(path, "rb").read().decode("latin-1").replace("\r", "\n").split("\n")]
    lines = [l for l in lines if l and not l.startswith("#")]
    head = lines[0].split()
    count = int(float(head[-1]))
    frames = {}
    for i in range(1, len(lines) - 1, 2):
        mask = [t == "1" for t in lines[i].split()[:68]]
        toks = lines[i + 1].split()
        k = int(toks[0])
        low = [n for n in range(3, 69) if mask[n - 1]]
        extra = len(toks) - 1 - len(low)
        skip = extra if extra in (0, 4 * mask[0] + 6 * mask[1], mask[0] + mask[1]) else None
        assert skip is not None, "%s: record %d: %d values for the mask" % (path, k, len(toks) - 1)
        vals = toks[1 + skip:]
        rnd = lambda v: int(abs(v) + 0.5) * (1 if v >= 0 else -1)
        frames[k] = dict((n, rnd(float(v))) for n, v in zip(low, vals))
    n = max(max(frames) + 1, 0) if frames else 0
    return float(head[-2]), [frames.get(k, {}) for k in range(n)], count


UNIDIRECTIONAL = (3, 14, 41, 42, 47)  # spec section 2, U column


def check_file(src, stream, q, clamp, integrity=False, meaning="xface", lr=False):
    """A shared .fap file and its encoding by `pepfap encode --quant q`: after every frame, what a
    decoder shows (spec 5.7: coded FAPs take their decoded value, the others keep theirs, 0 before
    the first one) is the file's frame in its Xface meaning (A.5 rule 8: unflagged = 0), each value
    t as the quantiser puts it: a FAP coded in the frame decodes to expect(t) (spec 8.3 / 8.4,
    exact), or, where t lies exactly half-way between two multiples of the step, to the other one
    (the syntax allows both; `pepfap encode` chooses, SPEC.md 4.3); a FAP not coded shows a value within half a step of t (exact at q 0). t is the file's
    value clamped only as `clamp` says:
      'syntax':  to what the syntax can code (range code 31: +-(1860 / s) levels): issue 10 says
                 never to clamp anything else;
      'default': to the decoder's default intra range, +-(R60 / s) levels (spec 2, 5.5): the
                 encoder's --builtin-ranges mode;
      'main':    as 'default', unidirectional FAPs also at >= 0 (pepfap_fap_limits): the encoder
                 and reader before issue 10.
    A value moved by one to two steps (an encoder's nudge, SPEC.md 7) counts as a nudge: at most
    one per frame, within 2.5 steps.
    meaning='flagged' checks less (pepfap's encoder before issue 10, which did not keep the Xface
    meaning): every FAP the frame flags is coded there and decodes as above; uncoded FAPs are not
    checked.
    lr=True: what is shown includes the reference decoder's left/right fill (spec 5.4, [DEC]
    interpolateLR: after each frame, a pair with only one side coded shows that side's value on
    both), in both readings: the copy kept in the decoder's state, or in the output only; the
    file's meaning must hold in both. Returns (failures, frames, values, nudges)."""
    rate, frames, count = read_fap(src)
    got = list(decode(open(stream, "rb").read(), integrity=integrity))
    bad = 0

    def fail(msg):
        nonlocal bad
        if bad < 10:
            print("check-file: %s q %d: %s" % (os.path.basename(src), q, msg))
        bad += 1

    if len(got) == len(frames) + 1 and not got[-1][1]:
        got = got[:-1]
    if len(got) != len(frames):
        fail("%d frames in the stream, %d in the file" % (len(got), len(frames)))
    s = q or 1

    def target(n, src_frame):  # the file's value (Xface meaning), clamped as `clamp` says
        u = FAPS[n][0] * q or 1
        if clamp == "syntax":
            hi = lo = (1860 // s) * u
        else:
            hi = lo = (FAPS[n][1] // s) * u
            if n in UNIDIRECTIONAL and clamp == "main":
                lo = 0
        return max(-lo, min(hi, src_frame.get(n, 0)))

    def fill(view, vals):  # [DEC] interpolateLR on a view of the values
        for a, b in LR_PAIRS:
            if (a in vals) != (b in vals):
                src_n, dst = (a, b) if a in vals else (b, a)
                view[dst] = view[src_n]

    state = dict((n, 0) for n in range(3, 69))  # reading A: the copy kept in the decoder state
    state_b = dict(state)                        # reading B: the copy in the output only
    values = nudges = 0
    for k, ((intra, vals), src_frame) in enumerate(zip(got, frames)):
        nudged = 0
        values += sum(1 for n in src_frame if n >= 3)
        for n in range(3, 69):
            step = FAPS[n][0] * q
            u = step or 1
            t = target(n, src_frame)
            if meaning == "flagged" and n in src_frame and n not in vals:
                fail("frame %d: FAP %d flagged in the file, not coded" % (k, n))
            if n not in vals:
                continue
            w = expect(t, state[n], step, intra)
            v = vals[n]
            if v != w and step and (2 * t) % step == 0 and ((2 * t) // step) % 2 != 0 and 2 * abs(v - t) == step:
                pass  # t half-way between two multiples: either one (pepfap encode's tie choice, SPEC.md 4.3)
            elif v != w and 2 * abs(v - t) <= 5 * u and nudged == 0:
                nudged = 1  # one value moved by a step or two
            elif v != w:
                fail("frame %d (%s) FAP %d: %d, want %d (file %s, step %d)" % (
                    k, "I" if intra else "P", n, v, w, src_frame.get(n, "unflagged"), step))
            state[n] = state_b[n] = v
        views = [("decoder", state)]
        if lr:
            out_b = dict(state_b)
            fill(out_b, vals)
            fill(state, vals)
            views = [("left/right copy kept", state), ("left/right copy in the output only", out_b)]
        if meaning == "xface":
            for n in range(3, 69):
                if n in vals:
                    continue
                step = FAPS[n][0] * q
                t = target(n, src_frame)
                for reading, view in views:
                    if 2 * abs(view[n] - t) > step:
                        fail("frame %d FAP %d not coded: shows %d (%s), the file says %s (step %d)" % (
                            k, n, view[n], reading, src_frame.get(n, "unflagged = 0"), step))
        nudges += nudged
    return bad, len(got), values, nudges


# ---- the golden streams -----------------------------------------------------------------------
def golden(name, log):
    if name == "intra2":  # one intra frame, FAP 3 = 250 and FAP 19 = -37, fap_quant 1, plain
        e = Encoder(q=1, log=log)
        e.frame({3: 250, 19: -37}, True)
    elif name == "inter2":  # intra + 2 inter frames, FAP 3 only, built-in inter range code 1
        e = Encoder(q=1, inter_v=1, log=log)
        e.frame({3: 250}, True)
        e.frame({3: 262}, False)
        e.frame({3: 262}, False)
    elif name == "expr":  # FAP 2 expression segment + FAP 3, fap_quant 2, plain
        e = Encoder(q=2, log=log)
        e.frame({3: 100, "expression": (1, 40, 6, 21, 1, 0)}, True)
    elif name == "stuff":  # coded zero run: FAP 3, 4, 5 at the top of their intra ranges (the last symbol owns [0, 1))
        e = Encoder(q=1, log=log)
        e.frame({3: 4320, 4: 1200, 5: 3720}, True)
    elif name == "fwlink":  # SPEC.md 4.5/4.6: intra-only q8, PEP-fitted intra tables every 2nd frame, left sides only
        e = Encoder(q=8, log=log, intra_codes={3: (2, 0), 19: (18, 8), 23: (8, 8)})
        e.frame({3: 450, 19: 300, 23: -60000}, True, tables=True)
        e.frame({3: 200, 19: 1050, 23: 30000}, True, tables=False)
        e.frame({3: 0, 19: -450, 23: 60000}, True, tables=True)
    elif name == "sc":  # the intra2 frame with plane start codes
        e = Encoder(q=1, start_codes=True, log=log)
        e.frame({3: 250, 19: -37}, True)
    else:
        raise SystemExit("unknown golden stream " + name)
    return e.end()


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "trace":
        log = []
        data = golden(sys.argv[2], log)
        print("\n".join(log))
        print("bytes (%d): %s" % (len(data), " ".join("%02X" % b for b in data)))
        for intra, vals in decode(data):
            print("decoded:", "I" if intra else "P", vals)
    elif len(sys.argv) == 3 and sys.argv[1] == "decode":
        for intra, vals in decode(open(sys.argv[2], "rb").read()):
            print("I" if intra else "P", " ".join("%s=%s" % kv for kv in sorted(vals.items(), key=str)))
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        ours = list(decode(open(sys.argv[2], "rb").read()))
        lines = [l.split() for l in open(sys.argv[3]).read().splitlines() if l.strip()]
        count = int(lines[0][3])
        bad = 0
        if count < len(ours):
            print("compare: %s has %d frames, the stream %d" % (sys.argv[3], count, len(ours)))
            bad += 1
        for k, (intra, vals) in enumerate(ours[:count]):
            mask, values = lines[1 + 2 * k], lines[2 + 2 * k]
            flagged = [n for n in range(1, 69) if mask[n - 1] == "1"]
            theirs = dict(zip(flagged, (int(v) for v in values[1:])))
            for n, v in vals.items():
                if isinstance(n, int) and n >= 3 and theirs.get(n) != v:
                    if bad < 10:
                        print("compare: frame %d FAP %d: reference %d, pepfap %s" % (k, n, v, theirs.get(n)))
                    bad += 1
        print("compare: %d frames, %s" % (len(ours), "agree" if bad == 0 else "%d differences" % bad))
        sys.exit(1 if bad else 0)
    elif len(sys.argv) == 3 and sys.argv[1] == "check-rt":
        sys.exit(1 if check_rt(sys.argv[2]) else 0)
    elif len(sys.argv) >= 6 and sys.argv[1] == "check-file":
        bad, nfr, nval, nudges = check_file(sys.argv[2], sys.argv[3], int(sys.argv[4]), sys.argv[5],
                                            integrity="--integrity" in sys.argv[6:],
                                            meaning="flagged" if "--flagged" in sys.argv[6:] else "xface",
                                            lr="--lr" in sys.argv[6:])
        print("check-file: %s: %d frames, %d values, %d nudged frames: %s" % (
            os.path.basename(sys.argv[2]), nfr, nval, nudges, "agree" if not bad else "%d FAILURES" % bad))
        sys.exit(1 if bad else 0)
    else:
        raise SystemExit(__doc__)


if __name__ == "__main__":
    main()
