#!/usr/bin/env python3
"""Mutation check of the test suite: apply one deliberate break at a time to
the tree (projection, saturation, clamp, filters, robust terms, θ layout, the
λ filter's input, the emitted steps, Theorem 1's bound, the governor, the
estimator, the ramp hold), run
the test filters that should catch it, print which tests failed, and restore
the file. A break no test catches is a hole in the suite.

    python3 tests/mutate.py          # every break (about 10 minutes on 2 cores)
    python3 tests/mutate.py 0 5      # breaks 0 and 5 only

Run it on a clean tree: it rewrites source files (and restores them).
"""
import os, subprocess, sys, re, time
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
M=[
 ("projection deleted (runtime Proj = Γτ)", "arc-core/src/theta.rs",
  "        known | ((theta_hat >= max) & (gamma_tau > 0.0)) | ((theta_hat <= min) & (gamma_tau < 0.0));",
  "        known;", ["projection","theorem_tight","saturating_loop"], ["-p","arc-core","--lib","theta"]),
 ("projection deleted in the emitted C", "arc-codegen/src/emit/c.rs",
  "if ((th >= hi && r > 0.0) || (th <= lo && r < 0.0)) {",
  "if (0) {", ["generated_c","projection"], None),
 ("saturation deleted in the emitted Rust", "arc-codegen/src/emit/rust.rs",
  '"let (u, saturated) = if u_law > {m} {{ ({m}, true) }} else if u_law < -{m} {{ (-{m}, true) }} else {{ (u_law, false) }};"',
  '"let (u, saturated) = (u_law, u_law > {m} || u_law < -{m});"', ["generated_rust","saturating_loop","generated"], None),
 ("clamp deleted (runtime θ̂ update)", "arc-core/src/theta.rs",
  "    let next = theta_hat + h * rate;\n    if next > max {",
  "    let next = theta_hat + h * rate;\n    if false {", ["saturating_loop","projection","generated_rust","generated_c"], ["-p","arc-core","--lib","theta"]),
 ("λ filter fed the unsaturated law u (runtime)", "arc-core/src/controller.rs",
  "        self.zoh.advance_filters(filters, y, u, &q[..p]);",
  "        self.zoh.advance_filters(filters, y, u_law, &q[..p]);", ["refused_samples","saturating_loop","generated_c","generated_rust"], None),
 ("ψ filter advanced with Γ_en instead of Γ_d (runtime, n a constant of the code)", "arc-core/src/filter/discretize.rs",
  "            self.advance_fixed(row, qj, &self.gamma_d);",
  "            self.advance_fixed(row, qj, &self.gamma_en);", ["filters","generated_c","generated_rust","simulation","motor_closed_form"], None),
 ("canonical h_i/(4ε_i1) robust term dropped", "arc-core/src/stage/robust.rs",
  "            (k_s, (k_s + h.scale_real(step.inv_4eps1) + disturbance) * z)",
  "            let _ = h;\n            (k_s, (k_s + disturbance) * z)", ["reference","motor_closed_form","motor_law"], None),
 ("θ layout: b̂_m read from the next entry (α_1a = −model/θ̂[n+1])", "arc-core/src/stage/first.rs",
  "        let alpha_a = -model / x.theta[n];",
  "        let alpha_a = -model / x.theta[n + 1];", ["reference","motor_closed_form","motor_law"], None),
 ("emitted C step: θ̂ advanced by 2 T_s", "arc-codegen/src/emit/c.rs",
  "double next = s->theta_hat[j] + {ts} * out[{td} + j];",
  "double next = s->theta_hat[j] + 2.0 * {ts} * out[{td} + j];", ["generated_c","saturation","reference_basis"], None),
 ("Theorem 1 bound: λρ halved (min g instead of 2 min g)", "arc-cli/src/assist/bounds.rs",
  "        let lambda = 2.0 * g_min;\n        let v_inf",
  "        let lambda = g_min;\n        let v_inf", ["assist","theorem"], ["-p","arc-cli","--lib","bounds"]),
 ("governor: θ̂ not held on saturated samples (runtime)", "arc-core/src/governor.rs",
  "        if sample.saturated {\n            // Hold θ̂",
  "        if false {\n            // Hold θ̂", ["saturation","robust_bounded"], None),
 ("emitted Rust: λ filter fed y instead of the applied u", "arc-codegen/src/emit/rust.rs",
  "        advance(&mut self.lambda, u, &GAMMA_EN);",
  "        advance(&mut self.lambda, y, &GAMMA_EN);", ["generated_rust","generated","reference_basis","saturation"], None),
 ("bounded robust term: κ doubled", "arc-core/src/stage/robust.rs",
  "pub const BOUNDED_KAPPA: f64 = 0.300_283_106_000_777_6;",
  "pub const BOUNDED_KAPPA: f64 = 0.600_566_212_001_555_2;", ["robust_bounded","theorem_bound_bounded"], ["-p","arc-core","--lib","robust"]),
 ("sampled-loop check: the one-sample map not balanced before its eigenvalues", "arc-cli/src/assist/linear.rs",
  "    balance(&mut balanced, big);",
  "    let _ = &mut balanced;", ["synthesis::a_fast_observer","sampled_check"], ["-p","arc-cli","--lib","linear"]),
 ("estimator: the regression fitted to y_k instead of the half-sample output (step hold)", "arc-core/src/estimator/least_squares.rs",
  "            (OutputHold::Step, Some(prev)) => 0.5 * (y + prev),",
  "            (OutputHold::Step, Some(_prev)) => y,", ["estimator","flagship::the_estimator"], ["-p","arc-core","--lib","estimator"]),
 ("estimator: the covariance cap never acts", "arc-core/src/estimator/least_squares.rs",
  "            if p[r][r] > limit {",
  "            if false && p[r][r] > limit {", ["estimator","flagship"], ["-p","arc-core","--lib","estimator"]),
 ("estimator: θ̂ not pulled toward the fit", "arc-core/src/estimator/least_squares.rs",
  "            theta_hat[r] = moved.clamp(design.theta_min()[r], design.theta_max()[r]);",
  "            let _ = moved;", ["estimator","flagship::the_estimator"], ["-p","arc-core","--lib","estimator"]),
 ("ramp hold: the law reads η without its ramp term (runtime)", "arc-core/src/controller.rs",
  "        if let Some(dy) = self.ramp_dy(y) {\n            self.zoh.add_ramp(s, dy);\n        }",
  "        let _ = self.ramp_dy(y);", ["ramp_hold","reference_basis","flagship::ramp_hold","assist::the_one_sample"], None),
 ("ramp hold: the emitted C commits the ramp term with the wrong sign", "arc-codegen/src/emit/c.rs",
  "s->eta[i] += arc_gamma_ramp[i] * dy;",
  "s->eta[i] -= arc_gamma_ramp[i] * dy;", ["reference_basis"], None),
]
only = sys.argv[1:] 
out=[]
for i,(name,f,a,b,filters,extra) in enumerate(M):
    if only and str(i) not in only: continue
    if a is None: continue
    p=f'{ROOT}/{f}'
    s=open(p).read()
    if a not in s:
        print(f'[{i}] {name}: PATTERN NOT FOUND', flush=True); continue
    open(p,'w').write(s.replace(a,b,1))
    t0=time.time()
    failed=[]
    try:
        r=subprocess.run(['cargo','test','-q','-p','arc','--test','it','--no-fail-fast','--']+filters,cwd=ROOT,capture_output=True,text=True)
        failed+=re.findall(r'^(\S+) --- FAILED', r.stdout, re.M)
        if 'error[' in r.stderr or 'could not compile' in r.stderr:
            failed.append('BUILD-ERROR: '+ '\n'.join(l for l in r.stderr.splitlines() if 'error' in l)[:300])
        if extra:
            r2=subprocess.run(['cargo','test','-q']+extra[:3]+['--no-fail-fast','--']+extra[3:],cwd=ROOT,capture_output=True,text=True)
            failed+=[x+' (unit)' for x in re.findall(r'^(\S+) --- FAILED', r2.stdout, re.M)]
    finally:
        open(p,'w').write(s)
        # proptest saves the failing seeds of a broken tree: not ours to keep.
        subprocess.run(['git','clean','-fdq','--','tests/proptest-regressions','arc-core/proptest-regressions'],cwd=ROOT)
    print(f'[{i}] {name}: caught by {len(failed)}: {failed}  ({time.time()-t0:.0f} s)', flush=True)
