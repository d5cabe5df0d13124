#!/usr/bin/env python3
# SPDX-License-Identifier: Zlib
"""A proven upper bound on the joint calibration of issue 17 (branch and bound with a checkable
certificate). numpy + scipy.

The problem (the issue's constraints, tests/fit/jointfit.py): one coefficient set (per side of a
PEP a key extreme of Table 1's sign, per non-key FAP group an alpha in [-1, 1], PEP 1.3's
0.9008 / 0.7584, five coupling coefficients in [-1, 1]) for all six presets with Table 4 as
printed; r_e = Pearson r of preset e's face and its lab record over the 40 PEP-driven FAPs.

1. Partition. Joy + surprise ("js") and anger + disgust + fear + sadness ("four") with their own
   coefficient sets: a relaxation, so max sum r <= max_js + max_four.
2. Per-preset scales. For any coefficient set, preset e's best least-squares gain lambda_e >= 0
   and offset c_e give q_e = |lambda_e X_e - c_e - v_e|^2 = |v_e|^2 (1 - r_e^2) (v_e: the centred
   record, r_e^+ in fact). Write kappa_e = lambda_e / lambda_ref (ref: the group's first preset)
   and m = lambda_ref * (the shared magnitudes). Then preset e's face is built from its copies
   Z_eu = kappa_e a_eu m_u (a_eu = |effective PEP|) and Gamma_eug = alpha_ug Z_eu, while
   beta_ug = alpha_ug m_u is shared. For kappa_e in a box [L, H] every such point satisfies the
   LINEAR homogeneous constraints
     |beta| <= m, |Gamma| <= Z, L a m <= Z <= H a m, |Gamma - M a beta| <= R a m
   (M, R: the box's centre and half width), so the set of (Z, Gamma, c) is a polyhedral cone K.
3. Concave objective. sum_e sqrt(1 - q_e / |v_e|^2) is concave in the faces; at any t_e in
   (0, 1], sqrt(1 - q/V) <= (1 + t^2) / (2t) - q / (2 V t) (tangent). So
     sum r_e <= sum (1 + t_e^2)/(2 t_e) - min_{x in K} sum_e w_e |F_e x - v_e|^2,  w_e = 1/(2 V_e t_e).
4. Dual certificate. For any residuals s_e and multipliers mu >= 0 with
   g = sum_e w_e F_e^T s_e = A^T mu + eps (A x <= 0 the cone's rows),
     sum_e w_e |F_e x - v_e|^2 >= sum_e w_e (2 s_e.v_e - |s_e|^2) - 2 eps.x
   and eps.x <= sum_i |eps_i| X_i with X_i a bound on |x_i| every true point satisfies (its
   faces at the least-squares gain: |P lambda X_e| <= |v_e|, |c_e| <= |v_e| / sqrt(zeros_e)).
The checker rebuilds K, F, v and the X_i from the paper's tables (bound.py) and the lab file
for every leaf of the tree of kappa boxes (which must tile [0, inf]^d exactly), takes s_e and
t_e from the certificate, computes mu itself (NNLS), and sums the leaves' bounds.

Couplings: per group a sign pattern (js: 1.1->2.1, whose |k| joins m(2.1); four: 1.3->2.1), the
secondary values the coupling makes per preset either shared exactly (js: 2.1, 3.4 with joy's
0.34 (1 - k4) in [0, 0.68]) or own per preset (a relaxation: the four's 2.1, 4.1 everywhere;
disgust's 2.1 both sides at once, the hull of either sign).
"""
import gzip
import json
import math
import sys
import time

import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
import bound as B  # noqa: E402

DRV = B.DRIVEN
IDX = {n: i for i, n in enumerate(DRV)}
NF = len(DRV)
SCALE = 300.0  # FAP units per model unit (conditioning only; r is scale-free)
INF = math.inf
MCCORMICK = True

GROUPS = {"js": ["surprise", "joy"], "four": ["fear", "anger", "disgust", "sadness"]}
SHARED = {"js": {("1.1", 1), ("3.2", 1), ("3.4", 1), ("2.1", 1), ("2.1", -1)},
          "four": {("1.2", 1), ("1.3", 1), ("3.1", 1), ("3.2", -1)}}


def key_sign(p, side):
    return B.SIGN_POS[p] if side > 0 else B.SIGN_NEG[p]


def unit_shape(p, side):
    """The unit's face at key magnitude 1: key FAPs (sign of Table 1) plus 1.3's fixed parts;
    the free dep groups (value alpha * key)."""
    sg = key_sign(p, side)
    key = np.zeros(NF)
    for n in B.KEYS[p]:
        key[IDX[n]] = sg
    deps = []
    for grp in B.DEPS[p]:
        d = np.zeros(NF)
        for n in grp:
            d[IDX[n]] = 1.0
        if p == "1.3":
            kind, rho = B.FIXED13[grp[0]]
            key = key + rho * (sg if kind == "lin" else 1.0) * d
        else:
            deps.append(d)
    return key, deps, sg


def preset_units(group, name, k):
    """(unit, a_lo, a_hi, shared) for preset `name` under coupling sign k (js: 1.1->2.1, four:
    1.3->2.1). Table 4's own values for the PEPs no coupling reaches."""
    T = dict(zip(B.PEPS, B.TABLE4[name]))
    out = []
    for p in ("1.1", "1.2", "1.3", "2.2", "2.3", "3.1", "3.2", "3.3", "4.2"):
        if T[p]:
            u = (p, 1 if T[p] > 0 else -1)
            out.append((u, abs(T[p]), abs(T[p]), u in SHARED[group]))
    assert not T["2.1"] or name == "fear"
    if group == "js":
        # 3.4 = T(3.4) + k4 T(3.3): joy 0.34 (1 - k4) in [0, 0.68], surprise 0.18
        a34 = (0.0, 0.68) if T["3.3"] else (T["3.4"], T["3.4"])
        out.append((("3.4", 1), a34[0], a34[1], True))
        # 2.1 = k1 T(1.1): the same sign in both, |k1| absorbed into m(2.1)
        out.append((("2.1", k), abs(T["1.1"]), abs(T["1.1"]), True))
        out.append((("4.1", 1), 0.0, 1.0, False))
    else:
        assert not T["3.3"] and not T["3.4"]
        if name == "disgust":   # -0.74 k1 + 0.74 k3: either sign (both sides: the hull)
            out += [(("2.1", 1), 0.0, 1.0, False), (("2.1", -1), 0.0, 1.0, False)]
        elif name == "fear":    # 0.8 + 0.8 k2 >= 0
            out.append((("2.1", 1), 0.0, 1.0, False))
        elif name == "anger":   # -0.76 k2
            out.append((("2.1", -k), 0.0, 1.0, False))
        elif name == "sadness":  # 0.88 k2
            out.append((("2.1", k), 0.0, 1.0, False))
        out.append((("4.1", 1), 0.0, 1.0, False))
    return out


class Problem:
    """The group's relaxed problem for one coupling sign: variables, face maps, cone rows."""
    def __init__(self, group, lab, k):
        self.group, self.k = group, k
        self.presets = GROUPS[group]
        self.v = []
        for e in self.presets:
            y = np.array([lab[e].get(n, 0.0) for n in DRV]) / SCALE
            self.v.append(y - y.mean())
        self.V = np.array([float(v @ v) for v in self.v])
        names = []
        self.units = {e: preset_units(group, e, k) for e in self.presets}
        self.shapes = {u: unit_shape(*u) for e in self.presets for u, *_ in self.units[e]}
        self.mvar, self.bvar = {}, {}
        for u in sorted(SHARED[group]):
            if u in self.shapes:
                self.mvar[u] = len(names)
                names.append(("m",) + u)
                self.bvar[u] = []
                for g in range(len(self.shapes[u][1])):
                    self.bvar[u].append(len(names))
                    names.append(("b",) + u + (g,))
        self.pe = []
        for e in self.presets:
            d = {"c": len(names), "units": []}
            names.append(("c", e))
            for u, alo, ahi, sh in self.units[e]:
                zi = len(names)
                names.append(("Z", e) + u)
                gi = []
                for g in range(len(self.shapes[u][1])):
                    gi.append(len(names))
                    names.append(("G", e) + u + (g,))
                d["units"].append((u, alo, ahi, sh, zi, gi))
            self.pe.append(d)
        self.n = len(names)
        self.names = names
        self.F = []
        self.zeros = []
        for d in self.pe:
            Fm = np.zeros((NF, self.n))
            for u, alo, ahi, sh, zi, gi in d["units"]:
                key, deps, sg = self.shapes[u]
                Fm[:, zi] += key
                for g, j in enumerate(gi):
                    Fm[:, j] += sg * deps[g]
            self.zeros.append(int((np.abs(Fm).sum(1) == 0).sum()))
            Fm[:, d["c"]] = -1.0
            self.F.append(Fm)
        assert min(self.zeros) >= 3
        # a_ref for the shared units (the reference uses every one: m is bounded by its face)
        self.aref = {u: alo for u, alo, ahi, sh, zi, gi in self.pe[0]["units"] if sh}
        assert set(self.aref) == set(self.mvar) and min(self.aref.values()) > 0

    def rows(self, boxes):
        """A (x: A x <= 0) for kappa boxes (one (L, H) per preset; the reference's is (1, 1))."""
        R = []

        def row(*pairs):
            a = np.zeros(self.n)
            for i, c in pairs:
                a[i] += c
            R.append(a)
        for u, mi in self.mvar.items():
            row((mi, -1.0))
            for bi in self.bvar[u]:
                row((bi, 1.0), (mi, -1.0))
                row((bi, -1.0), (mi, -1.0))
        for (L, H), d in zip(boxes, self.pe):
            for u, alo, ahi, sh, zi, gi in d["units"]:
                row((zi, -1.0))
                for j in gi:
                    row((j, 1.0), (zi, -1.0))
                    row((j, -1.0), (zi, -1.0))
                if not sh:
                    continue
                mi = self.mvar[u]
                lo, hi = L * alo, H * ahi
                row((zi, -1.0), (mi, lo))
                if math.isfinite(hi):
                    row((zi, 1.0), (mi, -hi))
                    M, Rr = (lo + hi) / 2.0, (hi - lo) / 2.0
                    for j, bj in zip(gi, self.bvar[u]):
                        row((j, 1.0), (bj, -M), (mi, -Rr))
                        row((j, -1.0), (bj, M), (mi, -Rr))
                        # Gamma = alpha Z with alpha = beta / m in [-1, 1] and Z in [lo m, hi m]:
                        # McCormick's envelope of the product (homogeneous in m)
                        if not MCCORMICK:
                            continue
                        row((j, -1.0), (bj, lo), (zi, -1.0), (mi, lo))
                        row((j, -1.0), (bj, hi), (zi, 1.0), (mi, -hi))
                        row((j, 1.0), (bj, -hi), (zi, 1.0), (mi, -hi))
                        row((j, 1.0), (bj, -lo), (zi, -1.0), (mi, lo))
        A = np.array(R)
        return A / np.linalg.norm(A, axis=1, keepdims=True)

    def xbound(self):
        """|x_i| <= X_i at every true point (faces at their least-squares gain and offset)."""
        X = np.zeros(self.n)
        zmax = []
        for ei, d in enumerate(self.pe):
            nv = math.sqrt(self.V[ei])
            X[d["c"]] = nv / math.sqrt(self.zeros[ei])
            zm = nv * (1.0 + 1.0 / math.sqrt(self.zeros[ei]))
            zmax.append(zm)
            for u, alo, ahi, sh, zi, gi in d["units"]:
                X[zi] = zm
                for j in gi:
                    X[j] = zm
        for u, mi in self.mvar.items():
            X[mi] = zmax[0] / self.aref[u]
            for bi in self.bvar[u]:
                X[bi] = X[mi]
        return X

    def qs(self, x):
        return np.array([float(((F @ x - v) ** 2).sum()) for F, v in zip(self.F, self.v)])


def admm_qp(Q, f, A, x0=None, rho=1.0, sigma=1e-6, iters=4000, tol=1e-9, u0=None):
    """min 1/2 x'Qx - f'x subject to A x <= 0, by ADMM (any accuracy will do: the
    certificate's own residual is accounted for)."""
    from scipy.linalg import cho_factor, cho_solve
    n = Q.shape[0]
    cf = cho_factor(Q + sigma * np.eye(n) + rho * A.T @ A)
    x = np.zeros(n) if x0 is None else x0.copy()
    u = np.zeros(A.shape[0]) if u0 is None or len(u0) != A.shape[0] else u0.copy()
    z = np.minimum(0, A @ x + u)
    for k in range(iters):
        x = cho_solve(cf, sigma * x + f + rho * A.T @ (z - u))
        Ax = A @ x
        zn = np.minimum(0, Ax + u)
        u = u + Ax - zn
        if k % 50 == 49 and np.abs(Ax - zn).max() < tol and rho * np.abs(A.T @ (zn - z)).max() < tol:
            break
        z = zn
    return x, u


def leaf_bound(P, boxes, t, s):
    """The certified upper bound of sum_e r_e over the leaf (steps 3 and 4 of the docstring)."""
    from scipy.optimize import nnls
    t = np.asarray(t, float)
    if not np.all((t > 0) & (t <= 1)):
        return INF
    A = P.rows(boxes)
    w = 1.0 / (2.0 * P.V * t)
    s = [np.asarray(si, float) for si in s]
    g = sum(wi * F.T @ si for wi, F, si in zip(w, P.F, s))
    mu, _ = nnls(A.T, g, maxiter=20 * A.shape[0])
    eps = g - A.T @ mu
    pen = float(np.abs(eps) @ P.xbound())
    LB = sum(wi * (2.0 * float(si @ v) - float(si @ si)) for wi, si, v in zip(w, s, P.v)) - 2.0 * pen
    return float(((1.0 + t * t) / (2.0 * t)).sum() - LB) + 1e-9


def solve_leaf(P, boxes, t0=None, x0=None, outer=None, u0=None):
    """Maximise the relaxation over the leaf (majorisation: weighted projections), return the
    certificate (t, s) and its bound."""
    A = P.rows(boxes)
    t = np.full(len(P.presets), 0.8) if t0 is None else np.clip(np.array(t0, float), 0.05, 1.0)
    x, u = x0, u0
    for _ in range(outer or (4 if x0 is None else 2)):
        w = 1.0 / (2.0 * P.V * t)
        Q = 2.0 * sum(wi * F.T @ F for wi, F in zip(w, P.F))
        f = 2.0 * sum(wi * F.T @ v for wi, F, v in zip(w, P.F, P.v))
        x, u = admm_qp(Q, f, A, x, u0=u)
        t = np.clip(np.sqrt(np.clip(1.0 - P.qs(x) / P.V, 0.0, None)), 0.02, 1.0)
    s = []
    for F, v in zip(P.F, P.v):
        si = v - F @ x
        s.append(si - si.mean())
    ub = leaf_bound(P, boxes, t, s)
    return ub, t, s, (x, u)


def split(box):
    """(lo child, hi child) of one kappa interval: geometric middle; [0, h] at h/16, [l, inf] at
    16 l, [0, inf] at 1."""
    lo, hi = box
    if lo == 0 and hi == INF:
        c = 1.0
    elif lo == 0:
        c = hi / 16.0
    elif hi == INF:
        c = lo * 16.0
    else:
        c = math.sqrt(lo * hi)
    return (lo, c), (c, hi)


def choose_split(P, boxes, x):
    """Where the relaxation is loose. Per non-reference preset: the scale each shared unit of
    its relaxed optimum uses, Z_eu / (a_eu m_u) (one kappa in truth), and the box's own width
    (the alpha links loosen with it), both weighted by the share of the shared units in the
    preset's face. The preset that scores most is split between its units' scales (geometric
    middle) when they spread and that lies well inside the box, else as split() would."""
    best = (-1.0, None, None)
    for e in range(1, len(P.presets)):
        lo, hi = boxes[e - 1]
        eff, shared, total = [], 0.0, 0.0
        for u, alo, ahi, sh, zi, gi in P.pe[e]["units"]:
            part = abs(x[zi]) * float(np.abs(P.shapes[u][0]).sum())
            total += part
            if sh and alo == ahi and alo > 0:
                shared += part
                m = x[P.mvar[u]]
                if m > 1e-9:
                    eff.append(min(max(x[zi] / (alo * m), lo), hi))
        eff = [v for v in eff if v > 0 and math.isfinite(v)]
        share = shared / total if total > 0 else 0.0
        spread = math.log(max(eff) / min(eff)) if len(eff) >= 2 else 0.0
        score = share * (spread + width((lo, hi)))
        c = split((lo, hi))[0][1]
        if spread > 0.05:
            g = math.sqrt(max(eff) * min(eff))
            if lo > 0 and math.isfinite(hi):
                q = math.log(g / lo) / math.log(hi / lo)
                if 1 / 8 < q < 7 / 8:
                    c = g
            elif lo < g < hi:
                c = g
        if score > best[0]:
            best = (score, e - 1, c)
    return best[1], best[2]


def width(box):
    lo, hi = box
    if lo == 0 and hi == INF:
        return 100.0
    if lo == 0 or hi == INF:
        return 2.0
    return math.log(hi / lo)


def run(group, lab, k, target, seconds, log, start=None):
    """Best-first branch and bound over the non-reference presets' kappa boxes: the open box with
    the largest certified bound is split, until every bound is <= target or `seconds` have passed.
    At any time the open boxes with their certificates are a proof of their largest bound.
    Returns the tree (nested dicts), the proven bound and the number of solves."""
    import heapq
    P = Problem(group, lab, k)
    d = len(P.presets) - 1
    t0 = time.time()
    nodes = {}   # id -> {"boxes", "ub", "t", "s", "x", "kids"}
    heap = []
    solves = [0]

    def add(boxes, t_in, xu):
        ub, t, s, x = solve_leaf(P, [(1.0, 1.0)] + boxes, t_in, *(xu or (None, None))[:1],
                                 u0=(xu or (None, None))[1])
        solves[0] += 1
        i = len(nodes)
        nodes[i] = {"boxes": boxes, "ub": ub, "t": t, "s": s, "x": x, "kids": None}
        heapq.heappush(heap, (-ub, i))
        return i
    def adopt(tr, boxes):
        """A subtree of an earlier certificate: its splits kept, its leaves re-solved only where
        their bound is above the target (the others keep their certificates)."""
        if "leaf" in tr:
            lf = tr["leaf"]
            i = len(nodes)
            nodes[i] = {"boxes": boxes, "ub": lf["ub"], "t": np.array(lf["t"]),
                        "s": [np.array(v) for v in lf["s"]], "x": None, "kids": None}
            if lf["ub"] > target:   # solved again only when it comes up for splitting
                heapq.heappush(heap, (-lf["ub"], i))
            return i
        j, c = tr["split"]
        a, b = list(boxes), list(boxes)
        a[j], b[j] = (boxes[j][0], c), (c, boxes[j][1])
        lo, hi = adopt(tr["lo"], a), adopt(tr["hi"], b)
        i = len(nodes)
        nodes[i] = {"boxes": boxes, "ub": None, "t": None, "s": None, "x": None, "kids": (j, c, (lo, hi))}
        return i
    root = adopt(start, [(0.0, INF)] * d) if start else add([(0.0, INF)] * d, None, None)
    while heap and -heap[0][0] > target and time.time() - t0 < seconds:
        _, i = heapq.heappop(heap)
        nd = nodes[i]
        if nd["x"] is None:   # adopted from an earlier certificate: its primal point first
            ub, t, s_, x = solve_leaf(P, [(1.0, 1.0)] + nd["boxes"], nd["t"], None)
            solves[0] += 1
            if ub < nd["ub"]:
                nd.update(ub=ub, t=t, s=s_)
            nd["x"] = x
            if nd["ub"] < -heap[0][0] if heap else False:
                heapq.heappush(heap, (-nd["ub"], i))
                continue
        j, c = choose_split(P, nd["boxes"], nd["x"][0])
        a, b = (nd["boxes"][j][0], c), (c, nd["boxes"][j][1])
        kids = []
        for c in (a, b):
            nb = list(nd["boxes"])
            nb[j] = c
            kids.append(add(nb, nd["t"], nd["x"]))
        nd["kids"] = (j, a[1], kids)
        nd["s"] = nd["x"] = None
        if solves[0] % 10 < 2:
            print("  %s k %+d: %d solves, %.0f s, open %d, proven %.4f; split %s" % (
                group, k, solves[0], time.time() - t0, len(heap), -heap[0][0],
                " ".join("[%.3g,%.3g]" % q for q in nd["boxes"])), file=log, flush=True)

    def tree(i):
        nd = nodes[i]
        if nd["kids"] is None:
            return {"leaf": {"t": [round(float(v), 9) for v in nd["t"]],
                             "s": [[float("%.12g" % v) for v in si] for si in nd["s"]], "ub": nd["ub"]}}
        j, c, (lo, hi) = nd["kids"]
        return {"split": [j, c], "lo": tree(lo), "hi": tree(hi)}
    proven = max(nd["ub"] for nd in nodes.values() if nd["kids"] is None)
    return tree(root), proven, solves[0]


def check_tree(P, tree, boxes, out):
    """Every leaf's bound recomputed; the tree's boxes tile the parent's exactly (each split
    point inside its interval). Returns the largest leaf bound."""
    if "leaf" in tree:
        lf = tree["leaf"]
        if len(lf["s"]) != len(P.presets) or any(len(si) != NF for si in lf["s"]):
            raise ValueError("malformed leaf")
        ub = leaf_bound(P, [(1.0, 1.0)] + boxes, lf["t"], lf["s"])
        if not ub <= lf["ub"] + 1e-6:
            raise ValueError("a leaf proves %.6f, not the %.6f it records" % (ub, lf["ub"]))
        out.append(ub)
        return ub
    i, c = tree["split"]
    lo, hi = boxes[i]
    if not (lo < c < hi) or not math.isfinite(c):
        raise ValueError("split point %r outside (%r, %r)" % (c, lo, hi))
    a = list(boxes)
    b = list(boxes)
    a[i], b[i] = (lo, c), (c, hi)
    return max(check_tree(P, tree["lo"], a, out), check_tree(P, tree["hi"], b, out))


def check_group(lab, group, trees):
    """The group's proven bound: the largest leaf bound over both coupling signs."""
    signs = sorted(t["k"] for t in trees)
    if signs != [-1, 1]:
        raise ValueError("%s: coupling signs %r, not both" % (group, signs))
    best, lines = -INF, []
    for tr in trees:
        P = Problem(group, lab, tr["k"])
        ubs = []
        ub = check_tree(P, tr["tree"], [(0.0, INF)] * (len(P.presets) - 1), ubs)
        lines.append("%s k %+d: %d leaves, sum r <= %.4f" % (group, tr["k"], len(ubs), ub))
        best = max(best, ub)
    return best, lines


def ref_zero_bound(lab, group):
    """The case lambda_ref = 0 (the reference preset's best r <= 0, its gain 0), which the kappa
    parametrisation leaves out: then the group's sum is at most the other presets' per-preset
    bounds (bound.py, scenario A)."""
    return sum(B.Preset(e, lab[e], B.SCENARIOS[1]).bound()[0] for e in GROUPS[group][1:])


def check(lab, cert):
    """Per group: the proven bound (every leaf recomputed), which must also cover the
    lambda_ref = 0 case; their sum."""
    total, lines = 0.0, []
    for group in ("js", "four"):
        ub, ln = check_group(lab, group, cert[group])
        z = ref_zero_bound(lab, group)
        lines += ln
        lines.append("%s: reference %s at r <= 0: the others' per-preset bounds sum to %.4f" % (group, GROUPS[group][0], z))
        total += max(ub, z)
    return total, lines


def break_tests(lab, cert):
    """Broken copies of the js part of the certificate must be refused (or prove less than the
    intact one): one coupling sign missing, a split point outside its interval, a leaf's
    residuals set to 0, a leaf's tangent point out of (0, 1]. Returns the number not caught."""
    import copy
    good, _ = check_group(lab, "js", cert["js"])

    def first_leaf(tree):
        while "leaf" not in tree:
            tree = tree["lo"]
        return tree["leaf"]

    def first_split(trees):
        for tr in trees:
            if "split" in tr["tree"]:
                return tr["tree"]
        raise ValueError("no split")
    cases = []
    c = copy.deepcopy(cert["js"]); c.pop(); cases.append(("one coupling sign missing", c))
    c = copy.deepcopy(cert["js"]); sp = first_split(c); sp["split"][1] = -1.0; cases.append(("split point outside its interval", c))
    c = copy.deepcopy(cert["js"]); lf = first_leaf(c[0]["tree"]); lf["s"] = [[0.0] * NF for _ in lf["s"]]
    cases.append(("a leaf's residuals zeroed", c))
    c = copy.deepcopy(cert["js"]); lf = first_leaf(c[0]["tree"]); lf["t"][0] = 0.0; cases.append(("a leaf's tangent point 0", c))
    c = copy.deepcopy(cert["js"]); lf = first_leaf(c[0]["tree"]); lf["s"][1] = [1.3 * v for v in lf["s"][1]]
    cases.append(("a leaf's residuals scaled by 1.3", c))
    c = copy.deepcopy(cert["js"]); lf = first_leaf(c[0]["tree"]); lf["ub"] -= 0.01
    cases.append(("a leaf claiming 0.01 less than it proves", c))
    missed = 0
    for what, c in cases:
        try:
            ub, _ = check_group(lab, "js", c)
            verdict = "refused" if ub > good + 1e-3 else "NOT CAUGHT"
            detail = "bound %.4f > %.4f" % (ub, good)
        except (ValueError, KeyError, TypeError, IndexError) as exc:
            verdict, detail = "refused", str(exc)
        missed += verdict != "refused"
        print("break test, %s: %s (%s)" % (what, verdict, detail))
    return missed


# ---- the fixed-point converter against the real-valued model ------------------------------------
# pep_to_fap() computes, per preset and unit, key = round(|P_q| T / 2^14) with P_q the Q14 PEP
# (Table 4 rounded to Q14, each coupling term rounded to Q14, clamped) and T the integer extreme,
# then each non-key FAP round(|alpha_q| key / 2^14) with the key's sign rule. Against the
# real-valued model with the same extremes, alpha = alpha_q / 2^14 and k = k_q / 2^14 (valid
# coefficients of the real model) and Table 4 as printed, every FAP differs by at most
#   key:      1/2 + dP T_max          (dP <= 2^-15 (1 + 2 n), n coupling terms into the PEP)
#   non-key:  1/2 + (key's bound)     (|alpha| <= 1)
#   1.3 fixed: 1/2 + (key's bound) + |rho_q - rho| T_max  (rho = 0.9008, 0.7584; rho_q its Q14)
# with T_max the key FAP's coding range (the generator refuses larger extremes).
def _ranges():
    """Each FAP's coding range (qp x intra_range, tables/fap_table.csv): pep_to_fap() saturates
    every sum there; the real-valued model does not."""
    import csv
    import os
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tables", "fap_table.csv")
    out = {}
    with open(path) as f:
        for r in csv.reader(ln for ln in f if not ln.startswith("#")):
            if r and r[0] != "fap":
                out[int(r[0])] = int(r[6]) * int(r[7])
    return out


RANGE = _ranges()


def fp_delta(name):
    """Per driven FAP, the bound above for preset `name` (0 where no unit of it can move the FAP)."""
    import jointfit as J
    T = dict(zip(B.PEPS, B.TABLE4[name]))
    nterms = {p: sum(1 for a, b, _ in B.COUPLINGS if b == p and T[a]) for p in B.PEPS}
    d = np.zeros(NF)
    for p in B.PEPS:
        reach = T[p] != 0 or nterms[p] > 0
        if not reach:
            continue
        tmax = float(J.LIMIT[B.KEYS[p][0]])
        dk = 0.5 + 2.0 ** -15 * (1 + 2 * nterms[p]) * tmax
        for n in B.KEYS[p]:
            d[IDX[n]] = max(d[IDX[n]], dk)
        for grp in B.DEPS[p]:
            if p == "1.3":
                rho = abs(B.FIXED13[grp[0]][1])
                extra = abs(round(rho * 16384) / 16384.0 - rho) * tmax
            else:
                extra = 0.0
            for n in grp:
                d[IDX[n]] = max(d[IDX[n]], 0.5 + dk + extra)
    return d


def fp_gap(lab, faces_path, tables_dir):
    """The fixed-point faces of a table set (a .fap in the lab file's order: anger, disgust,
    fear, sadness, surprise, joy) against the real-valued model of the same CSV files: every
    FAP within fp_delta; prints the deviations and both r."""
    import jointfit as J
    rows = [ln.split() for ln in open(faces_path) if ln.strip() and not ln.startswith("#")][1:]
    names = ["anger", "disgust", "fear", "sadness", "surprise", "joy"]
    m = J.Model()
    X = m.faces(J.read_tables(m, tables_dir))
    bad = 0
    for i, nm in enumerate(names):
        mask = [int(t) for t in rows[2 * i]]
        vals = [float(t) for t in rows[2 * i + 1]][1:]
        fr = {}
        k = 0
        for n in range(68):
            if mask[n]:
                fr[n + 1] = vals[k]
                k += 1
        xf = np.array([fr.get(n, 0.0) for n in DRV])
        xr = X[J.ORDER.index(nm)]
        sat = np.array([abs(xf[j]) == RANGE[n] and abs(xr[j]) > RANGE[n] for j, n in enumerate(DRV)])
        dev = np.where(sat, 0.0, np.abs(xf - xr))
        lim = fp_delta(nm)
        y = np.array([lab[nm].get(n, 0.0) for n in DRV])
        over = dev > lim + 1e-9
        bad += int(over.sum())
        print("%s: fixed point vs real, max %.3f FAP units (bound %.2f), |E| %.2f (bound %.2f); r %+.4f fixed, %+.4f real%s"
              % (nm, dev.max(), lim[dev.argmax()], np.linalg.norm(dev), np.linalg.norm(lim),
                 B.pearson(list(xf), list(y)), B.pearson(list(xr), list(y)),
                 "; saturated at the coding range: %s" % " ".join("F%d" % n for n, t in zip(DRV, sat) if t) if sat.any() else ""))
    return bad


def main(argv):
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("lab")
    ap.add_argument("--search", choices=["js", "four"])
    ap.add_argument("--target", type=float, default=1.76)
    ap.add_argument("--seconds", type=float, default=600.0, help="time budget per coupling sign")
    ap.add_argument("--resume", metavar="GROUP.json.gz", help="continue from an earlier search's trees")
    ap.add_argument("-o", "--out")
    ap.add_argument("--merge", nargs=2, metavar=("JS.json.gz", "FOUR.json.gz"))
    ap.add_argument("--check", metavar="CERT.json.gz")
    ap.add_argument("--threshold", type=float, default=5.1, help="the sum of r the issue asks for (6 x 0.85)")
    ap.add_argument("--fp-gap", nargs=2, metavar=("FACES.fap", "TABLES"),
                    help="fixed-point faces of a table set against the real-valued model of its CSV files")
    ap.add_argument("--break-tests", metavar="CERT.json.gz", help="broken copies of the certificate must be refused")
    a = ap.parse_args(argv)
    lab = B.read_lab(a.lab)
    if a.search:
        res = []
        prev = {t["k"]: t["tree"] for t in json.load(gzip.open(a.resume, "rt"))} if a.resume else {}
        for k in (1, -1):
            tree, ub, n = run(a.search, lab, k, a.target, a.seconds, sys.stderr, prev.get(k))
            print("%s k %+d: %d solves, largest leaf bound %.4f" % (a.search, k, n, ub))
            res.append({"k": k, "tree": tree, "ub": ub})
        with gzip.open(a.out, "wt") as f:
            json.dump(res, f)
        return 0
    if a.merge:
        cert = {g: json.load(gzip.open(f, "rt")) for g, f in zip(("js", "four"), a.merge)}
        total, lines = check(lab, cert)
        cert["claim"] = math.ceil(total * 1e4) / 1e4
        for ln in lines:
            print(ln)
        print("claim: sum r <= %.4f" % cert["claim"])
        with gzip.open(a.out, "wt") as f:
            json.dump(cert, f)
        return 0
    if a.fp_gap:
        bad = fp_gap(lab, *a.fp_gap)
        print("fp gap: %d FAPs beyond the rounding bound" % bad)
        return 1 if bad else 0
    if a.break_tests:
        missed = break_tests(lab, json.load(gzip.open(a.break_tests, "rt")))
        print("break tests: %d not caught" % missed)
        return 1 if missed else 0
    if a.check:
        cert = json.load(gzip.open(a.check, "rt"))
        try:
            total, lines = check(lab, cert)
        except (ValueError, KeyError, TypeError) as exc:
            print("certificate rejected: %s" % exc)
            return 1
        for ln in lines:
            print(ln)
        claim = float(cert["claim"])
        print("proven: sum r <= %.4f, mean r <= %.4f (the certificate claims %.4f); the issue's mean r %.4f is %s"
              % (total, total / 6, claim / 6, a.threshold / 6,
                 "ruled out" if total < a.threshold else "NOT ruled out by this certificate"))
        return 0 if total <= claim + 1e-6 else 1
    ap.print_usage()
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
