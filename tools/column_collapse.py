#!/usr/bin/env python3
"""The planar column collapse (cases/validation/column_collapse_2d.json) for several laws,
aspect ratios and resolutions, and its table against Lube et al. (2005).

    PYTHONPATH=python python3 tools/column_collapse.py --laws almansi mu_i \
        --aspect-ratios 0.5 1 2 4 --spacings 2.5e-3 --jobs 2 --out output/column_collapse

--dimensions 3 runs the slab in 3-D instead: the case's depth (5 mm, symmetry planes in front
and behind) filled with layers of particles, the 3-D kernel (docs/model.md section 9).

Each run goes to OUT/<law>_a<aspect>_s<spacing mm>[_3d]; a run whose summary.json exists is not
run again (--report alone rebuilds the table). --regression instead reruns the short runs of
tests/reference/column_collapse.json (its "overrides", every law it lists) and rewrites
their reference values: do it only when a change of the physics is meant. The table (OUT/table.md) gives per run the
run-out (L - L0)/L0 and the final height H/L0 against Lube et al.'s planar fits:
(L - L0)/L0 = 1.2 a for a < 1.8 and 1.9 a^(2/3) for a > 2.8; H/L0 = a for a < 1.15 and
a^(2/5) above (Phys. Rev. E 72, 041301, 2005), the deposit's interior packing and the
largest speed behind its front at the end.
"""
import json
import math
import subprocess
import sys

import numpy as np

from case_runs import ROOT, add_dimensions_option, layers_across_depth, parser_with_common_options, run_all, run_case

CASE = ROOT / "cases" / "validation" / "column_collapse_2d.json"
GATE_M = 0.03  # L0: the gate's position in the case


def lube(a):
    runout = 1.2 * a if a < 1.8 else 1.9 * a ** (2 / 3) if a > 2.8 else math.nan
    height = a if a < 1.15 else a ** 0.4
    return runout, height


def folder(out, law, a, spacing, dimensions=2):
    return out / (f"{law}_a{a:g}_s{spacing * 1e3:g}mm" + ("_3d" if dimensions == 3 else ""))


def run(binary, out, law, a, spacing, dimensions, extra):
    nx, nz = round(GATE_M / spacing), round(a * GATE_M / spacing)
    ny = layers_across_depth(json.loads(CASE.read_text()), spacing, dimensions)
    # Beyond a = 4 the fronts reach the case's far wall (0.36 m: 11 L0 from the gate); 0.6 m
    # leaves 19 L0 (Lube's run-out at a = 8 is 7.6 L0).
    longer = ["geometry.domain.max_m=[0.6,0.005,0.26]"] if a > 4 else []
    return run_case(binary, CASE, folder(out, law, a, spacing, dimensions),
                    [f"dimensions={dimensions}", f"constitutive.model={law}", f"bed.spacing_m={spacing}",
                     f"bed.counts=[{nx},{ny},{nz}]", "output.snapshot_interval_s=0.1"] + longer + extra)


def measured(target):
    """(aspect ratio, run-out (L - L0)/L0, final height H/L0, summary, case) of one run."""
    summary = json.loads((target / "summary.json").read_text())
    case = json.loads((target / "run.json").read_text())["case"]
    a = case["bed"]["counts"][2] * case["bed"]["spacing_m"] / GATE_M
    d = summary["deposit"]
    return a, (d["front_m"] - GATE_M) / GATE_M, d["height_m"] / GATE_M, summary, case


def row(target):
    a, runout, height, summary, case = measured(target)
    spacing, d = case["bed"]["spacing_m"], summary["deposit"]
    lube_runout, lube_height = lube(a)
    return (f"| {case['constitutive']['model']} | {a:g} | {spacing * 1e3:g} | {runout:.2f} | {lube_runout:.2f} | "
            f"{height:.2f} | {lube_height:.2f} | {d['packing']:.3f} | {d['max_speed_m_per_s']:.2g} | "
            f"{summary['status']} |")


def exponents(out, laws, aspect_ratios, spacings, dimensions):
    """The power laws (L - L0)/L0 ~ a^n and H/L0 ~ a^m fitted over the finished runs with
    a >= 1, per law and spacing, against Balmforth & Kerswell (J. Fluid Mech. 538, 2005):
    n = 0.9 +/- 0.1 in wide channels, 0.65 +/- 0.05 in narrow slots; H0/H ~ a^0.6 (wide),
    a^0.5 (narrow), so m = 0.4 or 0.5; and Lube et al.'s planar n = 2/3 (a > 2.8), m = 0.4."""
    lines = ["", "| law | spacing mm | aspect ratios fitted | run-out exponent n | height exponent m |", "|---|---|---|---|---|"]
    for law in laws:
        for s in spacings:
            runs = [measured(folder(out, law, a, s, dimensions)) for a in aspect_ratios
                    if a >= 1 and (folder(out, law, a, s, dimensions) / "summary.json").exists()]
            points = [r[:3] for r in runs if r[3]["status"] == "done" and r[1] > 0]
            if len(points) < 2:
                continue
            log_a = [math.log(p[0]) for p in points]
            n = np.polyfit(log_a, [math.log(p[1]) for p in points], 1)[0]
            m = np.polyfit(log_a, [math.log(p[2]) for p in points], 1)[0]
            lines.append(f"| {law} | {s * 1e3:g} | {', '.join(f'{p[0]:g}' for p in points)} | {n:.2f} | {m:.2f} |")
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
    parser = parser_with_common_options(__doc__, ["almansi", "infinitesimal", "mu_i", "drucker_prager"], [2.5e-3],
                                        "column_collapse")
    add_dimensions_option(parser)
    parser.add_argument("--aspect-ratios", nargs="+", type=float, default=[0.5, 1, 2, 4, 8])
    parser.add_argument("--regression", action="store_true",
                        help="rewrite tests/reference/column_collapse.json from fresh runs")
    args = parser.parse_args()
    if args.regression:
        regenerate_reference(args.binary, args.out)
        return
    runs = [(law, a, s) for law in args.laws for a in args.aspect_ratios for s in args.spacings]
    if not args.report:
        run_all(args.jobs, [lambda r=r: run(args.binary, args.out, *r, args.dimensions, args.set) for r in runs])
    lines = ["| law | a | spacing mm | (L-L0)/L0 | Lube | H/L0 | Lube | packing | max speed m/s | status |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for law, a, s in runs:
        target = folder(args.out, law, a, s, args.dimensions)
        lines.append(row(target) if (target / "summary.json").exists() else f"| {law} | {a:g} | {s * 1e3:g} | no result |")
    table = "\n".join(lines) + "\n" + exponents(args.out, args.laws, args.aspect_ratios, args.spacings, args.dimensions)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "table.md").write_text(table)
    sys.stdout.write(table)


if __name__ == "__main__":
    main()
