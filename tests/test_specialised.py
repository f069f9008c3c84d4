"""Composed loops compiled for their own composition (:mod:`fricobs.model.specialised`, issue 19 item 5):
the same field and the same trajectories, to the bit, as the generic composed kernel."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from fricobs import config, engine
from fricobs.integrate import common as C
from fricobs.model import composed, kernels, specialised

BASE = """plant: {J: 0.026}
friction: FRICTION
controller: CONTROLLER
observer: OBSERVER
compensation: COMPENSATION
simulation: {t_end: 3.0, x0: X0, rtol: 1.0e-9, atol: 1.0e-11}
"""
STATIC = "{model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809}"
SMOOTH = "{model: smooth, eps: 1.0e3, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1.4}"
LUGRE = "{model: lugre, sigma0: 1.0e4, sigma1: 2.0, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809}"
ASYMMETRIC = ("{model: nonsmooth, treatment: switch, eta: 1.0e-9, positive: {Fs: 0.5429, Fc: 0.3939, vs: 0.0753, "
              "b: 0.0809}, negative: {Fs: 0.48, Fc: 0.35, vs: 0.06, b: 0.07, beta: 1.7}}")
CASES = {  # name: (friction, controller, observer, compensation, x0)
    "full-order, switch": (STATIC, "{n1: 0.4, n2: 0.02}", "{kind: full, l1: 148, l2: 10952}", "{r: 1.05}",
                           [1.0, 0.0, 0.0, 0.0]),
    "full-order + integral, smooth": (SMOOTH, "{n1: 0.4, n2: 0.02, ni: 0.3}", "{kind: full, l1: 148, l2: 10952}",
                                      "{r: 0.9}", [1.0, 0.0, 0.0, 0.0, 0.0]),
    "LuGre, rule (4.2)": (LUGRE, "{n1: 0.4, n2: 0.02}", "{L: 74}", "{r: 1.05}", [1.0, 0.0, 0.0, 0.0]),
    "LuGre + full-order + integral, smooth compensation": (
        LUGRE, "{n1: 0.4, n2: 0.02, ni: 0.2}", "{kind: full, l1: 148, l2: 10952}",
        "{r: 0.95, law: smooth, eps: 1.0e3}", [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
    "integral, asymmetric": (ASYMMETRIC, "{n1: 0.4, n2: 0.02, ni: 0.3}", "{L: 74}", "{r: 0.9}", [1.0, 0.0, 0.0, 0.0]),
}


def _config(name):
    friction, controller, observer, compensation, x0 = CASES[name]
    text = (BASE.replace("FRICTION", friction).replace("CONTROLLER", controller).replace("OBSERVER", observer)
            .replace("COMPENSATION", compensation).replace("X0", str(x0)))
    return config.loads(text, "case.yaml", [])


@numba.njit
def _fields(ys, p, p_array, model, out):
    for i in range(ys.shape[0]):
        specialised.stage_rhs(0.0, ys[i], p, p_array, model, 0.0, out[i])


@numba.njit
def _generic(ys, p, model, out):
    for i in range(ys.shape[0]):
        kernels.rhs(0.0, ys[i], p, model, 0.0, out[i])


@pytest.mark.parametrize("name", list(CASES))
def test_the_specialised_field_is_the_generic_one_to_the_bit(name, rng):
    cfg = _config(name)
    run = engine._prepare(cfg, "dop853", False)
    model = run.model
    assert len(model) == kernels.LOOP_COMPOSED and model[composed.FIELD] != 0 and model[composed.STAGES] != 0
    bare = specialised.bare(model)
    n = len(run.y0)
    ys = rng.normal(scale=0.3, size=(500, n))
    ys[:50, 1] = 0.0  # the plant at rest: the stick branches
    ys[50:100, -1] = 0.0  # an estimate or state exactly 0
    ys[100:150, 1] = rng.normal(scale=1e-10, size=50)  # inside the switch band
    a, b = np.empty((500, n)), np.empty((500, n))
    _fields(ys, run.pk, np.array(run.pk), model, a)
    _generic(ys, run.pk, bare, b)
    assert np.array_equal(a, b)
    assert np.isfinite(a).all()


@pytest.mark.parametrize("method, dt_out", [("dop853", None), ("dop853", 0.01), ("radau5", None)])
@pytest.mark.parametrize("name", ["full-order, switch", "LuGre + full-order + integral, smooth compensation"])
def test_a_specialised_run_gives_the_generic_runs_bits(name, method, dt_out):
    """Every step, row and counter of a run equals the run on the generic kernel (the model without its
    compiled addresses): the specialisation changes where the arithmetic is compiled, not the arithmetic.
    With an output grid dop853's dense output reads the stages the compiled stage loop wrote."""
    cfg = _config(name)
    run = engine._prepare(cfg, method, False)
    sim = cfg.simulation
    outs = []
    for model in (run.model, specialised.bare(run.model)):
        ts, ys = engine._empty_buffers(len(run.y0))
        ts[0], ys[0] = 0.0, run.y0
        stats = np.zeros(C.NSTATS, np.int64)
        out = run.kernel(run.y0, 0.0, sim.t_end, 0.0, run.pk, model, 0.0, sim.rtol, sim.atol, 10**7, dt_out, 0.0,
                         None, None, ts, ys, 1, stats, np.zeros(1), 0.0)
        assert out.status == C.DONE
        outs.append((out.ts[:out.nout].copy(), out.ys[:out.nout].copy(), stats))
    (t1, y1, s1), (t2, y2, s2) = outs
    assert len(t1) > 100
    assert np.array_equal(t1, t2) and np.array_equal(y1, y2) and np.array_equal(s1, s2)


def test_compiled_addresses_are_only_on_composed_models():
    thesis = kernels.loop_model(1, 1)
    assert specialised.model(thesis) == thesis
    assert engine.specialise(thesis, "dop853") == thesis
    cfg = _config("full-order, switch")
    run = engine._prepare(cfg, "radau5", False)
    assert run.model[composed.FIELD] != 0 and run.model[composed.STAGES] == 0  # radau5 has no stage loop
    assert specialised.bare(run.model)[composed.FIELD:] == (0,) * (composed.FAMILY - composed.FIELD)
