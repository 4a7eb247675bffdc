"""Plants behind one interface, in rising fidelity: ``paper`` (the paper's lumped model),
``rigid-lumped``, ``rigid-exact`` and ``multibody`` (driven by the robot's rotor thrusts)."""

from aero_pin.plants.base import ChannelModel, Plant
from aero_pin.plants.paper import PaperPlant

PLANT_NAMES = ("paper", "rigid-lumped", "rigid-exact", "multibody")
"""Plants ``aero-pin simulate --plant`` accepts (built by ``aero_pin.plants.factory``)."""

__all__ = ["PLANT_NAMES", "ChannelModel", "PaperPlant", "Plant"]
