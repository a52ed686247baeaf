#!/usr/bin/env python3
"""Heaps built at a slope and let go (cases/validation/standing_heap_2d.json): the static
angle of repose a law holds, against the angle at which a poured heap comes to rest, from a
study's runs.

    build/bin/grainflow study cases/studies/standing_heap_2d.json --jobs 2 --threads 1
    PYTHONPATH=python /usr/bin/python3 tools/standing_heap.py output/studies/standing_heap_2d

Each run of the study builds the heap at its angle: the tent's two walls (geometry.patches
tent_left and tent_right) rise from the heap's base (x from 0.05 to 0.25 m) at that angle to
the crest over x = 0.15 m. --values LAW ANGLE... prints the study's axis values for a law at
new angles (the tent, the bed reaching its crest, the flood fill's seed), as the study file
holds them. The table gives per run the
built angle (read from its tent), the flanks' mean angle at the end (observer
angle_of_repose), the crest's height and the largest speed at the end (deposit), beside the
law's friction angle in plane strain:
  drucker_prager  asin(3 alpha), the in-plane angle of its cone with no dilatancy (the
                  out-of-plane stress is then the in-plane mean), alpha from its matching;
  mu_i            asin(mu_s), its yield condition sqrt(J2) = mu_s p read the same way;
  almansi, infinitesimal  none of their own: the paper's measured 30 degrees.
"""
import argparse
import json
import math
import pathlib
import sys

from study_table import finished_runs

ROOT = pathlib.Path(__file__).resolve().parent.parent
CASE = ROOT / "cases" / "validation" / "standing_heap_2d.json"
BASE_M = (0.05, 0.25)  # the heap's base along x; its crest is over the middle
_DOMAIN = json.loads(CASE.read_text())["geometry"]["domain"]
DEPTH_M = _DOMAIN["max_m"][1] - _DOMAIN["min_m"][1]  # the slab's depth (the 2-D case's y extent)


def tent(angle_deg):
    """The two removable walls of a heap at angle_deg: geometry.patches."""
    left, right = BASE_M
    crest_x = 0.5 * (left + right)
    crest_z = (crest_x - left) * math.tan(math.radians(angle_deg))
    def wall(name, a, b):
        return {"name": name, "removable": True,
                "vertices_m": [[a[0], 0.0, a[1]], [b[0], 0.0, b[1]], [b[0], DEPTH_M, b[1]], [a[0], DEPTH_M, a[1]]]}
    return [wall("tent_left", (left, 0.0), (crest_x, crest_z)), wall("tent_right", (crest_x, crest_z), (right, 0.0))], crest_z


def axis_values(law, angles_deg, spacing_m):
    """The study's values of its axis "heap" for law at each angle, the bed at spacing_m."""
    values = []
    for angle in angles_deg:
        patches, crest_z = tent(angle)
        nx, nz = round((BASE_M[1] - BASE_M[0]) / spacing_m), math.ceil(crest_z / spacing_m) + 1
        values.append({"name": f"{law}_{angle:g}deg", "set": [
            f"constitutive.model={law}", f"bed.counts=[{nx},1,{nz}]",
            f"bed.fill_from_m=[{0.5 * sum(BASE_M)},{0.5 * DEPTH_M},{2 * spacing_m}]",
            "geometry.patches=" + json.dumps(patches, separators=(",", ":"))]})
    return values


def built_angle_deg(case):
    """The angle of the run's tent: its left wall's rise over its run."""
    wall = next(p for p in case["geometry"]["patches"] if p["name"] == "tent_left")
    (x0, _, z0), (x1, _, z1) = wall["vertices_m"][0], wall["vertices_m"][1]
    return math.degrees(math.atan2(z1 - z0, x1 - x0))


def friction_angle_deg(constitutive):
    """The law's friction angle in plane strain (the docstring), from its resolved parameters."""
    law, p = constitutive["model"], constitutive.get("parameters", {})
    if law == "mu_i":
        return math.degrees(math.asin(p["mu_s"]))
    if law == "drucker_prager":
        if p["dilatancy_angle_deg"] != 0:
            return math.nan
        phi = math.radians(p["friction_angle_deg"])
        if p["cone_matching"] == "plane_strain":
            alpha = math.tan(phi) / math.sqrt(9 + 12 * math.tan(phi) ** 2)
        else:
            alpha = 2 * math.sin(phi) / (math.sqrt(3) * (3 - math.sin(phi)))
        return math.degrees(math.asin(3 * alpha))
    return 30.0


def row(summary, case):
    law, spacing = case["constitutive"]["model"], case["bed"]["spacing_m"]
    flanks, deposit = summary.get("angle_of_repose", {}), summary.get("deposit", {})
    mean = flanks.get("mean_deg", math.nan)
    return (law, built_angle_deg(case), spacing), (
        f"| {law} | {built_angle_deg(case):.0f} | {spacing * 1e3:g} | {mean:.1f} | "
        f"{friction_angle_deg(case['constitutive']):.1f} | {flanks.get('crest_height_m', math.nan) * 1e3:.1f} | "
        f"{deposit.get('max_speed_m_per_s', math.nan) * 1e3:.2g} | {summary['status']} |")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("studies", nargs="*", type=pathlib.Path, help="study folders (output/studies/<study>)")
    parser.add_argument("--values", nargs="+", metavar="LAW ANGLE", help="print the axis values of LAW at ANGLE... [deg]")
    parser.add_argument("--spacing", type=float, default=0.0016666667, help="--values' lattice spacing [m]")
    args = parser.parse_args()
    if args.values:
        print(json.dumps(axis_values(args.values[0], [float(a) for a in args.values[1:]], args.spacing), indent=2))
        return
    rows = sorted(row(summary, case) for _, summary, case in finished_runs(args.studies))
    if not rows:
        sys.exit(f"{', '.join(map(str, args.studies))}: no finished run (<run>_seed<k>/summary.json)")
    lines = ["| law | built at [deg] | spacing [mm] | flanks at the end [deg] | law's friction angle [deg] | "
             "crest [mm] | largest speed at the end [mm/s] | status |", "|---|---|---|---|---|---|---|---|"]
    sys.stdout.write("\n".join(lines + [text for _, text in rows]) + "\n")


if __name__ == "__main__":
    main()
