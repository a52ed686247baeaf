#!/usr/bin/env python3
"""The wall time of 1.0 s of the paper's 2-D hopper for each constitutive law (issue 16's
benchmark), with the time step each law allows.

    PYTHONPATH=python python3 tools/law_wall_time.py --laws almansi infinitesimal mu_i drucker_prager \
        --rounds 1 --threads 2 --out output/law_wall_time

Each law settles its own bed once (OUT/<law>_settled, not timed), then runs t = 0-1.0 s from
it with the leapfrog at the largest Courant number it accepts, at most 0.7 (asked of
`grainflow check`: a law that refuses 0.7 names its largest), a law the case refuses too; the rounds alternate the laws
(OUT/<law>_round<k>). The table gives the runs' own run_wall_time_s (summary.json), medians
over the rounds, and the ratio to almansi's. Run it alone: on 2 cores a run beside it
measures nothing. A finished run is not run again (--report alone rebuilds the table).
"""
import argparse
import json
import pathlib
import re
import statistics
import subprocess

ROOT = pathlib.Path(__file__).resolve().parent.parent
BINARY = ROOT / "build" / "bin" / "grainflow"
CASE = ROOT / "cases" / "hopper_vacuum_2d.json"
LONGEST_COURANT_NUMBER = 0.7  # the leapfrog's, docs/performance.md "The 1.0 s run in air"


def finished(target):
    """Whether the run in `target` came to its end: done, or stopped by the run itself
    (unstable, not settled). An interrupted run leaves a summary.json too, and is run again."""
    summary = pathlib.Path(target) / "summary.json"
    return summary.exists() and json.loads(summary.read_text()).get("status") != "interrupted"


def run_case(binary, target, assignments, from_checkpoint=None, threads=1):
    """Runs the case into `target` with `--set` for each "PATH=VALUE" of `assignments`, alone
    (a benchmark: not a study, whose runs share the cores), its log beside it; returns (target,
    exit code), 0 without running when the run in target came to its end."""
    if finished(target):
        return target, 0
    command = [str(binary), "run", str(CASE), "--out", str(target), "--set", f"run.threads={threads}"]
    if from_checkpoint is not None:
        command += ["--from", str(from_checkpoint)]
    for assignment in assignments:
        command += ["--set", assignment]
    target.mkdir(parents=True, exist_ok=True)
    with open(target.parent / (target.name + ".log"), "w") as log:
        return target, subprocess.call(command, stdout=log, stderr=subprocess.STDOUT)


def courant_number(binary, law):
    """0.7, or the largest the law accepts when it refuses 0.7 (its refusal names it)."""
    command = [str(binary), "check", str(CASE), "--set", f"constitutive.model={law}", "--set", "sph.integrator=leapfrog",
               "--set", f"sph.courant_number={LONGEST_COURANT_NUMBER}", "--set", "refused_constitutive_laws={}"]
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode == 0:
        return LONGEST_COURANT_NUMBER
    refusal = re.search(r"/sph/courant_number: expected at most ([0-9.eE+-]+)", result.stderr + result.stdout)
    if not refusal:
        raise SystemExit(f"{law}: grainflow check failed:\n{result.stderr}{result.stdout}")
    return float(refusal.group(1))


def assignments(law, courant):
    # A law the case refuses is run anyway: what it costs until it fails is the measurement.
    return [f"constitutive.model={law}", "sph.integrator=leapfrog", f"sph.courant_number={courant}",
            "refused_constitutive_laws={}"]


def report(out, laws, rounds):
    lines = ["| law | Courant | steps | mean time step [s] | wall time of 1.0 s [s] | rounds | against almansi |",
             "|---|---|---|---|---|---|---|"]
    medians = {}
    for law in laws:
        runs = [out / f"{law}_round{k}" for k in range(rounds) if finished(out / f"{law}_round{k}")]
        summaries = [json.loads((r / "summary.json").read_text()) for r in runs]
        done = [s for s in summaries if s["status"] == "done"]
        if not done:
            ended = "not run"
            if summaries:
                wall = summaries[0].get("run_wall_time_s")
                ended = f"{summaries[0]['status']} at t = {summaries[0]['end_time_s']:.3f} s" + (
                    f", after {wall:.0f} s" if wall is not None else "")
            lines.append(f"| {law} | | | | {ended} | | |")
            continue
        case = json.loads((runs[0] / "run.json").read_text())["case"]
        wall = statistics.median(s["run_wall_time_s"] for s in done)
        settle_steps = json.loads((out / f"{law}_settled" / "summary.json").read_text())["steps"]
        steps = statistics.median(s["steps"] - settle_steps for s in done)
        medians[law] = wall
        ratio = f"{wall / medians['almansi']:.2f}" if "almansi" in medians else ""
        lines.append(f"| {law} | {case['sph']['courant_number']:g} | {steps:.0f} | {case['run']['end_time_s'] / steps:.3g} | "
                     f"{wall:.0f} | {len(done)} | {ratio} |")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--laws", nargs="+", default=["almansi", "infinitesimal", "mu_i", "drucker_prager"])
    parser.add_argument("--rounds", type=int, default=1)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "output" / "law_wall_time")
    parser.add_argument("--binary", type=pathlib.Path, default=BINARY)
    parser.add_argument("--report", action="store_true", help="only rebuild the table from the folders")
    args = parser.parse_args()
    if not args.report:
        courant = {law: courant_number(args.binary, law) for law in args.laws}
        for law in args.laws:
            target, code = run_case(args.binary, args.out / f"{law}_settled",
                                    assignments(law, courant[law]) + ["run.end_time_s=0"], threads=args.threads)
            print(f"{target.name}: exit {code}", flush=True)
        for k in range(args.rounds):
            for law in args.laws:
                target, code = run_case(args.binary, args.out / f"{law}_round{k}", assignments(law, courant[law]),
                                        from_checkpoint=args.out / f"{law}_settled" / "settled.chk", threads=args.threads)
                print(f"{target.name}: exit {code}", flush=True)
    print(report(args.out, args.laws, args.rounds))


if __name__ == "__main__":
    main()
