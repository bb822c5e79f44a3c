"""Parameters of the PSO velocity optimiser and of collision avoidance, paper values as defaults."""

from __future__ import annotations

from dataclasses import dataclass

DEFAULT_PARTICLES = 10
DEFAULT_ITERATIONS = 5
DEFAULT_INERTIA = 0.5
DEFAULT_C1 = 0.5
DEFAULT_C2 = 0.5
DEFAULT_NOISE_STD_M_S = 1.0
DEFAULT_COLLISION_PENALTY = 1000.0
DEFAULT_D_SAFE_M = 2.5
DEFAULT_K_REP_M_S = 3.0


@dataclass(frozen=True, slots=True)
class PsoParams:
    """P particles, K iterations, v <- w v + c1 r1 (pbest - v) + c2 r2 (gbest - v)."""

    particles: int = DEFAULT_PARTICLES
    iterations: int = DEFAULT_ITERATIONS
    inertia: float = DEFAULT_INERTIA
    c1: float = DEFAULT_C1
    c2: float = DEFAULT_C2
    noise_std_m_s: float = DEFAULT_NOISE_STD_M_S
    collision_penalty: float = DEFAULT_COLLISION_PENALTY

    def __post_init__(self) -> None:
        if self.particles < 1 or self.iterations < 0:
            raise ValueError("particles must be >= 1 and iterations >= 0")
        if self.noise_std_m_s < 0 or self.collision_penalty < 0:
            raise ValueError("noise_std_m_s and collision_penalty must be >= 0")


@dataclass(frozen=True, slots=True)
class AvoidanceParams:
    """Which collision-avoidance parts are on, and their figures.

    The paper's ablation factor "repulsion" switches both parts together (the spec's decision);
    each can be switched alone to ask the finer question.
    """

    d_safe_m: float = DEFAULT_D_SAFE_M
    k_rep_m_s: float = DEFAULT_K_REP_M_S
    repulsion: bool = True
    pso_penalties: bool = True

    def __post_init__(self) -> None:
        if self.d_safe_m <= 0 or self.k_rep_m_s < 0:
            raise ValueError("d_safe_m must be > 0 and k_rep_m_s >= 0")
