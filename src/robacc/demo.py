"""``make demo``: robacc's main job on a built-in example.

For now: the PUMA 560's link table, the first-order and exact pose errors for a fixed set of link
errors, and a figure showing that their difference shrinks as the square of the error size.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from robacc import models
from robacc.kinematics import COMPONENTS, pose_error


def run_demo(out: Path, echo: Callable[[str], None] = print) -> dict[str, Path]:
    """Print results for the PUMA 560 and write figures into ``out``; return the files written."""
    out.mkdir(parents=True, exist_ok=True)
    robot = models.get("puma560")
    q = robot.configurations["nominal"]
    echo(str(robot))
    rng = np.random.default_rng(1)
    # 0.1 mm in d and a, 0.01 deg in theta, alpha, beta: a typical uncalibrated arm.
    unit = np.array([np.radians(0.01), 1e-4, 1e-4, np.radians(0.01), np.radians(0.01)])
    errors = rng.standard_normal((robot.n, 5)) * unit
    res = pose_error(robot, q, errors)
    echo("\nPose error at the nominal configuration (mm, deg):")
    echo(f"{'component':<8} {'first-order':>12} {'nonlinear':>12}")
    for i, c in enumerate(COMPONENTS):
        s = 1e3 if i < 3 else 180 / np.pi
        echo(f"{c:<8} {res.linear[i] * s:>12.5f} {res.nonlinear[i] * s:>12.5f}")

    scales = np.logspace(-3, 2, 21)
    gap = np.array(
        [
            np.abs(pose_error(robot, q, k * errors).nonlinear - pose_error(robot, q, k * errors).linear)[
                :3
            ].max()
            for k in scales
        ]
    )
    slope = np.polyfit(np.log(scales[:-5]), np.log(gap[:-5]), 1)[0]
    echo(
        f"\nLinearization error grows as (error size)^{slope:.2f} (the first-order model is exact to O(e^2))."
    )

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
    ax.loglog(scales, gap * 1e3, "o-", label="max |nonlinear - first-order| position error")
    ax.loglog(scales, gap[0] * 1e3 * (scales / scales[0]) ** 2, "k--", lw=0.8, label="slope 2")
    ax.set_xlabel("error size (multiple of 0.1 mm / 0.01 deg)")
    ax.set_ylabel("linearization error [mm]")
    ax.set_title("PUMA 560, nominal pose: first-order model vs exact kinematics")
    ax.legend()
    path = out / "linearization.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    echo(f"\nFigures written to {out.resolve()}/ : {path.name}")
    return {"linearization": path}
