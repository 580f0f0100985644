"""Tests of the model-card evaluation (tools/train/evaluate.py): which window of a test clip it
scores, and its global and root-relative errors, checked through the zero-velocity baseline
computed here by hand."""

import contextlib
import io
import json
import os
import sys
import tempfile
import unittest

import numpy as np
import torch

import _common

sys.path.insert(0, os.path.join(_common.TOOLS, "train"))
sys.path.insert(0, os.path.join(_common.TOOLS, "text"))
import evaluate  # noqa: E402
import humanml_ref  # noqa: E402
import train  # noqa: E402

torch.set_num_threads(min(2, os.cpu_count() or 1))

N, P = 32, 8          # window and prefix frames of the tiny model
LENGTHS = {"test_short": 32, "test_long": 90}


def corpus(path):
    rng = np.random.default_rng(1)
    lengths = [40, 40, 40, 40] + list(LENGTHS.values())
    feats = (0.3 * rng.standard_normal((sum(lengths), 263))).astype(np.float32)
    np.savez(path, features=feats, offsets=np.concatenate([[0], np.cumsum(lengths)]),
             split=np.array(["train", "train", "val", "val", "test", "test"]), text=np.array(["a person walks forward"] * 6),
             id=np.array(["c%d" % k for k in range(6)]), mean=np.zeros(263, np.float32), std=np.ones(263, np.float32))
    return feats, np.concatenate([[0], np.cumsum(lengths)])


def zero_velocity_mm(window, local=False, aligned=False):
    """MPJPE of holding the last observed pose, 0.5 s (10 frames) after the first predicted frame;
    local: both poses relative to their pelvis; aligned: the held pose also turned to face as the truth."""
    xyz = humanml_ref.recover_from_ric_np(window)
    a, b = xyz[P + 10], xyz[P - 1]
    if local:
        a, b = a - a[0], b - b[0]
    if aligned:
        b = evaluate.yaw_aligned(b[None, None], a[None])[0, 0]
    return 1000 * np.linalg.norm(a - b, axis=-1).mean()


class Windows(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.TemporaryDirectory()
        d = cls.dir.name
        cls.data = os.path.join(d, "c.npz")
        cls.feats, cls.off = corpus(cls.data)
        cls.model = os.path.join(d, "m.safetensors")
        with contextlib.redirect_stdout(io.StringIO()):
            train.main(["--data", cls.data, "--frames", str(N), "--prefix", str(P), "--latent", "32", "--layers", "1", "--heads", "4",
                        "--ff", "64", "--batch", "2", "--max-steps", "1", "--warmup", "1", "--minutes", "5", "-o", cls.model])

    @classmethod
    def tearDownClass(cls):
        cls.dir.cleanup()

    def evaluate(self, window):
        out = os.path.join(self.dir.name, window + ".json")
        with contextlib.redirect_stdout(io.StringIO()):
            evaluate.main(["--model", self.model, "--data", self.data, "--reps", "1", "--skip-ablation", "--window", window, "--json", out])
        with open(out) as f:
            r = json.load(f)
        self.assertEqual(r["window"], window)
        self.assertEqual(r["mpjpe_mm"]["zero_velocity"]["0.5"][1], 2)  # both test clips scored
        self.assertTrue(np.isfinite(r["mpjpe_mm"]["model_text"]["0.5"][0]))
        self.local = r["mpjpe_mm"]["zero_velocity_local"]["0.5"][0]
        m = r["mpjpe_mm"]
        self.aligned = m["zero_velocity_aligned"]["0.5"][0]
        for key in ("zero_velocity", "constant_velocity", "model_text"):
            self.assertEqual(sorted(m[key + "_aligned"]), sorted(m[key + "_local"]))
        self.assertEqual(sorted(m["model_text"]), ["0.5", "1.0"])  # the horizons a 24-frame future reaches
        self.assertAlmostEqual(r["each_future_over_zero_velocity"],
                               np.mean([m["model_text"][h][0] / m["zero_velocity"][h][0] for h in ("0.5", "1.0")]), places=6)
        return r["mpjpe_mm"]["zero_velocity"]["0.5"][0]

    def clip(self, k, start):
        return self.feats[self.off[k] + start:self.off[k] + start + N]

    def test_first_windows(self):
        want = np.mean([zero_velocity_mm(self.clip(4, 0)), zero_velocity_mm(self.clip(5, 0))])
        self.assertAlmostEqual(self.evaluate("first"), want, places=2)
        local = np.mean([zero_velocity_mm(self.clip(4, 0), True), zero_velocity_mm(self.clip(5, 0), True)])
        self.assertAlmostEqual(self.local, local, places=2)
        aligned = np.mean([zero_velocity_mm(self.clip(4, 0), True, True), zero_velocity_mm(self.clip(5, 0), True, True)])
        self.assertAlmostEqual(self.aligned, aligned, places=2)
        self.assertNotAlmostEqual(self.aligned, self.local, places=1)

    def test_random_window_is_one_of_the_long_clip(self):
        got = self.evaluate("random")
        short = zero_velocity_mm(self.clip(4, 0))  # a clip of exactly one window has no other start
        starts = [s for s in range(LENGTHS["test_long"] - N + 1) if abs(np.mean([short, zero_velocity_mm(self.clip(5, s))]) - got) < 1e-2]
        self.assertEqual(len(starts), 1)
        self.assertNotEqual(starts[0], 0)
        self.assertEqual(self.evaluate("random"), got)  # seeded: the same window every run

    def test_text_effect_is_the_paired_difference(self):
        out = os.path.join(self.dir.name, "ablation.json")
        with contextlib.redirect_stdout(io.StringIO()):
            evaluate.main(["--model", self.model, "--data", self.data, "--reps", "2", "--json", out])
        with open(out) as f:
            r = json.load(f)
        m, e = r["mpjpe_mm"], r["text_minus_no_text_mm"]
        self.assertEqual(sorted(e), sorted(m["model_text"]))
        for h, (mean, lo, hi) in e.items():
            self.assertAlmostEqual(mean, m["model_text"][h][0] - m["model_motion_only"][h][0], places=6)
            self.assertLessEqual(lo, mean + 1e-9)
            self.assertLessEqual(mean, hi + 1e-9)
        self.assertNotEqual(e["0.5"][0], 0.0)  # the text changes the futures


class PairedDifference(unittest.TestCase):
    def test_a_constant_shift_has_no_spread(self):
        b = {0.5: [100.0, 250.0, 80.0], 1.0: [300.0, 120.0]}
        a = {h: [x + 3.0 for x in v] for h, v in b.items()}
        for h, v in evaluate.paired_difference(a, b).items():
            np.testing.assert_allclose(v, [3.0, 3.0, 3.0])

    def test_interval_covers_the_mean_and_narrows_with_clips(self):
        rng = np.random.default_rng(5)
        widths = []
        for n in (20, 2000):
            b = {0.5: list(rng.uniform(100, 300, n))}
            a = {0.5: [x + rng.normal(2.0, 10.0) for x in b[0.5]]}
            mean, lo, hi = evaluate.paired_difference(a, b)["0.5"]
            self.assertLess(lo, mean)
            self.assertLess(mean, hi)
            widths.append(hi - lo)
        self.assertLess(widths[1], widths[0] / 5)   # about sqrt(100) = 10x narrower
        self.assertLess(lo, 2.0)
        self.assertLess(2.0, hi)


class YawAligned(unittest.TestCase):
    def test_undoes_a_turn_about_the_vertical_axis(self):
        rng = np.random.default_rng(3)
        gt = rng.standard_normal((5, 22, 3))
        angles = np.array([0.0, 0.4, -1.2, 2.9, -3.1])
        c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
        turned = gt.copy()
        turned[..., 0], turned[..., 2] = c * gt[..., 0] - s * gt[..., 2], s * gt[..., 0] + c * gt[..., 2]
        turned += np.array([1.0, 0.2, -2.0])   # and moved: the pelvis comes off first
        got = evaluate.yaw_aligned(turned[None], gt)[0]
        np.testing.assert_allclose(got, gt - gt[:, :1], atol=1e-9)

    def test_is_the_best_turn(self):
        rng = np.random.default_rng(4)
        pred, gt = rng.standard_normal((3, 4, 22, 3)), rng.standard_normal((4, 22, 3))
        def sq(x):  # squared error over the joints, [3, 4]
            return ((x - (gt - gt[:, :1])) ** 2).sum((-1, -2))
        best = sq(evaluate.yaw_aligned(pred, gt))
        p = pred - pred[..., :1, :]
        for a in np.linspace(-np.pi, np.pi, 73):  # no turn on a grid fits better (least squares)
            q = p.copy()
            q[..., 0], q[..., 2] = np.cos(a) * p[..., 0] + np.sin(a) * p[..., 2], -np.sin(a) * p[..., 0] + np.cos(a) * p[..., 2]
            self.assertTrue(np.all(best <= sq(q) + 1e-9))


if __name__ == "__main__":
    unittest.main()
