"""A real control loop in Python: ``Controller.step`` against ``Arm2.step``, one period at a time,
as on a robot (measure, compute, apply). Here the "robot" is the simulated arm with a torque
disturbance; on hardware, replace ``arm.step`` by the drive interface.

Run: python examples/python_loop.py
"""

import time

import numpy as np

from ditsmpc import Arm2, Controller, scenarios

Ts = 0.01
arm = Arm2()
ctrl = Controller.stable("ditsmpc")
scenario = scenarios.paper_main.replace(duration=20.0)
q_r, dq_r = scenario.reference_samples()          # (n_steps + 1, 2) each
reference = np.hstack([q_r, dq_r])                 # rows [q_r, q_r']
rng = np.random.default_rng(0)

s = reference[0].copy()                            # start on the reference
errors, torques, step_times = [], [], []
for k in range(scenario.n_steps):
    t0 = time.perf_counter()
    tau = ctrl.step(s, reference[k], reference[k + 1])
    step_times.append(time.perf_counter() - t0)
    d = 0.1 * rng.standard_normal(2)               # white torque noise, N m
    s = arm.step(s, tau + d, Ts)
    errors.append(s[:2] - q_r[k + 1])
    torques.append(tau)

errors = np.array(errors)
print(f"max |e| after 5 s: {np.abs(errors[500:]).max():.3e} rad")
print(f"median Controller.step call from Python: {1e6 * np.median(step_times):.2f} us")
