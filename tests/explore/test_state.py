"""The state the policy reads: the observation spec, the palette image, the robot features."""

import math

import numpy as np
import pytest

from l2e.explore.decision import make_decision_state
from l2e.explore.state import (
    FEATURE_LIMIT,
    FREE_PX,
    OBSTACLE_PX,
    PALETTE_RGB,
    PATH_BIT,
    ROBOT_FEATURE_NAMES,
    ROBOT_FEATURES,
    ROBOT_PX,
    UNKNOWN_PX,
    VIEWPOINT_FEATURES,
    VIEWPOINT_PX,
    ObservationSpec,
    render_image,
    robot_features,
    to_rgb,
)
from l2e.explore.viewpoints import ViewpointConfig
from tests.conftest import grid_from_ascii

ROOM = """
    ##########
    #........?
    #...R....?
    #........?
    ##########
"""


def test_the_spec_gives_shapes_bounds_and_storage():
    spec = ObservationSpec(image_size_px=16, max_viewpoints=5)
    assert spec.shapes == {
        "image": ((1, 16, 16), np.uint8),
        "robot": ((ROBOT_FEATURES,), np.float32),
        "viewpoints": ((5, VIEWPOINT_FEATURES), np.float32),
        "action_mask": ((5,), np.int8),
    }
    assert spec.bounds["image"] == (0, VIEWPOINT_PX)
    assert ObservationSpec(16, 5, path_in_image=True).bounds["image"] == (
        0,
        VIEWPOINT_PX | PATH_BIT,
    )
    assert spec.bounds["robot"] == (-FEATURE_LIMIT, FEATURE_LIMIT)
    zeros = spec.zeros(3)
    assert zeros["viewpoints"].shape == (3, 5, VIEWPOINT_FEATURES)
    spec.check(zeros, leading=3)


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda s: s.pop("robot"), "observation keys"),
        (lambda s: s.update(image=s["image"].astype(np.int16)), r"image is int16\(3, 1, 16, 16\)"),
        (lambda s: s.update(action_mask=s["action_mask"][:, :4]), "expected int8"),
        (lambda s: s.update(robot=s["robot"][:2]), r"expected float32\(3, 8\)"),
    ],
)
def test_the_spec_names_the_first_bad_array(change, message):
    spec = ObservationSpec(16, 5)
    states = spec.zeros(3)
    change(states)
    with pytest.raises(ValueError, match=message):
        spec.check(states, leading=3)


def test_the_image_draws_known_space_the_robot_and_the_viewpoints():
    grid, robot_ij = grid_from_ascii(ROOM, cell_size_m=0.1)
    config = ViewpointConfig(min_frontier_cells=2, min_frontier_distance_m=0.2)
    decision = make_decision_state(grid, grid.ij_to_xy(*robot_ij), config)
    image = render_image(grid, grid.ij_to_xy(*robot_ij), decision.viewpoints, 10, 0.1)
    assert image.shape == (10, 10) and image.dtype == np.uint8
    assert image[0, 5] == OBSTACLE_PX and image[4, 0] == OBSTACLE_PX  # the walls of rows 0 and 4
    assert image[2, 4] == ROBOT_PX and image[1, 1] == FREE_PX
    assert (image == VIEWPOINT_PX).any() and decision.viewpoints
    assert (image[5:] == UNKNOWN_PX).all()  # below the 5-row map, nothing is known
    path = np.array([grid.ij_to_xy(1, 1)])
    marked = render_image(grid, grid.ij_to_xy(*robot_ij), decision.viewpoints, 10, 0.1, path)
    assert marked[1, 1] == FREE_PX | PATH_BIT and (marked & ~np.uint8(PATH_BIT) == image).all()


def test_rgb_shows_the_palette_and_tints_the_path():
    image = np.array([[UNKNOWN_PX, FREE_PX | PATH_BIT]], dtype=np.uint8)
    rgb = to_rgb(image)
    assert rgb.shape == (1, 2, 3) and rgb.dtype == np.uint8
    assert (rgb[0, 0] == PALETTE_RGB[UNKNOWN_PX]).all()
    assert (rgb[0, 1] != PALETTE_RGB[FREE_PX]).any()


def test_robot_features_are_the_pose_time_and_progress_scaled():
    grid, robot_ij = grid_from_ascii(ROOM, cell_size_m=0.1)
    x, y = grid.ij_to_xy(*robot_ij)
    features = robot_features(grid, (x, y, math.pi / 2), 30.0, 120.0, 3, 12)
    extent = 10 * 0.1  # the longer side of the 5 x 10 cell map
    expected = [x / extent, y / extent, 0.0, 1.0, 0.25, grid.explored_m2 / 100, 0.9, 0.25]
    np.testing.assert_allclose(features, expected, atol=1e-6)
    assert len(ROBOT_FEATURE_NAMES) == len(features)  # one name per column, for docs and logs
    late = robot_features(grid, (x, y, 0.0), 150.0, 120.0, 0, 12)
    assert late[4] == 1.0 and late[6] == 0.0  # past the budget: clipped, not negative


def test_a_budget_within_the_time_horizon_reads_as_without_one():
    grid, robot_ij = grid_from_ascii(ROOM, cell_size_m=0.1)
    pose = (*grid.ij_to_xy(*robot_ij), 0.0)
    for elapsed_s, budget_s in ((0.0, 300.0), (30.0, 120.0), (299.0, 300.0), (400.0, 300.0)):
        np.testing.assert_array_equal(
            robot_features(grid, pose, elapsed_s, budget_s, 3, 12, horizon_s=300.0),
            robot_features(grid, pose, elapsed_s, budget_s, 3, 12),
        )


@pytest.mark.parametrize(
    "elapsed_s, elapsed_fraction, remaining",
    [
        (0.0, 0.0, 3.0),
        (1000.0, 0.0, 3.0),
        (1500.0, 0.0, 3.0),
        (1650.0, 0.5, 1.5),
        (1800.0, 1.0, 0.0),
    ],
)
def test_a_longer_budget_reads_as_a_horizon_long_episode_that_starts_when_the_horizon_is_left(
    elapsed_s, elapsed_fraction, remaining
):
    """Six times a 300 s budget: the first 1500 s read as the start of a 300 s episode, the last
    300 s as that episode, never more time left than a trained episode had."""
    grid, robot_ij = grid_from_ascii(ROOM, cell_size_m=0.1)
    pose = (*grid.ij_to_xy(*robot_ij), 0.0)
    features = robot_features(grid, pose, elapsed_s, 1800.0, 3, 12, horizon_s=300.0)
    elapsed = ROBOT_FEATURE_NAMES.index("elapsed fraction")
    left = ROBOT_FEATURE_NAMES.index("remaining s / 100")
    assert features[elapsed] == pytest.approx(elapsed_fraction)
    assert features[left] == pytest.approx(remaining)
    unlimited = robot_features(grid, pose, elapsed_s, 1800.0, 3, 12)
    assert unlimited[left] == pytest.approx(min((1800.0 - elapsed_s) / 100, FEATURE_LIMIT))
