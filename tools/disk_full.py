#!/usr/bin/env python3
"""Fills the disk under grainflow runs and checks what they leave (issue 18, class 9).

Each round runs the small case of tools/kill_and_resume.py into a tmpfs of a random size
smaller than the run's outputs, so that a write fails with ENOSPC ("No space left on
device") at a random file: a snapshot, a collection, a series row, a checkpoint. It checks
that the run stops with exit 3 and a message that names the file and the system's reason,
that no partial file is left, that every file left parses (kill_and_resume.check_files),
that the message names the last good checkpoint, and that a continuation from it on a
disk with room (or a rerun, where none was written) ends with outputs equal to the straight
run's byte for byte, wall times aside. First, an --out on a read-only mount must be refused
as bad input (exit 2) before anything is written.

    tools/disk_full.py build/bin/grainflow [--rounds 6] [--seed 1] [--keep DIR]

The tmpfs is mounted in a mount namespace of the run's own (unshare(1)): as root, or as
any user where unprivileged user namespaces are allowed. Exit 77 (ctest's "skipped") when
neither works here.
"""
import argparse
import json
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from kill_and_resume import CASE, check_files, compare, finish, report  # noqa: E402

SKIPPED = 77
PAGE = 4096

# Inside the namespace: mount the tmpfs, run, copy what the run left out to a disk with room.
IN_NAMESPACE = ('mount -t tmpfs -o size="$1" tmpfs "$2" || exit 200; '
                '"$3" run "$4" --out "$2/out"; code=$?; cp -a "$2/out" "$5" 2>/dev/null; exit $code')


def unshare_prefix():
    """The unshare(1) command that gives a mount namespace in which tmpfs can be mounted, or None."""
    for prefix in (["unshare", "--mount"], ["unshare", "--user", "--map-root-user", "--mount"]):
        probe = subprocess.run([*prefix, "sh", "-c", 'mount -t tmpfs -o size=64k tmpfs "$1"', "sh", tempfile.gettempdir()],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if probe.returncode == 0:
            return prefix
    return None


def tmpfs_bytes(folder):
    """What a folder's files take on a tmpfs: whole pages per file."""
    total = 0
    for root, _, files in os.walk(folder):
        total += sum(-(-os.path.getsize(os.path.join(root, f)) // PAGE) * PAGE for f in files)
    return total


def run_on_full_disk(prefix, grainflow, case, size_bytes, mount_point, left):
    """Runs the case into a tmpfs of size_bytes; the run's folder ends up in `left`."""
    os.makedirs(mount_point, exist_ok=True)
    done = subprocess.run([*prefix, "sh", "-c", IN_NAMESPACE, "sh", str(size_bytes), mount_point, grainflow, case, left],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return done.returncode, done.stdout  # the log's console sink and the error, together


def check_read_only_mount(prefix, grainflow, case, mount_point):
    """An --out on a read-only mount is bad input (exit 2, naming --out and the reason), found
    before anything is written; returns the problems."""
    os.makedirs(mount_point, exist_ok=True)
    script = 'mount -t tmpfs -o ro tmpfs "$1" || exit 200; "$2" run "$3" --out "$1/out"'
    done = subprocess.run([*prefix, "sh", "-c", script, "sh", mount_point, grainflow, case],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    problems = [] if done.returncode == 2 else [f"exit {done.returncode}, expected 2"]
    problems += [f"the message lacks \"{w}\"" for w in ("--out", "Read-only file system") if w not in done.stdout]
    return problems + ([f"message: {done.stdout.strip()[-600:]}"] if problems else [])


def check_failure(code, stderr, mount_point, left):
    """The problems with how a run on a full disk stopped; the checkpoint to continue from."""
    problems = []
    if code != 3:
        problems.append(f"exit {code}, expected 3")
    for words in ("cannot write", "No space left on device", "the run stopped at t ="):
        if words not in stderr:
            problems.append(f"the message lacks \"{words}\"")
    named = re.search(re.escape(mount_point) + r"/out/(\S+?)(\.partial)?[:;,]? ", stderr)
    if not named:
        problems.append("the message names no file of the run's folder")
    problems += [f"{p} left behind" for p in listing_of(left) if p.endswith(".partial")]
    problems += check_files(left)
    last = re.search(r"its last checkpoint is " + re.escape(mount_point) + r"/out/(\S+\.chk)", stderr)
    if last and not os.path.exists(os.path.join(left, last.group(1))):
        problems.append(f"the last good checkpoint {last.group(1)} is gone")
    return problems, (os.path.join(left, last.group(1)) if last else None)


def listing_of(folder):
    return [os.path.relpath(os.path.join(r, f), folder) for r, _, files in os.walk(folder) for f in files]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("grainflow")
    parser.add_argument("--rounds", type=int, default=6)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--keep", help="work here and keep the folders")
    args = parser.parse_args()
    prefix = unshare_prefix()
    if prefix is None:
        print("skipped: no mount namespace in which a tmpfs can be mounted (neither root nor user namespaces)")
        sys.exit(SKIPPED)
    grainflow = os.path.abspath(args.grainflow)
    chance = random.Random(args.seed)
    root = args.keep or tempfile.mkdtemp(prefix="grainflow-full-")
    os.makedirs(root, exist_ok=True)
    case = os.path.join(root, "case.json")
    json.dump(CASE, open(case, "w"), indent=2)
    reference = os.path.join(root, "straight")
    shutil.rmtree(reference, ignore_errors=True)
    if subprocess.run([grainflow, "run", case, "--out", reference], stdout=subprocess.DEVNULL).returncode != 0:
        sys.exit("the straight run failed")
    needed = tmpfs_bytes(reference)
    print(f"straight run: {needed // 1024} KB of outputs on a tmpfs")

    failures = report("an --out on a read-only mount", check_read_only_mount(prefix, grainflow, case,
                                                                            os.path.join(root, "read_only")))
    for k in range(args.rounds):
        size = chance.randrange(16, needed // PAGE) * PAGE
        left = os.path.join(root, f"round_{k:02d}")
        shutil.rmtree(left, ignore_errors=True)
        code, stderr = run_on_full_disk(prefix, grainflow, case, size, os.path.join(root, f"mnt_{k:02d}"), left)
        problems, checkpoint = check_failure(code, stderr, os.path.join(root, f"mnt_{k:02d}"), left)
        if not os.path.isdir(left):
            problems.append("the run left no folder")
        else:
            again = ["--from", checkpoint] if checkpoint else ["--overwrite"]
            if subprocess.run([grainflow, "run", case, "--out", left, *again], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL).returncode != 0:
                problems.append("the continuation failed")
            problems += [f"differs from the straight run: {d}" for d in compare(reference, left)]
        stopped = re.search(r"cannot write (\S+)", stderr)
        label = (f"round {k}: tmpfs of {size // 1024} KB, exit {code}, "
                 f"{'stopped at ' + os.path.basename(stopped.group(1).rstrip(':')) if stopped else 'no write failed'}, "
                 f"{'continued from ' + os.path.relpath(checkpoint, left) if checkpoint else 'run again'}")
        if problems:
            problems.append("message: " + stderr.strip()[-600:])
        failures += report(label, problems)
    finish(root, args.keep, args.rounds + 1, failures)

if __name__ == "__main__":
    main()
