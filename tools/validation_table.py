#!/usr/bin/python3
"""The hopper's targets (model-notes section 2, issues 3 and 4) against the runs' summary.json.

    PYTHONPATH=python tools/validation_table.py LABEL=OUTPUT_DIR [LABEL=OUTPUT_DIR ...]

Prints a Markdown table, one row per target and one column per run (the single-run tables of
docs/notes/; a study's replicates go through tools/study_table.py).
A value the run did not reach (a run stopped early, a measurement not taken) prints as "-".
"""

import argparse
import os

import grainflow


def get(summary, *path):
    """summary[path[0]][path[1]]..., or None where a key is missing or the value is null."""
    node = summary
    for key in path:
        if isinstance(key, int):
            if not isinstance(node, list) or key >= len(node):
                return None
        elif not isinstance(node, dict) or key not in node:
            return None
        node = node[key]
    return node


def fmt(value, scale=1.0, digits=1, unit=""):
    return "-" if value is None else f"{scale * value:.{digits}f}{unit}"


def width(summary, index):
    return get(summary, "hopper", "stream_width", "at", index, "width_m")


# (target as stated, paper's value, extractor from a summary)
ROWS = [
    ("angle of repose, pile in the bin, t = 1.0 s [deg]", "30 +/- 3",
     lambda s: fmt(get(s, "hopper", "angle_of_repose_bin_deg", "mean"))),
    ("angle of repose, left in the hopper, t = 1.0 s [deg]", "30 +/- 3",
     lambda s: fmt(get(s, "hopper", "angle_of_repose_hopper_deg", "mean"))),
    ("fastest interior grain at t = 1.0 s [mm/s] (particles > 0.4 mm/s)", "< 0.4",
     lambda s: "-" if get(s, "hopper", "interior_speed_at_end") is None else
     f"{1e3 * s['hopper']['interior_speed_at_end']['max_m_per_s']:.2f} "
     f"({s['hopper']['interior_speed_at_end']['faster_than_settled_speed']} of "
     f"{s['hopper']['interior_speed_at_end']['particles']})"),
    ("discharged fraction at t = 0.4 s", "> 0.5",
     lambda s: fmt(get(s, "hopper", "discharged_fraction_at", "fraction"), digits=2)),
    ("peak Q [g/s] (its time [s])", "-",
     lambda s: "-" if get(s, "hopper", "peak_flow_rate_kg_per_s") is None else
     f"{1e3 * s['hopper']['peak_flow_rate_kg_per_s']:.1f} ({s['hopper']['peak_flow_rate_time_s']:.3f})"),
    ("mean Q over 0.05-0.33 s [g/s]", "nearly constant (air)",
     lambda s: fmt(get(s, "hopper", "mean_flow_rate_kg_per_s", "value"), 1e3)),
    ("peak Q vacuum / peak Q this run", "1.5 +/- 0.3 (air)",
     lambda s: fmt(get(s, "hopper", "vacuum_reference", "peak_flow_rate_vacuum_over_this"), digits=2)),
    ("time of the vacuum peak [s]", "0.12",
     lambda s: fmt(get(s, "hopper", "vacuum_reference", "peak_flow_rate_time_s"), digits=3)),
    ("stream width 20 / 50 / 80 mm below the outlet [mm], 0.05-0.33 s", "narrows in air only",
     lambda s: " / ".join(fmt(width(s, i), 1e3) for i in range(3))),
    ("S_pz / gravity, 20 mm above the outlet, x = 20-80 mm, t = 0.2 s", "about 0.5 (air)",
     lambda s: fmt(get(s, "hopper", "interaction_over_gravity", "value"), digits=2)),
    ("horizontal / vertical normal stress, quasi-static zones, t = 0.2 s", "0.67 +/- 0.1",
     lambda s: fmt(get(s, "hopper", "stress_ratio_quasi_static", "at_time", "horizontal_over_vertical"), digits=2)),
    ("same, t = 1.0 s", "0.67 +/- 0.1",
     lambda s: fmt(get(s, "hopper", "stress_ratio_quasi_static", "at_end", "horizontal_over_vertical"), digits=2)),
    ("same over the whole field (hopper and bin), t = 0.2 s / 1.0 s", "roughly 2/3 (Fig. 9)",
     lambda s: " / ".join(fmt(get(s, "hopper", "stress_ratio_quasi_static", when,
                                  "whole_field_horizontal_over_vertical"), digits=2) for when in ("at_time", "at_end"))),
    ("force balance error at the end (walls / weight - 1)", "< 2 %",
     lambda s: fmt(get(s, "force_balance", "error"), 100, 2, " %")),
    ("mass lost from the hopper - mass through the slit [kg]", "0",
     lambda s: "-" if get(s, "hopper", "mass_conservation") is None else
     f"{s['hopper']['mass_conservation']['hopper_loss_kg'] - s['hopper']['mass_conservation']['discharged_kg']:.1e}"),
    ("simulated time [s] / wall time [min] / threads", "600 h (paper)",
     lambda s: f"{get(s, 'end_time_s'):.3f} / {get(s, 'run_wall_time_s') / 60:.1f} / {get(s, 'threads')}"
     if get(s, "run_wall_time_s") is not None else "-"),
]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", help="LABEL=OUTPUT_DIR")
    args = parser.parse_args()
    labels, summaries = [], []
    for item in args.runs:
        label, folder = item.split("=", 1)
        summaries.append(grainflow.read_json(os.path.join(folder, "summary.json")))
        labels.append(label)
    print("| target | paper | " + " | ".join(labels) + " |")
    print("|---|---|" + "---|" * len(labels))
    for name, paper, extract in ROWS:
        print(f"| {name} | {paper} | " + " | ".join(extract(s) for s in summaries) + " |")


if __name__ == "__main__":
    main()
