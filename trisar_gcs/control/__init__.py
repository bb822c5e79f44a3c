"""Trajectory control: the per-agent PSO velocity optimiser and the avoidance levels.

Controllers (avoidance levels) are registered by name in `registry.py`, which says how to add one.

Pure: takes positions, targets, obstacles, parameters and an rng; returns velocities. Imports no
socket, zenoh, jsbsim, pymavlink or clock (see tests/unit/gcs/test_layering.py); the inner loops
are compiled with numba (`kernels.py`), loaded on first use.
"""

from __future__ import annotations

from trisar_gcs.control.config import ControlConfig, ControlInput
from trisar_gcs.control.geometry import BoxArrays, clamp_speed, close_pairs, inside_boxes
from trisar_gcs.control.params import AvoidanceParams, PsoParams
from trisar_gcs.control.pso import pso_velocities
from trisar_gcs.control.registry import Controller, controller
from trisar_gcs.control.repulsion import repulsion_velocities
from trisar_gcs.control.step import control_step

__all__ = [
    "AvoidanceParams",
    "BoxArrays",
    "ControlConfig",
    "ControlInput",
    "Controller",
    "PsoParams",
    "clamp_speed",
    "close_pairs",
    "control_step",
    "controller",
    "inside_boxes",
    "pso_velocities",
    "repulsion_velocities",
]
