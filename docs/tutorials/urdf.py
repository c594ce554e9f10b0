"""Your own robot from a URDF: build a SerialArm, check its dynamics against Pinocchio, and
track via points with DITSMPC while the real arm carries a payload (docs/tutorials/urdf.md)."""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

OUT = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")

# --8<-- [start:urdf]
URDF = """<robot name="three_link">
  <link name="base"/>
  <link name="upper"><inertial>
    <origin xyz="0 0 0.2"/><mass value="4.0"/>
    <inertia ixx="0.06" iyy="0.06" izz="0.01" ixy="0" ixz="0" iyz="0"/>
  </inertial></link>
  <link name="fore"><inertial>
    <origin xyz="0 0 0.15"/><mass value="2.5"/>
    <inertia ixx="0.03" iyy="0.03" izz="0.005" ixy="0" ixz="0" iyz="0"/>
  </inertial></link>
  <link name="hand"><inertial>
    <origin xyz="0 0 0.05"/><mass value="0.8"/>
    <inertia ixx="0.002" iyy="0.002" izz="0.001" ixy="0" ixz="0" iyz="0"/>
  </inertial></link>
  <joint name="yaw" type="revolute">
    <parent link="base"/><child link="upper"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="100" velocity="3"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="upper"/><child link="fore"/><origin xyz="0 0 0.4"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="100" velocity="3"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="fore"/><child link="hand"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="50" velocity="3"/>
  </joint>
</robot>
"""
from ditsmpc import SerialArm

path = OUT / "three_link.urdf"
path.write_text(URDF)
arm = SerialArm.from_urdf(path)  # base: the root link, tip: the last one
print(arm.n_joints, arm.n_states, arm.joint_names, arm.gravity_vector)
q = np.array([0.3, 0.5, -0.4])
print("M(q) =\n", np.round(arm.mass_matrix(q), 4))
print("G(q) =", np.round(arm.gravity(q), 4), "N m")
# --8<-- [end:urdf]

# --8<-- [start:pinocchio]
import pinocchio as pin  # an independent implementation (pip install pin)

model = pin.buildModelFromXML(URDF)
data = model.createData()
dq, ddq = np.array([0.2, -0.1, 0.4]), np.array([0.5, 0.3, -0.2])
print(
    "max |M - M_pin|    =",
    np.abs(arm.mass_matrix(q) - pin.crba(model, data, q)).max(),
)
print(
    "max |RNEA - pin|   =",
    np.abs(arm.rnea(q, dq, ddq) - pin.rnea(model, data, q, dq, ddq)).max(),
)
# --8<-- [end:pinocchio]

# --8<-- [start:track]
from ditsmpc import Controller, Scenario, ViaPoints, simulate

ctrl = Controller.stable("ditsmpc", plant=arm)
via = ViaPoints(
    [[0.0, 0.3, -0.3], [0.8, 0.6, -0.9], [0.8, 0.1, -0.2], [0.0, 0.3, -0.3]],
    [0.0, 1.5, 3.0, 4.5],
)
heavy = arm.with_payload(
    1.5, [0.0, 0.0, 0.1]
)  # 1.5 kg in the hand, unknown to the model
sc = Scenario(via, duration=5.0, true_plant=heavy, settling_time=0.5)
res = simulate(ctrl, sc)
print(
    res.success,
    f"max |e| after 0.5 s: {res.max_abs_error:.2e} rad,",
    f"RMS torque {res.rms_torque:.2f} N m",
)
# --8<-- [end:track]

n = res.tau.shape[0]
fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 4.5), constrained_layout=True)
q_r, _ = sc.reference_samples()
for j, name in enumerate(arm.joint_names):
    ax[0].plot(res.t, res.q[:, j], color=f"C{j}", label=name)
    ax[0].plot(res.t, q_r[:, j], color=f"C{j}", ls="--", lw=0.8)
    ax[1].plot(res.t[:n], res.tau[:, j], color=f"C{j}")
ax[0].set_ylabel("q (rad); dashed: q_r")
ax[0].legend(fontsize=8)
ax[1].set_ylabel("torque (N m)")
ax[1].set_xlabel("t (s)")
fig.savefig(OUT / "urdf_tracking.png", dpi=110)
path.unlink()
