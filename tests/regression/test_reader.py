#!/usr/bin/python3
"""Test of the Python reader of run files, share/python/thicken_reader.py.

    /usr/bin/python3 tests/regression/test_reader.py <build dir | thicken binary>

A short run (64 particles to strain 0.26, a snapshot every 0.02 strain: 14 snapshots, so
that the groups "10", "11", ... sort wrongly as text) and a packing are made with the built
binary in a temporary directory, and the run is analysed. From the run file two copies of
the same run are made with h5py: one as thicken now writes it (stresses in sigma0 =
F0/(6 pi a_s), /parameters sigma0 and stress_unit) and one as older versions wrote it (no
sigma0, stresses in F0/a_s, i.e. divided by 6 pi); whichever of the two the binary writes is
the original. Checked: plain Python types (str, not bytes; int for N, seed, step), the time
series as equal-length 1-D arrays (pandas-ready), snapshots in numeric and strain order,
lookup by index and by nearest strain, /analysis, and that both copies read as the same
stresses in sigma0 (so the legacy copy is multiplied by 6 pi) with eta_r = stress/shear_rate.
Needs numpy and h5py (pandas and matplotlib only for the tests that say so). The temporary
directory is removed on success and kept (its path printed) on failure.
"""

import importlib.util
import math
import os
import shutil
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(SOURCE, "share", "python"))
from test_plot import ScratchDirTest, run_unittests, thicken_from_argv  # noqa: E402

import h5py  # noqa: E402
import numpy as np  # noqa: E402
import thicken_reader  # noqa: E402

SIX_PI = 6 * math.pi
STRESS = 10.0  # -stress, in sigma0
RUN_ARGS = ["run", "-N", "64", "-phi", "0.7", "-stress", "10", "-mu_r", "0.3", "-strain", "0.26",
            "-snapshot_every", "0.02", "-steady_from", "0.05", "-output", "R", "-force"]
STRESS_COLUMNS = ("stress_xy", "stress_solvent", "stress_hydro", "stress_contact",
                  "stress_repulsion", "sigma_xx", "sigma_yy", "pressure")
ANALYSIS_STRESSES = ("stress_xy", "particle_shear_stress", "pressure")
THICKEN = None


def convert_copy(src, dst, to_legacy):
    """Copy the run file src to dst, rewritten in the other stress unit.

    to_legacy: drop /parameters sigma0 and stress_unit (and /analysis stress_unit) and
    divide every stress by 6 pi (F0/a_s); otherwise add them and multiply by 6 pi (sigma0).
    """
    shutil.copyfile(src, dst)
    factor = 1 / SIX_PI if to_legacy else SIX_PI
    with h5py.File(dst, "r+") as f:
        p = f["parameters"]
        p.attrs["stress"] = p.attrs["stress"] * factor
        for name in ("sigma0", "stress_unit"):
            if to_legacy and name in p.attrs:
                del p.attrs[name]
        if not to_legacy:
            p.attrs["sigma0"] = 1 / SIX_PI
            p.attrs["stress_unit"] = np.bytes_(b"sigma0 = F0/(6 pi a_s)")
        for name in STRESS_COLUMNS:
            if name in f["timeseries"]:
                f["timeseries"][name][...] = f["timeseries"][name][()] * factor
        if "analysis" in f:
            a = f["analysis"]
            for name in ANALYSIS_STRESSES:
                if name in a.attrs:
                    a.attrs[name] = a.attrs[name] * factor
            if to_legacy and "stress_unit" in a.attrs:
                del a.attrs["stress_unit"]
            if not to_legacy:
                a.attrs["stress_unit"] = np.bytes_(b"sigma0 = F0/(6 pi a_s)")


def plain(test, value, where):
    """Assert that value is str, int, float or bool (or a list of them), never bytes/numpy."""
    if isinstance(value, list):
        for v in value:
            plain(test, v, where)
        return
    test.assertIsInstance(value, (str, int, float, bool), f"{where}: {type(value)}")
    test.assertNotIsInstance(value, (bytes, np.generic), where)


class ReaderTest(ScratchDirTest):
    @classmethod
    def setUpClass(cls):
        cls.scratch("thicken_test_reader_")
        cls.sh([THICKEN] + RUN_ARGS, "thicken run")
        shutil.copyfile(cls.path("R.h5"), cls.path("bare.h5"))  # without /analysis
        cls.sh([THICKEN, "analyze", "R.h5", "-from_strain", "0.05"], "thicken analyze")
        cls.sh([THICKEN, "pack", "-N", "40", "-phi", "0.6", "-output", "P", "-force"],
               "thicken pack")
        with h5py.File(cls.path("R.h5"), "r") as f:
            cls.binary_is_legacy = "sigma0" not in f["parameters"].attrs
        if cls.binary_is_legacy:
            shutil.copyfile(cls.path("R.h5"), cls.path("legacy.h5"))
            convert_copy(cls.path("R.h5"), cls.path("new.h5"), to_legacy=False)
        else:
            shutil.copyfile(cls.path("R.h5"), cls.path("new.h5"))
            convert_copy(cls.path("R.h5"), cls.path("legacy.h5"), to_legacy=True)

    # -- types ------------------------------------------------------------------------

    def test_parameters_and_attributes_are_plain_python(self):
        with thicken_reader.open_run(self.path("new.h5")) as run:
            for key, value in run.parameters.items():
                plain(self, value, f"parameters[{key}]")
            for key, value in run.attrs.items():
                plain(self, value, f"attrs[{key}]")
            p = run.parameters
            for key, expected in (("N", 64), ("seed", 1), ("ranks", 1)):
                self.assertIs(type(p[key]), int, key)
                self.assertEqual(p[key], expected)
            self.assertIs(type(p["phi"]), float)
            self.assertIs(type(p["stress"]), float)
            self.assertEqual(p["control"], "stress")
            self.assertEqual(p["output"], "R")
            self.assertEqual(run.attrs["state"], "completed")
            self.assertIs(type(run.attrs["run_id"]), str)
            self.assertEqual(len(run.attrs["run_id"]), 16)
            snap = run.snapshot(index=3)
            self.assertIs(type(snap["step"]), int)
            for key in ("strain", "time", "shear_rate", "Lx", "Ly", "le_offset"):
                self.assertIs(type(snap[key]), float, key)

    def test_files_describe_themselves(self):
        """Strings are str and integers int in h5py itself; units, provenance and the log."""
        with h5py.File(self.path("R.h5"), "r") as f:
            self.assertIs(type(f.attrs["state"]), str, "variable-length UTF-8 strings")
            self.assertIs(type(f["parameters"].attrs["integrator"]), str)
            self.assertEqual(f["parameters"].attrs["N"].dtype, np.int64)
            self.assertEqual(f["snapshots/0"].attrs["step"].dtype, np.int64)
            order = list(f["snapshot_index"].attrs["order"])
            self.assertEqual(order, [str(k) for k in range(len(f["snapshots"]))], "the index lists them in order")
            np.testing.assert_array_equal(f["snapshot_index"].attrs["strains"],
                                          [f["snapshots"][k].attrs["strain"] for k in order])
        with thicken_reader.open_run(self.path("R.h5")) as run:
            self.assertEqual(run.parameter_units["stress"], "sigma0")
            self.assertEqual(run.parameter_units["h_r"], "a_s")
            self.assertEqual(run.parameter_units["N"], "1")
            self.assertEqual(len(run.provenance), 1)
            start = run.provenance[0]
            self.assertIn("thicken", start["command_line"])
            self.assertIn("-output R", start["command_line"])
            self.assertEqual(start["ranks"], 1)
            self.assertTrue(start["host"])
        log = open(self.path("R.log")).read()
        self.assertIn("-output R", log.splitlines()[0])
        self.assertIn("done:", log)
        # An extension drops /analysis (computed on rows it changes) and adds a provenance entry.
        for suffix in (".h5", ".chk.h5", ".chk.prev.h5"):
            shutil.copyfile(self.path("R" + suffix), self.path("X" + suffix))
        with h5py.File(self.path("X.h5"), "r") as f:
            self.assertIn("analysis", f)
            self.assertAlmostEqual(f["analysis"].attrs["strain_end"], 0.26, places=9, msg="its strain range")
        self.sh([THICKEN, "run", "-restart", "X.chk.h5", "-strain", "0.27"], "thicken run -restart")
        with thicken_reader.open_run(self.path("X.h5")) as run:
            self.assertIsNone(run.analysis())
            self.assertEqual(len(run.provenance), 2)
            self.assertIn("-restart X.chk.h5", run.provenance[1]["command_line"])

    def test_timeseries_is_a_table(self):
        with thicken_reader.open_run(self.path("new.h5")) as run:
            ts = run.timeseries()
        with h5py.File(self.path("new.h5"), "r") as f:
            names = set(f["timeseries"].keys())
            rows = len(f["timeseries/strain"])
        self.assertEqual(set(ts), names)
        self.assertGreater(rows, 100)
        for name, column in ts.items():
            self.assertIsInstance(column, np.ndarray, name)
            self.assertEqual(column.shape, (rows,), name)
        self.assertEqual(ts["step"].dtype.kind, "i")
        np.testing.assert_array_equal(ts["step"], np.arange(rows))
        self.assertEqual(ts["strain"].dtype, np.float64)
        self.assertEqual(set(thicken_reader.open_run(self.path("new.h5")).timeseries(
            ["strain", "eta_r", "no_such_column"])), {"strain", "eta_r"})
        try:
            import pandas
        except ImportError:
            return  # no pandas (Debian: python3-pandas): the shape checks above suffice
        frame = pandas.DataFrame(ts)
        self.assertEqual(frame.shape, (rows, len(names)))

    # -- snapshots --------------------------------------------------------------------

    def test_snapshots_in_numeric_order(self):
        with h5py.File(self.path("new.h5"), "r") as f:
            names = list(f["snapshots"].keys())
            raw = {k: float(f["snapshots"][k].attrs["strain"]) for k in names}
        count = len(names)
        self.assertGreaterEqual(count, 11, "the run should write at least 11 snapshots")
        self.assertNotEqual(names, [str(k) for k in range(count)],
                            "h5py lists the groups as text: '10' before '2'")
        with thicken_reader.open_run(self.path("new.h5")) as run:
            self.assertEqual(run.snapshot_names(), [str(k) for k in range(count)])
            strains = run.snapshot_strains()
            self.assertIsInstance(strains, np.ndarray)
            self.assertEqual(len(strains), count)
            self.assertTrue(np.all(np.diff(strains) > 0), strains)
            np.testing.assert_array_equal(strains, [raw[str(k)] for k in range(count)])
            seen = [s["name"] for s in run.snapshots()]
            self.assertEqual(seen, [str(k) for k in range(count)])
            self.assertEqual([s["index"] for s in run.snapshots()], list(range(count)))
            ten = run.snapshot(index=10)
            self.assertEqual(ten["name"], "10")
            self.assertEqual(ten["strain"], raw["10"])
            self.assertEqual(run.snapshot()["name"], str(count - 1))
            self.assertEqual(run.snapshot(index=-1)["name"], str(count - 1))
            with self.assertRaises(IndexError):
                run.snapshot(index=count)
            with self.assertRaises(ValueError):
                run.snapshot(index=1, strain=0.1)

    def test_snapshot_contents(self):
        with thicken_reader.open_run(self.path("new.h5")) as run, \
                h5py.File(self.path("new.h5"), "r") as f:
            snap = run.snapshot(index=11)
            g = f["snapshots/11"]
            for name in ("id", "position", "radius", "orientation", "velocity", "omega",
                         "contact_force", "contact_count"):
                np.testing.assert_array_equal(snap[name], g[name][()], name)
            self.assertEqual(snap["position"].shape, (64, 2))
            self.assertEqual(snap["id"].dtype.kind, "i")
            for name in ("i", "j", "fn", "ft", "delta"):
                np.testing.assert_array_equal(snap["contacts"][name], g["contacts"][name][()])
            for key in ("strain", "time", "shear_rate", "Lx", "Ly", "le_offset"):
                self.assertEqual(snap[key], float(g.attrs[key]), key)
            self.assertEqual(snap["step"], int(g.attrs["step"]))

    def test_nearest_strain(self):
        with thicken_reader.open_run(self.path("new.h5")) as run:
            strains = run.snapshot_strains()
            for k, s in enumerate(strains):
                self.assertEqual(run.snapshot(strain=s)["index"], k)
                self.assertEqual(run.snapshot(strain=s)["name"], str(k))
            for k in range(len(strains) - 1):
                mid = 0.5 * (strains[k] + strains[k + 1])
                gap = strains[k + 1] - strains[k]
                self.assertEqual(run.snapshot(strain=mid - 0.01 * gap)["index"], k)
                self.assertEqual(run.snapshot(strain=mid + 0.01 * gap)["index"], k + 1)
            self.assertEqual(run.snapshot(strain=-5)["index"], 0)
            self.assertEqual(run.snapshot(strain=1e3)["index"], len(strains) - 1)
            near = run.snapshot(strain=0.1)
            self.assertLessEqual(abs(near["strain"] - 0.1), np.min(np.abs(strains - 0.1)))
            self.assertLess(abs(near["strain"] - 0.1), 0.011)

    # -- analysis ---------------------------------------------------------------------

    def test_analysis(self):
        with thicken_reader.open_run(self.path("bare.h5")) as run:
            self.assertIsNone(run.analysis())
        with thicken_reader.open_run(self.path("new.h5")) as run:
            a = run.analysis()
        self.assertIsInstance(a, thicken_reader.Group)
        for key, value in a.attrs.items():
            plain(self, value, f"analysis.attrs[{key}]")
        self.assertIs(type(a.attrs["eta_r"]), float)
        self.assertIs(type(a.attrs["blocks"]), int)
        self.assertEqual(a.attrs["from_strain"], 0.05)
        self.assertIn("rheology", a)
        self.assertIn("contacts/mu_r", a)
        self.assertIsInstance(a["rheology"]["block_eta_r"], np.ndarray)
        self.assertEqual(a["contacts/mu_r"].attrs["texture"], "none")
        self.assertIs(a["contacts"]["mu_r"], a["contacts/mu_r"])
        self.assertIsNone(a.get("no/such/group"))

    # -- stress unit ------------------------------------------------------------------

    def test_new_file_is_read_as_stored(self):
        with thicken_reader.open_run(self.path("new.h5")) as run, \
                h5py.File(self.path("new.h5"), "r") as f:
            self.assertFalse(run.legacy_stress_unit)
            self.assertEqual(run.stress_unit, "sigma0 = F0/(6 pi a_s)")
            self.assertEqual(run.parameters["stress"], STRESS)
            self.assertAlmostEqual(run.parameters["sigma0"], 1 / SIX_PI, places=15)
            ts = run.timeseries()
            for name in STRESS_COLUMNS:
                np.testing.assert_array_equal(ts[name], f["timeseries"][name][()], name)
            np.testing.assert_allclose(ts["stress_xy"], STRESS, rtol=1e-12)

    def test_legacy_file_is_converted_to_sigma0(self):
        with thicken_reader.open_run(self.path("legacy.h5")) as old, \
                thicken_reader.open_run(self.path("new.h5")) as new, \
                h5py.File(self.path("legacy.h5"), "r") as raw:
            self.assertTrue(old.legacy_stress_unit)
            self.assertEqual(old.stress_unit, "sigma0 = F0/(6 pi a_s)")
            self.assertNotIn("sigma0", old.parameters)
            # the file stores sigma~ a_s/F0 = 10/(6 pi); the reader gives 10 (sigma0)
            stored = float(raw["parameters"].attrs["stress"])
            self.assertAlmostEqual(stored, STRESS / SIX_PI, places=12)
            self.assertAlmostEqual(old.parameters["stress"], STRESS, places=12)
            self.assertAlmostEqual(old.parameters["stress"], SIX_PI * stored, places=12)
            ts_old, ts_new = old.timeseries(), new.timeseries()
            self.assertEqual(set(ts_old), set(ts_new))
            for name in ts_new:
                np.testing.assert_allclose(ts_old[name], ts_new[name], rtol=1e-13, atol=0,
                                           err_msg=name)
            for name in STRESS_COLUMNS:
                np.testing.assert_allclose(ts_old[name], SIX_PI * raw["timeseries"][name][()],
                                           rtol=1e-15, err_msg=name)
            # eta_r = sigma~/gamma-dot~ holds in sigma0 (and would be off by 6 pi in F0/a_s)
            for ts in (ts_old, ts_new):
                np.testing.assert_allclose(ts["stress_xy"] / ts["shear_rate"], ts["eta_r"],
                                           rtol=1e-10)
                np.testing.assert_allclose(ts["stress_solvent"], ts["shear_rate"], rtol=1e-10)
            # /analysis without its own unit: converted like the columns
            a_old, a_new = old.analysis().attrs, new.analysis().attrs
            for name in ANALYSIS_STRESSES:
                self.assertAlmostEqual(a_old[name], a_new[name], delta=1e-12 * abs(a_new[name]))
            self.assertAlmostEqual(a_old["stress_xy"], STRESS, places=9)
            self.assertEqual(a_old["eta_r"], a_new["eta_r"])  # not a stress

    def test_legacy_analysis_with_its_own_unit_is_not_converted_twice(self):
        # A file without sigma0 analysed by a thicken that writes /analysis stress_unit
        # (and converts on reading): its /analysis is in sigma0 already.
        shutil.copyfile(self.path("legacy.h5"), self.path("legacy_reanalysed.h5"))
        with h5py.File(self.path("legacy_reanalysed.h5"), "r+") as f:
            a = f["analysis"]
            a.attrs["stress_unit"] = np.bytes_(b"sigma0 = F0/(6 pi a_s)")
            for name in ANALYSIS_STRESSES:
                a.attrs[name] = a.attrs[name] * SIX_PI
        with thicken_reader.open_run(self.path("legacy_reanalysed.h5")) as run:
            self.assertAlmostEqual(run.analysis().attrs["stress_xy"], STRESS, places=9)

    def test_copies_round_trip(self):
        # The copy made in the other unit, converted back, is the original (both directions
        # of convert_copy, whichever unit the binary writes).
        other = "new.h5" if self.binary_is_legacy else "legacy.h5"
        convert_copy(self.path(other), self.path("back.h5"), to_legacy=self.binary_is_legacy)
        with h5py.File(self.path("R.h5"), "r") as f, h5py.File(self.path("back.h5"), "r") as g:
            self.assertEqual(set(f["parameters"].attrs), set(g["parameters"].attrs))
            self.assertAlmostEqual(g["parameters"].attrs["stress"], f["parameters"].attrs["stress"],
                                   delta=1e-14 * STRESS)
            for name in STRESS_COLUMNS:
                np.testing.assert_allclose(g["timeseries"][name][()], f["timeseries"][name][()],
                                           rtol=1e-14, err_msg=name)

    # -- other files ------------------------------------------------------------------

    def test_packing_and_missing_file(self):
        with thicken_reader.open_run(self.path("P.h5")) as run:
            self.assertEqual(run.attrs["state"], "packing")
            self.assertEqual(run.timeseries(), {})
            self.assertEqual(len(run.snapshot_strains()), 1)
            self.assertEqual(run.snapshot()["position"].shape, (40, 2))
            self.assertIsNone(run.analysis())
        with self.assertRaises(FileNotFoundError):
            thicken_reader.open_run(self.path("does_not_exist.h5"))
        with open(self.path("not_hdf5.h5"), "w") as f:
            f.write("not an HDF5 file\n")
        with self.assertRaises(OSError):
            thicken_reader.open_run(self.path("not_hdf5.h5"))

    def test_closed_after_with(self):
        with thicken_reader.open_run(self.path("new.h5")) as run:
            pass
        with self.assertRaises(ValueError):
            run.timeseries()

    def test_plot_run_reads_through_the_reader(self):
        # plot_run.py's loader gives the same sigma0 stresses for both copies.
        if importlib.util.find_spec("matplotlib") is None:
            self.skipTest("matplotlib not installed (python3-matplotlib)")
        sys.path.insert(0, os.path.join(SOURCE, "share", "plotting"))
        import plot_run
        old, new = plot_run.load(self.path("legacy.h5")), plot_run.load(self.path("new.h5"))
        self.assertAlmostEqual(old["params"]["stress"], STRESS, places=12)
        self.assertAlmostEqual(old["analysis"]["pressure"], new["analysis"]["pressure"],
                               delta=1e-12 * abs(new["analysis"]["pressure"]))
        np.testing.assert_allclose(old["timeseries"]["stress_xy"], STRESS, rtol=1e-12)


def main():
    global THICKEN
    THICKEN = thicken_from_argv("test_reader.py")
    return 2 if THICKEN is None else run_unittests()


if __name__ == "__main__":
    sys.exit(main())
