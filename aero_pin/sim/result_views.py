"""Views of a :class:`~aero_pin.sim.result.SimResult` for interactive use: a quick plot and a
pandas data frame. matplotlib and pandas are imported on first use, so that loading a result
needs neither."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from aero_pin.exceptions import UnknownNameError
from aero_pin.params import CHANNELS

if TYPE_CHECKING:
    from aero_pin.sim.result import SimResult

UNITS = {"x": "m", "y": "m", "z": "m", "phi": "rad", "theta": "rad", "psi": "rad"}
SIGNALS = ("x", "v", "u", "s", "gamma_hat", "gamma_true")
"""The (n, N, 6) arrays of a result, in the order of the data frame's columns."""


def _channel_indices(channels: tuple[str, ...]) -> list[int]:
    unknown = [c for c in channels if c not in CHANNELS]
    if unknown or not channels:
        raise UnknownNameError(
            f"channels {list(channels)!r}: valid channels are {', '.join(CHANNELS)}"
        )
    return [CHANNELS.index(c) for c in channels]


def plot_result(result: SimResult, channels: tuple[str, ...], member: int) -> Any:
    """:meth:`SimResult.plot`: one panel per channel, positions against time [s], the
    set-point dotted, the title the run's; a run that stopped early says so in the title."""
    import matplotlib.pyplot as plt

    indices = _channel_indices(tuple(channels))
    fig, axes = plt.subplots(len(indices), 1, figsize=(8, 1.9 * len(indices) + 0.8), sharex=True)
    axes = [axes] if len(indices) == 1 else list(axes)
    for ax, i in zip(axes, indices, strict=True):
        ax.plot(result.t_s, result.x[:, member, i], lw=1.0)
        ax.axhline(result.target[member, i], color="k", ls=":", lw=0.8)
        ax.set_ylabel(f"{CHANNELS[i]} [{UNITS[CHANNELS[i]]}]")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    title = "result assembled by hand" if result.spec is None else result.spec.title
    if not result.complete:
        title += f"\nstopped at {result.t_s[-1]:.3g} s: {result.status}"
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def result_dataframe(result: SimResult, member: int) -> Any:
    """:meth:`SimResult.to_dataframe`: one row per sample, indexed by ``t_s``."""
    try:
        import pandas as pd
    except ModuleNotFoundError:
        raise ModuleNotFoundError(
            "SimResult.to_dataframe needs pandas, which is not installed: pip install pandas"
        ) from None
    columns: dict[str, Any] = {}
    for name in SIGNALS:
        values = getattr(result, name)[:, member]
        for i, channel in enumerate(CHANNELS):
            columns[f"{name}_{channel}"] = values[:, i]
    for name, values in result.extra.items():
        flat = values[:, member].reshape(len(result.t_s), -1)
        for k in range(flat.shape[1]):
            columns[f"{name}_{k}"] = flat[:, k]
    return pd.DataFrame(columns, index=pd.Index(result.t_s, name="t_s"))
