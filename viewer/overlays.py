"""How the physics is drawn: the style, the colours and the arrow geometry and maths.

Arrows are unit-length meshes along their node's +y axis (meshcat's cylinder axis), drawn
with length ``L`` by scaling the node by ``[1, L, 1]``:

- rotor thrust: ``L = thrust_scale_m_per_n * T`` along the rotor's thrust axis, green while
  the rotor is healthy and in the fault colour (magenta) once its effectiveness drops below
  ``fault_below``; a hub marker in the same colour stays visible when the thrust is zero;
- arm reaction: the force ``L = force_scale_m_per_n |f|`` and the moment
  ``L = moment_scale_m_per_n_m |tau|`` (right-hand rule) at the airframe CoM.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import meshcat.geometry as mg
import numpy as np

from aero_pin.exceptions import ConfigError

HEALTHY_RGB = (0.15, 0.85, 0.25)
"""Thrust arrows of healthy rotors (green)."""
FAULT_RGB = (1.0, 0.0, 1.0)
"""Thrust arrows and hubs of rotors with effectiveness < ``fault_below`` (magenta: no other
part of the scene has this hue)."""
ARM_FORCE_RGB = (1.0, 0.9, 0.0)
WIND_RGB = (0.35, 0.75, 1.0)
ARM_MOMENT_RGB = (0.0, 0.95, 0.95)
TARGET_RGB = (1.0, 0.15, 0.15)
TRAIL_RGB = (1.0, 1.0, 1.0)
GHOST_RGB = (0.92, 0.92, 0.92)
GHOST_TRAIL_RGB = (0.6, 0.6, 0.6)

SHAFT_FRACTION = 0.8
"""Share of an arrow's length taken by its shaft (the rest is the cone head)."""


@dataclass(frozen=True)
class ViewStyle:
    """How a replay looks and plays.

    Attributes:
        fps: animation keyframes per second [1/s]; playback is real time at any fps.
        thrust_scale_m_per_n: thrust arrow length per newton [m/N].
        force_scale_m_per_n: arm force arrow length per newton [m/N].
        moment_scale_m_per_n_m: arm moment arrow length per newton metre [m/(N m)].
        fault_below: rotors with effectiveness below this are drawn in the fault colour,
            0 < fault_below <= 1.
        ghost_opacity: opacity of the compare ghost, 0 < ghost_opacity < 1.
        arrow_radius_m: shaft radius of every arrow [m].
        wind_scale_m_per_m_s: wind arrow length per metre per second [m/(m/s)].
    """

    fps: float = 30.0
    thrust_scale_m_per_n: float = 0.03
    force_scale_m_per_n: float = 0.05
    moment_scale_m_per_n_m: float = 1.0
    fault_below: float = 0.999
    ghost_opacity: float = 0.35
    arrow_radius_m: float = 0.012
    wind_scale_m_per_m_s: float = 0.1

    def __post_init__(self) -> None:
        for name in (
            "fps",
            "thrust_scale_m_per_n",
            "force_scale_m_per_n",
            "moment_scale_m_per_n_m",
            "arrow_radius_m",
            "wind_scale_m_per_m_s",
        ):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ConfigError(f"ViewStyle.{name} = {value!r} is not allowed: it must be > 0")
        if not 0 < self.fault_below <= 1:
            raise ConfigError(
                f"ViewStyle.fault_below = {self.fault_below!r}: need 0 < fault_below <= 1"
            )
        if not 0 < self.ghost_opacity < 1:
            raise ConfigError(
                f"ViewStyle.ghost_opacity = {self.ghost_opacity!r}: need 0 < ghost_opacity < 1"
            )


def rotor_faulted(effectiveness: np.ndarray, style: ViewStyle) -> np.ndarray:
    """Which rotors are drawn as faulted: ``rho < fault_below`` (same shape, bool)."""
    return np.asarray(effectiveness) < style.fault_below


def rotor_colours(effectiveness: np.ndarray, style: ViewStyle) -> np.ndarray:
    """RGB in [0, 1] of each rotor's arrow, shape ``effectiveness.shape + (3,)``."""
    faulted = rotor_faulted(effectiveness, style)[..., None]
    return np.where(faulted, np.array(FAULT_RGB), np.array(HEALTHY_RGB))


def arrow_lengths_m(magnitudes: np.ndarray, scale: float) -> np.ndarray:
    """Arrow lengths [m] for signed magnitudes: ``L = scale * m`` (negative points back)."""
    return scale * np.asarray(magnitudes, dtype=float)


def quaternion_xyzw_from_y_to(vectors: np.ndarray) -> np.ndarray:
    """Unit quaternions (n, 4) of the shortest rotations taking +y onto each vector (n, 3).

    ``q = normalise([y x v_hat, 1 + y . v_hat])``; a zero vector gives the identity and a
    vector along -y the half turn about x.
    """
    v = np.asarray(vectors, dtype=float)
    norm = np.linalg.norm(v, axis=1, keepdims=True)
    unit = np.where(norm > 1e-12, v / np.where(norm > 1e-12, norm, 1.0), [[0.0, 1.0, 0.0]])
    y = np.array([0.0, 1.0, 0.0])
    q = np.column_stack([np.cross(y, unit), 1.0 + unit @ y])
    flipped = q[:, 3] < 1e-9
    q[flipped] = [1.0, 0.0, 0.0, 0.0]
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def rgb_int(rgb: tuple[float, float, float]) -> int:
    """``0xRRGGBB`` of an RGB triple in [0, 1]."""
    r, g, b = (round(255 * c) for c in rgb)
    return (r << 16) | (g << 8) | b


def material(rgb: tuple[float, float, float], opacity: float = 1.0) -> mg.MeshLambertMaterial:
    """A matte material of colour ``rgb`` (translucent when opacity < 1)."""
    if opacity < 1.0:
        return mg.MeshLambertMaterial(color=rgb_int(rgb), transparent=True, opacity=opacity)
    return mg.MeshLambertMaterial(color=rgb_int(rgb))


def draw_unit_arrow(vis, rgb: tuple[float, float, float], radius_m: float) -> None:
    """A unit arrow along +y at ``vis``: shaft ``vis/shaft`` and cone head ``vis/head``."""
    head = 1.0 - SHAFT_FRACTION
    shaft_tf = np.eye(4)
    shaft_tf[1, 3] = 0.5 * SHAFT_FRACTION
    head_tf = np.eye(4)
    head_tf[1, 3] = SHAFT_FRACTION + 0.5 * head
    vis["shaft"].set_object(mg.Cylinder(SHAFT_FRACTION, radius_m), material(rgb))
    vis["shaft"].set_transform(shaft_tf)
    cone = mg.Cylinder(head, radiusTop=0.0, radiusBottom=2.5 * radius_m)
    vis["head"].set_object(cone, material(rgb))
    vis["head"].set_transform(head_tf)
