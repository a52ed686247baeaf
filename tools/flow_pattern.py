#!/usr/bin/env python3
"""Mass flow or funnel flow, as the hopper observer measures it (its series columns
hopper_still_fraction and hopper_outer_over_middle_speed, and its summary's flow_pattern).

    build/bin/grainflow study cases/studies/flow_pattern_2d.json --jobs 2 --threads 1
    PYTHONPATH=python /usr/bin/python3 tools/flow_pattern.py output/studies/flow_pattern_2d/*_seed*

For each run folder: the share of the grains above the outlet that are at rest (slower than
the observer's quasi_static_speed_m_per_s, 1 mm/s) and the median speed of those in the outer
quarters of their width over that of those in the middle half, as the mean over the
observer's window and the range of its rows there; then the discharged fraction at the end
and the peak flow rate. In funnel flow a stagnant zone stays beside the outlet while a core
drains above it; in mass flow every grain in the hopper moves. The definitions are the
observer's (plugins/observers/hopper/hopper.cpp, FlowPattern); this tool only formats them.
"""
import argparse
import math

import numpy as np

import grainflow


def percent_range(values):
    finite = values[np.isfinite(values)]
    return f"{100 * finite.min():.1f}-{100 * finite.max():.1f} %" if finite.size else "-"


def plain_range(values):
    finite = values[np.isfinite(values)]
    return f"{finite.min():.2f}-{finite.max():.2f}" if finite.size else "-"


def row(folder):
    run = grainflow.Run(folder)
    hopper = run.summary["hopper"]
    pattern = hopper["flow_pattern"]
    series = run.series
    t = series["t_s"]
    window = (t >= pattern["from_s"]) & (t <= pattern["to_s"])
    still, ratio = series["hopper_still_fraction"][window], series["hopper_outer_over_middle_speed"][window]
    mean_still = pattern["still_fraction"] if pattern["still_fraction"] is not None else math.nan
    mean_ratio = pattern["outer_over_middle_speed"] if pattern["outer_over_middle_speed"] is not None else math.nan
    return (f"| {folder} | {100 * mean_still:.1f} % ({percent_range(still)}) | {mean_ratio:.2f} ({plain_range(ratio)}) | "
            f"{100 * hopper['discharged_fraction']:.1f} % by {run.summary['end_time_s']:.2f} s | "
            f"{hopper['peak_flow_rate_kg_per_s']:.3f} |")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", help="run folders (each with the hopper observer)")
    args = parser.parse_args()
    print("| run | grains in the hopper at rest: mean (range) | outer quarters' median speed over the middle half's: "
          "mean (range) | discharged | peak Q [kg/s] |")
    print("|---|---|---|---|---|")
    for folder in args.runs:
        print(row(folder))


if __name__ == "__main__":
    main()
