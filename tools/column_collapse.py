#!/usr/bin/env python3
"""The planar column collapse's table against Lube et al. (2005), from a study's runs.

    build/bin/grainflow study cases/studies/column_collapse_2d.json --jobs 2 --threads 1
    PYTHONPATH=python /usr/bin/python3 tools/column_collapse.py output/studies/column_collapse_2d

reads every finished run of the study folders given (each run's run.json and summary.json:
the law, the aspect ratio a = H0/L0 from the bed, the spacing and the dimensions come from
the run's own case, so a study of other laws, resolutions or the slab in 3-D is read the
same way) and writes per law, spacing and a the run-out (L - L0)/L0 and the final height
H/L0 as mean +- standard error over the seeds, against Lube et al.'s planar fits:
(L - L0)/L0 = 1.2 a for a < 1.8 and 1.9 a^(2/3) for a > 2.8; H/L0 = a for a < 1.15 and
a^(2/5) above (Phys. Rev. E 72, 041301, 2005); then the power laws fitted to the means.

--regression instead reruns the short runs of tests/reference/column_collapse.json (its
"overrides", every law it lists) and rewrites their reference values: do it only when a
change of the physics is meant.
"""
import argparse
import json
import math
import pathlib
import subprocess
import sys

import numpy as np

from study_table import finished_runs, mean_and_error

ROOT = pathlib.Path(__file__).resolve().parent.parent
CASE = ROOT / "cases" / "validation" / "column_collapse_2d.json"
GATE_M = 0.03  # L0: the gate's position in the case


def lube(a):
    runout = 1.2 * a if a < 1.8 else 1.9 * a ** (2 / 3) if a > 2.8 else math.nan
    height = a if a < 1.15 else a ** 0.4
    return runout, height


def floor(case):
    """The floor's friction as the boundary model's parameters name it ("coulomb 0.3")."""
    p = case["boundary"].get("parameters", {})
    return f"{p.get('friction_law', '?')} {p.get('wall_friction', '')}".strip()


def measured(summary, case):
    """((law, floor, spacing [m], dimensions), a, run-out, height) of one run."""
    spacing = case["bed"]["spacing_m"]
    a = round(case["bed"]["counts"][2] * spacing / GATE_M, 6)
    d = summary["deposit"]
    key = (case["constitutive"]["model"], floor(case), spacing, case["dimensions"])
    return key, a, (d["front_m"] - GATE_M) / GATE_M, d["height_m"] / GATE_M


def grouped(folders):
    """{(law, floor, spacing, dimensions): {a: [(run-out, height, summary), ...]}} over the runs."""
    groups = {}
    for _, summary, case in finished_runs(folders):
        key, a, runout, height = measured(summary, case)
        groups.setdefault(key, {}).setdefault(a, []).append((runout, height, summary))
    return groups


def shown(values):
    mean, error, n = mean_and_error(values)
    if mean is None:
        return "-"
    return f"{mean:.2f}" if error is None else f"{mean:.2f} +- {error:.2f}"


def table(groups):
    lines = ["| law | floor | spacing mm | dims | a | done/runs | (L-L0)/L0 | Lube | H/L0 | Lube | packing | "
             "max speed m/s | the others ended |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (law, floor_friction, spacing, dimensions), by_a in sorted(groups.items()):
        for a, runs in sorted(by_a.items()):
            done = [r for r in runs if r[2]["status"] == "done"]
            lube_runout, lube_height = lube(a)
            lube_runout = "-" if math.isnan(lube_runout) else f"{lube_runout:.2f}"
            packing = mean_and_error([r[2]["deposit"]["packing"] for r in done])[0]
            speed = max((r[2]["deposit"]["max_speed_m_per_s"] for r in done), default=math.nan)
            ended = ", ".join(f"{r[2]['status']} at {r[2]['end_time_s']:.3f} s" for r in runs if r[2]["status"] != "done")
            lines.append(f"| {law} | {floor_friction} | {spacing * 1e3:g} | {dimensions} | {a:g} | {len(done)}/{len(runs)} | "
                         f"{shown([r[0] for r in done])} | {lube_runout} | {shown([r[1] for r in done])} | "
                         f"{lube_height:.2f} | {'-' if packing is None else f'{packing:.3f}'} | {speed:.2g} | {ended} |")
    return "\n".join(lines) + "\n"


def exponents(groups):
    """The power laws (L - L0)/L0 ~ a^n and H/L0 ~ a^m fitted to the means over a >= 1 where
    every run finished, against Balmforth & Kerswell (J. Fluid Mech. 538, 2005): n = 0.9 +/- 0.1
    in wide channels, 0.65 +/- 0.05 in narrow slots, m = 0.4 or 0.5; Lube et al.'s planar
    n = 2/3 (a > 2.8), m = 0.4."""
    lines = ["", "| law | floor | spacing mm | dims | aspect ratios fitted | run-out exponent n | height exponent m |",
             "|---|---|---|---|---|---|---|"]
    for (law, floor_friction, spacing, dimensions), by_a in sorted(groups.items()):
        points = [(a, np.mean([r[0] for r in runs]), np.mean([r[1] for r in runs])) for a, runs in sorted(by_a.items())
                  if a >= 1 and all(r[2]["status"] == "done" for r in runs)]
        points = [p for p in points if p[1] > 0]
        if len(points) < 2:
            continue
        log_a = [math.log(p[0]) for p in points]
        n = np.polyfit(log_a, [math.log(p[1]) for p in points], 1)[0]
        m = np.polyfit(log_a, [math.log(p[2]) for p in points], 1)[0]
        lines.append(f"| {law} | {floor_friction} | {spacing * 1e3:g} | {dimensions} | {', '.join(f'{p[0]:g}' for p in points)} | "
                     f"{n:.2f} | {m:.2f} |")
    return "\n".join(lines) + "\n" if len(lines) > 3 else ""


def regenerate_reference(binary, out):
    path = ROOT / "tests" / "reference" / "column_collapse.json"
    reference = json.loads(path.read_text())
    for law in reference["laws"]:
        target = out / f"regression_{law}"
        command = [str(binary), "run", str(CASE), "--out", str(target), "--set", f"constitutive.model={law}"]
        for assignment in reference["overrides"] + reference.get("law_overrides", {}).get(law, []):
            command += ["--set", assignment]
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
        d = json.loads((target / "summary.json").read_text())["deposit"]
        reference["laws"][law] = {"front_m": d["front_m"], "height_m": d["height_m"], "packing": d["packing"]}
        print(f"{law}: {reference['laws'][law]}")
    path.write_text(json.dumps(reference, indent=2) + "\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("studies", nargs="*", type=pathlib.Path, help="study folders (output/studies/<study>)")
    parser.add_argument("--regression", action="store_true",
                        help="rewrite tests/reference/column_collapse.json from fresh runs")
    parser.add_argument("--binary", type=pathlib.Path, default=ROOT / "build" / "bin" / "grainflow")
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "output" / "column_collapse_regression",
                        help="--regression's run folders")
    args = parser.parse_args()
    if args.regression:
        regenerate_reference(args.binary, args.out)
        return
    if not args.studies:
        parser.error("name a study folder (or --regression)")
    groups = grouped(args.studies)
    if not groups:
        sys.exit(f"{', '.join(map(str, args.studies))}: no finished run (<run>_seed<k>/summary.json)")
    sys.stdout.write(table(groups) + exponents(groups))


if __name__ == "__main__":
    main()
