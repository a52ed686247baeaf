#!/usr/bin/env python3
"""Every command that README.md, docs/*.md and `grainflow --help` show still works (issue 33,
item 7): the docs cannot go stale without this test failing.

    doc_commands.py SOURCE_DIR BUILD_BIN_DIR

The commands are the lines of fenced and indented code blocks that call grainflow,
grainflow-bench or a script under tools/ (a trailing backslash continues a line). What is
run, by the command's kind, so that the whole check takes seconds:

- `grainflow run CASE ...`: `grainflow check CASE` with the same --set (and --until as
  run.end_time_s); --out, --from and --overwrite need a run's outputs, and are left out.
- `grainflow study STUDY ...`: the same with --dry-run into a temporary folder (every
  variant's case is validated); --reuse-from needs another study's runs, and is left out.
- `grainflow check|plugins|schema|--help|--version ...`: as written.
- `grainflow-bench CASE ...`: one step, one repeat, no warm-up, one thread (without --from).
- `python3 tools/X.py ...` and `tools/X.sh`: the script exists, and every --option the
  command uses is in its --help (a Python script's help is run; a shell script's header).
- A synopsis (a line with [optional] parts or an ALL-CAPS placeholder such as CASE):
  every --option it names is in that command's --help.

Lines that configure or build (cmake, ctest) and the plugin guide's out-of-tree steps (its
blocks marked "<!-- external_plugin: NAME -->", which call the installed
$HOME/opt/grainflow/bin/grainflow) are the external_plugin test's, which runs them as written.
Exit 0 when every command passes, 1 with the list of failures.
"""
import pathlib
import re
import shlex
import subprocess
import sys
import tempfile

SOURCE = pathlib.Path(sys.argv[1]).resolve()
BIN = pathlib.Path(sys.argv[2]).resolve()
# A launcher's prefix (mpirun -np N) is checked as the command it starts, on one rank.
LAUNCHER = re.compile(r"^(mpirun|mpiexec|srun)\s+(-\S+\s+\S+\s+)*")
COMMAND = re.compile(r"^(PYTHONPATH=\S+\s+)?(/usr/bin/)?(python3\s+)?((build/bin/)?grainflow(-bench)?(\s|$)|tools/\S+)")
PLACEHOLDER = re.compile(r"^\[|(^|=)[A-Z][A-Z_]+$|\$|^<")


def commands_of(path):
    """(line number, command) of every command line in the file's code blocks."""
    found, in_fence, lines = [], False, path.read_text().split("\n")
    i = 0
    while i < len(lines):
        line, number = lines[i], i + 1
        i += 1
        if line.startswith("```"):
            in_fence = not in_fence
            continue
        if not in_fence and not line.startswith("    "):
            continue
        while line.rstrip().endswith("\\") and i < len(lines):
            line = line.rstrip()[:-1] + " " + lines[i].strip()
            i += 1
        text = line.strip()
        if text.startswith("#"):
            continue
        text = LAUNCHER.sub("", re.sub(r"\s+#.*$", "", text))
        if COMMAND.match(text):
            found.append((number, text))
    return found


def help_commands():
    """The examples of `grainflow --help`, each a --set applied to a shipped case by check."""
    out = subprocess.run([str(BIN / "grainflow"), "--help"], capture_output=True, text=True, check=True).stdout
    sets = re.findall(r"--set (\S+=\S+)", out)
    return [(0, "build/bin/grainflow check cases/column.json " + " ".join(f"--set {s}" for s in sets))]


def options_in_help(help_text, words):
    missing = [w.split("=")[0] for w in words if w.startswith("--") and w.split("=")[0] not in help_text]
    return f"options {missing} are not in its --help" if missing else None


def run(argv, cwd=SOURCE):
    result = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=300,
                            env={"PATH": "/usr/bin:/bin", "OMP_NUM_THREADS": "1", "PYTHONPATH": str(SOURCE / "python")})
    return None if result.returncode == 0 else f"exit {result.returncode}: {(result.stderr or result.stdout).strip()[-400:]}"


def without_options(words, dropped):
    """words with each option of `dropped` (and its value) left out."""
    kept, skip = [], False
    for w in words:
        if skip:
            skip = False
        elif w.split("=")[0] in dropped:
            skip = "=" not in w
        else:
            kept.append(w)
    return kept


def check_grainflow(words, scratch):
    program = str(BIN / ("grainflow-bench" if words[0].endswith("-bench") else "grainflow"))
    rest = words[1:]
    if any(PLACEHOLDER.search(w) for w in rest):  # a synopsis
        sub = [rest[0]] if rest and not rest[0].startswith("-") and program.endswith("grainflow") else []
        return options_in_help(subprocess.run([program, *sub, "--help"], capture_output=True, text=True).stdout, rest)
    if program.endswith("-bench"):
        return run([program, *without_options(rest, {"--from", "--steps", "--repeats", "--warmup", "--threads", "--csv"}),
                    "--steps", "1", "--repeats", "1", "--warmup", "0", "--threads", "1"])
    if rest and rest[0] == "run":
        until = [f"--set=run.end_time_s={rest[i + 1]}" for i, w in enumerate(rest) if w == "--until"]
        return run([program, "check", *without_options(rest[1:], {"--out", "--from", "--overwrite", "--until"}), *until])
    if rest and rest[0] == "study":
        return run([program, *without_options(rest, {"--out", "--reuse-from", "--jobs", "--threads"}), "--dry-run",
                    "--out", str(scratch / "study")])
    return run([program, *rest])


def check_script(words):
    script = next(w for w in words if w.startswith("tools/"))
    path = SOURCE / script
    if not path.is_file():
        return f"{script} does not exist"
    options = words[words.index(script) + 1:]
    if path.suffix == ".py":
        help_text = subprocess.run(["/usr/bin/python3", str(path), "--help"], capture_output=True, text=True, cwd=SOURCE,
                                   env={"PYTHONPATH": f"{SOURCE / 'python'}:{SOURCE / 'tools'}"}).stdout
    else:
        help_text = path.read_text()
    return options_in_help(help_text, options)


def main():
    sources = [SOURCE / "README.md", *sorted((SOURCE / "docs").glob("*.md"))]
    commands = [(p.relative_to(SOURCE), n, c) for p in sources for n, c in commands_of(p)]
    commands += [(pathlib.Path("grainflow --help"), n, c) for n, c in help_commands()]
    failures = []
    with tempfile.TemporaryDirectory() as scratch:
        for where, number, text in commands:
            words = shlex.split(re.sub(r"^PYTHONPATH=\S+\s+", "", text))
            words = [w for w in words if w not in ("/usr/bin/python3", "python3")]
            first = words[0].removeprefix("build/bin/")
            failure = check_grainflow([first, *words[1:]], pathlib.Path(scratch)) if first.startswith("grainflow") \
                else check_script(words)
            print(f"{'FAIL' if failure else 'ok  '} {where}:{number}: {text[:150]}")
            if failure:
                failures.append(f"{where}:{number}: {text}\n    {failure}")
    print(f"\n{len(commands)} commands, {len(failures)} failed")
    for f in failures:
        print(f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
