#!/usr/bin/env python3
"""Mass flow or funnel flow: the share of the grains still in the hopper that are at rest.

    PYTHONPATH=python /usr/bin/python3 tools/flow_pattern.py OUTPUT_FOLDER [more folders...]

For each run folder and each particle snapshot: the grains above the outlet's plane
(height_m of the case's hopper_bottom), the share of them slower than 1 mm/s (the hopper
observer's quasi-static speed), and the median speed of those in the outer quarters of the
width (x below 25 mm or above 75 mm) over that of those in the middle half. In funnel flow a stagnant zone stays
beside the outlet while a core drains above it; in mass flow every grain in the hopper moves.
Also the hopper observer's discharged fraction at 0.2 s and mean flow rate from summary.json.
"""

import sys

import numpy as np

import grainflow

STILL_M_PER_S = 1e-3


def describe(folder):
    run = grainflow.Run(folder)
    outlet = run.case["geometry"]["hopper_bottom"]["height_m"]
    hopper = run.summary.get("hopper", {})
    print(f"{folder}: discharged {hopper.get('discharged_fraction', float('nan')):.3f} of the hopper by "
          f"{run.summary['end_time_s']:.2f} s, mean Q {hopper.get('mean_flow_rate_kg_per_s', {}).get('value')} kg/s, "
          f"peak Q {hopper.get('peak_flow_rate_kg_per_s', float('nan')):.4f} kg/s")
    for t, snapshot in run.snapshots():
        if t <= 0:
            continue
        z = snapshot["position_m"][:, 2]
        speed = snapshot["speed_m_per_s"]
        inside = z > outlet
        if not inside.any():
            print(f"  t = {t:.3f} s: the hopper is empty")
            continue
        still = inside & (speed < STILL_M_PER_S)
        x = snapshot["position_m"][:, 0]
        outer = inside & ((x < 0.025) | (x > 0.075))
        middle = inside & ~outer
        ratio = np.median(speed[outer]) / np.median(speed[middle]) if outer.any() and middle.any() else float("nan")
        print(f"  t = {t:.3f} s: {inside.sum()} grains in the hopper, {still.sum() / inside.sum():.1%} at rest "
              f"(< 1 mm/s), median speed {np.median(speed[inside]) * 1e3:.1f} mm/s, outer over middle {ratio:.2f}")


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for folder in sys.argv[1:]:
        describe(folder)


if __name__ == "__main__":
    main()
