#!/usr/bin/python3
"""tools/study_table.py on a small synthetic study, against numbers computed by hand."""

import csv
import json
import os
import subprocess
import sys
import tempfile
import unittest

TOOL = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools", "study_table.py")

STUDY = {
    "case": "case.json",
    "axes": [{"name": "gas", "values": [{"name": "vacuum", "set": []}, {"name": "air", "set": []}]}],
    "replicates": 3,
    "metrics": [
        {"name": "peak flow rate", "summary_key": "hopper.peak", "unit": "kg/s"},
        {"name": "discharged", "summary_key": "hopper.discharged", "unit": "1", "reference": 0.75, "band": 0.25},
        {"name": "width", "summary_key": "hopper.width_m", "unit": "m"},
    ],
}

# (gas, seed, status, wall time [s], peak [kg/s], discharged, width [m]): the failed run must not count.
RUNS = [
    ("vacuum", 1, "done", 600, 0.15, 0.78, 0.031), ("vacuum", 2, "done", 660, 0.16, 0.77, 0.032),
    ("vacuum", 3, "done", 720, 0.17, 0.76, 0.033), ("air", 1, "done", 1200, 0.07, 0.36, 0.020),
    ("air", 2, "failed", 30, 0.5, 0.9, 0.05), ("air", 3, "done", 1260, 0.08, 0.34, 0.021),
    ("air", 4, "done", 1320, 0.09, 0.35, 0.022),
]

RATIO = ["--ratio", "peak ratio", "hopper.peak", "gas=vacuum", "1.5", "0.3"]


# A second study, all in air: the ratio takes its numerator from the first (--ratio-from).
AIR_STUDY = {
    "case": "case.json",
    "axes": [{"name": "bin", "values": [{"name": "sealed", "set": []}, {"name": "open", "set": []}]}],
    "replicates": 2,
    "metrics": [{"name": "peak flow rate", "summary_key": "hopper.peak", "unit": "kg/s"}],
}
AIR_RUNS = [("sealed", 1, "done", 1200, 0.07), ("sealed", 2, "done", 1260, 0.09),
            ("open", 1, "done", 1300, 0.10), ("open", 2, "done", 1320, 0.12)]


def write_study(folder, study, axis, runs):
    """The study file and its folder's study.csv; returns the study file's path."""
    os.makedirs(folder, exist_ok=True)
    study_path = os.path.join(folder, "study.json")
    with open(study_path, "w") as f:
        json.dump(study, f)
    keys = [metric["summary_key"] for metric in study["metrics"]]
    with open(os.path.join(folder, "study.csv"), "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["run", axis, "seed", "status", "wall_time_s", *keys])
        for value, seed, *values in runs:
            writer.writerow([f"{axis}-{value}_seed{seed}", value, seed, *values])
    return study_path


# The paper study again on another binary (or rank count): vacuum's three runs, air's one.
AGAIN_RUNS = [("vacuum", 1, "done", 600, 0.17, 0.79, 0.031), ("vacuum", 2, "done", 660, 0.18, 0.78, 0.032),
              ("vacuum", 3, "done", 720, 0.19, 0.77, 0.033), ("air", 1, "done", 1200, 0.081, 0.37, 0.020)]


def run_tool(*options, air=False):
    """The report's lines after the tool has replaced its table, and the table's rows by their
    first cell: the paper study's table, or with `air` the air study's with the paper's as the
    ratios' numerators."""
    with tempfile.TemporaryDirectory() as folder:
        paper_folder, air_folder = os.path.join(folder, "paper"), os.path.join(folder, "air")
        paper = write_study(paper_folder, STUDY, "gas", RUNS)
        study_path, study_folder = (write_study(air_folder, AIR_STUDY, "bin", AIR_RUNS), air_folder) if air \
            else (paper, paper_folder)
        report = os.path.join(folder, "report.md")
        with open(report, "w") as f:
            f.write("before\n<!-- study_table: study -->\nold\n<!-- end study_table -->\nafter\n")
        ratio_from = ["--ratio-from", paper, paper_folder] if air else []
        if "--against" in options:  # the paper study run again, against the first
            again_folder = os.path.join(folder, "again")
            write_study(again_folder, STUDY, "gas", AGAIN_RUNS)
            study_path, study_folder = os.path.join(again_folder, "study.json"), again_folder
            options = tuple(o for o in options if o != "--against") + ("--against", paper, paper_folder)
        subprocess.run([sys.executable, TOOL, study_path, study_folder, "--into", report, *ratio_from, *options],
                       check=True)
        with open(report) as f:
            lines = f.read().split("\n")
    rows = {}
    for line in lines:  # the first table's row of a title, or the second's under "against: TITLE"
        if line.startswith("| "):
            title = line.split(" | ")[0].lstrip("| ")
            rows[f"against: {title}" if title in rows else title] = line
    return lines, rows


class StudyTable(unittest.TestCase):
    def test_means_errors_ratio_and_markers(self):
        lines, rows = run_tool(*RATIO)
        self.assertEqual(lines[0], "before")
        self.assertEqual(lines[-3:], ["<!-- end study_table -->", "after", ""])
        # vacuum 0.15, 0.16, 0.17: mean 0.16, sample sd 0.01, SE 0.01 / sqrt(3) = 0.00577;
        # air 0.07, 0.08, 0.09 (the failed run's 0.5 left out): mean 0.08, the same SE.
        self.assertIn("| 0.1600 +- 0.0058 (3) | 0.0800 +- 0.0058 (3) |", rows["peak flow rate [kg/s]"])
        # 0.77 is inside 0.75 +- 0.25; air's 0.35 is 0.40 below 0.75, outside: bold.
        self.assertIn("| 0.7700 +- 0.0058 (3) | **0.3500 +- 0.0058 (3)** |", rows["discharged"])
        # lengths in mm: 32 +- 0.577 and 21 +- 0.577 mm.
        self.assertIn("| 32.00 +- 0.58 (3) | 21.00 +- 0.58 (3) |", rows["width [mm]"])
        # 0.16 / 0.08 = 2.00; SE 2 sqrt((0.00577 / 0.16)^2 + (0.00577 / 0.08)^2) = 0.161; 2.0 is outside 1.5 +- 0.3.
        self.assertIn("| - | **2.00 +- 0.16 (3)** |", rows["peak ratio (gas=vacuum over the column's)"])
        # wall times: vacuum 660 s = 11.0 min, air (the three done) 1260 s = 21.0 min.
        self.assertIn("| 11.0 | 21.0 |", rows["wall time of a run [min]"])

    def test_band_only_marks_the_named_variant(self):
        _, rows = run_tool(*RATIO, "--band-only", "discharged", "gas=vacuum", "--band-only", "peak ratio", "gas=vacuum")
        self.assertIn("| 0.7700 +- 0.0058 (3) | 0.3500 +- 0.0058 (3) |", rows["discharged"])
        self.assertIn("| - | 2.00 +- 0.16 (3) |", rows["peak ratio (gas=vacuum over the column's)"])

    def test_variants_as_rows(self):
        _, rows = run_tool(*RATIO, "--variants-as-rows")
        # The same cells as test_means_errors_ratio_and_markers, turned: a row per variant.
        self.assertIn("| peak ratio (gas=vacuum over the row's) |", rows["variant"])
        self.assertEqual(rows["paper"], "| paper |  | 0.75 +- 0.25 |  | 1.5 +- 0.3 |  |")
        self.assertEqual(rows["gas=air"], "| gas=air | 0.0800 +- 0.0058 (3) | **0.3500 +- 0.0058 (3)** | "
                         "21.00 +- 0.58 (3) | **2.00 +- 0.16 (3)** | 21.0 |")

    def test_ratio_from_another_study(self):
        _, rows = run_tool(*RATIO, air=True)
        # the paper's vacuum 0.16 +- 0.00577 over sealed 0.07, 0.09 (mean 0.08, SE 0.01): 2.00,
        # SE 2 sqrt((0.00577 / 0.16)^2 + (0.01 / 0.08)^2) = 0.260, n = min(3, 2), outside 1.5 +- 0.3;
        # over open 0.10, 0.12 (0.11 +- 0.01): 1.4545, SE 0.142, inside.
        self.assertIn("| **2.00 +- 0.26 (2)** | 1.45 +- 0.14 (2) |",
                      rows["peak ratio (gas=vacuum of study over the column's)"])


    def test_against_another_study(self):
        _, rows = run_tool("--against")
        # vacuum: 0.17, 0.18, 0.19 against 0.15, 0.16, 0.17: +0.02, SE hypot(0.00577, 0.00577) =
        # 0.00816, 2.4 of it: bold. air: one run of 0.081 against 0.07, 0.08, 0.09 (the failed
        # run left out; mean 0.08, sd 0.01, SE 0.00577): +0.001 over hypot(0.01, 0.00577) = 0.0115,
        # +0.1 of it.
        self.assertIn("| **+0.0200 (+2.4)** | +0.001 (+0.1) |", rows["against: peak flow rate [kg/s]"])
        # discharged: vacuum 0.78 against 0.77, +0.0100 over 0.00816: +1.2; air 0.37 against
        # 0.35: +0.020 over 0.0115: +1.7.
        self.assertIn("| +0.0100 (+1.2) | +0.020 (+1.7) |", rows["against: discharged"])


if __name__ == "__main__":
    unittest.main()
