#!/usr/bin/env python3
"""Regenerates tests/reference/hopper_2d.json, the reference of the hopper's regression test
(tests/test_hopper_regression.cpp), from the runs of its study: each metric's mean and sample
standard deviation over the replicate seeds, with the values.

    build/bin/grainflow study cases/studies/hopper_regression_2d.json --jobs 2
    PYTHONPATH=python /usr/bin/python3 tools/hopper_regression.py output/studies/hopper_regression_2d

Do it only when a change of the physics is meant, and say so in the commit; a study folder of
another build's runs would pass for this one's (rerun the study into a fresh --out). The
study's case and set must be the reference's case and overrides (run.threads aside): the test
runs the reference's, so a study of another set-up is refused. --check prints how far the
test's own seed (0, also in the study) lies from the mean, in standard deviations.
"""
import argparse
import json
import pathlib
import statistics
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
REFERENCE = ROOT / "tests" / "reference" / "hopper_2d.json"
STUDY = ROOT / "cases" / "studies" / "hopper_regression_2d.json"


def value_at(summary, dotted_key):
    value = summary
    for key in dotted_key.split("."):
        value = value[key]
    return float(value)


def metrics_of(target, reference):
    if not (target / "summary.json").exists():
        sys.exit(f"{target}: no summary.json (run the study first)")
    summary = json.loads((target / "summary.json").read_text())
    if summary["status"] != "done":
        sys.exit(f"{target}: the run ended {summary['status']}; no reference from it")
    return {key: value_at(summary, key) for key in reference["metrics"]}


def check_study_matches(reference):
    study = json.loads(STUDY.read_text())
    study_case = (STUDY.parent / study["case"]).resolve()
    overrides = [o for o in reference["overrides"] if not o.startswith("run.threads=")]
    if study_case != (ROOT / reference["case"]).resolve() or study["set"] != overrides:
        sys.exit(f"{STUDY}: its case and set are not {REFERENCE.name}'s case and overrides ({reference['case']}, "
                 f"{overrides}); make them the same first")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("study_folder", type=pathlib.Path, help="the study's folder (output/studies/hopper_regression_2d)")
    parser.add_argument("--check", action="store_true", help="show the test seed's distances from the mean")
    args = parser.parse_args()
    reference = json.loads(REFERENCE.read_text())
    check_study_matches(reference)
    runs = [metrics_of(args.study_folder / f"seed{s}", reference) for s in reference["replicate_seeds"]]
    for key, metric in reference["metrics"].items():
        values = [run[key] for run in runs]
        metric.update(mean=statistics.mean(values), standard_deviation=statistics.stdev(values), values=values)
    REFERENCE.write_text(json.dumps(reference, indent=2) + "\n")
    print(f"wrote {REFERENCE}")
    if args.check:
        tested = metrics_of(args.study_folder / f"seed{reference['test_seed']}", reference)
        for key, metric in reference["metrics"].items():
            tolerance = max(reference["tolerance_standard_deviations"] * metric["standard_deviation"],
                            reference["tolerance_floor_fraction"] * abs(metric["mean"]))
            print(f"{key}: seed {reference['test_seed']} {tested[key]:.4g}, mean {metric['mean']:.4g} "
                  f"+- {metric['standard_deviation']:.2g} (sd), {(tested[key] - metric['mean']) / metric['standard_deviation']:+.2f} sd, "
                  f"{'within' if abs(tested[key] - metric['mean']) <= tolerance else 'BEYOND'} the tolerance {tolerance:.3g}")


if __name__ == "__main__":
    main()
