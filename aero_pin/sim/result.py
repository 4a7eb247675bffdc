"""The typed result of a simulation, saved as ``.npz`` with its metadata inside.

Arrays have shape ``(n_samples, N, 6)`` (time, batch member, channel) except ``t_s``.
A run that diverged is kept up to its last finite sample with ``complete = False`` and the
reason in ``status``. The result carries its :class:`~aero_pin.sim.spec.RunSpec` (as TOML
text inside the file): what ran, every value, so a replay or a report never looks anything
up by name. Files of the older format (no run spec) are refused with a clear message.
"""

from __future__ import annotations

import json
import warnings
import zipfile
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from aero_pin import __version__
from aero_pin.exceptions import (
    AeroPinWarning,
    ConfigError,
    DimensionError,
    LimitExceeded,
    ModelFileNotFoundError,
    ResultFileError,
)
from aero_pin.io import atomic_write, load_json
from aero_pin.limits import require_npz_size
from aero_pin.sim.spec import RunSpec

RESULT_FORMAT = "aero_pin.result/2"
OLD_FORMATS = ("aero_pin.result/1",)
"""Formats of earlier versions, refused with a message saying why."""
ARRAY_FIELDS = ("t_s", "x", "v", "u", "s", "gamma_hat", "gamma_true")


def _warn_other_version(path: Path, metadata: dict) -> None:
    """An AeroPinWarning when the result was written by another aero_pin version."""
    versions = metadata.get("versions")
    written = versions.get("aero_pin") if isinstance(versions, dict) else None
    if written is not None and str(written) != __version__:
        warnings.warn(
            AeroPinWarning(
                f"{path} was written by aero_pin {written}; this is aero_pin {__version__}: "
                "it loads, but its numbers may differ from a rerun with this version"
            ),
            stacklevel=3,
        )


@dataclass(frozen=True, eq=False)
class SimResult:
    """Logged signals of one (batched) closed-loop run.

    Attributes:
        t_s: sample times (n,) [s].
        x: channel positions (n, N, 6) [m | rad].
        v: channel rates (n, N, 6) [m/s | rad/s].
        u: applied virtual inputs (n, N, 6) [N | N m] (before any fault).
        s: sliding variables (n, N, 6).
        gamma_hat: the observer's estimate of gamma (n, N, 6) [m/s^2 | rad/s^2].
        gamma_true: the plant's true gamma (n, N, 6) [m/s^2 | rad/s^2].
        target: set-points x_d (N, 6) [m | rad].
        complete: False when the run stopped early (diverged).
        status: "ok" or why it stopped.
        metadata: scenario, plant, controller, observer, seeds, dt, versions.
        extra: plant-specific logs (rotor thrusts, arm wrench), same leading axes.
        spec: the run spec (None only for results assembled by hand).

    Raises:
        DimensionError: arrays whose shapes do not fit together.
    """

    t_s: np.ndarray
    x: np.ndarray
    v: np.ndarray
    u: np.ndarray
    s: np.ndarray
    gamma_hat: np.ndarray
    gamma_true: np.ndarray
    target: np.ndarray
    complete: bool = True
    status: str = "ok"
    metadata: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)
    spec: RunSpec | None = None

    def __post_init__(self) -> None:
        t = np.asarray(self.t_s)
        if t.ndim != 1:
            raise DimensionError(f"SimResult.t_s has shape {t.shape}; need (n,)")
        n = t.shape[0]
        target = np.asarray(self.target)
        if target.ndim != 2 or target.shape[1] != 6:
            raise DimensionError(f"SimResult.target has shape {target.shape}; need (N, 6)")
        shape = (n, target.shape[0], 6)
        for name in ARRAY_FIELDS[1:]:
            if np.shape(getattr(self, name)) != shape:
                raise DimensionError(
                    f"SimResult.{name} has shape {np.shape(getattr(self, name))}; need {shape} "
                    "(samples, batch members, channels)"
                )
        for name, value in self.extra.items():
            if np.shape(value)[:2] != shape[:2]:
                raise DimensionError(
                    f"SimResult.extra[{name!r}] has shape {np.shape(value)}; need "
                    f"{shape[:2]} + (...)"
                )
        if self.spec is not None and len(self.spec.seeds) != shape[1]:
            raise DimensionError(
                f"SimResult has {shape[1]} batch members but its run spec has "
                f"{len(self.spec.seeds)} seeds"
            )

    def __repr__(self) -> str:
        """One line: what ran, how many samples over how long, and whether it completed (the
        arrays are attributes; ``spec.to_toml()`` gives every value of the run)."""
        what = "assembled by hand" if self.spec is None else self.spec.title
        span = f"{self.t_s[-1]:g} s" if len(self.t_s) else "no samples"
        ended = "complete" if self.complete else f"incomplete: {self.status}"
        members = "" if self.n_batch == 1 else f", {self.n_batch} batch members"
        return f"SimResult({what}; {len(self.t_s)} samples to {span}{members}; {ended})"

    def plot(self, channels: tuple[str, ...] = ("x", "y", "z", "theta"), member: int = 0):
        """Channel positions against time, one panel per channel, the set-point dotted.

        Args:
            channels: names from ``x y z phi theta psi``.
            member: the batch member drawn.

        Returns:
            The matplotlib ``Figure`` (matplotlib is imported here, on first use).

        Raises:
            UnknownNameError: a channel name not in ``x y z phi theta psi``.
        """
        from aero_pin.sim.result_views import plot_result

        return plot_result(self, channels, member)

    def to_dataframe(self, member: int = 0):
        """The logged signals of one batch member as a pandas ``DataFrame`` indexed by
        ``t_s`` [s]: columns ``x_<channel>``, ``v_<channel>``, ``u_<channel>``, ``s_<channel>``,
        ``gamma_hat_<channel>``, ``gamma_true_<channel>`` and the ``extra`` signals
        (``<name>_<k>`` per component), in the units of the attributes.

        Raises:
            MissingDependencyError: pandas is not installed (``pip install pandas``).
        """
        from aero_pin.sim.result_views import result_dataframe

        return result_dataframe(self, member)

    def require_spec(self) -> RunSpec:
        """The run spec; ResultFileError when the result was assembled without one."""
        if self.spec is None:
            raise ResultFileError(
                "this result carries no run spec (assembled by hand): it cannot be replayed, "
                "scored or reported; run it through aero_pin.sim.run"
            )
        return self.spec

    @property
    def n_batch(self) -> int:
        """N, the number of batch members."""
        return self.x.shape[1]

    def member(self, i: int) -> SimResult:
        """Batch member ``i`` as a result of its own (N = 1)."""
        sl = slice(i, i + 1)
        arrays = {name: getattr(self, name)[:, sl] for name in ARRAY_FIELDS if name != "t_s"}
        return SimResult(
            t_s=self.t_s,
            target=self.target[sl],
            complete=self.complete,
            status=self.status,
            metadata=dict(self.metadata),
            extra={k: v[:, sl] for k, v in self.extra.items()},
            spec=None if self.spec is None else self.spec.replace(seeds=(self.spec.seeds[i],)),
            **arrays,
        )

    def save(self, path: str | Path) -> Path:
        """Write the result to ``path`` (.npz) atomically."""
        payload = {name: getattr(self, name) for name in ARRAY_FIELDS}
        payload["target"] = self.target
        payload.update({f"extra__{k}": v for k, v in self.extra.items()})
        header = {
            "format": RESULT_FORMAT,
            "complete": self.complete,
            "status": self.status,
            "metadata": self.metadata,
        }
        payload["header_json"] = np.array(json.dumps(header))
        if self.spec is not None:
            payload["spec_toml"] = np.array(self.spec.to_toml())

        def write(tmp: Path) -> None:
            with tmp.open("wb") as fh:
                np.savez_compressed(fh, **payload)

        return atomic_write(path, write)

    @classmethod
    def load(cls, path: str | Path) -> SimResult:
        """Read a result written by :meth:`save`.

        Raises:
            ModelFileNotFoundError: no such file.
            ResultFileError: not an aero_pin result, or corrupt, or a folder.

        Warns:
            AeroPinWarning: the result was written by another aero_pin version (both named).
        """
        path = Path(path)
        if not path.is_file():
            if path.is_dir():
                raise ResultFileError(f"{path} is a folder; give a result file (.npz)")
            raise ModelFileNotFoundError(f"result file not found: {path}")
        try:
            with np.load(path, allow_pickle=False) as npz:
                require_npz_size(npz, path)  # before any array is read
                header = load_json(str(npz["header_json"]), str(path), "result header")
                if not isinstance(header, dict):
                    raise ValueError("its header is not a table")
                fmt = header.get("format")
                if fmt in OLD_FORMATS:
                    raise ResultFileError(
                        f"{path}: format {fmt!r} was written by an earlier aero_pin and carries "
                        "no run spec; rerun the simulation with this version"
                    )
                if fmt != RESULT_FORMAT:
                    raise ResultFileError(
                        f"{path}: format {fmt!r}; this version reads {RESULT_FORMAT!r}"
                    )
                arrays = {name: npz[name] for name in ARRAY_FIELDS}
                target = npz["target"]
                extra = {k[len("extra__") :]: npz[k] for k in npz.files if k.startswith("extra__")}
                spec_text = str(npz["spec_toml"]) if "spec_toml" in npz.files else None
                metadata = header["metadata"]
                if not isinstance(metadata, dict):
                    raise ValueError("its metadata is not a table")
        except (OSError, KeyError, ValueError, zipfile.BadZipFile, json.JSONDecodeError) as exc:
            if isinstance(exc, ResultFileError | LimitExceeded):
                raise
            raise ResultFileError(f"{path} is not a readable aero_pin result: {exc}") from None
        _warn_other_version(path, metadata)
        try:
            spec = None if spec_text is None else RunSpec.from_toml(spec_text, f"{path} run spec")
            return cls(
                target=target,
                complete=bool(header["complete"]),
                status=str(header["status"]),
                metadata=metadata,
                extra=extra,
                spec=spec,
                **arrays,
            )
        except (ConfigError, DimensionError, KeyError) as exc:
            raise ResultFileError(f"{path}: {exc}") from None

    def equals(self, other: SimResult) -> bool:
        """Bit-identical arrays and the same completion status."""
        return self.complete == other.complete and all(
            np.array_equal(getattr(self, f.name), getattr(other, f.name))
            for f in fields(self)
            if f.name in ARRAY_FIELDS or f.name == "target"
        )
