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
(ranks_per_run) or 3 (--ranks). The observers and the air on many ranks: the coarse hopper
with every shipped observer and grid files, and in air, on 2 and 3 ranks against one rank
(ObserversOnManyRanks, AirOnManyRanks: the tolerance and its reason at OBSERVER_TOLERANCE).
Usage: test_mpi_run.py GRAINFLOW MPIEXEC SOURCE_DIR
"""

import csv
import glob
import json
import os
import shutil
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


def run(ranks, out, *extra, case=CASE, settings=SETTINGS):
    env = dict(os.environ, OMP_NUM_THREADS="1", OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    command = [MPIEXEC, "-np", str(ranks), GRAINFLOW, "run", case, "--out", out, *settings, *extra]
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

    def assert_same_run(self, folder, snapshots_in_pieces=True):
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
        if snapshots_in_pieces:  # a run continued on one rank adds single VTU files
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

    def test_a_checkpoint_of_two_ranks_continues_on_three_and_on_one(self):
        folder = os.path.join(self.tmp.name, "continued")
        run(2, folder, "--until", "0.0025")
        # The checkpoint at the first step past 2 ms (t_0.002001.chk or so), in pieces: the
        # file lists one checkpoint a rank beside it, which the Python package joins.
        [checkpoint] = glob.glob(os.path.join(folder, "checkpoints", "t_0.002*.chk"))
        whole = grainflow.read_checkpoint(checkpoint)
        self.assertEqual([p["file"] for p in whole.header["pieces"]],
                         [f"{os.path.basename(checkpoint)}.pieces/rank_0000{r}.chk" for r in (0, 1)])
        self.assertEqual(whole.particles, 9000)
        self.assertEqual(len(whole.fields["position_m"]), 9000)
        self.assertEqual(sum(p["particles"] for p in whole.header["pieces"]), 9000)
        for ranks in (3, 1):
            continued = os.path.join(self.tmp.name, f"continued_on_{ranks}")
            shutil.copytree(folder, continued)
            run(ranks, continued, "--from", os.path.join(continued, "checkpoints", os.path.basename(checkpoint)))
            self.assert_same_run(continued, snapshots_in_pieces=ranks > 1)
        # A piece of another checkpoint (its checksum not the one listed) is refused.
        pieces = checkpoint + ".pieces"
        shutil.copy(os.path.join(pieces, "rank_00001.chk"), os.path.join(pieces, "rank_00000.chk"))
        with self.assertRaises(AssertionError) as refused:
            run(2, os.path.join(self.tmp.name, "refused"), "--from", checkpoint)
        self.assertIn("with another checksum than it lists (a piece of another checkpoint)", str(refused.exception))

    def test_a_seed_perturbs_the_velocities_alike_on_two_and_three_ranks(self):
        # On many ranks a seed's perturbation of the velocities at t = 0 is keyed by each
        # particle's id (its index in the bed's lattice), so 2 and 3 ranks draw the same one.
        # One rank keys it by the place in its store, as before (its bits unchanged), and its
        # store is sorted by cell by then: the same numbers (the draws' sum of squares and
        # largest are the same) given to other particles.
        seeded = ["--set", "run.perturbation.velocity_m_per_s=0.01", "--set", "run.end_time_s=0.001"]
        runs = {}
        for ranks in (1, 2, 3):
            folder = os.path.join(self.tmp.name, f"seeded{ranks}")
            run(ranks, folder, *seeded)
            runs[ranks] = series(folder)
        header = runs[1][0]
        worst = max(relative(a, b) for r, s in zip(runs[2][1], runs[3][1]) for a, b in zip(r, s))
        print(f"seeded: largest relative difference of series.csv on 3 ranks from 2: {worst:.3g}")
        self.assertLess(worst, TOLERANCE)
        start = {ranks: dict(zip(header, rows[0])) for ranks, (_, rows) in runs.items()}
        for column in ("kinetic_energy_J", "max_speed_m_per_s"):
            self.assertEqual(start[2][column], start[1][column], column)
        self.assertGreater(relative(start[2]["wall_force_over_weight"], start[1]["wall_force_over_weight"]), 0.01)
        # At t = 0 (the bed at rest) the kinetic energy is the perturbation's: uniform on
        # [-a, a) along each of 3 axes, M a^2 / 2 in all (variance a^2 / 3), to the sampling
        # error of 27,000 draws (0.5 %); the test allows 3 %.
        mass = summary(os.path.join(self.tmp.name, "seeded2"))["mass_kg"]
        self.assertLess(relative(start[2]["kinetic_energy_J"], 0.5 * mass * 0.01 ** 2), 0.03)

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


# The coarse hopper with every shipped observer and grid files (the observers on many ranks):
# the slit open from t = 0 and gravity 20 times the earth's, so that within 5 ms (about 2250
# steps) particles cross the slit, the hopper's stress ratios, flow pattern and streams are
# measured and the walls carry the bed. From the jittered lattice without settling.
HOPPER = os.path.join(SOURCE, "cases", "hopper_vacuum_coarse.json")
OBSERVERS = [
    {"model": "hopper", "parameters": {"mean_flow_rate_window_s": [0.001, 0.005], "stress_ratio_time_s": 0.002,
                                       "discharged_fraction_time_s": 0.003, "flow_rate_window_s": 0.002}},
    {"model": "mass_flow", "name": "slit", "parameters": {"patch": "slit"}},
    {"model": "probe", "parameters": {"points_m": [[0.05, 0.0025, 0.105]]}},
    {"model": "deposit"}, {"model": "angle_of_repose"}, {"model": "wall_forces"}]
FALLING_HOPPER = ["--set", "run.seed=1", "--set", "run.perturbation.velocity_m_per_s=0",
                  "--set", "run.settle.enabled=false", "--set", "run.end_time_s=0.005",
                  "--set", "gravity_m_per_s2=[0,0,-196.2]", "--set", "output.snapshot_interval_s=0",
                  "--set", "output.series_interval_s=0.0005", "--set", "output.grid.times_s=[0.0,0.005]"]
HOPPER_SETTINGS = FALLING_HOPPER + ["--set", "observers=" + json.dumps(OBSERVERS)]
# Of each quantity's largest magnitude over the run. The rank count changes the order of the
# sums (a particle's pair sums, the samples' and the observers' sums over ranks), and the
# falling bed's impacts amplify the round-off: the particles' stresses differ by 1e-9 of their
# largest at 4 ms and 1e-7 at 8 ms, so a series column differs by up to 2e-7 of its largest at
# 5 ms (measured 2026-12-24: the probe's shear stresses, the bin's stress ratio). A sum left
# to one rank's particles is off by the other ranks' share: tens of per cent.
OBSERVER_TOLERANCE = 2e-6


def numbers(value, path=""):
    """Every number of a JSON value, by its path."""
    if isinstance(value, dict):
        for key, item in value.items():
            yield from numbers(item, f"{path}/{key}")
    elif isinstance(value, list):
        for k, item in enumerate(value):
            yield from numbers(item, f"{path}/{k}")
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        yield path, value


class ObserversOnManyRanks(unittest.TestCase):
    CASE, SETTINGS, OBSERVERS = HOPPER, HOPPER_SETTINGS, [o.get("name", o["model"]) for o in OBSERVERS]
    ROUND_OFF_COLUMNS = ()
    RANK_COUNTS = (2, 3)
    MANY_RANK_SETTINGS = []  # added to the runs on many ranks only

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="grainflow-mpi-observers-")
        cls.one = os.path.join(cls.tmp.name, "one")
        run(1, cls.one, *cls.SETTINGS, case=cls.CASE, settings=[])

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def check_what_one_rank_measured(self, one):
        self.assertGreater(one["slit"]["particles"], 10)  # the slit's mass flow has something to count
        self.assertEqual(one["hopper"]["discharged_mass_kg"], one["slit"]["mass_kg"])

    def test_two_and_three_ranks_measure_as_one(self):
        header, rows = series(self.one)
        one = summary(self.one)
        self.check_what_one_rank_measured(one)
        for ranks in self.RANK_COUNTS:
            folder = os.path.join(self.tmp.name, f"ranks{ranks}")
            run(ranks, folder, *self.SETTINGS, *self.MANY_RANK_SETTINGS, case=self.CASE, settings=[])
            other_header, other_rows = series(folder)
            self.assertEqual(other_header, header)
            self.assertEqual(len(other_rows), len(rows))
            worst = 0.0
            for k, name in enumerate(header):
                if name in self.ROUND_OFF_COLUMNS:
                    continue
                column = [r[k] for r in rows]
                scale = max([abs(v) for v in column if v == v] + [1e-300])
                for a, b in zip(column, (r[k] for r in other_rows)):
                    self.assertEqual(a != a, b != b, f"{folder}: {name}: NaN in one run only")
                    if a == a:
                        worst = max(worst, abs(a - b) / scale)
                        self.assertLess(abs(a - b) / scale, OBSERVER_TOLERANCE, f"{folder}: {name}: {a} against {b}")
            for name in self.ROUND_OFF_COLUMNS:
                k = header.index(name)
                print(f"{folder}: {name} at most {max(r[k] for r in other_rows):.3g} (one rank: {max(r[k] for r in rows):.3g})")
            print(f"{folder}: largest difference of series.csv from one rank, of each column's largest: {worst:.3g}")
            other = summary(folder)
            for name in self.OBSERVERS:
                mine, theirs = dict(numbers(one[name])), dict(numbers(other[name]))
                self.assertEqual(sorted(theirs), sorted(mine), name)
                for path, a in mine.items():
                    b = theirs[path]
                    if isinstance(a, int) and isinstance(b, int):
                        self.assertEqual(b, a, f"{name}{path}")  # counts: the same particles
                    else:
                        self.assertLessEqual(abs(a - b), OBSERVER_TOLERANCE * max(abs(a), abs(b)) + 1e-15,
                                             f"{folder}: {name}{path}: {a} against {b}")
            # The grid files: the particle fields summed over ranks at every cell.
            for grid in ("grid_0000.vti", "grid_0001.vti"):
                a = grainflow.read_vti(os.path.join(self.one, "grids", grid)).arrays
                b = grainflow.read_vti(os.path.join(folder, "grids", grid)).arrays
                self.assertEqual(sorted(b), sorted(a))
                for field in a:
                    scale = max(float(numpy.abs(a[field]).max()), 1e-300)
                    self.assertLess(float(numpy.abs(a[field] - b[field]).max()) / scale, OBSERVER_TOLERANCE,
                                    f"{folder}/grids/{grid}: {field}")



class AirOnManyRanks(ObserversOnManyRanks):
    """The coarse hopper in air (its air cells of 2.5 mm, 26 air steps in 5 ms) with its
    hopper observer: every rank deposits its own particles on the whole air grid, the cells'
    sums are added up over ranks, and every rank advances the same air."""
    CASE = os.path.join(SOURCE, "cases", "hopper_air_coarse.json")
    SETTINGS = FALLING_HOPPER
    OBSERVERS = ["hopper"]
    # What is left of the pressure equation after the solve and of the air's continuity: below
    # the solver's tolerance, and made of the round-off that the rank count changes (1e-5 to
    # 1e-4 of themselves apart).
    ROUND_OFF_COLUMNS = ("air_pressure_residual", "air_max_divergence_error_per_s")

    def check_what_one_rank_measured(self, one):
        self.assertGreater(one["air"]["steps"], 10)
        self.assertGreater(one["hopper"]["discharged_mass_kg"], 0)


class AirWithHypreOnManyRanks(AirOnManyRanks):
    """The same on 3 ranks with the pressure equation's cells divided among them (hypre's
    solver, plugins/air/projection/hypre_pressure_solver.hpp) against one rank's multigrid:
    both solve to the same tolerance, their iteration counts differ."""
    RANK_COUNTS = (3,)
    MANY_RANK_SETTINGS = ["--set", "air.parameters.pressure_solver=hypre"]
    ROUND_OFF_COLUMNS = AirOnManyRanks.ROUND_OFF_COLUMNS + ("air_pressure_iterations",)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
