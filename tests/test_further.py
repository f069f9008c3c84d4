"""The thesis's further research (section 6.2) as blocks (issue 19): LuGre friction, a full-order observer
and integral action, each checked against a closed form, a second method or an invariant, and the
combined loop through every command.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

import oracles
from fricobs import config, engine
from fricobs import params as P
from fricobs.analysis import stability as S
from fricobs.model import composed, kernels, loop
from fricobs.model import friction as fr
from fricobs.model.layout import BLOCK_STATES, compose

ASYM = {"positive": (0.5735, 0.3990, 0.0688, 0.0828, 1.0), "negative": (0.5123, 0.3887, 0.0817, 0.0790, 1.7)}
LUGRE = {"friction.model": "lugre", "friction.treatment": None, "friction.eta": None}


def fricobs(*args, check=False):
    return subprocess.run([sys.executable, "-m", "fricobs", *args], capture_output=True, text=True, check=check)


def default(overrides: dict):
    return config.override(config.load(None, []), overrides)


# ---------------------------------------------------------------- LuGre


@pytest.mark.parametrize("v", [-2.0, -0.3, -0.05, -1e-3, 1e-3, 0.02, 0.0688, 0.4, 3.0])
def test_lugre_at_constant_velocity_is_the_static_curve(v):
    """At constant velocity the bristle state settles at z = g(v) sgn(v) / sigma0, where z' = 0 and the
    friction is the static law g(v) sgn(v) (asymmetric friction: each side its own curve, beta = 1.7 on
    the negative side)."""
    rec = P.make(J=0.026, n1=0.4, n2=0.02, L=74.0, r=1.0, sigma0=3e4, sigma1=0.7, **ASYM)
    p = P.frozen(rec)
    g = fr.stribeck_curve(v, *(ASYM["positive"] if v > 0 else ASYM["negative"])[:3],
                          (ASYM["positive"] if v > 0 else ASYM["negative"])[4])
    z_ss = g * math.copysign(1.0, v) / 3e4
    dz, f = fr.lugre(v, z_ss, p)
    assert abs(dz) <= 1e-15 * abs(v)
    assert f == pytest.approx(g * math.copysign(1.0, v), rel=1e-13)


def test_lugre_bristle_relaxes_with_its_closed_form():
    """At constant v the bristle equation is linear in z: z(t) = z_ss + (z0 - z_ss) exp(-sigma0 |v| t / g(v));
    the compiled kernel, integrated by scipy's Radau, follows it."""
    sigma0, v, z0 = 2e3, -0.05, 1e-4
    p = P.frozen(P.make(J=0.026, n1=0.4, n2=0.02, L=74.0, r=1.0, sigma0=sigma0, **ASYM))
    neg = ASYM["negative"]
    g = fr.stribeck_curve(v, neg[0], neg[1], neg[2], neg[4])
    z_ss = -g / sigma0
    ts = np.linspace(0.0, 0.01, 11)
    sol = solve_ivp(lambda t, z: [fr.lugre(v, z[0], p)[0]], (0.0, 0.01), [z0], method="Radau", t_eval=ts,
                    rtol=1e-11, atol=1e-16)
    exact = z_ss + (z0 - z_ss) * np.exp(-sigma0 * abs(v) * ts / g)
    np.testing.assert_allclose(sol.y[0], exact, rtol=1e-8, atol=1e-14)


def test_lugre_approaches_the_exact_stick_slip_loop():
    """Under-compensated (r = 0.5) from x1 = 1 the exact event-driven loop sticks at x1*; the LuGre loop with
    the same curve and the rule (4.2) as compensation sticks ever closer to it as sigma0 grows (its
    pre-sliding displacement, about u / sigma0, vanishes). Measured: |x1 - x1*| = 2.6e-3, 5.0e-4, 7.2e-5,
    1.1e-5 for sigma0 = 1e3 ... 1e6, a rate of about sigma0^-0.83 over the last two decades."""
    base = {"simulation.t_end": 20.0, "compensation.r": 0.5}
    exact = engine.simulate(default({**base, "friction.treatment": "event", "friction.eta": None}), detail=False)
    x1_exact = exact.layout.final(exact.x, "x1")
    errors = []
    sigmas = [1e3, 1e4, 1e5, 1e6]
    for s0 in sigmas:
        cfg = default({**base, **LUGRE, "friction.sigma0": s0, "simulation.x0": [1.0, 0.0, 0.0, 0.0]})
        tr = engine.simulate(cfg, detail=False)
        assert tr.layout.names == ("x1", "x2", "z", "xh")
        errors.append(abs(tr.layout.final(tr.x, "x1") - x1_exact))
    assert all(b < a for a, b in zip(errors, errors[1:], strict=False)), errors
    assert errors[-1] < 2e-5
    rate = np.polyfit(np.log10(sigmas[1:]), np.log10(errors[1:]), 1)[0]
    assert -1.2 < rate < -0.6, rate


# ---------------------------------------------------------------- full-order observer


FULL = {"observer.kind": "full", "observer.L": None, "observer.l1": 150.0, "observer.l2": 5625.0}
NO_FRICTION = {"friction.treatment": None, "friction.eta": None, "friction.model": "smooth", "friction.eps": 1e4,
               "friction.Fs": 1e-300, "friction.Fc": 1e-300}


@pytest.mark.parametrize("ni", [None, 0.8])
def test_full_observer_error_without_friction_is_its_linear_closed_form(ni):
    """With the friction levels at zero (1e-300 Nm) and the observer's b equal to the plant's, the
    estimation error [x1 - xh1, x2 - xh] obeys e' = [[-l1, 1], [-l2, -b/J]] e whatever the controller does
    (integral action included): the run follows expm(A t) e(0)."""
    over = {**NO_FRICTION, **FULL, "simulation.t_end": 0.2, "simulation.output_dt": 0.01,
            "simulation.x0": [0.3, -0.2, 0.0, 0.1] + ([0.0] if ni is not None else [])}
    if ni is not None:
        over["controller.ni"] = ni
    cfg = default(over)
    tr = engine.simulate(cfg, detail=False)
    lay = tr.layout
    assert lay.names[:4] == ("x1", "x2", "xh1", "xh")
    e = np.column_stack([lay.column(tr.x, "x1") - lay.column(tr.x, "xh1"),
                         lay.column(tr.x, "x2") - lay.column(tr.x, "xh")])
    J, b = cfg.plant.J, cfg.friction.b
    A = np.array([[-150.0, 1.0], [-5625.0, -b / J]])
    exact = np.array([expm(A * t) @ e[0] for t in tr.t])
    np.testing.assert_allclose(e, exact, rtol=0, atol=1e-8 * np.abs(e[0]).max())
    assert np.abs(e[-1]).max() < 1e-3 * np.abs(e[0]).max()  # it decays (l1, l2 > 0)


def test_full_observer_linearisation_is_the_hand_derived_matrix():
    """At the origin of the smooth loop the composed Jacobian with the full-order observer is the linear
    system derived by hand (f'(0) = (2/pi) eps Fs); the numerical Hopf value makes that matrix critical."""
    cfg = default({"friction.treatment": None, "friction.eta": None, "friction.model": "smooth",
                   "friction.eps": 1e3, **FULL, "compensation.r": 0.9, "simulation.x0": [0.0] * 4})
    J, n1, n2, b, Fs = cfg.plant.J, cfg.controller.n1, cfg.controller.n2, cfg.friction.b, cfg.friction.Fs
    l1, l2, bo = 150.0, 5625.0, cfg.observer_b()

    def hand(r):
        df = 2 / np.pi * 1e3 * Fs
        return np.array([[0, 1, 0, 0],
                         [-n1 / J, -(b + df) / J, 0, (-n2 + r * df) / J],
                         [l1, 0, -l1, 1],
                         [-n1 / J + l2, 0, -l2, (-n2 - bo) / J]])

    # central differences of the composed kernels: the truncation and rounding of the step leave 3.6e-12 of the
    # largest entry (f'(0)/J = 1.3e4 1/s); entries that are 0 by hand are exactly 0; allowed 1e-10 relative
    np.testing.assert_allclose(S.loop_jacobian(cfg, 0.9), hand(0.9), rtol=1e-10, atol=0)
    res = S.loop_stability(cfg)
    assert res.stable and res.r_hopf is not None
    crit = np.linalg.eigvals(hand(res.r_hopf))
    # at r_hopf the critical pair is on the axis: d Re(lambda)/dr = 18 1/s times Brent's xtol 1e-14, and eigvals'
    # backward error eps |A| = 3e-12 1/s, bound it; measured 2e-13 1/s (of |lambda| up to 1.3e4); allowed 1e-10
    assert abs(np.max(crit.real)) < 1e-10
    # the second way (bisection of the Routh-Hurwitz test, xtol 1e-14): measured 1.6e-14 relative; allowed 1e-12
    assert res.r_hopf_numeric == pytest.approx(res.r_hopf, rel=1e-12)


def test_numeric_hopf_value_of_the_thesis_loop_is_5_6():
    """The generic numerical procedure (scan of the largest real part, Brent; Routh-Hurwitz bisected) on the
    thesis's loop gives the closed form (5.6)."""
    cfg = config.load("configs/table-5.2.yaml", [])
    res = S.loop_stability(cfg)
    assert res.r_hopf == pytest.approx(S.hopf_value(cfg), rel=1e-10)
    assert res.r_hopf_numeric == pytest.approx(S.hopf_value(cfg), rel=1e-9)


@pytest.mark.parametrize(("factor", "grows"), [(0.97, True), (1.03, False)])
def test_full_order_frozen_slope_bound_separates_growth_from_decay(factor, grows):
    """The full-order bound (critical-gain: l2 / l1 > L_c, on the smooth model's exact L_c from inf f'): the
    nonlinear error equations, driven at the velocity v* of the steepest friction slope (x2 = v* held),
    decay just above the bound and grow just below it."""
    from fricobs.analysis import critical_gain as cg

    cfg = default({"friction.treatment": None, "friction.eta": None, "friction.model": "smooth",
                   "friction.eps": 1e4, "observer.kind": "full", "observer.L": None, "observer.l1": 200.0,
                   "observer.l2": 200.0 * 60.0, "simulation.x0": [0.0] * 4})
    rec = P.from_config(cfg)
    p = P.frozen(rec)
    slope, v_star = cg.smooth_slope_infimum(rec, True)
    J, b = cfg.plant.J, cfg.observer_b()
    lc = (-slope - b) / J
    assert cg.critical_gain(cfg).L_c_exact == pytest.approx(lc, rel=1e-12)
    l1, l2 = 2.0 * lc, 2.0 * lc * lc * factor

    def rhs(t, e):
        e1, e2 = e
        return [e2 - l1 * e1, -l2 * e1 - (b * e2 + fr.smooth(v_star, p) - fr.smooth(v_star - e2, p)) / J]

    e0 = [0.0, 1e-7]  # small: the slope stays frozen at v*
    sol = solve_ivp(rhs, (0.0, 100.0 / lc), e0, method="RK45", rtol=1e-10, atol=1e-20)
    ratio = np.abs(sol.y[:, -1]).max() / 1e-7
    assert (ratio > 1.0) if grows else (ratio < 1.0), ratio
    res = cg.critical_gain(config.override(cfg, {"observer.l1": l1, "observer.l2": l2}))
    assert res.observer == "full" and res.L == pytest.approx(l2 / l1)
    assert (res.L > res.L_c_exact) is (not grows)


@pytest.mark.parametrize(("ratio", "origin"), [(0.9, False), (1.1, True)])
def test_full_order_bound_l2_over_l1_decides_the_rest_state(ratio, origin):
    """The rest states of the derivation: at l2/l1 = 0.9 L_c the loop (r = 1, switch model, Table 2.1's
    asymmetric friction, L_c+ = 94.44) stops off the origin with e != 0, at 1.1 L_c it reaches the origin
    (l1 = 2 L_c)."""
    lc = 94.44
    over = {"friction.positive": {"Fs": 0.5735, "Fc": 0.3990, "vs": 0.0688, "b": 0.0828, "beta": 1},
            "friction.negative": {"Fs": 0.5123, "Fc": 0.3887, "vs": 0.0817, "b": 0.0790, "beta": 1},
            "friction.Fs": None, "friction.Fc": None, "friction.vs": None, "friction.b": None, "friction.beta": None,
            "observer.kind": "full", "observer.L": None, "observer.l1": 2.0 * lc, "observer.l2": 2.0 * lc * ratio * lc,
            "simulation.t_end": 60.0, "simulation.x0": [0.5, 0.0, 0.0, 0.0]}
    cfg = default(over)
    from fricobs import experiment
    from fricobs.analysis import critical_gain as cg

    res = cg.critical_gain(cfg)
    assert res.L_c == pytest.approx(94.44, abs=0.005) and (res.L > res.L_c) is origin
    run = experiment.run(cfg, tail=20.0, detail=False)
    final = run.trajectory.x[-1]
    e = abs(final[1] - final[3])
    if origin:
        assert run.steady.classification == "rest_origin" and e < 1e-9
    else:
        assert run.steady.classification != "rest_origin" and e > 1e-4


# ---------------------------------------------------------------- integral action


def test_integral_action_leaves_no_rest_off_the_origin():
    """Under-compensated (r = 0.5, switch model) the PD loop rests on its equilibrium set at x1* = 0.419 rad;
    with integral action it cannot rest off the origin (at rest q' = x1 != 0 winds the torque up until the
    link breaks away): it hunts around 0, and since q is bounded along the cycle, the mean position over the
    tail is near 0 (measured: -0.0015 rad against 0.419)."""
    base = {"simulation.t_end": 300.0, "compensation.r": 0.5, "simulation.output_dt": 0.005}
    pd = engine.simulate(default(base), detail=False)
    x1_rest = pd.layout.final(pd.x, "x1")
    assert x1_rest == pytest.approx(0.41896, abs=1e-4)
    tr = engine.simulate(default({**base, "controller.ni": 0.1, "simulation.x0": [1.0, 0.0, 0.0, 0.0]}), detail=False)
    x1, q = tr.layout.column(tr.x, "x1"), tr.layout.column(tr.x, "q")
    tail = tr.t > 150.0
    crossings = np.count_nonzero(np.diff(np.sign(x1[tail])) != 0)
    assert crossings >= 2
    assert abs(x1[tail].mean()) < 0.01 * x1_rest
    span = tr.t[tail][-1] - tr.t[tail][0]
    assert abs(x1[tail].mean()) <= (q[tail].max() - q[tail].min()) / span * 1.01


def test_integral_state_is_the_integral_of_x1():
    """q' = x1: q(t) equals the trapezoidal integral of the dense x1 to the integration accuracy."""
    cfg = default({"friction.treatment": None, "friction.eta": None, "friction.model": "smooth",
                   "friction.eps": 1e3, "controller.ni": 0.3, "simulation.t_end": 5.0,
                   "simulation.output_dt": 1e-4, "simulation.x0": [1.0, 0.0, 0.0, 0.0]})
    tr = engine.simulate(cfg, detail=False)
    x1, q = tr.layout.column(tr.x, "x1"), tr.layout.column(tr.x, "q")
    trap = np.concatenate([[0.0], np.cumsum(0.5 * (x1[1:] + x1[:-1]) * np.diff(tr.t))])
    np.testing.assert_allclose(q, trap, atol=1e-6)


# ---------------------------------------------------------------- the composition


def test_combined_layout_is_the_contract_order():
    cfg = default({**LUGRE, "friction.sigma0": 1e4, **FULL, "controller.ni": 0.2, "actuator.tau": 0.004,
                   "simulation.x0": [0.0] * 7})
    from fricobs.model.layout import for_config

    assert for_config(cfg).names == ("x1", "x2", "z", "xh1", "xh", "q", "ua")


def test_thesis_blocks_through_the_generalised_composition_equal_the_fused_loop(rng):
    """The composed kernel with the thesis's blocks only (no z, xh1, q) is still the fused loop's field."""
    p = P.frozen(P.make(J=0.026, n1=0.4, n2=0.02, L=74.0, r=0.9, positive=ASYM["positive"],
                        negative=ASYM["negative"], eps=1e4, model="smooth"))
    fused = kernels.loop_model(loop.ESTIMATE, p[P.MODEL])
    comp = composed.model(None, compose(*(BLOCK_STATES[b] for b in ("plant", "friction.static", "observer.reduced",
                                                                     "controller.pd"))), p[P.MODEL])
    a, b = np.empty(3), np.empty(3)
    for _ in range(100):
        y = rng.normal(scale=[0.5, 0.3, 0.3])
        kernels.rhs(0.0, y, p, fused, 0.0, a)
        kernels.rhs(0.0, y, p, comp, 0.0, b)
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12 * np.max(np.abs(a)))


COMBINED = """\
plant: {J: 0.026}
friction: {model: lugre, sigma0: 1.0e4, sigma1: 0.0, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809}
controller: {n1: 0.4, n2: 0.02, ni: 0.1}
observer: {kind: full, l1: 150, l2: 5625}
compensation: {r: 0.9}
simulation: {t_end: 5, x0: [1.0, 0, 0, 0, 0, 0]}
"""


@pytest.fixture(scope="module")
def combined(tmp_path_factory):
    d = tmp_path_factory.mktemp("combined")
    (d / "combined.yaml").write_text(COMBINED)
    return d


@pytest.mark.slow  # long: make test-slow (CI runs it), so that make test stays within 5 minutes
def test_combined_loop_through_the_commands(combined):
    cfg = combined / "combined.yaml"
    v = fricobs("validate", str(cfg), "--json")
    assert v.returncode == 0, v.stderr
    s = fricobs("simulate", str(cfg), "-o", str(combined / "run.h5"), "--json")
    assert s.returncode == 0, s.stderr
    out = json.loads(s.stdout)
    assert out["states"] == ["x1", "x2", "z", "xh1", "xh", "q"] and len(out["final_state"]) == 6
    for kind in ("states", "blocks", "phase", "friction"):
        pl = fricobs("plot", str(combined / "run.h5"), "--kind", kind, "-o", str(combined / f"{kind}.png"))
        assert pl.returncode == 0, (kind, pl.stderr)
    sw = fricobs("sweep", str(cfg), "--axis", "controller.ni=0,0.2", "--axis", "friction.sigma0=1e3,1e4",
                 "--set", "simulation.t_end=1", "-o", str(combined / "sw.h5"), "--workers", "1", "--json")
    assert sw.returncode == 0, sw.stderr
    assert json.loads(sw.stdout)["points"] == 4
    header = (combined / "sw.csv").read_text().splitlines()[0].split(",")
    assert {"x0_6", "q_final", "z_final", "xh1_final"} <= set(header)
    st = fricobs("stability", str(cfg), "--json")  # non-smooth compensation: not linearisable, said so
    assert st.returncode == 0 and json.loads(st.stdout)["linearizable"] is False
    st = fricobs("stability", str(cfg), "--set", "compensation.law=smooth", "--set", "compensation.eps=1e4", "--json")
    assert st.returncode == 0, st.stderr
    assert json.loads(st.stdout)["linearizable"] is True and len(json.loads(st.stdout)["eigenvalues"]) == 6
    cg = fricobs("critical-gain", str(cfg), "--json")
    assert cg.returncode == 2 and "LuGre plant" in cg.stderr


@pytest.mark.parametrize(("sets", "needle"), [
    (["friction.treatment=event"], "do not apply to model: lugre"),
    (["compensation.law=smooth"], "needs eps"),
    (["observer.L=74"], "kind: full uses l1 and l2"),
    (["observer.kind=reduced"], "needs L"),
    (["friction.sigma0=0"], "greater than 0"),
    (["simulation.x0=[1,0,0]"], "expected six numbers [x1, x2, z, xh1, xh, q]"),
])
def test_nonsense_combinations_are_refused_with_the_reason(combined, sets, needle):
    args = [a for s in sets for a in ("--set", s)]
    res = fricobs("validate", str(combined / "combined.yaml"), *args)
    assert res.returncode == 2
    assert needle in res.stderr and "Traceback" not in res.stderr


# ---------------------------------------------------------------- with the sampling: section


def test_sampled_observer_matrices_are_the_exact_discretization():
    """zoh: [Ad, Bd] of the observer with uc substituted carries w over one interval exactly as the continuous
    linear system with y and q held (scipy's Radau at 1e-12); the reduced observer without integral action
    is the thesis's closed form (observer_update); euler is one explicit step."""
    from fricobs.integrate import sampled

    rec = P.make(J=0.026, n1=0.4, n2=0.02, L=74.0, r=1.0, positive=ASYM["positive"], l1=200.0, l2=2e4, ni=0.3)
    h, y, q = 1e-3, 0.02, -0.4
    for full, w0 in ((True, np.array([0.01, -0.2])), (False, np.array([0.05]))):
        disc = sampled.observer_matrices(rec, h, full, True)
        n = len(w0)
        Ad, Bd = disc[:n * n].reshape(n, n), disc[n * n:].reshape(n, 2)
        euler = sampled.observer_matrices(rec, 1.0, full, False)  # [I + A, B] for an interval of 1 s
        A, B = euler[:n * n].reshape(n, n) - np.eye(n), euler[n * n:].reshape(n, 2)

        def rhs(t, w, A=A, B=B):
            return A @ w + B @ [y, q]

        sol = solve_ivp(rhs, (0, h), w0, method="Radau", rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(Ad @ w0 + Bd @ [y, q], sol.y[:, -1], rtol=1e-9, atol=1e-14)
        w = w0.copy()
        sampled.observer_update_blocks(w, y, q, disc)
        np.testing.assert_allclose(w, Ad @ w0 + Bd @ [y, q], rtol=1e-14, atol=1e-17)
    rec[P.NI] = 0.0
    disc = sampled.observer_matrices(rec, h, False, True)
    z = 0.05
    thesis = sampled.observer_update(z, y, z + 74.0 * y, h, True, P.frozen(rec))
    assert disc[0] * z + disc[1] * y == pytest.approx(thesis, rel=1e-13)


def test_sampled_blocks_converge_to_the_continuous_loop():
    """The sampled loop with the full-order observer and integral action (smooth friction, eps = 300) tends
    to the continuous composed loop as the rate grows, at first order (zoh observer, q by Euler): measured
    max |x(2 s) - x_cont(2 s)| = 2.3e-4, 1.1e-4, 5.0e-5 at 4, 8, 16 kHz."""
    ov = {"friction.treatment": None, "friction.eta": None, "friction.model": "smooth", "friction.eps": 300.0,
          **{k: v for k, v in FULL.items() if k != "observer.l2"}, "observer.l1": 200.0, "observer.l2": 2e4,
          "controller.ni": 0.1, "simulation.x0": [1, 0, 0, 0, 0], "simulation.t_end": 2.0, "compensation.r": 0.9}
    cont = engine.simulate(default(ov), detail=False).x[-1]
    errs = []
    for rate in (4000.0, 8000.0, 16000.0):
        tr = engine.simulate(default({**ov, "sampling.rate": rate}), detail=False)
        assert tr.layout.names == ("x1", "x2", "xh1", "xh", "q")
        errs.append(np.abs(tr.x[-1] - cont).max())
    assert errs[-1] < 1e-4
    for a, b in zip(errs, errs[1:], strict=False):
        assert 1.6 < a / b < 2.6, errs


def test_sampled_integral_state_is_the_sum_of_the_measurements():
    """q_{k+1} = q_k + h y_k (docs/model.md, 'The sampled-data loop'), with quantization and noise in y."""
    cfg = default({"sampling.rate": 500.0, "sampling.quantization": 1e-3, "sampling.noise": 1e-4,
                   "controller.ni": 0.2, "simulation.x0": [0.5, 0, 0, 0.1], "simulation.t_end": 2.0})
    tr = engine.simulate(cfg)
    q, y = tr.samples["x"][:, 3], tr.samples["y"]
    np.testing.assert_allclose(q, 0.1 + np.concatenate([[0.0], np.cumsum(y[:-1]) / 500.0]), rtol=0, atol=1e-12)


@pytest.mark.slow  # long: make test-slow (CI runs it), so that make test stays within 5 minutes
@pytest.mark.parametrize("blocks", ["lugre", "all"])
def test_sampled_lugre_runs_and_writes_every_state(blocks, tmp_path):
    ov = {**LUGRE, "friction.sigma0": 1e4, "sampling.rate": 1000.0, "sampling.quantization": 3.835e-5,
          "simulation.t_end": 2.0, "simulation.x0": [1, 0, 0, 0]}
    if blocks == "all":
        ov.update({**FULL, "controller.ni": 0.1, "simulation.x0": [1, 0, 0, 0, 0, 0]})
    cfg = default(ov)
    tr = engine.simulate(cfg)
    names = ("x1", "x2", "z", "xh") if blocks == "lugre" else ("x1", "x2", "z", "xh1", "xh", "q")
    assert tr.layout.names == names and tr.samples["x"].shape[1] == len(names)
    # the dense friction column is LuGre's sigma0 z + sigma1 z' along the rows
    z, x2 = tr.layout.column(tr.x, "z"), tr.layout.column(tr.x, "x2")
    p = P.frozen(P.from_config(cfg))
    np.testing.assert_allclose(tr.friction[::50], [fr.lugre(a, b, p)[1] for a, b in zip(x2[::50], z[::50],
                                                                                           strict=True)])


# ---------------------------------------------------------------- the study


@pytest.mark.slow
def test_further_study_quick_writes_an_answer_per_question(tmp_path):
    """`make further`'s study, reduced (--quick: every axis at its ends, runs a fifth as long): the report has
    the four questions, each with an answer and its figure."""
    from fricobs.studies import further

    path = further.run_all(tmp_path, quick=True)
    text = path.read_text()
    assert text.count("**Answer.**") == 4
    for name in ("lugre", "observers", "conjecture", "integral"):
        assert (tmp_path / f"{name}.png").stat().st_size > 0 and f"({name}.png)" in text
    check_verdicts_against_tables(text)


RESTS = ("rest_origin", "rest_set")


def _section(text: str, start: str) -> tuple[str, str]:
    """The answer and the body of the report's section whose title starts with ``start``."""
    body = text.split(f"\n## {start}")[1].split("\n## ")[0]
    return body.split("**Answer.** ")[1].split("\n")[0], body


def _tables(body: str) -> list[list[list[str]]]:
    """The Markdown tables of ``body``: rows of cells (header first, the separator row left out)."""
    tables, rows = [], []
    for line in [*body.splitlines(), ""]:
        if line.startswith("|"):
            cells = [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
            if not all(set(c) <= {"-"} for c in cells):
                rows.append(cells)
        elif rows:
            tables.append(rows)
            rows = []
    return tables


def _num(cell: str) -> float:
    return math.nan if cell.strip() == "-" else float(cell)


def _close(printed: str, value: float, digits: int) -> bool:
    """``printed`` is ``value`` shown to ``digits`` significant digits (within half a unit of the last, and the
    table's own rounding to one more digit)."""
    if printed == "-" or not math.isfinite(value):
        return printed == "-" and not math.isfinite(value)
    unit = 10.0 ** (math.floor(math.log10(abs(value))) - digits + 1)
    return abs(float(printed) - value) <= 0.6 * unit


def check_verdicts_against_tables(text: str) -> None:
    """Every number and count a verdict of the further study states, recomputed from the tables beside it."""
    # 1. LuGre: which sigma0 rest at every r < 1, and the over-compensation cycle's periods
    answer, body = _section(text, "Does the design rule")
    classes, cycle = _tables(body)[:2]
    rs = [float(h.split("= ")[1]) for h in classes[0][1:]]
    grid = {row[0]: [c.split(" (")[0] for c in row[1:]] for row in classes[1:]}
    sigmas = [k for k in grid if k != "exact (event)"]
    holds = [float(k) for k in sigmas if all(c in RESTS for r, c in zip(rs, grid[k], strict=True) if r < 1.0)]
    if holds:
        assert float(re.search(r"sigma0 >= (\S+) at every r < 1", answer).group(1)) == min(holds), answer
        assert all(float(k) in holds for k in sigmas if float(k) >= min(holds))
    else:
        assert answer.startswith("No: the LuGre loop does not rest below r = 1"), answer
    if 1.0 in rs:
        at_one = [grid[k][rs.index(1.0)] for k in sigmas]
        hunting = sum(c not in RESTS for c in at_one)
        assert (f"for {hunting} of {len(at_one)} sigma0" in answer) == (hunting > 0), answer
    periods = re.search(r"period (\S+) s at sigma0 = \S+, (\S+) s at \S+, exact (\S+) s\)", answer).groups()
    table_periods = [_num(row[2]) for row in (cycle[1], cycle[-2], cycle[-1])]
    for printed, value, digits in zip(periods, table_periods, (4, 5, 5), strict=True):
        assert _close(printed, value, min(digits, 5)) or (printed == "-" and math.isnan(value)), (printed, value)
    # 2. observers: the jaggedness ratios, with and without quantization and noise
    answer, body = _section(text, "Full-order against reduced-order")
    jag = _tables(body)[0]
    noisy = [_num(row[4]) for row in jag[1:] if row[1] != "0 / 0"]
    clean = [_num(row[4]) for row in jag[1:] if row[1] == "0 / 0"]
    lo, hi = re.search(r"estimate is (\S+)-(\S+) times less jagged", answer).groups()
    assert _close(lo, min(noisy), 2) and _close(hi, max(noisy), 2), (answer, noisy)
    if clean:
        lo, hi = re.search(r"ratio (\S+)-(\S+): the roughness", answer).groups()
        assert _close(lo, min(clean), 2) and _close(hi, max(clean), 2), (answer, clean)
    # 3. the conjecture: every run's pair of letters, E with S and e with s
    answer, body = _section(text, "Does 'observer error")
    runs = {}
    for r_line, tab in zip(re.findall(r"^r = (\S+):$", body, flags=re.M), _tables(body), strict=True):
        runs[float(r_line)] = [w for row in tab[1:] for cell in row[1:] for w in cell.split() if not w.startswith("(")]
    every = [w for ws in runs.values() for w in ws]
    assert every and set(every) <= {"ES", "Es", "eS", "es"}
    if set(every) <= {"ES", "es"}:
        assert answer.startswith(f"Yes on this grid: in all {len(every)} runs"), answer
    else:
        assert not answer.startswith("Yes"), answer
    if "below r = 1 neither" in answer:
        assert all(w == "es" for r, ws in runs.items() if r < 1.0 for w in ws)
    # 4. integral action: the hunting runs below r = 1, their periods, and the rests at r = 1
    answer, body = _section(text, "Integral action")
    rows = _tables(body)[0][1:]
    under = [row for row in rows if float(row[1]) < 1.0]
    hunting = [row for row in under if row[6] != "-"]
    if hunting:
        assert f"hunts around x1 = 0 in {len(hunting)} of {len(under)} runs" in answer, answer
        lo, hi = re.search(r"with periods (\S+) to (\S+) s", answer).groups()
        periods = [_num(row[6]) for row in hunting]
        assert _close(lo, min(periods), 3) and _close(hi, max(periods), 3), (answer, periods)
        worse = sum(_num(row[5]) > float(row[3].split("(")[1].rstrip(")")) for row in hunting)
        assert f"exceeds the PD loop's rest error in {worse} of those {len(hunting)}" in answer, answer
        exact_one = [row for row in rows if float(row[1]) == 1.0 and row[0].startswith("switch")]
        rested = sum(row[4] in RESTS for row in exact_one)
        assert f"rests at the origin ({rested} of {len(exact_one)} gains)" in answer, answer
    else:
        assert answer.startswith("No hunting cycle was found"), answer


# ---------------------------------------------------------------- continuation of a composed smooth loop

FULL_SMOOTH = """\
plant: {J: 0.026}
friction: {model: smooth, eps: 1.0e4, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809}
controller: {n1: 0.4, n2: 0.02}
observer: {kind: full, l1: 148, l2: 10952}
compensation: {r: 1.0}
simulation: {t_end: 20}
"""


@pytest.mark.slow
@pytest.mark.parametrize("ni", [None, 0.05])
def test_continue_follows_a_composed_smooth_loop_to_its_fold(ni, tmp_path):
    """fricobs continue on the full-order observer loop (with and without integral action): the branch starts
    at the Hopf value of the loop's Jacobian written by hand from docs/further.md's equations (tests/oracles.py:
    numpy's eigenvalues, brentq; not fricobs's kernels or its stability analysis), passes a fold
    that shooting (integration of the composed field) confirms to 1e-9, and ends past r = 1.01 with every
    trivial multiplier within 1e-5 of 1. Measured: r_b = 1.052511, r_Fold = 1.00061976 (shooting 2e-16 apart);
    with ni = 0.05: 1.050777, 1.00059898."""
    path = tmp_path / "full.yaml"
    path.write_text(FULL_SMOOTH)
    sets = [] if ni is None else ["--set", f"controller.ni={ni}", "--set", "simulation.x0=[0,0,0,0,0]"]
    out = fricobs("continue", str(path), *sets, "-o", str(tmp_path / "b.h5"), "--json")
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    cfg = config.load(path, [s for s in sets if s != "--set"])
    # the independent root: eigvals' backward error eps |A| = 3e-11 1/s over d Re(lambda)/dr = 18 1/s, and the
    # central differences of fricobs's Jacobian (3.6e-12 relative) bound the difference near 1e-11; measured 4e-14
    r_b = oracles.eig_hopf(lambda r: oracles.jacobian_full_observer(r, 1e4, 148.0, 10952.0, ni=ni), 1.0, 1.2)
    assert res["hopf"][0]["r"] == pytest.approx(r_b, abs=1e-10)
    assert S.loop_stability(cfg).r_hopf == pytest.approx(r_b, abs=1e-10)
    (fold,) = res["folds"]
    assert 1.0 < fold["r"] < 1.001 and abs(fold["shooting_r"] - fold["r"]) < 1e-9
    assert res["last_value"] >= 1.01 and res["max_trivial_multiplier_error"] < 1e-5


def test_actuator_hopf_value_tends_to_5_6_as_the_lag_vanishes():
    """The composed loop with an actuator lag tau: its numerical Hopf value tends to the thesis's (5.6) linearly
    in tau (measured: r_b - (5.6) = -2.19e-5, -2.20e-6, -2.20e-7 for tau = 1e-4, 1e-5, 1e-6)."""
    base = config.load("configs/table-5.2.yaml", [])
    rb = S.hopf_value(base)
    diffs = [S.loop_stability(config.override(base, {"actuator.tau": tau, "simulation.x0": [0.0] * 4})).r_hopf - rb
             for tau in (1e-4, 1e-5, 1e-6)]
    assert all(d < 0 for d in diffs)
    for a, b in zip(diffs, diffs[1:], strict=False):
        assert 8.0 < a / b < 12.0, diffs


@pytest.mark.slow
def test_fold_curve_over_l2_of_the_full_order_loop_passes_through_its_one_parameter_folds(tmp_path):
    """--fold-curve observer.l2 on the full-order loop: at l2 = 9976 and at the config's 10952 the curve's r_Fold is
    the fold a one-parameter continuation finds there, within 1e-9 (measured: 1.0005067 and 1.0006198, the
    latter 2e-16 apart); r_Fold grows with l2 and r_b falls (the coexistence region shrinks toward r = 1 as
    l2/l1 approaches L_c)."""
    path = tmp_path / "full.yaml"
    path.write_text(FULL_SMOOTH)
    out = fricobs("continue", str(path), "--fold-curve", "observer.l2", "--range", "9000:13000", "--fold-steps", "2",
                  "-o", str(tmp_path / "fc.h5"), "--json")
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    curve = {row["observer.l2"]: row["r"] for row in res["fold_curve"]}
    hopf = [row["r"] for row in sorted(res["hopf_curve"], key=lambda row: row["observer.l2"])]
    rs = [curve[k] for k in sorted(curve)]
    assert all(b > a for a, b in zip(rs, rs[1:], strict=False)) and all(b < a for a, b in zip(hopf, hopf[1:],
                                                                                                 strict=False))
    for l2 in (9976.0, 10952.0):
        one = json.loads(fricobs("continue", str(path), "--set", f"observer.l2={l2}", "--json").stdout)
        assert curve[l2] == pytest.approx(one["folds"][0]["r"], abs=1e-9)
