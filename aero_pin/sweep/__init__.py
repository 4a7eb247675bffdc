"""Sweeps: many run specs from one base by axes over their values, run on Dask distributed.

``load_sweep(name_or_path)`` reads a sweep spec (:mod:`aero_pin.sweep.reader`), ``run_sweep(spec,
DIR)`` runs it (:mod:`aero_pin.sweep.runner`): every point stored as it completes under
``DIR/points/<key>.json`` (:mod:`aero_pin.sweep.store`), resumable, and the tidy table
``DIR/sweep.csv`` / ``DIR/sweep.json`` (:mod:`aero_pin.sweep.table`). What a point runs is
built by :mod:`aero_pin.sweep.point_specs`; what it measures is :mod:`aero_pin.sweep.points`.
"""

from aero_pin.sweep.points import PointTask, compute_point, plan_point, toolkit_versions
from aero_pin.sweep.reader import load_sweep, parse_sweep, shipped_studies
from aero_pin.sweep.runner import SweepOutcome, run_sweep
from aero_pin.sweep.spec import SweepSpec
from aero_pin.sweep.store import PointStore
from aero_pin.sweep.table import read_table

__all__ = [
    "PointStore",
    "PointTask",
    "SweepOutcome",
    "SweepSpec",
    "compute_point",
    "load_sweep",
    "parse_sweep",
    "plan_point",
    "read_table",
    "run_sweep",
    "shipped_studies",
    "toolkit_versions",
]
