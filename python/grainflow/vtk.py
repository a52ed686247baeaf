"""VTK files written by grainflow: VTU particle snapshots (PVTU over one VTU a rank for a
run on many ranks), VTI grids and PVD collections.

Both VTU (core/src/output.cpp, write_particles_vtu) and VTI (core/src/sampler.cpp,
write_grid_vti) files hold an XML header followed by raw appended data: every array is a
UInt64 byte count and then its values, little-endian. Array names carry their unit as a
suffix (``position_m``, ``velocity_m_per_s``, ``stress_Pa``, ``packing_fraction`` is
dimensionless); a symmetric tensor of 6 components is ordered xx yy zz xy yz zx.
"""

import os
import xml.etree.ElementTree as ET
from typing import NamedTuple

import numpy as np

_TYPES = {"Float64": np.float64, "Float32": np.float32, "Int64": np.int64, "Int32": np.int32, "UInt8": np.uint8}


def _split(path):
    """The parsed XML header (the <AppendedData> element left out) and the appended bytes."""
    with open(path, "rb") as f:
        raw = bytearray(f.read())  # writable, so that the arrays viewing it are too
    marker = raw.find(b"<AppendedData")
    if marker < 0:
        raise ValueError(f"{path}: no <AppendedData> section (not a file written by grainflow)")
    start = raw.index(b"_", marker) + 1  # the data begin after the underscore
    root = ET.fromstring(raw[:marker].decode() + "</VTKFile>")
    if root.get("header_type", "UInt32") != "UInt64" or root.get("byte_order") != "LittleEndian":
        raise ValueError(f"{path}: expected little-endian data with UInt64 headers")
    return root, memoryview(raw)[start:]


def _array(data, element, path):
    """The values of one appended DataArray as a flat array (a view of the file's bytes)."""
    dtype = np.dtype(_TYPES[element.get("type")])
    offset = int(element.get("offset"))
    if offset + 8 > len(data):
        raise ValueError(f"{path}: array {element.get('Name')} lies beyond the end of the file (truncated?)")
    nbytes = int(np.frombuffer(data, np.uint64, 1, offset)[0])
    if offset + 8 + nbytes > len(data):
        raise ValueError(f"{path}: array {element.get('Name')} is cut short (truncated file?)")
    return np.frombuffer(data, dtype, nbytes // dtype.itemsize, offset + 8)


def _components(element):
    return int(element.get("NumberOfComponents", "1"))


def read_vtu(path):
    """Particle arrays of a VTU snapshot, by name: {name: array}.

    A scalar field has shape (n,), a field of c components (n, c), one row per particle.
    ``position_m`` (the points) is (n, 3) [m]; ``stress_Pa`` is (n, 6) [Pa], xx yy zz xy yz
    zx; ``velocity_m_per_s`` (n, 3) [m/s]; ``packing_fraction`` (n,) [1]; ``speed_m_per_s``
    (n,) [m/s]. The cells (one vertex per particle) are not returned.
    """
    root, data = _split(path)
    piece = root.find("UnstructuredGrid/Piece")
    n = int(piece.get("NumberOfPoints"))
    out = {}
    for section in ("PointData", "Points"):
        for element in piece.find(section).findall("DataArray"):
            values = _array(data, element, path)
            comps = _components(element)
            if values.size != n * comps:
                raise ValueError(f"{path}: array {element.get('Name')} holds {values.size} values, "
                                 f"expected {n} x {comps}")
            out[element.get("Name")] = values.reshape(n, comps) if comps > 1 else values
    return out


class Grid(NamedTuple):
    """A VTI grid: cell arrays, origin [m], spacing [m] and cell counts (nx, ny, nz).

    ``arrays[name]`` has shape (nz, ny, nx) for a scalar, (nz, ny, nx, c) for c components;
    ``tau_zz_Pa`` [Pa], ``packing_fraction`` [1], ``velocity_m_per_s`` [m/s], ``stress_Pa``
    [Pa] (xx yy zz xy yz zx), and in air the air's fields. It unpacks as the tuple
    (arrays, origin, spacing, cells).
    """

    arrays: dict
    origin: tuple
    spacing: tuple
    cells: tuple

    def centres(self, axis):
        """Cell-centre coordinates [m] along axis 0 (x), 1 (y) or 2 (z)."""
        return self.origin[axis] + self.spacing[axis] * (np.arange(self.cells[axis]) + 0.5)


def read_vti(path):
    """Cell data of a VTI grid written by grainflow, as a :class:`Grid`."""
    root, data = _split(path)
    image = root.find("ImageData")
    extent = [int(v) for v in image.get("WholeExtent").split()]
    cells = (extent[1] - extent[0], extent[3] - extent[2], extent[5] - extent[4])
    origin = tuple(float(v) for v in image.get("Origin").split())
    spacing = tuple(float(v) for v in image.get("Spacing").split())
    arrays = {}
    for element in image.find("Piece/CellData").findall("DataArray"):
        comps = _components(element)
        shape = (cells[2], cells[1], cells[0]) + ((comps,) if comps > 1 else ())
        values = _array(data, element, path)
        if values.size != int(np.prod(shape)):
            raise ValueError(f"{path}: array {element.get('Name')} holds {values.size} values, expected {shape}")
        arrays[element.get("Name")] = values.reshape(shape)
    return Grid(arrays, origin, spacing, cells)


def read_pvd(path):
    """Times [s] and absolute file paths of a ParaView collection (particles.pvd, grids.pvd, settle.pvd).

    Returns (times, files), two lists in the order of the collection. Times of settle.pvd
    count from the start of settling, the others from t = 0 (the end of settling).
    """
    root = ET.parse(path).getroot()
    base = os.path.dirname(os.path.abspath(path))
    entries = [(float(d.get("timestep")), os.path.join(base, d.get("file"))) for d in root.iter("DataSet")]
    return [t for t, _ in entries], [f for _, f in entries]


def grid_at(grid_pvd, t_s, tolerance_s=0.02):
    """The grid of a collection (grids.pvd) nearest to time t_s, as (time [s],) + read_vti's
    Grid, or None where the collection holds none within tolerance_s."""
    times, files = read_pvd(grid_pvd)
    if not files:
        return None
    k = int(np.argmin([abs(s - t_s) for s in times]))
    return (times[k],) + tuple(read_vti(files[k])) if abs(times[k] - t_s) < tolerance_s else None


def read_pvtu(path):
    """A snapshot of a run on many ranks: the PVTU's pieces (one VTU per rank, in rank
    order) read with :func:`read_vtu` and joined, as {name: array} with the particles of
    rank 0 first. A run on one rank writes the same arrays as one VTU."""
    root = ET.parse(path).getroot()
    base = os.path.dirname(os.path.abspath(path))
    pieces = [read_vtu(os.path.join(base, p.get("Source"))) for p in root.iter("Piece")]
    if not pieces:
        raise ValueError(f"{path}: a parallel file without pieces")
    names = set(pieces[0])
    for k, piece in enumerate(pieces[1:], 1):
        if set(piece) != names:
            raise ValueError(f"{path}: piece {k} holds other arrays than piece 0")
    return {name: np.concatenate([piece[name] for piece in pieces]) for name in pieces[0]}


def read_vtk(path):
    """A VTU (:func:`read_vtu`), PVTU (:func:`read_pvtu`) or VTI (:func:`read_vti`) file,
    chosen by its extension."""
    readers = {".vtu": read_vtu, ".pvtu": read_pvtu, ".vti": read_vti}
    ext = os.path.splitext(path)[1].lower()
    if ext not in readers:
        raise ValueError(f"{path}: expected a .vtu, .pvtu or .vti file")
    return readers[ext](path)


def iter_series(path, reader=read_vtk):
    """(time [s], data) for each file of a PVD collection, read one at a time with ``reader``."""
    times, files = read_pvd(path)
    for t, f in zip(times, files):
        yield t, reader(f)
