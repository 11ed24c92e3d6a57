"""The explorable area of a home, kept on disk between processes.

`raster.explorable_free` casts 720 rays from every drivable position of a home: about 0.5 s for a
built-in home, paid once per home in every process, so a sixth of an `l2e explore` run and more in
a bench worker that visits many plans. Its result depends only on the raster, two settings and
the code, so it is stored under a digest of all of them (the raster's masks, its cell size, the
robot's radius, the sensor's range and the source of `l2e/sim/raster.py`): a home rasterized the
same way by the same code finds its file; anything else, an edit of the code included, misses and
computes afresh. The files are plain `.npy` (read with `allow_pickle=False`), written atomically;
a file that does not hold a mask of the raster's shape is ignored and replaced, and a folder that
cannot be written only costs the saving.

The folder is `$L2E_CACHE_DIR/explorable` when that variable is set (`none` turns the store off),
else `$XDG_CACHE_HOME/l2e/explorable`, else `~/.cache/l2e/explorable`.
"""

from __future__ import annotations

import functools
import hashlib
import os
import tempfile
from pathlib import Path

import numpy as np

from l2e.sim import raster as raster_module
from l2e.sim.raster import PlanRaster, explorable_free

CACHE_ENV = "L2E_CACHE_DIR"
"""the environment variable that names the cache folder; `none` turns the store off"""


def store_dir() -> Path | None:
    """Where the masks are kept, or None when the store is off."""
    named = os.environ.get(CACHE_ENV)
    if named is not None:
        return None if named.strip().lower() in ("", "none") else Path(named) / "explorable"
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "l2e" / "explorable"


@functools.cache
def _code_digest() -> bytes:
    """The source of the module that computes the mask: a change to it is a different mask."""
    return hashlib.sha256(Path(raster_module.__file__).read_bytes()).digest()


def mask_digest(raster: PlanRaster, drivable_radius_m: float, max_range_m: float) -> str:
    """The file name of one home's mask: everything `explorable_free` reads."""
    digest = hashlib.sha256(_code_digest())
    digest.update(np.asarray(raster.obstacle.shape, np.int64).tobytes())
    for mask in (raster.obstacle, raster.free, raster.reachable_free):
        digest.update(np.packbits(mask).tobytes())
    digest.update(np.ascontiguousarray(raster.clearance_m, np.float64).tobytes())
    digest.update(
        np.asarray([raster.cell_size_m, drivable_radius_m, max_range_m], np.float64).tobytes()
    )
    return digest.hexdigest()[:32]


def cached_explorable_free(
    raster: PlanRaster, drivable_radius_m: float, max_range_m: float, folder: Path | None = None
) -> np.ndarray:
    """`explorable_free(raster, drivable_radius_m, max_range_m)`, from the store when it holds it."""
    folder = store_dir() if folder is None else folder
    if folder is None:
        return explorable_free(raster, drivable_radius_m, max_range_m)
    path = folder / f"{mask_digest(raster, drivable_radius_m, max_range_m)}.npy"
    stored = _read(path, raster.free.shape)
    if stored is not None:
        return stored
    mask = explorable_free(raster, drivable_radius_m, max_range_m)
    _write(path, mask)
    return mask


def _read(path: Path, shape: tuple[int, ...]) -> np.ndarray | None:
    try:
        mask = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError):
        return None
    if mask.dtype != np.bool_ or mask.shape != shape:
        return None
    return mask


def _write(path: Path, mask: np.ndarray) -> None:
    temporary = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, suffix=".tmp", delete=False) as handle:
            temporary = Path(handle.name)
            np.save(handle, mask, allow_pickle=False)
        os.replace(temporary, path)
    except OSError:
        if temporary is not None:
            temporary.unlink(missing_ok=True)
