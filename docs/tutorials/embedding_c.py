"""Embedding in C: compile a loop against the C library and check it against the same loop in
Python (docs/tutorials/embedding_c.md). The library is the one `scripts/c_examples.sh` builds
(`cargo build --features capi --lib`, target/debug/libditsmpc.a); it is built here if missing."""

import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

OUT = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")
ROOT = Path(__file__).resolve().parents[2]
LIB = ROOT / "target" / "debug" / "libditsmpc.a"
if not LIB.exists():
    subprocess.run(
        ["cargo", "build", "--quiet", "--features", "capi", "--lib"],
        cwd=ROOT,
        check=True,
    )

# --8<-- [start:documents]
from ditsmpc import Arm2, Controller

ctrl = Controller.stable("ditsmpc")
(OUT / "controller.json").write_text(
    ctrl.to_json()
)  # the configuration, plant included
(OUT / "plant.json").write_text(Arm2().to_json())
# --8<-- [end:documents]

# --8<-- [start:compile]
exe = OUT / "embedding_c"
subprocess.run(
    [
        "cc",
        "-O2",
        "-Wall",
        "-Wextra",
        "-Werror",
        "-std=c11",
        f"-I{ROOT / 'include'}",
        str(ROOT / "docs" / "tutorials" / "embedding_c.c"),
        str(LIB),
        "-lpthread",
        "-ldl",
        "-lm",
        "-o",
        str(exe),
    ],
    check=True,
)
run = subprocess.run(
    [str(exe), str(OUT / "controller.json"), str(OUT / "plant.json"), "1000"],
    check=True,
    capture_output=True,
    text=True,
)
c_rows = np.loadtxt(run.stdout.splitlines())  # t, q1, q2, tau1, tau2
# --8<-- [end:compile]


# --8<-- [start:compare]
def reference(t):
    return np.array(
        [
            np.sin(0.5 * t),
            np.cos(0.5 * t),
            0.5 * np.cos(0.5 * t),
            -0.5 * np.sin(0.5 * t),
        ]
    )


arm, py = Arm2(), []
s = reference(0.0) + np.array([0.05, -0.05, 0.0, 0.0])
for k in range(1000):
    tau = ctrl.step(s, reference(k * 0.01), reference((k + 1) * 0.01))
    py.append((k * 0.01, s[0], s[1], *tau))
    s = arm.step(s, tau, 0.01, substeps=10)
py = np.array(py)
print(
    f"max |tau_C - tau_Python| = {np.abs(c_rows[:, 3:] - py[:, 3:]).max():.3g} N m"
    f" over {len(py)} steps"
)
assert (
    np.abs(c_rows[:, 3:] - py[:, 3:]).max() <= 1e-12
    and np.abs(c_rows[:, 1:3] - py[:, 1:3]).max() <= 1e-12
)
# --8<-- [end:compare]

fig, ax = plt.subplots(figsize=(7, 3.2), constrained_layout=True)
ax.plot(
    c_rows[:, 0], c_rows[:, 3:5], lw=2.5, alpha=0.5, label=["C: tau1", "C: tau2"]
)
ax.plot(py[:, 0], py[:, 3:5], "k--", lw=0.8, label=["Python: tau1", "Python: tau2"])
ax.set_xlabel("t (s)")
ax.set_ylabel("torque (N m)")
ax.legend(fontsize=8, ncol=2)
fig.savefig(OUT / "embedding_c.png", dpi=110)
for f in ("controller.json", "plant.json", "embedding_c"):
    (OUT / f).unlink()
