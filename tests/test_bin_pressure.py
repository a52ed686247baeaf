#!/usr/bin/python3
"""tools/bin_pressure.py on a synthetic study whose grids hold pressures chosen by hand."""

import csv
import json
import os
import struct
import subprocess
import sys
import tempfile
import unittest

TOOL = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools", "bin_pressure.py")

STUDY = {"case": "case.json", "axes": [{"name": "bin", "values": [{"name": "sealed", "set": []}]}],
         "replicates": 3, "metrics": []}


def write_grid(path, pressures_Pa):
    """A VTI as grainflow writes it (appended raw, UInt64 headers): 2 x 1 x 4 cells of 0.05 m,
    cell centres at z = 0.025, 0.075, 0.125 and 0.175 m; pressures x fastest, then z."""
    data = struct.pack("<Q", 8 * len(pressures_Pa)) + struct.pack(f"<{len(pressures_Pa)}d", *pressures_Pa)
    header = ('<?xml version="1.0"?>\n<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian" '
              'header_type="UInt64">\n<ImageData WholeExtent="0 2 0 1 0 4" Origin="0 0 0" Spacing="0.05 0.05 0.05">\n'
              '<Piece Extent="0 2 0 1 0 4"><CellData>\n<DataArray type="Float64" Name="air_pressure_Pa" '
              'NumberOfComponents="1" format="appended" offset="0"/>\n</CellData></Piece>\n</ImageData>\n'
              '<AppendedData encoding="raw">_')
    with open(path, "wb") as f:
        f.write(header.encode() + data + b"\n</AppendedData>\n</VTKFile>\n")


def write_run(folder, grid_time_s, pressures_Pa):
    """A run's folder: run.json with the hopper's plate at 0.1 m and one grid at grid_time_s."""
    os.makedirs(os.path.join(folder, "grids"))
    with open(os.path.join(folder, "run.json"), "w") as f:
        json.dump({"case": {"geometry": {"hopper_bottom": {"height_m": 0.1}}}}, f)
    write_grid(os.path.join(folder, "grids", "grid_0000.vti"), pressures_Pa)
    with open(os.path.join(folder, "grids.pvd"), "w") as f:
        f.write('<?xml version="1.0"?>\n<VTKFile type="Collection" version="1.0"><Collection>\n'
                f'<DataSet timestep="{grid_time_s}" file="grids/grid_0000.vti"/>\n</Collection></VTKFile>\n')


class BinPressure(unittest.TestCase):
    def test_median_below_the_plate_and_mean_over_seeds(self):
        with tempfile.TemporaryDirectory() as folder:
            # Below the plate (z = 0.025 and 0.075 m): seed 1 holds 10, 30, 20, 40 (median 25),
            # seed 2 20, 50, 30, 40 (median 35); the 1000 Pa above the plate must not count.
            # Seed 3's grid is at 0.5 s, beyond 0.02 s of 0.2 s: left out.
            write_run(os.path.join(folder, "bin-sealed_seed1"), 0.2, [10, 30, 20, 40, 1000, 1000, 1000, 1000])
            write_run(os.path.join(folder, "bin-sealed_seed2"), 0.21, [20, 50, 30, 40, 1000, 1000, 1000, 1000])
            write_run(os.path.join(folder, "bin-sealed_seed3"), 0.5, [0, 0, 0, 0, 0, 0, 0, 0])
            study_path = os.path.join(folder, "study.json")
            with open(study_path, "w") as f:
                json.dump(STUDY, f)
            with open(os.path.join(folder, "study.csv"), "w", newline="") as f:
                writer = csv.writer(f)
                writer.writerow(["run", "bin", "seed", "status", "wall_time_s"])
                for seed in (1, 2, 3):
                    writer.writerow([f"bin-sealed_seed{seed}", "sealed", seed, "done", 60])
            result = subprocess.run([sys.executable, TOOL, study_path, folder, "--times-s", "0.2"],
                                    check=True, capture_output=True, text=True)
        # mean (25 + 35) / 2 = 30, sample sd 7.07, SE 7.07 / sqrt(2) = 5.0, n = 2.
        self.assertIn("| bin=sealed | 30.0 +- 5.0 (2) |", result.stdout)


if __name__ == "__main__":
    unittest.main()
