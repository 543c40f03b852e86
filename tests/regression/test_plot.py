#!/usr/bin/python3
"""End-to-end test of share/plotting/plot_run.py (docs/analysis.md, "Figures").

    /usr/bin/python3 tests/regression/test_plot.py <build dir | thicken binary>
    THICKEN_BUILD_DIR=build /usr/bin/python3 tests/regression/test_plot.py

A tiny textured run (60 particles to strain 0.1) is made with the built binary in a temporary
directory and analysed from strain 0.02; plot_run.py must then write every figure as PNG
and PDF (valid headers, PNGs over 10 kB and at least 600 px across), honour -o and
--format, and refuse a run file without /analysis (non-zero exit, "run thicken analyze
first") or a missing file, writing nothing. ctest runs it with the interpreter found at
configure time (tests/CMakeLists.txt); it needs numpy, h5py and matplotlib. The temporary
directory is removed on success and kept (its path printed) on failure.
"""

import os
import shutil
import struct
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.normpath(os.path.join(HERE, "..", ".."))
PLOT = os.path.join(SOURCE, "share", "plotting", "plot_run.py")
FIGURES = ("timeseries", "omega_pdf", "correlations", "contact_friction")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
RUN_ARGS = ["run", "-N", "60", "-phi", "0.72", "-stress", "10", "-mu_r_texture", "sin4",
            "-strain", "0.1", "-snapshot_every", "0.02", "-output", "X", "-force"]

THICKEN = None  # set in main()


def find_thicken(arg):
    """The thicken binary from a build directory or a path to the binary itself."""
    if arg and os.path.isfile(arg) and os.access(arg, os.X_OK):
        return os.path.abspath(arg)
    if arg and os.path.isdir(arg):
        exe = os.path.join(arg, "thicken")
        if os.path.isfile(exe) and os.access(exe, os.X_OK):
            return os.path.abspath(exe)
    return None


def environment(tmp):
    env = dict(os.environ)
    env.update({
        "OMPI_ALLOW_RUN_AS_ROOT": "1",
        "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
        "OMPI_MCA_rmaps_base_oversubscribe": "1",
        "MPLBACKEND": "Agg",
        "MPLCONFIGDIR": os.path.join(tmp, "mplconfig"),  # no writes to the user's ~/.config
    })
    return env


def png_size(path):
    """(width, height) from a PNG's IHDR chunk."""
    with open(path, "rb") as f:
        head = f.read(24)
    return struct.unpack(">II", head[16:24])


def check_png_file(test, path, min_bytes=10_000):
    """A PNG of at least min_bytes, 600 x 400 px."""
    test.assertTrue(os.path.isfile(path), f"missing {path}")
    size = os.path.getsize(path)
    test.assertGreater(size, min_bytes, f"{path}: only {size} bytes")
    with open(path, "rb") as f:
        test.assertEqual(f.read(8), PNG_MAGIC, f"{path}: not a PNG")
    width, height = png_size(path)
    test.assertGreaterEqual(width, 600, f"{path}: {width} px wide")
    test.assertGreaterEqual(height, 400, f"{path}: {height} px high")


def check_pdf_file(test, path, min_bytes=5_000):
    """A complete PDF of at least min_bytes."""
    test.assertTrue(os.path.isfile(path), f"missing {path}")
    size = os.path.getsize(path)
    test.assertGreater(size, min_bytes, f"{path}: only {size} bytes")
    with open(path, "rb") as f:
        data = f.read()
    test.assertTrue(data.startswith(b"%PDF-"), f"{path}: not a PDF")
    test.assertIn(b"%%EOF", data[-64:], f"{path}: truncated PDF")


class ScratchDirTest(unittest.TestCase):
    """Tests sharing one temporary directory (cls.tmp, made by `scratch`), removed on
    success and kept, its path printed, when a test or a command failed."""
    tmp = None
    failed = False

    @classmethod
    def scratch(cls, prefix):
        cls.tmp = tempfile.mkdtemp(prefix=prefix)
        cls.env = environment(cls.tmp)

    @classmethod
    def tearDownClass(cls):
        if cls.tmp and not cls.failed:
            shutil.rmtree(cls.tmp, ignore_errors=True)
        elif cls.tmp:
            print(f"{cls.__name__}: outputs kept in {cls.tmp}", file=sys.stderr)

    def run(self, result=None):  # remember a failure so the outputs are kept
        result = super().run(result)
        if result is not None and (result.failures or result.errors):
            type(self).failed = True
        return result

    @classmethod
    def path(cls, name):
        return os.path.join(cls.tmp, name)

    @classmethod
    def run_cmd(cls, cmd, env=None, timeout=300):
        return subprocess.run(cmd, cwd=cls.tmp, env=env or cls.env, capture_output=True,
                              text=True, timeout=timeout)

    @classmethod
    def sh(cls, cmd, what, timeout=300):
        """Runs cmd in cls.tmp; a non-zero exit fails the test with its output."""
        p = cls.run_cmd(cmd, timeout=timeout)
        if p.returncode != 0:
            cls.failed = True
            raise AssertionError(f"{what} failed ({p.returncode}) in {cls.tmp}:\n"
                                 f"{p.stdout}\n{p.stderr}")
        return p


class PlotRunTest(ScratchDirTest):
    @classmethod
    def setUpClass(cls):
        cls.scratch("thicken_test_plot_")
        cls.sh([THICKEN] + RUN_ARGS, "thicken run")
        # a copy before analysis: the file without /analysis
        shutil.copyfile(os.path.join(cls.tmp, "X.h5"), os.path.join(cls.tmp, "bare.h5"))
        cls.sh([THICKEN, "analyze", "X.h5", "-from_strain", "0.02"], "thicken analyze")
        # default formats, beside the run file
        cls.plot = cls.plot_run(["X.h5"])

    @classmethod
    def plot_run(cls, args, timeout=120):
        return subprocess.run([sys.executable, PLOT] + args, cwd=cls.tmp, env=cls.env,
                              capture_output=True, text=True, timeout=timeout)

    def check_png(self, path):
        check_png_file(self, path)

    def check_pdf(self, path):
        check_pdf_file(self, path)

    # -----------------------------------------------------------------------------------

    def test_every_figure_png_and_pdf(self):
        p = self.plot
        self.assertEqual(p.returncode, 0, f"plot_run.py failed:\n{p.stdout}\n{p.stderr}")
        self.assertNotIn("skipped", p.stderr, p.stderr)
        listed = set(p.stdout.split())
        for name in FIGURES:
            png = os.path.join(self.tmp, f"X.{name}.png")
            pdf = os.path.join(self.tmp, f"X.{name}.pdf")
            self.check_png(png)
            self.check_pdf(pdf)
            self.assertIn(png, listed)
            self.assertIn(pdf, listed)

    def test_outdir_and_format(self):
        out = os.path.join(self.tmp, "figs")
        p = self.plot_run(["X.h5", "-o", out, "--format", "png"])
        self.assertEqual(p.returncode, 0, p.stderr)
        names = sorted(os.listdir(out))
        self.assertEqual(names, sorted(f"X.{n}.png" for n in FIGURES))
        for n in names:
            self.check_png(os.path.join(out, n))

    def test_bad_format_is_refused(self):
        p = self.plot_run(["X.h5", "--format", "png,bmp", "-o", "never"])
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("bmp", p.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "never")))

    def test_file_without_analysis(self):
        out = os.path.join(self.tmp, "bare_figs")
        p = self.plot_run(["bare.h5", "-o", out])
        self.assertNotEqual(p.returncode, 0, p.stdout)
        self.assertIn("no /analysis", p.stderr)
        self.assertIn("run thicken analyze first", p.stderr)
        self.assertFalse(os.path.exists(out) and os.listdir(out), "figures written anyway")

    def test_h5dump_reads_the_run_file(self):
        # HDF5's own reader (hdf5-tools, installed by scripts/setup) accepts the run file and
        # finds every dataset the XDMF sidecar names.
        h5dump = shutil.which("h5dump")
        if not h5dump:
            self.skipTest("h5dump not installed (apt-get install hdf5-tools)")
        p = subprocess.run([h5dump, "-H", os.path.join(self.tmp, "X.h5")], capture_output=True, text=True)
        self.assertEqual(p.returncode, 0, p.stderr)
        for name in ("position", "radius", "velocity", "omega", "contact_force", "contact_count"):
            self.assertIn('DATASET "%s"' % name, p.stdout)

    def test_paraview_loads_the_xdmf(self):
        # ParaView's own XDMF reader (python3-paraview, installed by scripts/setup) loads every
        # snapshot with its point arrays. Run in a child: paraview.simple starts its own
        # servermanager, which should not live in this test process.
        script = (
            "import sys\n"
            "from paraview.simple import XDMFReader, servermanager\n"
            "r = XDMFReader(FileNames=[sys.argv[1]])\n"
            "r.UpdatePipelineInformation()\n"
            "t = list(r.TimestepValues)\n"
            "r.UpdatePipeline(t[-1])\n"
            "d = servermanager.Fetch(r).GetBlock(0)\n"  # the particles (then contacts, cell)
            "pd = d.GetPointData()\n"
            "print(len(t), d.GetNumberOfPoints(), ' '.join(pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())))\n")
        probe = subprocess.run([sys.executable, "-c", "import paraview.simple"], capture_output=True, text=True)
        if probe.returncode != 0:
            self.skipTest("ParaView's Python module is not installed (apt-get install python3-paraview)")
        p = subprocess.run([sys.executable, "-c", script, os.path.join(self.tmp, "X.xdmf")],
                           capture_output=True, text=True, timeout=240)
        self.assertEqual(p.returncode, 0, p.stderr)
        snapshots, points, arrays = p.stdout.strip().splitlines()[-1].split(" ", 2)
        import h5py
        with h5py.File(os.path.join(self.tmp, "X.h5"), "r") as f:
            self.assertEqual(int(snapshots), len(f["snapshots"]))
            self.assertEqual(int(points), len(f["snapshots/0/radius"]))
        for name in ("radius", "velocity", "omega", "contact_force", "id"):
            self.assertIn(name, arrays.split())

    def test_xdmf_sidecar_matches_the_run_file(self):
        # The XDMF beside the run file parses as XML and every data item names a dataset of
        # the .h5 with the stated dimensions, one grid per snapshot, times = snapshot strains.
        import xml.etree.ElementTree as ET
        import h5py
        root = ET.parse(os.path.join(self.tmp, "X.xdmf")).getroot()
        grids = root.findall("./Domain/Grid/Grid")  # one spatial collection per snapshot
        with h5py.File(os.path.join(self.tmp, "X.h5"), "r") as f:
            self.assertEqual(len(grids), len(f["snapshots"]))
            for g in grids:
                index = g.get("Name").split()[-1]
                self.assertAlmostEqual(float(g.find("Time").get("Value")),
                                       f["snapshots"][index].attrs["strain"], places=12)
                contacts = len(f["snapshots"][index]["contacts/fn"])
                self.assertEqual([b.get("Name") for b in g.findall("Grid")],
                                 ["particles"] + (["contacts"] if contacts else []) + ["cell"])
                items = [i for i in g.findall(".//DataItem") if i.get("Format") == "HDF"]
                # particles: position + 7 point fields; contacts: nodes, segments + 4 cell fields
                self.assertEqual(len(items), 8 + (6 if contacts else 0))
                for item in items:
                    name, path = item.text.strip().split(":")
                    self.assertEqual(name, "X.h5")
                    dims = tuple(int(d) for d in item.get("Dimensions").split())
                    self.assertEqual(f[path].shape, dims, path)
            # The per-particle contact forces of the last snapshot: Newton's third law makes
            # them sum to zero; they match the per-pair records (count, largest |F|).
            import numpy as np
            last = f["snapshots"][str(len(f["snapshots"]) - 1)]
            force, count = last["contact_force"][:], last["contact_count"][:]
            fn = last["contacts/fn"][:]
            self.assertGreater(len(fn), 0, "the test run should end with contacts")
            self.assertEqual(count.sum(), 2 * len(fn))
            self.assertLess(np.abs(force.sum(axis=0)).max(), 1e-9 * max(fn.max(), 1e-300))
            self.assertGreater(np.linalg.norm(force, axis=1).max(), 0.1 * fn.max())

    def test_missing_file(self):
        p = self.plot_run(["does_not_exist.h5"])
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("no such file", p.stderr)


def thicken_from_argv(prog):
    """The binary named by argv[1] or THICKEN_BUILD_DIR; None (usage printed) if there is none."""
    arg = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("THICKEN_BUILD_DIR", "")
    exe = find_thicken(arg)
    if exe is None:
        sys.stderr.write(
            f"usage: {prog} <build dir or thicken binary> (or THICKEN_BUILD_DIR=...)\n"
            f"no executable thicken found from '{arg}'\n")
    return exe


def run_unittests():
    prog = unittest.main(argv=[sys.argv[0], "-v"], exit=False)
    return 0 if prog.result.wasSuccessful() else 1


def main():
    global THICKEN
    THICKEN = thicken_from_argv("test_plot.py")
    return 2 if THICKEN is None else run_unittests()


if __name__ == "__main__":
    sys.exit(main())
