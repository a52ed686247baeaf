"""Running grainflow cases from the validation tools (column_collapse.py, beverloo.py).

Each run goes into its own folder with its log beside it (FOLDER.log); a run that came to
its end (done, unstable) is not run again, so a tool interrupted half-way continues where it
stopped; an interrupted run is run again from its start.
"""
import argparse
import concurrent.futures
import json
import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parent.parent
BINARY = ROOT / "build" / "bin" / "grainflow"


def parser_with_common_options(doc, laws, spacings_m, out_name):
    """The validation tools' command line: --laws, --spacings, --jobs, --set, --out,
    --binary and --report, with the tool's defaults; the tool adds its own axes."""
    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--laws", nargs="+", default=laws)
    parser.add_argument("--spacings", nargs="+", type=float, default=spacings_m, help="lattice spacings [m]")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--set", action="append", default=[], help="extra PATH=VALUE for every run")
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "output" / out_name)
    parser.add_argument("--binary", type=pathlib.Path, default=BINARY)
    parser.add_argument("--report", action="store_true", help="only rebuild the tables from the folders")
    return parser


def add_dimensions_option(parser):
    """--dimensions 2|3 for the tools whose case can run as the slab in 3-D."""
    parser.add_argument("--dimensions", type=int, choices=[2, 3], default=2,
                        help="3: the slab in 3-D, the case's depth between its symmetry planes filled with layers "
                             "of particles, the 3-D kernel (docs/model.md section 9)")


def layers_across_depth(case, spacing_m, dimensions):
    """The bed's particle count across the slab's depth: 1 in 2-D, the case's domain depth
    over the spacing in 3-D."""
    if dimensions == 2:
        return 1
    domain = case["geometry"]["domain"]
    return round((domain["max_m"][1] - domain["min_m"][1]) / spacing_m)


def finished(target):
    """Whether the run in `target` came to its end: done, or stopped by the run itself
    (unstable, not settled). An interrupted run leaves a summary.json too, and is run again."""
    summary = pathlib.Path(target) / "summary.json"
    return summary.exists() and json.loads(summary.read_text()).get("status") != "interrupted"


def run_case(binary, case, target, assignments, from_checkpoint=None, threads=1):
    """Runs `case` into `target` with `--set` for each "PATH=VALUE" of `assignments`, on
    `threads` threads; returns (target, exit code), 0 without running when the run in target
    came to its end."""
    target = pathlib.Path(target)
    if finished(target):
        return target, 0
    command = [str(binary), "run", str(case), "--out", str(target), "--set", f"run.threads={threads}"]
    if from_checkpoint is not None:
        command += ["--from", str(from_checkpoint)]
    for assignment in assignments:
        command += ["--set", assignment]
    target.mkdir(parents=True, exist_ok=True)
    with open(target.parent / (target.name + ".log"), "w") as log:
        code = subprocess.call(command, stdout=log, stderr=subprocess.STDOUT)
    return target, code


def run_all(jobs, runs):
    """Calls each of `runs` (callables returning (target, exit code)) on a pool of `jobs`,
    printing each one's exit code as it ends; returns the list of (target, code)."""
    results = []
    with concurrent.futures.ThreadPoolExecutor(jobs) as pool:
        for target, code in pool.map(lambda run: run(), runs):
            print(f"{target.name}: exit {code}", flush=True)
            results.append((target, code))
    return results
