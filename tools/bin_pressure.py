#!/usr/bin/python3
"""The bin's air pressure in a study of the hopper in air: a row per variant, a column per
grid time, each cell the mean +- standard error (n) over the replicates of the bin's median
gauge pressure [Pa] (docs/validation.md, "The air's treatment").

    PYTHONPATH=python /usr/bin/python3 tools/bin_pressure.py STUDY.json STUDY_FOLDER \
        [--times-s 0.17 0.2] [--into FILE]

The bin's pressure of one run at time t: the median of `air_pressure_Pa` (the gauge pressure,
against the open top's) over the cells of the run's output grid (grids.pvd, written at the
case's output.grid.times_s) whose centres lie below the hopper's bottom plate
(geometry.hopper_bottom.height_m of its run.json): the air that a sealed bin can let out only
up through the slit and the hopper's bed. A run without a grid within 0.02 s of t is
left out of that cell. `--into FILE` replaces the lines between
`<!-- study_table: STUDY_NAME bin pressure -->` and `<!-- end study_table -->` in FILE.
"""

import argparse
import json
import os
import sys

import numpy as np

import grainflow
from study_table import cell, mean_and_error, read_study, replace_between_markers


def bin_pressure_Pa(run_folder, time_s):
    """The median gauge pressure of the air below the hopper's plate at time_s, or None."""
    pvd = os.path.join(run_folder, "grids.pvd")
    if not os.path.exists(pvd):
        return None
    grid = grainflow.grid_at(pvd, time_s)
    if grid is None:
        return None
    _, arrays, origin, spacing, cells = grid
    if "air_pressure_Pa" not in arrays:
        return None
    with open(os.path.join(run_folder, "run.json")) as f:
        plate_m = json.load(f)["case"]["geometry"]["hopper_bottom"]["height_m"]
    z_m = origin[2] + spacing[2] * (np.arange(cells[2]) + 0.5)
    return float(np.median(arrays["air_pressure_Pa"][z_m < plate_m]))  # arrays are (z, y, x)


def table(variants, folder, times_s):
    lines = ["| variant | " + " | ".join(f"bin's median gauge pressure at {t:g} s [Pa]" for t in times_s) + " |",
             "|---" * (len(times_s) + 1) + "|"]
    for label, rows in variants.items():
        cells = []
        for t in times_s:
            values = [bin_pressure_Pa(os.path.join(folder, row["run"]), t) for row in rows]
            cells.append(cell(*mean_and_error([v for v in values if v is not None])))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("study", help="the study file (JSON)")
    parser.add_argument("folder", help="the study's folder of runs, holding study.csv")
    parser.add_argument("--times-s", nargs="+", type=float, default=[0.17, 0.2], help="grid times [s]")
    parser.add_argument("--into", metavar="FILE", help="replace the table between the study's bin-pressure markers")
    args = parser.parse_args()
    _, variants = read_study(args.study, args.folder)
    text = table(variants, args.folder, args.times_s)
    if args.into:
        name = os.path.splitext(os.path.basename(args.study))[0]
        replace_between_markers(args.into, f"{name} bin pressure", text)
    else:
        print(text)


if __name__ == "__main__":
    sys.exit(main())
