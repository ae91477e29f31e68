"""The bodies of the ``irmt`` commands, one module per topic of :mod:`irmt.cli`.

Each is imported when one of its commands runs (:func:`irmt.cli._lazy.runs`), never for
``--help``; each imports what its commands need at its top, except the heavy optional parts
(torch, meshcat, MuJoCo), which load inside the command that uses them.
"""
