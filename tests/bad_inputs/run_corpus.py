#!/usr/bin/env python3
"""Runs grainflow on every entry of corpus.json, a corpus of bad inputs, and checks that
each is refused as the entry says: its exit code, the words its message must contain, a
message of bounded length, and no output written.

    run_corpus.py GRAINFLOW [--test-plugins DIR] [--keep DIR] [--only WORD]

Each entry builds its inputs from the corpus's base case ("patch": JSON pointers set,
"remove": pointers dropped, "replace": text replaced in the case's JSON text), from a
generator ("generate": a function of GENERATORS below, for inputs too large to write
out), or from a checkpoint of the base case's run with its header changed
("checkpoint"); "folders" makes folders beside the case with the modes given; "before" is
a command run first (it must succeed; the entry's command must then leave its outputs as
they were); "file_size_limit_bytes" runs the command under that limit on every file it
writes (RLIMIT_FSIZE: a full disk, for one file at a time); "memory_limit_bytes" under that
limit on its address space (RLIMIT_AS: a refusal that must come before the particles are
allocated); "stderr_words" are words that must be on stderr itself (the message, not only
the log on stdout). "{case}", "{dir}" and "{checkpoint}" in its command are replaced by the
case file, the entry's folder and the checkpoint; "{test_plugins}" anywhere in an entry by
the folder of the test suite's deliberately bad plugins (--test-plugins, the build's
tests/stale_plugins), for the refusals of plugins.
"""
import argparse
import json
import os
import resource
import shutil
import signal
import struct
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
MAX_MESSAGE_CHARS = 4000  # a refusal's message, however large the input (issue 18, class 1)
MAGIC = b"GRAINFLOW-CHECKPOINT 1\n"


def fnv1a(data):
    h = 1469598103934665603
    for b in data:
        h = ((h ^ b) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return h


def set_pointer(doc, pointer, value):
    parts = [p.replace("~1", "/").replace("~0", "~") for p in pointer.split("/")[1:]]
    for p in parts[:-1]:
        doc = doc[int(p)] if isinstance(doc, list) else doc.setdefault(p, {})
    if isinstance(doc, list):
        doc[int(parts[-1])] = value
    else:
        doc[parts[-1]] = value


def remove_pointer(doc, pointer):
    parts = pointer.split("/")[1:]
    for p in parts[:-1]:
        doc = doc[int(p)] if isinstance(doc, list) else doc[p]
    del doc[parts[-1]]


def nested(text_inside, depth):
    return "[" * depth + text_inside + "]" * depth


GENERATORS = {
    # "[" x depth then "]" x depth: the whole file
    "nested_arrays": lambda case, e: nested("", e["depth"]),
    # the same as the value of "description"
    "nested_description": lambda case, e: json.dumps(case)[:-1] + ', "description": ' + nested("", e["depth"]) + "}",
    # a file of nothing but spaces
    "spaces": lambda case, e: " " * e["bytes"],
    # an unterminated string of that many characters
    "open_string": lambda case, e: '{"description": "' + "x" * e["bytes"],
    # the case after a prefix ("\udcff" is the byte 0xff, as in commands)
    "prefixed": lambda case, e: e["prefix"] + json.dumps(case),
}


def write_checkpoint(source, target, entry):
    """The base run's final.chk with its header changed as the entry says, its checksum
    recomputed (so that only the change is refused)."""
    data = open(source, "rb").read()
    (length,) = struct.unpack_from("<Q", data, len(MAGIC))
    start = len(MAGIC) + 8
    header = json.loads(data[start:start + length])
    body = data[start + length:-8]
    change = entry["checkpoint"]
    for key, value in change.get("header_patch", {}).items():
        header[key] = value
    for key in change.get("header_remove", []):
        del header[key]
    text = change.get("header_text", json.dumps(header)).encode()
    if "nan_at_value" in change:  # one double of the field data made NaN
        at = 8 * change["nan_at_value"]
        body = body[:at] + struct.pack("<d", float("nan")) + body[at + 8:]
    out = MAGIC + struct.pack("<Q", len(text)) + text + body
    open(target, "wb").write(out + struct.pack("<Q", fnv1a(out)))


def listing(folder):
    """Every file under `folder` with its size and modification time."""
    found = {}
    for root, _, files in os.walk(folder):
        for name in files:
            path = os.path.join(root, name)
            info = os.stat(path)
            found[os.path.relpath(path, folder)] = (info.st_size, info.st_mtime_ns)
    return found


def resource_limits(entry):
    """A preexec_fn for the entry's limits, or None: file_size_limit_bytes (writes beyond it
    fail with EFBIG, SIGXFSZ ignored) and memory_limit_bytes (allocations beyond it fail)."""
    file_size, memory = entry.get("file_size_limit_bytes"), entry.get("memory_limit_bytes")
    if file_size is None and memory is None:
        return None
    def apply():
        if file_size is not None:
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (file_size, file_size))
        if memory is not None:
            resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
    return apply


def build_case(base, entry, folder):
    case = json.loads(json.dumps(base))
    case["output"] = {"directory": os.path.join(folder, "out")}
    for pointer, value in entry.get("patch", {}).items():
        set_pointer(case, pointer, value)
    for pointer in entry.get("remove", []):
        remove_pointer(case, pointer)
    if "generate" in entry:
        text = GENERATORS[entry["generate"]](case, entry)
    else:
        text = json.dumps(case, indent=2)
        for old, new in entry.get("replace", []):
            if old not in text:
                raise ValueError(f"replace: {old!r} is not in the case's text")
            text = text.replace(old, new)
    path = os.path.join(folder, "case.json")
    with open(path, "wb") as f:
        f.write(text.encode("utf-8", "surrogateescape"))
    return path


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("grainflow")
    parser.add_argument("--keep", help="build the entries' folders here and keep them")
    parser.add_argument("--only", help="run only the entries whose text contains this")
    parser.add_argument("--test-plugins", help="the folder of the test suite's bad plugins (build/tests/stale_plugins)")
    args = parser.parse_args()
    corpus = json.load(open(os.path.join(HERE, "corpus.json")))
    text = json.dumps(corpus["entries"])
    if "{test_plugins}" in text and not args.test_plugins:
        sys.exit("entries name {test_plugins}: give --test-plugins")
    plugins = os.path.abspath(args.test_plugins) if args.test_plugins else ""
    corpus["entries"] = json.loads(text.replace("{test_plugins}", plugins))
    root = args.keep or tempfile.mkdtemp(prefix="grainflow-bad-inputs-")
    os.makedirs(root, exist_ok=True)
    env = dict(os.environ, OMP_NUM_THREADS="1")

    # The base case's own run: the control (it must succeed) and the checkpoint to mutate.
    base_dir = os.path.join(root, "base")
    os.makedirs(base_dir, exist_ok=True)
    base_case = build_case(corpus["base_case"], {}, base_dir)
    control = subprocess.run([args.grainflow, "run", base_case], capture_output=True, text=True, env=env)
    if control.returncode != 0:
        sys.exit(f"the base case fails (exit {control.returncode}):\n{control.stderr[-2000:]}")
    checkpoint = os.path.join(base_dir, "out", "final.chk")

    failures = 0
    entries = [e for e in corpus["entries"] if not args.only or args.only in json.dumps(e)]
    for number, entry in enumerate(entries):
        folder = os.path.join(root, f"{number:03d}")
        shutil.rmtree(folder, ignore_errors=True)
        os.makedirs(folder)
        case = build_case(corpus["base_case"], entry, folder)
        for name, mode in entry.get("folders", {}).items():  # folders beside the case, with their modes
            os.makedirs(os.path.join(folder, name))
            os.chmod(os.path.join(folder, name), int(mode, 8))
        if "checkpoint" in entry:
            write_checkpoint(checkpoint, os.path.join(folder, "bad.chk"), entry)
        fill = {"case": case, "dir": folder, "checkpoint": os.path.join(folder, "bad.chk")}
        # "\udcff" in the corpus is the byte 0xff on the command line (Python's surrogateescape)
        def filled(arguments):
            command = []
            for argument in arguments:
                for name, value in fill.items():
                    argument = argument.replace("{" + name + "}", value)
                command.append(os.fsencode(argument))
            return command

        out = os.path.join(folder, "out")
        before = None
        if "before" in entry:
            first = subprocess.run([args.grainflow] + filled(entry["before"]), capture_output=True, env=env, timeout=120)
            if first.returncode != 0:
                sys.exit(f"{entry['what']}: the command before fails (exit {first.returncode})")
            before = listing(out)
        result = subprocess.run([args.grainflow] + filled(entry["command"]), capture_output=True, env=env, timeout=120,
                                preexec_fn=resource_limits(entry))
        message = (result.stderr + result.stdout).decode("utf-8", "replace")
        problems = []
        if result.returncode != entry["exit"]:
            problems.append(f"exit {result.returncode}, expected {entry['exit']}")
        for word in entry["words"]:
            if word not in message:
                problems.append(f"the message lacks {word!r}")
        for word in entry.get("stderr_words", []):
            if word not in result.stderr.decode("utf-8", "replace"):
                problems.append(f"stderr lacks {word!r}")
        if len(message) > MAX_MESSAGE_CHARS:
            problems.append(f"a message of {len(message)} characters")
        if "internal error" in message:
            problems.append("an internal error")
        if before is not None:
            if listing(out) != before:
                problems.append("it changed the earlier run's outputs")
        elif not entry.get("writes", False) and os.path.exists(out):
            problems.append("it wrote its output folder")
        partial = [f for f in listing(out) if f.endswith(".partial")] if os.path.isdir(out) else []
        if partial:
            problems.append(f"it left partial files: {partial}")
        label = f"[class {entry['class']}] {entry['what']}"
        if problems:
            failures += 1
            print(f"FAIL {label}: {'; '.join(problems)}\n     message: {message[:600]!r}")
        else:
            print(f"ok   {label}")
        if not args.keep:
            shutil.rmtree(folder, ignore_errors=True)
    if not args.keep:
        shutil.rmtree(root, ignore_errors=True)
    print(f"{len(entries) - failures} of {len(entries)} bad inputs refused as expected")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
