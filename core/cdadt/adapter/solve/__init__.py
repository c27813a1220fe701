"""How a mission is solved: the study, its start strategies, the line search and the diagnosis.

- :mod:`~cdadt.adapter.solve.study`: :class:`~cdadt.adapter.solve.study.Study`, one case flown.
- :mod:`~cdadt.adapter.solve.result`: what a study returns, built from a solved problem.
- :mod:`~cdadt.adapter.solve.continuation`: the ordered ways a study starts the mission from
  something that converged.
- :mod:`~cdadt.adapter.solve.linesearch` and :mod:`~cdadt.adapter.solve.diagnosis`: the Newton
  line search, and why a solve failed.
"""
