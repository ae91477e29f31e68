"""irmt: the applications on top of the libraries ``robots``, ``predictor`` and ``retarget``.

``irmt.cli`` (the ``irmt`` command), ``irmt.viz`` (Meshcat scenes, pages, plots), ``irmt.sim``
(MuJoCo physics and the task judge, the ``sim`` extra) and ``irmt.reach`` (reachability studies,
local pool or Ray). Applications import the libraries, never the reverse.
"""
