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
    ],
}

# (gas, seed, status, wall time [s], peak [kg/s], discharged): the failed run must not count.
RUNS = [
    ("vacuum", 1, "done", 600, 0.15, 0.78), ("vacuum", 2, "done", 660, 0.16, 0.77), ("vacuum", 3, "done", 720, 0.17, 0.76),
    ("air", 1, "done", 1200, 0.07, 0.36), ("air", 2, "failed", 30, 0.5, 0.9), ("air", 3, "done", 1260, 0.08, 0.34),
    ("air", 4, "done", 1320, 0.09, 0.35),
]


class StudyTable(unittest.TestCase):
    def test_means_errors_ratio_and_markers(self):
        with tempfile.TemporaryDirectory() as folder:
            study_path = os.path.join(folder, "paper.json")
            with open(study_path, "w") as f:
                json.dump(STUDY, f)
            with open(os.path.join(folder, "study.csv"), "w", newline="") as f:
                writer = csv.writer(f)
                writer.writerow(["run", "gas", "seed", "status", "wall_time_s", "hopper.peak", "hopper.discharged"])
                for gas, seed, status, wall, peak, discharged in RUNS:
                    writer.writerow([f"gas-{gas}_seed{seed}", gas, seed, status, wall, peak, discharged])
            report = os.path.join(folder, "report.md")
            with open(report, "w") as f:
                f.write("before\n<!-- study_table: paper -->\nold\n<!-- end study_table -->\nafter\n")
            subprocess.run([sys.executable, TOOL, study_path, folder, "--into", report,
                            "--ratio", "peak ratio", "hopper.peak", "gas=vacuum", "1.5", "0.3"], check=True)
            with open(report) as f:
                lines = f.read().split("\n")
        self.assertEqual(lines[0], "before")
        self.assertEqual(lines[-3:], ["<!-- end study_table -->", "after", ""])
        rows = {line.split(" | ")[0].lstrip("| "): line for line in lines if line.startswith("| ")}
        # vacuum 0.15, 0.16, 0.17: mean 0.16, sample sd 0.01, SE 0.01 / sqrt(3) = 0.00577;
        # air 0.07, 0.08, 0.09 (the failed run's 0.5 left out): mean 0.08, the same SE.
        self.assertIn("| 0.1600 +- 0.0058 (3) | 0.0800 +- 0.0058 (3) |", rows["peak flow rate [kg/s]"])
        # 0.77 is inside 0.75 +- 0.25; air's 0.35 is 0.40 below 0.75, outside: bold.
        self.assertIn("| 0.7700 +- 0.0058 (3) | **0.3500 +- 0.0058 (3)** |", rows["discharged"])
        # 0.16 / 0.08 = 2.00; SE 2 sqrt((0.00577 / 0.16)^2 + (0.00577 / 0.08)^2) = 0.161; 2.0 is outside 1.5 +- 0.3.
        self.assertIn("| - | **2.00 +- 0.16 (3)** |", rows["peak ratio (gas=vacuum over the column's)"])
        # wall times: vacuum 660 s = 11.0 min, air (the three done) 1260 s = 21.0 min.
        self.assertIn("| 11.0 | 21.0 |", rows["wall time of a run [min]"])


if __name__ == "__main__":
    unittest.main()
