"""Tests of validation by sampling (tools/train/sampled_val.py): the whole 50-step sampler with a
model whose answer is known, and the trainer's logged columns."""

import contextlib
import csv
import io
import os
import sys
import tempfile
import unittest

import numpy as np
import torch

import _common

sys.path.insert(0, os.path.join(_common.TOOLS, "train"))
sys.path.insert(0, os.path.join(_common.TOOLS, "text"))
import diffusion_ref  # noqa: E402
import humanml_ref  # noqa: E402
import mdmp_ref  # noqa: E402
import sampled_val  # noqa: E402
import train  # noqa: E402
import test_train  # noqa: E402

CFG = {"diffusion_steps": 50, "noise_schedule": "cosine", "learned_variance": False, "n_feats": 263, "cond_mode": "text",
       "text_always_masked": False}
RIC_X = slice(4, 4 + 21 * 3, 3)  # the x of every non-root joint's root-relative position


class Oracle(torch.nn.Module):
    """Predicts x0 = the truth, plus `offset` on the future's joint x positions and `garbage` past
    the valid frames."""

    def __init__(self, truth, prefix, valid, offset, garbage):
        super().__init__()
        self.x0 = truth.clone()
        self.x0[:, prefix:, RIC_X] += offset
        self.x0[:, valid:] += garbage

    def forward(self, x, t, motion, te, keep):
        return self.x0.clone()


class SampledErrors(unittest.TestCase):
    def setUp(self):
        g = torch.Generator().manual_seed(5)
        self.B, self.N, self.P, self.valid = 3, 96, 50, 80
        self.truth = torch.randn(self.B, self.N, 263, generator=g) * 0.3
        self.mask = torch.zeros(self.B, self.N)
        self.mask[:, :self.valid] = 1
        self.norm = (torch.zeros(263), torch.ones(263))
        self.diff = diffusion_ref.Diffusion(CFG)
        self.noise = sampled_val.fixed_noise(self.truth.shape, self.diff.T, 3)

    def errors(self, offset, garbage=0.0, seconds=2.0):
        model = Oracle(self.truth, self.P, self.valid, offset, garbage)
        return sampled_val.sampled_errors(model, self.diff, self.truth, self.mask, None, self.P, self.norm, self.noise, 1.0, seconds)

    def test_the_sampler_ends_on_a_perfect_denoisers_answer(self):
        e, local = self.errors(0.0)
        self.assertLess(e, 1e-3)
        self.assertLess(local, 1e-3)

    def test_an_offset_of_the_pose_is_measured_in_mm_and_invalid_frames_do_not_count(self):
        # 21 of 22 joints move 0.1 m (the yaw rotation keeps lengths); the pelvis and trajectory do not.
        want = 1000 * 0.1 * 21 / 22
        for seconds in (1.0, 2.0):
            e, local = self.errors(0.1, garbage=50.0, seconds=seconds)
            self.assertAlmostEqual(e, want, delta=0.05)
            self.assertAlmostEqual(local, want, delta=0.05)

    def test_the_training_mode_is_kept(self):
        model = Oracle(self.truth, self.P, self.valid, 0.0, 0.0)
        model.train()
        sampled_val.sampled_errors(model, self.diff, self.truth, self.mask, None, self.P, self.norm, self.noise, 1.0)
        self.assertTrue(model.training)


class ZeroVelocity(unittest.TestCase):
    def setUp(self):
        g = torch.Generator().manual_seed(7)
        self.P, self.valid = 50, 80
        self.truth = torch.randn(2, 96, 263, generator=g) * 0.3
        self.mask = torch.zeros(2, 96)
        self.mask[:, :self.valid] = 1
        self.norm = (torch.zeros(263), torch.ones(263))

    def test_a_motion_that_holds_still_after_the_prefix_scores_zero(self):
        still = self.truth.clone()
        still[:, self.P - 1:, 0:3] = 0  # no turn, no step from the last observed frame on
        still[:, self.P:, 3:67] = still[:, self.P - 1:self.P, 3:67]  # its height and pose
        still[:, self.valid:] += 50.0  # garbage past the valid frames does not count
        e, local = sampled_val.zero_velocity_errors(still, self.mask, self.P, self.norm)
        self.assertLess(e, 1e-3)
        self.assertLess(local, 1e-3)

    def test_it_matches_the_numpy_recovery(self):
        e, local = sampled_val.zero_velocity_errors(self.truth, self.mask, self.P, self.norm, seconds=1.0)
        want, want_local = [], []
        for clip in self.truth.numpy().astype(np.float64):
            j = humanml_ref.recover_from_ric_np(clip)[self.P:self.P + 21]
            held = humanml_ref.recover_from_ric_np(clip)[self.P - 1]
            want.append(np.linalg.norm(j - held, axis=-1))
            want_local.append(np.linalg.norm((j - j[:, :1]) - (held - held[:1]), axis=-1))
        self.assertAlmostEqual(e, 1000 * np.mean(want), delta=0.05)
        self.assertAlmostEqual(local, 1000 * np.mean(want_local), delta=0.05)
        self.assertGreater(e, 100)  # random features move a lot: not a test of zeros


class PassThrough(torch.nn.Module):
    """Predicts x0 = its noisy input, with the variance channels at the middle of their range: what
    is left of the noise at the end is the reverse steps' own."""

    def forward(self, x, t, motion, te, keep):
        return torch.cat([x, torch.zeros_like(x)], dim=-1)


class Variance(unittest.TestCase):
    def test_forcing_the_variance_to_either_end_of_its_range(self):
        g = torch.Generator().manual_seed(6)
        x0 = torch.randn(2, 80, 263, generator=g) * 0.3
        mask, norm = torch.ones(2, 80), (torch.zeros(263), torch.ones(263))
        diff = diffusion_ref.Diffusion(dict(CFG, learned_variance=True))
        noise = sampled_val.fixed_noise(x0.shape, diff.T, 4)
        e = {v: sampled_val.sampled_errors(PassThrough(), diff, x0, mask, None, 50, norm, noise, 1.0, variance=v)[1]
             for v in ("small", "model", "large")}
        self.assertLess(e["small"], e["model"])
        self.assertLess(e["model"], e["large"])
        with self.assertRaises(ValueError):
            sampled_val.sampled_errors(PassThrough(), diffusion_ref.Diffusion(CFG), x0, mask, None, 50, norm, noise, 1.0, variance="small")


class Command(unittest.TestCase):
    def test_bad_files_fail_in_one_line_naming_them(self):
        with tempfile.TemporaryDirectory() as d:
            data, model, garbage = os.path.join(d, "c.npz"), os.path.join(d, "none.safetensors"), os.path.join(d, "g.safetensors")
            test_train.synthetic_corpus(data)
            with open(garbage, "wb") as f:
                f.write(b"\xff" * 64)
            for argv, path in ((["--data", data, model], model), (["--data", data, garbage], garbage),
                               (["--data", garbage, os.path.join(_common.REPO, "assets", "models", "mdmp-cmu22-small.safetensors")], garbage)):
                with self.assertRaises(SystemExit) as e:
                    sampled_val.main(argv)
                msg = str(e.exception.code)
                self.assertTrue(msg.startswith("sampled_val: error: %s: " % path), msg)
                self.assertNotIn("\n", msg)


class Trainer(unittest.TestCase):
    def test_the_trainer_logs_the_sampled_error(self):
        with tempfile.TemporaryDirectory() as d:
            data, log = os.path.join(d, "c.npz"), os.path.join(d, "a.csv")
            test_train.synthetic_corpus(data)
            args = test_train.tiny_run(data) + ["--max-steps", "5", "--warmup", "1", "--val-sample-every", "2", "--val-sample-windows", "3",
                                                "--log", log, "-o", os.path.join(d, "m.safetensors")]
            printed = io.StringIO()
            with contextlib.redirect_stdout(printed):
                train.main(args)
                # without it (and without EMA, so the sampled network is the trained one) the run is the same bit for bit
                plain = args[:args.index("--val-sample-every")] + ["-o", os.path.join(d, "plain.safetensors")]
                train.main(plain)
                train.main(plain[:-1] + [os.path.join(d, "sampled.safetensors"), "--val-sample-every", "1"])
            with open(log, newline="") as f:
                rows = list(csv.DictReader(f))
            a, _, _ = mdmp_ref.load_model(os.path.join(d, "plain.safetensors"))
            b, _, _ = mdmp_ref.load_model(os.path.join(d, "sampled.safetensors"))
            for (k, va), vb in zip(a.state_dict().items(), b.state_dict().values()):
                self.assertTrue(torch.equal(va, vb), k)
        # the first step, every 2nd, and the last one
        self.assertEqual([r["val_sampled_mm"] != "" for r in rows], [True, True, False, True, True])
        for r in rows:
            if r["val_sampled_mm"]:
                self.assertTrue(0 < float(r["val_sampled_mm"]) < 1e5 and 0 < float(r["val_sampled_local_mm"]) < 1e5, r)
        self.assertIn("val sampled", printed.getvalue())
        self.assertIn("the last observed pose held scores", printed.getvalue())


if __name__ == "__main__":
    unittest.main()
