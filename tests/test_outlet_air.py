#!/usr/bin/python3
"""tools/outlet_air.py on a synthetic study whose grids hold values chosen by hand."""

import csv
import json
import os
import struct
import subprocess
import sys
import tempfile
import unittest

TOOL = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools", "outlet_air.py")

STUDY = {"case": "case.json", "axes": [{"name": "bin", "values": [{"name": "sealed", "set": []}]}],
         "replicates": 3, "metrics": []}


def write_grid(path, arrays):
    """A VTI as grainflow writes it (appended raw, UInt64 headers): 2 x 1 x 4 cells of 0.05 m,
    cell centres at x = 0.025, 0.075 and z = 0.025, 0.075, 0.125, 0.175 m; each array's values
    x fastest, then z, components innermost."""
    declared, data, offset = "", b"", 0
    for name, (components, values) in arrays.items():
        declared += (f'<DataArray type="Float64" Name="{name}" NumberOfComponents="{components}" format="appended" '
                     f'offset="{offset}"/>\n')
        block = struct.pack("<Q", 8 * len(values)) + struct.pack(f"<{len(values)}d", *values)
        data += block
        offset += len(block)
    header = ('<?xml version="1.0"?>\n<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian" '
              'header_type="UInt64">\n<ImageData WholeExtent="0 2 0 1 0 4" Origin="0 0 0" Spacing="0.05 0.05 0.05">\n'
              f'<Piece Extent="0 2 0 1 0 4"><CellData>\n{declared}</CellData></Piece>\n</ImageData>\n'
              '<AppendedData encoding="raw">_')
    with open(path, "wb") as f:
        f.write(header.encode() + data + b"\n</AppendedData>\n</VTKFile>\n")


def vertical(values):
    """Three-component values with the given z components, x and y zero."""
    return 3, [c for v in values for c in (0.0, 0.0, v)]


def write_run(folder, grid_time_s, arrays):
    """A run's folder: run.json with the hopper's plate at 0.1 m, S_pz's layer 0.05 m above it
    (the cells at z = 0.175 m) over x in [0, 0.1] at 0.2 s, and one grid at grid_time_s."""
    os.makedirs(os.path.join(folder, "grids"))
    hopper = {"interaction_time_s": 0.2, "interaction_height_above_outlet_m": 0.05, "interaction_region_m": [0.0, 0.1]}
    with open(os.path.join(folder, "run.json"), "w") as f:
        json.dump({"case": {"geometry": {"hopper_bottom": {"height_m": 0.1}}, "gravity_m_per_s2": [0, 0, -10],
                            "material": {"particle_density_kg_per_m3": 2000},
                            "observers": [{"model": "hopper", "parameters": hopper}]}}, f)
    write_grid(os.path.join(folder, "grids", "grid_0000.vti"), arrays)
    with open(os.path.join(folder, "grids.pvd"), "w") as f:
        f.write('<?xml version="1.0"?>\n<VTKFile type="Collection" version="1.0"><Collection>\n'
                f'<DataSet timestep="{grid_time_s}" file="grids/grid_0000.vti"/>\n</Collection></VTKFile>\n')


def run_tool(folder, seeds, times_s):
    study_path = os.path.join(folder, "study.json")
    with open(study_path, "w") as f:
        json.dump(STUDY, f)
    with open(os.path.join(folder, "study.csv"), "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["run", "bin", "seed", "status", "wall_time_s"])
        for seed in seeds:
            writer.writerow([f"bin-sealed_seed{seed}", "sealed", seed, "done", 60])
    return subprocess.run([sys.executable, TOOL, study_path, folder, "--times-s", *map(str, times_s)],
                          check=True, capture_output=True, text=True).stdout


class OutletAir(unittest.TestCase):
    def test_bin_pressure_is_the_median_below_the_plate_and_the_mean_over_seeds(self):
        with tempfile.TemporaryDirectory() as folder:
            # Below the plate (z = 0.025 and 0.075 m): seed 1 holds 10, 30, 20, 40 (median 25),
            # seed 2 20, 50, 30, 40 (median 35); the 1000 Pa above the plate must not count.
            # Seed 3's grid is at 0.5 s, beyond 0.02 s of 0.2 s: left out.
            for seed, time_s, low in ((1, 0.2, [10, 30, 20, 40]), (2, 0.21, [20, 50, 30, 40]), (3, 0.5, [0] * 4)):
                write_run(os.path.join(folder, f"bin-sealed_seed{seed}"), time_s,
                          {"air_pressure_Pa": (1, low + [1000] * 4)})
            out = run_tool(folder, (1, 2, 3), [0.2])
        # mean (25 + 35) / 2 = 30, sample sd 7.07, SE 7.07 / sqrt(2) = 5.0, n = 2; the layer's
        # columns are empty (no velocities in these grids).
        self.assertIn("| bin=sealed | 30.0 +- 5.0 (2) | - | - | - | - |", out)

    def test_the_layer_weights_by_the_solid_fraction_as_the_drag_sum_does(self):
        with tempfile.TemporaryDirectory() as folder:
            # The layer's two cells (z = 0.175 m): solid fractions 0.2 and 0.6, grains falling at
            # 1 and 0.5 m/s, air rising at 0.5 and still; the cells below must not count.
            # Weighted: grains (0.2 * -1 + 0.6 * -0.5) / 0.8 = -0.625 m/s, air 0.1 / 0.8 = 0.125,
            # slip 0.75 m/s. Drag up 400 and 800 N/m^3 over the weight 0.8 * 2000 * 10 = 16000:
            # S_pz 0.075, over the slip 0.1 s/m.
            below = [9.0] * 6
            write_run(os.path.join(folder, "bin-sealed_seed1"), 0.2, {
                "deposited_solid_fraction": (1, [0.5] * 6 + [0.2, 0.6]),
                "velocity_m_per_s": vertical(below + [-1.0, -0.5]),
                "air_velocity_m_per_s": vertical(below + [0.5, 0.0]),
                "drag_on_grains_N_per_m3": vertical(below + [400.0, 800.0]),
                "air_pressure_Pa": (1, [5.0] * 8)})
            out = run_tool(folder, (1,), [0.2])
        self.assertIn("| bin=sealed | 5.000 (1) | -0.6250 (1) | 0.1250 (1) | 0.7500 (1) | 0.1000 (1) |", out)


if __name__ == "__main__":
    unittest.main()
