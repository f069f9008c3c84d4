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
