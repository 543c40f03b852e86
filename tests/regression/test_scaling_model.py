#!/usr/bin/python3
"""The scaling model (scripts/scaling-model, docs/performance.md "A scaling model").

    python3 tests/regression/test_scaling_model.py

Checked: the separator tree's fronts on slabs (the root eliminates two interfaces, the fronts
below it one with its two neighbours) and on compact subdomains (halving the longer side, a
periodic side cut twice) and their flops, exactly; the flops the code reported (`thicken bench`)
within 20 % on slabs and 30 % on METIS's subdomains; the two-rank times within 5 % of the
measured; and at 16 ranks on N = 1e5 the designs in the order the model derives them (dense on
rank 0 < the tree on slabs < on compact subdomains < fronts shared by their ranks). Python
standard library only.
"""

import contextlib
import importlib.machinery
import importlib.util
import io
import math
import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "..", "..", "scripts", "scaling-model")


def load():
    loader = importlib.machinery.SourceFileLoader("scaling_model", SCRIPT)
    spec = importlib.util.spec_from_loader("scaling_model", loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


model = load()


def options(*args):
    saved = sys.argv
    sys.argv = ["scaling-model", *args]
    try:
        return model.parse()
    finally:
        sys.argv = saved


class Fronts(unittest.TestCase):
    def test_slabs(self):
        s = 280.0
        self.assertEqual(model.fronts(2, s, False), [(2 * s, 0.0, 2)])
        self.assertEqual(model.fronts(8, s, False), [(2 * s, 0.0, 8), (s, 2 * s, 4), (s, 2 * s, 2)])
        o = options()
        # P = 4 at N = 1e4: (2s)^3/3 at the root, s^3/3 + 2 s^3 + 4 s^3 below it: 9 s^3.
        self.assertAlmostEqual(model.front_flops(4, 1e4, o, False), 9 * s ** 3, delta=1e-6 * s ** 3)

    def test_compact_subdomains(self):
        s = 100.0
        got = model.fronts(16, s, True)
        want = [(2 * s, 0.0, 16), (s, 2 * s, 8), (0.5 * s, 2 * s, 4), (0.25 * s, 1.5 * s, 2)]
        self.assertEqual(len(got), len(want))
        for g, w in zip(got, want):
            for a, b in zip(g, w):
                self.assertAlmostEqual(a, b)

    def test_against_the_flops_bench_reported(self):
        o = options()
        for (N, P), (slabs, metis) in model.MEASURED_FLOPS.items():
            self.assertLess(abs(1e-9 * model.front_flops(P, N, o, False) / slabs - 1), 0.20, (N, P))
            if metis:
                self.assertLess(abs(1e-9 * model.front_flops(P, N, o, True) / metis - 1), 0.30, (N, P))


class Times(unittest.TestCase):
    def test_two_ranks_as_measured(self):
        o = options("--separator", "rank0")
        for N, measured in ((1e4, 13.85), (4e4, 68.85), (1e5, 200.55)):
            total = 1e3 * sum(model.parts(o, 2, N))
            self.assertLess(abs(total / measured - 1), 0.05, N)

    def test_the_designs_in_order_at_16_ranks(self):
        def efficiency(design):
            o = options("--separator", design)
            return model.parts(o, 1, 1e5)[0] / 16 / sum(model.parts(o, 16, 1e5))

        e = [efficiency(d) for d in ("rank0", "tree", "tree-xy", "tree-xy-parallel")]
        self.assertEqual(e, sorted(e))
        self.assertLess(e[0], 0.05)
        self.assertTrue(0.1 < e[1] < 0.5, e)
        self.assertTrue(all(math.isfinite(x) for x in e))

    def test_the_command_line(self):
        out = io.StringIO()
        saved = sys.argv
        sys.argv = ["scaling-model", "--validate", "--strong", "1e5", "--ranks", "16", "--separator", "tree"]
        try:
            with contextlib.redirect_stdout(out):
                model.main()
        finally:
            sys.argv = saved
        text = out.getvalue()
        self.assertIn("costliest path", text)
        self.assertIn("strong scaling, N = 1e+05, separator tree", text)
        self.assertIn("at 16 ranks the largest part is: separator", text)


if __name__ == "__main__":
    unittest.main()
