"""Plants behind one interface, in rising fidelity: ``paper`` (the paper's lumped model),
``rigid-lumped``, ``rigid-exact`` and ``multibody`` (driven by the robot's rotor thrusts)."""

from aero_pin.plants.base import ChannelModel, Plant
from aero_pin.plants.paper import PaperPlant

__all__ = ["ChannelModel", "PaperPlant", "Plant"]
