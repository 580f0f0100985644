"""Tests of the trainer (tools/train/train.py): the loss weighting, the learning-rate schedule, and a
tiny end-to-end run on synthetic features that is then fine-tuned with --init."""

import contextlib
import io
import json
import os
import sys
import tempfile
import types
import unittest

import numpy as np
import torch

import _common

sys.path.insert(0, os.path.join(_common.TOOLS, "train"))
sys.path.insert(0, os.path.join(_common.TOOLS, "text"))
import diffusion_ref  # noqa: E402
import humanml_ref  # noqa: E402
import mdmp_ref  # noqa: E402
import train  # noqa: E402
import windows  # noqa: E402

torch.set_num_threads(min(2, os.cpu_count() or 1))


class Zero(torch.nn.Module):
    """Predicts x0 = 0, so the loss is the (weighted) mean square of x0 itself."""

    def forward(self, xt, t, x0, te, keep):
        return torch.zeros(xt.shape[0], xt.shape[1], 263)


class Loss(unittest.TestCase):
    def setUp(self):
        g = torch.Generator().manual_seed(3)
        self.x0 = torch.randn(2, 5, 263, generator=g)
        self.mask = torch.tensor([[1, 1, 1, 0, 0], [1, 1, 1, 1, 1]], dtype=torch.float32)
        cfg = {"diffusion_steps": 50, "noise_schedule": "cosine", "learned_variance": False, "n_feats": 263}
        self.diff = diffusion_ref.Diffusion(cfg)
        self.t = torch.tensor([0, 10])
        self.noise = torch.zeros_like(self.x0)

    def run_loss(self, w):
        return train.losses(Zero(), self.diff, self.diff.schedule, self.x0, self.mask, None, None, self.t, self.noise, 0, root_weight=w)

    def test_plain_mse_over_valid_frames(self):
        fit, mse, _ = self.run_loss(1.0)
        x, m = self.x0.numpy().astype(np.float64), self.mask.numpy().astype(bool)
        want = (x[m] ** 2).mean()
        self.assertAlmostEqual(float(mse), want, places=5)
        self.assertAlmostEqual(float(fit), want, places=5)

    def test_root_weight(self):
        fit, mse, _ = self.run_loss(25.0)
        x, m = self.x0.numpy().astype(np.float64), self.mask.numpy().astype(bool)
        sq = x[m] ** 2                                      # [valid frames, 263]
        w = np.ones(263)
        w[:4] = 25.0
        self.assertAlmostEqual(float(fit), (sq * w).sum() / (len(sq) * w.sum()), places=5)
        self.assertAlmostEqual(float(mse), sq.mean(), places=5)  # the logged MSE stays unweighted


class Bf16(unittest.TestCase):
    def test_autocast_changes_the_rounding_not_the_loss(self):
        a = types.SimpleNamespace(frames=24, latent=32, layers=1, heads=4, ff=64, lv=1, cond_mask_prob=0.1, prefix=8, guidance=1.0, name="t")
        cfg = train.make_config(a)
        model = mdmp_ref.build_model(cfg, seed=4)
        diff = diffusion_ref.Diffusion(cfg)
        g = torch.Generator().manual_seed(5)
        x0, te = torch.randn(3, 24, 263, generator=g), torch.randn(3, 100, generator=g)
        noise = torch.randn(x0.shape, generator=g)
        mask, keep, t = torch.ones(3, 24), torch.ones(3), torch.tensor([0, 20, 49])
        grads = []
        for bf16 in (False, True):
            model.zero_grad()
            loss, mse, vb = train.losses(model, diff, diff.schedule, x0, mask, te, keep, t, noise, 1, bf16=bf16)
            self.assertEqual(loss.dtype, torch.float32)
            loss.backward()
            grads.append((float(loss), torch.cat([p.grad.flatten() for p in model.parameters()])))
        (l32, g32), (l16, g16) = grads
        self.assertNotEqual(l32, l16)  # the products really ran in bf16 (8-bit mantissa)
        self.assertAlmostEqual(l16 / l32, 1.0, delta=0.02)
        self.assertGreater(float(torch.nn.functional.cosine_similarity(g32, g16, dim=0)), 0.99)


class VelocityLoss(unittest.TestCase):
    def test_zero_for_the_same_motion_shifted(self):
        # A constant offset changes no frame-to-frame step: no velocity loss, whatever the MSE.
        x0 = torch.randn(2, 6, 263, generator=torch.Generator().manual_seed(1))
        mask = torch.ones(2, 6)
        self.assertAlmostEqual(float(train.velocity_loss(x0, x0 + 0.7, mask, 3, 10.0)), 0.0, places=6)

    def test_valid_pairs_and_the_boundary_weight(self):
        g = torch.Generator().manual_seed(2)
        x0, x0_hat = torch.randn(1, 5, 263, generator=g), torch.randn(1, 5, 263, generator=g)
        mask = torch.tensor([[1, 1, 1, 1, 0]], dtype=torch.float32)  # the last frame is padding
        d = ((x0[:, 1:] - x0[:, :-1]) - (x0_hat[:, 1:] - x0_hat[:, :-1]))[0, :, 3:193].numpy().astype(np.float64) ** 2
        w = np.array([1.0, 1.0, 4.0, 0.0])  # pair (2, 3) meets the prefix of 3 frames; pair (3, 4) reaches padding
        want = (d * w[:, None]).sum() / (w.sum() * d.shape[1])
        self.assertAlmostEqual(float(train.velocity_loss(x0, x0_hat, mask, 3, 4.0)), want, places=5)


class PositionLoss(unittest.TestCase):
    def features(self):
        import humanml_ref
        return torch.from_numpy(humanml_ref.features_from_positions(humanml_ref.synthetic_walk(T=40)).astype(np.float32))[None]

    def test_the_differentiable_recovery_matches_the_float64_one(self):
        import humanml_ref
        f = self.features()
        np.testing.assert_allclose(humanml_ref.recover_from_ric_torch(f).numpy(), humanml_ref.recover_from_ric_np(f.numpy()), atol=2e-5)

    def test_the_prediction_of_the_prefix_does_not_count(self):
        f = self.features()
        mean, std = torch.zeros(263), torch.ones(263)
        wrong_prefix = f.clone()
        wrong_prefix[:, :10] += 0.5
        self.assertEqual(float(train.position_loss(f, wrong_prefix, torch.ones(1, f.shape[1]), 10, mean, std)), 0.0)

    def test_a_turn_after_the_prefix_moves_the_future_in_metres(self):
        # A yaw velocity of 0.1 rad for one frame after the prefix turns every later frame about the root:
        # the loss is the mean squared distance over joints and the valid later frames, with the root
        # integrated across the join.
        f = self.features()
        mean, std = torch.zeros(263), torch.ones(263)
        turned = f.clone()
        turned[:, 12, 0] += 0.1
        mask = torch.ones(1, f.shape[1])
        mask[:, 35:] = 0
        got = float(train.position_loss(f, turned, mask, 10, mean, std))
        a = humanml_ref.recover_from_ric_torch(f)[0, 10:35]
        b = humanml_ref.recover_from_ric_torch(turned)[0, 10:35]
        want = float(((a - b) ** 2).sum(-1).mean())
        self.assertAlmostEqual(got, want, places=6)
        self.assertGreater(got, 1e-3)
        # and it is differentiable with respect to the prediction
        x = turned.clone().requires_grad_(True)
        train.position_loss(f, x, mask, 10, mean, std).backward()
        self.assertGreater(float(x.grad[:, 12, 0].abs()), 0.0)
        self.assertEqual(float(x.grad[:, :10].abs().sum()), 0.0)


class Schedule(unittest.TestCase):
    def test_warmup_then_cosine_to_ten_percent(self):
        a = types.SimpleNamespace(lr=1e-3, warmup=10, max_steps=110)
        self.assertAlmostEqual(train.learning_rate(a, 0), 1e-4)
        self.assertAlmostEqual(train.learning_rate(a, 9), 1e-3)
        self.assertAlmostEqual(train.learning_rate(a, 10), 1e-3)
        self.assertAlmostEqual(train.learning_rate(a, 60), 1e-3 * (0.1 + 0.45))
        self.assertAlmostEqual(train.learning_rate(a, 110), 1e-4)
        self.assertAlmostEqual(train.learning_rate(a, 500), 1e-4)


class Arguments(unittest.TestCase):
    def test_resume_and_init_exclude_each_other(self):
        err = io.StringIO()
        with contextlib.redirect_stderr(err), self.assertRaises(SystemExit) as e:
            train.main(["--data", "none.npz", "-o", "none.safetensors", "--resume", "a.pt", "--init", "b.pt"])
        self.assertEqual(e.exception.code, 2)
        self.assertIn("give one of them", err.getvalue())

    def test_dropout_out_of_range_is_a_usage_error(self):
        for bad in ("1", "-0.1"):
            err = io.StringIO()
            with contextlib.redirect_stderr(err), self.assertRaises(SystemExit) as e:
                train.main(["--data", "none.npz", "-o", "none.safetensors", "--dropout", bad])
            self.assertEqual(e.exception.code, 2)
            self.assertIn("--dropout: must be in [0, 1)", err.getvalue())


class Dropout(unittest.TestCase):
    def test_every_dropout_layer_takes_the_rate_and_the_weights_do_not_change(self):
        cfg = _common.tiny()
        a, b = mdmp_ref.build_model(cfg, seed=3), mdmp_ref.build_model(cfg, seed=3, dropout=0.3)
        rates = [m.p for m in b.modules() if isinstance(m, torch.nn.Dropout)]
        self.assertEqual(len(rates), 1 + 3 * cfg["num_layers"])  # the positional encoding, 3 per layer
        self.assertEqual(set(rates), {0.3})
        self.assertEqual({m.p for m in a.modules() if isinstance(m, torch.nn.Dropout)}, {0.1})
        for (ka, va), (kb, vb) in zip(a.state_dict().items(), b.state_dict().items()):
            self.assertEqual(ka, kb)
            self.assertTrue(torch.equal(va, vb), ka)


def synthetic_corpus(path, clips=6, frames=40):
    rng = np.random.default_rng(0)
    feats = rng.standard_normal((clips * frames, 263)).astype(np.float32)
    np.savez(path, features=feats, offsets=np.arange(clips + 1) * frames,
             split=np.array(["train"] * (clips - 2) + ["val"] * 2), text=np.array(["a person walks forward"] * clips),
             id=np.array(["c%d" % k for k in range(clips)]), mean=np.zeros(263, np.float32), std=np.ones(263, np.float32))


def batch_normalised_each_time(data, clips, p, frames, rng, B):
    """The trainer's batch before the clips were normalised at load: the reference for its windows."""
    off = data["offsets"]
    x = np.zeros((B, frames, 263), np.float32)
    mask = np.zeros((B, frames), np.float32)
    for b, k in enumerate(rng.choice(clips, size=B, p=p)):
        n = off[k + 1] - off[k]
        s = rng.integers(0, n - frames + 1) if n > frames else 0
        m = min(n, frames)
        x[b, :m] = (data["features"][off[k] + s:off[k] + s + m] - data["mean"]) / data["std"]
        mask[b, :m] = 1
    return x, mask


class Batches(unittest.TestCase):
    def test_the_windows_of_each_seed_are_as_before_bit_for_bit(self):
        rng = np.random.default_rng(4)
        lengths = [70, 25, 120, 28, 90, 33]  # clip 5 is shorter than a window (padded, masked), clip 3 than the minimum
        off = np.concatenate([[0], np.cumsum(lengths)])
        data = {"features": (rng.standard_normal((off[-1], 263)) * 3 + 1).astype(np.float32), "offsets": off,
                "split": np.array(["train", "val", "train", "train", "val", "train"]), "text": np.array(["a person walks"] * 6),
                "mean": rng.standard_normal(263).astype(np.float32), "std": (rng.random(263) + 0.5).astype(np.float32)}
        enc = ({"a": 0, "person": 1, "walks": 2}, np.ones(3, np.float32), np.eye(3, 100, dtype=np.float32), 100)
        w = windows.Windows(data, "train", 64, 30, enc, np.random.default_rng(9))
        self.assertEqual(w.clips, [0, 2, 5])
        ref_rng = np.random.default_rng(9)
        padded = 0
        for _ in range(3):
            x, mask, te = w.batch(16)
            rx, rmask = batch_normalised_each_time(data, w.clips, w.p, 64, ref_rng, 16)
            np.testing.assert_array_equal(x.numpy(), rx)
            np.testing.assert_array_equal(mask.numpy(), rmask)
            padded += int((mask.numpy().sum(1) == 33).sum())
        self.assertGreater(padded, 0)
        self.assertEqual(x.dtype, torch.float32)


def tiny_run(data):
    """train.py's arguments for a toy network on synthetic_corpus(data)."""
    return ["--data", data, "--frames", "32", "--prefix", "8", "--latent", "32", "--layers", "1", "--heads", "4", "--ff", "64",
            "--batch", "4", "--val-every", "1", "--minutes", "5"]


class Mirror(unittest.TestCase):
    def test_mirror_twice_is_identity_and_features_agree(self):
        import humanml_ref
        import prepare_cmu22
        clip = humanml_ref.synthetic_walk(T=40)
        np.testing.assert_array_equal(prepare_cmu22.mirrored(prepare_cmu22.mirrored(clip)), clip)
        m = prepare_cmu22.mirrored(clip)
        self.assertTrue(np.allclose(m[:, 1, 0], -clip[:, 2, 0]))  # the new left hip is the old right one, mirrored
        # Recovering the mirrored clip's features gives the mirror of the recovered original.
        a = humanml_ref.recover_from_ric_np(humanml_ref.features_from_positions(clip))
        b = humanml_ref.recover_from_ric_np(humanml_ref.features_from_positions(m))
        np.testing.assert_allclose(prepare_cmu22.mirrored(a), b, atol=1e-5)
        self.assertEqual(prepare_cmu22.mirrored_text("veer left, then Right"), "veer right, then Left")


class Speed(unittest.TestCase):
    def test_resampling_keeps_frames_and_scales_velocities(self):
        import prepare_cmu22
        rng = np.random.default_rng(3)
        clip = rng.standard_normal((41, 22, 3)).astype(np.float32)
        np.testing.assert_array_equal(prepare_cmu22.resampled(clip, 1.0), clip)
        np.testing.assert_array_equal(prepare_cmu22.resampled(clip, 2.0), clip[::2])
        slow = prepare_cmu22.resampled(clip, 0.5)
        self.assertEqual(len(slow), 81)
        np.testing.assert_array_equal(slow[::2], clip)
        np.testing.assert_allclose(slow[1::2], (clip[:-1] + clip[1:]) / 2, atol=1e-6)
        # A joint moving at constant velocity moves 1.25x as far per frame, ending inside the clip.
        line = (np.arange(41, dtype=np.float32)[:, None, None] * np.array([0.01, 0, 0.02], np.float32)).repeat(22, 1)
        fast = prepare_cmu22.resampled(line, 1.25)
        self.assertEqual(len(fast), 33)
        np.testing.assert_allclose(np.diff(fast, axis=0), 1.25 * np.diff(line, axis=0)[:32], atol=1e-6)
        with self.assertRaises(ValueError):
            prepare_cmu22.resampled(clip, 0.0)

    def test_speeds_add_train_clips_only(self):
        import prepare_cmu22
        from test_pack_corpus import make_corpus
        with tempfile.TemporaryDirectory() as t:
            make_corpus(t, steps_mm=10, clips=(60, 70))
            with open(os.path.join(t, "index.json"), encoding="utf-8") as f:
                index = json.load(f)
            index[1]["split"] = "val"
            with open(os.path.join(t, "index.json"), "w", encoding="utf-8") as f:
                json.dump(index, f)
            out = os.path.join(t, "f.npz")
            with contextlib.redirect_stdout(io.StringIO()):
                prepare_cmu22.main(["--corpus", t, "--mirror", "--speeds", "0.8,1.25", "-o", out])
            with np.load(out) as z:
                ids, split, off = list(z["id"]), list(z["split"]), z["offsets"]
            self.assertEqual(ids, ["c0", "c0_M", "c0_S0.8", "c0_M_S0.8", "c0_S1.25", "c0_M_S1.25", "c1"])
            self.assertEqual(split, ["train"] * 6 + ["val"])
            # features have one frame fewer than positions: 60 frames at 0.8x -> 74, at 1.25x -> 48
            self.assertEqual(list(np.diff(off)), [59, 59, 73, 73, 47, 47, 69])
            for bad in ("0.8,x", "0"):
                with self.assertRaises(SystemExit), contextlib.redirect_stderr(io.StringIO()):
                    prepare_cmu22.main(["--corpus", t, "--speeds", bad, "-o", out])


class EndToEnd(unittest.TestCase):
    def test_train_then_fine_tune_from_init(self):
        with tempfile.TemporaryDirectory() as d:
            data = os.path.join(d, "c.npz")
            synthetic_corpus(data)
            small = tiny_run(data)
            ck, first, second = (os.path.join(d, n) for n in ("ck.pt", "a.safetensors", "b.safetensors"))
            with contextlib.redirect_stdout(io.StringIO()):
                train.main(small + ["--max-steps", "3", "--warmup", "1", "--checkpoint", ck, "-o", first, "--log", os.path.join(d, "a.csv")])
                self.assertEqual(torch.load(ck)["step"], 3)
                # A vanishing learning rate: the fine-tuned weights are the checkpoint's.
                train.main(small + ["--init", ck, "--lr", "1e-30", "--stop-after", "1", "--root-weight", "25", "-o", second])
            ma, cfg, _ = mdmp_ref.load_model(first)
            mb, _, _ = mdmp_ref.load_model(second)
            self.assertEqual(cfg["n_frames"], 32)
            for (ka, va), (kb, vb) in zip(ma.state_dict().items(), mb.state_dict().items()):
                self.assertEqual(ka, kb)
                torch.testing.assert_close(va, vb, rtol=0, atol=1e-6)
            # --init-model: a model file's weights (and normalisation), EMA on, velocity loss on.
            third = os.path.join(d, "c.safetensors")
            with contextlib.redirect_stdout(io.StringIO()):
                train.main(small + ["--init-model", first, "--lr", "1e-30", "--stop-after", "2", "--ema", "0.99", "--vel-weight", "1",
                                    "--boundary-weight", "10", "--pos-weight", "1", "-o", third])
            mc, _, _ = mdmp_ref.load_model(third)
            for va, vc in zip(ma.state_dict().values(), mc.state_dict().values()):
                torch.testing.assert_close(va, vc, rtol=0, atol=1e-6)
            # and a fresh model (same seed) is not: --init really loaded the trained weights
            fresh = mdmp_ref.build_model(cfg, seed=10)
            diff = max(float((p - q).abs().max()) for p, q in zip(fresh.state_dict().values(), ma.state_dict().values()))
            self.assertGreater(diff, 1e-5)


class GeometricFrom(unittest.TestCase):
    def test_the_plain_mse_until_the_step_then_the_geometric_losses(self):
        with tempfile.TemporaryDirectory() as d:
            data = os.path.join(d, "c.npz")
            synthetic_corpus(data)
            small = tiny_run(data) + ["--warmup", "1", "--max-steps", "4", "-o", os.path.join(d, "m.safetensors")]
            geometric = ["--vel-weight", "1", "--boundary-weight", "10", "--pos-weight", "1"]

            def losses_of(extra):
                log = os.path.join(d, "loss.csv")
                with contextlib.redirect_stdout(io.StringIO()):
                    train.main(small + extra + ["--log", log])
                with open(log) as f:
                    return [float(r.split(",")[2]) for r in f.read().splitlines()[1:]]

            plain, always, later = losses_of([]), losses_of(geometric), losses_of(geometric + ["--geometric-from", "3"])
            self.assertEqual(len(later), 4)
            self.assertEqual(later[:2], plain[:2])  # the same data, noise and weights: bit for bit the plain run
            self.assertNotEqual(always[0], plain[0])  # the geometric losses add to the loss ...
            self.assertGreater(abs(later[2] - plain[2]), 1e-4)  # ... and count from step 3 on


class Resume(unittest.TestCase):
    def test_resume_continues_the_checkpoint_and_bad_checkpoints_fail_in_one_line(self):
        with tempfile.TemporaryDirectory() as d:
            data = os.path.join(d, "c.npz")
            synthetic_corpus(data)
            small = tiny_run(data) + ["--warmup", "1"]
            ck, out = os.path.join(d, "ck.pt"), os.path.join(d, "m.safetensors")
            with contextlib.redirect_stdout(io.StringIO()):
                train.main(small + ["--max-steps", "4", "--stop-after", "2", "--checkpoint", ck, "-o", out])
            at2 = torch.load(ck)
            self.assertEqual(at2["step"], 2)
            printed = io.StringIO()
            with contextlib.redirect_stdout(printed):
                # the schedule's learning rate is the arguments': a vanishing one keeps the checkpoint's weights
                train.main(small + ["--max-steps", "4", "--lr", "1e-30", "--resume", ck, "--checkpoint", ck, "-o", out,
                                    "--log", os.path.join(d, "resumed.csv")])
            self.assertIn("resumed from %s at step 2" % ck, printed.getvalue())
            with open(os.path.join(d, "resumed.csv")) as f:  # a new log starts with its header, then steps 3 and 4
                rows = [r.split(",")[0] for r in f.read().splitlines()]
            self.assertEqual(rows, ["step", "3", "4"])
            at4 = torch.load(ck)
            self.assertEqual(at4["step"], 4)
            self.assertEqual(max(int(v["step"]) for v in at4["opt"]["state"].values()), 4)  # Adam's state carried on
            resumed, _, _ = mdmp_ref.load_model(out)
            for k, v in resumed.state_dict().items():
                torch.testing.assert_close(v, at2["model"][k], rtol=0, atol=1e-6)

            garbage, partial = os.path.join(d, "garbage.pt"), os.path.join(d, "partial.pt")
            with open(garbage, "wb") as f:
                f.write(b"not a checkpoint" * 10)
            torch.save({"model": at2["model"], "step": 2}, partial)
            for path, flag, why in ((garbage, "--resume", "not a training checkpoint ("), (partial, "--resume", "(no opt)"),
                                    (os.path.join(d, "none.pt"), "--init", "no such file")):
                with self.assertRaises(SystemExit) as e, contextlib.redirect_stdout(io.StringIO()):
                    train.main(small + [flag, path, "-o", out])
                msg = str(e.exception.code)
                self.assertTrue(msg.startswith("train: error: %s: " % path), msg)
                self.assertIn(why, msg)
                self.assertNotIn("\n", msg)


if __name__ == "__main__":
    unittest.main()
