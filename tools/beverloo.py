#!/usr/bin/env python3
"""Beverloo's law for a slot in a vacuum (cases/validation/beverloo_slot_2d.json): the mean
mass flow rate against the slit width for several laws, and the fit of Beverloo's slot form.

    PYTHONPATH=python python3 tools/beverloo.py --laws mu_i almansi \
        --widths-mm 10 20 30 40 50 --jobs 2 --out output/beverloo

Per law, the first width's run settles the bed (slit closed) and saves settled.chk; the
other widths branch from it (the closed slit makes the settled bed the same for every
width). Each run goes to OUT/<law>_s<spacing mm>_b<width mm>[_3d]; a run whose summary.json
exists is not run again (--report alone rebuilds the table). --dimensions 3 runs the slab in
3-D: the case's 5 mm depth between its symmetry planes filled with layers of particles.

The slot form (Nedderman 1992, after Beverloo et al. 1961): W = C rho_b sqrt(g) L (b - b0)^(3/2),
b0 = k d the empty annulus, L the slot's length (the slab's depth), rho_b the bed's bulk
density. Q^(2/3) is linear in b, so a straight line through (b, Q^(2/3)) gives b0 (where it
crosses zero) and C (from its slope); a free exponent n of Q = A (b - b0)^n is fitted too.
The steadiness check: the rates over the window's first and second halves.

    PYTHONPATH=python python3 tools/beverloo.py --study output/studies/slit_width_vacuum_2d

fits each seed of a slit-width study (cases/studies/slit_width_vacuum_2d.json: runs
slit_mm-<b>_seed<k>) on its own and gives C, b0 and n as mean +- standard error over the seeds.
"""
import json
import math
import pathlib
import re
import sys

import numpy as np

from case_runs import ROOT, add_dimensions_option, layers_across_depth, parser_with_common_options, run_all, run_case
from study_table import mean_and_error

CASE = ROOT / "cases" / "validation" / "beverloo_slot_2d.json"
GRAVITY_M_PER_S2 = 9.81


def folder(out, law, spacing_m, width_m, dimensions):
    return out / (f"{law}_s{spacing_m * 1e3:g}mm_b{width_m * 1e3:g}mm" + ("_3d" if dimensions == 3 else ""))


def resolution(spacing_m, dimensions):
    """The case's bed (300 x 150 mm) at another lattice spacing, in the plane or as the slab in 3-D."""
    case = json.loads(CASE.read_text())
    base = case["bed"]
    nx, nz = (round(base["counts"][axis] * base["spacing_m"] / spacing_m) for axis in (0, 2))
    ny = layers_across_depth(case, spacing_m, dimensions)
    return [f"dimensions={dimensions}", f"bed.spacing_m={spacing_m}", f"bed.counts=[{nx},{ny},{nz}]"]


def runs_of_law(binary, out, law, spacing_m, widths_m, dimensions, extra):
    """The first width settles and runs; then the others from its settled bed."""
    assignments = [f"constitutive.model={law}"] + resolution(spacing_m, dimensions) + extra
    first = folder(out, law, spacing_m, widths_m[0], dimensions)
    results = [run_case(binary, CASE, first, assignments + [f"geometry.hopper_bottom.slit_width_m={widths_m[0]}"])]
    settled = first / "settled.chk"
    for width in widths_m[1:]:
        if not settled.exists():
            break
        results.append(run_case(binary, CASE, folder(out, law, spacing_m, width, dimensions),
                                assignments + [f"geometry.hopper_bottom.slit_width_m={width}"], settled))
    return results


def measured(target):
    """(slit width [m], mean Q [kg/s], the rates over the window's two halves [kg/s], slot length [m],
    the bed's bulk density [kg/m3], summary.json) of one run."""
    summary = json.loads((target / "summary.json").read_text())
    case = json.loads((target / "run.json").read_text())["case"]
    series = np.genfromtxt(target / "series.csv", delimiter=",", names=True)
    window = summary["mass_flow"]["mean_rate_kg_per_s"]
    t0, t1 = window["from_s"], window["to_s"]
    middle = 0.5 * (t0 + t1)
    halves = [(np.interp(b, series["t_s"], series["mass_flow_mass_kg"])
               - np.interp(a, series["t_s"], series["mass_flow_mass_kg"])) / (b - a) for a, b in ((t0, middle), (middle, t1))]
    domain, bed = case["geometry"]["domain"], case["bed"]
    length_m = domain["max_m"][1] - domain["min_m"][1]
    bulk_density = summary["mass_kg"] / (bed["counts"][0] * bed["counts"][2] * bed["spacing_m"] ** 2 * length_m)
    return (case["geometry"]["hopper_bottom"]["slit_width_m"], window["value"], halves, length_m, bulk_density,
            summary)


def fit(points, length_m, bulk_density):
    """(C, b0 [m], n, b0_n [m]): the 3/2-law line through (b, Q^(2/3)) and the free power law
    Q = A (b - b0_n)^n, b0_n scanned below the smallest width (n from three widths or more)."""
    widths = np.array([p[0] for p in points])
    rates = np.array([p[1] for p in points])
    slope, intercept = np.polyfit(widths, rates ** (2 / 3), 1)
    b0 = -intercept / slope
    C = slope ** 1.5 / (bulk_density * math.sqrt(GRAVITY_M_PER_S2) * length_m)
    if len(points) < 3:  # two widths fix the 3/2-law's line and leave no freedom for n
        return C, b0, math.nan, math.nan
    best = None
    for b0_n in np.linspace(0, 0.99 * widths.min(), 200):
        n, log_a = np.polyfit(np.log(widths - b0_n), np.log(rates), 1)
        residual = np.sum((np.log(rates) - (log_a + n * np.log(widths - b0_n))) ** 2)
        if best is None or residual < best[0]:
            best = (residual, n, b0_n)
    return C, b0, best[1], best[2]


def table(out, laws, spacings, widths_m, dimensions, grain_diameter_m):
    lines = ["2-D" if dimensions == 2 else "The slab in 3-D", "",
             "| law | spacing mm | b mm | Q kg/s | Q first half | Q second half | Beverloo (C 1.03, k 1.5) | status |",
             "|---|---|---|---|---|---|---|---|"]
    fits = ["| law | spacing mm | C | b0 mm | b0 / spacing | b0 / d | free exponent n (its b0 mm) |",
            "|---|---|---|---|---|---|---|"]
    for law in laws:
        for spacing in spacings:
            points = []
            for width in widths_m:
                target = folder(out, law, spacing, width, dimensions)
                if not (target / "summary.json").exists():
                    lines.append(f"| {law} | {spacing * 1e3:g} | {width * 1e3:g} | no result | | | | |")
                    continue
                b, q, halves, length_m, rho_b, summary = measured(target)
                status = summary["status"]
                if status != "done":  # unstable, not settled: no rate over the window
                    lines.append(f"| {law} | {spacing * 1e3:g} | {b * 1e3:g} | {status} at {summary['end_time_s']:.3f} s "
                                 f"| | | | {status} |")
                    continue
                beverloo = 1.03 * rho_b * math.sqrt(GRAVITY_M_PER_S2) * length_m * (b - 1.5 * grain_diameter_m) ** 1.5
                lines.append(f"| {law} | {spacing * 1e3:g} | {b * 1e3:g} | {q:.4f} | {halves[0]:.4f} | {halves[1]:.4f} | "
                             f"{beverloo:.4f} | {status} |")
                if status == "done":
                    points.append((b, q))
            if len(points) >= 2:
                C, b0, n, b0_n = fit(points, length_m, rho_b)
                fits.append(f"| {law} | {spacing * 1e3:g} | {C:.3f} | {b0 * 1e3:.2f} | {b0 / spacing:.2f} | "
                            f"{b0 / grain_diameter_m:.1f} | {n:.2f} ({b0_n * 1e3:.2f}) |")
    return "\n".join(lines) + "\n\n" + "\n".join(fits) + "\n"


def study_fits(study_folder):
    """C, b0 and n fitted per seed over a slit-width study's finished runs, as mean +- standard error."""
    runs = {}
    for target in sorted(study_folder.glob("slit_mm-*_seed*")):
        match = re.fullmatch(r"slit_mm-(.+)_seed(\d+)", target.name)
        if match and (target / "summary.json").exists():
            b, q, _, length_m, rho_b, summary = measured(target)
            if summary["status"] == "done":
                runs.setdefault(int(match.group(2)), []).append((b, q, length_m, rho_b))
    fits = {seed: fit([(b, q) for b, q, _, _ in points], points[0][2], points[0][3])
            for seed, points in sorted(runs.items()) if len(points) >= 3}
    if not fits:
        sys.exit(f"{study_folder}: no seed with three finished widths (slit_mm-<b>_seed<k>/summary.json)")
    lines = [f"{study_folder}: Beverloo's slot fitted per seed over its finished widths", "",
             "| seed | widths | C | b0 mm | free exponent n (its b0 mm) |", "|---|---|---|---|---|"]
    for seed, (C, b0, n, b0_n) in fits.items():
        lines.append(f"| {seed} | {len(runs[seed])} | {C:.3f} | {b0 * 1e3:.2f} | {n:.2f} ({b0_n * 1e3:.2f}) |")
    for name, index, scale in (("C", 0, 1.0), ("b0 [mm]", 1, 1e3), ("n", 2, 1.0)):
        mean, error, n = mean_and_error([scale * f[index] for f in fits.values()])
        lines.append(f"\n{name}: {mean:.3f} +- {math.nan if error is None else error:.3f} "
                     f"(mean +- standard error, {n} seeds)")
    return "\n".join(lines) + "\n"


def main():
    parser = parser_with_common_options(__doc__, ["almansi", "infinitesimal", "mu_i", "drucker_prager"], [2.5e-3],
                                        "beverloo")
    parser.add_argument("--widths-mm", nargs="+", type=float, default=[30, 10, 20, 40, 50],
                        help="slit widths [mm]; the first one's run settles the bed")
    add_dimensions_option(parser)
    parser.add_argument("--grain-diameter", type=float, default=200e-6, help="d of b0 = k d [m] (the paper's beads)")
    parser.add_argument("--study", type=pathlib.Path, metavar="FOLDER",
                        help="fit each seed of a slit-width study's folder instead of running anything")
    args = parser.parse_args()
    if args.study:
        sys.stdout.write(study_fits(args.study))
        return
    widths_m = [w * 1e-3 for w in args.widths_mm]
    if not args.report:
        # one task per law and spacing: its widths run one after the other from its settled bed
        run_all(args.jobs, [lambda law=law, s=s: runs_of_law(args.binary, args.out, law, s, widths_m, args.dimensions, args.set)[-1]
                            for law in args.laws for s in args.spacings])
    text = table(args.out, args.laws, args.spacings, sorted(widths_m), args.dimensions, args.grain_diameter)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "table.md").write_text(text)
    sys.stdout.write(text)


if __name__ == "__main__":
    main()
