"""The package's own exceptions and warnings.

Every error a user can cause is one of these. Each also subclasses the builtin that fits,
so ``except ValueError`` keeps working for callers that do not know the package.
Messages name the bad value and what is allowed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the result imports this module
    from aero_pin.sim.result import SimResult


class AeroPinError(Exception):
    """Base class of every aero_pin error."""


class ConfigError(AeroPinError, ValueError):
    """A parameter, gain or configuration value is out of range or malformed."""


class InvalidGain(ConfigError):
    """A controller or observer gain breaks one of the paper's constraints."""


class ScenarioError(ConfigError):
    """A scenario file or scenario definition is malformed (unknown key, bad value)."""


class UnknownNameError(AeroPinError, KeyError):
    """A name (plant, controller, observer, scenario, joint, frame) is not known.

    ``KeyError`` quotes its message; ``__str__`` is overridden so the message reads plainly.
    """

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class RobotModelError(AeroPinError, ValueError):
    """A URDF or rotor sidecar is malformed or inconsistent with the other."""


class ModelFileNotFoundError(AeroPinError, FileNotFoundError):
    """A URDF, sidecar, scenario or result file does not exist."""


class DimensionError(AeroPinError, ValueError):
    """An array has the wrong shape for the call it was given to."""


class SimulationDiverged(AeroPinError, RuntimeError):
    """A simulation produced NaN or inf or left the flight envelope. ``partial`` holds what was
    computed, marked incomplete."""

    def __init__(self, message: str, partial: SimResult | None = None) -> None:
        super().__init__(message)
        self.partial = partial


class ResultFileError(AeroPinError, ValueError):
    """A saved result file is corrupt, or was made for a different robot."""


class AeroPinWarning(UserWarning):
    """Warnings the package itself emits (tests turn them into errors)."""


class VehicleMarginWarning(AeroPinWarning):
    """A controller keeps less phase margin on its vehicle than the cascade's rule asks for
    (:mod:`aero_pin.control.vehicle_model`)."""


class FileAccessError(AeroPinError, OSError):
    """A file or folder cannot be read or written: permission, I/O error, a full disk, a
    read-only file system, a name too long. ``errno`` and ``filename`` are set when known."""

    def __init__(self, message: str, errno: int | None = None, filename: str | None = None):
        super().__init__(message)
        self.errno = errno
        self.filename = filename

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class OutputFolderError(FileAccessError):
    """An output folder cannot be used: it is a file, it holds files aero-pin did not write,
    its name is empty or too long, or another aero-pin command is writing it."""


class OutputFolderBusy(OutputFolderError):
    """Another aero-pin command holds the lock of the same output folder."""


class InputTypeError(AeroPinError, TypeError):
    """An argument has the wrong type (a string where an array of numbers is needed, None
    where a robot is needed)."""


class NonFiniteError(AeroPinError, ValueError):
    """An input holds NaN or inf where finite numbers are needed."""


class QuaternionError(AeroPinError, ValueError):
    """A quaternion is not of unit norm (within the stated tolerance)."""


class NonPhysicalModelError(RobotModelError):
    """A robot model no rigid body can have: a mass not finite or negative, an airframe
    without mass, an inertia not finite or not positive semidefinite."""


class ImportRefused(ConfigError):
    """A data file (run spec, result) names code to import from a module the user has not
    allowed (``--allow-import MODULE``; ``allow_import=`` in Python). Nothing was imported."""


class LimitExceeded(ConfigError):
    """A size (points, batch, samples, frame rate, decompressed bytes, nesting depth) is over
    its stated limit; the message gives the limit and how to raise it, where it can be."""


class RunTooLarge(ConfigError):
    """A run whose logs would need more memory than the stated limit."""


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived; ``signum`` says which (exit status 128 + signum)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum
