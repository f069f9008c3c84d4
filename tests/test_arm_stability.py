"""Stability of an arm's set point (smooth friction) and its Hopf value of the common r.

* one joint: the Jacobian is (5.2) and r_hopf is (5.6)'s r_b (table-5.2's loop, J = I + m lc^2), to 1e-9;
* the linearisation A against the compiled loop's central differences at the set point (the field's own
  Jacobian kernel; central differences of steps 1e-7 |y| give about 1e-6 relative);
* the two root finders (the largest real part by Brent's method, bisection on the Routh-Hurwitz test) agree;
* simulations near the set point decay below r_hopf and grow above it.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from fricobs import config, engine
from fricobs.analysis import arm_stability, stability
from fricobs.errors import UserError
from fricobs.model import arm, kernels, robot

ARM = """
plant:
  kind: chain
  links:
    - {name: shoulder, m: 0.5, l: 0.30, lc: 0.15, I: 0.004}
    - {name: elbow, m: 0.3, l: 0.25, lc: 0.12, I: 0.0015}
friction: {model: smooth, eps: 1.0e4, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809}
controller: {n1: 2.0, n2: 0.3, q_ref: [0.5, -0.3], joints: {elbow: {n1: 0.4, n2: 0.04}}}
observer: {L: 1200}
compensation: {r: 1.0}
simulation: {t_end: 12, x0: [0.5001, -0.3001, 0, 0, 0, 0], rtol: 1.0e-10, atol: 1.0e-13, output_dt: 0.01}
"""


def test_one_joint_is_the_thesis_hopf_value():
    link = config.load("configs/table-5.2.yaml")
    data = yaml.safe_load(link.to_yaml())
    data["plant"] = {"kind": "chain", "links": [{"m": 1.0, "l": 0.3, "lc": 0.1, "I": link.plant.J - 0.01}]}
    data.get("compensation", {}).pop("r", None)
    chain = config.loads(yaml.safe_dump(data), "<chain>")
    res = arm_stability.stability(chain)
    assert np.allclose(arm_stability.jacobian(chain, 0.97), stability.jacobian_at_origin(link, 0.97),
                       rtol=1e-13, atol=1e-12)
    assert res.r_hopf == pytest.approx(stability.hopf_value(link), rel=1e-9)
    assert res.r_hopf_numeric == pytest.approx(res.r_hopf, rel=1e-9)


def test_linearisation_equals_the_compiled_loop():
    cfg = config.loads(ARM, "<arm>")
    a = robot.build(cfg, arm.ESTIMATE)
    y = np.concatenate([cfg.q_ref(), np.zeros(4)])
    out = np.empty((6, 6))
    kernels.jacobian(0.0, y, a.pa, a.model, 0.0, out)
    A = arm_stability.jacobian(cfg, 1.0)
    assert np.max(np.abs(out - A)) <= 1e-5 * np.max(np.abs(A))
    f = np.empty(6)
    kernels.rhs(0.0, y, a.pa, a.model, 0.0, f)
    assert np.all(f == 0.0)  # the set point is an equilibrium


def test_two_root_finders_agree_and_simulations_cross_there():
    cfg = config.loads(ARM, "<arm>")
    res = arm_stability.stability(cfg)
    assert res.r_hopf_numeric == pytest.approx(res.r_hopf, rel=1e-9)
    assert 1.0 < res.r_hopf < 1.01 and res.omega_hopf > 0
    late = {}
    for dr in (-0.01, 0.01):  # the largest real part is -2.2 and +9.3 1/s there
        traj = engine.simulate(config.override(cfg, {"compensation.r": res.r_hopf + dr, "simulation.t_end": 4.0,
                                                     "simulation.x0": [0.5 + 1e-7, -0.3 - 1e-7, 0, 0, 0, 0]}))
        late[dr] = np.abs(traj.x[(traj.t > 2) & (traj.t < 4), 0] - 0.5).max()
    assert late[-0.01] < 1e-9  # a perturbation of 1e-7 decays below r_hopf
    assert late[0.01] > 1e-4  # and grows above it (to a cycle of 8 mrad)


def test_refusals():
    with pytest.raises(UserError, match="smooth friction"):
        arm_stability.stability(config.load("configs/arm/two-link.yaml"))
    with pytest.raises(UserError, match="gravity compensated"):
        arm_stability.stability(config.loads(ARM.replace("kind: chain", "kind: chain\n  gravity: 9.81"), "<g>"))
