"""aero_pin: analysis toolkit for aerial manipulators (a multirotor carrying a robot arm).

The front door: what a user needs for one run, from a robot to its metrics, without knowing
the subpackages::

    import aero_pin

    robot = aero_pin.load_robot()  # or load_borinot(), load_robot(urdf, rotors)
    scenario = aero_pin.load_scenario("paper-exp1")  # a shipped name or a TOML path
    spec = aero_pin.run_spec(scenario, "multibody", "nftsmc", "fto", robot=robot)
    result = aero_pin.run(spec).result  # a SimResult, carrying its spec
    metrics = aero_pin.run_metrics(result)  # typed: metrics.channels["x"].tracking ...

=====================  =================================================================
robot                  :class:`AerialRobot`, :func:`load_robot`, :func:`load_borinot`
scenario               :class:`Scenario`, :func:`load_scenario`, :func:`list_scenarios`
run                    :class:`RunSpec`, :func:`run_spec`, :func:`run` (a :class:`Run`),
                       :class:`Timing` (run length and control period)
result and metrics     :class:`SimResult` (``SimResult.load(path)``), :func:`run_metrics`
                       (a :class:`RunMetrics`)
your own parts         :class:`Controller`, :class:`Observer` (subclass one and hand an
                       instance to :func:`run_spec`)
the arm's coupling     :func:`arm_terms` (M, C, G), :func:`reaction_wrench`
errors                 :class:`AeroPinError`, the base of every error the toolkit raises
=====================  =================================================================

``import aero_pin`` is light: each name above is imported from its subpackage on first use
(PEP 562), so that ``import aero_pin`` and ``aero-pin --help`` load neither numpy nor
Pinocchio. The subpackages (``aero_pin.robot``, ``aero_pin.sim``, ...) hold the rest.
"""

TYPE_CHECKING = False  # typing.TYPE_CHECKING, without importing typing at start-up
if TYPE_CHECKING:
    from aero_pin.control import Controller
    from aero_pin.coupling import arm_terms, reaction_wrench
    from aero_pin.exceptions import AeroPinError
    from aero_pin.metrics import RunMetrics, run_metrics
    from aero_pin.observers import Observer
    from aero_pin.robot import AerialRobot, load_borinot, load_robot
    from aero_pin.scenarios import Scenario, list_scenarios, load_scenario
    from aero_pin.sim import Run, RunSpec, SimResult, run, run_spec
    from aero_pin.timing import Timing

__version__ = "0.1.0"

_LAZY = {
    "AerialRobot": "aero_pin.robot",
    "load_borinot": "aero_pin.robot",
    "load_robot": "aero_pin.robot",
    "Scenario": "aero_pin.scenarios",
    "list_scenarios": "aero_pin.scenarios",
    "load_scenario": "aero_pin.scenarios",
    "Run": "aero_pin.sim",
    "RunSpec": "aero_pin.sim",
    "SimResult": "aero_pin.sim",
    "run": "aero_pin.sim",
    "run_spec": "aero_pin.sim",
    "Timing": "aero_pin.timing",
    "RunMetrics": "aero_pin.metrics",
    "run_metrics": "aero_pin.metrics",
    "Controller": "aero_pin.control",
    "Observer": "aero_pin.observers",
    "arm_terms": "aero_pin.coupling",
    "reaction_wrench": "aero_pin.coupling",
    "AeroPinError": "aero_pin.exceptions",
}
"""Names this package exports without importing them: name -> the public module that
exports it (the ``TYPE_CHECKING`` imports above say the same to type checkers; a test keeps
the two equal)."""


def __getattr__(name: str) -> object:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups do not come here
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})


__all__ = [
    "AerialRobot",
    "AeroPinError",
    "Controller",
    "Observer",
    "Run",
    "RunMetrics",
    "RunSpec",
    "Scenario",
    "SimResult",
    "Timing",
    "__version__",
    "arm_terms",
    "list_scenarios",
    "load_borinot",
    "load_robot",
    "load_scenario",
    "reaction_wrench",
    "run",
    "run_metrics",
    "run_spec",
]
