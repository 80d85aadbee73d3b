"""Write examples/puma560_measurements.csv: synthetic tool positions of a PUMA 560 whose link table is
off by known errors (seeded), measured at 60 configurations with 0.02 mm of noise, in mm and deg.

    .venv/bin/python examples/make_measurements.py
    robacc calibrate puma560 examples/puma560_measurements.csv --length-unit mm --out puma560_calibrated.toml

The true errors are written to examples/puma560_true_errors.csv (parameter, error in mm or deg).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from robacc import models
from robacc.model import parameter_label


def main() -> None:
    here = Path(__file__).resolve().parent
    robot = models.get("puma560")
    rng = np.random.default_rng(2026)
    e = np.zeros((6, 5))
    e[:, 1:3] = rng.normal(0, 5e-4, (6, 2))  # d, a: 0.5 mm
    e[:, [0, 3, 4]] = rng.normal(0, np.radians(0.05), (6, 3))  # theta, alpha, beta: 0.05 deg
    q = rng.uniform(robot.limits[:, 0] * 0.5, robot.limits[:, 1] * 0.5, (60, 6))
    true = robot.fkine(q, np.broadcast_to(robot.params + e, (60, 6, 5)))[:, :3, 3]
    measured = true + rng.normal(0, 2e-5, true.shape)
    rows = ["q1,q2,q3,q4,q5,q6,x,y,z"]
    for qi, p in zip(q, measured, strict=True):
        rows.append(",".join(f"{v:.10g}" for v in [*np.degrees(qi), *(1000 * p)]))
    (here / "puma560_measurements.csv").write_text("\n".join(rows) + "\n")
    lines = ["parameter,error"]
    for k, v in enumerate(e.ravel()):
        name = parameter_label(k)
        lines.append(
            f"{name},{1000 * v if name[0] in 'da' and not name.startswith('alpha') else np.degrees(v):.10g}"
        )
    (here / "puma560_true_errors.csv").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
