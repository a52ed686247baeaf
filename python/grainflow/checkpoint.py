"""Checkpoints (settled.chk, final.chk, interrupted.chk, checkpoints/t_<time>.chk).

Layout (core/src/io/checkpoint.hpp, little-endian): the line ``GRAINFLOW-CHECKPOINT 1\\n``, a
uint64 header length, the JSON header (versions, clock, removed walls, plugins, particle
count, the list of fields), then for every field and each of its components the n particle
values as doubles, the air's state (``air_state_values`` doubles) and a uint64 FNV-1a
checksum of everything before it (see GRAINFLOW_FNV_BASIS). A checkpoint of a run on many
ranks holds no particles and lists its pieces (header ``pieces``), one such file a rank.
"""

import json
import os
from typing import NamedTuple

import numpy as np

MAGIC = b"GRAINFLOW-CHECKPOINT 1\n"

# core/src/checkpoint.cpp starts the hash from 1469598103934665603, the published FNV-1a 64
# offset basis (14695981039346656037) with its last digit dropped; checkpoints carry that hash.
GRAINFLOW_FNV_BASIS = 1469598103934665603
FNV_BASIS = 14695981039346656037
_FNV_PRIME = 1099511628211
_MASK = (1 << 64) - 1


class CheckpointError(ValueError):
    """A file that is not a grainflow checkpoint, is truncated or fails its checksum."""


def fnv1a64(data, basis=GRAINFLOW_FNV_BASIS):
    """The 64-bit FNV-1a hash of ``data`` (bytes) from ``basis``: by default as core/src/checkpoint.cpp
    computes it, with ``basis=FNV_BASIS`` the published FNV-1a 64."""
    h = basis
    for byte in data:
        h = ((h ^ byte) * _FNV_PRIME) & _MASK
    return h


class Checkpoint(NamedTuple):
    """A checkpoint read into numpy arrays.

    header: the JSON header as a dict (``time_s`` [s], ``steps``, ``particles``,
        ``particle_mass_kg`` [kg], ``dimensions``, ``removed_walls``, ``plugins``, ``fields``, ...).
    fields: {name: array}, shape (n,) for a scalar, (n, c) for c components; the names carry
        the unit (``position_m`` [m], ``velocity_m_per_s`` [m/s], ``stress_Pa`` [Pa], xx yy zz xy yz zx).
    air_state: the air's state and coupling as saved by the air plugin (1-D array of float,
        empty in a vacuum); its layout is the plugin's own.
    """

    header: dict
    fields: dict
    air_state: np.ndarray

    @property
    def time_s(self):
        """Simulated time of the checkpoint [s] (t = 0 is the end of settling)."""
        return self.header["time_s"]

    @property
    def particles(self):
        """Number of particles."""
        return self.header["particles"]


def read_checkpoint(path, verify=True):
    """Reads a checkpoint file; raises :class:`CheckpointError` if it is damaged.

    With ``verify`` (the default) the FNV-1a checksum is checked first, as grainflow does
    before it continues a run (pure Python: about 0.4 s per MB of file); the lengths the
    header gives are checked against the file either way. A checkpoint of a run on many
    ranks lists its pieces (header ``pieces``: one checkpoint a rank beside it); their
    particles are joined in rank order, and the header's ``particles`` becomes their sum.
    """
    checkpoint = _read_one(path, verify)
    pieces = checkpoint.header.get("pieces")
    if not pieces:
        return checkpoint
    folder = os.path.dirname(path)
    parts = []
    for piece in pieces:
        part = _read_one(os.path.join(folder, piece["file"]), verify)
        with open(os.path.join(folder, piece["file"]), "rb") as f:
            f.seek(-8, os.SEEK_END)
            if int.from_bytes(f.read(8), "little") != int(piece["checksum"]):
                raise CheckpointError(f"{path}: expected a grainflow checkpoint, found its piece {piece['file']} "
                                      "with another checksum than it lists (a piece of another checkpoint)")
        parts.append(part.fields)
    fields = {name: np.concatenate([p[name] for p in parts]) for name in checkpoint.fields}
    header = dict(checkpoint.header, particles=sum(int(p["particles"]) for p in pieces))
    return Checkpoint(header, fields, checkpoint.air_state)


def _read_one(path, verify):
    """One checkpoint file as it is (of a checkpoint in pieces, the file or one piece)."""
    with open(path, "rb") as f:
        raw = f.read()

    def fail(what):
        raise CheckpointError(f"{path}: expected a grainflow checkpoint, found {what}")

    if len(raw) < len(MAGIC) + 16 or not raw.startswith(MAGIC):
        fail("a file without the checkpoint signature")
    body, stored = raw[:-8], int.from_bytes(raw[-8:], "little")
    if verify and fnv1a64(body) != stored:
        fail("a checksum mismatch (the file is damaged or truncated)")
    at = len(MAGIC) + 8
    length = int.from_bytes(raw[len(MAGIC):at], "little")
    if at + length > len(body):
        fail("a header longer than the file")
    try:
        header = json.loads(raw[at:at + length].decode())
    except (UnicodeDecodeError, ValueError) as e:
        fail(f"a header that is not JSON ({e})")
    at += length
    n = int(header["particles"])
    fields = {}
    for spec in header["fields"]:
        comps = int(spec["components"])
        nbytes = 8 * comps * n
        if at + nbytes > len(body):
            fail(f"field data shorter than its header says (field {spec['name']})")
        values = np.frombuffer(raw, "<f8", comps * n, at).reshape(comps, n)  # component-major
        fields[spec["name"]] = np.ascontiguousarray(values.T) if comps > 1 else values[0].copy()
        at += nbytes
    air_values = int(header.get("air_state_values", 0))
    if at + 8 * air_values != len(body):
        fail("data of another length than its header says")
    air_state = np.frombuffer(raw, "<f8", air_values, at).copy()
    return Checkpoint(header, fields, air_state)
