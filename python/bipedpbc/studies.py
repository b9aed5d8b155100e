"""Robustness studies: the controller's model is wrong, the plant is nominal."""
from __future__ import annotations

from ._core import Model, Parameters


def uncertain_model(parameters: Parameters, fraction: float, seed: int, distribution: str = "signs",
                    lengths: bool = False) -> Model:
    """The controller's model under the uncertainty protocol of docs/uncertainty.md: every mass,
    inertia and CoM distance (and optionally length) scaled by (1 + fraction * s_i)."""
    return Model(parameters.perturbed(fraction, seed, distribution, lengths))
