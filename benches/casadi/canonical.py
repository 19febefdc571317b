"""The canonical stages of the output-feedback ARC law built on CasADi SX, with
CasADi's own algorithmic differentiation for the terms each stage takes from
the previous one (``jacobian`` for d alpha_(i-1)/dy and d alpha_(i-1)/d theta_hat,
``jtimes`` for the calculable derivative alpha_(i-1)c') -- written from the
definitions, independently of ARC's dual-number recursion.

Definitions (theta = [-a_(n-1) .. -a_0, b_m .. b_0, c_1 .. c_p], b_m at index n):

- A0: first column -k, ones on the super-diagonal; xi_i = A0^i eta
  (i < n), xi_n = -A0^n eta, v_i = A0^i lambda; d = [0 .. 0, d_l .. d_0].
- omega = [xi_(n-1),2 .. xi_0,2, v_m,2 .. v_0,2, psi_1,2 .. psi_p,2] (second
  components) with y added to its first entry; omega_bar = omega with entry n
  set to 0. Sums and norms over parameters run over the uncertain ones only
  (theta_min < theta_max), M = ||theta_max - theta_min||^2.
- Step 1: z1 = y - y_r, a1a = -(xi_n,2 + theta_hat' omega_bar - y_r')/b_hat,
  phi1 = omega_bar + e_b a1a, k1s = g1 + sum (c_phi1 Gamma phi1)^2,
  alpha1 = a1a - (k1s + M |phi1|^2/(4 eps11) + 1/(4 eps12)) z1 / b_min.
- Step i >= 2: z_i = v_m,i - alpha_(i-1); alpha_(i-1)c' along the calculable
  dynamics (theta_hat frozen, u absent): y' = xi_n,2 + theta_hat' omega,
  eta' = A0 eta + e_n y, lambda' = A0 lambda, psi_j' = A0 psi_j + d q_j(y, t),
  y_r^(k)' = y_r^(k+1), t' = 1;
  alpha_ia = -b_hat z1 + k_2 v_m,1 + alpha_1c' (i = 2),
  alpha_ia = -z_(i-1) + k_i v_m,1 + alpha_(i-1)c' (i >= 3);
  phi_2 = e_b z1 - (d alpha_1/dy) omega, phi_i = -(d alpha_(i-1)/dy) omega;
  k_is = g_i + sum (d alpha_(i-1)/d theta_hat_r c_theta_i,r)^2 + sum (c_phi_i Gamma phi_i)^2;
  alpha_i = alpha_ia - (k_is + M |phi_i|^2/(4 eps_i1) + (d alpha_(i-1)/dy)^2/(4 eps_i2)) z_i.
- u = alpha_rho - v_m,rho+1 (0 when rho = n); tau = sum phi_i z_i;
  theta_hat' = Proj(Gamma tau).
"""

from motor_closed_form import project


def canonical_law(ca, spec, xs):
    """``out = [u, z, alpha, tau, theta_hat_dot]`` as SX expressions of the list
    of scalar input symbols ``xs`` (ARC's layout)."""
    n, m, p, dim, rho = spec.n, spec.m, spec.p, spec.dim, spec.rho
    k = spec.k
    X = ca.vertcat(*xs)
    t, y = xs[0], xs[1]
    eta = xs[spec.eta():spec.eta() + n]
    lam = xs[spec.lam():spec.lam() + n]
    psi = [xs[spec.psi() + j * n:spec.psi() + (j + 1) * n] for j in range(p)]
    th = xs[spec.theta():spec.theta() + dim]
    yr = xs[spec.yr():spec.yr() + rho + 1]
    unc = spec.uncertain
    nb = spec.b_index
    m_sq = sum((spec.theta_max[r] - spec.theta_min[r]) ** 2 for r in unc)
    b_min = spec.theta_min[nb]
    d = [0.0] * (n - len(spec.d)) + list(spec.d)
    q = [f(y, t) for f in spec.basis_functions(ca)]

    def a0(x):
        return [-k[i] * x[0] + (x[i + 1] if i + 1 < n else 0.0) for i in range(n)]

    def powers(x, count):
        out = [list(x)]
        for _ in range(count - 1):
            out.append(a0(out[-1]))
        return out

    xi = powers(eta, n + 1)  # xi[i] = A0^i eta
    xi_n2 = -xi[n][1]
    v = powers(lam, m + 1)
    omega = [xi[i][1] for i in range(n - 1, -1, -1)] + [v[i][1] for i in range(m, -1, -1)] + [pj[1] for pj in psi]
    omega[0] = omega[0] + y
    omega_bar = list(omega)
    omega_bar[nb] = 0.0
    y_hat_dot = xi_n2 + sum(th[j] * omega[j] for j in range(dim))
    eta_dot = [a + (y if i == n - 1 else 0.0) for i, a in enumerate(a0(eta))]
    lam_dot = a0(lam)
    psi_dot = [[a + d[i] * q[j] for i, a in enumerate(a0(psi[j]))] for j in range(p)]
    yr_dot = list(yr[1:]) + [0.0]
    X_dot = ca.vertcat(1.0, y_hat_dot, *eta_dot, *lam_dot, *[e for row in psi_dot for e in row], *([0.0] * dim), *yr_dot)
    theta_vec = ca.vertcat(*th)

    def robust(i, phi):
        s = spec.steps[i - 1]
        k_s = s["g"] + sum((s["c_phi"][r] * spec.gamma[r] * phi[r]) ** 2 for r in unc)
        h = m_sq * sum(phi[r] * phi[r] for r in unc)
        return k_s, h / (4.0 * s["eps1"])

    z = [y - yr[0]]
    a1a = -(xi_n2 + sum(th[j] * omega_bar[j] for j in range(dim)) - yr[1]) / th[nb]
    phi1 = list(omega_bar)
    phi1[nb] = phi1[nb] + a1a
    k1s, h1 = robust(1, phi1)
    alpha = [a1a - (k1s + h1 + 1.0 / (4.0 * spec.steps[0]["eps2"])) * z[0] / b_min]
    phis = [phi1]
    for i in range(2, rho + 1):
        prev = alpha[-1]
        a_dot_c = ca.jtimes(prev, X, X_dot)
        a_y = ca.jacobian(prev, y)
        a_th = ca.jacobian(prev, theta_vec)
        z_i = v[m][i - 1] - prev
        if i == 2:
            a_ia = -th[nb] * z[0] + k[1] * v[m][0] + a_dot_c
            phi = [-a_y * w for w in omega]
            phi[nb] = phi[nb] + z[0]
        else:
            a_ia = -z[-1] + k[i - 1] * v[m][0] + a_dot_c
            phi = [-a_y * w for w in omega]
        k_s, h = robust(i, phi)
        k_s = k_s + sum((a_th[r] * spec.c_theta(i, r)) ** 2 for r in unc)
        s = spec.steps[i - 1]
        alpha.append(a_ia - (k_s + h + a_y * a_y / (4.0 * s["eps2"])) * z_i)
        z.append(z_i)
        phis.append(phi)
    u = alpha[-1] - (v[m][rho] if rho < n else 0.0)
    tau = [sum(phis[i][r] * z[i] for i in range(rho)) for r in range(dim)]
    thd = [project(ca, th[r], spec.theta_min[r], spec.theta_max[r], spec.gamma_eff(r) * tau[r]) for r in range(dim)]
    return [u] + z + alpha + tau + thd
