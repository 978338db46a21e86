"""Calibration stages: feet boundaries (GA, ``feet``), case-2 output weights (CMA-ES,
``weights``), the shared ask/tell loop with checkpoints (``optimize``) and population evaluation
serially, on local processes or on Dask (``parallel``).

Import what you need from the submodules, e.g. ``from gaitfd.calibrate.feet import
calibrate_feet``; this package itself imports nothing heavy.
"""
