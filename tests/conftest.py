import numpy as np
import pytest
from hypothesis import settings

from fricobs import params

# the first call of a kernel compiles it (or loads it from the cache): no per-example deadline
settings.register_profile("fricobs", deadline=None, derandomize=False)
settings.load_profile("fricobs")

# the two configs of the foundation issue, verbatim: figure 4.13 (the packaged default) and the
# asymmetric friction of Table 2.1
FIG413_YAML = """\
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9,
           Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 74}
compensation: {r: 1.0}
simulation: {t_end: 20, x0: [1.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
"""
ASYM_YAML = """\
plant: {J: 0.026}
friction:
  model: nonsmooth
  treatment: event
  positive: {Fs: 0.5735, Fc: 0.3990, vs: 0.0688, b: 0.0828, beta: 1}
  negative: {Fs: 0.5123, Fc: 0.3887, vs: 0.0817, b: 0.0790, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 95}
compensation: {r: 0.8}
simulation: {t_end: 30, x0: [0.3, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
"""

AVERAGE = (0.5429, 0.3939, 0.0753, 0.0809, 1.0)  # Table 2.1, average (Fs, Fc, vs, b, beta)
POSITIVE = (0.5735, 0.3990, 0.0688, 0.0828, 1.0)
NEGATIVE = (0.5123, 0.3887, 0.0817, 0.0790, 1.0)


def make_params(model="smooth", *, L=74.0, r=1.0, n1=0.4, n2=0.02, eps=1e3, eta=1e-9, asymmetric=False, **kw):
    return params.make(
        J=0.026, n1=n1, n2=n2, L=L, r=r,
        positive=POSITIVE if asymmetric else kw.pop("positive", AVERAGE),
        negative=NEGATIVE if asymmetric else kw.pop("negative", None),
        eps=eps, eta=eta, model=model, **kw,
    )


@pytest.fixture
def smooth_params():
    return make_params("smooth", eps=1e3)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


COMPILE_HEAVY = {
    # Tests that alone (in the quick suite) need a kernel family, each costing 10-55 CPU-s to compile on a
    # fresh clone (numba specialises an integrator per model family and argument types): they run in
    # `make test-slow`, which CI runs too, so that `make test` compiles fewer families. Measured by recording
    # numba's compile events per test on a cold cache (contended CPU-s, the family each needs alone):
    "tests/test_arm.py::test_sampled_arm_writes_its_samples": "the sampled arm (108)",
    "tests/test_sampled.py::test_high_rate_converges_to_the_continuous_loop_at_first_order": "sampled smooth (79)",
    "tests/test_streaming.py::test_sampled_chunks_change_no_step_no_row_and_no_sample[chunk0-smooth]": "sampled smooth",
    "tests/test_streaming.py::test_sampled_chunks_change_no_step_no_row_and_no_sample[chunk1-smooth]": "sampled smooth",
    "tests/test_streaming.py::test_sampled_chunks_change_no_step_no_row_and_no_sample[chunk0-lugre]":
        "sampled LuGre (101)",
    "tests/test_streaming.py::test_sampled_chunks_change_no_step_no_row_and_no_sample[chunk1-lugre]": "sampled LuGre",
    "tests/test_streaming.py::test_sampled_chunks_change_no_step_no_row_and_no_sample[chunk0-full-integral]":
        "sampled full-order PID (37)",
    "tests/test_streaming.py::test_sampled_chunks_change_no_step_no_row_and_no_sample[chunk1-full-integral]":
        "sampled full-order PID",
    "tests/test_further.py::test_sampled_integral_state_is_the_sum_of_the_measurements": "sampled PID (30)",
    "tests/test_adaptive.py::test_bounds_hold_on_the_noisy_digital_loop": "sampled drift and adaptation (39)",
    "tests/test_frames.py::test_samples_drift_and_adaptation_round_trip": "sampled drift and adaptation",
    "tests/test_reference.py::test_json_keys_are_documented": "sampled drift and adaptation",
    "tests/test_blocks.py::test_loop_in_estimate_coordinates_is_plant_plus_controller_plus_observer":
        "loop.rhs called from Python (46)",
    "tests/test_blocks.py::test_plant_jacobian_matches_finite_differences": "kernels.jacobian from Python (42)",
    "tests/test_blocks.py::test_plant_alone_with_held_torque_matches_the_closed_form_in_slip": "dopri5, plant (26)",
    "tests/test_blocks.py::test_radau5_runs_van_der_pol_of_the_ivp_test_set": "radau5, van der Pol (28)",
    "tests/test_blocks.py::test_radau5_van_der_pol_converges_at_the_method_order": "radau5, van der Pol",
    "tests/test_continuation.py::test_collocation_finds_the_van_der_pol_cycle_and_its_trivial_multiplier":
        "radau5, van der Pol",
    "tests/test_dop853.py::test_a_stage_that_overflows_is_rejected_not_taken_as_exact": "dopri5, a test field (20)",
    "tests/test_dop853.py::test_dense_output_on_a_grid_matches_the_closed_form": "dop853, plant (20)",
    "tests/test_dop853.py::test_error_falls_at_the_order_of_the_method": "dop853, plant",
    "tests/test_dop853.py::test_plant_in_slip_matches_the_closed_form": "dop853, plant",
    "tests/test_dop853.py::test_van_der_pol_matches_an_independent_integrator": "dop853, van der Pol (16)",
    "tests/test_arm.py::test_simulate_writes_the_arm_file": "radau5, arm (52)",
    "tests/test_arm.py::test_two_link_arm_equals_a_scipy_script_of_section_9": "radau5, arm",
    "tests/test_arm.py::test_zero_observer_error_stays_exactly_zero": "radau5, arm",
    "tests/test_arm_stability.py::test_two_root_finders_agree_and_simulations_cross_there": "radau5, arm",
    "tests/test_arm.py::test_energy_of_the_unforced_arm_is_conserved": "dop853, arm (40)",
    "tests/test_arm.py::test_one_link_chain_is_the_thesis_link[dop853": "dop853, arm",
}


def _compile_heavy(nodeid: str) -> bool:
    return any(nodeid == key or nodeid.startswith(key + "[") or (key.endswith("[dop853") and nodeid.startswith(key))
               for key in COMPILE_HEAVY)


def pytest_collection_modifyitems(config, items):
    """Tests that share a module-scoped fixture run in one xdist worker under ``--dist loadgroup``:
    otherwise every worker would compute the fixture (a reduced thesis chapter takes a minute) again.
    (``make test`` runs with ``--dist loadfile``, which keeps every file in one worker, so that the
    workers compile fewer of the same kernels on a fresh clone: 10.8 against 12.3 minutes measured.)
    Fixtures used together by one test join one group (union-find), so a group is the smallest set of
    tests that must share a worker."""
    parent: dict[str, str] = {}

    def root(key):
        while parent.setdefault(key, key) != key:
            key = parent[key]
        return key

    shared = {}
    for item in items:
        info = getattr(item, "_fixtureinfo", None)
        if info is None:
            continue
        keys = [f"{item.module.__name__}:{name}" for name, defs in info.name2fixturedefs.items()
                if defs and defs[-1].scope in ("module", "package", "session") and name in item.fixturenames
                and defs[-1].baseid]  # the suite's own fixtures, not pytest's (tmp_path_factory, ...)
        for key in keys[1:]:
            parent[root(key)] = root(keys[0])
        if keys:
            shared[item] = keys[0]
    for item, key in shared.items():
        item.add_marker(pytest.mark.xdist_group(root(key)))
    for item in items:
        if _compile_heavy(item.nodeid):
            item.add_marker(pytest.mark.slow)
