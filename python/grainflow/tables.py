"""The CSV series (series.csv, settle.csv) and JSON records (summary.json, run.json) of a run."""

import csv
import json

import numpy as np


def read_csv(path):
    """Columns of a grainflow CSV series, by header name: {name: array of float}.

    Names carry the unit (``t_s`` [s], ``kinetic_energy_J`` [J], ``max_speed_m_per_s``
    [m/s], ``flow_rate_kg_per_s`` [kg/s], ``wall_force_over_weight`` [1], ...); settle.csv's
    time is ``t_settle_s`` [s], counted from the start of settling. A run still being written
    may end in a row cut short: rows with fewer values than the header are left out.
    """
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path}: empty file (no header)")
    names = rows[0]
    body = [[float(v) for v in r] for r in rows[1:] if len(r) == len(names)]
    data = np.array(body, dtype=float).reshape(-1, len(names))
    return {name: data[:, k] for k, name in enumerate(names)}


def read_json(path):
    """A JSON file (summary.json, run.json) as a dict; its keys carry the units (``end_time_s``, ``mass_kg``)."""
    with open(path) as f:
        return json.load(f)
