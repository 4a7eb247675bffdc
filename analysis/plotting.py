"""Shared matplotlib set-up: headless backend, atomic PNG output."""

from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from aero_pin.io import atomic_write  # noqa: E402

CHANNEL_UNITS = {"x": "m", "y": "m", "z": "m", "phi": "rad", "theta": "rad", "psi": "rad"}
CHANNEL_NAMES = {"x": "x", "y": "y", "z": "z", "phi": "roll", "theta": "pitch", "psi": "yaw"}


def channel_axis_label(channel: str, what: str = "") -> str:
    """``"pitch [rad]"`` (or ``"pitch error [rad]"`` with ``what="error"``)."""
    name = CHANNEL_NAMES[channel] + (f" {what}" if what else "")
    return f"{name} [{CHANNEL_UNITS[channel]}]"


def _wrap_to(text, width_px: float, renderer) -> bool:
    """Wrap a matplotlib Text onto more lines until it is at most ``width_px`` wide."""
    extent = text.get_window_extent(renderer).width
    if not text.get_text() or extent <= width_px:
        return False
    words = text.get_text().replace("\n", " ")
    chars = max(12, int(len(words) * width_px / extent * 0.95))
    text.set_text(textwrap.fill(words, chars))
    return True


def fit_titles(fig) -> None:
    """Wrap the figure's title onto more lines when it is wider than the figure, and move it
    to sit just above the top edge (the save crops to what is drawn, so it grows the page
    upwards instead of covering the top panels)."""
    title = fig._suptitle  # matplotlib keeps the suptitle here; it has no public getter
    if title is not None and _wrap_to(title, 0.96 * fig.bbox.width, fig.canvas.get_renderer()):
        title.set_y(1.0)
        title.set_verticalalignment("bottom")


def save_figure(fig, path: str | Path, dpi: int = 110) -> Path:
    """Save ``fig`` as PNG atomically and close it (titles wrapped to fit: :func:`fit_titles`;
    the page cropped to what is drawn, so that nothing is cut at the edges)."""
    try:
        fit_titles(fig)
        return atomic_write(
            path,
            lambda tmp: fig.savefig(
                tmp, format="png", dpi=dpi, bbox_inches="tight", pad_inches=0.1
            ),
        )
    finally:
        plt.close(fig)


__all__ = ["CHANNEL_NAMES", "CHANNEL_UNITS", "channel_axis_label", "plt", "save_figure"]
