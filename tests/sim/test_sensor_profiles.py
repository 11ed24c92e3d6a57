"""The named sensor profiles, and that the command line can list them without the ray caster."""

import math
import subprocess
import sys

import numpy as np
import pytest

from l2e.sim.sensor_profiles import SENSOR_PROFILES, SensorConfig


def test_the_wide_profile_sits_between_narrow_and_lidar_at_the_narrow_beam_density():
    narrow, wide, lidar = (SENSOR_PROFILES[k] for k in ("narrow", "wide", "lidar"))
    assert narrow.fov_rad < wide.fov_rad < lidar.fov_rad
    assert math.degrees(wide.fov_rad) == pytest.approx(120)
    assert wide.max_range_m == lidar.max_range_m == 6.0 > narrow.max_range_m
    density = lambda s: s.beam_count / s.fov_rad  # noqa: E731
    assert density(wide) == pytest.approx(density(narrow), rel=0.05)


@pytest.mark.parametrize("name", sorted(SENSOR_PROFILES))
def test_every_profile_spreads_its_beams_over_its_field_of_view(name):
    config = SENSOR_PROFILES[name]
    angles = config.beam_angles_rad()
    assert len(angles) == config.beam_count
    assert np.all(np.diff(angles) > 0)
    assert angles[-1] - angles[0] <= config.fov_rad + 1e-9


def test_a_bad_field_of_view_is_refused():
    with pytest.raises(ValueError, match="fov_rad"):
        SensorConfig(fov_rad=0.0)


def test_the_command_line_lists_the_profiles_without_loading_numba_or_pymunk():
    code = (
        "import sys, l2e.cli.explore, l2e.cli.robot; "
        "print(sorted(m for m in ('numba', 'pymunk', 'torch') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
