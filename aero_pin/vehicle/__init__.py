"""The ``vehicle`` plant's effects beyond the ideal multibody vehicle: rotor dynamics
(:mod:`aero_pin.vehicle.rotor_dynamics`), each switched on in the scenario TOML."""
