"""Seeded convection states for tests: small random theta on a plant's interior nodes."""

from __future__ import annotations

import numpy as np


def theta_noise(plant, amplitude: float, seed: int) -> np.ndarray:
    """A state ``X`` of ``plant`` (batch 1, zero velocity and mean) whose theta holds
    ``amplitude`` times standard normal draws (``default_rng(seed)``) at the interior
    Chebyshev nodes of every Fourier mode but the mean; zero at the walls."""
    n = plant.nz
    X = np.zeros_like(plant.X)
    X[0, 1:, n + 1 : -1] = amplitude * np.random.default_rng(seed).standard_normal((plant.n_modes - 1, n - 2))
    return X
