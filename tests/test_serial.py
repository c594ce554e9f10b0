"""SerialArm against Pinocchio (an independent implementation), and its own invariants.

Panda and UR5: the vendored URDFs loaded by both (Pinocchio's Panda with the two finger joints
locked at 0 by ``buildReducedModel``, as ``robots.panda()`` merges them). PUMA 560: built in
Pinocchio joint by joint from the modified DH table of Armstrong, Khatib and Burdick (1986).
"""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest

import ditsmpc
from ditsmpc import Controller, ModelError, ParameterError, Scenario, SerialArm, Sinusoids, robots, simulate

pin = pytest.importorskip("pinocchio")

N_STATES = 1000
TOL = 1e-10


def rel(a: np.ndarray, b: np.ndarray) -> float:
    """Normwise relative error (max norm)."""
    scale = max(float(np.max(np.abs(b))), 1e-300)
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)))) / scale


def sym(m: np.ndarray) -> np.ndarray:
    """The full matrix from Pinocchio's upper triangle."""
    return np.triu(m) + np.triu(m, 1).T


def pin_panda():
    model = pin.buildModelFromUrdf(str(robots.DATA / "panda.urdf"))
    lock = [model.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
    return pin.buildReducedModel(model, lock, pin.neutral(model))


def pin_ur5():
    return pin.buildModelFromUrdf(str(robots.DATA / "ur5.urdf"))


# Armstrong, Khatib and Burdick 1986 (via Corke's puma560akb), modified DH:
# alpha_{i-1}, a_{i-1}, d_i, mass, com (frame i), principal inertias about the com.
# Link 1: 1 kg placeholder on the joint axis and Ixx = Iyy = 0.175 (see rust/serial/robots.rs).
PUMA = [
    (0.0, 0.0, 0.0, 1.0, (0, 0, 0), (0.175, 0.175, 0.35)),
    (-np.pi / 2, 0.0, 0.2435, 17.4, (0.068, 0.006, -0.016), (0.13, 0.524, 0.539)),
    (0.0, 0.4318, -0.0934, 4.8, (0, -0.070, 0.014), (0.066, 0.0125, 0.066)),
    (np.pi / 2, -0.0203, 0.4331, 0.82, (0, 0, -0.019), (1.8e-3, 1.8e-3, 1.3e-3)),
    (-np.pi / 2, 0.0, 0.0, 0.34, (0, 0, 0), (0.3e-3, 0.3e-3, 0.4e-3)),
    (np.pi / 2, 0.0, 0.0, 0.09, (0, 0, 0.032), (0.15e-3, 0.15e-3, 0.04e-3)),
]


def pin_puma():
    model = pin.Model()
    parent = 0
    for k, (alpha, a, d, m, com, inertia) in enumerate(PUMA):
        rx = pin.SE3(pin.utils.rotate("x", alpha), np.zeros(3))
        tx = pin.SE3(np.eye(3), np.array([a, 0.0, 0.0]))
        tz = pin.SE3(np.eye(3), np.array([0.0, 0.0, d]))
        placement = rx * tx * tz
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{k + 1}")
        model.appendBodyToJoint(jid, pin.Inertia(m, np.array(com, float), np.diag(inertia)), pin.SE3.Identity())
        parent = jid
    return model


# A chain with prismatic joints along unaligned axes, rotated joint origins and inertial frames
# (no shipped robot has a prismatic joint in its arm).
MIXED_URDF = """<robot name="mixed">
<link name="base"/>
<link name="a"><inertial><origin xyz="0.05 0.02 0.1" rpy="0.1 0.2 0.3"/><mass value="3.0"/>
<inertia ixx="0.05" ixy="0.002" ixz="0.001" iyy="0.04" iyz="0.003" izz="0.03"/></inertial></link>
<link name="b"><inertial><origin xyz="0.2 -0.01 0.0" rpy="0.0 0.4 0.0"/><mass value="2.0"/>
<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
<link name="c"><inertial><origin xyz="0.0 0.1 0.05" rpy="0.3 0.0 -0.2"/><mass value="1.5"/>
<inertia ixx="0.008" ixy="0.001" ixz="0" iyy="0.006" iyz="0" izz="0.007"/></inertial></link>
<link name="d"><inertial><origin xyz="0.01 0.0 0.08"/><mass value="0.7"/>
<inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.001"/></inertial></link>
<joint name="j1" type="revolute"><origin xyz="0 0 0.3"/><parent link="base"/><child link="a"/>
<axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="100" velocity="3"/></joint>
<joint name="j2" type="prismatic"><origin xyz="0.1 0 0.2" rpy="0.5 -0.3 0.2"/><parent link="a"/>
<child link="b"/><axis xyz="0.6 0.0 0.8"/><limit lower="-3" upper="3" effort="100" velocity="1"/></joint>
<joint name="j3" type="revolute"><origin xyz="0.3 0.05 0" rpy="0 1.2 0"/><parent link="b"/>
<child link="c"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="100" velocity="3"/></joint>
<joint name="j4" type="prismatic"><origin xyz="0 0.2 0.1"/><parent link="c"/><child link="d"/>
<axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="100" velocity="1"/></joint>
</robot>"""


def ours_mixed():
    import tempfile
    from pathlib import Path

    path = Path(tempfile.mkdtemp()) / "mixed.urdf"
    path.write_text(MIXED_URDF)
    return SerialArm.from_urdf(path)


def pin_mixed():
    return pin.buildModelFromXML(MIXED_URDF)


ROBOTS = {
    "panda": (robots.panda, pin_panda),
    "ur5": (robots.ur5, pin_ur5),
    "puma560": (robots.puma560, pin_puma),
    "mixed_prismatic": (ours_mixed, pin_mixed),
}


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def pair(request):
    ours, theirs = ROBOTS[request.param]
    return request.param, ours(), theirs()


def states(n: int, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(N_STATES):
        yield (
            rng.uniform(-np.pi, np.pi, n),
            rng.uniform(-2.0, 2.0, n),
            rng.uniform(-10.0, 10.0, n),
        )


def test_dynamics_and_derivatives_match_pinocchio(pair):
    name, arm, model = pair
    data = model.createData()
    assert arm.n_joints == model.nv
    worst = {k: 0.0 for k in ("M", "rnea", "aba", "dq", "ddq", "Minv", "Cq", "Mdot")}
    for q, dq, u in states(arm.n_joints, seed=len(name)):
        m_pin = sym(pin.crba(model, data, q))
        worst["M"] = max(worst["M"], rel(arm.mass_matrix(q), m_pin))
        worst["rnea"] = max(worst["rnea"], rel(arm.rnea(q, dq, u), pin.rnea(model, data, q, dq, u)))
        worst["aba"] = max(worst["aba"], rel(arm.aba(q, dq, u), pin.aba(model, data, q, dq, u)))
        pin.computeABADerivatives(model, data, q, dq, u)
        al, bl = arm.jacobians(np.concatenate([q, dq]), u)
        n = arm.n_joints
        worst["dq"] = max(worst["dq"], rel(al[n:, :n], data.ddq_dq))
        worst["ddq"] = max(worst["ddq"], rel(al[n:, n:], data.ddq_dv))
        worst["Minv"] = max(worst["Minv"], rel(bl[n:], sym(data.Minv)))
        # C q' = RNEA(q, q', 0) - G
        g = pin.computeGeneralizedGravity(model, data, q)
        cq = pin.rnea(model, data, q, dq, np.zeros(n)) - g
        worst["Cq"] = max(worst["Cq"], rel(arm.coriolis(q, dq) @ dq, cq))
        # M' u from Pinocchio's exact derivatives: d(M u + G)/dq at v = 0, minus dG/dq, times q'
        drnea_dq, _, _ = pin.computeRNEADerivatives(model, data, q, np.zeros(n), u)
        dg = pin.computeGeneralizedGravityDerivatives(model, data, q)
        worst["Mdot"] = max(worst["Mdot"], rel(arm.mass_matrix_dot(q, dq) @ u, (drnea_dq - dg) @ dq))
    print(name, {k: f"{v:.2e}" for k, v in worst.items()})
    assert all(v <= TOL for v in worst.values()), (name, worst)


def test_coriolis_skew_and_christoffel(pair):
    name, arm, _ = pair
    for q, dq, _ in states(arm.n_joints, seed=100 + len(name)):
        s = arm.mass_matrix_dot(q, dq) - 2.0 * arm.coriolis(q, dq)
        assert np.max(np.abs(s + s.T)) <= TOL * np.max(np.abs(s)), name


def test_energy_of_an_unforced_frictionless_panda_over_4_s():
    # RK4 is fourth order: the energy drift over a fixed horizon is O(h^4). With h = 1 ms over
    # 4 s the drift normalised by the run's largest kinetic energy must stay below 1e-5, and
    # halving h must divide it by about 2^4 = 16 (accepted: 8 to 32; measured 14.5). Not 10 s:
    # past about 5 s the unforced Panda's motion is chaotic enough that the largest drift
    # depends on rounding (a 1e-15 rad change of q1(0) moved the 10 s ratio between 5.2 and
    # 14.8, issue 18's change of the joint sines moved it from inside the window to 5.2); up
    # to 4 s it does not (the same ratio to 4 digits for changes up to 1e-12 rad).
    arm = robots.panda()
    s0 = np.array([0.3, -0.5, 0.2, -1.8, 0.1, 1.2, 0.4] + [0.5] * 7)
    tau = np.zeros(7)

    def drift(h: float) -> float:
        # the largest |E(t) - E(0)| over the run, normalised by the largest kinetic energy
        s, e0, kmax, worst = s0.copy(), arm.energy(s0), 0.0, 0.0
        for _ in range(int(round(4.0 / h))):
            s = arm.step(s, tau, h)
            kmax = max(kmax, 0.5 * s[7:] @ arm.mass_matrix(s[:7]) @ s[7:])
            worst = max(worst, abs(arm.energy(s) - e0))
        return worst / kmax

    d1, d2 = drift(1e-3), drift(5e-4)
    assert d1 < 1e-5, d1
    assert 8.0 < d1 / d2 < 32.0, (d1, d2)


def test_arm2_equals_the_papers_arm():
    a, p = robots.arm2(), ditsmpc.Arm2()
    rng = np.random.default_rng(5)
    for _ in range(N_STATES):
        q, dq, u = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2), rng.uniform(-50, 50, 2)
        mp = p.mass_matrix(q)
        assert rel(a.mass_matrix(q), mp) <= 1e-12
        cp = p.coriolis(q, dq)
        assert np.max(np.abs(a.coriolis(q, dq) - cp)) <= 1e-12 * np.max(np.abs(mp)) * np.max(np.abs(dq))
        assert np.max(np.abs(a.gravity(q) - p.gravity(q))) <= 1e-12 * p.g * (p.g1 + p.g2)
        s = np.concatenate([q, dq])
        assert abs(a.energy(s) - p.energy(s)) <= 1e-12 * max(abs(p.energy(s)), p.g * (p.g1 + p.g2))
        assert rel(a.dynamics(s, u), p.dynamics(s, u)) <= 1e-11
        ddq = rng.uniform(-5, 5, 2)
        assert rel(a.rnea(q, dq, ddq), p.rnea(q, dq, ddq)) <= 1e-12
        assert rel(a.aba(q, dq, u), p.aba(q, dq, u)) <= 1e-11
        np.testing.assert_array_equal(p.aba(q, dq, u), p.dynamics(s, u)[2:])
    with pytest.raises(ditsmpc.ShapeError):
        p.rnea([0.0], [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(ParameterError, match="^tau"):
        p.aba([0.0, 0.0], [0.0, 0.0], [np.nan, 0.0])


@pytest.mark.parametrize("method", ["ditsmc", "aditsmc", "ditsmpc", "ctc"])
def test_arm2_closed_loop_equals_the_papers_arm_over_300_s(method):
    # The whole paper_main (300 s, torque noise) with the serial arm2() as plant and model
    # against the lumped Arm2: within 1e-12 rad in q and 1e-10 relative in the torque (issue 11).
    from ditsmpc.scenarios import paper_main

    models = [None] if method == "ctc" else ["reference", "measured"]
    for model in models:
        kw = {} if model is None else {"model": model}
        a = simulate(Controller.stable(method, **kw), paper_main, seed=3)
        b = simulate(Controller.stable(method, plant=robots.arm2(), **kw), paper_main, seed=3)
        assert a.success and b.success and a.q.shape == b.q.shape == (30001, 2)
        assert np.max(np.abs(a.q - b.q)) <= 1e-12, (method, model)
        assert np.all(np.abs(a.tau - b.tau) <= 1e-10 * np.abs(a.tau) + 1e-12), (method, model)


def test_shapes_pickling_and_payload():
    arm = robots.ur5()
    assert (arm.n_joints, arm.n_states) == (6, 12)
    assert pickle.loads(pickle.dumps(arm)) == arm
    al, bl = arm.jacobians(np.zeros(12), np.zeros(6))
    assert al.shape == (12, 12) and bl.shape == (12, 6)
    heavy = robots.planar(2).with_payload(2.0, [1.0, 0.0, 0.0], np.eye(3) * 1e-3)
    extra = heavy.gravity([0.0, 0.0]) - robots.planar(2).gravity([0.0, 0.0])
    assert abs(extra[1] - 2.0 * 9.81) < 1e-12
    with pytest.raises(ditsmpc.ShapeError):
        arm.mass_matrix(np.zeros(5))
    with pytest.raises(ParameterError):
        arm.mass_matrix([np.nan] * 6)
    with pytest.raises(ParameterError):
        robots.planar(8)


LINK = '<link name="{name}">{inertial}</link>'
INERTIAL = (
    '<inertial><origin xyz="{c}"/><mass value="{m}"/>'
    '<inertia ixx="{i[0]}" ixy="0" ixz="0" iyy="{i[1]}" iyz="0" izz="{i[2]}"/></inertial>'
)
JOINT = (
    '<joint name="{name}" type="{t}"><origin xyz="0 0 0.3"/><parent link="{p}"/>'
    '<child link="{c}"/><axis xyz="0 0 1"/>'
    '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
)


def write(tmp_path, links, joints):
    body = "".join(LINK.format(name=n, inertial=i) for n, i in links)
    body += "".join(JOINT.format(name=n, t=t, p=p, c=c) for n, t, p, c in joints)
    path = tmp_path / "robot.urdf"
    path.write_text(f'<robot name="r">{body}</robot>')
    return path


def inertial(m=1.0, i=(0.1, 0.1, 0.1), c="0 0 0"):
    return INERTIAL.format(m=m, i=i, c=c)


def chain(n):
    return [(f"l{k}", inertial() if k else "") for k in range(n + 1)], [
        (f"j{k}", "revolute", f"l{k - 1}", f"l{k}") for k in range(1, n + 1)
    ]


def test_urdf_builds(tmp_path):
    links, joints = chain(3)
    links.append(("hand", inertial(0.5, c="0 0 0.1")))
    joints.append(("jh", "fixed", "l3", "hand"))
    arm = SerialArm.from_urdf(write(tmp_path, links, joints))
    assert arm.n_joints == 3 and arm.joint_names == ["j1", "j2", "j3"]
    assert SerialArm.from_urdf(write(tmp_path, links, joints), tip="l2").n_joints == 2


@pytest.mark.parametrize(
    "case, name, error",
    [
        ("no_inertial", "l2", ModelError),
        ("zero_mass_after_merge", "l3", ModelError),
        ("not_positive_definite", "l1", ModelError),
        ("triangle", "l1", ModelError),
        ("floating", "j2", ModelError),
        ("planar", "j1", ModelError),
        ("too_many", "j8", ModelError),
        ("no_base", "nope", ModelError),
        ("no_tip", "nope", ModelError),
        ("friction", "friction", ParameterError),
    ],
)
def test_urdf_bad_input_names_the_link_or_joint(tmp_path, case, name, error):
    links, joints = chain(8 if case == "too_many" else 3)
    kw = {}
    if case == "no_inertial":
        links[2] = ("l2", "")
    elif case == "zero_mass_after_merge":
        links[3] = ("l3", "")
        links.append(("hand", inertial(0.0, (0, 0, 0))))
        joints.append(("jh", "fixed", "l3", "hand"))
    elif case == "not_positive_definite":
        links[1] = ("l1", inertial(1.0, (0.1, 0.1, -0.1)))
    elif case == "triangle":
        links[1] = ("l1", inertial(1.0, (0.1, 0.1, 0.5)))
    elif case == "floating":
        joints[1] = ("j2", "floating", "l1", "l2")
    elif case == "planar":
        joints[0] = ("j1", "planar", "l0", "l1")
    elif case == "no_base":
        kw = {"base": "nope"}
    elif case == "no_tip":
        kw = {"tip": "nope"}
    elif case == "friction":
        kw = {"friction": "yes"}
    with pytest.raises(error, match=name):
        SerialArm.from_urdf(write(tmp_path, links, joints), **kw)


def test_from_dh_matches_the_builtin_puma():
    dh = [(a, alpha, d, 0.0) for alpha, a, d, *_ in PUMA]
    arm = SerialArm.from_dh(
        dh,
        [p[3] for p in PUMA],
        [p[4] for p in PUMA],
        [np.diag(p[5]) for p in PUMA],
        convention="modified",
    )
    q = np.linspace(-1, 1, 6)
    assert rel(arm.mass_matrix(q), robots.puma560().mass_matrix(q)) == 0.0
    with pytest.raises(ParameterError, match="convention"):
        SerialArm.from_dh(dh, [1.0] * 6, [p[4] for p in PUMA], [np.eye(3)] * 6, convention="dh")


# Motor inertias Jm (kg m^2) and gear ratios G of AKB 1986 (Corke's puma560akb), written here
# independently of rust/serial/robots.rs.
PUMA_JM = [291e-6, 409e-6, 299e-6, 35e-6, 35e-6, 35e-6]
PUMA_G = [-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686]


def test_geared_puma_equals_pinocchio_with_armature():
    model = pin_puma()
    model.armature = np.array([jm * g * g for jm, g in zip(PUMA_JM, PUMA_G)])
    data = model.createData()
    arm = robots.puma560(geared=True)
    for q, dq, tau in states(6, 7):
        m_pin = pin.crba(model, data, q)
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        assert rel(arm.mass_matrix(q), m_pin) <= 1e-12
        assert rel(arm.aba(q, dq, tau), pin.aba(model, data, q, dq, tau)) <= 1e-10
    plain = robots.puma560()
    q = np.array([0.1, -0.4, 0.7, 0.2, -0.3, 0.5])
    np.testing.assert_allclose(
        arm.mass_matrix(q) - plain.mass_matrix(q), np.diag(model.armature), rtol=0, atol=1e-14
    )


def test_urdf_friction_is_read_only_when_asked(tmp_path):
    # <dynamics damping friction> per joint: ignored by default, viscous and Coulomb friction
    # with friction="urdf", seen in q'' as M(q) (q''_free - q''_friction) = b q' + f tanh(q' / v).
    links, joints = chain(2)
    path = write(tmp_path, links, joints)
    text = path.read_text()
    damping, coulomb = [0.5, 0.25], [0.2, 0.1]
    for k in (1, 2):
        text = text.replace(
            f'<child link="l{k}"/>',
            f'<child link="l{k}"/><dynamics damping="{damping[k - 1]}" friction="{coulomb[k - 1]}"/>',
        )
    path.write_text(text)
    free, rough = SerialArm.from_urdf(path), SerialArm.from_urdf(path, friction="urdf")
    chain_json = json.loads(rough.to_json())
    v = chain_json["coulomb_velocity"]
    assert [l["viscous"] for l in chain_json["links"]] == damping
    assert [l["coulomb"] for l in chain_json["links"]] == coulomb
    assert all(l["viscous"] == 0.0 and l["coulomb"] == 0.0 for l in json.loads(free.to_json())["links"])
    rng = np.random.default_rng(2)
    for _ in range(20):
        q, dq, u = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2), rng.uniform(-5, 5, 2)
        s = np.concatenate([q, dq])
        gap = free.mass_matrix(q) @ (free.dynamics(s, u)[2:] - rough.dynamics(s, u)[2:])
        expected = np.asarray(damping) * dq + np.asarray(coulomb) * np.tanh(dq / v)
        np.testing.assert_allclose(gap, expected, rtol=1e-12, atol=1e-14)
    panda = SerialArm.from_urdf(robots.DATA / "panda.urdf", tip="panda_link8", friction="urdf")
    assert [l["viscous"] for l in json.loads(panda.to_json())["links"]] == [0.003] * 7


SHIPPED_HOMES = {
    "puma560": (lambda: robots.puma560(), [0.0, -0.6, 0.9, 0.0, 0.5, 0.0]),
    "puma560_geared": (lambda: robots.puma560(geared=True), [0.0, -0.6, 0.9, 0.0, 0.5, 0.0]),
    "panda": (robots.panda, [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]),
    "ur5": (robots.ur5, [0.0, -1.2, 1.5, -1.8, -1.57, 0.0]),
    "planar3": (lambda: robots.planar(3), [0.3, 0.2, 0.1]),
    "arm2": (robots.arm2, [0.0, 1.0]),
}


@pytest.mark.parametrize("name", sorted(SHIPPED_HOMES))
def test_the_stable_preset_runs_every_shipped_robot_out_of_the_box(name):
    # Every law's stable preset, untuned, tracks a sinusoid about a home posture through torque
    # noise (0.1 N m) without diverging; the predictive laws to 1e-2 rad after 1 s, except on
    # the bare PUMA 560, whose 4e-5 kg m^2 wrist the noise alone shakes (docs/MULTI_DOF.md).
    make, home = SHIPPED_HOMES[name]
    arm = make()
    n = len(home)
    assert arm.n_joints == n
    sc = Scenario(Sinusoids([[(0.2, 1.5, 0.5 * i)] for i in range(n)], offset=home), duration=3.0,
                  torque_noise_sigma=0.1, settling_time=1.0)
    for method in ("ditsmc", "aditsmc", "ditsmpc", "ctc"):
        res = simulate(Controller.stable(method, plant=arm), sc, seed=1)
        assert res.success, (name, method, res.message)
        if method in ("aditsmc", "ditsmpc") and name != "puma560":
            assert res.max_abs_error < 1e-2, (name, method, res.max_abs_error)


def test_the_serial_study_runs_small(tmp_path):
    # `python -m ditsmpc study serial` at 3 seeds on the Panda: every row, the peaks over every
    # seed, the per-seed distributions and the figures (the committed report uses 1000 seeds).
    from ditsmpc import study_serial

    per_seed = {}
    rows = study_serial.run(seeds=3, robots_=["panda"], per_seed=per_seed)
    assert len(rows) == 2 * 2 * len(study_serial.LAWS)
    assert all(r["peak_seeds"] == 3 and len(r["peak_torque"]) == 7 for r in rows)
    stable = [r for r in rows if r["preset"] == "stable"]
    assert all(r["divergence_rate"] == 0.0 and r["peak_over_limit"] > 0 for r in stable)
    key = ("panda", "point-to-point", "exact", "stable", "ditsmpc")
    assert per_seed[key]["mse"].shape == (3,)
    assert "| panda | point-to-point | exact | stable | ditsmpc |" in study_serial.table(rows)
    names = study_serial.figures(tmp_path, per_seed=per_seed)
    assert "multi_dof_panda_tracking.png" in names and "multi_dof_panda_distributions.png" in names
    assert all((tmp_path / n).stat().st_size > 10_000 for n in names)


def test_urdf_base_cuts_the_chain_above_it():
    # base="shoulder_link": the UR5 without its first joint. At q1 = q1' = q1'' = 0 the full
    # arm's dynamics of joints 2-6 are the sub-chain's (the shoulder frame is the world's there).
    full = SerialArm.from_urdf(robots.DATA / "ur5.urdf")
    sub = SerialArm.from_urdf(robots.DATA / "ur5.urdf", base="shoulder_link")
    assert sub.joint_names == full.joint_names[1:]
    rng = np.random.default_rng(1)
    for _ in range(20):
        q, dq, ddq = rng.uniform(-2, 2, 5), rng.uniform(-1, 1, 5), rng.uniform(-3, 3, 5)
        pad = lambda v: np.concatenate([[0.0], v])  # noqa: E731
        assert rel(full.mass_matrix(pad(q))[1:, 1:], sub.mass_matrix(q)) <= 1e-14
        assert rel(full.rnea(pad(q), pad(dq), pad(ddq))[1:], sub.rnea(q, dq, ddq)) <= 1e-14


def test_standard_dh_with_a_prismatic_joint_matches_pinocchio():
    # A non-planar standard-DH chain (every alpha, a, d, theta non-zero, joint 3 prismatic),
    # random masses, centres of mass and inertias in frame i; Pinocchio's model built from the
    # same table: joint i on frame i-1's z axis, body i at Rz(theta) Tz(d) Tx(a) Rx(alpha).
    rng = np.random.default_rng(4)
    n = 5
    dh = np.column_stack([rng.uniform(0.1, 0.4, n), rng.uniform(-1.5, 1.5, n), rng.uniform(0.05, 0.3, n),
                          rng.uniform(-0.5, 0.5, n)])
    masses = rng.uniform(0.5, 5.0, n)
    coms = rng.uniform(-0.1, 0.1, (n, 3))
    inertias = []
    for _ in range(n):
        r = pin.utils.rpyToMatrix(*rng.uniform(-1, 1, 3))
        inertias.append(r @ np.diag(rng.uniform(0.01, 0.02, 3)) @ r.T)
    prismatic = [False, False, True, False, False]
    arm = SerialArm.from_dh(dh, masses, coms, inertias, convention="standard", prismatic=prismatic)
    model = pin.Model()
    parent, placement = 0, pin.SE3.Identity()
    for i, (a, alpha, d, theta) in enumerate(dh):
        joint = pin.JointModelPZ() if prismatic[i] else pin.JointModelRZ()
        jid = model.addJoint(parent, joint, placement, f"j{i}")
        link = (pin.SE3(pin.utils.rotate("z", theta), np.zeros(3)) * pin.SE3(np.eye(3), np.array([0.0, 0.0, d]))
                * pin.SE3(np.eye(3), np.array([a, 0.0, 0.0])) * pin.SE3(pin.utils.rotate("x", alpha), np.zeros(3)))
        model.appendBodyToJoint(jid, pin.Inertia(masses[i], coms[i], inertias[i]), link)
        parent, placement = jid, link
    data = model.createData()
    for q, dq, u in states(n, seed=9):
        assert rel(arm.mass_matrix(q), sym(pin.crba(model, data, q))) <= TOL
        assert rel(arm.rnea(q, dq, u), pin.rnea(model, data, q, dq, u)) <= TOL
        assert rel(arm.aba(q, dq, u), pin.aba(model, data, q, dq, u)) <= TOL


def test_a_sampled_reference_drives_a_serial_arm_as_its_formula_does():
    # The Panda's sinusoid given as samples equals the same sinusoid given as a formula
    # (7 joints; the samples computed here by NumPy), and its errors are measured against them.
    from ditsmpc import Sampled

    home = np.array(SHIPPED_HOMES["panda"][1])
    t = np.arange(201) * 0.01
    phase = 0.5 * np.arange(7)
    q = home + 0.2 * np.sin(1.5 * t[:, None] + phase)
    dq = 0.3 * np.cos(1.5 * t[:, None] + phase)
    arm = robots.panda()
    formula = Sinusoids([[(0.2, 1.5, p)] for p in phase], offset=home.tolist())
    kw = dict(duration=2.0, torque_noise_sigma=0.1, settling_time=1.0)
    a = simulate(Controller.stable("ditsmpc", plant=arm), Scenario(Sampled(q, dq), **kw), seed=2)
    b = simulate(Controller.stable("ditsmpc", plant=arm), Scenario(formula, **kw), seed=2)
    assert a.success and a.q.shape == (201, 7)
    np.testing.assert_allclose(a.q[:-1] - a.e, q[:-1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-12)
