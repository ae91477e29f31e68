"""The errors of :mod:`irmt.sim`: every one names the offending input and the fix."""

from __future__ import annotations

from retarget.errors import PlanningError

__all__ = ["MeshCompileError", "SimError", "SimInputError", "SimUnavailableError"]


class SimError(PlanningError):
    """Base of every error raised by :mod:`irmt.sim`."""


class SimUnavailableError(SimError):
    """MuJoCo (the ``sim`` extra) is not installed."""


class SimInputError(SimError):
    """A plan the simulator refuses: it failed, has no trajectory, or no object to act on."""


class MeshCompileError(SimError):
    """A robot mesh MuJoCo cannot compile, even after conversion; names the mesh and its link."""

    def __init__(self, message: str, mesh: str, link: str):
        self.mesh, self.link = mesh, link
        super().__init__(message)
