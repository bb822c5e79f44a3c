"""Trajectory control: the per-agent PSO velocity optimiser and the repulsion term, vectorised.

Pure: takes positions, targets, obstacles, parameters and an rng; returns velocities.
"""
