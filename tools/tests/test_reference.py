"""Tests of tools/mdmp_format.py and of the PyTorch reference (tools/reference)."""

import json
import math
import os
import struct
import tempfile
import unittest

import numpy as np
import torch

import _common
from _common import tiny

import mdmp_format
import mdmp_ref
import diffusion_ref
import make_fixtures

torch.set_num_threads(min(2, os.cpu_count() or 1))


# ======================================================================================
# schedule
# ======================================================================================

# Upstream diffusion schedule values (cosine, T = 50), 10 significant digits:
# t: (beta, alphabar, log beta, post_logvar_clipped, coef1, coef2)
TABLE = {
    0: (0.001747513534, 0.9982524865, -6.349561339, -6.736161335, 1.0, 0.0),
    1: (0.003688954727, 0.9945699782, -5.602412133, -6.736161335, 0.6787689312, 0.3212302608),
    2: (0.005633791049, 0.9889667788, -5.178972698, -5.887940387, 0.5092324644, 0.4907636904),
    10: (0.02179070487, 0.8791224851, -3.826271782, -4.003021578, 0.1708970466, 0.8288089489),
    25: (0.06304977735, 0.462706862, -2.763830748, -2.823528843, 0.08246448934, 0.9118674347),
    40: (0.1849719485, 0.07664981246, -1.687551095, -1.7065707, 0.06143398674, 0.8857806096),
    48: (0.7497570035, 0.0009711930299, -0.2880061203, -0.2909230058, 0.04675352201, 0.4987859121),
    49: (0.999, 9.711930299e-07, -0.001000500334, -0.001971194083, 0.03113283633, 0.03159209546),
}


def close10(a, b):
    return abs(a - b) <= 6e-10 * max(abs(b), 1e-300) + 1e-15


class ScheduleTest(unittest.TestCase):
    def setUp(self):
        self.s = diffusion_ref.make_schedule("cosine", 50)

    def test_table_values(self):
        s = self.s
        for t, (beta, abar, logb, plv, c1, c2) in TABLE.items():
            self.assertTrue(close10(s.betas[t], beta), (t, s.betas[t], beta))
            self.assertTrue(close10(s.alphas_cumprod[t], abar), (t, s.alphas_cumprod[t], abar))
            self.assertTrue(close10(s.log_betas[t], logb), (t, s.log_betas[t]))
            self.assertTrue(close10(s.posterior_log_variance_clipped[t], plv), (t, s.posterior_log_variance_clipped[t]))
            self.assertTrue(close10(s.posterior_mean_coef1[t], c1), (t, s.posterior_mean_coef1[t]))
            if c2 == 0.0:
                self.assertEqual(s.posterior_mean_coef2[t], 0.0)
            else:
                self.assertTrue(close10(s.posterior_mean_coef2[t], c2), (t, s.posterior_mean_coef2[t]))

    def test_cap_and_t0(self):
        s = self.s
        self.assertEqual(s.betas[49], 0.999)
        self.assertTrue(np.all(s.betas[:49] < 0.999))
        self.assertEqual(np.float32(s.posterior_mean_coef1[0]), np.float32(1.0))
        self.assertEqual(np.float32(s.posterior_mean_coef2[0]), np.float32(0.0))
        self.assertEqual(s.posterior_variance[0], 0.0)
        self.assertEqual(s.alphas_cumprod_prev[0], 1.0)
        # FIXED_LARGE: t=0 -> log(post_var_1), t>=1 -> log(beta_t)
        self.assertEqual(s.fixed_large_log_variance[0], math.log(s.posterior_variance[1]))
        self.assertTrue(close10(s.fixed_large_log_variance[0], -6.736161335))
        np.testing.assert_array_equal(s.fixed_large_log_variance[1:], np.log(s.betas[1:]))

    def test_respacing_is_a_float32_noop(self):
        for name in ("cosine", "linear"):
            spaced = diffusion_ref.make_schedule(name, 50)
            base = diffusion_ref.make_base_schedule(name, 50)
            for n in diffusion_ref.Schedule.NAMES:
                a, b = getattr(spaced, n), getattr(base, n)
                self.assertLessEqual(np.max(np.abs(a - b)), 1e-14, (name, n))
                np.testing.assert_array_equal(a.astype(np.float32), b.astype(np.float32), err_msg=name + n)

    def test_linear(self):
        s = diffusion_ref.make_base_schedule("linear", 50)
        self.assertAlmostEqual(s.betas[0], 0.002, places=15)
        self.assertAlmostEqual(s.betas[-1], 0.4, places=15)
        np.testing.assert_allclose(np.diff(s.betas), (0.4 - 0.002) / 49, rtol=1e-10)

    def test_schedule_fixture(self):
        path = os.path.join(_common.FIXTURES, "schedule.golden.safetensors")
        if not os.path.exists(path):
            self.skipTest("no committed schedule fixture")
        g, _ = mdmp_format.read_safetensors(path)
        self.assertEqual(len(g), 18)
        for name in ("cosine", "linear"):
            s = diffusion_ref.make_schedule(name, 50).arrays()
            for k, v in s.items():
                a = g["%s50.%s" % (name, k)]
                self.assertEqual(a.dtype, np.float64)
                self.assertEqual(a.shape, (50,))
                np.testing.assert_array_equal(a, v)


# ======================================================================================
# file format
# ======================================================================================

class FormatTest(unittest.TestCase):
    def test_round_trip_and_layout(self):
        rng = np.random.default_rng(0)
        tensors = {
            "b.f32": rng.standard_normal((3, 5)).astype(np.float32),
            "a.f64": rng.standard_normal(7),
            "c.i64": np.arange(-3, 4, dtype=np.int64).reshape(7, 1),
            "d.i32": np.array([[1, -2], [3, 2**31 - 1]], dtype=np.int32),
            "e.scalar": np.float32(3.5),
            "f.empty": np.zeros((0, 4), dtype=np.float32),
        }
        meta = {"x": "1", "y": "{\"json\": true}"}
        with tempfile.TemporaryDirectory() as d:
            p = os.path.join(d, "t.safetensors")
            mdmp_format.write_safetensors(p, tensors, meta)
            self.assertEqual(os.listdir(d), ["t.safetensors"])  # no temporary left
            got, gmeta = mdmp_format.read_safetensors(p)
            with open(p, "rb") as f:
                raw = f.read()
        self.assertEqual(gmeta, meta)
        self.assertEqual(set(got), set(tensors))
        for k, v in tensors.items():
            v = np.asarray(v)
            self.assertEqual(got[k].dtype, v.dtype, k)
            self.assertEqual(got[k].shape, v.shape, k)
            np.testing.assert_array_equal(got[k], v)
        # byte layout: header length multiple of 8, space padded, sorted contiguous tensors
        (n,) = struct.unpack("<Q", raw[:8])
        self.assertEqual(n % 8, 0)
        htext = raw[8:8 + n].decode("utf-8")
        self.assertEqual(htext, htext.rstrip(" ") + " " * (len(htext) - len(htext.rstrip(" "))))
        header = json.loads(htext)
        self.assertEqual(header["__metadata__"], meta)
        names = sorted(k for k in header if k != "__metadata__")
        off = 0
        for k in names:
            b, e = header[k]["data_offsets"]
            self.assertEqual(b, off, k)
            off = e
        self.assertEqual(off, len(raw) - 8 - n)
        self.assertEqual(header["c.i64"]["dtype"], "I64")
        self.assertEqual(header["d.i32"]["dtype"], "I32")
        self.assertEqual(header["a.f64"]["dtype"], "F64")
        self.assertEqual(header["e.scalar"]["shape"], [])
        # little-endian C-order data
        b, e = header["b.f32"]["data_offsets"]
        np.testing.assert_array_equal(np.frombuffer(raw[8 + n + b:8 + n + e], "<f4").reshape(3, 5), tensors["b.f32"])

    def test_rejects(self):
        with self.assertRaises(mdmp_format.FormatError):
            mdmp_format.encode_safetensors({"x": np.zeros(2, np.float16)})
        with self.assertRaises(mdmp_format.FormatError):
            mdmp_format.encode_safetensors({"x": np.zeros(2, np.float32)}, {"k": 1})
        good = mdmp_format.encode_safetensors({"x": np.zeros(4, np.float32)}, {"k": "v"})
        with self.assertRaises(mdmp_format.FormatError):
            mdmp_format.decode_safetensors(good[:-1])  # truncated data
        with self.assertRaises(mdmp_format.FormatError):
            mdmp_format.decode_safetensors(good[:6])
        hdr = json.dumps({"a": {"dtype": "F32", "shape": [2], "data_offsets": [0, 8]},
                          "b": {"dtype": "F32", "shape": [2], "data_offsets": [4, 12]}}).encode()
        hdr += b" " * ((-len(hdr)) % 8)
        with self.assertRaises(mdmp_format.FormatError):
            mdmp_format.decode_safetensors(struct.pack("<Q", len(hdr)) + hdr + bytes(12))  # overlap

    def test_model_round_trip(self):
        cfg = tiny(name="t")
        model = mdmp_ref.build_model(cfg, seed=3, perturb=True)
        with tempfile.TemporaryDirectory() as d:
            p = os.path.join(d, "m.safetensors")
            mdmp_ref.save_model(p, model, cfg, np.zeros(12), np.ones(12))
            tensors, meta = mdmp_format.read_safetensors(p)
            self.assertEqual(meta["mdmp.format_version"], "1")
            self.assertEqual(json.loads(meta["mdmp.config"]), cfg)
            config, t2 = mdmp_format.read_model(p)
            self.assertEqual(config, cfg)
            self.assertEqual(t2["sequence_pos_encoder.pe"].shape, (50, 1, 32))  # max(N+1, T)
            self.assertNotIn("embed_timestep.sequence_pos_encoder.pe", t2)
            for k, v in model.model_tensors().items():
                np.testing.assert_array_equal(t2[k], v)
            m2, _, norm = mdmp_ref.load_model(p)
            np.testing.assert_array_equal(norm["std"], np.ones(12, np.float32))
            bad = dict(t2)
            bad["extra.weight"] = np.zeros(3, np.float32)
            with self.assertRaisesRegex(mdmp_format.FormatError, "unexpected tensor extra.weight"):
                mdmp_format.write_model(os.path.join(d, "bad.safetensors"), cfg, bad)
            bad = dict(t2)
            bad["embed_text.weight"] = np.zeros((32, 15), np.float32)
            with self.assertRaisesRegex(mdmp_format.FormatError, "embed_text.weight"):
                mdmp_format.write_model(os.path.join(d, "bad.safetensors"), cfg, bad)
            self.assertFalse(os.path.exists(os.path.join(d, "bad.safetensors")))
        x = np.random.default_rng(1).standard_normal((2, 24, 12)).astype(np.float32)
        a = mdmp_ref.run_forward(model, x, [3, 7], x, None, None)["out"]
        b = mdmp_ref.run_forward(m2, x, [3, 7], x, None, None)["out"]
        np.testing.assert_array_equal(a, b)


# ======================================================================================
# network
# ======================================================================================

def manual_forward(tensors, cfg, x, t, motion, text, keep):
    """Straightforward float64 re-implementation with plain torch ops (no nn modules)."""
    T = {k: torch.from_numpy(np.asarray(v, dtype=np.float64)) for k, v in tensors.items()}
    x = torch.from_numpy(np.array(x, dtype=np.float64))
    motion = torch.from_numpy(np.asarray(motion, dtype=np.float64))
    B, N, F = x.shape
    D = cfg["latent_dim"]
    H = cfg["num_heads"]
    dh = D // H
    eps = cfg["layer_norm_eps"]
    P = cfg["prefix_frames"]
    x[:, :P, :] = motion[:, :P, :]
    pe = T["sequence_pos_encoder.pe"][:, 0, :]
    tok = pe[torch.as_tensor(t)] @ T["embed_timestep.time_embed.0.weight"].T + T["embed_timestep.time_embed.0.bias"]
    tok = tok / (1 + torch.exp(-tok))  # SiLU
    tok = tok @ T["embed_timestep.time_embed.2.weight"].T + T["embed_timestep.time_embed.2.bias"]
    if cfg["cond_mode"] == "text":
        if cfg["text_always_masked"]:
            tok = tok + T["embed_text.bias"]
        else:
            c = torch.from_numpy(np.asarray(text, np.float64)) * torch.from_numpy(np.asarray(keep, np.float64))[:, None]
            tok = tok + c @ T["embed_text.weight"].T + T["embed_text.bias"]
    if cfg["use_gcn"]:
        h = T["input_process.poseEmbedding.att"] @ (x @ T["input_process.poseEmbedding.weight"]) + T["input_process.poseEmbedding.bias"]
    else:
        h = x @ T["input_process.poseEmbedding.weight"].T + T["input_process.poseEmbedding.bias"]
    acts = {"act.input": h.clone()}
    s = torch.cat([tok[:, None, :], h], dim=1) + pe[:N + 1][None]

    def ln(v, w, b):
        mu = v.mean(-1, keepdim=True)
        var = ((v - mu) ** 2).mean(-1, keepdim=True)
        return (v - mu) / torch.sqrt(var + eps) * w + b

    for l in range(cfg["num_layers"]):
        p = "seqTransEncoder.layers.%d." % l
        qkv = s @ T[p + "self_attn.in_proj_weight"].T + T[p + "self_attn.in_proj_bias"]
        q, k, v = qkv[..., :D], qkv[..., D:2 * D], qkv[..., 2 * D:]
        heads = []
        for hh in range(H):
            sl = slice(hh * dh, (hh + 1) * dh)
            sc = q[..., sl] @ k[..., sl].transpose(1, 2) / math.sqrt(dh)
            sc = torch.exp(sc - sc.max(-1, keepdim=True).values)
            sc = sc / sc.sum(-1, keepdim=True)
            heads.append(sc @ v[..., sl])
        a = torch.cat(heads, -1) @ T[p + "self_attn.out_proj.weight"].T + T[p + "self_attn.out_proj.bias"]
        s = ln(s + a, T[p + "norm1.weight"], T[p + "norm1.bias"])
        f = s @ T[p + "linear1.weight"].T + T[p + "linear1.bias"]
        if cfg["activation"] == "gelu":
            f = 0.5 * f * (1 + torch.erf(f / math.sqrt(2)))
        else:
            f = torch.clamp(f, min=0)
        f = f @ T[p + "linear2.weight"].T + T[p + "linear2.bias"]
        s = ln(s + f, T[p + "norm2.weight"], T[p + "norm2.bias"])
        acts["act.layer%d" % l] = s.clone()
    o = s[:, 1:]
    if cfg["use_gcn"]:
        out = T["output_process.poseFinal.att"] @ (o @ T["output_process.poseFinal.weight"]) + T["output_process.poseFinal.bias"]
    else:
        out = o @ T["output_process.poseFinal.weight"].T + T["output_process.poseFinal.bias"]
    acts["out"] = out
    return {k: v.numpy() for k, v in acts.items()}


CONFIGS = {
    "gcn_gelu_masked": tiny(),
    "gcn_lv_text": tiny(learned_variance=True, text_always_masked=False),
    "linear_relu_none": tiny(use_gcn=False, activation="relu", cond_mode="none", text_embed_dim=0,
                             noise_schedule="linear", guidance=1.0),
    "odd_sizes": tiny(n_feats=7, n_frames=10, latent_dim=24, num_heads=3, ff_size=40, num_layers=3,
                      prefix_frames=3, diffusion_steps=6, learned_variance=True,
                      text_always_masked=False, text_embed_dim=5, layer_norm_eps=1e-3),
}


def inputs(cfg, seed=0, B=4):
    rng = np.random.default_rng(seed)
    N, F, T, E = cfg["n_frames"], cfg["n_feats"], cfg["diffusion_steps"], max(cfg["text_embed_dim"], 1)
    x = rng.standard_normal((B, N, F)).astype(np.float32)
    t = make_fixtures.forward_timesteps(T, B)
    motion = rng.standard_normal((B, N, F)).astype(np.float32)
    text = rng.standard_normal((B, E)).astype(np.float32)
    keep = np.array([1, 0, 1, 0][:B], np.float32)
    if cfg["cond_mode"] != "text":
        text = None
    return x, t, motion, text, keep


class ModelTest(unittest.TestCase):
    def test_matches_manual_implementation(self):
        for name, cfg in CONFIGS.items():
            with self.subTest(name):
                model = mdmp_ref.build_model(cfg, seed=5, perturb=True)
                x, t, motion, text, keep = inputs(cfg)
                ref = mdmp_ref.run_forward(model, x, t, motion, text, keep)
                man = manual_forward(model.model_tensors(), cfg, x, t, motion, text, keep)
                Fo = 2 * cfg["n_feats"] if cfg["learned_variance"] else cfg["n_feats"]
                self.assertEqual(ref["out"].shape, (4, cfg["n_frames"], Fo))
                self.assertEqual(set(ref), set(man))
                for k in ref:
                    err = np.max(np.abs(ref[k] - man[k]))
                    self.assertLessEqual(err, 1e-5, (name, k, err))

    def test_upstream_layout(self):
        """The frame-major front end computes what upstream's [bs, F, 1, N] code path computes
        (boolean-mask prefix injection, permute/reshape, output reshape to [bs, Fo, 1, N])."""
        for name in ("gcn_lv_text", "linear_relu_none"):
            cfg = CONFIGS[name]
            model = mdmp_ref.build_model(cfg, seed=14, perturb=True)
            x, t, motion, text, _ = inputs(cfg)
            ours = mdmp_ref.run_forward(model, x, t, motion, text, np.ones(4, np.float32))["out"]
            X = torch.from_numpy(x).permute(0, 2, 1).unsqueeze(2)  # [bs, F, 1, N]
            M = torch.from_numpy(motion).permute(0, 2, 1).unsqueeze(2)
            bs, nj, nf, nfr = X.shape
            mask = torch.zeros_like(X, dtype=torch.bool)
            mask[..., :cfg["prefix_frames"]] = True
            with torch.inference_mode():
                emb = model.embed_timestep(torch.from_numpy(t))
                if cfg["cond_mode"] == "text":
                    emb += model.embed_text(torch.from_numpy(text))
                xi = (X * ~mask) + (M * mask)
                if cfg["use_gcn"]:
                    h = model.input_process.poseEmbedding(xi.permute((0, 3, 1, 2)).reshape(bs, nfr, nj * nf))
                    h = h.permute((1, 0, 2))
                else:
                    h = model.input_process.poseEmbedding(xi.permute((3, 0, 1, 2)).reshape(nfr, bs, nj * nf))
                xseq = torch.cat((emb, h), axis=0)
                xseq = xseq + model.sequence_pos_encoder.pe[:xseq.shape[0], :]
                out = model.seqTransEncoder(xseq)[1:]
                if cfg["use_gcn"]:
                    o = model.output_process.poseFinal(out.permute(1, 0, 2)).permute(1, 0, 2)
                else:
                    o = model.output_process.poseFinal(out)
                Fo = o.shape[-1]
                o = o.reshape(nfr, bs, Fo, nf).permute(1, 2, 3, 0)  # [bs, Fo, 1, N]
            up = o[:, :, 0, :].permute(0, 2, 1).numpy()
            np.testing.assert_allclose(ours, up, rtol=0, atol=1e-6, err_msg=name)

    def test_encoder_module_equals_layer_loop(self):
        cfg = CONFIGS["gcn_lv_text"]
        model = mdmp_ref.build_model(cfg, seed=6, perturb=True)
        s = torch.randn(cfg["n_frames"] + 1, 3, cfg["latent_dim"])
        with torch.inference_mode():
            a = model.seqTransEncoder(s)
            b = s
            for layer in model.seqTransEncoder.layers:
                b = layer(b)
        self.assertTrue(torch.equal(a, b))
        # layers were initialised independently
        w0 = model.seqTransEncoder.layers[0].linear1.weight
        w1 = model.seqTransEncoder.layers[1].linear1.weight
        self.assertFalse(torch.equal(w0, w1))

    def test_text_always_masked(self):
        cfg = CONFIGS["gcn_gelu_masked"]
        model = mdmp_ref.build_model(cfg, seed=7, perturb=True)
        x, t, motion, text, keep = inputs(cfg)
        a = mdmp_ref.run_forward(model, x, t, motion, text, keep)["out"]
        b = mdmp_ref.run_forward(model, x, t, motion, 10 * text + 3, np.ones(4, np.float32))["out"]
        c = mdmp_ref.run_forward(model, x, t, motion, None, None)["out"]
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)
        self.assertGreater(np.abs(model.embed_text.weight.detach().numpy()).min(), 0)

    def test_working_text(self):
        cfg = CONFIGS["gcn_lv_text"]
        model = mdmp_ref.build_model(cfg, seed=8, perturb=True)
        x, t, motion, text, _ = inputs(cfg)
        zero = np.zeros(4, np.float32)
        one = np.ones(4, np.float32)
        a = mdmp_ref.run_forward(model, x, t, motion, text, zero)["out"]
        b = mdmp_ref.run_forward(model, x, t, motion, 5 * text, zero)["out"]
        c = mdmp_ref.run_forward(model, x, t, motion, text, one)["out"]
        np.testing.assert_array_equal(a, b)  # masked -> independent of the text
        self.assertGreater(np.max(np.abs(a - c)), 1e-3)  # used -> the text matters
        z = mdmp_ref.run_forward(model, x, t, motion, np.zeros_like(text), one)["out"]
        np.testing.assert_array_equal(a, z)  # masked == zero embedding

    def test_prefix_injection(self):
        for name in ("gcn_gelu_masked", "linear_relu_none"):
            cfg = CONFIGS[name]
            P = cfg["prefix_frames"]
            model = mdmp_ref.build_model(cfg, seed=9, perturb=True)
            x, t, motion, text, keep = inputs(cfg)
            a = mdmp_ref.run_forward(model, x, t, motion, text, keep)["out"]
            x2 = x.copy()
            x2[:, :P] = 100.0 * np.random.default_rng(1).standard_normal(x2[:, :P].shape)
            m2 = motion.copy()
            m2[:, P:] = -7.0
            b = mdmp_ref.run_forward(model, x2, t, m2, text, keep)["out"]
            np.testing.assert_array_equal(a, b)
            m3 = motion.copy()
            m3[:, 0] += 1.0
            c = mdmp_ref.run_forward(model, x, t, m3, text, keep)["out"]
            self.assertGreater(np.max(np.abs(a - c)), 1e-4, name)
            x4 = x.copy()
            x4[:, P] += 1.0
            d = mdmp_ref.run_forward(model, x4, t, motion, text, keep)["out"]
            self.assertGreater(np.max(np.abs(a - d)), 1e-4, name)

    def test_positional_table(self):
        full = mdmp_ref.sinusoid_table(512, 5000)
        short = mdmp_ref.sinusoid_table(512, 197)
        self.assertEqual(tuple(full.shape), (5000, 1, 512))
        self.assertTrue(torch.equal(full[:197], short))
        self.assertEqual(full[0, 0, 0].item(), 0.0)
        self.assertEqual(full[0, 0, 1].item(), 1.0)
        pos, i = 37, 10
        d = math.exp(2 * i * (-math.log(10000.0) / 512))
        self.assertAlmostEqual(full[pos, 0, 2 * i].item(), math.sin(pos * d), places=5)
        self.assertAlmostEqual(full[pos, 0, 2 * i + 1].item(), math.cos(pos * d), places=5)

    def test_upstream_keys_and_parameter_count(self):
        counts = {}
        for lv in (True, False):
            cfg = tiny(representation="hml_vec", n_feats=263, n_frames=196, latent_dim=512,
                       num_layers=8, ff_size=1024, text_embed_dim=512, learned_variance=lv,
                       prefix_frames=50)
            model = mdmp_ref.MDMPRef(cfg, pe_rows=5000)
            sd = model.state_dict()
            self.assertEqual(len(sd), 110)
            keys = list(sd)
            self.assertEqual(keys[:4], ["input_process.poseEmbedding.weight", "input_process.poseEmbedding.att",
                                        "input_process.poseEmbedding.bias", "sequence_pos_encoder.pe"])
            self.assertEqual(keys[-3:], ["output_process.poseFinal.weight", "output_process.poseFinal.att",
                                         "output_process.poseFinal.bias"])
            self.assertEqual(tuple(sd["embed_timestep.sequence_pos_encoder.pe"].shape), (5000, 1, 512))
            self.assertEqual(tuple(sd["output_process.poseFinal.weight"].shape), (512, 526 if lv else 263))
            counts[lv] = sum(p.numel() for p in model.parameters())
            shapes = mdmp_format.expected_tensor_shapes(cfg, pe_rows=5000)
            for k, v in sd.items():
                if k != "embed_timestep.sequence_pos_encoder.pe":
                    self.assertEqual(tuple(v.shape), shapes[k], k)
        self.assertEqual(counts[True], 18092078)
        self.assertEqual(counts[False], 17957159)


# ======================================================================================
# sampler
# ======================================================================================

class SamplerTest(unittest.TestCase):
    def test_learned_range(self):
        cfg = tiny(learned_variance=True, text_always_masked=False)
        d = diffusion_ref.Diffusion(cfg)
        s = d.schedule
        F = cfg["n_feats"]
        for tv in (0, 1, 25, 49):
            t = torch.tensor([tv])
            v = torch.tensor([[[-5.0, -1.0, 0.0, 0.5, 1.0, 3.0] * 2]])  # [1, 1, 12]
            out = torch.cat([torch.zeros(1, 1, F), v], dim=-1)
            x0, lv = d.variance_from_output(out, t, (1, 1, F))
            mn = np.float32(s.posterior_log_variance_clipped[tv])
            mx = np.float32(s.log_betas[tv])
            frac = np.clip((v.numpy() + np.float32(1)) / np.float32(2), np.float32(1e-5), np.float32(1))
            want = frac * mx + (np.float32(1) - frac) * mn
            np.testing.assert_array_equal(lv.numpy(), want.astype(np.float32))
            self.assertEqual(lv[0, 0, 5].item(), float(mx))  # clamped at 1 -> max_log exactly
            self.assertEqual(lv[0, 0, 4].item(), float(mx))
            self.assertAlmostEqual(lv[0, 0, 0].item(), float(1e-5 * mx + (1 - 1e-5) * mn), places=5)

    def test_fixed_large_and_t0(self):
        cfg = tiny()
        d = diffusion_ref.Diffusion(cfg)
        x0 = torch.randn(2, 24, 12)
        xt = torch.randn(2, 24, 12)
        noise = torch.randn(2, 24, 12)
        t = torch.tensor([0, 0])
        sample, px0, lv = d.p_sample(x0, xt, t, noise)
        self.assertTrue(torch.equal(sample, x0))  # t = 0: sample == x0 bitwise
        self.assertTrue(torch.all(lv == np.float32(d.schedule.fixed_large_log_variance[0])))
        t = torch.tensor([25, 49])
        sample, _, lv = d.p_sample(x0, xt, t, noise)
        s = d.schedule
        for i, tv in enumerate((25, 49)):
            c1, c2 = np.float32(s.posterior_mean_coef1[tv]), np.float32(s.posterior_mean_coef2[tv])
            l = np.float32(s.fixed_large_log_variance[tv])
            want = (c1 * x0[i].numpy() + c2 * xt[i].numpy()) + np.exp(np.float32(0.5) * l) * noise[i].numpy()
            np.testing.assert_allclose(sample[i].numpy(), want, rtol=0, atol=2e-6)
            self.assertTrue(torch.all(lv[i] == l))

    def test_guidance(self):
        cfg = tiny(learned_variance=True, text_always_masked=False)
        model = mdmp_ref.build_model(cfg, seed=11, perturb=True)
        x, t, motion, text, _ = inputs(cfg, B=2)
        X, Tt, M, E = (torch.from_numpy(x), torch.from_numpy(t), torch.from_numpy(motion), torch.from_numpy(text))
        with torch.inference_mode():
            cond = model(X, Tt, M, E, torch.ones(2))
            unc = model(X, Tt, M, E, torch.zeros(2))
            g = diffusion_ref.guided_output(model, cfg, X, Tt, M, E, 2.5)
            g1 = diffusion_ref.guided_output(model, cfg, X, Tt, M, E, 1.0)
        self.assertTrue(torch.equal(g, unc + 2.5 * (cond - unc)))
        self.assertTrue(torch.equal(g1, cond))
        self.assertGreater((cond - unc).abs().max().item(), 1e-3)
        # upstream text masking: one pass, and it equals the two-pass formula
        cfgm = tiny(learned_variance=True)
        mm = mdmp_ref.build_model(cfgm, seed=11, perturb=True)
        with torch.inference_mode():
            single = diffusion_ref.guided_output(mm, cfgm, X, Tt, M, E, 2.5)
            c = mm(X, Tt, M, E, torch.ones(2))
            u = mm(X, Tt, M, E, torch.zeros(2))
        self.assertTrue(torch.equal(single, u + 2.5 * (c - u)))
        self.assertFalse(diffusion_ref.uses_two_passes(cfgm, 2.5))

    def test_sample_loop_bookkeeping(self):
        cfg = tiny(learned_variance=True, text_always_masked=False, diffusion_steps=6)
        model = mdmp_ref.build_model(cfg, seed=12, perturb=True)
        d = diffusion_ref.Diffusion(cfg)
        rng = np.random.default_rng(3)
        motion = np.repeat(rng.standard_normal((1, 24, 12)).astype(np.float32), 2, axis=0)
        text = rng.standard_normal(16).astype(np.float32)
        noise = rng.standard_normal((7, 2, 24, 12)).astype(np.float32)
        out = d.sample_loop(model, motion, text, 2.5, noise)
        self.assertEqual(out["steps"], 6)
        np.testing.assert_array_equal(out["xt"][0], noise[0])
        np.testing.assert_array_equal(out["x0"][-1], out["final"])
        # replay every step independently (teacher forcing on the recorded x_t)
        s = d.schedule
        E = torch.from_numpy(np.repeat(text[None], 2, axis=0))
        for k in range(6):
            tv = 5 - k
            xt = torch.from_numpy(out["xt"][k])
            tt = torch.full((2,), tv, dtype=torch.int64)
            with torch.inference_mode():
                c = model(xt, tt, torch.from_numpy(motion), E, torch.ones(2)).numpy()
                u = model(xt, tt, torch.from_numpy(motion), E, torch.zeros(2)).numpy()
            g = u + np.float32(2.5) * (c - u)
            x0, v = g[..., :12], g[..., 12:]
            frac = np.clip((v + 1) / 2, 1e-5, 1)
            lv = frac * np.float32(s.log_betas[tv]) + (1 - frac) * np.float32(s.posterior_log_variance_clipped[tv])
            mean = np.float32(s.posterior_mean_coef1[tv]) * x0 + np.float32(s.posterior_mean_coef2[tv]) * out["xt"][k]
            nxt = mean + (0.0 if tv == 0 else 1.0) * np.exp(0.5 * lv) * noise[k + 1]
            np.testing.assert_allclose(out["x0"][k], x0, atol=1e-6)
            np.testing.assert_allclose(out["logvar"][k], lv, atol=1e-6)
            want_next = out["xt"][k + 1] if k < 5 else out["final"]
            np.testing.assert_allclose(want_next, nxt, atol=1e-5)

    def test_step_limit(self):
        cfg = tiny(diffusion_steps=8)
        model = mdmp_ref.build_model(cfg, seed=13)
        d = diffusion_ref.Diffusion(cfg)
        noise = np.random.default_rng(0).standard_normal((9, 2, 24, 12)).astype(np.float32)
        motion = np.zeros((2, 24, 12), np.float32)
        out = d.sample_loop(model, motion, None, 2.5, noise, max_seconds=1e-9)
        self.assertEqual(out["steps"], 3)
        self.assertEqual(out["noise"].shape, (4, 2, 24, 12))
        self.assertEqual(out["xt"].shape, (3, 2, 24, 12))


# ======================================================================================
# committed fixtures
# ======================================================================================

class FixtureTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        make_fixtures.write_tiny(cls.tmp.name)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def expected_names(self, cfg):
        names = {"forward.x", "forward.t", "forward.motion", "forward.text_keep", "forward.out",
                 "forward.act.input", "sample.motion", "sample.guidance", "sample.noise", "sample.xt",
                 "sample.x0", "sample.logvar", "sample.final"}
        names |= {"forward.act.layer%d" % l for l in range(cfg["num_layers"])}
        if cfg["cond_mode"] == "text":
            names |= {"forward.text_embed", "sample.text_embed"}
        return names

    def test_contents(self):
        for name, cfg, _ in make_fixtures.tiny_configs():
            with self.subTest(name):
                g, meta = mdmp_format.read_safetensors(os.path.join(self.tmp.name, name + ".golden.safetensors"))
                self.assertEqual(set(g), self.expected_names(cfg))
                B, R, T, N, F, D = 4, 2, 50, 24, 12, 32
                Fo = 2 * F if cfg["learned_variance"] else F
                self.assertEqual(g["forward.out"].shape, (B, N, Fo))
                self.assertEqual(g["forward.t"].dtype, np.int64)
                np.testing.assert_array_equal(g["forward.t"], [0, 1, 25, 49])
                self.assertEqual(g["forward.act.input"].shape, (B, N, D))
                self.assertEqual(g["forward.act.layer1"].shape, (B, N + 1, D))
                self.assertEqual(g["sample.noise"].shape, (T + 1, R, N, F))
                for k in ("xt", "x0", "logvar"):
                    self.assertEqual(g["sample." + k].shape, (T, R, N, F))
                self.assertEqual(g["sample.final"].shape, (R, N, F))
                np.testing.assert_array_equal(g["sample.xt"][0], g["sample.noise"][0])
                np.testing.assert_array_equal(g["sample.x0"][-1], g["sample.final"])
                self.assertEqual(meta["sample.steps"], "50")
                self.assertEqual(json.loads(meta["mdmp.config"]), cfg)
                config, tensors = mdmp_format.read_model(os.path.join(self.tmp.name, name + ".model.safetensors"))
                self.assertEqual(config, cfg)
                self.assertEqual(tensors["sequence_pos_encoder.pe"].shape, (50, 1, D))
                self.assertTrue(np.all(tensors["normalization.std"] > 0))
                for k, v in tensors.items():
                    self.assertEqual(v.dtype, np.float32, k)
        total = sum(os.path.getsize(os.path.join(self.tmp.name, f)) for f in os.listdir(self.tmp.name))
        self.assertLess(total, 3 * 1024 * 1024)

    def test_committed_fixtures_are_current(self):
        names = ["schedule.golden.safetensors"]
        for name, _, _ in make_fixtures.tiny_configs():
            names += [name + ".model.safetensors", name + ".golden.safetensors"]
        if not all(os.path.exists(os.path.join(_common.FIXTURES, n)) for n in names):
            self.skipTest("committed fixtures not present")
        for n in names:
            with self.subTest(n):
                a, ma = mdmp_format.read_safetensors(os.path.join(_common.FIXTURES, n))
                b, mb = mdmp_format.read_safetensors(os.path.join(self.tmp.name, n))
                self.assertEqual(set(a), set(b))
                ma.pop("generator", None), mb.pop("generator", None)
                self.assertEqual(ma, mb)
                for k in a:
                    if k.startswith("forward.act") or k in ("forward.out",) or (
                            k.startswith("sample.") and k.split(".")[1] in ("xt", "x0", "logvar", "final")):
                        # computed values: allow other BLAS builds
                        tol = 1e-4 if k.startswith("sample.") else 1e-5
                        np.testing.assert_allclose(a[k], b[k], rtol=0, atol=tol, err_msg=n + k)
                    else:
                        np.testing.assert_array_equal(a[k], b[k], err_msg=n + k)


if __name__ == "__main__":
    unittest.main()
