"""The exceptions of tsmc. Each carries ``field``: the scenario key or the argument at
fault, as you wrote it (``"arm.m1"``, ``"controller.k[1]"``, ``"q[0]"``, ``"dt"``), or
``None`` where no single field is at fault.

``ScenarioError`` and ``InputError`` are also ``ValueError``; ``LinkError`` and
``FirmwareError`` are ``RuntimeError``; ``OutputError`` is ``OSError``. A file that
does not exist or may not be read or written (a scenario, a study, a recording, an
output folder) raises ``TsmcFileNotFoundError`` (also ``FileNotFoundError``) or
``TsmcPermissionError`` (also ``PermissionError``), both ``OutputError``s, whatever
the file was for; a URDF has its own (``UrdfNotFoundError``, ``UrdfPermissionError``).
"""

from __future__ import annotations

from typing import Optional

__all__ = [
    "TsmcError",
    "ScenarioError",
    "InputError",
    "LinkError",
    "FirmwareError",
    "OutputError",
    "TsmcFileNotFoundError",
    "TsmcPermissionError",
    "RunFailed",
    "UrdfError",
    "UrdfNotFoundError",
    "UrdfPermissionError",
    "UrdfReadError",
]


class TsmcError(Exception):
    """Base of every tsmc error."""

    def __init__(self, message: str, field: Optional[str] = None) -> None:
        super().__init__(message)
        self.field = field


class ScenarioError(TsmcError, ValueError):
    """A scenario value, override or option refused: names the field, the value and the rule."""


class InputError(TsmcError, ValueError):
    """An argument of a call refused (a measurement that is not finite, a vector of the
    wrong length, a ``dt`` out of range). The controller's or plant's state is unchanged."""


class LinkError(TsmcError, RuntimeError):
    """The link to the controller could not be set up."""


class FirmwareError(TsmcError, RuntimeError):
    """The firmware could not be built, or QEMU could not be started."""


class OutputError(TsmcError, OSError):
    """An output could not be written or read."""


class TsmcFileNotFoundError(OutputError, FileNotFoundError):
    """A file or folder that does not exist (a scenario, a study file, a recording)."""


class TsmcPermissionError(OutputError, PermissionError):
    """A file or folder that may not be read or written."""


class UrdfError(TsmcError, ValueError):
    """A URDF refused: the message names the file, line and column, the element and the
    rule (``robots/x.urdf:12:5: <mass> of link "l1": value=-1 must be ≥ 0``); ``field``
    is the key (``"arm.joints[2]"``) where a selection, not the file, is at fault."""


class UrdfReadError(UrdfError, OSError):
    """A URDF file that could not be read."""


class UrdfNotFoundError(UrdfReadError, FileNotFoundError):
    """A URDF file that does not exist."""


class UrdfPermissionError(UrdfReadError, PermissionError):
    """A URDF file that may not be read."""


class RunFailed(TsmcError, RuntimeError):
    """A run that did not end ``ok`` (raised by :meth:`tsmc.Result.raise_for_status`).
    ``status`` is the run's status (``"diverged"``, ``"controller_refused"``, ...)."""

    def __init__(self, message: str, status: str) -> None:
        super().__init__(message, None)
        self.status = status
