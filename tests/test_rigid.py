"""Rigid-body dynamics (fricobs.model.rigid) against pinocchio and closed forms.

Tolerance: 1e-12 of the largest entry of the reference. Both sides evaluate the same O(n) or O(n^2)
sums of O(1) terms in double precision, in different orders and frames (pinocchio in the joint frames,
the kernels in the base frame), so they agree to a few ulps times the terms' spread (measured 1e-16 to
1e-13, the most for c(q, v), a sum of terms that largely cancel); a modelling error (a wrong axis,
placement, inertia or sign) shows at 1e-3 or more. Forward dynamics is a linear solve: its error is its
backward error (a few ulps, for Cholesky as for pinocchio's aba) times cond(M), which reaches 1e5 for
the six-joint arm's light wrist, so it is checked to max(1e-12, 1e-15 cond(M)) (measured 2e-12 at
cond(M) = 5e4).
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from fricobs.errors import UserError
from fricobs.model import rigid

TOL = 1e-12
STATES = 20


def assert_rel(x, ref, tol=TOL, what=""):
    x, ref = np.asarray(x), np.asarray(ref)
    scale = np.abs(ref).max()
    err = np.abs(x - ref).max()
    assert err <= tol * scale, f"{what}: max error {err:.3e} against max |reference| {scale:.3e}"


def kernel_terms(desc, q, v, a, tau, v2):
    """Everything the kernels compute at one state."""
    n = len(q)
    out = {name: np.empty(n) for name in ("rnea", "rnea0", "c", "c2", "g", "fd", "fd0")}
    out["M"], out["M_arm"] = np.empty((n, n)), np.empty((n, n))
    rigid.mass_matrix(desc, q, out["M"])
    rigid.rnea(desc, q, v, a, True, out["rnea"])
    rigid.rnea(desc, q, v, a, False, out["rnea0"])
    rigid.arm_terms(desc, q, v, v2, out["M_arm"], out["c"], out["c2"], out["g"])
    M, c, c2, g = np.empty((n, n)), np.empty(n), np.empty(n), np.empty(n)
    rigid.arm_terms_work(desc, q, v, v2, M, c, c2, g, rigid.workspace(desc))
    for mine, same in ((M, out["M_arm"]), (c, out["c"]), (c2, out["c2"]), (g, out["g"])):
        assert np.array_equal(mine, same)
    assert rigid.forward_dynamics(desc, q, v, tau, True, out["fd"])
    assert rigid.forward_dynamics(desc, q, v, tau, False, out["fd0"])
    return out


class Oracle:
    """pinocchio's dynamics in the chain's coordinates (a continuous joint's angle to its (cos, sin))."""

    def __init__(self, model, names):
        import pinocchio

        self.pin, self.model, self.data = pinocchio, model, model.createData()
        self.zero = model.copy()
        self.zero.gravity.linear = np.zeros(3)
        self.zero_data = self.zero.createData()
        joints = [model.joints[model.getJointId(name)] for name in names]
        assert model.nv == len(names)
        self.iq = [(j.idx_q, j.nq) for j in joints]
        self.iv = np.array([j.idx_v for j in joints])

    def q(self, q):
        out = np.zeros(self.model.nq)
        for (i, nq), x in zip(self.iq, q, strict=True):
            out[i:i + nq] = [np.cos(x), np.sin(x)] if nq == 2 else [x]
        return out

    def v(self, v):
        out = np.zeros(self.model.nv)
        out[self.iv] = v
        return out

    def terms(self, q, v, a, tau, v2):
        """pinocchio's terms; those without gravity from a copy of the model with gravity 0."""
        pin, model, data, zero, zdata, iv = self.pin, self.model, self.data, self.zero, self.zero_data, self.iv
        pq, pv, pa, ptau = self.q(q), self.v(v), self.v(a), self.v(tau)
        M = pin.crba(model, data, pq).copy()
        M = np.triu(M) + np.triu(M, 1).T
        out = {
            "M": M[np.ix_(iv, iv)],
            "g": pin.computeGeneralizedGravity(model, data, pq)[iv],
            "rnea": pin.rnea(model, data, pq, pv, pa)[iv],
            "rnea0": pin.rnea(zero, zdata, pq, pv, pa)[iv],
            "c": pin.nonLinearEffects(zero, zdata, pq, pv)[iv],
            "c2": pin.nonLinearEffects(zero, zdata, pq, self.v(v2))[iv],
            "fd": pin.aba(model, data, pq, pv, ptau)[iv],
            "fd0": pin.aba(zero, zdata, pq, pv, ptau)[iv],
        }
        out["M_arm"] = out["M"]
        return out


def random_states(n, count=STATES, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield (rng.uniform(-np.pi, np.pi, n), rng.normal(0.0, 2.0, n), rng.normal(0.0, 3.0, n),
               rng.normal(0.0, 2.0, n), rng.normal(0.0, 2.0, n))


def check_dynamics(chain, model, count=STATES, seed=0):
    oracle = Oracle(model, chain.names)
    desc = rigid.pack(chain)
    for k, (q, v, a, tau, v2) in enumerate(random_states(chain.n, count, seed)):
        mine, ref = kernel_terms(desc, q, v, a, tau, v2), oracle.terms(q, v, a, tau, v2)
        solve_tol = max(TOL, 1e-15 * np.linalg.cond(ref["M"]))
        for name in ref:
            assert_rel(mine[name], ref[name], tol=solve_tol if name.startswith("fd") else TOL,
                       what=f"state {k}, {name}")
        assert np.array_equal(mine["M"], mine["M"].T)


# ---------------------------------------------------------------------------------------------------
# the planar arm

LINKS3 = [
    {"name": "shoulder", "m": 1.2, "l": 0.5, "lc": 0.22, "I": 0.031},
    {"name": "elbow", "m": 0.8, "l": 0.4, "lc": 0.17, "I": 0.012},
    {"name": "wrist", "m": 0.35, "l": 0.25, "lc": 0.1, "I": 0.003},
]


def planar_pinocchio(links, gravity):
    """The planar arm built joint by joint in pinocchio, independently of rigid.planar. The inertia's
    out-of-plane entries differ from the builder's diag(0, I, I): only I_zz may enter planar motion."""
    pinocchio = pytest.importorskip("pinocchio")
    model = pinocchio.Model()
    model.gravity.linear = np.array([0.0, -gravity, 0.0])
    parent, reach = 0, 0.0
    for i, link in enumerate(links):
        placement = pinocchio.SE3(np.eye(3), np.array([reach, 0.0, 0.0]))
        joint = model.addJoint(parent, pinocchio.JointModelRZ(), placement, link.get("name", f"j{i + 1}"))
        inertia = np.diag([0.7 * link["I"] + 1e-3, 0.3 * link["I"] + 2e-3, link["I"]])
        model.appendBodyToJoint(joint, pinocchio.Inertia(link["m"], np.array([link["lc"], 0.0, 0.0]), inertia),
                                pinocchio.SE3.Identity())
        parent, reach = joint, link["l"]
    return model


@pytest.mark.parametrize("count", [2, 3])
def test_planar_equals_pinocchio(count):
    links = LINKS3[:count]
    check_dynamics(rigid.planar(links, 9.81), planar_pinocchio(links, 9.81), seed=count)


def test_two_link_closed_form():
    m1, l1, lc1, i1 = 1.3, 0.6, 0.27, 0.04
    m2, lc2, i2 = 0.9, 0.21, 0.015
    grav = 9.81
    desc = rigid.pack(rigid.planar([dict(m=m1, l=l1, lc=lc1, I=i1), dict(m=m2, l=0.5, lc=lc2, I=i2)], grav))
    M, c, c2, g = np.empty((2, 2)), np.empty(2), np.empty(2), np.empty(2)
    for q, v, a, _, v2 in random_states(2, seed=7):
        cos2, sin2 = np.cos(q[1]), np.sin(q[1])
        m12 = i2 + m2 * (lc2**2 + l1 * lc2 * cos2)
        M_ref = np.array([[i1 + i2 + m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * cos2), m12],
                          [m12, i2 + m2 * lc2**2]])
        h = m2 * l1 * lc2 * sin2

        def coriolis(w, h=h):
            return np.array([-h * (2 * w[0] * w[1] + w[1] ** 2), h * w[0] ** 2])

        g_ref = grav * np.array([(m1 * lc1 + m2 * l1) * np.cos(q[0]) + m2 * lc2 * np.cos(q[0] + q[1]),
                                 m2 * lc2 * np.cos(q[0] + q[1])])
        rigid.arm_terms(desc, q, v, v2, M, c, c2, g)
        assert_rel(M, M_ref, what="M")
        assert_rel(c, coriolis(v), what="c")
        assert_rel(c2, coriolis(v2), what="c(v2)")
        assert_rel(g, g_ref, what="g")
        tau = np.empty(2)
        rigid.rnea(desc, q, v, a, True, tau)
        assert_rel(tau, M_ref @ a + coriolis(v) + g_ref, what="rnea")


def test_one_link_is_an_inertia():
    m, lc, inertia = 0.8, 0.3, 0.026
    chain = rigid.planar([dict(m=m, l=1.0, lc=lc, I=inertia)], 0.0)
    assert chain.names == ("j1",)
    desc = rigid.pack(chain)
    M, c, c2, g = np.empty((1, 1)), np.empty(1), np.empty(1), np.empty(1)
    for q, v, _, _, v2 in random_states(1, seed=3):
        rigid.arm_terms(desc, q, v, v2, M, c, c2, g)
        assert abs(M[0, 0] - (inertia + m * lc**2)) <= TOL * M[0, 0]
        assert c[0] == 0.0 and c2[0] == 0.0 and g[0] == 0.0


def test_energy_is_conserved():
    from scipy.integrate import solve_ivp

    desc = rigid.pack(rigid.planar(LINKS3, 9.81))
    tau, acc = np.zeros(3), np.empty(3)

    def field(t, y):
        assert rigid.forward_dynamics(desc, y[:3], y[3:], tau, True, acc)
        return np.concatenate((y[3:], acc))

    y0 = np.array([1.1, -0.6, 0.9, 0.5, -1.5, 2.0])
    sol = solve_ivp(field, (0.0, 2.0), y0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=False)
    assert sol.success
    energies = np.array([rigid.energy(desc, y[:3], y[3:]) for y in sol.y.T])
    assert abs(energies[0]) > 1.0
    assert np.abs(energies - energies[0]).max() <= 1e-9 * abs(energies[0])
    assert np.abs(sol.y[3:, -1]).max() > 0.5  # it moved


def test_forward_dynamics_inverts_rnea_and_cholesky_refuses():
    desc = rigid.pack(rigid.planar(LINKS3, 9.81))
    a, tau = np.empty(3), np.empty(3)
    for q, v, acc, _, _ in random_states(3, count=5, seed=11):
        rigid.rnea(desc, q, v, acc, True, tau)
        assert rigid.forward_dynamics(desc, q, v, tau, True, a)
        assert_rel(a, acc, tol=1e-11, what="aba(rnea(a))")
    L = np.empty((2, 2))
    assert not rigid.cholesky(np.array([[1.0, 2.0], [2.0, 1.0]]), L)
    assert rigid.cholesky(np.array([[4.0, 2.0], [2.0, 3.0]]), L)
    x = np.empty(2)
    rigid.cholesky_solve(L, np.array([2.0, 1.0]), x)
    assert np.allclose(np.array([[4.0, 2.0], [2.0, 3.0]]) @ x, [2.0, 1.0], rtol=0, atol=1e-15)


# ---------------------------------------------------------------------------------------------------
# URDF robots


def link(name, mass=None, xyz="0 0 0", rpy="0 0 0", inertia=(0.01, 0.02, 0.03, 0.0, 0.0, 0.0)):
    if mass is None:
        return f'<link name="{name}"/>'
    ixx, iyy, izz, ixy, ixz, iyz = inertia
    return (f'<link name="{name}"><inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{mass}"/>'
            f'<inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="{ixy}" ixz="{ixz}" iyz="{iyz}"/>'
            f'</inertial></link>')


def joint(name, kind, parent, child, xyz="0 0 0", rpy="0 0 0", axis=None):
    limit = '<limit lower="-3" upper="3" effort="10" velocity="10"/>' if kind in ("revolute", "prismatic") else ""
    axis = f'<axis xyz="{axis}"/>' if axis else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/>{axis}{limit}</joint>')


def robot(*parts):
    return '<?xml version="1.0"?>\n<robot name="test">\n' + "\n".join(parts) + "\n</robot>\n"


ARM3 = robot(
    link("base"),
    link("l1", 2.0, "0.01 0.02 0.15", "0.1 0.2 0.3", (0.03, 0.025, 0.01, 0.001, -0.002, 0.0015)),
    link("l2", 1.5, "0.2 0.0 0.01", "-0.3 0.1 0.0", (0.004, 0.03, 0.028, 0.0005, 0.001, -0.0008)),
    link("l3", 0.8, "0.12 -0.01 0.02", "0 0.4 -0.2", (0.002, 0.011, 0.010, -0.0003, 0.0002, 0.0004)),
    joint("j1", "revolute", "base", "l1", "0 0 0.2", "0 0 0", "0 0 1"),
    joint("j2", "revolute", "l1", "l2", "0.05 0 0.3", "0.3 -0.2 0.5", "0 1 0"),
    joint("j3", "revolute", "l2", "l3", "0.4 0.02 0", "-0.4 0.1 0.2", "1 0 0"),
)

ARM6 = robot(
    link("base"),
    link("s", 3.0, "0 0 0.1", "0 0 0", (0.02, 0.02, 0.012, 0.0, 0.0, 0.0)),
    link("u", 2.2, "0.15 0 0.02", "0.2 0 0.1", (0.003, 0.025, 0.024, 0.0002, -0.0004, 0.0)),
    link("slide", 1.1, "0.1 0.01 0", "0 0 0", (0.001, 0.008, 0.008, 0.0, 0.0, 0.0001)),
    link("f", 0.9, "0 0.02 0.08", "0.1 -0.2 0.3", (0.004, 0.004, 0.0012, 0.0001, 0.0, 0.0)),
    link("w1", 0.5, "0.01 0 0.03", "0 0 0", (0.0008, 0.0009, 0.0005, 0.0, 0.00002, 0.0)),
    link("w2", 0.3, "0 0.01 0.04", "0.5 0 0", (0.0004, 0.0005, 0.0003, 0.0, 0.0, 0.00001)),
    joint("j1", "revolute", "base", "s", "0 0 0.1", "0 0 0", "0 0 1"),
    joint("j2", "revolute", "s", "u", "0 0.05 0.2", "0.1 0 0", "0 -1 0"),
    joint("j3", "prismatic", "u", "slide", "0.3 0 0", "0 0.2 0", "1 0 0"),
    joint("j4", "continuous", "slide", "f", "0.2 0 0", "0 0.3 -0.1", "0 0 1"),
    joint("j5", "revolute", "f", "w1", "0 0 0.15", "-0.2 0 0.4", "0 0.6 0.8"),
    joint("j6", "continuous", "w1", "w2", "0 0.02 0.06", "0 0 0", "0.48 0.6 0.64"),
)

# a tree (a torso with two arms), fixed joints with massive fixed links (merged into their parent by
# pinocchio's URDF reader), one fixed to the base (its mass lands on the base)
TREE = robot(
    link("base"),
    link("pedestal", 5.0, "0 0 0.05"),
    link("torso", 4.0, "0 0 0.2", "0 0 0", (0.1, 0.09, 0.05, 0.001, 0.0, 0.002)),
    link("head", 1.0, "0.02 0 0.05", "0.3 0.2 0.1", (0.004, 0.005, 0.003, 0.0, 0.0002, 0.0)),
    link("la1", 1.0, "0 0.1 0", "0 0 0.3", (0.006, 0.001, 0.006, 0.0, 0.0, 0.0)),
    link("la2", 0.7, "0 0.09 0.01", "0 0 0", (0.004, 0.0008, 0.004, 0.0001, 0.0, 0.0)),
    link("hand", 0.4, "0.01 0.02 0", "0.1 0.1 0.1", (0.0005, 0.0004, 0.0003, 0.0, 0.0, 0.0)),
    link("ra1", 1.0, "0 -0.1 0", "0 0 -0.3", (0.006, 0.001, 0.006, 0.0, 0.0, 0.0)),
    link("ra2", 0.6, "0 0 -0.1", "0 0 0", (0.003, 0.003, 0.0005, 0.0, 0.0, 0.0)),
    joint("fix_pedestal", "fixed", "base", "pedestal", "0 0 0.1"),
    joint("waist", "revolute", "pedestal", "torso", "0 0 0.1", "0 0 0", "0 0 1"),
    joint("neck", "fixed", "torso", "head", "0 0 0.45", "0 0.2 0"),
    joint("l_shoulder", "revolute", "torso", "la1", "0 0.2 0.35", "0.1 0 0", "0 1 0"),
    joint("l_elbow", "revolute", "la1", "la2", "0 0.25 0", "0 0 0", "1 0 0"),
    joint("l_wrist_fixed", "fixed", "la2", "hand", "0 0.2 0", "0 0 0.5"),
    joint("r_shoulder", "continuous", "torso", "ra1", "0 -0.2 0.35", "-0.1 0 0", "1 0 0"),
    joint("r_slide", "prismatic", "ra1", "ra2", "0 -0.25 0", "0 0 0", "0 0 -1"),
)


@pytest.fixture
def urdf(tmp_path):
    def write(text, name="robot.urdf"):
        path = tmp_path / name
        path.write_text(text)
        return path

    return write


@pytest.mark.parametrize("text, n", [(ARM3, 3), (ARM6, 6), (TREE, 5)], ids=["arm3", "arm6", "tree"])
def test_urdf_equals_pinocchio(urdf, text, n):
    pinocchio = pytest.importorskip("pinocchio")
    path = urdf(text)
    chain = rigid.from_urdf(path)
    assert chain.n == n
    assert rigid.urdf_joint_names(path) == chain.names
    check_dynamics(chain, pinocchio.buildModelFromUrdf(str(path)), seed=n)


def test_tree_structure(urdf):
    pytest.importorskip("pinocchio")
    chain = rigid.from_urdf(urdf(TREE))
    assert chain.names == ("waist", "l_shoulder", "l_elbow", "r_shoulder", "r_slide")
    assert chain.parent.tolist() == [-1, 0, 1, 0, 3]
    assert chain.kind.tolist() == [0, 0, 0, 0, 1]
    assert abs(chain.mass[0] - 5.0) < 1e-15  # torso + head; the pedestal is on the base
    assert abs(chain.mass[2] - 1.1) < 1e-15  # forearm + hand


@pytest.mark.parametrize("text", [ARM6, TREE], ids=["arm6", "tree"])
def test_positions_and_energy_equal_pinocchio(urdf, text):
    pinocchio = pytest.importorskip("pinocchio")
    path = urdf(text)
    chain = rigid.from_urdf(path)
    model = pinocchio.buildModelFromUrdf(str(path))
    data, oracle, desc = model.createData(), Oracle(model, chain.names), rigid.pack(chain)
    ids = [model.getJointId(name) for name in chain.names]
    origins, coms = np.empty((chain.n, 3)), np.empty((chain.n, 3))
    for q, v, _, _, _ in random_states(chain.n, count=5, seed=5):
        pq, pv = oracle.q(q), oracle.v(v)
        pinocchio.forwardKinematics(model, data, pq)
        rigid.joint_origins(desc, q, origins)
        rigid.com_positions(desc, q, coms)
        assert_rel(origins, np.array([data.oMi[j].translation for j in ids]), what="joint origins")
        assert_rel(coms, np.array([data.oMi[j].act(model.inertias[j].lever) for j in ids]), what="com")
        reference = (pinocchio.computeKineticEnergy(model, data, pq, pv)
                     + pinocchio.computePotentialEnergy(model, data, pq))
        assert abs(rigid.energy(desc, q, v) - reference) <= TOL * max(1.0, abs(reference))


def reduced(pinocchio, model, values):
    q_ref = pinocchio.neutral(model)
    for name, x in values.items():
        j = model.joints[model.getJointId(name)]
        q_ref[j.idx_q:j.idx_q + j.nq] = [np.cos(x), np.sin(x)] if j.nq == 2 else [x]
    return pinocchio.buildReducedModel(model, [model.getJointId(name) for name in values], q_ref)


@pytest.mark.parametrize("text, joints, locked", [
    (ARM3, ["j1", "j3"], {"j2": 0.3}),
    (ARM6, ["j1", "j2", "j5", "j6"], {"j3": 0.12, "j4": 0.7}),
    (TREE, ["waist", "r_shoulder", "r_slide", "l_shoulder"], {"l_elbow": -0.4}),
], ids=["arm3-middle", "arm6-slide-continuous", "tree-leaf"])
def test_locked_joints_equal_reduced_model(urdf, text, joints, locked):
    pinocchio = pytest.importorskip("pinocchio")
    path = urdf(text)
    chain = rigid.from_urdf(path, joints=joints, locked=locked)
    assert chain.names == tuple(joints)
    model = reduced(pinocchio, pinocchio.buildModelFromUrdf(str(path)), locked)
    oracle, desc = Oracle(model, chain.names), rigid.pack(chain)
    n = chain.n
    M, tau = np.empty((n, n)), np.empty(n)
    for k, (q, v, a, _, _) in enumerate(random_states(n, seed=13)):
        ref = oracle.terms(q, v, a, np.zeros(n), v)
        rigid.mass_matrix(desc, q, M)
        rigid.rnea(desc, q, v, a, True, tau)
        assert_rel(M, ref["M"], what=f"state {k}, M")
        assert_rel(tau, ref["rnea"], what=f"state {k}, rnea")


# ---------------------------------------------------------------------------------------------------
# bad input


def test_unknown_and_unsupported_joints(urdf):
    pinocchio = pytest.importorskip("pinocchio")
    path = urdf(ARM3)
    with pytest.raises(ValueError, match="'elbow'"):
        rigid.from_urdf(path, joints=["j1", "elbow"])
    with pytest.raises(ValueError, match="'wrist'"):
        rigid.from_urdf(path, locked={"wrist": 0.1})
    with pytest.raises(ValueError, match="both actuated and locked"):
        rigid.from_urdf(path, joints=["j1", "j2"], locked={"j2": 0.1})
    with pytest.raises(ValueError, match="before its ancestor 'j2'"):
        rigid.from_urdf(path, joints=["j3", "j2"])
    model = pinocchio.Model()
    ball = model.addJoint(0, pinocchio.JointModelSpherical(), pinocchio.SE3.Identity(), "ball")
    model.appendBodyToJoint(ball, pinocchio.Inertia.Random(), pinocchio.SE3.Identity())
    hinge = model.addJoint(ball, pinocchio.JointModelRY(), pinocchio.SE3.Random(), "hinge")
    model.appendBodyToJoint(hinge, pinocchio.Inertia.Random(), pinocchio.SE3.Identity())
    with pytest.raises(ValueError, match="'ball' is a JointModelSpherical.*supported are revolute"):
        rigid.from_pinocchio(model, joints=["ball", "hinge"])
    assert rigid.from_pinocchio(model).names == ("hinge",)  # the ball locked at its neutral placement


def test_missing_pinocchio(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "pinocchio", None)
    with pytest.raises(UserError, match=r"needs pinocchio: pip install 'fricobs\[urdf\]'"):
        rigid.from_urdf(tmp_path / "robot.urdf")


def test_chain_validation():
    good = rigid.planar(LINKS3, 9.81)
    fields = {name: getattr(good, name) for name in good.__dataclass_fields__}
    with pytest.raises(ValueError, match="unit vector"):
        rigid.Chain(**{**fields, "axis": 2.0 * good.axis})
    with pytest.raises(ValueError, match="shape"):
        rigid.Chain(**{**fields, "com": good.com[:2]})
    with pytest.raises(ValueError, match="parent"):
        rigid.Chain(**{**fields, "parent": np.array([-1, 2, 1])})
    with pytest.raises(ValueError, match="rotation"):
        rigid.Chain(**{**fields, "rot": 1.1 * good.rot})
    with pytest.raises(ValueError, match="'m'"):
        rigid.planar([{"l": 1.0, "lc": 0.5, "I": 0.1}], 9.81)
