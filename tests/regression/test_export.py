#!/usr/bin/python3
"""Tests of what ParaView and OVITO read: the XDMF sidecar and `thicken export`.

    /usr/bin/python3 tests/regression/test_export.py <build dir | thicken binary>

A run of 100 particles with contacts (phi = 0.78, stress 20, to strain 0.03, a snapshot every
0.01) is made in a temporary directory. Checked: ParaView's XDMF reader (paraview.simple, run
in a child /usr/bin/python3) loads every snapshot as three blocks with the particle, contact
and cell counts of the run file; the extended XYZ and LAMMPS files parse with the grammars
OVITO documents (parsers written below from that documentation: the extended XYZ comment line
of key=value pairs with Lattice and Properties=name:type:columns, and the LAMMPS dump ITEM:
sections with a triclinic BOX BOUNDS and a dump-local ENTRIES section), and agree with the
run file; plot_force_chains.py draws the exported snapshot. Exit status 77 (skipped) when
ParaView's Python module is not installed.
"""

import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)
from test_plot import environment, run_unittests, thicken_from_argv  # noqa: E402

import h5py  # noqa: E402
import numpy as np  # noqa: E402

THICKEN = None
TMP = None


def run(*args):
    r = subprocess.run([THICKEN, *args], cwd=TMP, env=environment(TMP), capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        raise AssertionError(f"thicken {' '.join(args)} failed ({r.returncode}):\n{r.stdout}{r.stderr}")
    return r.stdout


def extxyz_comment(line):
    """key=value pairs of an extended XYZ comment line; values may be "quoted with spaces"."""
    return {k: v for k, v in (t.split("=", 1) for t in shlex.split(line))}


def read_extxyz(path):
    """One frame: (info, {property: array}) per the extended XYZ grammar."""
    with open(path) as f:
        lines = f.read().splitlines()
    n = int(lines[0])
    info = extxyz_comment(lines[1])
    spec = info["Properties"].split(":")
    assert len(spec) % 3 == 0, spec
    props, column = {}, 0
    rows = [line.split() for line in lines[2:2 + n]]
    assert len(rows) == n and len(lines) == n + 2
    convert = {"S": str, "R": float, "I": int, "L": lambda v: v in ("T", "True", "1")}
    for name, kind, count in zip(spec[0::3], spec[1::3], spec[2::3]):
        count = int(count)
        values = [[convert[kind](r[column + c]) for c in range(count)] for r in rows]
        props[name] = np.array(values, dtype=object if kind == "S" else None).squeeze()
        column += count
    assert all(len(r) == column for r in rows), "every line has one token per column"
    return info, props


def read_lammps(path):
    """ITEM: sections of a LAMMPS text dump (one frame): {item: lines}."""
    with open(path) as f:
        lines = f.read().splitlines()
    items, key = {}, None
    for line in lines:
        if line.startswith("ITEM: "):
            key = line[6:]
            items[key] = []
        else:
            items[key].append(line)
    return items


class Export(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        run("run", "-N", "100", "-phi", "0.78", "-stress", "20", "-strain", "0.03", "-snapshot_every", "0.01",
            "-output", "e")
        with h5py.File(os.path.join(TMP, "e.h5"), "r") as f:
            cls.snaps = {int(k): (g["id"].shape[0], g["contacts/i"].shape[0], g.attrs["le_offset"], g.attrs["Lx"],
                                  g.attrs["Ly"], g.attrs["strain"]) for k, g in f["snapshots"].items()}

    def test_paraview_reads_particles_contacts_and_cell(self):
        script = (
            "import sys\nfrom paraview.simple import XDMFReader, servermanager\n"
            "r = XDMFReader(FileNames=[sys.argv[1]])\nr.UpdatePipelineInformation()\n"
            "for t in r.TimestepValues:\n"
            "    r.UpdatePipeline(t)\n    d = servermanager.Fetch(r)\n"
            "    counts = [(d.GetBlock(b).GetNumberOfPoints(), d.GetBlock(b).GetNumberOfCells()) for b in range(d.GetNumberOfBlocks())]\n"
            "    off = d.GetBlock(d.GetNumberOfBlocks() - 1).GetFieldData().GetArray('le_offset').GetValue(0)\n"
            "    print(t, counts, off)\n")
        r = subprocess.run([sys.executable, "-c", script, os.path.join(TMP, "e.xdmf")], capture_output=True, text=True,
                           timeout=180, env=environment(TMP))
        self.assertEqual(r.returncode, 0, r.stderr)
        lines = [line for line in r.stdout.splitlines() if line[:1].isdigit()]
        self.assertEqual(len(lines), len(self.snaps))
        for k, line in enumerate(lines):
            n, contacts, offset, *_ = self.snaps[k]
            counts = eval(line.split(" ", 1)[1].rsplit(" ", 1)[0])
            expected = [(n, n)] + ([(2 * contacts, contacts)] if contacts else []) + [(4, 1)]
            self.assertEqual(counts, expected, f"snapshot {k}")
            self.assertAlmostEqual(float(line.rsplit(" ", 1)[1]), offset, places=9)

    def test_extended_xyz_grammar_and_values(self):
        run("export", "e.h5", "-format", "xyz", "-snapshot", "2")
        info, props = read_extxyz(os.path.join(TMP, "e.2.xyz"))
        n, contacts, offset, lx, ly, strain = self.snaps[2]
        lattice = np.array(info["Lattice"].split(), dtype=float).reshape(3, 3)
        np.testing.assert_allclose(lattice[0], [lx, 0, 0], rtol=1e-9)
        np.testing.assert_allclose(lattice[1], [offset, ly, 0], rtol=1e-9, atol=1e-12)
        self.assertAlmostEqual(float(info["strain"]), strain, places=9)
        self.assertEqual(info["pbc"], "T T F")
        for name in ("species", "pos", "radius", "velo", "omega", "contacts", "id"):
            self.assertIn(name, props)
        self.assertEqual(props["pos"].shape, (n, 3))
        self.assertEqual(int(props["contacts"].sum()), 2 * contacts)
        self.assertEqual(set(props["species"]), {"S", "L"})
        with h5py.File(os.path.join(TMP, "e.h5"), "r") as f:
            np.testing.assert_allclose(props["pos"][:, :2], f["snapshots/2/position"][()], rtol=1e-8)
            np.testing.assert_allclose(props["omega"][:, 2], f["snapshots/2/omega"][()], rtol=1e-8, atol=1e-12)

    def test_lammps_dump_and_bonds_grammar_and_values(self):
        run("export", "e.h5", "-format", "lammps", "-strain", "0.021")
        n, contacts, offset, lx, ly, _ = self.snaps[2]
        dump = read_lammps(os.path.join(TMP, "e.2.lammpstrj"))
        self.assertEqual(int(dump["NUMBER OF ATOMS"][0]), n)
        self.assertTrue(list(dump)[2].startswith("BOX BOUNDS xy xz yz"))
        bounds = np.array([line.split() for line in dump[list(dump)[2]]], dtype=float)
        xy = bounds[0, 2]
        xlo, xhi = bounds[0, 0] - min(0, xy), bounds[0, 1] - max(0, xy)  # LAMMPS's bounding-box convention
        self.assertAlmostEqual(xhi - xlo, lx, places=8)
        self.assertAlmostEqual(bounds[1, 1] - bounds[1, 0], ly, places=8)
        self.assertLessEqual(abs(xy), lx / 2)
        self.assertAlmostEqual((offset - xy) / lx, round((offset - xy) / lx), places=8, msg="tilt = offset mod Lx")
        atoms_key = [k for k in dump if k.startswith("ATOMS")][0]
        columns = atoms_key.split()[1:]
        rows = np.array([line.split() for line in dump[atoms_key]], dtype=float)
        self.assertEqual(rows.shape, (n, len(columns)))
        self.assertEqual(sorted(rows[:, columns.index("id")].astype(int)), list(range(1, n + 1)))
        bonds = read_lammps(os.path.join(TMP, "e.2.bonds"))
        self.assertEqual(int(bonds["NUMBER OF ENTRIES"][0]), contacts)
        entries_key = [k for k in bonds if k.startswith("ENTRIES")][0]
        entries = np.array([line.split() for line in bonds[entries_key]], dtype=float)
        self.assertEqual(entries.shape, (contacts, len(entries_key.split()) - 1))
        self.assertTrue(((entries[:, 1:3] >= 1) & (entries[:, 1:3] <= n)).all())

    def test_force_chain_figure(self):
        run("export", "e.h5", "-format", "lammps")
        out = os.path.join(TMP, "chains.png")
        r = subprocess.run([sys.executable, os.path.join(SOURCE, "share", "plotting", "plot_force_chains.py"),
                            os.path.join(TMP, "e.3.lammpstrj"), out], capture_output=True, text=True, timeout=120,
                           env=environment(TMP))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertGreater(os.path.getsize(out), 10000)


def main():
    global THICKEN, TMP
    THICKEN = thicken_from_argv("test_export.py")
    if THICKEN is None:
        return 2
    if subprocess.run([sys.executable, "-c", "import paraview.simple"], capture_output=True).returncode != 0:
        print("paraview.simple cannot be imported (apt-get install python3-paraview): skipped")
        return 77
    TMP = tempfile.mkdtemp(prefix="thicken_export_")
    status = run_unittests()
    if status == 0:
        shutil.rmtree(TMP)
    else:
        print(f"kept {TMP} for inspection")
    return status


if __name__ == "__main__":
    sys.exit(main())
