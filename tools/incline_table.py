#!/usr/bin/python3
"""The incline's table (cases/validation/incline_2d.json, docs/validation.md "Incline"): each
run's steady depth-averaged speed and velocity profile against mu(I)'s closed-form solution.

    PYTHONPATH=python tools/incline_table.py RUN_FOLDER... [--into FILE]

Every number measured comes from the run's `layer_flow` observer (summary.json, entry "layer":
the means over the rows from its average_from_s on; series.csv for the drift; the run's
stabilisation, which summary.json records). What this tool adds is mu_i's reference,
computed from the run's resolved case (run.json): the slope theta from gravity, mu_s, mu_2,
I_0 of the case's mu_i parameters, d the particle diameter, and the layer's measured
thickness H and packing phi (GDR MiDi, Eur. Phys. J. E 14, 2004; Jop, Forterre & Pouliquen,
J. Fluid Mech. 541, 2005); other laws get no reference column:

    I_theta = I_0 (tan theta - mu_s) / (mu_2 - tan theta)                 (0 below atan mu_s)
    u(z)    = (2/3) (I_theta / d) sqrt(phi g cos theta) (H^1.5 - (H - z)^1.5)
    u_mean  = 0.4 (I_theta / d) sqrt(phi g cos theta) H^1.5

The profile is compared bin by bin with the analytic speed averaged over the same bin of
z / H, both over their depth averages (the shape): `shape` is the largest
|u_k / u_mean - u_an,k / u_an,mean| / (u_an,k / u_an,mean) over the bins. `drift` is the
change of the depth-averaged speed across the averaging window: the mean of its second half
over the mean of its first, minus one (0 for a steady flow; none for a layer at rest, below
0.1 mm/s). Runs of the same law, stabilisation, wave speed, kernel width, base's ghost stress,
slope and spacing are one variant, whichever study ran them, and a seed run twice counts once:
the cells give the mean over the seeds (and the standard error for n > 1).
"""

import argparse
import math
import pathlib
import sys

import grainflow

from study_table import mean_and_error, replace_between_markers


def slope_rad(case):
    g = case["gravity_m_per_s2"]
    return math.atan2(g[0], -g[2]), math.hypot(g[0], g[2])


def analytic(case, thickness_m, packing):
    """(I_theta, the analytic depth-averaged speed [m/s], the profile's shape function of z/H)."""
    p = case["constitutive"]["parameters"]
    theta, g = slope_rad(case)
    tan = math.tan(theta)
    d = case["material"]["particle_diameter_m"]
    inertial = 0.0 if tan <= p["mu_s"] else (p["I_0"] * (tan - p["mu_s"]) / (p["mu_2"] - tan) if tan < p["mu_2"]
                                              else math.inf)
    scale = (inertial / d) * math.sqrt(packing * g * math.cos(theta)) * thickness_m ** 1.5
    return inertial, 0.4 * scale, lambda a, b: (1 - ((1 - a) ** 2.5 - (1 - b) ** 2.5) / (2.5 * (b - a))) / 0.6


def stabilisation(case, summary):
    """The run's stabilisation as summary.json records it; "none" where alpha = beta = 0."""
    sph = case["sph"]
    if sph["artificial_viscosity_alpha"] == 0 and sph["artificial_viscosity_beta"] == 0:
        return "none (alpha = beta = 0)"
    return summary.get("stabilisation", sph.get("stabilisation", "-"))


def wave_speed(case):
    """The elastoplastic laws' P-wave speed at the critical packing, sqrt((K + 4G/3) / (phi_c rho_p))
    [m/s]; nan for the paper's laws, whose speed depends on their state."""
    p = case["constitutive"].get("parameters", {})
    if "bulk_modulus_Pa" not in p:
        return math.nan
    density = p["critical_packing_fraction"] * case["material"]["particle_density_kg_per_m3"]
    return math.sqrt((p["bulk_modulus_Pa"] + 4 * p["shear_modulus_Pa"] / 3) / density)


def drift(run, start_s):
    series = run.series
    t, u = series["t_s"], series["layer_mean_velocity_m_per_s"]
    window = [(ti, ui) for ti, ui in zip(t, u) if ti >= start_s - 1e-9]
    if len(window) < 4:
        return math.nan
    half = len(window) // 2
    first = sum(ui for _, ui in window[:half]) / half
    second = sum(ui for _, ui in window[half:]) / (len(window) - half)
    return second / first - 1 if abs(first) > 1e-4 else math.nan  # a layer at rest has no drift


def measure(folder):
    run = grainflow.Run(folder)
    case, layer = run.case, run.summary["layer"]
    theta, _ = slope_rad(case)
    u_an, shape = math.nan, None
    if case["constitutive"]["model"] == "mu_i":
        _, u_an, shape = analytic(case, layer["thickness_m"], layer["packing_fraction"])
    u = layer["mean_velocity_m_per_s"]
    bins = layer["profile"]
    n = len(bins)
    shape_error = math.nan
    if shape and u_an > 0 and u != 0 and math.isfinite(u_an):
        shape_error = max(abs(b["velocity_m_per_s"] / u - shape(k / n, (k + 1) / n)) / shape(k / n, (k + 1) / n)
                          for k, b in enumerate(bins))
    return {
        "law": case["constitutive"]["model"],
        "stabilisation": stabilisation(case, run.summary),
        "slope_deg": math.degrees(theta),
        "spacing_mm": case["bed"]["spacing_m"] * 1e3,
        "wave_speed": wave_speed(case),
        "eta": case["sph"].get("smoothing_length_factor", 1.0),
        "ghost_stress": case["boundary"]["parameters"].get("ghost_stress", "copy"),
        "speed": u,
        "analytic": u_an,
        "ratio": u / u_an if u_an > 0 and math.isfinite(u_an) else math.nan,
        "shape": shape_error,
        "drift": drift(run, layer["average_from_s"]),
        "packing": layer["packing_fraction"],
        "status": run.summary["status"],
        "seed": case["run"]["seed"],
    }


def fmt(values, digits):
    finite = [v for v in values if math.isfinite(v)]
    if not finite:
        return "-"
    mean, error, n = mean_and_error(finite)
    return f"{mean:.{digits}f}" + (f" +- {error:.{digits}f}" if error is not None else "")


def table(folders):
    # A variant: the same law, stabilisation, wave speed, kernel, base, slope and spacing, whichever study
    # ran it; a seed run twice (the same case in two studies: the same bits) counts once.
    variants, seeds = {}, {}
    for folder in folders:
        row = measure(folder)
        key = (row["law"], row["stabilisation"], round(row["wave_speed"], 6) if math.isfinite(row["wave_speed"]) else -1,
               row["eta"], row["ghost_stress"], round(row["slope_deg"], 6), round(row["spacing_mm"], 6))
        if row["seed"] in seeds.setdefault(key, set()):
            continue
        seeds[key].add(row["seed"])
        variants.setdefault(key, []).append(row)
    lines = ["| law | stabilisation | wave speed [m/s] | h / h0 | base's ghost stress | slope [deg] | spacing [mm] | n "
             "| speed [m/s] | mu(I) [m/s] | ratio | shape | drift | packing |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for key in sorted(variants):
        rows = variants[key]
        first = rows[0]
        column = lambda name: [r[name] for r in rows]
        c = first["wave_speed"]
        lines.append(f"| {first['law']} | {first['stabilisation']} | {'-' if math.isnan(c) else f'{c:.0f}'} | "
                     f"{first['eta']:g} | {first['ghost_stress']} | {first['slope_deg']:.1f} | {first['spacing_mm']:g} | "
                     f"{len(rows)} | {fmt(column('speed'), 3)} | {fmt(column('analytic'), 3)} | {fmt(column('ratio'), 2)} | "
                     f"{fmt(column('shape'), 2)} | {fmt(column('drift'), 3)} | {fmt(column('packing'), 3)} |")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folders", nargs="+", help="run folders (a study's runs); those not finished are left out")
    parser.add_argument("--into", help="replace the lines between <!-- study_table: incline_2d --> and "
                                       "<!-- end study_table --> of this file by the table")
    args = parser.parse_args()
    done = [f for f in args.folders if (pathlib.Path(f) / "summary.json").exists()
            and grainflow.Run(f).summary.get("status") == "done"]
    if not done:
        sys.exit("incline_table.py: none of the folders holds a finished run (summary.json with status done)")
    text = table(done)
    if args.into:
        replace_between_markers(args.into, "incline_2d", text)
    else:
        print(text)


if __name__ == "__main__":
    main()
