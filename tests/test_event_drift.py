"""The event treatment with a drifting friction (issue 30): the continuous mode machine with the plant's levels
moving in time and the compensation keeping its nominal ones.

Oracles:
* an integration written here from the equations (docs/adaptive.md, docs/model.md) with scipy's DOP853 per
  phase and its event location: slip on the branch of the signs of x2 and xh with ``Fs(t)``, ``Fc(t)``,
  ``b(t)``; stick while ``|u| <= Fs(t)`` with x1 frozen and the observer moving (its break-away an event in
  time, which is what the drifting level needs);
* a closed form: a loop stuck at its rest state under a falling level breaks away when ``Fs(t)`` reaches
  ``|u|``: ``s(t) = (1 - |u| / Fs) / (1 - k)``, ``t = -tau ln(1 - s)`` for the warm-up;
* an invariant: a drift by the factor 1 gives the fixed levels' run bit for bit; a drift is refused with a
  table of levels, and with the blocks the mode machine does not carry.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fricobs import config, engine
from fricobs.errors import UserError
from fricobs.modes import STICK
from oracles import THESIS, stribeck_branch

EVENT = {"friction.treatment": "event", "friction.eta": None}


def drifting_stick_slip(r, L, x0, t_end, shape, tau, k, grid, rtol=1e-12, atol=1e-14, **par):
    """The loop (4.4) with exact stick and slip from ``x0 = [x1, x2, xh]`` to ``t_end``: the plant's ``Fs``,
    ``Fc`` and ``b`` times ``1 + (k - 1) s(t)`` (``s = 1 - exp(-t/tau)`` for the warm-up, ``sin(2 pi t/tau)``
    for the sine), the compensation (4.2) and the observer with the nominal levels. Returns the states at the
    times ``grid`` (each phase's dense output; a time on a switch takes the state there)."""
    p = {**THESIS, **par}
    J, Fs, Fc, vs, b, beta, n1, n2 = (p[key] for key in ("J", "Fs", "Fc", "vs", "b", "beta", "n1", "n2"))
    b1, b4 = n1 / J, (L * J + b + n2) / J  # the observer's viscous coefficient: the nominal b

    def factor(t):
        s = -math.expm1(-t / tau) if shape == "warmup" else math.sin(2 * math.pi * t / tau)
        return 1.0 + (k - 1.0) * s

    def level(t):
        return Fs * factor(t)

    def friction(v, s, t):  # the plant's, on the branch of sign s
        return stribeck_branch(v, s, Fs * factor(t), Fc * factor(t), vs, beta)

    def torque(x1, xh, sh):  # the compensation with the nominal levels (4.2)
        uc = -n1 * x1 - n2 * xh
        fc = Fs * np.sign(uc) if sh == 0 else sh * stribeck_branch(xh, sh, Fs, Fc, vs, beta)
        return uc + r * fc

    def sign_of(v):
        return 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)

    t, y = 0.0, np.array(x0, float)
    s2, sh = sign_of(y[1]), sign_of(y[2])
    if sh == 0.0:
        sh = sign_of(-b1 * y[0] + L * y[1])
    stuck = s2 == 0.0 and abs(torque(y[0], y[2], sh)) <= level(0.0)
    if s2 == 0.0 and not stuck:
        s2 = sign_of(torque(y[0], y[2], sh))
    grid = np.asarray(grid, float)
    out = np.full((grid.size, 3), np.nan)
    out[grid <= 0.0] = y

    def hit_xh(_, z):
        return z[2]

    while t < t_end:
        if not stuck:
            def field(tt, z, s2=s2, sh=sh):
                u = torque(z[0], z[2], sh)
                return [z[1], (u - b * factor(tt) * z[1] - s2 * friction(z[1], s2, tt)) / J,
                        -b1 * z[0] + L * z[1] - b4 * z[2]]

            def hit_x2(_, z):
                return z[1]

            hit_x2.terminal, hit_x2.direction = True, -s2
            hit_xh.terminal, hit_xh.direction = True, -sh if sh else 0.0
            evs = [hit_x2, hit_xh] if sh else [hit_x2]
        else:
            def field(_, z):
                return [0.0, 0.0, -b1 * z[0] - b4 * z[2]]

            def leave_up(tt, z, sh=sh):
                return torque(z[0], z[2], sh) - level(tt)

            def leave_down(tt, z, sh=sh):
                return torque(z[0], z[2], sh) + level(tt)

            leave_up.terminal, leave_up.direction = True, 1.0
            leave_down.terminal, leave_down.direction = True, -1.0
            hit_xh.terminal, hit_xh.direction = True, -sh if sh else 0.0
            evs = [leave_up, leave_down, hit_xh] if sh else [leave_up, leave_down]
        sol = solve_ivp(field, (t, t_end), y, method="DOP853", rtol=rtol, atol=atol, events=evs, dense_output=True)
        inside = (grid > t) & (grid <= sol.t[-1])
        if inside.any():
            out[inside] = sol.sol(grid[inside]).T
        if sol.status == 0:
            break
        hit = next(i for i, te in enumerate(sol.t_events) if len(te))
        t, y = float(sol.t_events[hit][0]), np.array(sol.y_events[hit][0])
        kind = evs[hit].__name__
        if kind == "hit_x2":
            y[1] = 0.0
            u = torque(y[0], y[2], sh)
            if abs(u) <= level(t):
                stuck = True
            else:
                s2 = sign_of(u)
        elif kind == "hit_xh":
            y[2] = 0.0
            sh = sign_of(-b1 * y[0] + L * y[1])
            if stuck and abs(torque(y[0], y[2], sh)) > level(t):
                stuck, s2 = False, sign_of(torque(y[0], y[2], sh))
        else:
            stuck, s2 = False, (1.0 if kind == "leave_up" else -1.0)
        if stuck:
            out[grid == t, 1] = 0.0
    return grid, out


def fig413(**values):
    base = config.load("configs/default.yaml")  # thesis figure 4.13: L = 74, r = 1, x0 = [1, 0, 0]
    return config.override(base, {**EVENT, **values})


@pytest.mark.parametrize("shape, tau, k, t_end", [("warmup", 5.0, 0.8, 20.0), ("sine", 4.0, 0.9, 12.0)])
def test_drifting_event_loop_is_the_written_out_integration(shape, tau, k, t_end):
    """Over-compensated as the levels fall (warm-up to 0.8: the loop hunts), or with levels swinging by 10 %,
    fricobs's mode machine follows the integration written here; both locate every switch to the
    integrators' tolerance, so the states agree to 1e-7 rad (fricobs: Dormand-Prince 5 at rtol 1e-10; the
    oracle DOP853 at 1e-12)."""
    cfg = fig413(**{"friction.drift": {"shape": shape, "tau": tau, "Fs": k, "Fc": k, "b": k},
                    "simulation.t_end": t_end, "simulation.output_dt": 0.01})
    traj = engine.simulate(cfg)
    ts, ys = drifting_stick_slip(1.0, 74.0, [1.0, 0.0, 0.0], t_end, shape, tau, k, traj.t)
    np.testing.assert_array_equal(ts, traj.t)
    for c in range(3):
        assert np.max(np.abs(traj.x[:, c] - ys[:, c])) < 1e-7, c
    assert np.any(traj.mode == STICK) and np.any(traj.mode != STICK)  # both kinds of phase were crossed


def test_a_falling_level_ends_a_stick_phase_when_it_reaches_u():
    """Under-compensated (r = 0.8) and at rest at its stick state (x2 = 0, xh at the observer's rest
    ``-n1 x1 / (J b4)``), the loop holds while ``|u| <= Fs(t)``; the warm-up lowers the level to ``k Fs`` and
    the loop breaks away at the closed-form instant."""
    J, Fs, Fc, vs, b = (THESIS[key] for key in ("J", "Fs", "Fc", "vs", "b"))
    n1, n2, L, r = THESIS["n1"], THESIS["n2"], 74.0, 0.8
    b4 = (L * J + b + n2) / J
    x1 = 0.4
    xh = -n1 * x1 / (J * b4)
    uc = -n1 * x1 - n2 * xh
    u = uc + r * np.sign(xh) * (Fc + (Fs - Fc) * math.exp(-abs(xh) / vs))
    k, tau = 0.5, 10.0
    assert k * Fs < abs(u) < Fs  # held at first, released once the level falls far enough
    s = (1.0 - abs(u) / Fs) / (1.0 - k)
    t_break = -tau * math.log(1.0 - s)
    cfg = fig413(**{"compensation.r": r, "simulation.x0": [x1, 0.0, xh], "simulation.t_end": t_break + 1.0,
                    "friction.drift": {"shape": "warmup", "tau": tau, "Fs": k, "Fc": k}})
    traj = engine.simulate(cfg)
    first_slip = int(np.argmax(traj.mode != STICK))
    assert first_slip > 0
    # the row before the first slip row closes the stick phase at its exit (the phase's last output row)
    assert traj.t[first_slip - 1] == pytest.approx(t_break, rel=1e-9)
    assert np.all(traj.x[:first_slip, 0] == x1)  # frozen in stick


def test_a_drift_by_the_factor_one_is_the_fixed_levels_run():
    fixed = engine.simulate(fig413(**{"simulation.t_end": 10.0}))
    one = engine.simulate(fig413(**{"simulation.t_end": 10.0,
                                    "friction.drift": {"shape": "sine", "tau": 3.0, "Fs": 1.0, "Fc": 1.0}}))
    np.testing.assert_array_equal(one.t, fixed.t)
    np.testing.assert_array_equal(one.x, fixed.x)


def test_refusals():
    with pytest.raises(UserError, match="warmup or sine"):
        fig413(**{"friction.drift": {"shape": "table", "file": "levels.csv"}})
    with pytest.raises(UserError, match="compensation.adapt"):
        fig413(**{"friction.drift": {"shape": "warmup", "tau": 5.0, "Fs": 0.8}, "compensation.adapt": {}})
