"""Tests of tools/train/average_weights.py: the averaged tensors against an independent sum in
torch, a model averaged with itself computing what it computed, and the refusals."""

import os
import subprocess
import tempfile
import unittest

import numpy as np
import torch

import _common

import mdmp_format
import mdmp_ref

TOOL = os.path.join(_common.TOOLS, "train", "average_weights.py")


def run(*args):
    return subprocess.run([_common.PYTHON, TOOL] + list(args), capture_output=True, text=True)


class AverageWeights(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.config = _common.tiny(name="a")
        self.mean = np.linspace(-1, 1, 12).astype(np.float32)
        self.std = np.linspace(0.5, 2, 12).astype(np.float32)
        self.a = self.write("a.safetensors", seed=1)
        self.b = self.write("b.safetensors", seed=2, name="b", guidance=1.0)

    def tearDown(self):
        self.tmp.cleanup()

    def path(self, name):
        return os.path.join(self.tmp.name, name)

    def write(self, file, seed, mean=None, **config):
        config = _common.tiny(**dict(self.config, **config))
        model = mdmp_ref.build_model(config, seed=seed, perturb=True)
        mdmp_ref.save_model(self.path(file), model, config, self.mean if mean is None else mean, self.std)
        return self.path(file)

    def test_the_average_is_the_weighted_sum_of_every_learned_tensor(self):
        out = self.path("avg.safetensors")
        r = run(self.a, self.b, "--weights", "0.25", "0.75", "-o", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        config, got = mdmp_format.read_model(out)
        ma, _, _ = mdmp_ref.load_model(self.a)
        mb, _, _ = mdmp_ref.load_model(self.b)
        pa, pb = dict(ma.named_parameters()), dict(mb.named_parameters())
        first = ma.model_tensors()
        self.assertGreater(len(pa), 10)
        # Independent of the tool: torch's parameters of both models, summed in float64.
        avg = mdmp_ref.load_model(self.a)[0]
        with torch.no_grad():
            for name, p in avg.named_parameters():
                p.copy_((0.25 * pa[name].double() + 0.75 * pb[name].double()).float())
        want = avg.model_tensors()
        self.assertEqual(set(got) - {"normalization.mean", "normalization.std"}, set(want))
        for name, arr in want.items():
            np.testing.assert_array_equal(got[name], arr, err_msg=name)
        differs = [n for n in want if n != "sequence_pos_encoder.pe" and not np.array_equal(got[n], first[n])]
        self.assertGreater(len(differs), 10)
        np.testing.assert_array_equal(got["normalization.mean"], self.mean)
        self.assertEqual(config["name"], "a")  # the first file's config
        self.assertEqual(config["guidance"], self.config["guidance"])

    def test_a_model_averaged_with_itself_computes_what_it_computed(self):
        out = self.path("self.safetensors")
        self.assertEqual(run(self.a, self.a, "--weights", "0.3", "0.7", "-o", out, "--name", "again").returncode, 0)
        m0, _, _ = mdmp_ref.load_model(self.a)
        m1, config, _ = mdmp_ref.load_model(out)
        self.assertEqual(config["name"], "again")
        g = torch.Generator().manual_seed(3)
        x = torch.randn(2, 24, 12, generator=g)
        t = torch.tensor([3, 40])
        with torch.no_grad():
            np.testing.assert_allclose(m1(x, t, x, None, None).numpy(), m0(x, t, x, None, None).numpy(), rtol=0, atol=1e-6)

    def test_files_of_another_lineage_or_shape_are_refused_with_the_field(self):
        other_norm = self.write("n.safetensors", seed=3, mean=self.mean + 1)
        wider = self.write("w.safetensors", seed=3, latent_dim=64)
        out = self.path("never.safetensors")
        for path, field in ((other_norm, "normalization.mean"), (wider, "latent_dim")):
            r = run(self.a, path, "--weights", "0.5", "0.5", "-o", out)
            self.assertEqual(r.returncode, 1, r.stderr)
            self.assertIn(path, r.stderr)
            self.assertIn(field, r.stderr)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        self.assertFalse(os.path.exists(out))

    def test_bad_weights_missing_files_and_usage(self):
        out = self.path("never.safetensors")
        for weights in (["0.5", "0.6"], ["1.5", "-0.5"], ["nan", "1"], ["1"]):
            r = run(self.a, self.b, "--weights", *weights, "-o", out)
            self.assertEqual(r.returncode, 1, (weights, r.stderr))
            self.assertIn("weights", r.stderr)
        r = run(self.a, self.path("missing.safetensors"), "--weights", "0.5", "0.5", "-o", out)
        self.assertEqual(r.returncode, 1)
        self.assertIn("missing.safetensors", r.stderr)
        corrupt = self.path("corrupt.safetensors")
        with open(corrupt, "wb") as f:
            f.write(b"\x10\x00\x00\x00\x00\x00\x00\x00{not json")
        r = run(self.a, corrupt, "--weights", "0.5", "0.5", "-o", out)
        self.assertEqual(r.returncode, 1)
        self.assertIn("corrupt.safetensors", r.stderr)
        self.assertEqual(run(self.a, "-o", out).returncode, 2)  # no --weights
        self.assertFalse(os.path.exists(out))


if __name__ == "__main__":
    unittest.main()
