#!/usr/bin/python3
"""Q(t) (and the outlet velocity) of several runs on one plot: resolutions, air and vacuum.

    PYTHONPATH=python tools/compare_runs.py --out FIGURE.png LABEL=OUTPUT_DIR [LABEL=OUTPUT_DIR ...]

Writes FIGURE.png with the flow rates through the outlet and, beside it, the vertical grain
velocity at the outlet centre, one curve per run, and prints each run's peak Q, its time and
the mean Q over the window of summary.json.
"""

import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import grainflow  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", help="LABEL=OUTPUT_DIR")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    fig, (ax_q, ax_v) = plt.subplots(1, 2, figsize=(11, 3.8))
    for item in args.runs:
        label, folder = item.split("=", 1)
        s = grainflow.read_csv(os.path.join(folder, "series.csv"))
        ax_q.plot(s["t_s"], 1e3 * s["flow_rate_kg_per_s"], lw=1, label=label)
        ax_v.plot(s["t_s"], s["outlet_centre_velocity_z_m_per_s"], lw=1, label=label)
        summary_file = os.path.join(folder, "summary.json")
        if os.path.exists(summary_file):
            h = grainflow.read_json(summary_file).get("hopper", {})
            print(f"{label}: peak Q {1e3 * h.get('peak_flow_rate_kg_per_s', float('nan')):.1f} g/s at "
                  f"{h.get('peak_flow_rate_time_s', float('nan')):.3f} s, mean Q "
                  f"{1e3 * (h.get('mean_flow_rate_kg_per_s', {}).get('value') or float('nan')):.1f} g/s")
    ax_q.set_xlabel("t [s]")
    ax_q.set_ylabel("Q [g/s], 10 ms windows")
    ax_v.set_xlabel("t [s]")
    ax_v.set_ylabel("u_pz at the outlet centre [m/s]")
    for ax in (ax_q, ax_v):
        ax.grid(alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(args.out, dpi=150)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
