"""Studies that fly a case many times: an optimization and a sweep, each composing a study.

- :mod:`~cdadt.adapter.drivers.optimize`: a case's ``[optimize]`` section, flown by
  :mod:`~cdadt.adapter.drivers.backoff`'s SciPy driver.
- :mod:`~cdadt.adapter.drivers.sweep`: a case's ``[sweep]`` section, through OpenMDAO's DOE driver.
"""
