"""What users do with the propagated distributions (issue: analyses).

- :mod:`.pointwise`: the distribution's figures at many configurations: workspace maps, trajectories;
- :mod:`.sensitivity`: each parameter's share of each component's variance and tail quantile;
- :mod:`.compensation`: the mean error of each sub-workvolume, and the accuracy after removing it;
- :mod:`.tolerance`: the cheapest tolerances that meet an accuracy requirement;
- :mod:`.iso9283`: predicted pose accuracy and repeatability at the ISO 9283 test-cube poses;
- :mod:`.calibration`: identifying geometric errors from measurements, and what remains.
"""
