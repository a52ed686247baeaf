#!/usr/bin/python3
"""One case on several rank counts against one rank (issue 35, item 3): how far series.csv
moves with the rank count, column by column.

    tools/rank_equality.py CASE --ranks 1,2,3,4 --out FOLDER [--grainflow build/bin/grainflow]
                           [--threads 1] [grainflow run's options: --from CHK --set k=v --until T ...]

Runs `mpirun -np R grainflow run CASE --out FOLDER/ranks_R [options]` for each R (one rank
first: the reference), then prints for every other rank count each series.csv column's
largest difference from the one-rank run over its largest magnitude in the one-rank run, the
time of the first row where any column differs beyond 1e-12 of its largest, and the worst
column. A rank count changes only the order of sums (a particle's pair sums where halo copies
are neighbours, the sums over ranks), so the runs agree to round-off at first and then as far
as the flow amplifies round-off. Runs already in FOLDER are kept (delete it to rerun).
Writes FOLDER/rank_equality.csv (ranks, column, largest difference over largest magnitude).
"""

import argparse
import csv
import math
import os
import subprocess
import sys


def read_series(folder):
    with open(os.path.join(folder, "series.csv")) as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in row] for row in rows[1:]]


def differences(reference, other):
    """{column: largest |a - b| over the column's largest |a|}, and the first time any column
    differs beyond 1e-12 of its largest."""
    header, rows = reference
    other_header, other_rows = other
    if other_header != header:
        raise SystemExit("rank_equality.py: the runs' series.csv have different columns")
    worst, first_time = {}, math.inf
    time_column = header.index("t_s")
    for k, name in enumerate(header):
        column = [r[k] for r in rows]
        scale = max([abs(v) for v in column if not math.isnan(v)] + [1e-300])
        largest = 0.0
        for r, s in zip(rows, other_rows):
            a, b = r[k], s[k]
            if math.isnan(a) and math.isnan(b):
                continue
            d = math.inf if math.isnan(a) or math.isnan(b) else abs(a - b) / scale
            largest = max(largest, d)
            if d > 1e-12:
                first_time = min(first_time, r[time_column])
        worst[name] = largest
    return worst, first_time


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("case")
    parser.add_argument("--ranks", default="1,2,3,4")
    parser.add_argument("--out", required=True)
    parser.add_argument("--grainflow", default="build/bin/grainflow")
    parser.add_argument("--threads", default="1", help="OpenMP threads a rank")
    args, run_options = parser.parse_known_args()
    ranks = [int(r) for r in args.ranks.split(",")]
    if ranks[0] != 1:
        ranks = [1] + [r for r in ranks if r != 1]
    env = dict(os.environ, OMP_NUM_THREADS=args.threads, OMPI_MCA_rmaps_base_oversubscribe="1")
    if os.geteuid() == 0:
        env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    for r in ranks:
        folder = os.path.join(args.out, f"ranks_{r}")
        if os.path.exists(os.path.join(folder, "summary.json")):
            continue
        command = ["mpirun", "-np", str(r), "--bind-to", "none", args.grainflow, "run", args.case, "--out", folder,
                   *run_options]
        print(" ".join(command), flush=True)
        if subprocess.run(command, env=env, stdout=subprocess.DEVNULL).returncode != 0:
            sys.exit(f"rank_equality.py: the run on {r} ranks failed: see {folder}/grainflow.log")
    reference = read_series(os.path.join(args.out, "ranks_1"))
    with open(os.path.join(args.out, "rank_equality.csv"), "w", newline="") as f:
        table = csv.writer(f)
        table.writerow(["ranks", "column", "largest_difference_over_largest_magnitude"])
        for r in ranks[1:]:
            worst, first_time = differences(reference, read_series(os.path.join(args.out, f"ranks_{r}")))
            for name, value in worst.items():
                table.writerow([r, name, f"{value:.3g}"])
            name = max(worst, key=worst.get)
            print(f"{r} ranks: first row beyond 1e-12 at t = {first_time:.4g} s; largest difference {worst[name]:.3g} "
                  f"of its largest magnitude ({name})")
            for column in sorted(worst, key=worst.get, reverse=True)[:8]:
                print(f"    {column}: {worst[column]:.3g}")


if __name__ == "__main__":
    main()
