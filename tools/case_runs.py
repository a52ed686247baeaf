"""Running grainflow cases from the validation tools (column_collapse.py, beverloo.py).

Each run goes into its own folder with its log beside it (FOLDER.log); a folder whose
summary.json exists is taken as done and not run again, so a tool interrupted half-way
continues where it stopped.
"""
import concurrent.futures
import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parent.parent
BINARY = ROOT / "build" / "bin" / "grainflow"


def run_case(binary, case, target, assignments, from_checkpoint=None):
    """Runs `case` into `target` with `--set` for each "PATH=VALUE" of `assignments`, on one
    thread; returns (target, exit code), 0 without running when target has a summary.json."""
    target = pathlib.Path(target)
    if (target / "summary.json").exists():
        return target, 0
    command = [str(binary), "run", str(case), "--out", str(target), "--set", "run.threads=1"]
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
