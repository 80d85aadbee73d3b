"""What users do with the propagated distributions .

- :mod:`.pointwise`: the distribution's figures at many configurations: workspace maps, trajectories;
- :mod:`.sensitivity`: each parameter's share of each component's variance and tail quantile;
- :mod:`.compensation`: the mean error of each sub-workvolume, and the accuracy after removing it;
- :mod:`.tolerance`: the cheapest tolerances that meet an accuracy requirement;
- :mod:`.iso9283`: predicted pose accuracy and repeatability at the ISO 9283 test-cube poses;
- :mod:`.calibration`: identifying geometric errors from measurements, and what remains;
- :mod:`.fitting`: a beta per sub-workvolume fitted to measured joint errors (thesis 3.3).
"""

from robacc.analysis.calibration import Calibration, calibrate
from robacc.analysis.compensation import Compensation, compensate
from robacc.analysis.fitting import RegionFit, fit_by_region
from robacc.analysis.iso9283 import iso9283
from robacc.analysis.sensitivity import Sensitivity, sensitivity
from robacc.analysis.tolerance import Allocation, allocate

__all__ = [
    "Allocation",
    "Calibration",
    "Compensation",
    "RegionFit",
    "Sensitivity",
    "allocate",
    "calibrate",
    "compensate",
    "fit_by_region",
    "iso9283",
    "sensitivity",
]
