#!/usr/bin/env python3
"""Heaps built at a slope and let go (cases/validation/standing_heap_2d.json) for several
laws, angles and resolutions: the static angle of repose a law holds, against the angle at
which a poured heap comes to rest.

    PYTHONPATH=python python3 tools/standing_heap.py --laws mu_i drucker_prager \
        --angles-deg 26 29 32 35 40 --jobs 2 --out output/standing_heap

Each run builds the heap at its angle: the tent's two walls rise from the heap's base (x from
0.05 to 0.25 m) at that angle to the crest over x = 0.15 m, the bed's lattice reaches the
crest, and the flood fill from the floor keeps the points under the tent. Each run goes to
OUT/<law>_<angle>deg_s<spacing mm>; a run whose summary.json exists is not run again
(--report alone rebuilds the table). The table (OUT/table.md) gives per run the built angle,
the flanks' mean angle at the end (observer angle_of_repose), the crest's height and the
largest speed at the end (deposit), beside the law's friction angle in plane strain:
  drucker_prager  asin(3 alpha), the in-plane angle of its cone with no dilatancy (the
                  out-of-plane stress is then the in-plane mean), alpha from its matching;
  mu_i            asin(mu_s), its yield condition sqrt(J2) = mu_s p read the same way;
  almansi, infinitesimal  none of their own: the paper's measured 30 degrees.
"""
import json
import math
import sys

from case_runs import ROOT, parser_with_common_options, run_all, run_case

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


def folder(out, law, angle, spacing):
    return out / f"{law}_{angle:g}deg_s{spacing * 1e3:g}mm"


def run(binary, out, law, angle, spacing, extra):
    patches, crest_z = tent(angle)
    nx = round((BASE_M[1] - BASE_M[0]) / spacing)
    nz = math.ceil(crest_z / spacing) + 1
    return run_case(binary, CASE, folder(out, law, angle, spacing),
                    [f"constitutive.model={law}", f"bed.spacing_m={spacing}", f"bed.counts=[{nx},1,{nz}]",
                     f"bed.fill_from_m=[{0.5 * sum(BASE_M)},{0.5 * DEPTH_M},{2 * spacing}]",
                     "geometry.patches=" + json.dumps(patches, separators=(",", ":"))] + extra)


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


def row(target, law, angle, spacing):
    if not (target / "summary.json").exists():
        return f"| {law} | {angle:g} | {spacing * 1e3:g} | no result | | | | |"
    summary = json.loads((target / "summary.json").read_text())
    case = json.loads((target / "run.json").read_text())["case"]
    flanks, deposit = summary.get("angle_of_repose", {}), summary.get("deposit", {})
    mean = flanks.get("mean_deg", math.nan)
    return (f"| {law} | {angle:g} | {spacing * 1e3:g} | {mean:.1f} | {friction_angle_deg(case['constitutive']):.1f} | "
            f"{flanks.get('crest_height_m', math.nan) * 1e3:.1f} | {deposit.get('max_speed_m_per_s', math.nan) * 1e3:.2g} | "
            f"{summary['status']} |")


def main():
    parser = parser_with_common_options(__doc__, ["almansi", "mu_i", "drucker_prager"], [0.0016666667], "standing_heap")
    parser.add_argument("--angles-deg", nargs="+", type=float, default=[26, 29, 32, 35, 40])
    args = parser.parse_args()
    top_m = _DOMAIN["max_m"][2]
    for angle in args.angles_deg:
        if not 0 < angle or tent(angle)[1] > 0.9 * top_m:
            parser.error(f"--angles-deg: expected angles whose crest stays below 90 % of the case's domain "
                         f"({top_m} m high), found {angle:g} (crest at {tent(angle)[1]:.3f} m)")
    runs = [(law, a, s) for law in args.laws for a in args.angles_deg for s in args.spacings]
    if not args.report:
        run_all(args.jobs, [lambda r=r: run(args.binary, args.out, *r, args.set) for r in runs])
    lines = ["| law | built at [deg] | spacing [mm] | flanks at the end [deg] | law's friction angle [deg] | "
             "crest [mm] | largest speed at the end [mm/s] | status |", "|---|---|---|---|---|---|---|---|"]
    lines += [row(folder(args.out, *r), *r) for r in runs]
    table = "\n".join(lines) + "\n"
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "table.md").write_text(table)
    sys.stdout.write(table)


if __name__ == "__main__":
    main()
