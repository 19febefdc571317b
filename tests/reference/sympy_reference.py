#!/usr/bin/env python3
"""Independent SymPy reference for the ARC algebraic control law.

Implements docs/design/conventions.md ("Mathematical conventions" and "Canonical stages")
from scratch with SymPy: every stage is built as a symbolic expression of the
controller state and the derivatives the recursion needs (∂α/∂y, ∂α/∂θ̂,
α̇c) are taken symbolically with sympy.diff.  No dual numbers, no code shared
with the Rust crates.

For each case below the script

  1. writes the spec file cases/NAME.toml (docs/guide/spec.md format),
  2. reads it back with tomllib and builds the law from the parsed spec (so
     the spec and the golden data come from one source),
  3. evaluates the law at 5 seeded random states with mpmath at 40 digits and
     writes cases/NAME.jsonl, one {"state", "expected"} object per line,
  4. self-checks α̇_(i−1)c against a central difference of α_(i−1) along an
     RK4 trajectory of the calculable dynamics.

Regenerate:  python3 tests/reference/sympy_reference.py   (from the repository root)
"""

import json
import os
import random
import sys
import time
import tomllib

import mpmath
import sympy as sp

HERE = os.path.dirname(os.path.abspath(__file__))
CASES_DIR = os.path.join(HERE, "cases")
DPS = 40
mpmath.mp.dps = DPS


# --------------------------------------------------------------------------
# Basis-expression language -> sympy (own tokenizer + recursive descent).
# Grammar:  expr  := term (('+'|'-') term)*
#           term  := unary (('*'|'/') unary)*
#           unary := ('-'|'+') unary | power
#           power := atom ('^' unary)?          (right associative, binds
#                                                tighter than unary minus:
#                                                -y^2 = -(y^2))
#           atom  := number | ident | func '(' expr ')' | '(' expr ')'
# --------------------------------------------------------------------------
FUNCS = {
    "sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "exp": sp.exp,
    "ln": sp.log, "sqrt": sp.sqrt, "tanh": sp.tanh, "atan": sp.atan,
}


def _tokenize(src):
    toks, i = [], 0
    while i < len(src):
        c = src[i]
        if c.isspace():
            i += 1
        elif c.isdigit() or (c == "." and i + 1 < len(src) and src[i + 1].isdigit()):
            j = i
            while j < len(src) and (src[j].isdigit() or src[j] == "."):
                j += 1
            if j < len(src) and src[j] in "eE":
                k = j + 1
                if k < len(src) and src[k] in "+-":
                    k += 1
                if k < len(src) and src[k].isdigit():
                    j = k
                    while j < len(src) and src[j].isdigit():
                        j += 1
            toks.append(("num", src[i:j], i))
            i = j
        elif c.isalpha() or c == "_":
            j = i
            while j < len(src) and (src[j].isalnum() or src[j] == "_"):
                j += 1
            toks.append(("id", src[i:j], i))
            i = j
        elif c in "+-*/^()":
            toks.append(("op", c, i))
            i += 1
        else:
            raise ValueError(f"bad character {c!r} at {i} in {src!r}")
    toks.append(("end", "", len(src)))
    return toks


def parse_basis(src, y, t, constants, yr=()):
    """`yr` holds the symbols of y_r, ẏ_r, ÿ_r, … : the names `yr`, `yr1`,
    `yr2` of the basis language stand for yr[0], yr[1], yr[2]."""
    toks = _tokenize(src)
    pos = [0]

    def peek():
        return toks[pos[0]]

    def take(kind=None, val=None):
        tk = toks[pos[0]]
        if (kind and tk[0] != kind) or (val is not None and tk[1] != val):
            raise ValueError(f"expected {val or kind} at {tk[2]} in {src!r}")
        pos[0] += 1
        return tk

    def expr():
        v = term()
        while peek()[0] == "op" and peek()[1] in "+-":
            op = take()[1]
            r = term()
            v = v + r if op == "+" else v - r
        return v

    def term():
        v = unary()
        while peek()[0] == "op" and peek()[1] in "*/":
            op = take()[1]
            r = unary()
            v = v * r if op == "*" else v / r
        return v

    def unary():
        if peek()[0] == "op" and peek()[1] == "-":
            take()
            return -unary()
        if peek()[0] == "op" and peek()[1] == "+":
            take()
            return unary()
        return power()

    def power():
        b = atom()
        if peek()[0] == "op" and peek()[1] == "^":
            take()
            return b ** unary()
        return b

    def atom():
        tk = peek()
        if tk[0] == "num":
            take()
            return sp.Rational(float(tk[1]))  # exact value of the f64 literal
        if tk[0] == "id":
            take()
            name = tk[1]
            if name in FUNCS:
                take("op", "(")
                a = expr()
                take("op", ")")
                return FUNCS[name](a)
            if name == "y":
                return y
            if name == "t":
                return t
            ref = {"yr": 0, "yr1": 1, "yr2": 2}
            if name in ref:
                return yr[ref[name]]
            if name == "pi":
                return sp.pi
            if name in constants:
                return constants[name]
            raise ValueError(f"unknown name {name!r} at {tk[2]} in {src!r}")
        if tk[0] == "op" and tk[1] == "(":
            take()
            v = expr()
            take("op", ")")
            return v
        raise ValueError(f"unexpected {tk[1]!r} at {tk[2]} in {src!r}")

    v = expr()
    take("end")
    return v


# --------------------------------------------------------------------------
# TOML writer (docs/guide/spec.md format).  Floats are written with repr, which
# round-trips to the same f64.
# --------------------------------------------------------------------------
def _f(x):
    return repr(float(x))


def _flist(xs):
    return "[" + ", ".join(_f(x) for x in xs) + "]"


def write_toml(path, c):
    L = [
        "# Generated by tests/reference/sympy_reference.py -- do not edit by hand.",
        f"# Case {c['name']}: {c['doc']}",
        "[plant]",
        f"n = {c['n']}",
        f"m = {c['m']}",
        f"d = {_flist(c['d'])}",
        "basis = [" + ", ".join(json.dumps(b) for b in c["basis"]) + "]",
    ]
    if c.get("constants"):
        L.append("[constants]")
        for k, v in c["constants"].items():
            L.append(f"{k} = {_f(v)}")
    L.append("[observer]")
    if "poles" in c:
        L.append(f"poles = {_flist(c['poles'])}")
    else:
        L.append(f"k = {_flist(c['k'])}")
    L += [
        "[adaptation]",
        f"theta_min  = {_flist(c['theta_min'])}",
        f"theta_max  = {_flist(c['theta_max'])}",
        f"theta_init = {_flist(c['theta_init'])}",
        f"gamma      = {_flist(c['gamma'])}",
    ]
    for i, st in enumerate(c["steps"]):
        L += [
            f"[[step]]                        # i = {i + 1}",
            f"g = {_f(st['g'])}",
            f"eps1 = {_f(st['eps1'])}",
            f"eps2 = {_f(st['eps2'])}",
            f"c_phi = {_flist(st['c_phi'])}",
        ]
        if i >= 1:
            L.append(f"c_theta = {_flist(st['c_theta'])}")
    with open(path, "w") as fh:
        fh.write("\n".join(L) + "\n")


# --------------------------------------------------------------------------
# The control law, built symbolically from a parsed spec.
# --------------------------------------------------------------------------
def R(x):
    """Exact rational value of an f64 (what Rust parses from the TOML)."""
    return sp.Rational(float(x))


class Law:
    def __init__(self, spec):
        pl = spec["plant"]
        n, m = int(pl["n"]), int(pl["m"])
        dl = [R(x) for x in pl["d"]]
        l = len(dl) - 1
        basis = list(pl["basis"])
        p = len(basis)
        assert n >= 2 and 0 <= m <= l <= n - 2, "unsupported structure"
        rho = n - m
        dim = n + m + 1 + p
        self.n, self.m, self.l, self.p, self.rho, self.dim = n, m, l, p, rho, dim

        # observer gains k_1..k_n: det(sI - A0) = s^n + k_1 s^(n-1) + ... + k_n
        ob = spec["observer"]
        if "poles" in ob:
            s = sp.Symbol("s")
            poly = sp.Poly(sp.prod([s - R(q) for q in ob["poles"]]), s)
            coeffs = poly.all_coeffs()  # highest first, leading 1
            assert len(coeffs) == n + 1 and coeffs[0] == 1
            k = [sp.nsimplify(cf) for cf in coeffs[1:]]
        else:
            k = [R(x) for x in ob["k"]]
        assert len(k) == n
        self.k = k

        ad = spec["adaptation"]
        tmin = [R(x) for x in ad["theta_min"]]
        tmax = [R(x) for x in ad["theta_max"]]
        gam = [R(x) for x in ad["gamma"]]
        assert len(tmin) == len(tmax) == len(gam) == len(ad["theta_init"]) == dim
        known = [tmin[j] == tmax[j] for j in range(dim)]
        U = [j for j in range(dim) if not known[j]]  # uncertain parameters
        assert tmin[n] > 0, "b_min must be > 0"
        self.tmin, self.tmax, self.gam, self.known, self.U = tmin, tmax, gam, known, U
        steps = spec["step"]
        assert len(steps) == rho
        g = [R(st["g"]) for st in steps]
        e1 = [R(st["eps1"]) for st in steps]
        e2 = [R(st["eps2"]) for st in steps]
        cphi = [[R(x) for x in st["c_phi"]] for st in steps]
        cth = [None] + [[R(x) for x in st["c_theta"]] for st in steps[1:]]

        # ---- state symbols ----
        t, y = sp.symbols("t y")
        eta = sp.Matrix(sp.symbols(f"eta0:{n}"))
        lam = sp.Matrix(sp.symbols(f"lam0:{n}"))
        psi = [sp.Matrix(sp.symbols(f"psi{j}_0:{n}")) for j in range(p)]
        th_sym = list(sp.symbols(f"th0:{dim}"))
        # a known parameter is fixed at its value: it is no state variable
        th = sp.Matrix([tmin[j] if known[j] else th_sym[j] for j in range(dim)])
        yr = list(sp.symbols(f"yr0:{rho + 1}"))
        self.t, self.y, self.eta, self.lam, self.psi = t, y, eta, lam, psi
        self.th_sym, self.yr = th_sym, yr
        consts = {kk: R(vv) for kk, vv in spec.get("constants", {}).items()}
        # A basis may read the reference: y_r, ẏ_r, ÿ_r are state symbols, so
        # the calculable flow below (yr_k' = yr_(k+1)) differentiates q through them.
        q = [parse_basis(b, y, t, consts, yr) for b in basis]
        self.q = q

        # ---- filters and regressor ----
        A0 = sp.zeros(n, n)
        for i in range(n):
            A0[i, 0] = -k[i]
            if i + 1 < n:
                A0[i, i + 1] = 1
        self.A0 = A0
        self.A0_inv_n = (A0 ** -1) ** n
        en = sp.zeros(n, 1)
        en[n - 1] = 1
        dvec = sp.Matrix([0] * (n - l - 1) + dl)
        xi = [A0 ** i * eta for i in range(n)] + [-(A0 ** n) * eta]
        v = [A0 ** i * lam for i in range(m + 1)]
        # omega: [xi_(n-1),2 .. xi_0,2, v_m,2 .. v_0,2, psi_1,2 .. psi_p,2]
        om = [xi[i][1] for i in range(n - 1, -1, -1)]
        om += [v[i][1] for i in range(m, -1, -1)]
        om += [psi[j][1] for j in range(p)]
        om[0] = om[0] + y
        om = sp.Matrix(om)
        omb = om.copy()
        omb[n] = 0
        eb = sp.zeros(dim, 1)
        eb[n] = 1
        vm = v[m]
        self._f_vm = sp.lambdify([list(lam)], list(vm), modules="mpmath")

        def vmi(i):  # v_m,i, 1-based; v_m,n+1 := 0
            return vm[i - 1] if i <= n else sp.Integer(0)

        thM2 = sum((tmax[j] - tmin[j]) ** 2 for j in U)
        bmin = tmin[n]
        bh = th[n]

        def nrm2U(vec):
            return sum(vec[j] ** 2 for j in U)

        # ---- calculable dynamics f (theta_hat held fixed, no u term) ----
        yhat_dot = xi[n][1] + (th.T * om)[0]
        f = {t: sp.Integer(1), y: yhat_dot}
        etad = A0 * eta + en * y
        lamd = A0 * lam
        for i in range(n):
            f[eta[i]] = etad[i]
            f[lam[i]] = lamd[i]
        for j in range(p):
            pd = A0 * psi[j] + dvec * q[j]
            for i in range(n):
                f[psi[j][i]] = pd[i]
        for r in range(rho + 1):
            f[yr[r]] = yr[r + 1] if r < rho else sp.Integer(0)
        self.f = f
        self.flow_vars = list(f.keys())  # every state variable except theta_hat

        # ---- stage 1 ----
        z = [y - yr[0]]
        a1a = -(xi[n][1] + (th.T * omb)[0] - yr[1]) / bh
        phi = [omb + eb * a1a]
        ks = [g[0] + sum((cphi[0][r] * gam[r] * phi[0][r]) ** 2 for r in U)]
        h1 = thM2 * nrm2U(phi[0])
        alpha = [a1a - (ks[0] + h1 / (4 * e1[0]) + sp.Rational(1, 4) / e2[0]) * z[0] / bmin]
        alpha_c_dot = []  # alpha_dot_(i-1)c, i = 2..rho

        # ---- stages 2..rho ----
        for i in range(2, rho + 1):
            ap = alpha[i - 2]  # alpha_(i-1)
            dady = sp.diff(ap, y)
            acd = sum(sp.diff(ap, x) * f[x] for x in self.flow_vars)
            alpha_c_dot.append(acd)
            dadth = {r: sp.diff(ap, th_sym[r]) for r in U}
            zi = vmi(i) - ap
            if i == 2:
                aia = -bh * z[0] + k[1] * vmi(1) + acd
                phii = eb * z[0] - dady * om
            else:
                aia = -z[i - 2] + k[i - 1] * vmi(1) + acd
                phii = -dady * om
            ksi = (g[i - 1]
                   + sum((dadth[r] * cth[i - 1][r]) ** 2 for r in U)
                   + sum((cphi[i - 1][r] * gam[r] * phii[r]) ** 2 for r in U))
            hi = thM2 * nrm2U(phii)
            ai = aia - (ksi + hi / (4 * e1[i - 1]) + dady ** 2 / (4 * e2[i - 1])) * zi
            z.append(zi)
            phi.append(phii)
            ks.append(ksi)
            alpha.append(ai)

        u = alpha[rho - 1] - vmi(rho + 1)
        tau = sp.zeros(dim, 1)
        for j in range(rho):
            tau += phi[j] * z[j]

        self.z, self.alpha, self.phi, self.ks, self.u, self.tau = z, alpha, phi, ks, u, tau
        self.alpha_c_dot = alpha_c_dot

        # ---- numeric evaluators (mpmath, high precision) ----
        self.args = ([t, y] + list(eta) + list(lam)
                     + [s for j in range(p) for s in psi[j]] + th_sym + yr)
        outs = ([u] + z + alpha + [phi[i][j] for i in range(rho) for j in range(dim)]
                + ks + [tau[j] for j in range(dim)])
        self._f_out = sp.lambdify(self.args, outs, modules="mpmath", cse=True)
        # the same expressions in plain f64 (conditioning indicator only)
        self._f_out64 = sp.lambdify(self.args, outs, modules="math", cse=True)
        # alpha_dot_(i)c, i = 1..rho-1: what stage i+1 differentiates
        self._f_acd = sp.lambdify(self.args, alpha_c_dot, modules="mpmath", cse=True)

    def vm_of_lambda(self, lam):
        return self._f_vm([mpmath.mpf(x) for x in lam])

    # state dict (JSON layout) -> flat mpf argument list
    def flat(self, st):
        a = [st["t"], st["y"]] + st["eta"] + st["lambda"]
        for j in range(self.p):
            a += st["psi"][j]
        a += st["theta_hat"] + st["yr"]
        return [mpmath.mpf(x) for x in a]

    def f64_rel_error(self, st):
        """Max relative deviation of an f64 evaluation of the (CSE'd, fully
        differentiated) expressions from the 40-digit value: a rough
        indicator of how well-conditioned the golden numbers are."""
        hi = self._f_out(*self.flat(st))
        lo = self._f_out64(*[float(x) for x in self.flat(st)])
        worst = 0.0
        for a, b in zip(hi, lo):
            if a != 0:
                worst = max(worst, float(abs(mpmath.mpf(b) - a) / abs(a)))
        return worst

    def alpha_dot_c(self, st):
        """alpha_dot_1c .. alpha_dot_(rho-1)c at a state (40 digits)."""
        return list(self._f_acd(*self.flat(st))) if self.rho > 1 else []

    def evaluate(self, st):
        rho, dim = self.rho, self.dim
        o = self._f_out(*self.flat(st))
        it = iter(o)
        u = next(it)
        z = [next(it) for _ in range(rho)]
        alpha = [next(it) for _ in range(rho)]
        phi = [[next(it) for _ in range(dim)] for _ in range(rho)]
        ks = [next(it) for _ in range(rho)]
        tau = [next(it) for _ in range(dim)]
        gt = [mpmath.mpf(0) if self.known[j] else mpmath.mpf(self.gam[j].p) / self.gam[j].q * tau[j]
              for j in range(dim)]
        thd, clipped, margins = [], [], []
        for j in range(dim):
            thj = mpmath.mpf(st["theta_hat"][j])
            tmx = mpmath.mpf(float(self.tmax[j]))
            tmn = mpmath.mpf(float(self.tmin[j]))
            if self.known[j]:
                thd.append(mpmath.mpf(0))
            elif thj >= tmx and gt[j] > 0:
                thd.append(mpmath.mpf(0))
                clipped.append(j)
            elif thj <= tmn and gt[j] < 0:
                thd.append(mpmath.mpf(0))
                clipped.append(j)
            else:
                thd.append(gt[j])
            if (thj >= tmx or thj <= tmn) and not self.known[j]:
                margins.append((j, gt[j]))
        return dict(u=u, z=z, alpha=alpha, phi=phi, k_s=ks, tau=tau,
                    theta_hat_dot=thd), gt, clipped, margins

    # -------- self-check: alpha_dot_c vs d/dt alpha along an RK4 trajectory
    def check_alpha_c_dot(self, st, h=mpmath.mpf("1e-9"), nsub=4):
        fv = self.flow_vars
        fexpr = [self.f[x] for x in fv]
        # flat flow state: the flow vars; theta_hat constant
        thv = [mpmath.mpf(x) for x in st["theta_hat"]]
        fl = sp.lambdify(fv + self.th_sym, fexpr, modules="mpmath")
        full = dict(zip(self.args, self.flat(st)))
        x0 = [full[x] for x in fv]

        def F(x):
            return fl(*(list(x) + thv))

        def rk4(x, dt):
            for _ in range(nsub):
                hh = dt / nsub
                k1 = F(x)
                k2 = F([a + hh / 2 * b for a, b in zip(x, k1)])
                k3 = F([a + hh / 2 * b for a, b in zip(x, k2)])
                k4 = F([a + hh * b for a, b in zip(x, k3)])
                x = [a + hh / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
                     for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]
            return x

        xp, xm = rk4(x0, h), rk4(x0, -h)
        res = []
        for i, acd in enumerate(self.alpha_c_dot):  # alpha_(i+1)
            fa = sp.lambdify(fv + self.th_sym, self.alpha[i], modules="mpmath", cse=True)
            fc = sp.lambdify(fv + self.th_sym, acd, modules="mpmath", cse=True)
            num = (fa(*(xp + thv)) - fa(*(xm + thv))) / (2 * h)
            sym = fc(*(x0 + thv))
            res.append((i + 1, sym, num, abs(num - sym) / max(abs(sym), mpmath.mpf(1e-30))))
        return res


# --------------------------------------------------------------------------
# Cases
# --------------------------------------------------------------------------
CASES = [
    dict(
        name="rho2_known",
        doc="n=3, m=1, l=1, p=2, rho=2; theta[2] = -a0 known (-1.5), with nonzero "
            "gamma/c_phi/c_theta entries on it that must be ignored",
        n=3, m=1, d=[1.0, 2.0],
        basis=["sin(y)*exp(-t/2)", "t*cos(2*y)"],
        poles=[-5.0, -6.0, -7.0],
        # theta = [-a2, -a1, -a0, b1, b0, c1, c2]
        theta_min=[-2.0, -1.2, -1.5, 0.6, -0.3, -0.4, -0.3],
        theta_max=[-1.0, -0.4, -1.5, 1.4, 0.3, 0.4, 0.3],
        theta_init=[-1.5, -0.8, -1.5, 1.0, 0.0, 0.0, 0.0],
        gamma=[2.0, 1.5, 3.0, 0.8, 1.0, 4.0, 2.5],
        steps=[
            dict(g=3.0, eps1=0.5, eps2=0.4, c_phi=[0.3, 0.25, 0.9, 0.2, 0.3, 0.15, 0.2]),
            dict(g=5.0, eps1=0.8, eps2=1.0, c_phi=[0.3, 0.25, 0.9, 0.2, 0.3, 0.15, 0.2],
                 c_theta=[2.5, 3.0, 4.0, 3.5, 2.5, 5.0, 4.0]),
        ],
        seed=1001,
    ),
    dict(
        name="rho3_timebasis",
        doc="n=3, m=0, l=1, p=2, rho=3; time-varying basis with a named constant; "
            "gamma = 0 on c2 (index 5, still uncertain)",
        n=3, m=0, d=[0.5, 1.0],
        basis=["cos(w*t)*y", "atan(y)"],
        constants={"w": 3.0},
        poles=[-4.0, -5.0, -6.0],
        # theta = [-a2, -a1, -a0, b0, c1, c2]
        theta_min=[-1.5, -0.8, -0.3, 0.8, -0.2, -0.25],
        theta_max=[-0.9, -0.2, 0.3, 1.3, 0.2, 0.25],
        theta_init=[-1.2, -0.5, 0.0, 1.0, 0.0, 0.0],
        gamma=[1.0, 0.5, 2.0, 1.5, 3.0, 0.0],
        steps=[
            dict(g=2.0, eps1=1.0, eps2=0.8, c_phi=[0.2, 0.15, 0.25, 0.2, 0.1, 0.3]),
            dict(g=4.0, eps1=1.0, eps2=0.9, c_phi=[0.2, 0.15, 0.25, 0.2, 0.1, 0.3],
                 c_theta=[2.0, 3.0, 1.5, 2.5, 4.0, 1.0]),
            dict(g=6.0, eps1=1.0, eps2=1.0, c_phi=[0.2, 0.15, 0.25, 0.2, 0.1, 0.3],
                 c_theta=[1.5, 2.0, 3.0, 2.0, 1.0, 5.0]),
        ],
        seed=2002,
    ),
    dict(
        name="rho3_known",
        doc="n=4, m=1, l=2, p=1, rho=3; k given directly (poles -2,-3,-4,-5); "
            "theta[3] = -a0 and theta[5] = b0 known",
        n=4, m=1, d=[1.0, 0.3, 2.0],
        basis=["tanh(y/2)+sin(pi*t)"],
        k=[14.0, 71.0, 154.0, 120.0],
        # theta = [-a3, -a2, -a1, -a0, b1, b0, c1]
        theta_min=[-1.2, -0.6, -0.3, -0.8, 0.8, 0.4, -0.25],
        theta_max=[-0.6, -0.2, 0.3, -0.8, 1.3, 0.4, 0.25],
        theta_init=[-0.9, -0.4, 0.0, -0.8, 1.0, 0.4, 0.0],
        gamma=[1.5, 1.0, 0.5, 0.0, 2.0, 0.0, 1.2],
        steps=[
            dict(g=1.5, eps1=1.0, eps2=0.8, c_phi=[0.15, 0.2, 0.1, 0.3, 0.25, 0.3, 0.2]),
            dict(g=3.0, eps1=1.0, eps2=0.9, c_phi=[0.15, 0.2, 0.1, 0.3, 0.25, 0.3, 0.2],
                 c_theta=[1.5, 2.0, 1.2, 3.0, 2.5, 3.0, 1.8]),
            dict(g=5.0, eps1=1.0, eps2=1.0, c_phi=[0.15, 0.2, 0.1, 0.3, 0.25, 0.3, 0.2],
                 c_theta=[1.2, 1.5, 2.0, 3.0, 1.0, 3.0, 2.2]),
        ],
        seed=3003,
    ),
    dict(
        name="rho2_projection",
        doc="n=2, m=0, l=0, p=2, rho=2; states with theta_hat components exactly on "
            "their bounds so that Proj(Gamma*tau) zeroes some components",
        n=2, m=0, d=[1.0],
        basis=["sqrt(1+y^2)", "exp(-y^2)"],
        poles=[-3.0, -4.0],
        # theta = [-a1, -a0, b0, c1, c2]
        theta_min=[-2.5, -0.5, 0.5, -0.5, -0.5],
        theta_max=[-0.5, 0.5, 2.0, 0.5, 0.5],
        theta_init=[-1.5, 0.0, 1.0, 0.0, 0.0],
        gamma=[2.0, 1.0, 1.5, 5.0, 3.0],
        steps=[
            dict(g=4.0, eps1=0.4, eps2=0.3, c_phi=[0.6, 0.5, 0.4, 0.7, 0.6]),
            dict(g=8.0, eps1=0.6, eps2=0.5, c_phi=[0.6, 0.5, 0.4, 0.7, 0.6],
                 c_theta=[2.0, 2.5, 3.0, 2.0, 2.5]),
        ],
        seed=4004, projection=True,
    ),
    dict(
        name="rho3_bm_known_p0",
        doc="n=3, m=0, l=0 (d padded by 2 zeros), p=0, rho=3; b0 known; gamma=0 on a2",
        n=3, m=0, d=[2.0],
        basis=[],
        poles=[-3.0, -4.0, -5.0],
        theta_min=[-1.5, -0.8, -0.3, 1.2],
        theta_max=[-0.9, -0.2, 0.3, 1.2],
        theta_init=[-1.2, -0.5, 0.0, 1.2],
        gamma=[0.0, 0.5, 2.0, 1.5],
        steps=[
            dict(g=2.0, eps1=1.0, eps2=0.8, c_phi=[0.2, 0.15, 0.25, 0.2]),
            dict(g=4.0, eps1=1.0, eps2=0.9, c_phi=[0.2, 0.15, 0.25, 0.2], c_theta=[2.0, 3.0, 1.5, 2.5]),
            dict(g=6.0, eps1=1.0, eps2=1.0, c_phi=[0.2, 0.15, 0.25, 0.2], c_theta=[1.5, 2.0, 3.0, 2.0]),
        ],
        seed=5005,
    ),
    dict(
        name="rho4_m1_l1",
        doc="n=5, m=1, l=1 (d padded by 3 zeros), p=1, rho=4; eps_i2 = 50 and small "
            "c_theta keep the (d alpha/dy)^2/(4 eps_i2) and (d alpha/d theta c_theta)^2 "
            "damping from compounding, and the states are small and sane (|u|, k_is <= 1e5)",
        n=5, m=1, d=[1.0, 0.5],
        basis=["sin(y)+t"],
        poles=[-2.0, -3.0, -4.0, -5.0, -6.0],
        theta_min=[-1.2, -0.6, -0.3, -0.8, -0.1, 0.8, 0.4, -0.25],
        theta_max=[-0.6, -0.6, 0.3, -0.8, -0.1, 1.3, 0.9, 0.25],
        theta_init=[-0.9, -0.6, 0.0, -0.8, -0.1, 1.0, 0.6, 0.0],
        gamma=[1.5, 1.0, 0.5, 0.0, 2.0, 2.0, 1.0, 1.2],
        steps=[
            dict(g=1.5, eps1=1.0, eps2=50.0, c_phi=[0.15, 0.2, 0.1, 0.3, 0.25, 0.3, 0.2, 0.1]),
            dict(g=3.0, eps1=1.0, eps2=50.0, c_phi=[0.15, 0.2, 0.1, 0.3, 0.25, 0.3, 0.2, 0.1], c_theta=[0.3, 0.4, 0.24, 0.6, 0.5, 0.6, 0.36, 0.2]),
            dict(g=5.0, eps1=1.0, eps2=50.0, c_phi=[0.15, 0.2, 0.1, 0.3, 0.25, 0.3, 0.2, 0.1], c_theta=[0.24, 0.3, 0.4, 0.6, 0.2, 0.6, 0.44, 0.2]),
            dict(g=7.0, eps1=1.0, eps2=50.0, c_phi=[0.15, 0.2, 0.1, 0.3, 0.25, 0.3, 0.2, 0.1], c_theta=[0.24, 0.3, 0.4, 0.6, 0.2, 0.6, 0.44, 0.2]),
        ],
        # smaller states (filters w = O(0.1), y_r^(k) = O(0.1), z_i = O(0.05))
        # and only those where the law is sane: at the default scales most
        # rho = 4 states have |u| ~ 1e10..1e16, where a 1e-4 comparison of u
        # hides whole terms
        scale=dict(filt=0.1, yr0=0.16, yr=0.1, z=0.05, t=0.2),
        sane=1e5,
        seed=6006,
    ),
    dict(
        name="rho2_reference",
        doc="n=2, m=0, l=0, p=3, rho=2; a basis that reads the reference: a smooth "
            "friction in the desired velocity, a constant, and a term in y and the "
            "desired acceleration (so alpha_dot_1c carries q with yr2)",
        n=2, m=0, d=[1.0],
        basis=["tanh(yr1/V_S)", "1", "sin(y)*yr2 + cos(yr)"],
        constants={"V_S": 0.3},
        poles=[-3.0, -4.0],
        # theta = [-a1, -a0, b0, c1, c2, c3]
        theta_min=[-2.5, -0.5, 0.5, -0.6, -0.4, -0.5],
        theta_max=[-0.5, 0.5, 2.0, 0.2, 0.4, 0.5],
        theta_init=[-1.5, 0.0, 1.0, -0.2, 0.0, 0.0],
        gamma=[2.0, 1.0, 1.5, 5.0, 3.0, 2.0],
        steps=[
            dict(g=4.0, eps1=0.4, eps2=0.3, c_phi=[0.6, 0.5, 0.4, 0.7, 0.6, 0.5]),
            dict(g=8.0, eps1=0.6, eps2=0.5, c_phi=[0.6, 0.5, 0.4, 0.7, 0.6, 0.5],
                 c_theta=[2.0, 2.5, 3.0, 2.0, 2.5, 3.0]),
        ],
        sane=1e5,
        seed=7007,
    ),
    dict(
        name="rho3_reference",
        doc="n=3, m=0, l=1, p=2, rho=3; a basis in yr, yr1, yr2, y and t: stage 3 "
            "differentiates q once more, yr2 carrying the tangent y_r^(3)",
        n=3, m=0, d=[0.5, 1.0],
        basis=["tanh(yr1/V_S) + yr2*y", "cos(w*t + yr)*atan(y)"],
        constants={"V_S": 0.4, "w": 2.0},
        poles=[-4.0, -5.0, -6.0],
        # theta = [-a2, -a1, -a0, b0, c1, c2]
        theta_min=[-1.5, -0.8, -0.3, 0.8, -0.2, -0.25],
        theta_max=[-0.9, -0.2, 0.3, 1.3, 0.2, 0.25],
        theta_init=[-1.2, -0.5, 0.0, 1.0, 0.0, 0.0],
        gamma=[1.0, 0.5, 2.0, 1.5, 3.0, 2.5],
        steps=[
            dict(g=2.0, eps1=1.0, eps2=0.8, c_phi=[0.2, 0.15, 0.25, 0.2, 0.1, 0.3]),
            dict(g=4.0, eps1=1.0, eps2=0.9, c_phi=[0.2, 0.15, 0.25, 0.2, 0.1, 0.3],
                 c_theta=[2.0, 3.0, 1.5, 2.5, 4.0, 1.0]),
            dict(g=6.0, eps1=1.0, eps2=1.0, c_phi=[0.2, 0.15, 0.25, 0.2, 0.1, 0.3],
                 c_theta=[1.5, 2.0, 3.0, 2.0, 1.0, 5.0]),
        ],
        sane=1e5,
        seed=8008,
    ),
]


DEFAULT_SCALE = dict(filt=0.5, yr0=0.8, yr=0.5, z=0.2, t=2.0)


def random_state(law, spec_case, rng):
    """A plausible controller state.

    Filter states are drawn as X = A0^(-n) w with w = O(0.5), so that every
    ξ_i = A0^i η (i = 0..n) and v_i, A0^i ψ_j is O(w) instead of O(k^n).
    y is near y_r (z_1 = O(0.1)), and λ_(m+2..n) are then solved for so that
    z_2..z_ρ = O(0.1) too (α_i depends on λ_1..λ_(m+i) only, and
    v_m,i+1 = λ_(m+i+1) + terms in λ_1..λ_m), i.e. the closed loop is near its
    tracking manifold, as in operation.  θ̂ is strictly inside its bounds.
    A case's "scale" entry replaces these magnitudes (DEFAULT_SCALE)."""
    n, m, p, rho, dim = law.n, law.m, law.p, law.rho, law.dim
    Ainv = law.A0_inv_n
    sc = spec_case.get("scale", DEFAULT_SCALE)

    def filt(scale):
        w = [rng.uniform(-1, 1) * scale for _ in range(n)]
        return [float(sum(Ainv[i, j] * w[j] for j in range(n))) for i in range(n)]

    yr = [rng.uniform(-1, 1) * (sc["yr0"] if r == 0 else sc["yr"]) for r in range(rho + 1)]
    st = {
        "t": rng.uniform(0.0, sc["t"]),
        "y": yr[0] + rng.uniform(-sc["z"], sc["z"]),
        "eta": filt(sc["filt"]),
        "lambda": filt(sc["filt"]),
        "psi": [filt(sc["filt"]) for _ in range(p)],
        "theta_hat": [],
        "yr": yr,
    }
    for j in range(dim):
        lo, hi = float(law.tmin[j]), float(law.tmax[j])
        if law.known[j]:
            st["theta_hat"].append(lo)
        else:
            w = hi - lo
            st["theta_hat"].append(rng.uniform(lo + 0.1 * w, hi - 0.1 * w))
    st["_z_targets"] = [rng.uniform(-sc["z"], sc["z"]) for _ in range(1, rho)]
    place_lambda(law, st)
    return st


def place_lambda(law, st):
    """Choose λ_(m+2..n) so that z_(i+1) = st["_z_targets"][i-1], i = 1..ρ-1."""
    m = law.m
    for i in range(1, law.rho):
        ex, _, _, _ = law.evaluate(st)
        lam = list(st["lambda"])
        lam[m + i] = 0.0
        rest = law.vm_of_lambda(lam)[i]  # v_m,i+1 with λ_(m+i+1) = 0
        st["lambda"][m + i] = float(ex["alpha"][i - 1] + st["_z_targets"][i - 1] - rest)


def projection_state(law, st, rng, sidx):
    """Put some uncertain theta_hat components exactly on a bound.

    The bound is chosen after computing Gamma*tau, so that the component is
    clipped; this is iterated because tau depends on theta_hat.  In one state
    one component is deliberately put on the bound on the side where
    Gamma*tau points inward (so it must NOT be clipped)."""
    cand = [j for j in law.U if law.gam[j] != 0]
    for attempt in range(50):
        S = sorted(rng.sample(cand, rng.choice([2, 3])))
        inward = S[0] if sidx == 2 else None
        s = json.loads(json.dumps(st))
        for _ in range(20):
            _, gt, _, _ = law.evaluate(s)
            changed = False
            for j in S:
                lo, hi = float(law.tmin[j]), float(law.tmax[j])
                want_hi = gt[j] > 0
                if j == inward:
                    want_hi = not want_hi
                new = hi if want_hi else lo
                if s["theta_hat"][j] != new:
                    s["theta_hat"][j] = new
                    changed = True
            place_lambda(law, s)  # keep z_2..z_rho near their targets
            if not changed:
                break
        _, gt, clipped, margins = law.evaluate(s)
        # decisions must be robust in f64: |Gamma tau_j| clearly nonzero
        ok = all(abs(v) > 1e-6 for _, v in margins)
        nclip = len(clipped)
        if ok and not changed and nclip >= 1 and (inward is None or inward not in clipped):
            return s
    raise RuntimeError("could not construct a projection state")


def fl(x):
    return float(x)


def run_case(c):
    path_toml = os.path.join(CASES_DIR, c["name"] + ".toml")
    write_toml(path_toml, c)
    with open(path_toml, "rb") as fh:
        spec = tomllib.load(fh)
    t0 = time.time()
    law = Law(spec)
    print(f"== {c['name']}: n={law.n} m={law.m} l={law.l} p={law.p} rho={law.rho} "
          f"dim={law.dim} k={[str(x) for x in law.k]} known={[j for j in range(law.dim) if law.known[j]]} "
          f"(built in {time.time() - t0:.1f} s)")
    rng = random.Random(c["seed"])
    lines, nclipped_states, worst_f64 = [], 0, 0.0
    rejected = 0
    for sidx in range(5):
        while True:
            st = random_state(law, c, rng)
            if c.get("projection") and sidx < 4:
                st = projection_state(law, st, rng, sidx)
            ex, gt, clipped, margins = law.evaluate(st)
            sane = c.get("sane")
            if sane is None or max(abs(x) for x in [ex["u"]] + ex["k_s"]) <= sane:
                break
            rejected += 1
        if clipped:
            nclipped_states += 1
        exj = {
            "u": fl(ex["u"]),
            "z": [fl(x) for x in ex["z"]],
            "alpha": [fl(x) for x in ex["alpha"]],
            "phi": [[fl(x) for x in row] for row in ex["phi"]],
            "k_s": [fl(x) for x in ex["k_s"]],
            "tau": [fl(x) for x in ex["tau"]],
            "theta_hat_dot": [fl(x) for x in ex["theta_hat_dot"]],
        }
        assert all(mpmath.isfinite(x) for x in [ex["u"]] + ex["alpha"] + ex["tau"])
        st.pop("_z_targets", None)
        acd = [fl(x) for x in law.alpha_dot_c(st)]
        lines.append(json.dumps({"state": st, "expected": exj, "alpha_dot_c": acd}))
        worst_f64 = max(worst_f64, law.f64_rel_error(st))
        onb = [j for j, _ in margins]
        print(f"  state {sidx}: u={exj['u']!r} z={[float(f'{x:.4g}') for x in exj['z']]} "
              f"k_s={[float(f'{x:.4g}') for x in exj['k_s']]} on-bound={onb} clipped={clipped}")
        if clipped:
            print("     Gamma*tau  =", [float(f"{fl(x):.6g}") for x in gt])
            print("     theta_dot  =", [float(f"{x:.6g}") for x in exj["theta_hat_dot"]])
    with open(os.path.join(CASES_DIR, c["name"] + ".jsonl"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    if rejected:
        print(f"  {rejected} drawn states rejected as not sane (|u| or k_is > {c['sane']:g})")
    print(f"  f64 evaluation of the same expressions: max rel. deviation {worst_f64:.2e}")
    if c.get("projection"):
        assert nclipped_states >= 3, f"only {nclipped_states} states with clipping"
        print(f"  projection: {nclipped_states}/5 states have at least one clipped component")
    # self-check of the symbolic alpha_dot_c along a trajectory (first state)
    st0 = json.loads(lines[0])["state"]
    for i, sym, num, rel in law.check_alpha_c_dot(st0):
        print(f"  check: alpha_dot_{i}c symbolic={mpmath.nstr(sym, 17)} "
              f"central-diff(RK4)={mpmath.nstr(num, 17)} rel.diff={mpmath.nstr(rel, 3)}")
        assert rel < 1e-10, "alpha_dot_c self-check failed"
    return law


def main():
    os.makedirs(CASES_DIR, exist_ok=True)
    print(f"sympy {sp.__version__}, mpmath {mpmath.__version__}, python {sys.version.split()[0]}, "
          f"working precision {DPS} digits")
    start = time.time()
    # Optional case names on the command line regenerate only those cases
    # (each case seeds its own generator, so the others are unaffected).
    wanted = set(sys.argv[1:])
    unknown = wanted - {c["name"] for c in CASES}
    if unknown:
        sys.exit(f"unknown case(s): {', '.join(sorted(unknown))}")
    for c in CASES:
        if wanted and c["name"] not in wanted:
            continue
        t0 = time.time()
        run_case(c)
        print(f"  ({time.time() - t0:.1f} s)")
    print(f"all cases: {time.time() - start:.1f} s")


if __name__ == "__main__":
    main()
