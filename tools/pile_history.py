#!/usr/bin/env python3
"""How the piles of a hopper run grow, as the hopper observer measured them (series.csv): the
share of the grains in the bin, the bin's top, the flank angles of the bin and of the hopper
(the fit of plugins/common/observer_common/surface.cpp: the highest particle per column, a
straight line through the columns in the middle 20-80 % of each flank's heights), and the
ratio of the sums of the horizontal and vertical normal stresses (tau_xx / tau_zz) in the bin
and in the hopper (the paper's "roughly two thirds", section 5.1).

    PYTHONPATH=python /usr/bin/python3 tools/pile_history.py output/hopper_vacuum [--every-s 0.05]

A bin filled up to the hopper's bottom plate has its top at the plate's height, and its
fitted "angle" is then the slope from the side walls up to the plate. The definitions are the
observer's (plugins/observers/hopper/hopper.cpp); this tool only picks rows and formats them.
"""

import argparse

import numpy as np

import grainflow

COLUMNS = ("bin_surface_angle_deg", "hopper_surface_angle_deg", "bin_stress_ratio", "hopper_stress_ratio")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run", help="output folder of a run with the hopper observer")
    parser.add_argument("--every-s", type=float, default=0.05, help="the interval of the rows shown [s]")
    args = parser.parse_args()
    series = grainflow.Run(args.run).series
    missing = [c for c in ("mass_bin_kg", "bin_top_m") + COLUMNS if c not in series]
    if missing:
        raise SystemExit(f"{args.run}/series.csv: no column {missing[0]} (a run of the hopper observer before the "
                         "piles' history was measured)")
    t = series["t_s"]
    share = series["mass_bin_kg"] / (series["mass_bin_kg"] + series["mass_hopper_kg"])
    print("t_s,bin_share," + "bin_top_mm," + ",".join(COLUMNS))
    for target in np.arange(0.0, t[-1] + 1e-12, args.every_s):
        k = int(np.argmin(np.abs(t - target)))
        print(f"{t[k]:.3f},{share[k]:.3f},{1e3 * series['bin_top_m'][k]:.1f},"
              + ",".join(f"{series[c][k]:.2f}" for c in COLUMNS))


if __name__ == "__main__":
    main()
