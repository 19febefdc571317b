"""The states both implementations are timed and cross-checked on.

The motor's are those of ``tests/it/motor_closed_form.rs``'s
``random_motor_state`` (seeds 1..64, the states of ``cargo bench --bench
motor``), ported bit for bit: the same xorshift64* generator seeded through
splitmix64. Other designs get seeded states of O(1) magnitudes with theta_hat
inside its bounds.
"""

import math
import random

MASK = (1 << 64) - 1


class XorShift:
    """xorshift64* seeded through splitmix64 (every seed, 0 included, works)."""

    def __init__(self, seed):
        z = (seed + 0x9E3779B97F4A7C15) & MASK
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        self.s = (z ^ (z >> 31)) | 1

    def unit(self):
        """Uniform in [0, 1)."""
        s = self.s
        s ^= s >> 12
        s ^= (s << 25) & MASK
        s ^= s >> 27
        self.s = s
        return (((s * 0x2545F4914F6CDD1D) & MASK) >> 11) / float(1 << 53)


def motor_state(spec, seed):
    """``random_motor_state(seed)`` as ARC's flat input vector."""
    k1, k2 = 400.0, 4e4
    rng = XorShift(seed)

    def uni(lo, hi):
        return lo + (hi - lo) * rng.unit()

    ph = uni(0.0, 2.0 * math.pi)
    yr = [0.05 * math.sin(ph), 0.3 * math.cos(ph), -2.0 * math.sin(ph)]
    y = min(max(yr[0] + uni(-0.05, 0.05), -0.1), 0.1)
    v = uni(-0.5, 0.5)
    e = uni(-1e-3, 1e-3)
    eta = [(y + e) / k2, (v + k1 * y) / k2]
    uu, du = uni(-5.0, 5.0), uni(-500.0, 500.0)
    lam = [uu / k2, (du + k1 * uu) / k2]
    psi = []
    for _ in range(4):
        a, b = uni(-1.0, 1.0), uni(-60.0, 60.0)
        psi += [a / k2, (b + k1 * a) / k2]
    theta = [0.0] * 7
    for r in [0, 2, 3, 4, 5, 6]:
        theta[r] = uni(spec.theta_min[r], spec.theta_max[r])
    t = uni(0.0, 10.0)
    return [t, y] + eta + lam + psi + theta + yr


def generic_state(spec, seed):
    """A seeded state of O(1) magnitudes: t in [0, 5], y and the filters in
    [-0.5, 0.5], theta_hat uniform in its bounds, y_r^(k) in [-1, 1]."""
    rng = random.Random(seed)
    n, p = spec.n, spec.p
    x = [rng.uniform(0.0, 5.0), rng.uniform(-0.5, 0.5)]
    x += [rng.uniform(-0.5, 0.5) for _ in range(2 * n + p * n)]
    x += [rng.uniform(lo, hi) for lo, hi in zip(spec.theta_min, spec.theta_max)]
    x += [rng.uniform(-1.0, 1.0) for _ in range(spec.rho + 1)]
    return x
