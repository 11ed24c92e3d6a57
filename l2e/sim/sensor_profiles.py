"""The sensor's settings and the named profiles, apart from the ray casting (l2e.sim.rangefinder)
so that the command line can list the profiles without loading numba."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SensorConfig:
    """The default is a consumer robot's narrow depth sensor; SENSOR_PROFILES adds the 360-degree
    lidar and a 120-degree / 6 m camera to compare with."""

    fov_rad: float = math.radians(70.0)
    max_range_m: float = 4.0
    beam_count: int = 40
    rate_hz: float = 10.0
    noise_std_m: float = 0.0
    """Gaussian range noise (0 keeps the map exact, as the paper's simulated sensor)"""

    def __post_init__(self) -> None:
        if not 0 < self.fov_rad <= 2 * math.pi:
            raise ValueError(f"fov_rad must be in (0, 2*pi], got {self.fov_rad}")
        if self.max_range_m <= 0:
            raise ValueError(f"max_range_m must be positive, got {self.max_range_m}")
        if self.beam_count < 1:
            raise ValueError(f"beam_count must be at least 1, got {self.beam_count}")
        if self.rate_hz <= 0:
            raise ValueError(f"rate_hz must be positive, got {self.rate_hz}")

    def beam_angles_rad(self) -> np.ndarray:
        """Beam directions relative to the heading, spread evenly over the field of view."""
        if self.fov_rad >= 2 * math.pi - 1e-9:
            return np.linspace(-math.pi, math.pi, self.beam_count, endpoint=False)
        if self.beam_count == 1:
            return np.zeros(1)
        return np.linspace(-self.fov_rad / 2, self.fov_rad / 2, self.beam_count)


SENSOR_PROFILES = {
    "narrow": SensorConfig(),
    "lidar": SensorConfig(fov_rad=2 * math.pi, max_range_m=6.0, beam_count=180, rate_hz=10.0),
    # a wider depth camera between the two (#26's second profile), at the narrow one's beam density
    "wide": SensorConfig(fov_rad=math.radians(120.0), max_range_m=6.0, beam_count=68, rate_hz=10.0),
}
