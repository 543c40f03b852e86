#!/usr/bin/python3
"""End-to-end test of `thicken sweep` + `thicken plot` (share/plotting/plot_sweep.py).

    /usr/bin/python3 tests/regression/test_plot_sweep.py <build dir | thicken binary>

Synthetic run files (written here with h5py, the layout of docs/file-format.md: /parameters,
root state, /timeseries) with eta_r = (1 - phi/phi_m)^-2 at two stresses and a jammed run are
swept with the built binary; `thicken plot <sweep dir>` must then write every sweep figure as
PNG and PDF (valid headers, PNGs over 10 kB and 600 px across, PDFs over 5 kB), honour
-plot_output and -format, plot a run file through plot_run.py, and refuse a bad
THICKEN_PYTHON or a directory without sweep.h5 with a clear message. ctest runs it with the
interpreter found at configure time (tests/CMakeLists.txt).
"""

import math
import subprocess
import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from test_plot import (ScratchDirTest, check_pdf_file, check_png_file, run_unittests,  # noqa: E402
                       thicken_from_argv)

import h5py  # noqa: E402
import numpy as np  # noqa: E402

FIGURES = ("eta_phi", "phi_m", "flow_curves", "state_diagram", "matched", "microstructure")
ETA0 = 1 / (6 * math.pi)
THICKEN = None


def write_run(path, phi, stress, seed, jammed=False, phi_m=None):
    """A stress-controlled run file: rows every 0.01 strain to strain 3, noisy rate.

    Stresses in sigma0 = F0/(6 pi a_s) (the /parameters sigma0 attribute says so), in which
    eta_r = stress/shear_rate."""
    rng = np.random.default_rng(int(seed * 1000 + phi * 1000 + stress))
    eta = (1 - phi / phi_m) ** -2 * (1.02 if seed == 1 else 1 / 1.02)
    rate0 = 1e-8 if jammed else stress / eta
    rate = rate0 * (1 + 0.03 * rng.standard_normal(300))
    dt = np.full(300, 0.01) if jammed else 0.01 / rate
    time = np.concatenate([[0], np.cumsum(dt)[:-1]])
    strain = np.concatenate([[0], np.cumsum(rate * dt)[:-1]])
    with h5py.File(path, "w") as f:
        f.attrs["state"] = "jammed" if jammed else "completed"
        f.attrs["state_message"] = "shear rate below jam_rate" if jammed else ""
        p = f.create_group("parameters")
        for k, v in {"N": 100.0, "phi": phi, "stress": stress, "seed": float(seed),
                     "mu_s": 1.0, "mu_r": 0.3, "texture_peak": 1.0, "steady_from": 0.5,
                     "eta0": ETA0, "l_z": 1.0, "sigma0": ETA0, "a_small": 1.0, "a_large": 1.4,
                     "h_r": 0.005, "jam_rate": 1e-5}.items():
            p.attrs[k] = v
        for k, v in {"control": "stress", "mu_r_texture": "none", "mu_s_texture": "none",
                     "friction_rule": "min", "stress_unit": "sigma0 = F0/(6 pi a_s)"}.items():
            p.attrs[k] = v
        t = f.create_group("timeseries")
        for k, v in {"time": time, "strain": strain, "dt": dt, "shear_rate": rate,
                     "stress_xy": np.full(300, stress), "z_net": 2 + 3 * phi + 0 * rate}.items():
            t.create_dataset(k, data=v)


class PlotSweepTest(ScratchDirTest):
    @classmethod
    def setUpClass(cls):
        cls.scratch("thicken_test_plot_sweep_")
        runs = os.path.join(cls.tmp, "runs")
        os.makedirs(runs)
        for seed in (1, 2):
            for phi in (0.60, 0.66, 0.70, 0.74):
                for stress, phi_m in ((1.0, 0.80), (100.0, 0.77)):
                    write_run(os.path.join(runs, f"s{stress:g}_phi{phi}_seed{seed}.h5"), phi,
                              stress, seed, phi_m=phi_m)
        write_run(os.path.join(runs, "jam.h5"), 0.78, 100.0, 1, jammed=True, phi_m=0.77)
        cls.sh([THICKEN, "sweep", "runs", "-sweep_output", "out", "-bootstrap", "20"], "sweep")
        cls.plot = cls.run_cmd([THICKEN, "plot", "out"])

    def test_every_sweep_figure_png_and_pdf(self):
        p = self.plot
        self.assertEqual(p.returncode, 0, f"thicken plot failed:\n{p.stdout}\n{p.stderr}")
        # The synthetic runs hold no snapshots: only the figures of their distributions are
        # skipped, each with its reason.
        skipped = [l for l in p.stderr.splitlines() if "skipped" in l]
        self.assertEqual(len(skipped), 2, p.stderr)
        self.assertIn("skipped distributions (the run files or their snapshot statistics", p.stderr)
        self.assertIn("skipped contact_friction (no textured surface", p.stderr)
        for name in FIGURES:
            check_png_file(self, os.path.join(self.tmp, "out", f"sweep.{name}.png"))
            check_pdf_file(self, os.path.join(self.tmp, "out", f"sweep.{name}.pdf"))

    def test_phi_m_table_matches_the_synthetic_truth(self):
        with open(os.path.join(self.tmp, "out", "phi_m.csv")) as f:
            lines = [l.rstrip("\n").split(",") for l in f]
        self.assertEqual(lines[0][:5], ["surface", "stress", "phi_m", "phi_m_err", "n_points"])
        found = {float(r[1]): (float(r[2]), int(r[4])) for r in lines[1:]}
        self.assertAlmostEqual(found[1.0][0], 0.80, delta=0.01)
        self.assertAlmostEqual(found[100.0][0], 0.77, delta=0.01)
        self.assertEqual(found[100.0][1], 4)  # the jammed run is not a fitted point

    def test_output_dir_and_format(self):
        p = self.run_cmd([THICKEN, "plot", "out/sweep.h5", "-plot_output", "figs", "-format", "png"])
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertEqual(sorted(os.listdir(os.path.join(self.tmp, "figs"))),
                         sorted(f"sweep.{n}.png" for n in FIGURES))

    def test_run_file_goes_to_plot_run(self):
        p = self.run_cmd([THICKEN, "plot", "runs/s1_phi0.6_seed1.h5", "-plot_output", "runfigs"])
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        check_png_file(self, os.path.join(self.tmp, "runfigs", "s1_phi0.6_seed1.timeseries.png"))

    def test_bad_python_and_missing_sweep_are_named(self):
        env = dict(self.env)
        env["THICKEN_PYTHON"] = "/nonexistent/python"
        p = self.run_cmd([THICKEN, "plot", "out"], env=env)
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("THICKEN_PYTHON", p.stderr)
        p = self.run_cmd([THICKEN, "plot", "runs"])
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("no sweep.h5", p.stderr)


class DistributionFiguresTest(ScratchDirTest):
    """P(omega'), C(h) and the realised mu_r^ij come from the run files that sweep.h5 lists:
    nine short textured runs at three stresses."""

    @classmethod
    def setUpClass(cls):
        cls.scratch("thicken_test_plot_distributions_")
        os.makedirs(os.path.join(cls.tmp, "runs"))
        for stress in ("1", "10", "100"):
            for phi in ("0.6", "0.66", "0.7"):
                cls.sh([THICKEN, "run", "-N", "60", "-phi", phi, "-stress", stress, "-mu_r_texture", "sin4",
                        "-strain", "0.2", "-steady_from", "0.05", "-snapshot_every", "0.03",
                        "-output", f"runs/s{stress}_phi{phi}"], "thicken run")
        cls.sh([THICKEN, "sweep", "runs", "-sweep_output", "out", "-mp_alpha", "2", "-bootstrap", "0"], "sweep")
        cls.plot = cls.run_cmd([THICKEN, "plot", "out", "-format", "png"])

    def test_distribution_figures_are_drawn_from_the_run_files(self):
        p = self.plot
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertNotIn("skipped", p.stderr, p.stderr)
        for name in ("distributions", "contact_friction"):
            check_png_file(self, os.path.join(self.tmp, "out", f"sweep.{name}.png"))

    def test_run_files_are_found_from_another_directory(self):
        # sweep.h5 names runs/<file> relative to where sweep ran; from elsewhere the sweep
        # directory's parent resolves them.
        os.makedirs(os.path.join(self.tmp, "elsewhere"), exist_ok=True)
        p = subprocess.run([THICKEN, "plot", "../out/sweep.h5", "-plot_output", "figs", "-format", "png"],
                           cwd=os.path.join(self.tmp, "elsewhere"), env=self.env, capture_output=True, text=True)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertNotIn("skipped", p.stderr, p.stderr)


def main():
    global THICKEN
    THICKEN = thicken_from_argv("test_plot_sweep.py")
    return 2 if THICKEN is None else run_unittests()


if __name__ == "__main__":
    sys.exit(main())
