"""Every command as a Python call (issue 33): ``fricobs.<command>(...)`` returns a typed result whose
``to_dict()`` is the object the command prints with ``--json`` for the same config and options, raises
the command's UserError for bad input, and prints nothing.

Each test calls the function first (checking with capsys that it printed nothing), then the command
in-process on the same output path; the two objects must be equal but for the timings (``*_s``).
Small configs and coarse grids keep the file to about a minute.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from importlib import resources
from pathlib import Path

import pytest
from typer.testing import CliRunner

import fricobs
from conftest import ASYM_YAML, FIG413_YAML
from fricobs import api
from fricobs.cli import app
from fricobs.errors import UserError

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
TABLE52 = str(CONFIGS / "table-5.2.yaml")
TABLE21 = str(CONFIGS / "thesis" / "table2.1.yaml")
TWO_LINK = str(CONFIGS / "arm" / "two-link.yaml")
DESIGN_AXES = ["observer.L=130,150", "controller.n1=0.4", "controller.n2=0.02", "compensation.r=0.8,0.85"]

cli = CliRunner()


@pytest.fixture(autouse=True)
def in_tmp(tmp_path, monkeypatch):
    """Work in an empty directory: both sides write the same relative paths."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def invoke(*args: str):
    result = cli.invoke(app, list(args))
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return result


def printed(*args: str, code: int = 0) -> dict:
    """The object ``fricobs ARGS --json`` prints (and its exit code checked)."""
    result = invoke(*args, "--json")
    assert result.exit_code == code, result.stderr
    return json.loads(result.stdout)


def untimed(obj):
    """``obj`` without the timings, which differ from run to run (``wall_s``, ``compile_s``, ``startup_s``)."""
    if isinstance(obj, dict):
        return {k: untimed(v) for k, v in obj.items() if not k.endswith("_s")}
    if isinstance(obj, list):
        return [untimed(v) for v in obj]
    return obj


def same(res: api.Result, *args: str, code: int = 0) -> dict:
    """``res.to_dict()`` is what the command prints; returns it."""
    data = res.to_dict()
    json.dumps(data, allow_nan=False)  # plain JSON
    assert untimed(data) == untimed(printed(*args, code=code))
    return data


def quiet(capsys) -> None:
    out, err = capsys.readouterr()
    assert out == "" and err == "", (out, err)


def refused(call, *args: str, given: tuple = (), **kwargs):
    """``call`` raises the UserError whose lines the command prints (``fricobs ARGS``: exit 2)."""
    with pytest.raises(UserError) as caught:
        call(*given, **kwargs)
    result = invoke(*args)
    assert result.exit_code == 2
    assert result.stderr == "".join(f"error: {line}\n" for line in caught.value.lines), result.stderr
    return caught.value


# -------------------------------------------------------------- one experiment


def test_critical_gain(capsys, in_tmp):
    res = fricobs.critical_gain()
    quiet(capsys)
    assert isinstance(res, api.CriticalGainResult)
    assert res.L_c == pytest.approx(72.99, abs=0.005) and res.L == 74.0 and res.observer_error_stable is True
    assert res.margin == res.L - res.L_c and res.analysis.L_c == res.L_c
    same(res, "critical-gain")
    (in_tmp / "asym.yaml").write_text(ASYM_YAML)
    res = fricobs.critical_gain("asym.yaml", {"observer.L": 96})
    assert res.L == 96.0 and res.L_c_positive == pytest.approx(94.44, abs=0.005)
    same(res, "critical-gain", "asym.yaml", "--set", "observer.L=96")
    assert same(fricobs.critical_gain(TWO_LINK), "critical-gain", TWO_LINK)["L_joints"]  # an arm


def test_critical_gain_bad_override_is_the_commands_message():
    refused(fricobs.critical_gain, "critical-gain", "--set", "observer.L=-1", given=(None, ["observer.L=-1"]))
    with pytest.raises(UserError, match="observer.L"):
        fricobs.critical_gain(None, {"observer.L": -1})


def test_simulate(capsys):
    progress = []
    res = fricobs.simulate(None, {"simulation.t_end": 2}, output="r/s.h5", plot=True, progress=progress.append)
    quiet(capsys)
    assert isinstance(res, api.SimulationResult)
    assert res.output == "r/s.h5" and res.figure == "r/s.png" and Path(res.figure).is_file()
    assert res.t_end == 2.0 and res.states == ["x1", "x2", "xh"]
    assert res.classification == res.experiment.steady.classification
    assert progress and max(progress) <= 2.0
    data = same(res, "simulate", "--set", "simulation.t_end=2", "-o", "r/s.h5", "--plot")
    # the summary passes through whatever the run's summary holds (the same keys as the file's summary group)
    assert set(res.experiment.as_json("r/s.h5")) | {"figure"} == set(data)
    assert fricobs.read("r/s.h5")["groups"]["trajectory"]["data"]["t"][-1] == 2.0


def test_simulate_refuses_a_bad_output_name_before_running(capsys):
    refused(fricobs.simulate, "simulate", "-o", "r/s.txt", output="r/s.txt")
    quiet(capsys)


def test_validate(capsys, in_tmp):
    res = fricobs.validate(None, {"observer.L": 80})
    quiet(capsys)
    assert isinstance(res, api.ValidationResult) and res.valid and res.kind == "simulation"
    assert res.points is None and res.config.observer.L == 80.0 and res.data["config"]["observer"]["L"] == 80
    same(res, "validate", "--set", "observer.L=80")
    (in_tmp / "expect.yaml").write_text(EXPECT_YAML)
    res = fricobs.validate("expect.yaml")
    assert res.kind == "sweep" and res.points >= 2 and res.data["sweep"]["axes"]
    same(res, "validate", "expect.yaml")
    refused(fricobs.validate, "validate", "--set", "observer.L=-1", given=(None, ["observer.L=-1"]))


def test_plot(capsys, in_tmp):
    fricobs.simulate(None, {"simulation.t_end": 1}, output="r/a.h5")
    res = fricobs.plot("r/a.h5", kind="states", output="r/a.svg")
    quiet(capsys)
    assert isinstance(res, api.PlotResult) and res.kind == "states" and Path(res.figure).stat().st_size > 1000
    same(res, "plot", "r/a.h5", "--kind", "states", "-o", "r/a.svg")
    listed = fricobs.plot("r/a.h5", list_kinds=True)
    assert listed.default == listed.kinds[0] and "states" in listed.kinds and listed.figure is None
    assert [k for k, _ in listed.described] == listed.kinds
    same(listed, "plot", "r/a.h5", "--list-kinds")
    refused(fricobs.plot, "plot", given=())


# -------------------------------------------------------------- analyses


def test_equilibrium_set(capsys):
    res = fricobs.equilibrium_set(None, ["compensation.r=0.9"])
    quiet(capsys)
    assert isinstance(res, api.EquilibriumSetResult) and res.r == 0.9 and not res.empty and res.x1_max > 0
    same(res, "equilibrium-set", "--set", "compensation.r=0.9")
    arm = fricobs.equilibrium_set(TWO_LINK)  # an arm: its rest set (docs/arms.md), the one-link keys per joint
    assert arm.empty and arm.x1_max == {"shoulder": 0.5, "elbow": -0.3} and arm.intervals is None
    same(arm, "equilibrium-set", TWO_LINK)


def test_gain_map(capsys):
    res = fricobs.gain_map(None, {"compensation.r": 0.9}, axes=["observer.L=10:200:4", ("controller.n1", 0.05, 1, 4)],
                           output="r/g.h5")
    quiet(capsys)
    assert isinstance(res, api.GainMapResult) and list(res.axes) == ["observer.L", "controller.n1"]
    same(res, "equilibrium-set", "--set", "compensation.r=0.9", "--map", "observer.L=10:200:4",
         "--map", "controller.n1=0.05:1:4", "-o", "r/g.h5")
    refused(fricobs.gain_map, "equilibrium-set", "--map", "observer.L=10:200:4", axes=["observer.L=10:200:4"])
    refused(fricobs.gain_map, "equilibrium-set", TWO_LINK, "--map", "observer.L=10:200:4", "--map",  # one-link only
            "controller.n1=0.05:1:4", given=(TWO_LINK,), axes=["observer.L=10:200:4", "controller.n1=0.05:1:4"])
    refused(fricobs.gain_map, "equilibrium-set", "--map", "observer.L=1:2:3", "--map", "observer.L=1:2:9999",
            axes=["observer.L=1:2:3", "observer.L=1:2:9999"])


def test_stability(capsys):
    res = fricobs.stability(TABLE52)
    quiet(capsys)
    assert isinstance(res, api.StabilityResult) and res.linearizable and res.r_hopf > 1.0
    same(res, "stability", TABLE52)
    res = fricobs.stability()  # non-smooth: the equilibrium set instead
    assert not res.linearizable and res.equilibrium_set is not None and res.eigenvalues == []
    same(res, "stability")


def test_lyapunov_regions(capsys):
    res = fricobs.lyapunov_regions(L=[35, 73.5], points=21, output="r/l.h5")
    quiet(capsys)
    assert isinstance(res, api.LyapunovRegionsResult) and res.L == [35.0, 73.5] and len(res.positive_fraction) == 2
    same(res, "lyapunov-regions", "--L", "35,73.5", "--points", "21", "-o", "r/l.h5")
    refused(fricobs.lyapunov_regions, "lyapunov-regions", "--L", "35,x", L="35,x")
    refused(fricobs.lyapunov_regions, "lyapunov-regions", "--points", "5", points=5)


# -------------------------------------------------------------- continuation


def test_continue_branch(capsys):
    progress = []
    res = fricobs.continue_branch(TABLE52, max_points=5, shooting=False, output="r/b.h5",
                                  progress=lambda *a: progress.append(a))
    quiet(capsys)
    assert isinstance(res, api.BranchResult) and res.points == 5 and res.parameter == "compensation.r"
    assert progress[-1][0] == 5 and all(total == 5 for _, _, total in progress)
    same(res, "continue", TABLE52, "--max-points", "5", "--no-shooting", "-o", "r/b.h5")
    refused(fricobs.continue_branch, "continue", "--from", "x", start="x")
    refused(fricobs.continue_branch, "continue", "--max-points", "2", max_points=2)


def test_fold_curve(capsys):
    res = fricobs.fold_curve(TABLE52, second="observer.L", steps=1, output="r/f.h5")
    quiet(capsys)
    assert isinstance(res, api.FoldCurveResult) and res.points == 3 and res.second == "observer.L"
    same(res, "continue", TABLE52, "--fold-curve", "observer.L", "--fold-steps", "1", "-o", "r/f.h5")
    refused(fricobs.fold_curve, "continue", TABLE52, "--fold-curve", "observer.L", "--range", "1:2",
            given=(TABLE52,), second="observer.L", range=(1, 2))
    refused(fricobs.fold_curve, "continue", "--fold-curve", "x", second="x")


# -------------------------------------------------------------- sweeps

EXPECT_YAML = FIG413_YAML.replace("t_end: 20", "t_end: 3") + """\
sweep:
  axes:
    compensation.r: [0.9, 1.0]
  expect:
    - name: all periodic
      classification: periodic
"""


def test_sweep(capsys):
    progress = []
    res = fricobs.sweep(None, ["simulation.t_end=2"], axes=["compensation.r=0.9,1.0"], workers=1, output="r/w.h5",
                        progress=lambda done, total: progress.append((done, total)))
    quiet(capsys)
    assert isinstance(res, api.SweepResult) and res.points == res.done == 2 and res.failed == 0
    assert res.exit_code == 0 and res.problems == [] and progress[-1] == (2, 2)
    assert list(res.table.data["classification"]) == ["rest_set", "unresolved"]
    same(res, "sweep", "--set", "simulation.t_end=2", "--axis", "compensation.r=0.9,1.0", "--workers", "1",
         "-o", "r/w.h5")
    # the axes as a mapping, as the sweep: section writes them: the same points
    again = fricobs.sweep(fricobs.load_config(None, {"simulation.t_end": 2}), axes={"compensation.r": [0.9, 1.0]},
                          workers=1, output="r/w.h5")
    assert untimed(again.to_dict()) == untimed(res.to_dict())


def test_sweep_dry_run_and_bad_options(capsys):
    plan = fricobs.sweep(str(CONFIGS / "sweep-r.yaml"), dry_run=True)
    quiet(capsys)
    assert isinstance(plan, api.SweepPlan) and len(plan.first) == 5
    assert plan.points == len(plan.spec.points(plan.config))
    same(plan, "sweep", str(CONFIGS / "sweep-r.yaml"), "--dry-run")
    refused(fricobs.sweep, "sweep", "--resume", "--fresh", resume=True, fresh=True)
    refused(fricobs.sweep, "sweep", "--axis", "compensation.r", axes=["compensation.r"])
    refused(fricobs.sweep, "sweep", "--axis", "compensation.r=1", "-o", "r/w.csv", axes=["compensation.r=1"],
            output="r/w.csv")


def test_sweep_failed_points_and_violated_expectations_are_results(capsys, in_tmp):
    res = fricobs.sweep(None, ["simulation.t_end=2"], axes=["simulation.max_steps=20,1000000"], workers=1,
                        output="r/budget.h5")
    quiet(capsys)
    assert res.failed == 1 and res.exit_code == 3
    args = ("sweep", "--set", "simulation.t_end=2", "--axis", "simulation.max_steps=20,1000000", "--workers", "1",
            "-o", "r/budget.h5")
    same(res, *args, code=3)
    assert invoke(*args, "--json").stderr == "".join(f"error: {line}\n" for line in res.problems)
    (in_tmp / "exp.yaml").write_text(EXPECT_YAML)
    res = fricobs.sweep("exp.yaml", workers=1, output="r/e.h5", junit="r/e.xml")
    assert res.exit_code == 4 and res.expectations["violated"] == 1 and res.junit == "r/e.xml"
    same(res, "sweep", "exp.yaml", "--workers", "1", "-o", "r/e.h5", "--junit", "r/e.xml", code=4)
    # the section given as a mapping, and a dotted override of it
    spec = {"axes": {"compensation.r": [0.9, 1.0]}, "expect": [{"classification": "periodic"}]}
    res = fricobs.sweep("exp.yaml", {"sweep.expect": None}, spec=spec, workers=1, output="r/e2.h5")
    assert res.exit_code == 0 and res.expectations is None


def test_compare(capsys):
    fricobs.sweep(None, ["simulation.t_end=2"], axes=["compensation.r=0.9,1.0"], workers=1, output="r/w.h5")
    capsys.readouterr()
    res = fricobs.compare("r/w.csv", "r/w.h5", junit="r/c.xml")
    quiet(capsys)
    assert isinstance(res, api.CompareResult) and res.agree and res.exit_code == 0 and res.junit == "r/c.xml"
    same(res, "compare", "r/w.csv", "r/w.h5", "--junit", "r/c.xml")
    refused(fricobs.compare, "compare", "r/w.csv", "r/w.h5", "--rtol", "-1", given=("r/w.csv", "r/w.h5"), rtol=-1.0)


# -------------------------------------------------------------- identification and design


def test_identify(capsys):
    virtual = fricobs.identify_virtual(TABLE21, output="r/virt", quick=True)
    quiet(capsys)
    assert isinstance(virtual, api.VirtualExperimentsResult) and virtual.steady == "r/virt/steady.csv"
    same(virtual, "identify", "--virtual", TABLE21, "-o", "r/virt", "--quick")
    res = fricobs.identify(steady=virtual.steady, breakaway=virtual.breakaway, output="r/fit.yaml", plot=True)
    quiet(capsys)
    assert isinstance(res, api.IdentifyResult) and res.output == "r/fit.yaml" and res.figure
    assert res.config.friction.sides()[0].Fs == pytest.approx(res.positive["Fs"])
    assert res.average["Fs"] == pytest.approx(0.5429, rel=0.05)
    same(res, "identify", "--steady", virtual.steady, "--breakaway", virtual.breakaway, "-o", "r/fit.yaml", "--plot")
    refused(fricobs.identify, "identify")
    refused(fricobs.identify, "identify", "--steady", virtual.steady, "--side", "up", steady=virtual.steady, side="up")
    refused(fricobs.identify_virtual, "identify", "--virtual", TABLE21, "-o", "r/v.csv", given=(TABLE21,),
            output="r/v.csv")


def test_design(capsys):
    res = fricobs.design(axes=DESIGN_AXES, output="r/d.h5")
    quiet(capsys)
    assert isinstance(res, api.DesignResult) and res.exit_code == 0 and res.problems == []
    assert res.recommended["L"] == 150 and res.points == 4 and res.figure == "r/d.png"
    args = [a for axis in DESIGN_AXES for a in ("--axis", axis)]
    same(res, "design", *args, "-o", "r/d.h5")
    # no qualifying point: a result with exit code 1 and the command's message, not an exception
    axes = {"observer.L": [80, 100], "controller.n1": [0.4], "controller.n2": [0.02], "compensation.r": [0.8]}
    res = fricobs.design(axes=axes, output="r/d.h5")
    assert res.recommended is None and res.exit_code == 1
    result = invoke("design", "--axis", "observer.L=80,100", "--axis", "controller.n1=0.4", "--axis",
                    "controller.n2=0.02", "--axis", "compensation.r=0.8", "-o", "r/d.h5", "--json")
    assert result.exit_code == 1 and result.stderr == "".join(f"error: {line}\n" for line in res.problems)
    assert untimed(json.loads(result.stdout)) == untimed(res.to_dict())
    refused(fricobs.design, "design", "--drift", "2", drift=2.0)


# -------------------------------------------------------------- the thesis


def test_reproduce_and_report(capsys):
    notes = []
    res = fricobs.reproduce(2, out="r", quick=True, notify=notes.append)
    quiet(capsys)
    assert isinstance(res, api.ReproduceResult) and res.exit_code == 0 and res.failure is None
    assert res.counts["unexplained"] == 0 and res.cached == 0 and notes[0].startswith("chapter 2: ")
    same(res, "reproduce", "--chapter", "2", "--out", "r", "--quick", "--force")
    page = fricobs.thesis_report("r")
    quiet(capsys)
    assert isinstance(page, api.ThesisReportResult) and Path(page.html).is_file() and page.exit_code == 0
    same(page, "report", "--out", "r")
    refused(fricobs.reproduce, "reproduce", "--chapter", "9", given=(9,))
    refused(fricobs.thesis_report, "report", "--out", "nothing", given=("nothing",))


# -------------------------------------------------------------- the namespace


def test_every_command_has_its_call():
    """Every command of the command line is a call of the flat namespace, typed, listed in ``__all__``."""
    calls = {"validate": "validate", "plot": "plot",
             "critical-gain": "critical_gain", "simulate": "simulate", "equilibrium-set": "equilibrium_set",
             "stability": "stability", "lyapunov-regions": "lyapunov_regions", "continue": "continue_branch",
             "sweep": "sweep", "identify": "identify", "design": "design", "compare": "compare",
             "reproduce": "reproduce", "report": "thesis_report"}
    import typer.main

    names = set(typer.main.get_command(app).commands)
    assert names == set(calls)
    for name in calls.values():
        assert callable(getattr(fricobs, name)) and name in fricobs.__all__
        assert getattr(fricobs, name).__annotations__["return"]
    assert resources.files("fricobs").joinpath("py.typed").is_file()


def test_the_calls_keep_their_names_beside_the_subpackages():
    """``fricobs.sweep`` and ``fricobs.identify`` stay the calls when their subpackages are imported, and reach
    those subpackages' modules as attributes."""
    import fricobs.sweep.spec as spec
    from fricobs.identify import fit

    assert fricobs.sweep.__wrapped__ is api.sweep and fricobs.identify.__wrapped__ is api.identify
    assert fricobs.sweep.spec is spec and fricobs.identify.fit is fit
    assert sys.modules["fricobs.sweep"].__name__ == "fricobs.sweep"
    assert fricobs.sweep.__doc__ == api.sweep.__doc__


def test_the_python_pages_code_runs_as_written(in_tmp):
    """Every ``python`` block of docs/python.md, in order, as one session (in a folder with the configs)."""
    page = (CONFIGS.parent / "docs" / "python.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", page, re.S)
    assert len(blocks) >= 3
    shutil.copytree(CONFIGS, in_tmp / "configs")
    scope: dict = {}
    for block in blocks:
        exec(compile(block, "docs/python.md", "exec"), scope)  # noqa: S102
    assert scope["sw"].exit_code == 0 and scope["gain"].to_dict()["L_c"] == scope["gain"].L_c
    # the tour: a branch of five cycles, a fit near Table 2.1's averages, a design that qualifies
    assert len(scope["cycles"]) == 5 and scope["fit"].average["Fs"] == pytest.approx(0.5429, rel=0.05)
    assert scope["robust"].exit_code == 0 and scope["robust"].recommended["r"] <= 0.9
    assert (in_tmp / "results" / "r3.png").stat().st_size > 1000


def test_the_calls_import_no_command_line():
    """Data flows one way: the calls never import the command line, typer or rich."""
    code = ("import sys, fricobs; fricobs.critical_gain(); fricobs.stability(); fricobs.equilibrium_set(None, "
            "{'compensation.r': 0.9}); print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('typer', 'rich', 'click') or m.startswith('fricobs.cli')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "[]"
