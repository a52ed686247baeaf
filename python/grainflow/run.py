"""An output folder of ``grainflow run``, its files read when first asked for."""

import functools
import glob
import os

from .checkpoint import read_checkpoint
from .tables import read_csv, read_json
from .vtk import iter_series, read_pvd


class Run:
    """An output folder (``output.directory`` or ``--out``), read lazily.

        run = grainflow.Run("output/column")
        run.series["t_s"], run.summary["particles"], run.case["output"]
        for t, p in run.snapshots(): p["position_m"]
        run.checkpoint("final").fields["velocity_m_per_s"]

    Each file is read on first use and kept (``series``, ``settle``, ``summary``,
    ``run_info``); the series of VTU/VTI files are read one file at a time. A missing file
    raises FileNotFoundError when asked for.
    """

    def __init__(self, folder):
        self.folder = os.path.abspath(folder)
        if not os.path.isdir(self.folder):
            raise FileNotFoundError(f"{folder}: no such output folder")

    def path(self, *parts):
        """The absolute path of a file of the run."""
        return os.path.join(self.folder, *parts)

    def has(self, *parts):
        """Whether the run wrote this file."""
        return os.path.exists(self.path(*parts))

    def __repr__(self):
        return f"Run({self.folder!r})"

    @functools.cached_property
    def series(self):
        """series.csv: {column: array}, from t = 0 (``t_s`` [s]); see :func:`grainflow.read_csv`."""
        return read_csv(self.path("series.csv"))

    @functools.cached_property
    def settle(self):
        """settle.csv: {column: array} while settling (``t_settle_s`` [s])."""
        return read_csv(self.path("settle.csv"))

    @functools.cached_property
    def summary(self):
        """summary.json as a dict (``particles``, ``end_time_s`` [s], ``mass_kg`` [kg], ...)."""
        return read_json(self.path("summary.json"))

    @functools.cached_property
    def run_info(self):
        """run.json as a dict: the resolved case (``case``), what built the run (``grainflow``), ``plugins``."""
        return read_json(self.path("run.json"))

    @property
    def case(self):
        """The resolved case of run.json (every default filled in)."""
        return self.run_info["case"]

    def collection(self, name):
        """(times [s], absolute files) of ``name``.pvd: "particles", "grids" or "settle"."""
        return read_pvd(self.path(f"{name}.pvd"))

    def snapshots(self):
        """(t [s], arrays of :func:`grainflow.read_vtu`, or of read_pvtu on many ranks) for each snapshot of particles.pvd."""
        return iter_series(self.path("particles.pvd"))

    def settle_snapshots(self):
        """(t [s] since settling began, arrays) for each snapshot of settle.pvd."""
        return iter_series(self.path("settle.pvd"))

    def grids(self):
        """(t [s], :class:`grainflow.Grid`) for each grid of grids.pvd."""
        return iter_series(self.path("grids.pvd"))

    def checkpoints(self):
        """Absolute paths of the run's checkpoints: settled.chk, the periodic checkpoints/t_<time>.chk
        in the order of their times, interrupted.chk and final.chk, those that exist."""
        periodic = sorted(glob.glob(self.path("checkpoints", "t_*.chk")),
                          key=lambda f: float(os.path.basename(f)[2:-4]))
        named = [self.path(f"{n}.chk") for n in ("settled", "interrupted", "final")]
        return [f for f in named[:1] + periodic + named[1:] if os.path.exists(f)]

    def checkpoint(self, name="final", verify=True):
        """A checkpoint, by name ("final", "settled", "interrupted") or path relative to the folder."""
        file = name if name.endswith(".chk") else f"{name}.chk"
        return read_checkpoint(self.path(file), verify=verify)
