"""Observer metrics: how fast and how well gamma_hat tracks the true gamma after each change.

For each change time t_c of a channel's gamma (a fault onset, the start or end of the arm
term) and the window up to the next change: the tracking time is the time from t_c until
``|gamma_hat - gamma|`` stays within ``band`` to the window's end, the error after it is
the largest ``|gamma_hat - gamma|`` from then to the window's end, and the settled error is
the largest one over the window's last ``SETTLED_WINDOW_S``.
"""

from __future__ import annotations

import numpy as np

from aero_pin.metrics.tracking import time_to_stay_within

TRACKING_BAND = 0.05
"""Band for "tracking" the true gamma [m/s^2 | rad/s^2] (the paper's faults are O(1))."""

SETTLED_WINDOW_S = 1.0
"""Length of the end of each window over which the settled error is taken [s]."""


def estimation_metrics(
    t: np.ndarray,
    gamma_hat: np.ndarray,
    gamma_true: np.ndarray,
    change_times: tuple[float, ...],
    band: float = TRACKING_BAND,
) -> dict:
    """Tracking time and error after each change, plus whole-run error figures.

    Args:
        t: sample times (n,) [s].
        gamma_hat, gamma_true: one channel (n,).
        change_times: when this channel's gamma changes abruptly [s].
        band: tracking band.
    """
    err = gamma_hat - gamma_true
    settled = t >= t[0] + 1.0
    out = {
        "band": band,
        "max_abs_error": float(np.max(np.abs(err))),
        "rms_error_after_1s": float(np.sqrt(np.mean(err[settled] ** 2))) if settled.any() else None,
        "changes": [],
    }
    edges = sorted(c for c in change_times if t[0] <= c < t[-1]) + [float(t[-1]) + 1e-9]
    for start, end in zip(edges[:-1], edges[1:], strict=True):
        window = (t >= start) & (t < end)
        tw, ew = t[window], err[window]
        when = time_to_stay_within(tw, ew, band) if tw.size else None
        after = None if when is None else float(np.max(np.abs(ew[tw >= when])))
        tail = tw >= tw[-1] - SETTLED_WINDOW_S if tw.size else tw
        out["changes"].append(
            {
                "at_s": float(start),
                "settled_error": float(np.max(np.abs(ew[tail]))) if tw.size else None,
                "peak_error": float(np.max(np.abs(ew))) if tw.size else None,
                "tracking_time_s": None if when is None else when - start,
                "error_after_tracking": after,
            }
        )
    return out


def rms_error_after(
    t: np.ndarray, gamma_hat: np.ndarray, gamma_true: np.ndarray, from_s: float
) -> float | None:
    """RMS of ``gamma_hat - gamma_true`` from ``from_s`` [s] on (same unit as gamma:
    [m/s^2 | rad/s^2]); None when no sample lies there.

    Args:
        t: sample times (n,) [s].
        gamma_hat, gamma_true: one channel (n,).
        from_s: the start of the window [s] (a fault onset).
    """
    late = t >= from_s
    if not late.any():
        return None
    return float(np.sqrt(np.mean((gamma_hat[late] - gamma_true[late]) ** 2)))
