"""Tests of tools/train/plot_loss.py: stages counted on, a resumed log's marks, refusals."""

import csv
import os
import subprocess
import tempfile
import unittest

import _common

TOOL = os.path.join(_common.TOOLS, "train", "plot_loss.py")
COLUMNS = ["step", "seconds", "loss", "mse", "vb", "val_mse", "val_position_m2", "val_sampled_mm", "val_sampled_local_mm"]


def write_log(path, steps, val_at_end, first=1):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for s in range(first, first + steps):
            val = ("%.4f" % val_at_end if s == first + steps - 1 else "0.9") if s % 10 == 0 else ""
            w.writerow([s, 0.5 * s, 1.0 / s, 1.0 / s, 2.0, val, "0.3" if val else "", "", ""])


class PlotLoss(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.a, self.b = (os.path.join(self.tmp.name, n) for n in ("a.csv", "b.csv"))
        write_log(self.a, 100, 0.5)
        write_log(self.b, 40, 0.25)
        self.out = os.path.join(self.tmp.name, "loss.png")

    def tearDown(self):
        self.tmp.cleanup()

    def run_tool(self, *args):
        return subprocess.run([_common.PYTHON, TOOL] + list(args), capture_output=True, text=True)

    def test_stages_are_counted_on_and_marks_drawn(self):
        r = self.run_tool(self.a, self.b, "--mark", "60=the position loss from here", "--title", "two stages", "-o", self.out)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("140 steps, final validation MSE 0.2500", r.stdout)  # the second stage's steps counted on
        with open(self.out, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")

    def test_a_resumed_runs_log_continues_without_a_new_stage(self):
        resumed = os.path.join(self.tmp.name, "resumed.csv")
        write_log(resumed, 60, 0.125, first=101)  # steps 101..160 of the run that logged a.csv
        r = self.run_tool(self.a, resumed, self.b, "-o", self.out)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("200 steps, final validation MSE 0.2500", r.stdout)  # 160, then b's 40 counted on

    def test_a_malformed_mark_is_a_usage_error(self):
        for mark in ("60", "x=label", "60="):
            r = self.run_tool(self.a, "--mark", mark, "-o", self.out)
            self.assertEqual(r.returncode, 2, (mark, r.stderr))
            self.assertIn("--mark", r.stderr)
        self.assertFalse(os.path.exists(self.out))


if __name__ == "__main__":
    unittest.main()
