"""Read grainflow outputs from Python (numpy only).

    import grainflow_io as gio
    p = gio.read_vtu("output/column/snapshots/particles_000003.vtu")
    p["position_m"]          # (n, 3) array
    p["stress_Pa"]           # (n, 6): xx yy zz xy yz zx
    s = gio.read_csv("output/column/series.csv")   # dict of column name -> array
    times, files = gio.read_pvd("output/column/particles.pvd")
"""

import csv
import os
import re
import xml.etree.ElementTree as ET

import numpy as np

_TYPES = {"Float64": np.float64, "Float32": np.float32, "Int64": np.int64, "UInt8": np.uint8, "Int32": np.int32}


def read_vtu(path):
    """Point data and points of a VTU file written by grainflow (raw appended data)."""
    with open(path, "rb") as f:
        raw = f.read()
    start = raw.index(b"<AppendedData")
    start = raw.index(b"_", start) + 1
    header = raw[: raw.index(b"<AppendedData")].decode() + "</VTKFile>"
    header = header.replace("<AppendedData", "")
    root = ET.fromstring(re.sub(r"<AppendedData[^>]*>", "", header))
    piece = root.find(".//Piece")
    n = int(piece.get("NumberOfPoints"))
    out = {}
    for section in ("PointData", "Points"):
        for arr in piece.find(section).findall("DataArray"):
            offset = int(arr.get("offset"))
            dtype = _TYPES[arr.get("type")]
            count = int(np.frombuffer(raw, np.uint64, 1, start + offset)[0]) // np.dtype(dtype).itemsize
            values = np.frombuffer(raw, dtype, count, start + offset + 8)
            comps = int(arr.get("NumberOfComponents", "1"))
            out[arr.get("Name")] = values.reshape(n, comps) if comps > 1 else values.copy()
    return out


def read_csv(path):
    """Columns of a grainflow CSV series, by header name (names carry the unit)."""
    with open(path) as f:
        rows = list(csv.reader(f))
    names = rows[0]
    data = np.array([[float(v) for v in r] for r in rows[1:] if r], dtype=float).reshape(-1, len(names))
    return {name: data[:, k] for k, name in enumerate(names)}


def read_pvd(path):
    """Times and absolute file paths of a ParaView collection."""
    root = ET.parse(path).getroot()
    base = os.path.dirname(os.path.abspath(path))
    entries = [(float(d.get("timestep")), os.path.join(base, d.get("file"))) for d in root.iter("DataSet")]
    return [t for t, _ in entries], [f for _, f in entries]


def read_vti(path):
    """Cell data of a VTI grid written by grainflow: (arrays, origin, spacing, cells).

    arrays[name] has shape (nz, ny, nx) or (nz, ny, nx, components).
    """
    with open(path, "rb") as f:
        raw = f.read()
    start = raw.index(b"_", raw.index(b"<AppendedData")) + 1
    header = raw[: raw.index(b"<AppendedData")].decode() + "</VTKFile>"
    root = ET.fromstring(header)
    image = root.find("ImageData")
    extent = [int(v) for v in image.get("WholeExtent").split()]
    cells = (extent[1] - extent[0], extent[3] - extent[2], extent[5] - extent[4])
    origin = tuple(float(v) for v in image.get("Origin").split())
    spacing = tuple(float(v) for v in image.get("Spacing").split())
    arrays = {}
    for arr in image.find(".//CellData").findall("DataArray"):
        offset = int(arr.get("offset"))
        count = int(np.frombuffer(raw, np.uint64, 1, start + offset)[0]) // 8
        values = np.frombuffer(raw, np.float64, count, start + offset + 8)
        comps = int(arr.get("NumberOfComponents", "1"))
        shape = (cells[2], cells[1], cells[0]) + ((comps,) if comps > 1 else ())
        arrays[arr.get("Name")] = values.reshape(shape)
    return arrays, origin, spacing, cells
