"""l2e/sim/explorable_store.py: the explorable mask kept on disk, found again, refused when wrong."""

from __future__ import annotations

import numpy as np
import pytest

from l2e.sim import explorable_store
from l2e.sim.explorable_store import CACHE_ENV, cached_explorable_free, mask_digest, store_dir
from l2e.sim.raster import explorable_free, rasterize
from tests.conftest import two_room_plan

RADIUS_M, RANGE_M = 0.22, 4.0


@pytest.fixture
def raster():
    return rasterize(two_room_plan())


def test_a_stored_mask_is_the_computed_one_and_is_read_back(raster, tmp_path):
    computed = explorable_free(raster, RADIUS_M, RANGE_M)
    first = cached_explorable_free(raster, RADIUS_M, RANGE_M, tmp_path)
    assert np.array_equal(first, computed) and computed.any()
    (path,) = tmp_path.glob("*.npy")
    np.save(
        path, ~computed
    )  # a mask of the right shape is taken as it is: it is read, not recomputed
    assert np.array_equal(cached_explorable_free(raster, RADIUS_M, RANGE_M, tmp_path), ~computed)


@pytest.mark.parametrize("content", [b"not a numpy file", "wrong shape", "wrong dtype"])
def test_a_file_that_is_not_the_mask_is_replaced(raster, tmp_path, content):
    path = tmp_path / f"{mask_digest(raster, RADIUS_M, RANGE_M)}.npy"
    if content == "wrong shape":
        np.save(path, np.ones((3, 3), bool))
    elif content == "wrong dtype":
        np.save(path, np.ones(raster.free.shape, np.uint8))
    else:
        path.write_bytes(content)
    computed = explorable_free(raster, RADIUS_M, RANGE_M)
    assert np.array_equal(cached_explorable_free(raster, RADIUS_M, RANGE_M, tmp_path), computed)
    assert np.array_equal(np.load(path, allow_pickle=False), computed)


def test_each_setting_and_each_home_has_its_own_file(raster, tmp_path):
    other = rasterize(two_room_plan(), cell_size_m=0.1)
    names = {
        mask_digest(raster, RADIUS_M, RANGE_M),
        mask_digest(raster, 0.25, RANGE_M),
        mask_digest(raster, RADIUS_M, 6.0),
        mask_digest(other, RADIUS_M, RANGE_M),
    }
    assert len(names) == 4
    assert mask_digest(rasterize(two_room_plan()), RADIUS_M, RANGE_M) == mask_digest(
        raster, RADIUS_M, RANGE_M
    )


def test_a_folder_that_cannot_be_written_costs_only_the_saving(raster, tmp_path):
    blocked = tmp_path / "a file"
    blocked.write_text("")
    mask = cached_explorable_free(raster, RADIUS_M, RANGE_M, blocked / "explorable")
    assert np.array_equal(mask, explorable_free(raster, RADIUS_M, RANGE_M))


def test_the_folder_comes_from_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv(CACHE_ENV, str(tmp_path))
    assert store_dir() == tmp_path / "explorable"
    monkeypatch.setenv(CACHE_ENV, "none")
    assert store_dir() is None
    monkeypatch.delenv(CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert store_dir() == tmp_path / "xdg" / "l2e" / "explorable"


def test_with_the_store_off_nothing_is_written(raster, monkeypatch, tmp_path):
    monkeypatch.setenv(CACHE_ENV, "none")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    mask = cached_explorable_free(raster, RADIUS_M, RANGE_M)
    assert mask.any() and not list(tmp_path.rglob("*.npy"))


def test_an_edit_of_the_raster_code_is_another_file(raster, monkeypatch):
    before = mask_digest(raster, RADIUS_M, RANGE_M)
    monkeypatch.setattr(explorable_store, "_code_digest", lambda: b"another version of raster.py")
    assert mask_digest(raster, RADIUS_M, RANGE_M) != before
