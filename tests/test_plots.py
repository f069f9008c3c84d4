"""Figures (issue 5): every kind renders from a small result file, with the thesis's labels;
the ``plot`` command and ``simulate --plot``; wrong kinds are user errors; output is reproducible.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from conftest import FIG413_YAML
from fricobs import config, engine, plots, results
from fricobs.cli import app

NONSMOOTH = FIG413_YAML.replace("t_end: 20", "t_end: 3")  # figure 4.13, shortened
# figure 3.3's case (log-error coordinates: |e| far below the float range), shortened
SMOOTH = """\
plant: {J: 0.026}
friction: {model: smooth, eps: 1000, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 5}
simulation: {t_end: 4, x0: [-0.055, 0.25, 0.2465]}
"""

SIMULATION_KINDS = ("states", "friction", "torque", "phase", "mode")
runner = CliRunner()


def invoke(*args: str):
    result = runner.invoke(app, [str(a) for a in args])
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return result


def simulation_file(path, text, overrides=()):
    cfg = config.loads(text, "fig.yaml", overrides=list(overrides))
    traj = engine.simulate(cfg)
    return results.write_simulation(path, traj, cfg, {}, "test")


@pytest.fixture(scope="module")
def sims(tmp_path_factory):
    root = tmp_path_factory.mktemp("sims")
    return {"nonsmooth": simulation_file(root / "nonsmooth.h5", NONSMOOTH),
            "smooth": simulation_file(root / "smooth.h5", SMOOTH)}


@pytest.fixture(scope="module")
def gain_map(tmp_path_factory):
    cfg = config.load(None, ["compensation.r=0.9"])
    L = np.linspace(60.0, 120.0, 7)
    n1 = np.linspace(0.1, 0.5, 5)
    x1_max = 0.01 * (1 + L[:, None] / 100.0) / (1 + n1[None, :])  # shape (len(axis0), len(axis1))
    path = tmp_path_factory.mktemp("map") / "gain.h5"
    return results.write_gain_map(path, cfg, [("observer.L", L), ("controller.n1", n1)], x1_max, {"r": 0.9}, "test")


@pytest.fixture(scope="module")
def lyapunov(tmp_path_factory):
    cfg = config.load(None)
    x2 = np.linspace(-0.2, 0.2, 41)
    xh = np.linspace(-0.2, 0.2, 31)
    L = np.array([20.0, 50.0, 70.0, 80.0])
    X2, XH = np.meshgrid(x2, xh)
    bump = 73.0 * np.exp(-(X2**2 + XH**2) / 0.01)
    vdot = np.stack([(bump - l) * (X2 - XH) ** 2 for l in L])  # (nL, ny, nx); empty for L = 80
    path = tmp_path_factory.mktemp("lyap") / "regions.h5"
    return results.write_lyapunov_regions(path, cfg, x2, xh, L, vdot, {"L_empty": 73.0}, "test")


def labels(fig):
    return [(ax.get_xlabel(), ax.get_ylabel()) for ax in fig.axes]


def render(path, kind, tmp_path, suffix=".png"):
    res = plots.plot(path, kind, tmp_path / f"{kind}{suffix}")
    assert res.kind == kind and res.output.exists() and res.output.stat().st_size > 1024
    return res.figure


# ---------------------------------------------------------------- kinds


@pytest.mark.parametrize("case", ["nonsmooth", "smooth"])
def test_states(sims, case, tmp_path):
    fig = render(sims[case], "states", tmp_path)
    ys = [y for _, y in labels(fig)]
    assert ys[0] == "$x_1$ [rad]"
    assert "x_2" in ys[1] and r"\hat{x}_2" in ys[1] and "[rad/s]" in ys[1]
    assert ys[2] == "$e$ [rad/s]"
    assert r"\log_{10}|e|" in ys[3]
    assert fig.axes[-1].get_xlabel() == "$t$ [s]"
    assert [t.get_text() for t in fig.axes[1].get_legend().get_texts()] == ["$x_2$", r"$\hat{x}_2$"]
    title = fig._suptitle.get_text()
    assert title.startswith("fig: ")
    for piece in ("$n_1$ = 0.4", "$n_2$ = 0.02", "$r$ = 1"):
        assert piece in title
    assert ("$L$ = 74" in title and r"$\eta$ = 1e-09" in title) if case == "nonsmooth" else (
        "$L$ = 5" in title and r"$\varepsilon$ = 1000" in title)


def test_states_log_error_below_float_range(sims, tmp_path):
    """log10|e| is drawn from the stored dataset, finite where e itself has underflowed to 0."""
    data = results.read(sims["smooth"])["groups"]["trajectory"]["data"]
    assert data["log10_abs_e"].min() < -330 and np.any(data["e"] == 0.0)
    fig = render(sims["smooth"], "states", tmp_path)
    y = fig.axes[3].get_lines()[0].get_ydata()
    assert np.nanmin(y) == pytest.approx(data["log10_abs_e"].min())


def test_friction(sims, tmp_path):
    fig = render(sims["smooth"], "friction", tmp_path)
    top, bottom = fig.axes
    assert "[Nm]" in top.get_ylabel() and bottom.get_xlabel() == "$t$ [s]"
    legend = [t.get_text() for t in top.get_legend().get_texts()]
    assert any("f(x_2)" in t for t in legend) and any(r"f(\hat{x}_2)" in t for t in legend)
    assert r"\log_{10}|e|" in bottom.get_ylabel()


def test_torque(sims, tmp_path):
    fig = render(sims["nonsmooth"], "torque", tmp_path)
    top, bottom = fig.axes
    assert top.get_ylabel() == "$u$ [Nm]"
    assert r"\|x_b\|" in bottom.get_ylabel() and bottom.get_yscale() == "log"
    assert bottom.get_xlabel() == "$t$ [s]"


def test_phase(sims, tmp_path):
    fig = render(sims["nonsmooth"], "phase", tmp_path)
    assert labels(fig) == [("$x_1$ [rad]", r"$\hat{x}_2$ [rad/s]")] * 2
    assert "x_2 = 0" in fig._suptitle.get_text()


def test_mode(sims, tmp_path):
    fig = render(sims["nonsmooth"], "mode", tmp_path)
    top, bottom = fig.axes
    assert "x_2" in top.get_ylabel() and top.get_yscale() == "symlog"
    assert bottom.get_ylabel() == "mode"
    assert [t.get_text() for t in bottom.get_yticklabels()] == ["slip−", "stick", "slip+"]


def test_gain_map(gain_map, tmp_path):
    fig = render(gain_map, "gain_map", tmp_path)
    ax, colorbar = fig.axes
    assert ax.get_xlabel() == "$L$ [1/s]" and ax.get_ylabel() == "$n_1$ [Nm/rad]"
    assert r"\max|x_1^*|" in colorbar.get_ylabel() and "[rad]" in colorbar.get_ylabel()
    title = fig._suptitle.get_text()
    assert "$r$ = 0.9" in title and "$n_2$ = 0.02" in title and "$L$ =" not in title


def test_lyapunov(lyapunov, tmp_path):
    fig = render(lyapunov, "lyapunov", tmp_path)
    (ax,) = fig.axes
    assert ax.get_xlabel() == "$x_2$ [rad/s]" and ax.get_ylabel() == r"$\hat{x}_2$ [rad/s]"
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend[:4] == ["L = 20", "L = 50", "L = 70", "L = 80 (no region)"]
    assert "e = 0" in legend[4]


def test_svg_and_pdf(sims, tmp_path):
    render(sims["nonsmooth"], "phase", tmp_path, ".svg")
    assert (tmp_path / "phase.svg").read_text().lstrip().startswith("<?xml")
    render(sims["nonsmooth"], "phase", tmp_path, ".pdf")
    assert (tmp_path / "phase.pdf").read_bytes().startswith(b"%PDF")


@pytest.mark.parametrize("suffix", [".png", ".svg", ".pdf"])
def test_deterministic_bytes(sims, tmp_path, suffix):
    a = plots.plot(sims["nonsmooth"], "states", tmp_path / f"a{suffix}").output.read_bytes()
    b = plots.plot(sims["nonsmooth"], "states", tmp_path / f"b{suffix}").output.read_bytes()
    assert a == b


def test_same_result_same_picture_across_files(tmp_path):
    """Two files of the same run (different creation times) give the same picture."""
    first = simulation_file(tmp_path / "one.h5", NONSMOOTH, ["simulation.t_end=1"])
    second = simulation_file(tmp_path / "two.h5", NONSMOOTH, ["simulation.t_end=1"])
    a = plots.plot(first, "torque", tmp_path / "a.png").output.read_bytes()
    b = plots.plot(second, "torque", tmp_path / "b.png").output.read_bytes()
    assert a == b


# ------------------------------------------------------------------ CLI


def assert_user_error(result, *pieces):
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert "error:" in result.stderr
    for piece in pieces:
        assert piece in result.stderr, (piece, result.stderr)


def test_cli_default_kind_and_output(sims, gain_map, lyapunov):
    for path, kind in ((sims["nonsmooth"], "states"), (gain_map, "gain_map"), (lyapunov, "lyapunov")):
        result = invoke("plot", path, "--json")
        assert result.exit_code == 0, result.output
        payload = json.loads(result.stdout)
        assert payload["kind"] == kind and payload["figure"] == str(path.with_suffix(".png"))
        assert path.with_suffix(".png").stat().st_size > 1024


def test_cli_other_kind_beside_input(sims):
    result = invoke("plot", sims["nonsmooth"], "--kind", "torque")
    assert result.exit_code == 0, result.output
    out = sims["nonsmooth"].with_name("nonsmooth-torque.png")
    assert out.exists() and str(out) in result.stdout


def test_cli_output_option(sims, tmp_path):
    out = tmp_path / "sub" / "fig.svg"
    result = invoke("plot", sims["smooth"], "-k", "phase", "-o", out)
    assert result.exit_code == 0, result.output
    assert out.stat().st_size > 1024


@pytest.mark.parametrize(("which", "kind", "pieces"), [
    ("sim", "gain_map", ["--kind gain_map does not apply to a simulation result", "states, friction, torque"]),
    ("sim", "lyapunov", ["does not apply to a simulation result"]),
    ("map", "states", ["--kind states does not apply to a gain_map result", "valid kinds for this file: gain_map"]),
    ("lyap", "phase", ["does not apply to a lyapunov_regions result", "lyapunov"]),
    ("sim", "bode", ["--kind bode: unknown figure kind", "states", "lyapunov"]),
])
def test_cli_wrong_kind(sims, gain_map, lyapunov, which, kind, pieces):
    path = {"sim": sims["nonsmooth"], "map": gain_map, "lyap": lyapunov}[which]
    assert_user_error(invoke("plot", path, "--kind", kind), *pieces)


def test_cli_bad_inputs(tmp_path, sims):
    assert_user_error(invoke("plot", tmp_path / "none.h5"), "none.h5: no such result file")
    junk = tmp_path / "junk.h5"
    junk.write_text("not hdf5")
    assert_user_error(invoke("plot", junk), "junk.h5: cannot read as an HDF5 result file")
    assert_user_error(invoke("plot", sims["nonsmooth"], "-o", tmp_path / "fig.jpg"), "expected a .png, .pdf or .svg")
    assert_user_error(invoke("plot"), "expected a result file")
    assert not (tmp_path / "fig.jpg").exists()


def test_cli_list_kinds(sims, gain_map):
    result = invoke("plot", "--list-kinds")
    assert result.exit_code == 0
    assert [line.split()[0] for line in result.stdout.splitlines()] == list(plots.ALL_KINDS)
    result = invoke("plot", sims["nonsmooth"], "--list-kinds", "--json")
    assert json.loads(result.stdout) == {"input": str(sims["nonsmooth"]), "kinds": list(plots.KINDS["simulation"]),
                                         "default": "states"}
    result = invoke("plot", gain_map, "--list-kinds")
    assert result.stdout.split()[0] == "gain_map" and len(result.stdout.splitlines()) == 1


def test_simulate_plot(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = invoke("simulate", "--set", "simulation.t_end=1", "-o", "tmp/x.h5", "--plot", "--json")
    assert result.exit_code == 0, result.output
    payload = json.loads(result.stdout)
    assert payload["output"] == "tmp/x.h5" and payload["figure"] == "tmp/x.png"
    assert (tmp_path / "tmp" / "x.png").stat().st_size > 1024
    # same picture as `fricobs plot` of the file
    invoke("plot", "tmp/x.h5", "-o", "tmp/again.png")
    assert (tmp_path / "tmp" / "again.png").read_bytes() == (tmp_path / "tmp" / "x.png").read_bytes()
    result = invoke("simulate", "--set", "simulation.t_end=1", "-o", "tmp/y.h5", "--plot")
    assert result.exit_code == 0, result.output
    assert "figure: tmp/y.png" in result.stdout and (tmp_path / "tmp" / "y.png").exists()
    result = invoke("simulate", "--set", "simulation.t_end=1", "-o", "tmp/z.h5")
    assert "figure" not in result.stdout and not (tmp_path / "tmp" / "z.png").exists()
