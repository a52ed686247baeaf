#!/usr/bin/python3
"""The air at the hopper's outlet in a study of the hopper in air: a row per variant, each cell
the mean +- standard error (n) over the replicates (docs/validation.md, "The air's treatment").

    PYTHONPATH=python /usr/bin/python3 tools/outlet_air.py STUDY.json STUDY_FOLDER \
        [--times-s 0.17 0.2] [--into FILE]

From each run's output grid (grids.pvd, written at the case's output.grid.times_s; a run
without a grid within 0.02 s of a time is left out of that cell):

- the bin's pressure at each of --times-s: the median of `air_pressure_Pa` (the gauge
  pressure, against the open top's) over the cells whose centres lie below the hopper's
  bottom plate (geometry.hopper_bottom.height_m of its run.json): the air that a sealed bin
  can let out only up through the slit and the hopper's bed;
- in the layer of cells where the hopper observer takes S_pz (section 5.2: the layer
  interaction_height_above_outlet_m above the plate, x within interaction_region_m, at
  interaction_time_s; its parameters in run.json), weighted by each cell's deposited solid
  fraction as the drag's sum is: the grains' and the air's (interstitial) vertical velocity,
  up positive, and the slip, air minus grains. The drag there is the slip times a
  coefficient (Eq 20-21), so the last column, S_pz over the slip, is the coefficient over
  the grains' weight per unit volume. S_pz itself is recomputed from the grid's
  drag_on_grains_N_per_m3 the way the observer sums it.

`--into FILE` replaces the lines between `<!-- study_table: STUDY_NAME outlet air -->` and
`<!-- end study_table -->` in FILE.
"""

import argparse
import os
import sys

import numpy as np

import grainflow
from study_table import cell, mean_and_error, read_study, replace_between_markers

LAYER_COLUMNS = ["grains' vertical velocity [m/s]", "air's vertical velocity [m/s]", "slip, air minus grains [m/s]",
                 "S_pz over the slip [s/m]"]


def grid_of(run, time_s):
    return grainflow.grid_at(run.path("grids.pvd"), time_s) if run.has("grids.pvd") else None


def hopper_parameters(run):
    """The parameters of the run's hopper observer (where and when S_pz is taken)."""
    return next(o for o in run.case["observers"] if o["model"] == "hopper")["parameters"]


def bin_pressure_Pa(run, time_s):
    """The median gauge pressure of the air below the hopper's plate at time_s, or None."""
    grid = grid_of(run, time_s)
    if grid is None or "air_pressure_Pa" not in grid[1]:
        return None
    _, arrays, origin, spacing, cells = grid
    plate_m = run.case["geometry"]["hopper_bottom"]["height_m"]
    z_m = origin[2] + spacing[2] * (np.arange(cells[2]) + 0.5)
    return float(np.median(arrays["air_pressure_Pa"][z_m < plate_m]))  # arrays are (z, y, x)


def interaction_layer(run):
    """[grains' w, air's w, slip, S_pz / slip] in S_pz's layer at its time, or None."""
    case, hopper = run.case, hopper_parameters(run)
    grid = grid_of(run, hopper["interaction_time_s"])
    needed = ("deposited_solid_fraction", "velocity_m_per_s", "air_velocity_m_per_s", "drag_on_grains_N_per_m3")
    if grid is None or any(name not in grid[1] for name in needed):
        return None
    _, arrays, origin, spacing, cells = grid
    plate_m = case["geometry"]["hopper_bottom"]["height_m"]
    k = int(np.floor((plate_m + hopper["interaction_height_above_outlet_m"] - origin[2]) / spacing[2]))
    x_m = origin[0] + spacing[0] * (np.arange(cells[0]) + 0.5)
    low_m, high_m = hopper["interaction_region_m"]
    across = (x_m >= low_m) & (x_m <= high_m)
    solid = arrays["deposited_solid_fraction"][k][:, across]
    if solid.sum() <= 0:
        return None
    weight = solid / solid.sum()
    grains = float((weight * arrays["velocity_m_per_s"][k][:, across, 2]).sum())
    air = float((weight * arrays["air_velocity_m_per_s"][k][:, across, 2]).sum())
    g = abs(case["gravity_m_per_s2"][2])
    s_pz = arrays["drag_on_grains_N_per_m3"][k][:, across, 2].sum() / (
        solid.sum() * case["material"]["particle_density_kg_per_m3"] * g)
    slip = air - grains
    return [grains, air, slip, float(s_pz / slip) if slip else None]


def table(variants, folder, times_s):
    first = next((rows[0] for rows in variants.values() if rows), None)
    first_run = grainflow.Run(os.path.join(folder, first["run"])) if first else None
    layer_time_s = hopper_parameters(first_run)["interaction_time_s"] if first_run else None
    lines = ["| variant | " + " | ".join(f"bin's median gauge pressure at {t:g} s [Pa]" for t in times_s) + " | " +
             " | ".join(f"S_pz's layer at {layer_time_s:g} s: {c}" for c in LAYER_COLUMNS) + " |",
             "|---" * (len(times_s) + len(LAYER_COLUMNS) + 1) + "|"]
    for label, rows in variants.items():
        runs = [grainflow.Run(os.path.join(folder, row["run"])) for row in rows]
        cells = []
        for t in times_s:
            values = [bin_pressure_Pa(run, t) for run in runs]
            cells.append(cell(*mean_and_error([v for v in values if v is not None])))
        layers = [values for values in map(interaction_layer, runs) if values is not None]
        for c in range(len(LAYER_COLUMNS)):
            cells.append(cell(*mean_and_error([v[c] for v in layers if v[c] is not None])))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("study", help="the study file (JSON)")
    parser.add_argument("folder", help="the study's folder of runs, holding study.csv")
    parser.add_argument("--times-s", nargs="+", type=float, default=[0.17, 0.2], help="grid times of the bin's pressure [s]")
    parser.add_argument("--into", metavar="FILE", help="replace the table between the study's outlet-air markers")
    args = parser.parse_args()
    _, variants = read_study(args.study, args.folder)
    text = table(variants, args.folder, args.times_s)
    if args.into:
        name = os.path.splitext(os.path.basename(args.study))[0]
        replace_between_markers(args.into, f"{name} outlet air", text)
    else:
        print(text)


if __name__ == "__main__":
    sys.exit(main())
