#!/usr/bin/env python3
# SPDX-License-Identifier: Zlib
"""The JOINT calibration under the issue's constraints (Table 4 fixed, Table 1 key
signs, Table 2 membership, 1.3's 0.9008/0.7584, |alpha| <= 1, coupling strengths |k| <= 1 with
either sign), objective the mean Pearson r of the six presets over the 40 PEP-driven FAPs."""
import math
import sys
import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
import bound as B  # noqa: E402

LAB_PATH = None
ORDER = ["anger", "disgust", "fear", "sadness", "surprise", "joy"]
DRV = B.DRIVEN
IDX = {n: i for i, n in enumerate(DRV)}
CPL = [(a, b) for a, b, _ in B.COUPLINGS]
SECONDARY = {b for _, b in CPL}


def load(path):
    lab = B.read_lab(path)
    Y = np.array([[lab[e].get(n, 0.0) for n in DRV] for e in ORDER])
    return Y


# parameters: per (pep, side) a magnitude m >= 0 (key = SIGN * m) and per non-key group an alpha
class Model:
    def __init__(self, free13=False):
        self.units = []  # (pep, side)
        for p in B.PEPS:
            for side in (1, -1):
                sg = B.SIGN_POS[p] if side > 0 else B.SIGN_NEG[p]
                if sg:
                    self.units.append((p, side))
        self.free13 = free13
        # parameter layout
        self.names = []
        self.lo, self.hi = [], []
        self.mag = {}
        self.alp = {}
        for u in self.units:
            self.mag[u] = len(self.names)
            self.names.append("t %s %+d" % u)
            self.lo.append(0.0)
            self.hi.append(np.inf)
        for u in self.units:
            p, side = u
            for gi, grp in enumerate(B.DEPS[p]):
                if p == "1.3" and not free13:
                    continue
                self.alp[(u, gi)] = len(self.names)
                self.names.append("a %s %+d F%d" % (p, side, grp[0]))
                self.lo.append(-1.0)
                self.hi.append(1.0)
        self.cpl0 = len(self.names)
        for a, b in CPL:
            self.names.append("k %s->%s" % (a, b))
            self.lo.append(-1.0)
            self.hi.append(1.0)
        self.n = len(self.names)
        self.lo = np.array(self.lo)
        self.hi = np.array(self.hi)
        self.rows = np.array([B.TABLE4[e] for e in ORDER])

    def peff(self, x):
        P = self.rows.copy()
        for c, (a, b) in enumerate(CPL):
            ia, ib = B.PEPS.index(a), B.PEPS.index(b)
            P[:, ib] += x[self.cpl0 + c] * self.rows[:, ia]
        return np.clip(P, -1.0, 1.0)

    def unit_vec(self, x, u):
        """FAP vector of unit u at |P| = 1."""
        p, side = u
        sg = B.SIGN_POS[p] if side > 0 else B.SIGN_NEG[p]
        k = sg * x[self.mag[u]]
        w = np.zeros(len(DRV))
        for n in B.KEYS[p]:
            w[IDX[n]] = k
        for gi, grp in enumerate(B.DEPS[p]):
            if p == "1.3" and not self.free13:
                kind, rho = B.FIXED13[grp[0]]
                val = rho * (k if kind == "lin" else abs(k))
            else:
                val = x[self.alp[(u, gi)]] * k
            for n in grp:
                w[IDX[n]] = val
        return w

    def faces(self, x):
        P = self.peff(x)
        X = np.zeros((len(ORDER), len(DRV)))
        for u in self.units:
            p, side = u
            j = B.PEPS.index(p)
            a = np.where(side * P[:, j] > 0, np.abs(P[:, j]), 0.0)
            if not a.any():
                continue
            X += np.outer(a, self.unit_vec(x, u))
        return X


def rs(X, Y):
    Xc = X - X.mean(1, keepdims=True)
    Yc = Y - Y.mean(1, keepdims=True)
    num = (Xc * Yc).sum(1)
    den = np.sqrt((Xc * Xc).sum(1) * (Yc * Yc).sum(1))
    return np.where(den > 0, num / np.where(den > 0, den, 1), 0.0)


def signs(X, Y):
    both = (np.abs(X) >= 5) & (np.abs(Y) >= 5)
    agree = both & ((X > 0) == (Y > 0))
    return agree.sum(), both.sum(), agree.sum(1), both.sum(1)


def read_tables(model, d):
    import csv
    x = np.zeros(model.n)

    def rows(name):
        with open(d + "/" + name) as f:
            return [r for r in csv.reader(ln for ln in f if not ln.startswith("#"))][1:]
    for r in rows("pep_keys.csv"):
        p, side = r[0], r[1]
        if side == "R":
            continue
        for u in model.units:
            if u[0] == p:
                x[model.mag[u]] = abs(float(r[3] if u[1] > 0 else r[4]))
    for r in rows("pep_alphas.csv"):
        p, side, fap = r[0], r[1], int(r[2])
        if side == "R":
            continue
        for u in model.units:
            if u[0] != p:
                continue
            for gi, grp in enumerate(B.DEPS[p]):
                if grp[0] == fap and (u, gi) in model.alp:
                    sg = B.SIGN_POS[p] if u[1] > 0 else B.SIGN_NEG[p]
                    x[model.alp[(u, gi)]] = float(r[3] if sg > 0 else r[4])
    for r in rows("coupling.csv"):
        c = CPL.index((r[0], r[1]))
        x[model.cpl0 + c] = float(r[2]) * (1 if r[3] == "+" else -1)
    return x




class Grad:
    """The same model vectorised, with the analytic gradient of -sum_e w_e r_e."""
    def __init__(self, m, Y):
        self.m, self.Y = m, Y
        E, F = Y.shape
        self.E, self.F = E, F
        U = len(m.units)
        self.U = U
        # per unit: key sign, index arrays
        self.sg = np.array([B.SIGN_POS[p] if s > 0 else B.SIGN_NEG[p] for p, s in m.units], float)
        self.col = np.array([B.PEPS.index(p) for p, s in m.units])
        self.side = np.array([s for p, s in m.units], float)
        # basis: W_u = sg*mag*(Kmask_u + sum_g alpha_g Gmask_g + fixedvec_u (lin) ) + mag*absvec_u
        self.Kmask = np.zeros((U, F)); self.lin = np.zeros((U, F)); self.absv = np.zeros((U, F))
        self.dep = []  # (u, param index, mask)
        for ui, u in enumerate(m.units):
            p, s = u
            for n in B.KEYS[p]:
                self.Kmask[ui, IDX[n]] = 1
            for gi, grp in enumerate(B.DEPS[p]):
                msk = np.zeros(F)
                for n in grp: msk[IDX[n]] = 1
                if (u, gi) in m.alp:
                    self.dep.append((ui, m.alp[(u, gi)], msk))
                else:
                    kind, rho = B.FIXED13[grp[0]]
                    if kind == "lin": self.lin[ui] += rho * msk
                    else: self.absv[ui] += rho * msk
        self.magi = np.array([m.mag[u] for u in m.units])
        self.rows = m.rows
        self.Yc = Y - Y.mean(1, keepdims=True)
        self.ny = np.sqrt((self.Yc ** 2).sum(1))
        self.C = len(CPL)
        self.cpa = np.array([B.PEPS.index(a) for a, b in CPL])
        self.cpb = np.array([B.PEPS.index(b) for a, b in CPL])

    def W(self, x):
        mag = x[self.magi]
        shape = self.Kmask + self.lin
        S = shape.copy()
        for ui, pi, msk in self.dep:
            S[ui] += x[pi] * msk
        return (self.sg * mag)[:, None] * S + mag[:, None] * self.absv, S

    def peff(self, x):
        k = x[self.m.cpl0:self.m.cpl0 + self.C]
        P = self.rows.copy()
        for c in range(self.C):
            P[:, self.cpb[c]] += k[c] * self.rows[:, self.cpa[c]]
        inside = np.abs(P) < 1
        return np.clip(P, -1, 1), inside

    def fg(self, x):
        W, S = self.W(x)
        P, inside = self.peff(x)
        Pu = P[:, self.col]                       # E x U
        on = (self.side[None, :] * Pu) > 0
        A = np.where(on, np.abs(Pu), 0.0)         # E x U
        X = A @ W
        Xc = X - X.mean(1, keepdims=True)
        nx = np.sqrt((Xc ** 2).sum(1))
        nx = np.where(nx > 0, nx, 1e-300)
        r = (Xc * self.Yc).sum(1) / (nx * self.ny)
        w = getattr(self, 'w', np.full(self.E, 1.0 / self.E))
        f = -(w * r).sum()
        # dr/dX (centred: derivative of projection is itself centred)
        dX = -(self.Yc / (nx * self.ny)[:, None] - r[:, None] * Xc / (nx ** 2)[:, None]) * w[:, None]
        dX = dX - dX.mean(1, keepdims=True)
        size = getattr(self, "size", 0.0)
        if size > 1.0:  # --size F: each preset's least-squares gain onto the lab within [1/F, F]
            lf = np.log(size)
            for e in np.nonzero(w > 0)[0]:
                xy, xx = float(X[e] @ self.Y[e]), float(X[e] @ X[e])
                if xy <= 0 or xx <= 0:
                    f += (lf + 10.0) ** 2
                    continue
                lg = np.log(xy / xx)
                d = lg - lf if lg > lf else lg + lf if lg < -lf else 0.0
                if d:
                    f += d * d
                    dX[e] += 2 * d * (self.Y[e] / xy - 2 * X[e] / xx)
        g = np.zeros_like(x)
        dW = A.T @ dX                              # U x F
        mag = x[self.magi]
        g[self.magi] += (dW * (self.sg[:, None] * S + self.absv)).sum(1)
        for ui, pi, msk in self.dep:
            g[pi] += self.sg[ui] * mag[ui] * (dW[ui] * msk).sum()
        dA = dX @ W.T                              # E x U
        # A = side*Pu when on; dPu/dk_c = rows[:,cpa] for col==cpb, if inside
        for c in range(self.C):
            sel = self.col == self.cpb[c]
            d = (dA[:, sel] * np.where(on[:, sel], self.side[sel][None, :], 0.0)).sum(1)
            d = d * inside[:, self.cpb[c]] * self.rows[:, self.cpa[c]]
            g[self.m.cpl0 + c] += d.sum()
        return f, g, r, X


# Extremes within the key FAP's coding range (the generator's rule): +-intra_range * QP.
LIMIT = {3: 4320, 5: 3720, 6: 1200, 12: 1200, 15: 1080, 16: 1080, 19: 1080, 23: 153600, 25: 115200,
         31: 1800, 33: 1800, 37: 900}


NO_LIMIT = False  # --no-limit: extremes of any size (not a table set the generator takes)


def box(model):
    b = np.array([(lo, hi) for lo, hi in zip(model.lo, model.hi)], float)
    for u, i in model.mag.items():
        b[i] = (0.0, 1e6 if NO_LIMIT else float(LIMIT[B.KEYS[u[0]][0]]))
    return b


def search(Y, presets, seconds, seed, starts=(), pool_size=12, log=None, size=0.0):
    """Basin hopping: a pool of local optima (L-BFGS-B on the exact gradient, box constraints),
    each round one of the best perturbed (a random share of the parameters, sometimes a coupling's
    sign flipped) and descended again; runs `seconds` of wall time. Objective: the mean r of
    `presets`. Returns (mean r, x)."""
    from scipy.optimize import minimize
    import time
    m = Model()
    g = Grad(m, Y)
    sub = [ORDER.index(n) for n in presets]
    g.w = np.zeros(len(ORDER))
    g.w[sub] = 1.0 / len(sub)
    g.size = size
    bx = box(m)
    top = np.minimum(bx[:, 1], 600.0)
    rng = np.random.default_rng(seed)

    def local(x0):
        with np.errstate(all="ignore"):
            res = minimize(lambda x: g.fg(x)[:2], np.clip(x0, bx[:, 0], bx[:, 1]), jac=True, method="L-BFGS-B",
                           bounds=bx, options={"maxiter": 5000, "maxfun": 20000})
        return res.fun, res.x
    t0 = time.time()
    pool = [local(x) for x in starts]
    while len(pool) < pool_size:
        pool.append(local(rng.uniform(bx[:, 0], top)))
    pool.sort(key=lambda t: t[0])
    rounds = 0
    while time.time() - t0 < seconds:
        rounds += 1
        x = pool[min(int(rng.exponential(2.0)), len(pool) - 1)][1].copy()
        sel = rng.random(m.n) < rng.choice([0.05, 0.15, 0.4])
        x[sel] += rng.normal(0, rng.choice([0.1, 0.3, 0.6]), sel.sum()) * (top - bx[:, 0])[sel]
        if rng.random() < 0.3:
            c = rng.integers(len(CPL))
            x[m.cpl0 + c] = -x[m.cpl0 + c]
        f, x = local(x)
        if f < pool[-1][0] - 1e-6 and all(abs(f - p[0]) > 1e-5 for p in pool):
            pool[-1] = (f, x)
            pool.sort(key=lambda t: t[0])
            if log and pool[0][0] == f:
                print("  round %d, %.0f s: mean r %+.4f" % (rounds, time.time() - t0, -f), file=log, flush=True)
    return -pool[0][0], pool[0][1], rounds


def write_tables(model, x, scale, src, out, note):
    """tables/ CSV files with x's coefficients (extremes times `scale`, in FAP units): every row
    a preset uses, right rows mirrored; the rows no preset reaches keep src's numbers."""
    import csv
    import os
    os.makedirs(out, exist_ok=True)
    P = model.peff(x)
    used = set()
    for u in model.units:
        j = B.PEPS.index(u[0])
        if np.any(u[1] * P[:, j] > 0):
            used.add(u)

    def sg_of(p, side):
        return B.SIGN_POS[p] if side > 0 else B.SIGN_NEG[p]

    def fmt(v, dec):
        t = ("%." + str(dec) + "f") % v
        t = t.rstrip("0").rstrip(".") if "." in t else t
        return "0" if t in ("-0", "") else t

    def rewrite(name, fn):
        with open(os.path.join(src, name)) as f:
            lines = f.read().splitlines()
        outl, header = [], None
        for ln in lines:
            if ln.startswith("#") or not ln.strip():
                outl.append(ln)
                continue
            row = next(csv.reader([ln]))
            if header is None:
                header = row
                outl.append(ln)
                continue
            new = fn(row)
            if new != row:
                new[-1] = note + "; was " + ",".join(row[:-1])
                new = [('"%s"' % c if "," in c else c) for c in new]
                outl.append(",".join(new))
            else:
                outl.append(ln)
        with open(os.path.join(out, name), "w") as f:
            f.write("\n".join(outl) + "\n")

    def keys(row):
        row = list(row)
        p = row[0]
        for side, col in ((1, 3), (-1, 4)):
            u = (p, side)
            if u in used and u in model.mag:
                row[col] = fmt(sg_of(p, side) * x[model.mag[u]] * scale, 3)
        return row

    def alphas(row):
        row = list(row)
        p, fap = row[0], int(row[2])
        if p == "1.3":
            return row
        for u in model.units:
            if u[0] != p or u not in used:
                continue
            for gi, grp in enumerate(B.DEPS[p]):
                if fap in grp and (u, gi) in model.alp:
                    row[3 if sg_of(p, u[1]) > 0 else 4] = fmt(x[model.alp[(u, gi)]], 4)
        return row

    def cpl(row):
        row = list(row)
        k = x[model.cpl0 + CPL.index((row[0], row[1]))]
        row[2], row[3] = fmt(abs(k), 4), "+" if k >= 0 else "-"
        return row
    rewrite("pep_keys.csv", keys)
    rewrite("pep_alphas.csv", alphas)
    rewrite("coupling.csv", cpl)


def lab_scale(model, x, Y):
    """The one factor for all extremes that brings the six faces closest to the lab's (least
    squares over the 40 FAPs of all six)."""
    X = model.faces(x)
    return float((X * Y).sum() / (X * X).sum())


def main(argv):
    import argparse
    import json
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("lab")
    ap.add_argument("--presets", default=",".join(ORDER))
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--start", action="append", default=[], help="a witness JSON to start from")
    ap.add_argument("--check", help="a witness JSON: print its figures, search nothing")
    ap.add_argument("-o", "--out", help="write the best found as a witness JSON")
    ap.add_argument("--tables", help="with --check: write its CSV files into this folder")
    ap.add_argument("--check-all", nargs="+", metavar="W.json",
                    help="every witness: recorded objective, constraints, and no witness above a group's optimum")
    ap.add_argument("--pair-table", nargs="+", metavar="W.json", help="the pair witnesses as a markdown table")
    ap.add_argument("--relaxed", action="store_true",
                    help="per preset the relaxed bound (scenario A, by SLSQP), and the joy+surprise ratio bound")
    ap.add_argument("--size", type=float, default=0.0,
                    help="F > 1: every preset's face within a factor F of the lab's size (least-squares gain)")
    ap.add_argument("--no-limit", action="store_true", help="extremes beyond the coding range allowed")
    a = ap.parse_args(argv)
    global NO_LIMIT
    NO_LIMIT = a.no_limit
    global LAB_PATH
    LAB_PATH = a.lab
    Y = load(a.lab)
    m = Model()
    if a.relaxed:
        for e in range(len(ORDER)):
            print("A %s r %.4f" % (ORDER[e], relaxed_bound(e, Y)))
        (lo, hi, rj, rsu), _ = pair_bound_js(Y)
        print("joy+surprise sharing F12:F33 only: r sum <= %.4f (rho in [%.4g, %.4g]: joy %.4f surprise %.4f)"
              % (rj + rsu, lo, hi, rj, rsu))
        tot, pat, js = proven_by_pattern(Y)
        print("proven: mean r <= %.4f (best coupling-sign pattern %s: joy+surprise %.4f, the other four %.4f)"
              % (tot / 6, " ".join("%s%s" % (c[0], "+" if p > 0 else "-") for c, p in zip(CPL, pat)), js, tot - js))
        return 0
    if a.pair_table:
        return pair_table(m, Y, a.pair_table)
    if a.check_all:
        return check_all(m, Y, a.check_all)
    if a.check:
        w = json.load(open(a.check))
        x = np.array(w["x"])
        X = m.faces(x)
        r = rs(X, Y)
        s = lab_scale(m, x, Y)
        ag, bo, _, _ = signs(X * s, Y)
        sub = [ORDER.index(n) for n in w["presets"]]
        print("witness %s: presets %s" % (a.check, ",".join(w["presets"])))
        print("r " + " ".join("%s %+.4f" % (ORDER[e], r[e]) for e in range(len(ORDER))))
        print("objective %+.4f sum %.4f" % (r[sub].mean(), r[sub].sum()))
        print("signs %d %d at the lab scale %.4g" % (ag, bo, s))
        print("constraints %s" % ("ok" if constraints_ok(m, x) else "BROKEN"))
        if a.tables:
            write_tables(m, x, s, "tables", a.tables, "joint search (tests/fit/jointfit.py)")
        return 0
    presets = a.presets.split(",")
    starts = [np.array(json.load(open(f))["x"]) for f in a.start]
    val, x, rounds = search(Y, presets, a.seconds, a.seed, starts, log=sys.stderr, size=a.size)
    X = m.faces(x)
    r = rs(X, Y)
    sub = [ORDER.index(n) for n in presets]
    if a.size > 1.0:
        gains = [float(X[e] @ Y[e] / (X[e] @ X[e])) for e in sub]
        ag, bo, _, _ = signs(X, Y)
        print("sizes: least-squares gains %s (allowed %.3g .. %.3g); signs %d of %d at the tables' own scale"
              % (" ".join("%.2f" % v for v in gains), 1 / a.size, a.size, ag, bo))
        val = float(r[sub].mean())
    print("presets %s: mean r %+.4f (sum %.4f) after %d rounds; r %s; couplings %s"
          % (",".join(presets), val, val * len(presets), rounds,
             " ".join("%s %+.3f" % (ORDER[e], r[e]) for e in range(len(ORDER))),
             " ".join("%+.3f" % v for v in x[m.cpl0:])))
    if a.out:
        with open(a.out, "w") as f:
            json.dump({"presets": presets, "seed": a.seed, "seconds": a.seconds, "objective": val, "size": a.size,
                       "r": {ORDER[e]: round(float(r[e]), 6) for e in range(len(ORDER))},
                       "names": m.names, "x": [float(v) for v in x]}, f, indent=0)
    return 0


def pair_table(m, Y, files):
    """Markdown: for each pair of presets, the best mean r found for the two with one coefficient
    set (their witness, recomputed)."""
    import json
    best = {}
    for f in files:
        w = json.load(open(f))
        if len(w["presets"]) != 2:
            continue
        r = rs(m.faces(np.array(w["x"])), Y)
        a, b = sorted(ORDER.index(n) for n in w["presets"])
        if (a, b) not in best or r[a] + r[b] > sum(best[(a, b)]):
            best[(a, b)] = (r[a], r[b])
    print("| mean r of the pair (row's r, column's r) | " + " | ".join(ORDER) + " |")
    print("|---|" + "---|" * len(ORDER))
    for a in range(len(ORDER)):
        cells = []
        for b in range(len(ORDER)):
            cells.append("" if b <= a or (a, b) not in best else "**%+.3f** (%+.3f, %+.3f)"
                         % ((best[(a, b)][0] + best[(a, b)][1]) / 2, best[(a, b)][0], best[(a, b)][1]))
        print("| %s | %s |" % (ORDER[a], " | ".join(cells)))

    def matchings(rest):
        if not rest:
            yield []
            return
        for b in rest[1:]:
            for m in matchings([x for x in rest if x not in (rest[0], b)]):
                yield [(rest[0], b)] + m
    full = [m for m in matchings(list(range(len(ORDER)))) if all(p in best for p in m)]
    if full:
        v, m = min((sum(sum(best[p]) for p in m) / len(ORDER), m) for m in full)
        print()
        print("The best pairing, %s: mean r %.4f, the least any split into pairs can show (each pair"
              " at the optimum found)." % (", ".join("%s + %s" % (ORDER[a], ORDER[b]) for a, b in m), v))
    return 0


def check_all(m, Y, files):
    """Each witness: its objective recomputed equals the recorded one, its constraints hold; and
    any witness restricted to another's presets is a feasible point of that group's problem, so
    it may not beat that group's recorded optimum. Prints one line per failure; 0 when none."""
    import json
    ws = []
    bad = 0
    for f in files:
        w = json.load(open(f))
        x = np.array(w["x"])
        r = rs(m.faces(x), Y)
        sub = [ORDER.index(n) for n in w["presets"]]
        obj = float(r[sub].mean())
        if abs(obj - w["objective"]) > 1e-4 or not constraints_ok(m, x) or w["names"] != m.names:
            print("FAIL %s: objective %.4f recorded %.4f, constraints %s" % (f, obj, w["objective"], constraints_ok(m, x)))
            bad += 1
        ws.append((f, sub, r, obj * len(sub), w.get("size", 0.0) > 1.0))
    for fg, sg, _, best, constrained in ws:
        for fw, _, rw, _, _ in ws:
            if fw != fg and not constrained and rw[sg].sum() > best + 1e-3:
                print("FAIL %s on the presets of %s: %.4f > its optimum %.4f" % (fw, fg, rw[sg].sum(), best))
                bad += 1
    print("checked %d witnesses, %d failures" % (len(ws), bad))
    return 1 if bad else 0


def constraints_ok(m, x):
    """The issue's constraints on a parameter vector: extremes within [0, coding range] in
    magnitude (their signs are Table 1's by construction), |alpha| <= 1, |coupling| <= 1."""
    bx = box(m)
    return bool(np.all(x >= bx[:, 0] - 1e-9) and np.all(x <= bx[:, 1] + 1e-9))



# ---- a proven bound for joy + surprise: their one shared ratio F12 : F33 -------------------------
# Each preset alone, every coefficient its own (the per-preset bound's relaxation, bound.py), but
# for a pair the ratio rho = t(3.2, +) / t(1.1, +) of two extremes both use is one number: in joy
# the key FAPs are F33 = 0.78 t(1.1) and F12 = 0.74 t(3.2), in surprise 0.74 t(1.1) and 0.62 t(3.2).
# For rho in an interval [a, b], each preset's best r under "F12 / F33 within its image of [a, b]"
# is a convex problem (a cone of faces, r^2 = 1 - min |x - c - v|^2 / |v|^2); the sum of the two,
# maximised over intervals that cover [0, inf], bounds r(joy) + r(surprise) from above for every
# coefficient set: a relaxation of the pair, so of the joint problem.

def _units_reachable(e, pattern=None):
    """Per PEP of preset e: the sides its value can take with the couplings' strengths free and
    their signs free (bound.py's scenario A) or as `pattern` gives them (+1/-1 per coupling)."""
    u = dict(zip(B.PEPS, B.TABLE4[ORDER[e]]))
    out = {}
    for p in B.PEPS:
        lo = hi = u[p]
        for c, (a, b) in enumerate(CPL):
            if b == p and pattern is None:
                lo, hi = lo - abs(u[a]), hi + abs(u[a])
            elif b == p and pattern[c] * u[a] > 0:
                hi += abs(u[a])
            elif b == p and u[a]:
                lo -= abs(u[a])
        sides = [s for s, ok in ((1, hi > 0), (-1, lo < 0)) if ok and (B.SIGN_POS[p] if s > 0 else B.SIGN_NEG[p])]
        if sides:
            out[p] = sides
    return out


def relaxed_bound(e, Y, link=None, pattern=None):
    """Best r of preset e over every coefficient set of its own (bound.py's scenario A), with
    link = (q_lo, q_hi): F12's key / F33's key (3.2 > 0 over 1.1 > 0) within [q_lo, q_hi]
    (q_hi may be inf). Convex per choice of sides (SLSQP on the QP); the best over the choices."""
    import itertools
    from scipy.optimize import minimize
    v = Y[e] - Y[e].mean()
    v2 = float(v @ v)
    reach = _units_reachable(e, pattern)
    peps = sorted(reach)
    best = 0.0
    for choice in itertools.product(*(reach[p] for p in peps)):
        units = list(zip(peps, choice))
        cols, kidx, lin, y32 = [], {}, [], []   # columns of M: keys (with fixed deps), then free groups
        for p, s in units:
            sg = B.SIGN_POS[p] if s > 0 else B.SIGN_NEG[p]
            col = np.zeros(len(DRV))
            for n in B.KEYS[p]:
                col[IDX[n]] = sg
            if p == "1.3":
                for grp in B.DEPS[p]:
                    kind, rho = B.FIXED13[grp[0]]
                    for n in grp:
                        col[IDX[n]] += rho * (sg if kind == "lin" else 1.0)
            kidx[(p, s)] = len(cols)
            cols.append(col)
        for p, s in units:
            if p == "1.3":
                continue
            for grp in B.DEPS[p]:
                col = np.zeros(len(DRV))
                for n in grp:
                    col[IDX[n]] = 1.0
                lin.append((len(cols), kidx[(p, s)]))
                if (p, s) == ("3.2", 1):
                    y32.append(len(cols))
                cols.append(col)
        nk = len(kidx)
        M = np.column_stack(cols + [-np.ones(len(DRV))])   # last: the offset c
        nz = M.shape[1]
        cons = []
        for yi, ki in lin:   # -k <= y <= k
            a1 = np.zeros(nz); a1[ki] = 1; a1[yi] = -1
            a2 = np.zeros(nz); a2[ki] = 1; a2[yi] = 1
            cons += [a1, a2]
        if link is not None:
            if ("1.1", 1) not in kidx or ("3.2", 1) not in kidx:
                continue
            i11, i32 = kidx[("1.1", 1)], kidx[("3.2", 1)]
            a = np.zeros(nz); a[i32] = 1; a[i11] = -link[0]; cons.append(a)      # k32 >= q_lo k11
            if np.isfinite(link[1]):
                a = np.zeros(nz); a[i32] = -1; a[i11] = link[1]; cons.append(a)  # k32 <= q_hi k11
            if len(link) > 2:  # the sum of 3.2's three alphas within [s_lo, s_hi]
                a = np.zeros(nz); a[y32] = 1; a[i32] = -link[2]; cons.append(a)
                a = np.zeros(nz); a[y32] = -1; a[i32] = link[3]; cons.append(a)
        Acon = np.array(cons) if cons else np.zeros((0, nz))
        sc = np.sqrt(v2)
        f = lambda z: float(((M @ z) * sc - v) @ ((M @ z) * sc - v)) / v2
        jac = lambda z: 2.0 * sc * (M.T @ ((M @ z) * sc - v)) / v2
        bnds = [(0, None)] * nk + [(None, None)] * (nz - nk)
        z0 = np.zeros(nz)
        res = minimize(f, z0, jac=jac, method="SLSQP", bounds=bnds,
                       constraints=[{"type": "ineq", "fun": lambda z: Acon @ z, "jac": lambda z: Acon}] if len(cons) else [],
                       options={"maxiter": 2000, "ftol": 1e-14})
        r = np.sqrt(max(0.0, 1.0 - res.fun))
        best = max(best, r)
    return best


def proven_by_pattern(Y):
    """max over the 32 coupling-sign patterns of [joy+surprise's linked bound for the pattern's
    signs of 1.1->2.1, 3.3->3.4, 3.1->4.1 (the only couplings they see) + bound.py's per-preset
    bounds of the other four for the pattern]: an upper bound on the six-preset sum of r."""
    import itertools
    lab = B.read_lab(LAB_PATH)
    base = list(B.COUPLINGS)
    js = {}
    best = (-1.0, None, None)
    try:
        for pat in itertools.product((1, -1), repeat=len(base)):
            key = (pat[0], pat[3], pat[4])
            if key not in js:
                (_, _, rj, rsu), _ = pair_bound_js(Y, pattern=pat)
                js[key] = rj + rsu
            B.COUPLINGS = [(a, b, s) for (a, b, _), s in zip(base, pat)]
            s4 = sum(B.Preset(n, lab[n], ("A0", False, False, False, False)).bound()[0]
                     for n in ("anger", "disgust", "fear", "sadness"))
            if js[key] + s4 > best[0]:
                best = (js[key] + s4, pat, js[key])
    finally:
        B.COUPLINGS = base
    return best


def others_by_pattern(lab_path=None):
    """bound.py's per-preset bound of anger, disgust, fear and sadness with one sign per coupling
    for all four: the best of the 32 patterns (sum of r). Valid beside the joy+surprise bound,
    which holds for any couplings."""
    import itertools
    lab = B.read_lab(LAB_PATH)
    base = list(B.COUPLINGS)
    best = (-1.0, None)
    try:
        for pat in itertools.product((1, -1), repeat=len(base)):
            B.COUPLINGS = [(a, b, s) for (a, b, _), s in zip(base, pat)]
            s4 = sum(B.Preset(n, lab[n], ("A0", False, False, False, False)).bound()[0]
                     for n in ("anger", "disgust", "fear", "sadness"))
            if s4 > best[0]:
                best = (s4, pat)
    finally:
        B.COUPLINGS = base
    return best


def pair_bound_js(Y, n=48, pattern=None):
    """max over rho intervals of the two relaxed bounds: r(joy) + r(surprise) <= this (for the
    coupling signs of `pattern`, or any)."""
    ej, es = ORDER.index("joy"), ORDER.index("surprise")
    fj, fs = 0.74 / 0.78, 0.62 / 0.74   # F12 / F33 = f * rho in each
    edges = [0.0] + list(np.geomspace(1e-3, 1e3, n)) + [np.inf]
    rows = []
    for a, b in zip(edges, edges[1:]):
        rj = relaxed_bound(ej, Y, (fj * a, fj * b), pattern)
        rsu = relaxed_bound(es, Y, (fs * a, fs * b), pattern)
        rows.append((a, b, rj, rsu))
    return max(rows, key=lambda t: t[2] + t[3]), rows


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
