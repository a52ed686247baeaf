#!/usr/bin/env python3
"""Kills grainflow runs at random moments and checks what they leave (issue 18, classes 6,
7 and 10): every file left under its final name parses, the run continues from what it
left (interrupted.chk after SIGINT or SIGTERM, else its last checkpoint, else afresh), and
the continued run's outputs equal the straight run's byte for byte, wall times aside.

    tools/kill_and_resume.py build/bin/grainflow [--rounds 12] [--seed 1] [--keep DIR]

The case is small (256 grains settling, then 10 ms), with one thread, so that a straight
run takes a few seconds and the runs are deterministic. Exit 0 when every round passes.
"""
import argparse
import json
import os
import random
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ElementTree

CASE = {
    "description": "kill_and_resume.py: 256 grains settle in a box, then 10 ms of the run proper",
    "geometry": {"domain": {"min_m": [0, 0, 0], "max_m": [0.04, 0.005, 0.04]},
                 "faces": {"y_min": "periodic", "y_max": "periodic", "z_max": "open"}},
    "bed": {"min_m": [0, 0, 0], "counts": [16, 2, 8], "spacing_m": 0.0025},
    "run": {"end_time_s": 0.01, "threads": 1,
            "settle": {"max_speed_m_per_s": 0.002, "hold_time_s": 0.002, "min_time_s": 0.004, "max_time_s": 0.01,
                       "on_timeout": "continue"}},
    "output": {"series_interval_s": 1e-4, "snapshot_interval_s": 0.001, "checkpoint_interval_s": 0.002},
}
SIGNALS = [signal.SIGKILL, signal.SIGTERM, signal.SIGINT]
WALL_TIME_KEYS = ("wall_time", "started_utc", "steps_per_s")  # summary and run.json keys that may differ


def without_wall_times(value):
    if isinstance(value, dict):
        return {k: without_wall_times(v) for k, v in value.items() if not any(w in k for w in WALL_TIME_KEYS)}
    if isinstance(value, list):
        return [without_wall_times(v) for v in value]
    return value


def check_vtk_xml(path):
    """A VTU/VTI/PVD file parses: its XML (before the raw appended data) and, for appended
    data, every block's length fits the file."""
    data = open(path, "rb").read()
    at = data.find(b"<AppendedData")
    if at < 0:
        ElementTree.fromstring(data)
        return
    start = data.index(b"_", at) + 1
    ElementTree.fromstring(data[:at] + b"</VTKFile>")  # the XML before the raw data
    end = data.rindex(b"</AppendedData>")
    offset = start
    while data[offset:end].strip():  # blocks up to the whitespace before </AppendedData>
        (length,) = struct.unpack_from("<Q", data, offset)
        offset += 8 + length
    if offset > end:
        raise ValueError(f"{path}: appended data shorter than its blocks")


def check_files(folder):
    """Every file under its final name parses; returns the problems found."""
    problems = []
    for root, _, files in os.walk(folder):
        for name in files:
            path = os.path.join(root, name)
            try:
                if name.endswith(".json"):
                    json.load(open(path))
                elif name.endswith((".vtu", ".vti", ".pvd")):
                    check_vtk_xml(path)
                elif name.endswith(".csv"):
                    lines = open(path).read().split("\n")
                    if lines[-1] != "":
                        raise ValueError("a last row without its end of line")
                    widths = {len(line.split(",")) for line in lines[:-1]}
                    if len(widths) != 1:
                        raise ValueError(f"rows of {sorted(widths)} columns")
                elif name.endswith(".chk") and open(path, "rb").read(23) != b"GRAINFLOW-CHECKPOINT 1\n":
                    raise ValueError("no checkpoint signature")
            except Exception as e:  # noqa: BLE001 - every failure is a finding
                problems.append(f"{os.path.relpath(path, folder)}: {e}")
    return problems


def compare(reference, continued):
    """The outputs of the continued run that differ from the straight run's."""
    differing = []
    for root, _, files in os.walk(reference):
        for name in files:
            if name == "grainflow.log" or name.endswith(".partial"):
                continue
            a = os.path.join(root, name)
            b = os.path.join(continued, os.path.relpath(a, reference))
            if not os.path.exists(b):
                differing.append(f"{os.path.relpath(a, reference)} missing")
            elif name.endswith(".json"):
                if name == "run.json":
                    continue  # records the command line and --from
                if without_wall_times(json.load(open(a))) != without_wall_times(json.load(open(b))):
                    differing.append(os.path.relpath(a, reference))
            elif open(a, "rb").read() != open(b, "rb").read():
                differing.append(os.path.relpath(a, reference))
    return differing


def report(label, problems):
    """Prints a round's outcome; returns whether it failed."""
    if problems:
        print(f"FAIL {label}\n  " + "\n  ".join(problems[:12]))
    else:
        print(f"ok   {label}")
    return bool(problems)


def finish(root, keep, rounds, failures):
    """Removes the work folder unless kept, prints the count and exits (1 if any round failed)."""
    if not keep:
        shutil.rmtree(root, ignore_errors=True)
    print(f"{rounds - failures} of {rounds} checks passed")
    sys.exit(1 if failures else 0)


def run(grainflow, case, folder, extra=()):
    return subprocess.Popen([grainflow, "run", case, "--out", folder, *extra], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("grainflow")
    parser.add_argument("--rounds", type=int, default=12)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--keep", help="work here and keep the folders")
    args = parser.parse_args()
    chance = random.Random(args.seed)
    root = args.keep or tempfile.mkdtemp(prefix="grainflow-kill-")
    os.makedirs(root, exist_ok=True)
    case = os.path.join(root, "case.json")
    json.dump(CASE, open(case, "w"), indent=2)

    reference = os.path.join(root, "straight")
    shutil.rmtree(reference, ignore_errors=True)
    started = time.monotonic()
    if run(args.grainflow, case, reference).wait() != 0:
        sys.exit("the straight run failed")
    straight_s = time.monotonic() - started
    print(f"straight run: {straight_s:.2f} s")

    failures = 0
    for k in range(args.rounds):
        folder = os.path.join(root, f"round_{k:02d}")
        shutil.rmtree(folder, ignore_errors=True)
        sig = chance.choice(SIGNALS)
        delay = chance.uniform(0.05, 0.95) * straight_s
        process = run(args.grainflow, case, folder)
        time.sleep(delay)
        process.send_signal(sig)
        code = process.wait()
        problems = check_files(folder) if os.path.isdir(folder) else []
        # Continue from what the killed run left.
        candidates = [os.path.join(folder, "interrupted.chk")]
        checkpoints = os.path.join(folder, "checkpoints")
        if os.path.isdir(checkpoints):
            candidates += sorted((os.path.join(checkpoints, f) for f in os.listdir(checkpoints) if f.endswith(".chk")),
                                 reverse=True)
        candidates.append(os.path.join(folder, "settled.chk"))
        start = next((c for c in candidates if os.path.exists(c)), None)
        if code == 0:
            how = "finished before the signal"
        elif start:
            how = f"continued from {os.path.relpath(start, folder)}"
            if run(args.grainflow, case, folder, ["--from", start]).wait() != 0:
                problems.append("the continuation failed")
        else:
            how = "run again (no checkpoint left)"
            if run(args.grainflow, case, folder, ["--overwrite"]).wait() != 0:
                problems.append("the rerun failed")
        problems += [f"differs from the straight run: {d}" for d in compare(reference, folder)]
        label = f"round {k}: {signal.Signals(sig).name} after {delay:.2f} s (exit {code}), {how}"
        failures += report(label, problems)
    finish(root, args.keep, args.rounds, failures)


if __name__ == "__main__":
    main()
