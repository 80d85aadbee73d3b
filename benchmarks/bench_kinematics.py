"""Forward kinematics and error-Jacobian throughput, against plain batched numpy in the same run.

    .venv/bin/python benchmarks/bench_kinematics.py [--batch 1000000]

Targets (issue 2): fkine with all 30 link parameters perturbed per sample >= 3.5e6 poses/s on the
2-core machine; error_jacobian >= 1e6 Jacobians/s for a 6-DOF arm.
"""

from __future__ import annotations

import argparse

import numpy as np

from _timing import best_time, machine
from robacc import models
from robacc.kinematics._reference import error_jacobian_numpy, fkine_numpy


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--batch", type=int, default=1_000_000)
    args = parser.parse_args()
    b = args.batch
    robot = models.get("puma560")
    rng = np.random.default_rng(0)
    q = rng.uniform(-np.pi, np.pi, size=(b, 6))
    params = robot.params + rng.normal(scale=1e-3, size=(b, 6, 5))
    small = slice(0, b // 10)  # the numpy baselines on a tenth of the batch (same per-sample cost)

    rows = [
        (
            "fkine, nominal table",
            b / best_time(lambda: robot.fkine(q)),
            (b // 10) / best_time(lambda: fkine_numpy(robot, q[small]), repeat=3),
        ),
        (
            "fkine, 30 parameters perturbed per sample",
            b / best_time(lambda: robot.fkine(q, params)),
            (b // 10) / best_time(lambda: fkine_numpy(robot, q[small], params[small]), repeat=3),
        ),
        (
            "error_jacobian",
            b / best_time(lambda: robot.error_jacobian(q)),
            (b // 10) / best_time(lambda: error_jacobian_numpy(robot, q[small]), repeat=3),
        ),
    ]
    print(f"PUMA 560, batch {b:,}; {machine()}\n")
    print("| operation | robacc (per s) | plain numpy (per s) | ratio |")
    print("|---|---:|---:|---:|")
    for name, fast, base in rows:
        print(f"| {name} | {fast:.3g} | {base:.3g} | {fast / base:.1f}x |")


if __name__ == "__main__":
    main()
