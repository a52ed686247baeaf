#!/usr/bin/env python3
"""How the piles of a hopper run grow: for each particle snapshot, the bin's fill, its top and
wall heights, the flank angles of the bin and of the hopper (the fit of plugins/common/observer_common/surface.cpp:
the highest particle per 2.5 mm column, a straight line through the columns in the middle
20-80 % of each flank's heights), the median packing in the bin, and the ratio of the sums of
the horizontal and vertical normal stresses (tau_xx / tau_zz) in the bin, in the hopper and over
the whole field (the paper's "roughly two thirds", section 5.1, is said of the field of Fig. 9).

    PYTHONPATH=python /usr/bin/python3 tools/pile_history.py output/hopper_vacuum [--plate-height-m 0.1]

Tells a free heap from a bin filled up to the hopper's bottom plate (top at the plate height),
whose fitted "angle" is then the slope from the side walls up to the plate.
"""

import argparse
import os

import numpy as np

import grainflow


def profile(x_m, z_m, z_lo_m, z_hi_m, width_m, column_m=2.5e-3):
    """Column centres and the highest particle of each column with z in [z_lo, z_hi)."""
    keep = (z_m >= z_lo_m) & (z_m < z_hi_m) & (x_m >= 0) & (x_m < width_m)
    columns = np.floor(x_m[keep] / column_m).astype(int)
    tops = {}
    for c, z in zip(columns, z_m[keep]):
        tops[c] = max(tops.get(c, -np.inf), z)
    cs = sorted(tops)
    return np.array([(c + 0.5) * column_m for c in cs]), np.array([tops[c] for c in cs])


def flank_deg(xs, zs):
    """Angle of one flank [deg], as plugins/common/observer_common/surface.cpp fits it; NaN if too few columns."""
    if len(xs) < 3:
        return float("nan")
    lo, hi = zs.min(), zs.max()
    m = (zs >= lo + 0.2 * (hi - lo)) & (zs <= lo + 0.8 * (hi - lo))
    if m.sum() < 3:
        return float("nan")
    return float(np.degrees(np.arctan(abs(np.polyfit(xs[m], zs[m], 1)[0]))))


def mean_deg(angles):
    """Mean of the angles that are numbers; NaN if none is."""
    finite = [a for a in angles if np.isfinite(a)]
    return float(np.mean(finite)) if finite else float("nan")


def stress_ratio(tau_xx, tau_zz):
    """Sum of tau_xx over sum of tau_zz; NaN where no vertical stress is carried."""
    return float(tau_xx.sum() / tau_zz.sum()) if tau_zz.sum() != 0 else float("nan")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run", help="output folder of a hopper run (with particles.pvd)")
    parser.add_argument("--plate-height-m", type=float, default=0.1, help="height of the hopper's bottom plate [m]")
    parser.add_argument("--width-m", type=float, default=0.1, help="width of the bin along x [m]")
    args = parser.parse_args()
    times, files = grainflow.read_pvd(os.path.join(args.run, "particles.pvd"))
    centre = 0.5 * args.width_m
    print("t_s,discharged_fraction,bin_top_mm,bin_wall_left_mm,bin_wall_right_mm,"
          "bin_angle_deg,bin_angle_left_deg,bin_angle_right_deg,bin_packing_median,hopper_angle_deg,"
          "bin_stress_ratio,hopper_stress_ratio,whole_field_stress_ratio")
    for t, f in zip(times, files):
        p = grainflow.read_vtu(f)
        x, z = p["position_m"][:, 0], p["position_m"][:, 2]
        in_bin = z < args.plate_height_m
        bx, bz = profile(x, z, -np.inf, args.plate_height_m, args.width_m)
        hx, hz = profile(x, z, args.plate_height_m, np.inf, args.width_m)
        left, right = flank_deg(bx[bx < centre], bz[bx < centre]), flank_deg(bx[bx >= centre], bz[bx >= centre])
        hopper = mean_deg([flank_deg(hx[hx < centre], hz[hx < centre]), flank_deg(hx[hx >= centre], hz[hx >= centre])])
        tau_xx, tau_zz = p["stress_Pa"][:, 0], p["stress_Pa"][:, 2]
        ratios = [stress_ratio(tau_xx[m], tau_zz[m]) for m in (in_bin, ~in_bin, np.ones_like(in_bin))]
        if len(bz):
            print(f"{t:.3f},{in_bin.mean():.3f},{1e3 * bz.max():.1f},{1e3 * bz[0]:.1f},{1e3 * bz[-1]:.1f},"
                  f"{mean_deg([left, right]):.1f},{left:.1f},{right:.1f},"
                  f"{np.median(p['packing_fraction'][in_bin]):.3f},{hopper:.1f},"
                  + ",".join(f"{r:.2f}" for r in ratios))


if __name__ == "__main__":
    main()
