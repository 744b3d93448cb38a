"""The fusion node's joint models by angle of arrival: no ROS in it.

The joint model's templates depend on where the source's image sits on the sensor (the annuli's
footprint), so a model built at boresight misstates an off-boresight window's uncertainty
(`python bench/fusion_aoa_probe.py`, X6 at AOA 30, -10 deg: ZMS 3.25 with the boresight model,
0.89 with the model of the true AOA, and 0.89 still with one built 2.5 deg off on both axes).
So the node keeps models on a grid of AOA cells (AoaCell) and builds each on a thread as soon
as a ring bin reports a new cell (ModelCache): a build takes 0.35 to 0.55 s (0.8 s for the
first in a process; bench/fusion_aoa_probe.py), and a source's first window needs 2 s of bins.
AoaFollower is the nodes' side of it: the cell followed from the AOA each input reports.
"""
from __future__ import annotations

import math
from collections import OrderedDict
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Callable, Hashable

HYSTERESIS_STEPS = 0.75  # how far (in grid steps, on either axis) the AOA may stray from its cell's centre
MODELS_KEPT = 4  # models a node holds (a joint model is about 18 MB); the least recently used goes


def wrap_deg(angle_deg: float) -> float:
    """The angle in [-180, 180) deg."""
    return (angle_deg + 180.0) % 360.0 - 180.0


class AoaCell:
    """The AOA cell (azimuth, elevation in deg, multiples of grid_deg) that the models are built
    at. The cell moves to the nearest grid point when the AOA strays more than HYSTERESIS_STEPS
    from its centre on either axis, so a source on a cell's edge does not flip between two models.
    grid_deg 0: the cell is boresight whatever the AOA."""

    def __init__(self, grid_deg: float):
        self.grid_deg = float(grid_deg)
        self.cell = (0.0, 0.0)

    @property
    def label(self) -> str:
        """The cell as 'azimuth, elevation' (deg), for logs and /diagnostics."""
        return f"{self.cell[0]:g}, {self.cell[1]:g}"

    def observe(self, azimuth_deg: float, elevation_deg: float) -> bool:
        """Follow one reported AOA; whether the cell moved. ValueError for an AOA that is not finite
        or outside azimuth [-180, 180], elevation [-90, 90] deg (the cell then stays)."""
        if not (math.isfinite(azimuth_deg) and math.isfinite(elevation_deg)
                and abs(azimuth_deg) <= 180.0 and abs(elevation_deg) <= 90.0):
            raise ValueError(f"AOA ({azimuth_deg}, {elevation_deg}) deg: expected azimuth in [-180, 180], "
                             "elevation in [-90, 90] deg")
        g = self.grid_deg
        if g == 0.0 or (abs(wrap_deg(azimuth_deg - self.cell[0])) <= HYSTERESIS_STEPS * g
                        and abs(elevation_deg - self.cell[1]) <= HYSTERESIS_STEPS * g):
            return False
        # more than half a step from the centre on an axis: the nearest grid point is another cell
        self.cell = (wrap_deg(g * math.floor(azimuth_deg / g + 0.5)), g * math.floor(elevation_deg / g + 0.5))
        return True


class AoaFollower:
    """For a node (self.diag, self.get_logger) whose models follow the AOA its inputs report:
    self.aoa, its AoaCell."""

    aoa: AoaCell

    def follow_aoa(self, azimuth_rad: float, elevation_rad: float) -> bool:
        """Move to the AOA's cell (a log line and /diagnostics' model_aoa_deg say so); whether it
        moved. A bad AOA is counted (bad_aoa) and the cell stays."""
        try:
            moved = self.aoa.observe(math.degrees(azimuth_rad), math.degrees(elevation_rad))
        except ValueError as err:
            self.diag.problem("bad_aoa", f"an input's {err}: the model stays at the AOA cell ({self.aoa.label}) deg")
            return False
        if moved:
            self.get_logger().info(f"AOA cell now ({self.aoa.label}) deg")
            self.diag.values["model_aoa_deg"] = self.aoa.label
        return moved


class ModelCache:
    """Models by key, built on one background thread (prepare) and waited for only if a window
    needs one before it is done (get). At most `kept` are held, the least recently used going."""

    def __init__(self, build: Callable[..., object], kept: int = MODELS_KEPT):
        self._build = build
        self._kept = kept
        self._models: OrderedDict[Hashable, Future] = OrderedDict()
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="model_build")

    def prepare(self, key: tuple) -> None:
        """Start building the model of key (build(*key)) unless it is held or being built."""
        if key in self._models:
            self._models.move_to_end(key)
            return
        self._models[key] = self._pool.submit(self._build, *key)
        while len(self._models) > self._kept:
            self._models.popitem(last=False)[1].cancel()  # not built if it has not started: no work for nothing

    def get(self, key: tuple):
        """The model of key, waiting for its build (started now if it was not): the build's error, if any."""
        self.prepare(key)
        return self._models[key].result()

    def shutdown(self) -> None:
        """Drop the builds not started and wait for the one running."""
        self._pool.shutdown(wait=True, cancel_futures=True)
