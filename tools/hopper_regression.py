#!/usr/bin/env python3
"""Regenerates tests/reference/hopper_2d.json, the reference of the hopper's regression test
(tests/test_hopper_regression.cpp): runs its case with its overrides once per replicate seed
and writes each metric's mean and sample standard deviation over them, with the values.

    PYTHONPATH=python /usr/bin/python3 tools/hopper_regression.py --jobs 2

Do it only when a change of the physics is meant, and say so in the commit. --check also runs
the test's own seed and prints how far each of its metrics lies from the mean, in standard
deviations. Each run goes to OUT/seed<K> with its log beside it; what an earlier call left
there is removed first, so that the reference is always this build's.
"""
import argparse
import json
import pathlib
import shutil
import statistics

from case_runs import BINARY, ROOT, run_all, run_case

REFERENCE = ROOT / "tests" / "reference" / "hopper_2d.json"


def value_at(summary, dotted_key):
    value = summary
    for key in dotted_key.split("."):
        value = value[key]
    return float(value)


def run_seed(binary, reference, out, seed):
    return run_case(binary, ROOT / reference["case"], out / f"seed{seed}",
                    reference["overrides"] + [f"run.seed={seed}"], threads=1)


def metrics_of(target, reference):
    summary = json.loads((target / "summary.json").read_text())
    if summary["status"] != "done":
        raise SystemExit(f"{target}: the run ended {summary['status']}; no reference from it")
    return {key: value_at(summary, key) for key in reference["metrics"]}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "output" / "hopper_regression")
    parser.add_argument("--binary", type=pathlib.Path, default=BINARY)
    parser.add_argument("--check", action="store_true", help="run the test's seed too and show its distances")
    args = parser.parse_args()
    reference = json.loads(REFERENCE.read_text())
    seeds = reference["replicate_seeds"] + ([reference["test_seed"]] if args.check else [])
    for seed in seeds:  # an earlier build's runs would pass for this one's (run_case skips finished runs)
        shutil.rmtree(args.out / f"seed{seed}", ignore_errors=True)
    for target, code in run_all(args.jobs, [lambda s=s: run_seed(args.binary, reference, args.out, s) for s in seeds]):
        if code != 0:
            raise SystemExit(f"{target}: exit {code} (its log: {target}.log)")
    runs = [metrics_of(args.out / f"seed{s}", reference) for s in reference["replicate_seeds"]]
    for key, metric in reference["metrics"].items():
        values = [run[key] for run in runs]
        metric.update(mean=statistics.mean(values), standard_deviation=statistics.stdev(values), values=values)
    REFERENCE.write_text(json.dumps(reference, indent=2) + "\n")
    print(f"wrote {REFERENCE}")
    if args.check:
        tested = metrics_of(args.out / f"seed{reference['test_seed']}", reference)
        for key, metric in reference["metrics"].items():
            tolerance = max(reference["tolerance_standard_deviations"] * metric["standard_deviation"],
                            reference["tolerance_floor_fraction"] * abs(metric["mean"]))
            print(f"{key}: seed {reference['test_seed']} {tested[key]:.4g}, mean {metric['mean']:.4g} "
                  f"+- {metric['standard_deviation']:.2g} (sd), {(tested[key] - metric['mean']) / metric['standard_deviation']:+.2f} sd, "
                  f"{'within' if abs(tested[key] - metric['mean']) <= tolerance else 'BEYOND'} the tolerance {tolerance:.3g}")


if __name__ == "__main__":
    main()
