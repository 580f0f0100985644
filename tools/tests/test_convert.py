"""Tests of tools/convert_checkpoint.py with fake upstream checkpoints
(tools/reference/make_upstream_checkpoint.py)."""

import collections
import contextlib
import io
import json
import os
import shutil
import subprocess
import tempfile
import unittest

import numpy as np
import torch

import _common

import mdmp_format
import mdmp_ref
import make_upstream_checkpoint

CONVERTER = os.path.join(_common.TOOLS, "convert_checkpoint.py")
CKPT = "model000000100.pt"


def make_dir(path, *flags):
    with contextlib.redirect_stdout(io.StringIO()):
        make_upstream_checkpoint.main(["--out", path, "--small"] + list(flags))
    return path


def run_convert(ckpt, out, *extra, mean=True, std=True):
    d = os.path.dirname(ckpt)
    cmd = [_common.PYTHON, CONVERTER, ckpt, "-o", out]
    if mean:
        cmd += ["--mean", os.path.join(d, "Mean.npy")]
    if std:
        cmd += ["--std", os.path.join(d, "Std.npy")]
    cmd += list(extra)
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def forward_of(model, cfg, seed=0):
    rng = np.random.default_rng(seed)
    B, N, F = 3, cfg["n_frames"], cfg["n_feats"]
    x = rng.standard_normal((B, N, F)).astype(np.float32)
    motion = rng.standard_normal((B, N, F)).astype(np.float32)
    text = rng.standard_normal((B, 512)).astype(np.float32)
    t = np.array([0, 17, 49], np.int64)
    return mdmp_ref.run_forward(model, x, t, motion, text, np.ones(B, np.float32))


class ConvertTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        torch.set_num_threads(min(2, os.cpu_count() or 1))
        cls.tmp = tempfile.TemporaryDirectory()
        cls.plain = make_dir(os.path.join(cls.tmp.name, "plain"))
        cls.lv = make_dir(os.path.join(cls.tmp.name, "lv"), "--lv", "--seed", "3")
        cls.clip = make_dir(os.path.join(cls.tmp.name, "clip"), "--with-clip-keys")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def outdir(self):
        d = tempfile.mkdtemp(dir=self.tmp.name)
        self.addCleanup(shutil.rmtree, d, True)
        return d

    # ---- the fake upstream files -------------------------------------------------

    def test_fake_checkpoint_is_upstream_like(self):
        sd = torch.load(os.path.join(self.plain, CKPT), map_location="cpu")
        self.assertIsInstance(sd, collections.OrderedDict)
        self.assertEqual(tuple(sd["sequence_pos_encoder.pe"].shape), (5000, 1, 64))
        self.assertTrue(torch.equal(sd["sequence_pos_encoder.pe"], sd["embed_timestep.sequence_pos_encoder.pe"]))
        self.assertFalse(any(k.startswith("clip_model.") for k in sd))
        self.assertEqual(tuple(sd["embed_text.weight"].shape), (64, 512))
        self.assertEqual(tuple(sd["output_process.poseFinal.bias"].shape), (263,))
        self.assertEqual(tuple(sd["input_process.poseEmbedding.att"].shape), (196, 196))
        self.assertEqual(len(sd), 3 + 1 + 2 * 12 + 1 + 4 + 2 + 3)
        with open(os.path.join(self.plain, "args.json")) as f:
            a = json.load(f)
        for k in ("dataset", "arch", "layers", "latent_dim", "cond_mask_prob", "use_gcn", "emb_motion_len",
                  "diffusion_steps", "noise_schedule", "sigma_small", "lambda_vel", "lambda_rcxyz",
                  "lambda_fc", "batch_size", "seed"):
            self.assertIn(k, a)
        std = np.load(os.path.join(self.plain, "Std.npy"))
        self.assertEqual((std.dtype, std.shape), (np.float32, (263,)))
        self.assertTrue(np.all(std > 0))
        sd = torch.load(os.path.join(self.clip, CKPT), map_location="cpu")
        self.assertTrue(any(k.startswith("clip_model.") for k in sd))

    # ---- successful conversions ----------------------------------------------------

    def check_round_trip(self, folder, lv):
        out = os.path.join(self.outdir(), "m.safetensors")
        r = run_convert(os.path.join(folder, CKPT), out, "--name", "rt")
        self.assertEqual(r.returncode, 0, r.stderr)
        config, tensors = mdmp_format.read_model(out)
        self.assertEqual(config["learned_variance"], lv)
        self.assertEqual((config["n_feats"], config["n_frames"], config["latent_dim"], config["num_layers"],
                          config["num_heads"], config["ff_size"]), (263, 196, 64, 2, 4, 1024))
        self.assertEqual(config["representation"], "hml_vec")
        self.assertTrue(config["text_always_masked"])
        self.assertEqual((config["cond_mode"], config["text_embed_dim"], config["text_encoder"]),
                         ("text", 512, "clip-vit-b32"))
        self.assertEqual((config["prefix_frames"], config["diffusion_steps"], config["noise_schedule"]),
                         (50, 50, "cosine"))
        self.assertEqual((config["guidance"], config["fps"], config["name"]), (2.5, 20.0, "rt"))
        self.assertEqual(tensors["sequence_pos_encoder.pe"].shape, (197, 1, 64))
        self.assertNotIn("embed_timestep.sequence_pos_encoder.pe", tensors)
        np.testing.assert_array_equal(tensors["normalization.mean"], np.load(os.path.join(folder, "Mean.npy")))
        np.testing.assert_array_equal(tensors["normalization.std"], np.load(os.path.join(folder, "Std.npy")))
        # the converted file computes exactly what the original state_dict computes
        sd = torch.load(os.path.join(folder, CKPT), map_location="cpu")
        orig = mdmp_ref.MDMPRef(config, pe_rows=5000)
        orig.load_state_dict(sd, strict=True)
        orig.eval()
        conv, _, _ = mdmp_ref.load_model(out)
        a = forward_of(orig, config)
        b = forward_of(conv, config)
        self.assertEqual(a["out"].shape, (3, 196, 526 if lv else 263))
        for k in a:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)
        for k, v in sd.items():
            if k != "embed_timestep.sequence_pos_encoder.pe":
                want = v.numpy()[:197] if k == "sequence_pos_encoder.pe" else v.numpy()
                np.testing.assert_array_equal(tensors[k], want, err_msg=k)
        return out

    def test_round_trip(self):
        self.check_round_trip(self.plain, lv=False)

    def test_round_trip_lv(self):
        self.check_round_trip(self.lv, lv=True)

    def test_clip_keys_dropped(self):
        out = os.path.join(self.outdir(), "m.safetensors")
        r = run_convert(os.path.join(self.clip, CKPT), out)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("dropped 4 clip_model.* tensors", r.stderr)
        tensors, _ = mdmp_format.read_safetensors(out)
        self.assertFalse(any(k.startswith("clip_model.") for k in tensors))
        ref, _ = mdmp_format.read_safetensors(self.convert_plain())
        self.assertEqual(set(tensors), set(ref))
        for k in ref:
            np.testing.assert_array_equal(tensors[k], ref[k], err_msg=k)

    def convert_plain(self):
        out = os.path.join(self.outdir(), "plain.safetensors")
        r = run_convert(os.path.join(self.plain, CKPT), out)
        self.assertEqual(r.returncode, 0, r.stderr)
        return out

    # ---- refusals ----------------------------------------------------------------------

    def refuse(self, mutate=None, expect=(), folder=None, **kw):
        """Copy the plain folder, apply ``mutate(state_dict, folder)``, convert, and check the
        refusal: exit 1, one line on stderr naming the file and ``expect``, no output file."""
        d = self.outdir()
        src = folder or self.plain
        for f in os.listdir(src):
            shutil.copy(os.path.join(src, f), d)
        ckpt = os.path.join(d, CKPT)
        if mutate is not None:
            sd = torch.load(ckpt, map_location="cpu")
            res = mutate(sd, d)
            if res is not None:
                sd = res
            if sd is not False:
                torch.save(sd, ckpt)
        outdir = os.path.join(d, "out")
        os.mkdir(outdir)
        out = os.path.join(outdir, "m.safetensors")
        r = run_convert(ckpt, out, **kw)
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        lines = [l for l in r.stderr.splitlines() if l.strip()]
        err = [l for l in lines if "error" in l]
        self.assertEqual(len(err), 1, r.stderr)
        for e in expect:
            self.assertIn(e, err[0])
        self.assertEqual(os.listdir(outdir), [])  # nothing written, no temporary left
        return err[0]

    def test_refuse_missing_key(self):
        def m(sd, d):
            del sd["embed_timestep.time_embed.2.bias"]
        self.refuse(m, [CKPT, "embed_timestep.time_embed.2.bias", "missing"])

    def test_refuse_missing_layer_key(self):
        def m(sd, d):
            del sd["seqTransEncoder.layers.1.norm2.weight"]
        self.refuse(m, [CKPT, "seqTransEncoder.layers.1.norm2.weight", "missing"])

    def test_refuse_wrong_shape(self):
        def m(sd, d):
            sd["seqTransEncoder.layers.1.linear1.weight"] = torch.zeros(1000, 64)
        self.refuse(m, [CKPT, "seqTransEncoder.layers.1.linear1.weight", "shape"])

    def test_refuse_bad_output_width(self):
        def m(sd, d):
            sd["output_process.poseFinal.bias"] = torch.zeros(300)
        self.refuse(m, [CKPT, "output_process.poseFinal.bias"])

    def test_refuse_unknown_key(self):
        def m(sd, d):
            sd["seqTransEncoder.norm.weight"] = torch.ones(64)
        self.refuse(m, [CKPT, "seqTransEncoder.norm.weight", "unknown key"])

    def test_refuse_nan(self):
        def m(sd, d):
            sd["seqTransEncoder.layers.0.linear2.weight"][3, 5] = float("nan")
        self.refuse(m, [CKPT, "seqTransEncoder.layers.0.linear2.weight", "NaN"])

    def test_refuse_dtype(self):
        def m(sd, d):
            sd["embed_text.bias"] = sd["embed_text.bias"].double()
        self.refuse(m, [CKPT, "embed_text.bias", "float64"])

    def test_refuse_pe_copies_differ(self):
        def m(sd, d):
            sd["embed_timestep.sequence_pos_encoder.pe"] = sd["sequence_pos_encoder.pe"].clone()
            sd["embed_timestep.sequence_pos_encoder.pe"][10, 0, 3] += 1.0
        self.refuse(m, [CKPT, "embed_timestep.sequence_pos_encoder.pe", "differs"])

    def test_refuse_layers_mismatch(self):
        def m(sd, d):
            p = os.path.join(d, "args.json")
            with open(p) as f:
                a = json.load(f)
            a["layers"] = 8
            with open(p, "w") as f:
                json.dump(a, f)
            return False
        self.refuse(m, [CKPT, "seqTransEncoder.layers", "args.json"])

    def test_refuse_missing_mean(self):
        self.refuse(None, ["--mean"], mean=False)

    def test_refuse_bad_std(self):
        def m(sd, d):
            s = np.load(os.path.join(d, "Std.npy"))
            s[7] = 0.0
            np.save(os.path.join(d, "Std.npy"), s)
            return False
        self.refuse(m, ["Std.npy", "positive"])

    def test_refuse_mean_shape(self):
        def m(sd, d):
            np.save(os.path.join(d, "Mean.npy"), np.zeros(251, np.float32))
            return False
        self.refuse(m, ["Mean.npy", "shape"])

    def test_refuse_not_a_checkpoint(self):
        def m(sd, d):
            with open(os.path.join(d, CKPT), "w") as f:
                f.write("this is not a torch file\n")
            return False
        self.refuse(m, [CKPT, "not a torch checkpoint"])

    def test_wrapped_state_dict(self):
        d = self.outdir()
        for f in os.listdir(self.plain):
            shutil.copy(os.path.join(self.plain, f), d)
        sd = torch.load(os.path.join(d, CKPT), map_location="cpu")
        torch.save({"model": sd, "step": 100}, os.path.join(d, CKPT))
        out = os.path.join(d, "m.safetensors")
        r = run_convert(os.path.join(d, CKPT), out)
        self.assertEqual(r.returncode, 0, r.stderr)
        a, _ = mdmp_format.read_safetensors(out)
        b, _ = mdmp_format.read_safetensors(self.convert_plain())
        for k in b:
            np.testing.assert_array_equal(a[k], b[k])
        # ambiguous: both wrappers
        torch.save({"model": sd, "state_dict": sd}, os.path.join(d, CKPT))
        os.remove(out)
        r = run_convert(os.path.join(d, CKPT), out)
        self.assertEqual(r.returncode, 1)
        self.assertFalse(os.path.exists(out))


if __name__ == "__main__":
    unittest.main()
