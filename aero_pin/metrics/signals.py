"""Metrics of sampled signals: reaching time of a sliding variable, chattering of an input.

Chattering is the RMS of the input's high-frequency part: the sampled input through a
4th-order Butterworth high-pass at ``CHATTER_CUTOFF_HZ`` (zero-phase), from
``CHATTER_SKIP_S`` on, so the initial transient's smooth part does not count. Unlike total
variation, it does not grow with the sample rate (docs/design.md 4.4).
"""

from __future__ import annotations

import numpy as np

CHATTER_CUTOFF_HZ = 20.0
"""High-pass cutoff separating chattering from the commanded motion [Hz]."""

CHATTER_SKIP_S = 0.5
"""Start of the chattering window [s]."""


REACHED_FRACTION = 1e-3
"""s counts as on the surface once ``|s| <= REACHED_FRACTION |s0|``."""


def reaching_time(t: np.ndarray, s: np.ndarray) -> float | None:
    """First time the sampled sliding variable reaches the surface [s].

    Sampled-data control with a held input need not take s exactly through zero (it can
    settle in a thin layer), so the surface is reached at the first sample where s changes
    sign (interpolated linearly between the two samples) or ``|s| <= REACHED_FRACTION |s0|``.

    Args:
        t: sample times (n,) [s]; s: sliding variable (n,).

    Returns:
        ``t[0]`` when s starts at 0, None if it never reaches the surface.
    """
    if s[0] == 0.0:
        return float(t[0])
    reached = (np.sign(s) != np.sign(s[0])) | (np.abs(s) <= REACHED_FRACTION * abs(s[0]))
    hits = np.flatnonzero(reached)
    if hits.size == 0:
        return None
    j = hits[0]
    s_before, s_after = s[j - 1], s[j]
    if np.sign(s_after) == np.sign(s_before):
        return float(t[j])
    frac = s_before / (s_before - s_after)
    return float(t[j - 1] + frac * (t[j] - t[j - 1]))


def chattering_rms(
    t: np.ndarray, u: np.ndarray, cutoff_hz: float = CHATTER_CUTOFF_HZ
) -> float | None:
    """High-frequency RMS of a sampled input (n,) [same unit as u]; None when the run is too
    short for the filter or ends before ``CHATTER_SKIP_S``."""
    from scipy.signal import butter, sosfiltfilt  # here: it takes ~0.4 s to import

    if t.size <= 15 or t[-1] < t[0] + CHATTER_SKIP_S:
        return None
    dt = float(t[1] - t[0])
    nyquist = 0.5 / dt
    if cutoff_hz >= nyquist:
        return 0.0
    sos = butter(4, cutoff_hz / nyquist, btype="highpass", output="sos")
    high = sosfiltfilt(sos, u)
    window = t >= t[0] + CHATTER_SKIP_S
    return float(np.sqrt(np.mean(np.square(high[window]))))


OSCILLATION_WINDOW_S = 4.0
"""Length of the end of a run in which oscillation is measured [s]."""

GROWTH_RATIO = 1.5
"""The envelope counts as growing when the second half's amplitude exceeds the first's by
this factor."""


def oscillation(t: np.ndarray, err: np.ndarray, window_s: float = OSCILLATION_WINDOW_S) -> dict:
    """How the error oscillates over the last ``window_s`` of the run.

    Returns ``amplitude`` (half the peak-to-peak of the error, same unit), ``frequency_hz``
    (the largest peak of the spectrum of the detrended error, None when the window holds
    fewer than 16 samples), ``growing`` (the second half's peak-to-peak over the first's
    exceeds ``GROWTH_RATIO``) and ``window_s`` (the window used).
    """
    window = t >= t[-1] - window_s
    tw, ew = t[window], err[window]
    out = {
        "window_s": float(tw[-1] - tw[0]) if tw.size else 0.0,
        "amplitude": float(0.5 * np.ptp(ew)) if ew.size else None,
        "frequency_hz": None,
        "growing": False,
    }
    if tw.size < 16 or not np.all(np.isfinite(ew)):
        return out
    detrended = ew - np.polyval(np.polyfit(tw - tw[0], ew, 1), tw - tw[0])
    spectrum = np.abs(np.fft.rfft(detrended))
    freqs = np.fft.rfftfreq(tw.size, float(tw[1] - tw[0]))
    out["frequency_hz"] = float(freqs[1 + int(np.argmax(spectrum[1:]))])
    half = tw.size // 2
    first, second = np.ptp(ew[:half]), np.ptp(ew[half:])
    out["growing"] = bool(second > GROWTH_RATIO * max(first, 1e-300))
    return out
