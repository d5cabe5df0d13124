#!/usr/bin/env python3
# SPDX-License-Identifier: Zlib
"""Independent check of the fidelity bound (issue 17): the best Pearson r and sign agreement the
PEP -> FAP model can reach against the authors' lab targets, per preset, under each set of
constraints. Pure Python (no numpy), and independent of the C code and of tables/*.csv: the
model's structure (Table 2 membership, Table 1 signs, Table 3 pairs, Table 4 rows, PEP 1.3's
0.9008 / 0.7584) is written out below from ../shared/paper/README.md, and the lab file is parsed
here. The C side (calib_bound() in tools/pepfap/calib.c, `pepfap fidelity --bound`) reads the
tables and solves the inner problems by golden-section search; this file solves them exactly
(each inner problem is a convex piecewise quadratic in one variable).

The bound. r is scale-free, so the best r of one preset over every coefficient set is the cosine
between the centred target v and the centred cone of FAP vectors the model can reach:
  r_max^2 = 1 - min_{x in K, c} |x - c 1 - v|^2 / |v|^2
K: per PEP, key FAP = k (its sign given by Table 1 and the PEP's sign, magnitude free: F(+1)/F(-1)
are free), each non-key FAP = alpha k with |alpha| <= 1 free (alpha per key sign, so free per
preset), PEP 1.3's F33/F35 fixed ratios, left = right. Given c the PEP groups separate; the outer
minimum over c is a grid search plus golden refinement. Coefficients are shared between presets
in reality; the per-preset bound ignores that, so it is an upper bound on any calibration.

Usage: bound.py LAB.fap [--json]   (prints one line per scenario and preset)
"""
import math
import sys

# ---- the paper (../shared/paper/README.md) ------------------------------------------------------
# Table 2 under option (b) (left/right instances mirror): per PEP, key FAPs (left, right) and
# non-key FAP groups (a group shares one alpha: the left FAP and its mirror).
PEPS = ["1.1", "1.2", "1.3", "2.1", "2.2", "2.3", "3.1", "3.2", "3.3", "3.4", "4.1", "4.2"]
KEYS = {"1.1": [33, 34], "1.2": [37, 38], "1.3": [31, 32], "2.1": [19, 20], "2.2": [23, 24],
        "2.3": [25, 26], "3.1": [5], "3.2": [12], "3.3": [16], "3.4": [6], "4.1": [3], "4.2": [15]}
DEPS = {"1.1": [[31, 32], [35, 36]], "1.2": [], "1.3": [[35, 36], [33, 34]], "2.1": [[21, 22]],
        "2.2": [], "2.3": [],
        "3.1": [[10], [11], [52], [57], [58], [4], [8], [9], [51], [55], [56]],
        "3.2": [[13], [59], [60]], "3.3": [[17]], "3.4": [[7], [53], [54]], "4.1": [], "4.2": []}
# Paper 4.5, PEP 1.3: F35 = -0.7584 F31; F33 = -0.9008 |F31| (the literal sign rule).
FIXED13 = {35: ("lin", -0.7584), 33: ("abs", -0.9008)}
# Table 1 via the MPEG-4 directions (the paper README's sign aid): sign of the key FAP at P = +1
# and at P = -1 (0: no room, F3 is unidirectional).
SIGN_POS = {"1.1": 1, "1.2": 1, "1.3": 1, "2.1": -1, "2.2": 1, "2.3": 1, "3.1": -1, "3.2": 1,
            "3.3": 1, "3.4": 1, "4.1": 1, "4.2": -1}
SIGN_NEG = {p: -s for p, s in SIGN_POS.items()}
SIGN_NEG["4.1"] = 0
# Table 3 primary-secondary pairs; signs: the project's reading (paper README 8.6), which the
# paper itself does not give (eq. 4 has magnitudes only).
COUPLINGS = [("1.1", "2.1", 1), ("1.3", "2.1", -1), ("2.3", "2.1", -1), ("3.3", "3.4", -1),
             ("3.1", "4.1", 1)]
# Table 4 as printed (Table 1 column order).
TABLE4 = {
    "joy":      [0.78, 0, 0, 0, 0, 0, -0.02, 0.74, -0.34, 0.34, 0, 0],
    "disgust":  [-0.74, 0.9, 0, 0, 0, 0.74, 0.08, -0.34, 0, 0, -0.04, 0],
    "anger":    [0, 1.0, -0.76, 0, 0, 0, 0.36, -0.34, 0, 0, -0.44, 0],
    "sadness":  [0, 0.28, 0.88, 0, 0, 0, 0.14, -0.82, 0, 0, -0.06, 0],
    "fear":     [0, 1.0, 0.8, 0.8, 0, 0, 0.28, -0.88, 0, 0, 0.34, 0],
    "surprise": [0.74, 0, 0, 0, 0, 0, 0.88, 0.62, 0, 0.18, -0.04, 0],
}
DRIVEN = sorted({f for p in PEPS for f in KEYS[p] + [g for grp in DEPS[p] for g in grp]})
assert len(DRIVEN) == 40

# The scenarios: (name, coupling signs free, Table 1 signs free, 1.3's numbers free, PEPs free)
SCENARIOS = [
    ("A0", False, False, False, False),  # the project's constraints (coupling signs of 8.6 too)
    ("A", True, False, False, False),    # the constraints as stated
    ("A13", True, False, True, False),   # A without 0.9008 / 0.7584
    ("B", True, True, False, False),     # A with Table 1's signs free where the data want it
    ("C", True, True, False, True),      # B with Table 4's PEPs fitted too
]


def read_lab(path):
    """The Xface .fap file: header, then per record '# name', a 68-flag mask, a value line
    (frame number, then one value per flagged FAP)."""
    with open(path) as f:
        lines = [ln.strip() for ln in f]
    out, name, i = {}, None, 1
    while i < len(lines):
        ln = lines[i]
        if ln.startswith("#"):
            name = ln[1:].strip()
            i += 1
            continue
        if not ln:
            i += 1
            continue
        mask = [int(t) for t in ln.split()]
        vals = [float(t) for t in lines[i + 1].split()]
        assert len(mask) == 68 and len(vals) == 1 + sum(mask), name
        fr, k = {}, 1
        for n in range(68):
            if mask[n]:
                fr[n + 1] = vals[k]
                k += 1
        out[name] = fr
        i += 2
    return out


def min_pwq(quads, dists, hi, zones=()):
    """min over m in [0, hi] of
         sum a (al m - b)^2                 [quads: (a, al, b)]
       + sum n max(0, B - al m)^2            [dists: (n, B) with al = 1, or (n, B, al)]
       + sum n max(0, |al m - b| - r)^2      [zones: (n, al, b, r), r >= 0]
    a convex piecewise quadratic: on each piece between breakpoints every term is (alpha m -
    beta)^2 or 0, so the piece's minimum is closed form; the least over the pieces is exact."""
    dists = [d if len(d) == 3 else (d[0], d[1], 1.0) for d in dists]
    pts = {0.0, hi}
    for n, B, al in dists:
        if al > 0 and 0.0 < B / al < hi:
            pts.add(B / al)
    for n, al, b, r in zones:
        if al != 0:
            for e in ((b + r) / al, (b - r) / al):
                if 0.0 < e < hi:
                    pts.add(e)
    pts = sorted(pts)

    def f(m):
        v = sum(a * (al * m - b) ** 2 for a, al, b in quads)
        v += sum(n * (B - al * m) ** 2 for n, B, al in dists if B - al * m > 0)
        for n, al, b, r in zones:
            z = abs(al * m - b) - r
            if z > 0:
                v += n * z * z
        return v
    best_m, best = 0.0, f(0.0)
    for lo_, hi_ in zip(pts, pts[1:]):
        mid = 0.5 * (lo_ + hi_)
        A = L = 0.0
        for a, al, b in quads:
            A += a * al * al
            L += a * al * b
        for n, B, al in dists:
            if B - al * mid > 0:
                A += n * al * al
                L += n * al * B
        for n, al, b, r in zones:
            z = al * mid - b
            if z > r:
                A += n * al * al
                L += n * al * (b + r)
            elif z < -r:
                A += n * al * al
                L += n * al * (b - r)
        m = L / A if A > 0 else lo_
        m = min(max(m, lo_), hi_)
        for cand in (m, lo_, hi_):
            v = f(cand)
            if v < best:
                best, best_m = v, cand
    return best_m, best


class Preset:
    def __init__(self, name, lab, scen):
        self.name = name
        _, cpl_free, sign_free, free13, pep_free = scen
        self.y = {n: lab.get(n, 0.0) for n in DRIVEN}
        mean = sum(self.y.values()) / 40.0
        self.v = {n: self.y[n] - mean for n in DRIVEN}
        self.v2 = sum(t * t for t in self.v.values())
        self.free13 = free13
        u = dict(zip(PEPS, TABLE4[name]))
        # reachable sign(s) of each PEP's effective value, then of its key FAP
        self.opts = {}
        for p in PEPS:
            if pep_free:
                lo, hi = -1.0, 1.0
            else:
                lo = hi = u[p]
                for pri, sec, s in COUPLINGS:
                    if sec == p and u[pri] != 0:
                        a = abs(u[pri])
                        if cpl_free:
                            lo, hi = lo - a, hi + a
                        elif s * u[pri] > 0:
                            hi += a
                        else:
                            lo -= a
            o = set()
            for side, ok in ((1, hi > 0), (-1, lo < 0)):
                if not ok:
                    continue
                sg = SIGN_POS[p] if side > 0 else SIGN_NEG[p]
                if sg == 0:
                    continue
                if sign_free and p != "4.1":
                    o |= {1, -1}
                else:
                    o.add(sg)
            # may the PEP vanish? (a coupled secondary whose value can reach 0, or a free PEP)
            zero = pep_free or lo <= 0.0 <= hi and not (lo == hi == u[p] and u[p] != 0)
            self.opts[p] = (sorted(o), zero or not o)

    def group_terms(self, p, sign, c):
        """Terms of one PEP group as a function of m = |key|: quads, dists, constants."""
        quads, dists, const = [], [], 0.0
        for n in KEYS[p]:
            quads.append((1.0, float(sign), c + self.v[n]))
        for grp in DEPS[p]:
            if p == "1.3" and not self.free13:
                kind, rho = FIXED13[grp[0]]
                al = rho * (sign if kind == "lin" else 1.0)
                for n in grp:
                    quads.append((1.0, al, c + self.v[n]))
                continue
            w = [c + self.v[n] for n in grp]
            mu = sum(w) / len(w)
            const += sum((t - mu) ** 2 for t in w)
            dists.append((float(len(grp)), abs(mu)))
        return quads, dists, const

    def solve_single(self, p, c, hi):
        """min over the PEP's options of its group's cost; returns (cost, k)."""
        idle = sum((c + self.v[n]) ** 2 for n in KEYS[p] + [g for grp in DEPS[p] for g in grp])
        best = (idle, 0.0)
        for s in self.opts[p][0]:
            q, d, k0 = self.group_terms(p, s, c)
            m, f = min_pwq(q, d, hi)
            if f + k0 < best[0]:
                best = (f + k0, s * m)
        return best

    def brows(self, c, hi):
        """PEPs 1.1 and 1.3 share F31..F36. For each sign pair: golden section over |k(1.1)| of
        the exact minimum over |k(1.3)| (jointly convex, so this is exact)."""
        faps = [31, 32, 33, 34, 35, 36]
        best = (sum((c + self.v[n]) ** 2 for n in faps), 0.0, 0.0)
        for s1 in self.opts["1.1"][0] or [0]:
            for s3 in self.opts["1.3"][0] or [0]:
                if not s3:
                    m1 = self._brow_inner(c, hi, s1, s3, None)[0] if s1 else 0.0
                    m3 = 0.0
                elif not s1:
                    m1, m3 = 0.0, self._brow_inner(c, hi, 0, s3, 0.0)[0]
                else:
                    g = (math.sqrt(5) - 1) / 2
                    a, b = 0.0, hi
                    F = lambda m: self._brow_inner(c, hi, s1, s3, m)[1]
                    x1, x2 = b - g * (b - a), a + g * (b - a)
                    f1, f2 = F(x1), F(x2)
                    for _ in range(50):
                        if f1 <= f2:
                            b, x2, f2 = x2, x1, f1
                            x1 = b - g * (b - a)
                            f1 = F(x1)
                        else:
                            a, x1, f1 = x1, x2, f2
                            x2 = a + g * (b - a)
                            f2 = F(x2)
                    m1 = x1 if f1 <= f2 else x2
                    if F(0.0) < F(m1):
                        m1 = 0.0
                    m3 = self._brow_inner(c, hi, s1, s3, m1)[0]
                f = self._brow_cost(c, s1 * m1, s3 * m3)
                if f < best[0]:
                    best = (f, s1 * m1, s3 * m3)
        return best

    def _pair(self, c, pair):
        w = [c + self.v[n] for n in pair]
        mu = sum(w) / len(w)
        return mu, sum((t - mu) ** 2 for t in w)

    def _brow_inner(self, c, hi, s1, s3, m1):
        """Exact minimum over one magnitude: over m3 given m1 (s3 != 0), or, with m1 None,
        over m1 with 1.3 idle. Returns (m, cost)."""
        (mu31, k31), (mu33, k33), (mu35, k35) = (self._pair(c, p) for p in ((31, 32), (33, 34), (35, 36)))
        const = k31 + k33 + k35
        if m1 is None:  # 1.1 alone: key F33/F34, free F31/F32 and F35/F36
            m, f = min_pwq([(2.0, float(s1), mu33)], [(2.0, abs(mu31)), (2.0, abs(mu35))], hi)
            return m, f + const
        k1 = s1 * m1
        if self.free13:
            # F31 = s3 m3 + y (|y| <= m1); F33 = k1 + y' (|y'| <= m3); F35 = y'' (|y''| <= m1 + m3)
            m, f = min_pwq([], [(2.0, abs(mu33 - k1)), (2.0, abs(mu35) - m1)],
                           hi, [(2.0, float(s3), mu31, m1)])
        else:
            # F31 = s3 m3 + y (|y| <= m1); F33 = k1 - 0.9008 m3; F35 = -0.7584 s3 m3 + y'
            m, f = min_pwq([(2.0, -0.9008, mu33 - k1)], [],
                           hi, [(2.0, float(s3), mu31, m1), (2.0, -0.7584 * s3, mu35, m1)])
        return m, f + const

    def _brow_x(self, k1, k3, c):
        """The brow FAPs given the two keys, the free alphas at their best: F31/F32 = 1.3's key
        + 1.1's free part (|y| <= |k1|); F33/F34 = 1.1's key + 1.3's fixed -0.9008 |k3| (or a
        free part |y| <= |k3|); F35/F36 = 1.1's free part + 1.3's fixed -0.7584 k3 (or free)."""
        if self.free13:
            parts = (((31, 32), k3, abs(k1)), ((33, 34), k1, abs(k3)), ((35, 36), 0.0, abs(k1) + abs(k3)))
        else:
            parts = (((31, 32), k3, abs(k1)), ((33, 34), k1 - 0.9008 * abs(k3), 0.0),
                     ((35, 36), -0.7584 * k3, abs(k1)))
        x = {}
        for pair, a, lim in parts:
            mu = sum(c + self.v[n] for n in pair) / 2.0
            yv = min(max(mu - a, -lim), lim)
            for n in pair:
                x[n] = a + yv
        return x

    def _brow_cost(self, c, k1, k3):
        x = self._brow_x(k1, k3, c)
        return sum((x[n] - c - self.v[n]) ** 2 for n in x)

    def total(self, c, want_x=False):
        hi = 4.0 * max(abs(c + t) for t in self.v.values()) + 1.0
        cost, ks = 0.0, {}
        used = set()
        f, k1, k3 = self.brows(c, hi)
        cost += f
        ks["1.1"], ks["1.3"] = k1, k3
        used |= {31, 32, 33, 34, 35, 36}
        for p in PEPS:
            if p in ("1.1", "1.3"):
                continue
            f, k = self.solve_single(p, c, hi)
            cost += f
            ks[p] = k
            used |= set(KEYS[p]) | {g for grp in DEPS[p] for g in grp}
        cost += sum((c + self.v[n]) ** 2 for n in DRIVEN if n not in used)
        if not want_x:
            return cost
        return cost, self.face(ks, c)

    def face(self, ks, c):
        x = {n: 0.0 for n in DRIVEN}
        x.update(self._brow_x(ks["1.1"], ks["1.3"], c))
        for p in PEPS:
            if p in ("1.1", "1.3"):
                continue
            k = ks[p]
            for n in KEYS[p]:
                x[n] = k
            for grp in DEPS[p]:
                mu = sum(c + self.v[n] for n in grp) / len(grp)
                yv = min(max(mu, -abs(k)), abs(k))
                for n in grp:
                    x[n] = yv
        return x

    def bound(self):
        span = max(abs(t) for t in self.v.values())
        grid = [-span + 2.0 * span * i / 60 for i in range(61)]
        vals = [self.total(c) for c in grid]
        i = min(range(len(grid)), key=lambda j: vals[j])
        a, b = grid[max(i - 1, 0)], grid[min(i + 1, 60)]
        g = (math.sqrt(5) - 1) / 2
        x1, x2 = b - g * (b - a), a + g * (b - a)
        f1, f2 = self.total(x1), self.total(x2)
        for _ in range(30):
            if f1 <= f2:
                b, x2, f2 = x2, x1, f1
                x1 = b - g * (b - a)
                f1 = self.total(x1)
            else:
                a, x1, f1 = x1, x2, f2
                x2 = a + g * (b - a)
                f2 = self.total(x2)
        c = x1 if f1 <= f2 else x2
        cost, x = self.total(c, want_x=True)
        if vals[i] < cost:
            cost, x = self.total(grid[i], want_x=True)
        r = math.sqrt(max(0.0, 1.0 - cost / self.v2))
        return r, x

    def sign_bound(self):
        """Most signs that can agree (FAPs both move by >= 5), every PEP Table 4 sets kept
        moving (a key FAP of at least 5 units): per FAP, a sign is forced when every
        contribution to it has a sign fixed by the PEP signs chosen; per group, the (agree,
        disagree) pairs of each sign choice, combined over the groups, best ratio."""
        groups = [["1.1", "1.3"]] + [[p] for p in PEPS if p not in ("1.1", "1.3")]
        pairs_all = {(0, 0)}
        for grp in groups:
            choices = [[]]
            for p in grp:
                o, zero = self.opts[p]
                cand = list(o) + ([0] if zero else [])
                choices = [ch + [(p, s)] for ch in choices for s in cand]
            res = set()
            for ch in choices:
                sg = dict(ch)
                agree = dis = 0
                faps = sorted({n for p in grp for n in KEYS[p] + [g for gg in DEPS[p] for g in gg]})
                for n in faps:
                    y = self.y[n]
                    if abs(y) < 5:
                        continue
                    fixed, free = set(), False
                    for p in grp:
                        s = sg[p]
                        if not s:
                            continue
                        if n in KEYS[p]:
                            fixed.add(s)
                        for gg in DEPS[p]:
                            if n in gg:
                                if p == "1.3" and not self.free13:
                                    kind, rho = FIXED13[gg[0]]
                                    fixed.add(int(math.copysign(1, rho * (s if kind == "lin" else 1))))
                                else:
                                    free = True
                    if free or len(fixed) > 1:
                        agree += 1  # can be matched (optimistic where two PEPs share it)
                    elif fixed:
                        if fixed == {1 if y > 0 else -1}:
                            agree += 1
                        else:
                            dis += 1
                res.add((agree, dis))
            pairs_all = {(a + b, d + e) for a, d in pairs_all for b, e in res}
        return pairs_all


def sign_pct(pairs):
    return max(100.0 * a / (a + d) if a + d else 0.0 for a, d in pairs)


def pearson(x, y):
    n = len(x)
    mx, my = sum(x) / n, sum(y) / n
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y))
    sxx = sum((a - mx) ** 2 for a in x)
    syy = sum((b - my) ** 2 for b in y)
    return sxy / math.sqrt(sxx * syy) if sxx > 0 and syy > 0 else 0.0


def merge(front, options):
    """(min, +) product of a frontier {agree: least disagree} with one item's options."""
    out = {}
    for a, d in front.items():
        for oa, od in options:
            k = a + oa
            if out.get(k, 1 << 30) > d + od:
                out[k] = d + od
    return out


def best_ratio(front):
    best = (0.0, 0, 0)
    for a, d in front.items():
        if a + d and (a / (a + d), a) > best[:2]:
            best = (a / (a + d), a, a + d)
    return best


def joint_signs(lab, cpl_free, sign_free):
    """The JOINT sign bound: the coefficients are shared between presets (one F(+1), F(-1) and
    one alpha per side of a PEP, one coefficient per coupling), so each alpha's sign is chosen
    once for every preset that uses that side. Upper bound: per side of a PEP, the key's sign
    (Table 1, or either with Table 1 relaxed), per non-key FAP an alpha sign (+, - or 0) and
    which presets count it (its size is |PEP| x |F alpha|, so those with |PEP| above a
    threshold); a PEP a row sets keeps moving its key FAP; presets reached only through a
    coupling may drop out freely; where a coupled value's sign depends on magnitudes, its FAPs
    count as agreeing. Coupling states (off, on, or either sign) are enumerated."""
    order = list(TABLE4)
    ys = {e: {n: lab[e].get(n, 0.0) for n in DRIVEN} for e in order}
    user = {e: dict(zip(PEPS, TABLE4[e])) for e in order}
    sg = lambda v: (v > 0) - (v < 0)
    secondaries = {sec for _, sec, _ in COUPLINGS}

    def side_items(p, side, mand, opt, mag):
        t1 = SIGN_POS[p] if side > 0 else SIGN_NEG[p]
        if t1 == 0:
            return []
        per_kappa = []
        for kappa in ((1, -1) if sign_free and p != "4.1" else (t1,)):
            front = {0: 0}
            a = d = 0
            for e in mand:
                for n in KEYS[p]:
                    if abs(ys[e][n]) >= 5:
                        if kappa == sg(ys[e][n]):
                            a += 1
                        else:
                            d += 1
            for e in opt:  # may drop out: count only what agrees
                a += sum(1 for n in KEYS[p] if abs(ys[e][n]) >= 5 and kappa == sg(ys[e][n]))
            front = merge(front, [(a, d)])
            taus = sorted({mag[e] for e in mand}) + [float("inf")]
            for grp in DEPS[p]:
                fixed = p == "1.3"
                if fixed:  # lin: F = rho k (k has the sign kappa); abs: F = rho |k| < 0
                    kind, rho = FIXED13[grp[0]]
                    signs = [sg(rho * kappa)] if kind == "lin" else [sg(rho)]
                else:
                    signs = [1, -1]
                opts = [] if fixed else [(0, 0)]
                for s_ in signs:
                    for tau in (taus[:1] if fixed else taus):  # 1.3's fixed parts move with its key
                        oa = od = 0
                        for e in mand:
                            if mag[e] < tau:
                                continue
                            for n in grp:
                                if abs(ys[e][n]) >= 5:
                                    if s_ == sg(ys[e][n]):
                                        oa += 1
                                    else:
                                        od += 1
                        for e in opt:
                            oa += sum(1 for n in grp if abs(ys[e][n]) >= 5 and s_ == sg(ys[e][n]))
                        opts.append((oa, od))
                front = merge(front, opts)
            per_kappa.append(front)
        opts = [(a, d) for f in per_kappa for a, d in f.items()]
        if not mand:
            opts.append((0, 0))  # the side may stay still (F = 0): no preset sets it
        return [opts]

    base = {0: 0}
    for p in PEPS:
        if p in secondaries:
            continue
        for side in (1, -1):
            mand = [e for e in order if sg(user[e][p]) == side]
            mag = {e: abs(user[e][p]) for e in mand}
            for it in side_items(p, side, mand, [], mag):
                base = merge(base, it)
    best = (0.0, 0, 0)
    states_per = [(0, 1, -1) if cpl_free else (0, s) for _, _, s in COUPLINGS]
    import itertools
    for state in itertools.product(*states_per):
        front = dict(base)
        for p in secondaries:
            amb = 0
            for side in (1, -1):
                mand, opt, mag = [], [], {}
                for e in order:
                    contrib = set()
                    if user[e][p]:
                        contrib.add(sg(user[e][p]))
                    for (pri, sec, _), st in zip(COUPLINGS, state):
                        if sec == p and st and user[e][pri]:
                            contrib.add(st * sg(user[e][pri]))
                    if len(contrib) > 1:
                        if side == 1:  # optimistic: every FAP of it agrees
                            amb += sum(1 for n in KEYS[p] + [g for gg in DEPS[p] for g in gg]
                                       if abs(ys[e][n]) >= 5)
                        continue
                    if contrib != {side}:
                        continue
                    if user[e][p]:
                        mand.append(e)
                        mag[e] = abs(user[e][p])
                    else:
                        opt.append(e)
                for it in side_items(p, side, mand, opt, mag):
                    front = merge(front, it)
            front = merge(front, [(amb, 0)])
        r = best_ratio(front)
        if r > best:
            best = r
    return best


def main():
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    lab = read_lab(sys.argv[1])
    order = ["anger", "disgust", "fear", "sadness", "surprise", "joy"]
    for scen in SCENARIOS:
        rs, tot = [], {(0, 0)}
        for name in order:
            pr = Preset(name, lab[name], scen)
            r, x = pr.bound()
            xs = [x[n] for n in DRIVEN]
            ys = [pr.y[n] for n in DRIVEN]
            rw = pearson(xs, ys)  # the witness's own r: must equal the bound
            sp = pr.sign_bound()
            both = sum(1 for a, b in zip(xs, ys) if abs(a) >= 5 and abs(b) >= 5)
            agr = sum(1 for a, b in zip(xs, ys) if abs(a) >= 5 and abs(b) >= 5 and (a > 0) == (b > 0))
            best = max(sp, key=lambda t: (t[0] / (t[0] + t[1]) if t[0] + t[1] else 0, t[0]))
            print("%s %s r %.4f witness %.4f signs %d/%d witness %d/%d"
                  % (scen[0], name, r, rw, best[0], best[0] + best[1], agr, both))
            rs.append(r)
            tot = {(a + b, d + e) for a, d in tot for b, e in sp}
        print("%s mean r %.4f min r %.4f signs %.1f %%" % (scen[0], sum(rs) / len(rs), min(rs), sign_pct(tot)))
        if "--joint" in sys.argv and not scen[4] and not scen[3]:
            j = joint_signs(lab, scen[1], scen[2])
            print("%s joint signs %d/%d %.1f %%" % (scen[0], j[1], j[2], 100.0 * j[0]))


if __name__ == "__main__":
    main()
