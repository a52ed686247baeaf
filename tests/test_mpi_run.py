#!/usr/bin/python3
"""`grainflow run` on many ranks (issue 35) against the same run on one rank.

Reference: the one-rank run of cases/column.json's bed falling from its jittered lattice
(settling off, 4 ms, about 2000 steps of the midpoint rule), written to its own folder. On 2
and 3 ranks the run writes the same files (series.csv, summary.json, snapshots, checkpoints)
with the same rows, steps, particles, neighbour rebuilds and pairs (the snapshots one PVTU
over a VTU a rank, read with the Python package), and values equal to
round-off: the rank count changes only the order of the pair sums where halo copies are
neighbours and of the sums over ranks. Measured: series.csv the same to its printed digits
(2026-12-24); the test allows 1e-7 relative, where a stale or missing halo moves the values
by 1e-3 and more. A checkpoint written on 2 ranks (at 2 ms) and continued on 3 ends where
the straight run ends, to the same tolerance, and so does a study's run on 2 ranks
(ranks_per_run) or 3 (--ranks). Usage: test_mpi_run.py GRAINFLOW MPIEXEC SOURCE_DIR
"""

import csv
import glob
import json
import os
import subprocess
import sys
import tempfile
import unittest

import numpy

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
import grainflow  # noqa: E402  (the package of this source tree)

GRAINFLOW, MPIEXEC, SOURCE = sys.argv[1:4]
CASE = os.path.join(SOURCE, "cases", "column.json")
# The lattice jittered (seed 1, no perturbation of the velocities): from the perfect lattice
# the order of the sums decides which neighbours stay exactly level with a particle, which
# the half sphere of Appendix A counts in neither half (tests/test_mpi_grains.cpp).
SETTINGS = ["--set", "run.seed=1", "--set", "run.perturbation.velocity_m_per_s=0", "--set", "run.settle.enabled=false", "--set", "run.end_time_s=0.004", "--set", "output.snapshot_interval_s=0.002",
            "--set", "output.checkpoint_interval_s=0.001"]
TOLERANCE = 1e-7  # relative, of each series value and summary number


def run(ranks, out, *extra):
    env = dict(os.environ, OMP_NUM_THREADS="1", OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    command = [MPIEXEC, "-np", str(ranks), GRAINFLOW, "run", CASE, "--out", out, *SETTINGS, *extra]
    done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=600)
    if done.returncode != 0:
        raise AssertionError(f"{' '.join(command)} exited {done.returncode}:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}")
    return done.stdout


def series(folder):
    with open(os.path.join(folder, "series.csv")) as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in row] for row in rows[1:]]


def summary(folder):
    with open(os.path.join(folder, "summary.json")) as f:
        return json.load(f)


def relative(a, b):
    return abs(a - b) / max(abs(a), abs(b), 1e-300)


class ManyRanks(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="grainflow-mpi-run-")
        cls.one = os.path.join(cls.tmp.name, "one")
        run(1, cls.one)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def assert_same_run(self, folder):
        header, rows = series(self.one)
        other_header, other_rows = series(folder)
        self.assertEqual(other_header, header)
        self.assertEqual(len(other_rows), len(rows))
        worst = max(relative(a, b) for r, s in zip(rows, other_rows) for a, b in zip(r, s))
        print(f"{folder}: largest relative difference of series.csv from one rank: {worst:.3g}")
        self.assertLess(worst, TOLERANCE)
        one, other = summary(self.one), summary(folder)
        for key in ("status", "particles", "steps", "neighbour_rebuilds", "neighbour_pairs"):
            self.assertEqual(other[key], one[key], key)
        for key in ("mass_kg", "kinetic_energy_J", "max_speed_m_per_s", "end_time_s"):
            self.assertLess(relative(other[key], one[key]), TOLERANCE, key)
        # The snapshots: one VTU on one rank, a PVTU over a VTU a rank on many (item 4), at
        # the same times with the same particles (in rank order: matched by their reference
        # positions, the same lattice's on every rank count) and values.
        times, files = grainflow.read_pvd(os.path.join(self.one, "particles.pvd"))
        other_times, other_files = grainflow.read_pvd(os.path.join(folder, "particles.pvd"))
        self.assertEqual(other_times, times)
        self.assertTrue(all(f.endswith(".pvtu") for f in other_files), other_files)
        for one_file, other_file in zip(files, other_files):
            a, b = grainflow.read_vtk(one_file), grainflow.read_vtk(other_file)
            self.assertEqual(sorted(b), sorted(a))
            self.assertEqual(len(b["position_m"]), 9000)
            order_a, order_b = (numpy.lexsort(d["reference_position_m"].T[::-1]) for d in (a, b))
            for name in a:
                x, y = a[name][order_a], b[name][order_b]
                scale = max(float(numpy.abs(x).max()), 1e-300)
                self.assertLess(float(numpy.abs(x - y).max()) / scale, TOLERANCE, f"{other_file}: {name}")

    def test_two_and_three_ranks_write_the_one_rank_run(self):
        for ranks in (2, 3):
            folder = os.path.join(self.tmp.name, f"ranks{ranks}")
            log = run(ranks, folder)
            self.assertIn(f"on each of {ranks} ranks", log)
            self.assert_same_run(folder)
            census = summary(folder)["ranks"]  # the decomposition at the last list build
            self.assertEqual(census["count"], ranks)
            self.assertAlmostEqual(census["particles_per_rank"]["mean"] * ranks, 9000)
            self.assertGreater(census["halo_per_rank"]["min"], 0)

    def test_a_checkpoint_of_two_ranks_continues_on_three(self):
        folder = os.path.join(self.tmp.name, "continued")
        run(2, folder, "--until", "0.0025")
        # The checkpoint at the first step past 2 ms (t_0.002001.chk or so).
        [checkpoint] = glob.glob(os.path.join(folder, "checkpoints", "t_0.002*.chk"))
        run(3, folder, "--from", checkpoint)
        self.assert_same_run(folder)

    def test_a_study_runs_each_run_on_its_ranks(self):
        # grainflow study with ranks_per_run 2 (item 6): its run of seed 1 starts under
        # mpirun -np 2 and writes the one-rank run; --ranks 3 replaces the study's 2.
        settings = [SETTINGS[k + 1] for k in range(0, len(SETTINGS), 2) if SETTINGS[k + 1] != "run.seed=1"]
        study_file = os.path.join(self.tmp.name, "column_ranks.json")
        with open(study_file, "w") as f:
            json.dump({"case": CASE, "set": settings, "ranks_per_run": 2, "first_seed": 1,
                       "metrics": [{"name": "steps", "summary_key": "steps"}]}, f)
        for ranks_option, ranks in (([], 2), (["--ranks", "3"], 3)):
            out = os.path.join(self.tmp.name, f"study_ranks{ranks}")
            done = subprocess.run([GRAINFLOW, "study", study_file, "--out", out, *ranks_option],
                                  env=dict(os.environ, OMPI_MCA_rmaps_base_oversubscribe="1"),
                                  capture_output=True, text=True, timeout=600)
            self.assertEqual(done.returncode, 0, done.stdout[-3000:] + done.stderr[-3000:])
            with open(os.path.join(out, "study_runs.json")) as f:
                command = json.load(f)["runs"]["seed1"]["command"]
            self.assertTrue(command.startswith(f"mpirun -np {ranks} "), command)
            with open(os.path.join(out, "seed1", "grainflow.log")) as f:
                self.assertIn(f"on each of {ranks} ranks", f.read())
            self.assert_same_run(os.path.join(out, "seed1"))


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
