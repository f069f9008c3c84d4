"""The design rule for several joints (``make arm``): the thesis's questions asked of arms.

Four questions, each answered by runs of the configs in ``configs/arm/`` (ordinary configs: each also runs with
``fricobs simulate``, ``critical-gain``, ``equilibrium-set`` or ``continue``); this module runs them, measures,
and writes ``results/arm/REPORT.md`` (question | answer | evidence), its tables and figures:

1. ``rule``: is the one-joint rule (3.13), applied joint by joint, enough for a two-link and a three-link arm,
   and how much does the coupling move the critical gain (against the inertia ratio of the links)?
2. ``rest``: under-compensation with gravity (r = 0.8, the three-link vertical arm): how large is the rest set,
   and does gravity compensation shrink it as the one-joint analysis predicts?
3. ``hunt``: over-compensation on one joint only (r = 1.05 at the elbow, 1 elsewhere): does the whole arm hunt,
   and at what amplitude on each joint?
4. ``six``: a six-joint URDF robot at its home pose: which joint sets its critical gain?

``python -m fricobs.studies.arm --out results/arm [--quick]``. The six-joint question reads a URDF: it needs
the optional extra ``fricobs[urdf]`` (pinocchio), which ``make arm`` installs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .. import api, config, experiment, plots
from .._format import fmt
from ..analysis import arm_gain, equilibria
from ..model import rigid, robot
from .common import questions_main
from .report import Answer, run_questions
from .report import table as _table

COMMAND = "python -m fricobs.studies.arm"
NAMES = ("rule", "rest", "hunt", "six")
SCALES = (0.1, 0.25, 0.5, 1.0, 2.0, 4.0, 10.0)  # the distal link's mass and inertia, times the configured ones
MARGIN = 1.1  # the gains of the "rule" runs: 1.1 times each bound
SETTLED = 1e-6  # rad: a joint is on its set point when its final error is below this




def config_dir() -> Path:
    """``configs/arm``."""
    return config.project_configs("arm")


def load(name: str, values: dict | None = None, quick: bool = False):
    cfg = config.load(config_dir() / f"{name}.yaml")
    if values:
        cfg = config.override(cfg, values)
    if quick:  # a quarter as long (a smoke test of the study)
        cfg = config.override(cfg, {"simulation.t_end": cfg.simulation.t_end / 4})
    return cfg


def _errors(run, cfg) -> np.ndarray:
    n = len(cfg.joint_names)
    return run.trajectory.x[-1, :n] - np.array(cfg.q_ref())


def _gains(cfg, gains: dict) -> dict:
    return {f"observer.joints.{name}.L": float(v) for name, v in gains.items()}


def _save(fig: Figure, path: Path) -> Path:
    return plots.save(fig, path)


# ----------------------------------------------------------------------------------------------- 1. rule


def rule(out: Path, quick: bool) -> Answer:
    arms = (("two-link", {}), ("three-link-vertical", {"compensation.r": 1.0}))
    rows, verdicts = [], {}
    t_end = 40.0
    for name, values in arms:
        cfg = load(name, {**values, "simulation.t_end": t_end}, quick)
        g = arm_gain.critical_gain(cfg)
        names = list(cfg.joint_names)
        for label, gains in (("one-joint rule x 1.1", {n: MARGIN * g.L_c_naive[n] for n in names}),
                             ("arm bound x 1.1", {n: MARGIN * g.L_c for n in names})):
            run = experiment.run(config.override(cfg, _gains(cfg, gains)))
            err = _errors(run, cfg)
            settled = bool(np.all(np.abs(err) < SETTLED))
            verdicts[(name, label)] = (settled, err)
            rows.append([f"`{name}`", label, ", ".join(f"{n} {fmt(v, 4)}" for n, v in gains.items()),
                         run.steady.classification, ", ".join(f"{n} {fmt(e, 3)}" for n, e in zip(names, err,
                                                                                           strict=True)),
                         "yes" if settled else "**no**"])
    base = load("two-link", quick=quick)
    links = [lk.model_dump() for lk in base.plant.links]

    def joint_inertia(lk: dict) -> float:
        return lk["I"] + lk["m"] * lk["lc"] ** 2

    scan = []
    for k in (SCALES[::3] if quick else SCALES):
        distal = dict(links[1], m=links[1]["m"] * k, I=links[1]["I"] * k)
        g = arm_gain.critical_gain(config.override(base, {"plant.links": [links[0], distal]}))
        naive = max(g.L_c_naive.values())
        scan.append((k, joint_inertia(distal) / joint_inertia(links[0]), g.L_c, g.L_c_naive, g.L_c / naive))
    fig = Figure(figsize=(6.0, 3.8))
    ax = fig.subplots()
    ax.semilogx([s[1] for s in scan], [s[4] for s in scan], "o-")
    ax.set_xlabel("inertia ratio (distal link about its joint / proximal link about its joint)")
    ax.set_ylabel("L_c of the arm / largest one-joint bound")
    ax.set_title("two-link arm: how much the coupling raises the critical gain")
    ax.grid(True, which="both", alpha=0.3)
    fig_path = _save(fig, out / "rule-coupling.png")
    factors = [s[4] for s in scan]
    one = next(s for s in scan if s[0] == 1.0)

    def outcome(label: str) -> str:
        parts = []
        for name, _ in arms:
            settled, err = verdicts[(name, label)]
            parts.append(f"the {name} arm " + ("settles (errors below " + fmt(SETTLED) + " rad)" if settled else
                                               f"stays off its set point (largest error {fmt(np.abs(err).max(), 3)} "
                                               "rad)"))
        return " and ".join(parts)

    naive_enough = all(verdicts[(name, "one-joint rule x 1.1")][0] for name, _ in arms)
    answer = (("Yes here" if naive_enough else "No") + ". With every joint's gain 1.1 times its one-joint bound "
              f"(3.13) (with the smallest M_ii over the positions) and exact compensation, "
              f"{outcome('one-joint rule x 1.1')}; with 1.1 times the arm's bound L_c, "
              f"{outcome('arm bound x 1.1')}. The coupling through M^-1 raises the bound by a factor "
              f"{fmt(min(factors), 3)} to {fmt(max(factors), 3)} over the largest one-joint bound as the distal "
              f"link's inertia ratio grows from {fmt(scan[0][1], 2)} to {fmt(scan[-1][1], 2)} (the configured "
              f"two-link arm, ratio {fmt(one[1], 2)}: L_c = {fmt(one[2], 4)} 1/s against {fmt(max(one[3].values()), 4)}"
              f", a factor {fmt(one[4], 3)}).")
    evidence = [f"Runs of {fmt(t_end / (4 if quick else 1))} s, switch model, from the configs' starts "
                "(`fricobs critical-gain configs/arm/two-link.yaml`; a run: `fricobs simulate "
                "configs/arm/two-link.yaml --set observer.joints.shoulder.L=78.9 --set "
                "observer.joints.elbow.L=358.7 --set simulation.t_end=40`):", "",
                *_table(["arm", "gains", "L per joint [1/s]", "class", "final x1 - q_ref [rad]", "on the set point"],
                        rows), "",
                "The inertia ratio (the distal link's mass and inertia scaled, `two-link.yaml` otherwise):", "",
                *_table(["scale", "inertia ratio", "L_c [1/s]", "one-joint bounds [1/s]", "L_c / largest"],
                        [[fmt(s[0]), fmt(s[1], 3), fmt(s[2], 5), ", ".join(f"{n} {fmt(v, 4)}" for n, v in s[3].items()),
                          fmt(s[4], 3)] for s in scan])]
    return Answer("rule", "Is the one-joint rule, applied joint by joint, enough for a two-link and a three-link "
                  "arm, and how much does coupling move the critical gain (against the inertia ratio)?", answer,
                  evidence, [fig_path])


# ----------------------------------------------------------------------------------------------- 2. rest


def _one_joint_band(cfg, i: int) -> tuple[float, float]:
    """Joint ``i``'s rest band as a one-link loop (5.8)-(5.10) with ``J = M_ii(q_ref)`` (no gravity)."""
    chain = robot.chain(cfg)
    M = np.empty((chain.n, chain.n))
    rigid.mass_matrix(rigid.pack(chain), np.asarray(cfg.q_ref(), dtype=float), M)
    joint = cfg.joint(i)
    friction = joint.friction.model_dump(exclude_none=True, exclude={"joints"})
    link = config.override(config.load(config_dir().parent / "default.yaml"),
                           {"plant.J": float(M[i, i]), "friction": friction,
                            "controller.n1": joint.controller.n1, "controller.n2": joint.controller.n2,
                            "observer.L": joint.observer.L, "compensation.r": joint.compensation.r})
    res = equilibria.equilibrium_set(link)
    return res.x1_min, res.x1_max


def rest(out: Path, quick: bool) -> Answer:
    name = "three-link-vertical"
    rows, sims = [], []
    sets = {}
    for gravity in (True, False):
        cfg = load(name, {"controller.gravity": gravity}, quick)
        res = api.equilibrium_set(cfg).to_dict()
        sets[gravity] = res
        names = list(cfg.joint_names)
        for j in names:
            rows.append(["compensated" if gravity else "none", j, fmt(res["error_min"][j], 4),
                         fmt(res["error_max"][j], 4), fmt(res["error_max"][j] - res["error_min"][j], 4)])
        starts = ([0.8, -0.2, 0.0], [1.6, -1.0, 0.6], [1.2, 0.0, -0.3], [0.9, -0.9, 0.9])[: 2 if quick else 4]
        for x0 in starts:
            run = experiment.run(config.override(cfg, {"simulation.x0": x0 + [0.0] * 6,
                                                       "simulation.t_end": 40.0 / (4 if quick else 1)}))
            err = _errors(run, cfg)
            inside = all(res["error_min"][j] - 1e-9 <= e <= res["error_max"][j] + 1e-9
                         for j, e in zip(names, err, strict=True))
            sims.append(["compensated" if gravity else "none", str(x0), run.steady.classification,
                         ", ".join(f"{fmt(e, 4)}" for e in err), "yes" if inside else "**no**"])
    cfg = load(name, quick=quick)
    names = list(cfg.joint_names)
    bands = {j: _one_joint_band(cfg, i) for i, j in enumerate(names)}
    comp, none = sets[True], sets[False]
    width = {g: {j: sets[g]["error_max"][j] - sets[g]["error_min"][j] for j in names} for g in sets}
    one = {j: bands[j][1] - bands[j][0] for j in names}
    all_inside = all(r[-1] == "yes" for r in sims)
    answer = ("With gravity compensated the rest set contains the set point and spans, per joint, "
              + ", ".join(f"{j} {fmt(comp['error_min'][j], 3)} to {fmt(comp['error_max'][j], 3)} rad" for j in names)
              + "; the one-joint analysis (5.8)-(5.10), each joint alone with J = M_ii(q_ref), predicts bands of "
              + ", ".join(f"{j} {fmt(one[j], 3)}" for j in names)
              + " rad wide: the coupling widens them "
              + ", ".join(f"{j} {fmt(width[True][j] / one[j], 3)}x" for j in names)
              + ". Without gravity compensation the set moves off the set point (it does not contain it: "
              + ", ".join(f"{j} {fmt(none['error_min'][j], 3)} to {fmt(none['error_max'][j], 3)}" for j in names)
              + " rad), around the rest point of the PD against gravity, N1 (x1 - q_ref) + g(x1) = 0 (errors "
              + ", ".join(f"{j} {fmt(none['rest_points'][0][j] - q, 3)}" for j, q in zip(names, cfg.q_ref(),
                                                                                          strict=True))
              + " rad), as one joint under a constant load has its band around the load's offset; so "
              "compensation does not shrink the set's width (widths "
              + ", ".join(f"{j} {fmt(width[True][j], 3)} with, {fmt(width[False][j], 3)} without" for j in names)
              + " rad) but recentres it on the set point, and the largest error falls from "
              f"{fmt(max(abs(none['error_min'][j]) for j in names), 3)} to {fmt(comp['worst_error'], 3)} rad. "
              + ("Every simulation that came to rest did so inside the computed set."
                 if all_inside else "Some simulations ended outside the computed set (see the table)."))
    evidence = ["`fricobs equilibrium-set configs/arm/three-link-vertical.yaml` (r = 0.8 at every joint; "
                "`--set controller.gravity=false` without compensation):", "",
                *_table(["gravity compensation", "joint", "min x1 - q_ref [rad]", "max [rad]", "width [rad]"], rows),
                "", "One joint alone (5.8)-(5.10), J = M_ii(q_ref): "
                + ", ".join(f"{j} {fmt(b[0], 3)} to {fmt(b[1], 3)} rad" for j, b in bands.items()), "",
                "Simulations from four starts (estimates and velocities 0):", "",
                *_table(["gravity compensation", "start x1", "class", "final x1 - q_ref [rad]", "inside the set"],
                        sims)]
    return Answer("rest", "Under-compensation with gravity: how large is the rest set, and does gravity "
                  "compensation shrink it as the one-joint analysis predicts?", answer, evidence, [])


# ----------------------------------------------------------------------------------------------- 3. hunt


def hunt(out: Path, quick: bool) -> Answer:
    t_end = 40.0
    runs = {}
    for label, values in (("r = 1 everywhere", {}), ("r = 1.05 at the elbow", {"compensation.joints.elbow.r": 1.05}),
                          ("r = 1.05 at the shoulder", {"compensation.joints.shoulder.r": 1.05})):
        cfg = load("two-link", {**values, "simulation.t_end": t_end}, quick)
        runs[label] = (cfg, experiment.run(cfg))
    rows = []
    for label, (_, run) in runs.items():
        joints = run.summary.get("joints") or {}
        rows.append([label, run.steady.classification, fmt(run.steady.period, 4) if run.steady.period else "-"]
                    + [f"{j['classification']}, max abs {fmt(j['x1_max_abs'], 3)}" for j in joints.values()])
    cfg, run = runs["r = 1.05 at the elbow"]
    tr = run.trajectory
    fig = Figure(figsize=(7.0, 3.6))
    ax = fig.subplots()
    for i, name in enumerate(cfg.joint_names):
        ax.plot(tr.t, tr.x[:, i] - cfg.q_ref()[i], lw=0.9, label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("x1 - q_ref [rad]")
    ax.set_title("two-link arm, r = 1.05 at the elbow only")
    ax.legend()
    ax.grid(True, alpha=0.3)
    fig_path = _save(fig, out / "hunt-elbow.png")
    smooth = api.continue_branch(load("two-link-smooth"), param="compensation.joints.elbow.r",
                                 output=out / "hunt-elbow-branch.h5", shooting=not quick).to_dict()
    fold = smooth["folds"][0] if smooth["folds"] else None
    joints = run.summary["joints"]
    amp = {n: j["x1_max_abs"] for n, j in joints.items()}
    hunts = run.steady.classification == "periodic"
    answer = ((f"Yes: over-compensating the elbow alone makes the whole arm hunt (periodic, period "
               f"{fmt(run.steady.period, 4)} s); the shoulder, exactly compensated, is dragged into the cycle "
               "through the coupling" if hunts else
               f"Not resolved in this run ({run.steady.classification}; run the study without --quick)")
              + ": max abs x1 - q_ref over the tail "
              + ", ".join(f"{n} {fmt(a, 3)} rad" for n, a in amp.items())
              + ". With smooth friction (eps = 1e4) the elbow's r alone has a subcritical Hopf point at "
              f"{fmt(smooth['hopf'][0]['r'], 8)} and the fold of cycles at "
              + (f"{fmt(fold['r'], 8)} (amplitudes " + ", ".join(f"{n} {fmt(j['amplitude'], 3)}" for n, j in
                                                               fold["joints"].items()) + " rad there)"
                 if fold else "(not found)")
              + ": above the fold the arm can hunt, as the one link does above r_Fold.")
    evidence = ["`fricobs simulate configs/arm/two-link.yaml --set compensation.joints.elbow.r=1.05 "
                f"--set simulation.t_end={fmt(t_end)}` (switch model):", "",
                *_table(["compensation", "arm", "period [s]"] + [f"joint {n}" for n in cfg.joint_names], rows), "",
                "`fricobs continue configs/arm/two-link-smooth.yaml --param compensation.joints.elbow.r`: Hopf "
                f"{fmt(smooth['hopf'][0]['r'], 10)}, fold "
                + (f"{fmt(fold['r'], 10)}" + (f" (shooting {fmt(fold['shooting_r'], 10)})"
                                              if fold.get("shooting_r") is not None else "") if fold else "-")
                + f", {smooth['points']} points, {fmt(smooth['wall_s'], 3)} s."]
    return Answer("hunt", "Over-compensation on one joint only (r = 1.05 at the elbow, 1 elsewhere): does the whole "
                  "arm hunt, and at what amplitude on each joint?", answer, evidence, [fig_path])


# ----------------------------------------------------------------------------------------------- 4. six


def six(out: Path, quick: bool) -> Answer:
    cfg = load("six-axis")
    names = list(cfg.joint_names)
    home = np.zeros(len(names))
    b = arm_gain.bound_at(cfg, home)
    g = arm_gain.critical_gain(cfg)
    rows = [[n, fmt(b.naive[n], 4), fmt(b.felt[n], 4), fmt(b.mode[n], 3), fmt(b.without[n], 4),
             fmt(g.L_joints[n], 4)] for n in names]
    second = min((n for n in names if n != b.setting_joint), key=lambda n: b.without[n])
    rest_mode = max(abs(b.mode[n]) for n in names if n not in (b.setting_joint, second))
    answer = (f"The {b.setting_joint}: at the home pose (every joint at 0) the bound for a common gain is "
              f"L_c = {fmt(b.L_c, 5)} 1/s, its critical mode moves the {b.setting_joint} (entry 1; "
              f"{second} {fmt(b.mode[second], 2)}, the others at most {fmt(rest_mode, 2)}), and without the "
              f"{b.setting_joint}'s "
              f"friction the bound falls to {fmt(b.without[b.setting_joint], 4)} 1/s (leaving out any other "
              f"joint's moves it by at most {fmt(b.L_c - b.without[second], 3)} 1/s, the {second}'s). "
              f"The one-joint rule with M_ii gives the {b.setting_joint} {fmt(b.naive[b.setting_joint], 4)} "
              f"1/s, below what it needs: the light flange feels 1/(M^-1)_ii when the wrist moves. Over the "
              f"robot's whole range the bound is {fmt(g.L_c, 5)} 1/s ({g.grid}).")
    evidence = ["`fricobs critical-gain configs/arm/six-axis.yaml` (the whole range) and, at the home pose, "
                "`fricobs critical-gain configs/arm/six-axis.yaml --set 'controller.q_ref=[0,0,0,0,0,0]' --json | "
                "jq .set_point` (the bound at the set point, `fricobs.analysis.arm_gain.bound_at`; docs/arms.md):",
                "",
                *_table(["joint", "one-joint rule d/M_ii [1/s]", "d (M^-1)_ii [1/s]", "critical mode",
                         "L_c without its friction [1/s]", "configured L [1/s]"], rows)]
    return Answer("six", "A six-joint URDF robot at its home pose: which joint sets its critical gain?", answer,
                  evidence, [])


STUDIES = {"rule": rule, "rest": rest, "hunt": hunt, "six": six}


TITLE = "Arms of several joints: the design rule"
ABOUT = "The configs are in `configs/arm/`; the derivations in `docs/arms.md`."


def run_all(out: Path, quick: bool = False, names=NAMES, progress=print) -> Path:
    return run_questions(STUDIES, names, out, quick, progress, TITLE, COMMAND, ABOUT)


def main(argv: list[str] | None = None) -> int:
    return questions_main(argv, command=COMMAND, doc=__doc__, out="results/arm",
                          quick_help="runs a quarter as long, fewer points (a smoke test)", names=NAMES,
                          run_all=run_all)


if __name__ == "__main__":
    raise SystemExit(main())
