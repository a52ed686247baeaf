#!/usr/bin/python3
"""The mean of series.csv columns over a window of time, one row per run folder, as a
markdown table (docs/validation.md, "The apparatus's depth": the centre plane's speeds).

    tools/series_means.py --from 0.05 --to 0.33 --columns COLUMN[,COLUMN...] RUN_FOLDER [RUN_FOLDER ...]

Each value is the mean over the rows with from <= t_s <= to of the column as the observers
wrote it (rows holding NaN are left out of that column's mean); a column a run lacks is
reported as missing. Nothing is computed but the means.
"""

import argparse
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
import grainflow  # noqa: E402  (the package of this source tree)


def window_mean(series, column, start_s, end_s):
    values = [v for t, v in zip(series["t_s"], series[column]) if start_s <= t <= end_s and not math.isnan(v)]
    return sum(values) / len(values) if values else math.nan


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--from", dest="start_s", type=float, required=True, help="window start [s]")
    parser.add_argument("--to", dest="end_s", type=float, required=True, help="window end [s]")
    parser.add_argument("--columns", required=True, help="series.csv columns, comma-separated")
    parser.add_argument("runs", nargs="+", help="run folders (each with its series.csv)")
    args = parser.parse_args()
    columns = args.columns.split(",")
    print("| run | " + " | ".join(f"{c} ({args.start_s:g}-{args.end_s:g} s)" for c in columns) + " |")
    print("|---|" + "---|" * len(columns))
    for folder in args.runs:
        series = grainflow.read_csv(os.path.join(folder, "series.csv"))
        cells = [f"{window_mean(series, c, args.start_s, args.end_s):.4g}" if c in series else "missing" for c in columns]
        print(f"| {os.path.basename(os.path.normpath(folder))} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
