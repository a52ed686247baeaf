"""Tests of the package grainflow.

The tests of a real run read the output folder named by GRAINFLOW_TEST_RUN (ctest's fixture
python_fixture_run: cases/column.json for 0.2 ms after 0.1 ms of settling, with grids and
checkpoints; tests/python_fixture.cmake); without it they are skipped. The others build
their files here.
"""

import json
import math
import os
import shutil
import struct
import tempfile
import unittest

import numpy as np

import grainflow
from grainflow.checkpoint import FNV_BASIS, MAGIC, fnv1a64

RUN = os.environ.get("GRAINFLOW_TEST_RUN")


def checkpoint_bytes(header, columns, air_state=()):
    """A checkpoint as core/src/checkpoint.cpp writes it, from a header and one list of values per component."""
    text = json.dumps(header).encode()
    body = MAGIC + struct.pack("<Q", len(text)) + text
    body += b"".join(struct.pack(f"<{len(c)}d", *c) for c in columns) + struct.pack(f"<{len(air_state)}d", *air_state)
    return body + struct.pack("<Q", fnv1a64(body))


class TempDir(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="grainflow_test_")
        self.addCleanup(shutil.rmtree, self.dir)

    def write(self, name, data):
        path = os.path.join(self.dir, name)
        with open(path, "wb" if isinstance(data, bytes) else "w") as f:
            f.write(data)
        return path


class Fnv1a(unittest.TestCase):
    def test_published_values(self):
        # The reference values of FNV-1a 64 (Fowler, Noll, Vo test suite), from the published basis.
        self.assertEqual(fnv1a64(b"", FNV_BASIS), 0xCBF29CE484222325)
        self.assertEqual(fnv1a64(b"a", FNV_BASIS), 0xAF63DC4C8601EC8C)
        self.assertEqual(fnv1a64(b"foobar", FNV_BASIS), 0x85944171F73967E8)

    def test_grainflow_basis(self):
        # core/src/checkpoint.cpp's basis (that real checkpoints pass is FixtureRun's test)
        self.assertEqual(fnv1a64(b""), 1469598103934665603)


class SyntheticCheckpoint(TempDir):
    HEADER = {"time_s": 0.25, "steps": 7, "particles": 2, "particle_mass_kg": 1e-3, "dimensions": 3,
              "air_state_values": 3,
              "fields": [{"name": "position_m", "components": 3}, {"name": "bulk_density_kg_per_m3", "components": 1}]}
    # x of both particles, then y, then z (component-major), then the density
    COLUMNS = [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0], [1500.0, 1510.0]]

    def setUp(self):
        super().setUp()
        self.data = checkpoint_bytes(self.HEADER, self.COLUMNS, air_state=(0.5, 0.25, 0.125))
        self.path = self.write("good.chk", self.data)

    def test_fields_are_per_particle_rows(self):
        chk = grainflow.read_checkpoint(self.path)
        self.assertEqual(chk.time_s, 0.25)
        self.assertEqual(chk.particles, 2)
        np.testing.assert_array_equal(chk.fields["position_m"], [[1.0, 3.0, 5.0], [2.0, 4.0, 6.0]])
        np.testing.assert_array_equal(chk.fields["bulk_density_kg_per_m3"], [1500.0, 1510.0])
        np.testing.assert_array_equal(chk.air_state, [0.5, 0.25, 0.125])

    def test_damaged_files_are_refused(self):
        flipped = bytearray(self.data)
        flipped[len(flipped) // 2] ^= 0x01
        cases = {"checksum": bytes(flipped), "checksum mismatch": self.data[:-100] + self.data[-8:],
                 "signature": b"GRAINFLOW-CHECKPOINT 2\n" + self.data[len(MAGIC):], "without": b"short"}
        for what, data in cases.items():
            with self.subTest(what=what):
                with self.assertRaisesRegex(grainflow.CheckpointError, what):
                    grainflow.read_checkpoint(self.write("bad.chk", data))

    def test_lengths_are_checked_without_the_checksum(self):
        header = dict(self.HEADER, particles=3)  # more particles than the file holds
        path = self.write("long.chk", checkpoint_bytes(header, self.COLUMNS))
        with self.assertRaisesRegex(grainflow.CheckpointError, "shorter than its header"):
            grainflow.read_checkpoint(path, verify=False)


class SyntheticCsv(TempDir):
    def test_columns_by_name_and_a_row_cut_short(self):
        path = self.write("series.csv", "t_s,kinetic_energy_J\n0,1\n0.001,2.5\n0.002\n")
        s = grainflow.read_csv(path)
        np.testing.assert_array_equal(s["t_s"], [0.0, 0.001])
        np.testing.assert_array_equal(s["kinetic_energy_J"], [1.0, 2.5])

    def test_header_only(self):
        s = grainflow.read_csv(self.write("settle.csv", "t_settle_s,max_speed_m_per_s\n"))
        self.assertEqual(s["t_settle_s"].shape, (0,))


@unittest.skipUnless(RUN, "GRAINFLOW_TEST_RUN (an output folder with every kind of output) is not set")
class FixtureRun(unittest.TestCase):
    """The outputs of the ctest fixture python_fixture_run."""

    @classmethod
    def setUpClass(cls):
        cls.out = grainflow.Run(RUN)
        cls.n = cls.out.summary["particles"]
        cls.end_s = cls.out.summary["end_time_s"]

    def test_run_json_holds_the_resolved_case(self):
        info = self.out.run_info
        self.assertIn("version", info["grainflow"])
        self.assertGreater(self.out.case["output"]["checkpoint_interval_s"], 0)
        self.assertTrue(self.out.case["output"]["grid"]["enabled"])
        self.assertGreater(self.n, 0)

    def test_series_times_increase_to_the_end(self):
        t = self.out.series["t_s"]
        self.assertGreaterEqual(len(t), 5)
        self.assertEqual(t[0], 0.0)
        self.assertTrue(np.all(np.diff(t) > 0), t)
        self.assertAlmostEqual(t[-1], self.end_s, delta=1e-8)
        for name, column in self.out.series.items():
            self.assertEqual(column.shape, t.shape, name)
            self.assertTrue(np.all(np.isfinite(column)), name)

    def test_settle_series(self):
        t = self.out.settle["t_settle_s"]
        self.assertGreaterEqual(len(t), 2)
        self.assertTrue(np.all(np.diff(t) > 0), t)
        self.assertTrue(np.all(self.out.settle["max_speed_m_per_s"] >= 0))
        # settle.csv writes 9 significant digits, summary.json all 17: the last row may round up.
        self.assertLessEqual(t[-1], self.out.summary["settle"]["time_s"] * (1 + 1e-8))

    def test_snapshots_hold_every_particle(self):
        times, files = self.out.collection("particles")
        self.assertGreaterEqual(len(times), 3)
        self.assertTrue(np.all(np.diff(times) > 0), times)
        self.assertEqual(times[0], 0.0)
        self.assertAlmostEqual(times[-1], self.end_s, delta=1e-8)
        count = 0
        for t, p in self.out.snapshots():
            count += 1
            self.assertEqual(p["position_m"].shape, (self.n, 3), t)
            self.assertEqual(p["stress_Pa"].shape, (self.n, 6), t)
            self.assertEqual(p["packing_fraction"].shape, (self.n,), t)
            np.testing.assert_allclose(p["speed_m_per_s"], np.linalg.norm(p["velocity_m_per_s"], axis=1))
            self.assertTrue(np.all(np.isfinite(p["position_m"])), t)
        self.assertEqual(count, len(files))

    def test_a_parallel_file_joins_its_pieces(self):
        # A PVTU (a run on many ranks) over two pieces, here the fixture's first snapshot
        # twice: read_vtk joins them in order; pieces of other arrays are refused.
        _, files = self.out.collection("particles")
        first = grainflow.read_vtu(files[0])
        with tempfile.TemporaryDirectory(prefix="grainflow_pvtu_") as folder:
            shutil.copy(files[0], os.path.join(folder, "a.vtu"))
            shutil.copy(files[0], os.path.join(folder, "b.vtu"))
            pvtu = os.path.join(folder, "two.pvtu")
            with open(pvtu, "w") as f:
                f.write('<?xml version="1.0"?>\n<VTKFile type="PUnstructuredGrid" version="1.0">\n'
                        '<PUnstructuredGrid GhostLevel="0"><Piece Source="a.vtu"/><Piece Source="b.vtu"/>'
                        '</PUnstructuredGrid></VTKFile>\n')
            joined = grainflow.read_vtk(pvtu)
            self.assertEqual(sorted(joined), sorted(first))
            for name, values in first.items():
                np.testing.assert_array_equal(joined[name], np.concatenate([values, values]))
            with open(os.path.join(folder, "c.vtu"), "wb") as f:
                f.write(open(files[0], "rb").read().replace(b'Name="speed_m_per_s"', b'Name="other_m_per_s"'))
            with open(pvtu, "w") as f:
                f.write('<VTKFile type="PUnstructuredGrid"><PUnstructuredGrid><Piece Source="a.vtu"/>'
                        '<Piece Source="c.vtu"/></PUnstructuredGrid></VTKFile>\n')
            with self.assertRaisesRegex(ValueError, "piece 1 holds other arrays"):
                grainflow.read_vtk(pvtu)

    def test_settle_snapshots(self):
        times, _ = self.out.collection("settle")
        self.assertGreaterEqual(len(times), 1)
        for _, p in self.out.settle_snapshots():
            self.assertEqual(len(p["position_m"]), self.n)

    def test_grid_spans_the_domain(self):
        grid_case = self.out.case["output"]["grid"]
        times, files = self.out.collection("grids")
        self.assertEqual(len(times), len(grid_case["times_s"]))
        for t, wanted in zip(times, sorted(grid_case["times_s"])):
            self.assertAlmostEqual(t, wanted, delta=2e-5)  # the first step at or after the time
        domain = find_domain(self.out.case)
        for _, grid in self.out.grids():
            cell = grid_case["cell_size_m"]
            self.assertEqual(grid.spacing, (cell, cell, cell))
            if domain is not None:
                lower, upper = domain
                self.assertEqual(grid.origin, tuple(lower))
                self.assertEqual(grid.cells, tuple(max(1, round((b - a) / cell)) for a, b in zip(lower, upper)))
            nx, ny, nz = grid.cells
            self.assertEqual(grid.arrays["packing_fraction"].shape, (nz, ny, nx))
            self.assertEqual(grid.arrays["velocity_m_per_s"].shape, (nz, ny, nx, 3))
            self.assertEqual(grid.arrays["stress_Pa"].shape, (nz, ny, nx, 6))
            np.testing.assert_array_equal(grid.arrays["tau_zz_Pa"], grid.arrays["stress_Pa"][..., 2])
            packing = grid.arrays["packing_fraction"]
            self.assertTrue(np.all(packing >= 0) and 0.3 < packing.max() < 1.0, packing.max())
            self.assertEqual(len(grid.centres(0)), nx)
            # the particles lie inside the grid
            first = grainflow.read_vtu(self.out.collection("particles")[1][0])["position_m"]
            top = np.array(grid.origin) + np.array(grid.cells) * cell
            self.assertTrue(np.all(first >= np.array(grid.origin) - 1e-12) and np.all(first <= top + 1e-12))

    def test_final_checkpoint_is_the_last_snapshot(self):
        chk = self.out.checkpoint("final")
        self.assertEqual(chk.particles, self.n)
        self.assertEqual(chk.time_s, self.end_s)
        self.assertAlmostEqual(chk.header["particle_mass_kg"] * self.n, self.out.summary["mass_kg"], delta=1e-12)
        self.assertEqual(chk.header["steps"], self.out.summary["steps"])
        self.assertEqual(len(chk.air_state), 0)  # a vacuum
        _, files = self.out.collection("particles")
        last = grainflow.read_vtu(files[-1])
        for name in ("position_m", "velocity_m_per_s", "stress_Pa", "bulk_density_kg_per_m3"):
            np.testing.assert_array_equal(chk.fields[name], last[name], name)

    def test_every_checkpoint(self):
        files = self.out.checkpoints()
        names = [os.path.basename(f) for f in files]
        self.assertEqual(names[0], "settled.chk")
        self.assertEqual(names[-1], "final.chk")
        self.assertGreaterEqual(len(files), 3, names)  # and at least one checkpoints/t_<time>.chk
        times = [grainflow.read_checkpoint(f).time_s for f in files]
        self.assertEqual(times[0], 0.0)  # settled.chk: t = 0 is the end of settling
        self.assertTrue(all(a < b for a, b in zip(times, times[1:])), times)
        for f, t in zip(files[1:-1], times[1:-1]):
            self.assertTrue(math.isclose(float(os.path.basename(f)[2:-4]), t, abs_tol=5.1e-7), (f, t))  # t_{:.6f}

    def test_a_damaged_copy_is_refused(self):
        with tempfile.TemporaryDirectory() as folder:
            with open(self.out.path("final.chk"), "rb") as f:
                data = bytearray(f.read())
            copy = os.path.join(folder, "damaged.chk")
            data[len(data) // 2] ^= 0x40  # one bit of one particle's value
            with open(copy, "wb") as f:
                f.write(data)
            with self.assertRaisesRegex(grainflow.CheckpointError, "checksum mismatch"):
                grainflow.read_checkpoint(copy)
            with open(copy, "wb") as f:
                f.write(data[: len(data) // 3])
            with self.assertRaisesRegex(grainflow.CheckpointError, "damaged or truncated"):
                grainflow.read_checkpoint(copy)

    def test_a_missing_file(self):
        with self.assertRaises(FileNotFoundError):
            self.out.checkpoint("interrupted")


def find_domain(case):
    """(min_m, max_m) of the case's "domain", wherever in the case it stands; None if nowhere."""
    if isinstance(case, dict):
        d = case.get("domain")
        if isinstance(d, dict) and "min_m" in d and "max_m" in d:
            return d["min_m"], d["max_m"]
        for value in case.values():
            found = find_domain(value)
            if found is not None:
                return found
    return None


if __name__ == "__main__":
    unittest.main()
