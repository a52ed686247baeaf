"""Read grainflow's outputs into numpy arrays.

    import grainflow
    run = grainflow.Run("output/column")          # an output folder, read lazily
    run.series["t_s"]                            # series.csv: {column: array}, names carry the unit
    run.summary["particles"]                     # summary.json (run.run_info: run.json)
    for t_s, p in run.snapshots():               # particles.pvd, one VTU at a time
        p["position_m"], p["stress_Pa"]          # (n, 3) [m], (n, 6) [Pa]: xx yy zz xy yz zx
    grid = grainflow.read_vti(run.collection("grids")[1][0])
    grid.arrays["tau_zz_Pa"].shape               # (nz, ny, nx); grid.origin, grid.spacing [m]
    chk = run.checkpoint("final")                # checksum verified; chk.fields, chk.header, chk.air_state

The functions take a path each: read_csv, read_json, read_vtu, read_pvtu, read_vti, read_pvd,
grid_at (a collection's grid nearest a time), iter_series, read_checkpoint. Uses numpy only.
"""

from .checkpoint import Checkpoint, CheckpointError, read_checkpoint
from .run import Run
from .tables import read_csv, read_json
from .vtk import Grid, grid_at, iter_series, read_pvd, read_pvtu, read_vti, read_vtk, read_vtu

__version__ = "0.2.0"

__all__ = ["Checkpoint", "CheckpointError", "Grid", "Run", "grid_at", "iter_series", "read_checkpoint", "read_csv",
           "read_json", "read_pvd", "read_pvtu", "read_vti", "read_vtk", "read_vtu"]
