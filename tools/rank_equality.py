#!/usr/bin/python3
"""One case on several rank counts against one rank (issue 35, item 3): how far series.csv
moves with the rank count, column by column.

    tools/rank_equality.py CASE --ranks 1,2,3,4 --out FOLDER [--grainflow build/bin/grainflow]
                           [--threads 1] [--columns a,b,...] [--at 0.005,0.01,0.05]
                           [--against FOLDER ...] [grainflow run's options: --from CHK --set k=v --until T ...]

Runs `mpirun -np R grainflow run CASE --out FOLDER/ranks_R [options]` for each R (one rank
first: the reference), then prints for every other rank count (and every folder given with
--against, such as a one-rank run with a perturbation of round-off's size: the control) each
column's difference from the one-rank run over the column's largest magnitude there: the
first time it exceeds 1e-9, its value at the --at times and its largest. A rank count changes
only the order of sums (a particle's pair sums where halo copies are neighbours, the sums
over ranks), so the runs agree to round-off at first and then as far as the flow amplifies
round-off. Columns of few particles (a pile's angle before there is a pile) or of round-off
itself (a solver's residual) differ by their whole size: --columns names those to show.
Runs already in FOLDER are kept (delete it to rerun). Writes FOLDER/rank_equality.csv (the
compared run, column, largest difference over largest magnitude).
"""

import argparse
import csv
import math
import os
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
import grainflow  # noqa: E402  (the package of this source tree)


def read_series(folder):
    """series.csv's columns by name, as the Python package reads them."""
    return grainflow.read_csv(os.path.join(folder, "series.csv"))


def differences(reference, other):
    """{column: [(t, |a - b| over the column's largest |a|) for each row]}."""
    if list(other) != list(reference):
        raise SystemExit("rank_equality.py: the runs' series.csv have different columns")
    out = {}
    for name, column in reference.items():
        scale = max([abs(v) for v in column if not math.isnan(v)] + [1e-300])
        out[name] = []
        for t, a, b in zip(reference["t_s"], column, other[name]):
            d = 0.0 if math.isnan(a) and math.isnan(b) else math.inf if math.isnan(a) or math.isnan(b) else abs(a - b) / scale
            out[name].append((float(t), float(d)))
    return out


def report(label, table, columns, times):
    print(f"{label}: each column's difference from one rank over its largest magnitude")
    print(f"    {'column':34s} {'first > 1e-9 [s]':>16s} " + " ".join(f"{'t=' + format(t, 'g'):>9s}" for t in times)
          + f" {'largest':>9s}")
    for name in columns:
        rows = table[name]
        first = next((t for t, d in rows if d > 1e-9), None)
        at = [min(rows, key=lambda row: abs(row[0] - t))[1] for t in times]
        print(f"    {name:34s} {('-' if first is None else format(first, '.4g')):>16s} "
              + " ".join(f"{d:9.2e}" for d in at) + f" {max(d for _, d in rows):9.2e}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("case")
    parser.add_argument("--ranks", default="1,2,3,4")
    parser.add_argument("--out", required=True)
    parser.add_argument("--grainflow", default="build/bin/grainflow")
    parser.add_argument("--threads", default="1", help="OpenMP threads a rank")
    parser.add_argument("--columns", default="", help="the columns to show (default: all)")
    parser.add_argument("--at", default="", help="times [s] at which to show the differences")
    parser.add_argument("--against", action="append", default=[], help="another run's folder to compare")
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
    compared = [(f"{r} ranks", os.path.join(args.out, f"ranks_{r}")) for r in ranks[1:]]
    compared += [(folder, folder) for folder in args.against]
    columns = [c for c in args.columns.split(",") if c] or [c for c in reference[0] if c != "t_s"]
    times = [float(t) for t in args.at.split(",") if t]
    with open(os.path.join(args.out, "rank_equality.csv"), "w", newline="") as f:
        table = csv.writer(f)
        table.writerow(["compared", "column", "largest_difference_over_largest_magnitude"])
        for label, folder in compared:
            result = differences(reference, read_series(folder))
            for name, rows in result.items():
                table.writerow([label, name, f"{max(d for _, d in rows):.3g}"])
            report(label, result, columns, times)


if __name__ == "__main__":
    main()
