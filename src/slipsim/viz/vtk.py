"""ParaView export: ``export_vtk(run, out=None, progress=None) -> Path`` of ``slider.pvd``.

Writes into ``out`` (default ``RUN/vtk/``):

- ``slider_NNNNNN.vtu`` — one VTK XML unstructured grid per snapshot (NNNNNN = step): the
  slider particles as vertex cells with point data ``velocity`` (m/s), ``speed`` (m/s),
  ``force`` (N), ``contacts`` (junctions), ``displacement`` (m, since the first snapshot)
  and ``class`` (codes of :data:`slipsim.viz.names.CLASSES`); ``force`` and ``contacts`` only
  where the run recorded them;
- ``base.vtu`` — the base particles, once;
- ``slider.pvd`` — the collection of the slider files with their simulation times, so
  ParaView opens the run as a time series.

Files are written by meshio (binary, zlib-compressed), each to a temporary name first and
then renamed, so an interrupted export leaves complete files only.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from slipsim.io.files import replacing, write_text
from slipsim.viz.data import particle_class, particle_field, require_frames

PVD = "slider.pvd"
BASE = "base.vtu"


def _write_vtu(path: Path, points: np.ndarray, point_data: dict) -> None:
    import meshio

    n = len(points)
    mesh = meshio.Mesh(points, [("vertex", np.arange(n).reshape(-1, 1))], point_data=point_data)
    with replacing(path) as tmp:
        meshio.write(tmp, mesh, file_format="vtu", binary=True, compression="zlib")


def slider_point_data(snaps, index: int, classes: np.ndarray, speed: np.ndarray) -> dict:
    """The point arrays of snapshot ``index``; ``classes`` (particle) and ``speed`` (time,
    particle) are computed once for all snapshots."""
    pos = snaps.position.values
    data = {
        "velocity": snaps.velocity.values[index],
        "speed": speed[index],
        "displacement": pos[index] - pos[0],
        "class": classes,
    }
    if "force" in snaps:
        data["force"] = snaps.force.values[index]
    if "contacts" in snaps:
        data["contacts"] = snaps.contacts.values[index].astype(np.int32)
    return data


def _pvd(entries) -> str:
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    coll = ET.SubElement(root, "Collection")
    for t, name in entries:
        ET.SubElement(coll, "DataSet", timestep=repr(float(t)), group="", part="0", file=name)
    ET.indent(root)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def export_vtk(run, out=None, progress=None) -> Path:
    """Write the run's snapshots for ParaView; returns the path of ``slider.pvd``.

    ``progress``: a callable taking the number of files written so far (e.g.
    :class:`slipsim.io.progress.Count`).
    """
    require_frames(run, "snapshots")
    snaps = run.snapshots
    classes = particle_class(*run.shape).astype(np.int32)
    speed = particle_field(run, "speed")
    out = Path(out) if out is not None else run.directory / "vtk"
    out.mkdir(parents=True, exist_ok=True)
    if run.base_positions.size:
        _write_vtu(out / BASE, run.base_positions, {})
    width = max(6, len(str(int(snaps.step.values[-1]))))
    entries = []
    for i, (step, t) in enumerate(zip(snaps.step.values, snaps.time.values)):
        name = f"slider_{int(step):0{width}d}.vtu"
        _write_vtu(out / name, snaps.position.values[i], slider_point_data(snaps, i, classes, speed))
        entries.append((t, name))
        if progress is not None:
            progress(i + 1)
    path = out / PVD
    write_text(path, _pvd(entries))
    return path
