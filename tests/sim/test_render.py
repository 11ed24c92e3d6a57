"""Drawings of homes: a real PNG with walls on it."""

import numpy as np
from PIL import Image

from l2e.sim.render import render_home
from tests.conftest import two_room_plan


def test_a_home_is_drawn_to_a_png(tmp_path):
    path = render_home(two_room_plan(), tmp_path / "home.png", title="two rooms")
    image = np.asarray(Image.open(path).convert("L"))
    assert image.shape[0] > 100 and image.shape[1] > 100
    assert image.min() < 80 and image.max() > 200  # dark walls on a light floor
