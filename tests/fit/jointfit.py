#!/usr/bin/env python3
# SPDX-License-Identifier: Zlib
"""Exploration: the JOINT calibration under the issue's constraints (Table 4 fixed, Table 1 key
signs, Table 2 membership, 1.3's 0.9008/0.7584, |alpha| <= 1, coupling strengths |k| <= 1 with
either sign), objective the mean Pearson r of the six presets over the 40 PEP-driven FAPs."""
import math
import sys
import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
import bound as B  # noqa: E402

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


if __name__ == "__main__":
    Y = load(sys.argv[1])
    m = Model()
    for d in sys.argv[2:]:
        x = read_tables(m, d)
        r = rs(m.faces(x), Y)
        print(d, " ".join("%+.3f" % v for v in r), "mean %+.4f" % r.mean(), signs(m.faces(x), Y)[:2])
