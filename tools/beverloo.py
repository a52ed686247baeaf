#!/usr/bin/env python3
"""Beverloo's law for a slot in a vacuum (cases/validation/beverloo_slot_2d.json): the mean
mass flow rate against the slit width, and the fit of Beverloo's slot form, from a study's runs.

    build/bin/grainflow study cases/studies/beverloo_laws_2d.json --jobs 2 --threads 1
    PYTHONPATH=python /usr/bin/python3 tools/beverloo.py output/studies/beverloo_laws_2d

reads every finished run of the study folders given (a run's law, spacing and dimensions are
its own case's, so the laws', the resolution's and the slab's studies read the same way),
and writes per law, spacing, dimensions and width the mean rate over the seeds, then the fit
of each seed's widths (three or more) as mean +- standard error over the seeds.

The slot form (Nedderman 1992, after Beverloo et al. 1961): W = C rho_b sqrt(g) L (b - b0)^(3/2),
b0 = k d the empty annulus, L the slot's length (the slab's depth), rho_b the bed's bulk
density. Q^(2/3) is linear in b, so a straight line through (b, Q^(2/3)) gives b0 (where it
crosses zero) and C (from its slope); a free exponent n of Q = A (b - b0)^n is fitted too.
The steadiness check: the rates over the window's first and second halves.
"""
import argparse
import json
import math
import pathlib
import re
import sys

import numpy as np

from study_table import finished_runs, mean_and_error

GRAVITY_M_PER_S2 = 9.81


def measured(target, summary, case):
    """(slit width [m], mean Q [kg/s], the rates over the window's two halves [kg/s], slot length [m],
    the bed's bulk density [kg/m3]) of one run."""
    series = np.genfromtxt(target / "series.csv", delimiter=",", names=True)
    window = summary["mass_flow"]["mean_rate_kg_per_s"]
    t0, t1 = window["from_s"], window["to_s"]
    middle = 0.5 * (t0 + t1)
    halves = [(np.interp(b, series["t_s"], series["mass_flow_mass_kg"])
               - np.interp(a, series["t_s"], series["mass_flow_mass_kg"])) / (b - a) for a, b in ((t0, middle), (middle, t1))]
    domain, bed = case["geometry"]["domain"], case["bed"]
    length_m = domain["max_m"][1] - domain["min_m"][1]
    bulk_density = summary["mass_kg"] / (bed["counts"][0] * bed["counts"][2] * bed["spacing_m"] ** 2 * length_m)
    return case["geometry"]["hopper_bottom"]["slit_width_m"], window["value"], halves, length_m, bulk_density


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


def grouped(folders):
    """{(law, spacing [m], dimensions): {seed: [(b, Q, halves, L, rho_b, status), ...]}} over
    the runs (<run>_seed<k>) of the study folders; a run's law, spacing and dimensions are its
    own case's."""
    groups = {}
    for target, summary, case in finished_runs(folders):
        seed = int(re.search(r"_seed(\d+)$", target.name).group(1))
        key = (case["constitutive"]["model"], case["bed"]["spacing_m"], case["dimensions"])
        b, q, halves, length_m, rho_b = measured(target, summary, case)
        groups.setdefault(key, {}).setdefault(seed, []).append((b, q, halves, length_m, rho_b, summary["status"]))
    return groups


def shown(values, digits):
    mean, error, _ = mean_and_error(values)
    if mean is None:
        return "-"
    return f"{mean:.{digits}f}" if error is None else f"{mean:.{digits}f} +- {error:.{digits}f}"


def rates_table(groups, grain_diameter_m):
    """Per law, spacing, dimensions and width: the mean rate and its window's halves, over the
    seeds, beside Beverloo's (C 1.03, k 1.5)."""
    lines = ["| law | spacing mm | dims | b mm | done/runs | Q kg/s | Q first half | Q second half | "
             "Beverloo (C 1.03, k 1.5) |", "|---|---|---|---|---|---|---|---|---|"]
    for (law, spacing, dimensions), seeds in sorted(groups.items()):
        runs = [r for points in seeds.values() for r in points]
        for b in sorted({r[0] for r in runs}):
            at_b = [r for r in runs if r[0] == b]
            done = [r for r in at_b if r[5] == "done"]
            length_m, rho_b = at_b[0][3], at_b[0][4]
            beverloo = 1.03 * rho_b * math.sqrt(GRAVITY_M_PER_S2) * length_m * (b - 1.5 * grain_diameter_m) ** 1.5
            lines.append(f"| {law} | {spacing * 1e3:g} | {dimensions} | {b * 1e3:g} | {len(done)}/{len(at_b)} | "
                         f"{shown([r[1] for r in done], 4)} | {shown([r[2][0] for r in done], 4)} | "
                         f"{shown([r[2][1] for r in done], 4)} | {beverloo:.4f} |")
    return "\n".join(lines) + "\n"


def fits_table(groups, grain_diameter_m):
    """C, b0 and n fitted per seed over its finished widths (three at least), as mean +-
    standard error over the seeds."""
    lines = ["| law | spacing mm | dims | seeds fitted | C | b0 mm | b0 / spacing | b0 / d | free exponent n |",
             "|---|---|---|---|---|---|---|---|---|"]
    for (law, spacing, dimensions), seeds in sorted(groups.items()):
        fits = []
        for points in seeds.values():
            done = [r for r in points if r[5] == "done"]
            if len(done) >= 3:
                fits.append(fit([(r[0], r[1]) for r in done], done[0][3], done[0][4]))
        if not fits:
            lines.append(f"| {law} | {spacing * 1e3:g} | {dimensions} | 0 | | | | | |")
            continue
        b0 = [f[1] for f in fits]
        lines.append(f"| {law} | {spacing * 1e3:g} | {dimensions} | {len(fits)} | {shown([f[0] for f in fits], 3)} | "
                     f"{shown([x * 1e3 for x in b0], 2)} | {shown([x / spacing for x in b0], 2)} | "
                     f"{shown([x / grain_diameter_m for x in b0], 1)} | {shown([f[2] for f in fits], 2)} |")
    return "\n".join(lines) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("studies", nargs="+", type=pathlib.Path, help="study folders (output/studies/<study>)")
    parser.add_argument("--grain-diameter", type=float, default=200e-6, help="d of b0 = k d [m] (the paper's beads)")
    args = parser.parse_args()
    groups = grouped(args.studies)
    if not groups:
        sys.exit(f"{', '.join(map(str, args.studies))}: no finished run (<run>_seed<k>/summary.json)")
    sys.stdout.write(rates_table(groups, args.grain_diameter) + "\n" + fits_table(groups, args.grain_diameter))


if __name__ == "__main__":
    main()
