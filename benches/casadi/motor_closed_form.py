"""The linear motor's hand-derived closed-form law (n = 2, m = 0, p = 4, rho = 2)
on CasADi SX: a line-by-line port of ``tests/it/motor_closed_form.rs`` (its
module docs carry the derivation), gains and bounds read from the spec.

The closed form assumes the motor's structure: theta = [-a1, -a0, b0, c1..c4]
with -a0 known, q = [cos x, sin x, cos 3x, sin 3x] with x = 2 pi y / P (the
third harmonic by the triple-angle identities, one sine and one cosine).
"""

import math


def motor_law(ca, spec, X):
    """``out = [u, z (2), alpha (2), tau (7), theta_hat_dot (7)]`` as a list of
    SX expressions of the flat input symbols ``X`` (ARC's layout)."""
    assert (spec.n, spec.m, spec.p, spec.dim) == (2, 0, 4, 7), "the motor's structure"
    unc = spec.uncertain
    assert unc == [0, 2, 3, 4, 5, 6], "theta_1 = -a0 known, the rest uncertain"
    unc_not_b = [r for r in unc if r != 2]
    k1, k2 = spec.k
    g = [s["g"] for s in spec.steps]
    eps1 = [s["eps1"] for s in spec.steps]
    eps2 = [s["eps2"] for s in spec.steps]
    tmin, tmax = spec.theta_min, spec.theta_max
    # MotorConstants::new: everything that depends on the gains only.
    m_sq = sum((tmax[r] - tmin[r]) ** 2 for r in unc)
    inv_bmin = 1.0 / tmin[2]
    inv_4e12 = 0.25 / eps2[0]
    m_4e11 = 0.25 * m_sq / eps1[0]
    kappa1_0 = (g[0] + inv_4e12) * inv_bmin
    m_4e21 = 0.25 * m_sq / eps1[1]
    inv_4e22 = 0.25 / eps2[1]
    w1sq = [0.0] * 7
    w2sq = [0.0] * 7
    cth2sq = [0.0] * 7
    nu_b = [0.0] * 7
    for r in unc:
        w1sq[r] = (spec.steps[0]["c_phi"][r] * spec.gamma[r]) ** 2
        w2sq[r] = (spec.steps[1]["c_phi"][r] * spec.gamma[r]) ** 2
        cth2sq[r] = spec.c_theta(2, r) ** 2
        nu_b[r] = (w1sq[r] + m_4e11) * inv_bmin
    gamma = [spec.gamma_eff(r) for r in range(7)]
    two_pi_over_p = 2.0 * math.pi / spec.constants["P"]

    y = X[1]
    eta1, eta2 = X[spec.eta()], X[spec.eta() + 1]
    lam1, lam2 = X[spec.lam()], X[spec.lam() + 1]
    psi = [[X[spec.psi() + 2 * j], X[spec.psi() + 2 * j + 1]] for j in range(4)]
    th = [X[spec.theta() + r] for r in range(7)]
    yr, yr_d, yr_dd = X[spec.yr()], X[spec.yr() + 1], X[spec.yr() + 2]
    psi2 = [psi[j][1] for j in range(4)]

    # alpha1 and its partials.
    w0 = y - k2 * eta1
    eta1_dot = eta2 - k1 * eta1
    n1 = (k2 * eta1_dot + th[0] * w0 + th[1] * eta2 + th[3] * psi2[0] + th[4] * psi2[1]
          + th[5] * psi2[2] + th[6] * psi2[3] - yr_d)
    inv_b = 1.0 / th[2]
    a1a = -n1 * inv_b
    phi1 = [w0, eta2, a1a, psi2[0], psi2[1], psi2[2], psi2[3]]
    sum_w = 0.0
    sum_nu = 0.0
    for r in unc:
        sq = phi1[r] * phi1[r]
        sum_w = sum_w + w1sq[r] * sq
        sum_nu = sum_nu + nu_b[r] * sq
    k1s = g[0] + sum_w
    kappa1 = kappa1_0 + sum_nu
    z1 = y - yr
    alpha1 = a1a - kappa1 * z1
    z1x2 = 2.0 * z1
    sigma = (1.0 - z1x2 * nu_b[2] * a1a) * inv_b
    zm0 = z1x2 * nu_b[0] * w0
    d_y = -sigma * th[0] - zm0 - kappa1
    d_eta = [k2 * (sigma * (k1 + th[0]) + zm0), -sigma * (k2 + th[1])]
    d_psi2 = [-(sigma * th[3 + j] + z1x2 * nu_b[3 + j] * psi2[j]) for j in range(4)]
    x = two_pi_over_p * y
    sn, cs = ca.sin(x), ca.cos(x)
    q = [cs, sn, cs * (4.0 * cs * cs - 3.0), sn * (3.0 - 4.0 * sn * sn)]
    y_hat_dot = n1 + yr_d + th[2] * lam2
    alpha1_dot_c = d_y * y_hat_dot + d_eta[0] * eta1_dot + d_eta[1] * w0 + kappa1 * yr_d + sigma * yr_dd
    for j in range(4):
        alpha1_dot_c = alpha1_dot_c + d_psi2[j] * (q[j] - k2 * psi[j][0])

    # Step 2 (final).
    a_y = d_y
    z2 = lam2 - alpha1
    phi2 = [-a_y * phi1[r] for r in range(7)]
    phi2_b = z1 - a_y * lam2
    phi2[2] = phi2_b
    s_th = 0.0
    s_w2 = 0.0
    s_n = 0.0
    for r in unc_not_b:
        sq = phi1[r] * phi1[r]
        s_th = s_th + cth2sq[r] * sq
        s_w2 = s_w2 + w2sq[r] * sq
        s_n = s_n + sq
    s_th = s_th + cth2sq[2] * phi1[2] * phi1[2]
    ay2 = a_y * a_y
    pb2 = phi2_b * phi2_b
    k2s = g[1] + sigma * sigma * s_th + ay2 * s_w2 + w2sq[2] * pb2
    kappa2 = k2s + m_4e21 * (ay2 * s_n + pb2) + ay2 * inv_4e22
    alpha2 = -th[2] * z1 + k2 * lam1 + alpha1_dot_c - kappa2 * z2

    tau = [phi1[r] * z1 + phi2[r] * z2 for r in range(7)]
    thd = [project(ca, th[r], tmin[r], tmax[r], gamma[r] * tau[r]) for r in range(7)]
    return [alpha2, z1, z2, alpha1, alpha2] + tau + thd


def project(ca, th, lo, hi, v):
    """Proj(Gamma tau) for one component: 0 at an active bound pushing outward."""
    blocked = ca.logic_or(ca.logic_and(th >= hi, v > 0), ca.logic_and(th <= lo, v < 0))
    return ca.if_else(blocked, 0.0, v)
