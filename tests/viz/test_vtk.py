"""ParaView export: the .pvd collection, one .vtu per snapshot, the base once."""
from __future__ import annotations

import base64
import shutil
import struct
import xml.etree.ElementTree as ET
import zlib

import h5py
import numpy as np
import pytest

from slipsim import open_run
from slipsim.cli import main
from slipsim.viz import export_vtk
from slipsim.viz.data import particle_class

ARRAYS = {"velocity", "speed", "force", "contacts", "displacement", "class"}


def _decode(text: str, word: str) -> bytes:
    """A zlib-compressed binary DataArray, as VTK defines it: a base64 header of words
    (blocks n, block size, last block size, n compressed sizes), then the base64 blocks."""
    text = text.strip()
    size = struct.calcsize(word)
    n = struct.unpack(word, base64.b64decode(text[:8])[:size])[0]
    header_chars = 4 * -(-(size * (3 + n)) // 3)
    header = base64.b64decode(text[:header_chars])
    sizes = struct.unpack(f"<{3 + n}{word[-1]}", header[:size * (3 + n)])[3:]
    data = base64.b64decode(text[header_chars:])
    out, pos = b"", 0
    for s in sizes:
        out += zlib.decompress(data[pos:pos + s])
        pos += s
    return out


def _arrays(path):
    """{Name: (dtype attribute, components, decoded bytes)} of a .vtu file, read as plain XML."""
    root = ET.parse(path).getroot()
    assert root.get("compressor") == "vtkZLibDataCompressor"
    word = "<Q" if root.get("header_type") == "UInt64" else "<I"  # VTK's default: UInt32
    piece = root.find("UnstructuredGrid/Piece")
    out = {"NumberOfPoints": int(piece.get("NumberOfPoints"))}
    for da in piece.iter("DataArray"):
        assert da.get("format") == "binary"
        out[da.get("Name")] = (da.get("type"), int(da.get("NumberOfComponents", 1)), _decode(da.text, word))
    return out


@pytest.fixture(scope="module")
def exported(run, tmp_path_factory):
    out = tmp_path_factory.mktemp("vtk")
    return export_vtk(run, out), run


def test_pvd_lists_every_snapshot_with_its_time_and_existing_files(exported):
    pvd, run = exported
    root = ET.parse(pvd).getroot()
    assert root.get("type") == "Collection"
    entries = root.findall("Collection/DataSet")
    np.testing.assert_allclose([float(e.get("timestep")) for e in entries], run.snapshots.time.values)
    for e in entries:
        assert (pvd.parent / e.get("file")).is_file()
    assert (pvd.parent / "base.vtu").is_file()


def test_each_vtu_has_all_particles_and_the_named_arrays(exported):
    pvd, run = exported
    nx, ny, nz = run.shape
    files = [pvd.parent / e.get("file") for e in ET.parse(pvd).getroot().findall("Collection/DataSet")]
    for i, f in enumerate(files):
        arrays = _arrays(f)
        assert arrays["NumberOfPoints"] == nx * ny * nz
        assert ARRAYS <= set(arrays)
        kind, comps, raw = arrays["Points"]
        assert kind == "Float64" and comps == 3
        np.testing.assert_array_equal(np.frombuffer(raw, "<f8").reshape(-1, 3),
                                      run.snapshots.position.values[i])
        kind, comps, raw = arrays["force"]
        np.testing.assert_array_equal(np.frombuffer(raw, "<f8").reshape(-1, 3),
                                      run.snapshots.force.values[i])
        disp = np.frombuffer(arrays["displacement"][2], "<f8").reshape(-1, 3)
        np.testing.assert_allclose(disp, run.snapshots.position.values[i] - run.snapshots.position.values[0])
        velocity = run.snapshots.velocity.values[i]
        np.testing.assert_array_equal(np.frombuffer(arrays["velocity"][2], "<f8").reshape(-1, 3),
                                      velocity)
        np.testing.assert_allclose(np.frombuffer(arrays["speed"][2], "<f8"),
                                   np.linalg.norm(velocity, axis=1), rtol=1e-12)
        assert arrays["class"][0] == "Int32"
        np.testing.assert_array_equal(np.frombuffer(arrays["class"][2], "<i4"),
                                      particle_class(nx, ny, nz))
        assert arrays["contacts"][0] == "Int32"
        np.testing.assert_array_equal(np.frombuffer(arrays["contacts"][2], "<i4"),
                                      run.snapshots.contacts.values[i])


def test_base_is_written_once_with_every_base_particle(exported):
    pvd, run = exported
    arrays = _arrays(pvd.parent / "base.vtu")
    assert arrays["NumberOfPoints"] == len(run.base_positions)
    np.testing.assert_array_equal(np.frombuffer(arrays["Points"][2], "<f8").reshape(-1, 3),
                                  run.base_positions)


def test_meshio_reads_the_files_back(exported):
    import meshio

    pvd, run = exported
    mesh = meshio.read(next(pvd.parent.glob("slider_*.vtu")))
    assert mesh.points.shape == (np.prod(run.shape), 3)
    assert set(mesh.point_data) == ARRAYS


def test_older_runs_without_force_and_contacts_export_what_they_have(run_dir, tmp_path, capsys):
    old = tmp_path / "old"
    old.mkdir()
    shutil.copy(run_dir / "run.h5", old / "run.h5")
    with h5py.File(old / "run.h5", "a") as f:
        del f["particles/slider/force"], f["particles/slider/contacts"]
    assert main(["export-vtk", str(old), "--quiet"]) == 0
    assert "ParaView" in capsys.readouterr().out
    arrays = _arrays(next((old / "vtk").glob("slider_*.vtu")))
    assert ARRAYS - {"force", "contacts"} <= set(arrays) and "force" not in arrays
    assert open_run(old).snapshots.sizes["time"] == len(list((old / "vtk").glob("slider_*.vtu")))
