"""The parts of an ARC spec file the CasADi peer needs, read with the standard
library (``tomllib``), and the flat input layout of ARC's generated ``NAME_eval``:

``in  = [t, y, eta (n), lambda (n), psi (p rows of n), theta_hat (dim), yr (rho + 1)]``
``out = [u, z (rho), alpha (rho), tau (dim), theta_hat_dot (dim)]``

Basis expressions are the spec language's: numbers, ``y``, ``t``, ``pi``, the
spec's constants, ``+ - * / ^``, parentheses and ``sin cos tan exp ln sqrt tanh
atan``; they are evaluated here on CasADi symbols (``^`` is ``**``).
"""

import math
import tomllib
from pathlib import Path


class Spec:
    """Dimensions, observer gains, bounds and step gains of one spec file."""

    def __init__(self, path):
        self.path = Path(path)
        doc = tomllib.loads(self.path.read_text())
        plant = doc["plant"]
        self.n, self.m = plant["n"], plant["m"]
        self.rho = self.n - self.m
        self.d = plant["d"]
        self.basis = plant.get("basis", [])
        self.p = len(self.basis)
        self.constants = doc.get("constants", {})
        obs = doc["observer"]
        self.k = obs["k"] if "k" in obs else observer_gains(obs["poles"])
        ad = doc["adaptation"]
        self.theta_min, self.theta_max = ad["theta_min"], ad["theta_max"]
        self.theta_init, self.gamma = ad["theta_init"], ad["gamma"]
        self.dim = self.n + self.m + 1 + self.p
        self.steps = doc["step"]
        ctl = doc.get("controller", {})
        self.sample_time = ctl.get("sample_time")
        # Known parameters (theta_min = theta_max) take part in no sum.
        self.uncertain = [j for j in range(self.dim) if self.theta_min[j] < self.theta_max[j]]
        self.b_index = self.n

    def gamma_eff(self, j):
        """Gamma_j, 0 on a known parameter."""
        return self.gamma[j] if j in self.uncertain else 0.0

    def c_theta(self, i, j):
        """C_theta of step i (1-based), 0 where the spec has none (step 1)."""
        return self.steps[i - 1].get("c_theta", [0.0] * self.dim)[j]

    # Offsets of the flat input and output vectors (ARC's Layout).
    def eta(self):
        return 2

    def lam(self):
        return 2 + self.n

    def psi(self):
        return 2 + 2 * self.n

    def theta(self):
        return 2 + 2 * self.n + self.p * self.n

    def yr(self):
        return self.theta() + self.dim

    def in_len(self):
        return self.yr() + self.rho + 1

    def out_len(self):
        return 1 + 2 * self.rho + 2 * self.dim

    def basis_functions(self, lib):
        """The basis as Python callables ``q_j(y, t)`` over the functions of ``lib``
        (a module or object with ``sin``, ``cos``, ... : ``casadi`` or ``math``)."""
        names = {
            "sin": lib.sin, "cos": lib.cos, "tan": lib.tan, "exp": lib.exp,
            "ln": lib.log, "sqrt": lib.sqrt, "tanh": lib.tanh, "atan": lib.atan,
            "pi": math.pi,
        }
        names.update(self.constants)
        funcs = []
        for text in self.basis:
            code = compile(text.replace("^", "**"), f"{self.path}:basis", "eval")
            funcs.append(lambda y, t, code=code: eval(code, {"__builtins__": {}}, dict(names, y=y, t=t)))
        return funcs


def observer_gains(poles):
    """k with det(sI - A0) = s^n + k1 s^(n-1) + ... + kn: the monic polynomial of
    the poles (numbers, or [re, im] for one complex pole; conjugates are listed
    separately), highest power first, leading 1 dropped."""
    coeffs = [complex(1.0)]
    for p in poles:
        r = complex(p[0], p[1]) if isinstance(p, list) else complex(p)
        nxt = coeffs + [0j]
        for i in range(1, len(nxt)):
            nxt[i] -= r * coeffs[i - 1]
        coeffs = nxt
    return [c.real for c in coeffs[1:]]
