"""The exception tree of :mod:`robots`: each error names the input that was wrong and the fix."""

from __future__ import annotations

from collections.abc import Iterable
from difflib import get_close_matches

__all__ = [
    "MeshNotFoundError",
    "NoMovableJointError",
    "NotUrdfError",
    "NotXmlError",
    "RobotError",
    "UnknownFrameError",
    "UnknownJointError",
    "UnknownRobotError",
    "UrdfNotFoundError",
]


def closest(name: str, candidates: Iterable[str], n: int = 5) -> list[str]:
    """The ``n`` candidates closest to ``name`` (difflib), for "did you mean" messages."""
    candidates = list(candidates)
    found = get_close_matches(name, candidates, n=n, cutoff=0.4)
    return found or candidates[:n]


class RobotError(Exception):
    """Base of every error raised by :mod:`robots`."""


class UrdfNotFoundError(RobotError, FileNotFoundError):
    """The URDF path (or built-in robot name) does not point to a file."""

    def __init__(self, path: str, builtin_names: Iterable[str] = ()):
        self.path = path
        names = ", ".join(sorted(builtin_names))
        hint = f" Built-in robots: {names}." if names else ""
        super().__init__(
            f"URDF not found: {path!r} is neither an existing file nor a built-in robot name."
            f" Give the path of a .urdf file, or one of the built-in names.{hint}"
        )


class UnknownRobotError(RobotError, KeyError):
    """A name that looks like a built-in robot name but is none."""

    def __init__(self, name: str, builtin_names: Iterable[str]):
        self.name = name
        self.suggestions = closest(name, builtin_names)
        super().__init__(
            f"Unknown built-in robot {name!r}. Closest names: {', '.join(self.suggestions)}."
            " Run `irmt robots` for the list, or pass the path of a URDF file."
        )

    def __str__(self) -> str:  # KeyError would quote the message
        return self.args[0]


class NotXmlError(RobotError):
    """The file exists but is not well-formed XML."""

    def __init__(self, path: str, line: int | None, column: int | None, reason: str):
        self.path, self.line, self.column = path, line, column
        where = f" at line {line}, column {column}" if line is not None else ""
        super().__init__(
            f"{path} is not well-formed XML{where}: {reason}. Fix the XML there (a URDF is an XML"
            " file whose root element is <robot>)."
        )


class NotUrdfError(RobotError):
    """Well-formed XML that is not a URDF (root is not <robot>, or required parts are missing)."""

    def __init__(self, path: str, reason: str):
        self.path = path
        super().__init__(f"{path} is XML but not a URDF: {reason}.")


class MeshNotFoundError(RobotError, FileNotFoundError):
    """A mesh referenced by the URDF could not be resolved in any searched folder."""

    def __init__(self, path: str, mesh: str, searched: Iterable[str], kind: str = "collision"):
        self.path, self.mesh, self.searched, self.kind = path, mesh, list(searched), kind
        folders = "\n  ".join(self.searched) or "(no folder)"
        super().__init__(
            f"{kind} mesh {mesh!r} of {path} was not found. Searched:\n  {folders}\n"
            "Pass the folder that holds the package with package_dirs=[...] (CLI:"
            " --package-dir), or pass geometry='none' to load kinematics only."
        )


class NoMovableJointError(RobotError):
    """The URDF has no revolute, continuous or prismatic joint to move."""

    def __init__(self, path: str):
        self.path = path
        super().__init__(
            f"{path} has no movable joint (revolute, continuous or prismatic): nothing to plan."
            " Check that the joints are not all 'fixed'."
        )


class UnknownFrameError(RobotError, KeyError):
    """A frame name (e.g. ``tool_frame``) that the model does not have."""

    def __init__(self, name: str, frames: Iterable[str], what: str = "tool_frame"):
        self.name = name
        self.suggestions = closest(name, frames)
        super().__init__(
            f"{what} {name!r} does not exist in the URDF. Closest frames:"
            f" {', '.join(self.suggestions)}. `irmt robots inspect` lists them all."
        )

    def __str__(self) -> str:
        return self.args[0]


class UnknownJointError(RobotError, KeyError):
    """A joint name (e.g. in ``arm_joints``) that the model does not have."""

    def __init__(self, name: str, joints: Iterable[str]):
        self.name = name
        self.suggestions = closest(name, joints)
        super().__init__(
            f"arm_joints names {name!r}, which is not a joint of the URDF. Closest joints:"
            f" {', '.join(self.suggestions)}."
        )

    def __str__(self) -> str:
        return self.args[0]
