"""Tests of tools/reference/humanml_ref.py (HumanML3D features, uncertainty indices, metrics)
and of the HumanML3D fixtures (tools/reference/make_humanml_fixtures.py)."""

import json
import math
import os
import tempfile
import unittest

import numpy as np
import torch

import _common  # noqa: F401  (sets sys.path)

import humanml_ref as H
import make_humanml_fixtures as MF
import mdmp_format

torch.set_num_threads(min(2, os.cpu_count() or 1))


def random_features(rng, shape):
    f = rng.standard_normal(shape + (263,))
    f[..., 0] *= 0.05
    f[..., 1:3] *= 0.05
    f[..., 3] = 0.9 + 0.05 * f[..., 3]
    f[..., 4:67] *= 0.3
    return f.astype(np.float32)


# ======================================================================================
# constants
# ======================================================================================

class ConstantsTest(unittest.TestCase):
    def test_skeleton(self):
        self.assertEqual(len(H.JOINT_NAMES), 22)
        self.assertEqual(H.RAW_OFFSETS.shape, (22, 3))
        # parents implied by the chains
        parents = [-1] + [None] * 21
        for chain in H.KINEMATIC_CHAIN:
            for a, b in zip(chain, chain[1:]):
                parents[b] = a
        self.assertEqual(parents, H.PARENTS)
        self.assertEqual(H.KINEMATIC_CHAIN[0], [0, 2, 5, 8, 11])
        self.assertEqual(H.JOINT_NAMES[15], "head")
        self.assertEqual(H.FACE_JOINT_INDX, [2, 1, 17, 16])
        np.testing.assert_array_equal(np.abs(H.RAW_OFFSETS[1:]).sum(-1), 1.0)

    def test_feature_layout(self):
        self.assertEqual(H.RIC.stop, 67)
        self.assertEqual(H.ROT6D.start, 67)
        self.assertEqual(H.ROT6D.stop, 193)
        self.assertEqual(H.LOCAL_VEL.stop, 259)
        self.assertEqual(H.CONTACTS.stop, 263)


# ======================================================================================
# quaternions
# ======================================================================================

class QuaternionTest(unittest.TestCase):
    def test_conventions(self):
        rng = np.random.default_rng(1)
        q = rng.standard_normal((10, 4))
        q /= np.linalg.norm(q, axis=-1, keepdims=True)
        r = rng.standard_normal((10, 4))
        r /= np.linalg.norm(r, axis=-1, keepdims=True)
        v = rng.standard_normal((10, 3))
        # qrot(q (x) r, v) = qrot(q, qrot(r, v)); matrix agrees with qrot
        np.testing.assert_allclose(H.qrot(H.qmul(q, r), v), H.qrot(q, H.qrot(r, v)), atol=1e-12)
        M = H.quaternion_to_matrix(q)
        np.testing.assert_allclose(np.matmul(M, v[..., None])[..., 0], H.qrot(q, v), atol=1e-12)
        # cont6d round trip
        np.testing.assert_allclose(H.cont6d_to_matrix(H.quaternion_to_cont6d(q)), M, atol=1e-12)
        c = H.quaternion_to_cont6d(q)
        np.testing.assert_allclose(c[:, 0:3], M[:, :, 0], atol=1e-15)
        np.testing.assert_allclose(c[:, 3:6], M[:, :, 1], atol=1e-15)
        # qbetween rotates a onto b's direction
        a = rng.standard_normal((10, 3))
        b = rng.standard_normal((10, 3))
        rot = H.qrot(H.qbetween(a, b), a)
        np.testing.assert_allclose(rot / np.linalg.norm(rot, axis=-1, keepdims=True),
                                   b / np.linalg.norm(b, axis=-1, keepdims=True), atol=1e-12)
        # a rotation about +Y by phi: (cos phi/2, 0, sin phi/2, 0) maps x to (cos, 0, -sin)
        phi = 0.7
        np.testing.assert_allclose(H.qrot([math.cos(phi / 2), 0, math.sin(phi / 2), 0], [1, 0, 0]),
                                   [math.cos(phi), 0, -math.sin(phi)], atol=1e-15)


# ======================================================================================
# recover_from_ric
# ======================================================================================

class RecoverFromRicTest(unittest.TestCase):
    def test_torch_float32_vs_numpy_float64(self):
        rng = np.random.default_rng(2)
        f = random_features(rng, (3, 196))
        a = H.recover_from_ric(f)
        b = H.recover_from_ric_np(f)
        self.assertEqual(a.shape, (3, 196, 22, 3))
        self.assertEqual(a.dtype, np.float32)
        self.assertLessEqual(np.abs(a - b).max(), 1e-5)

    def test_invariants(self):
        rng = np.random.default_rng(3)
        f = random_features(rng, (2, 50))
        for fn in (H.recover_from_ric, H.recover_from_ric_np):
            p = fn(f)
            np.testing.assert_array_equal(p[..., 0, 0, 0], 0.0)
            np.testing.assert_array_equal(p[..., 0, 0, 2], 0.0)
            np.testing.assert_allclose(p[..., 0, 1], f[..., 3], atol=1e-7)
            # frame 0 has no root rotation: joints = ric + root xz (= 0)
            np.testing.assert_allclose(p[..., 0, 1:, :], f[..., 0, 4:67].reshape(2, 21, 3), atol=1e-6)
        # unbatched input
        np.testing.assert_array_equal(H.recover_from_ric(f[0]), H.recover_from_ric(f)[0])

    def test_root_track(self):
        # constant rotation velocity w and forward velocity v: the root moves on a circle
        T = 40
        f = np.zeros((T, 263), dtype=np.float64)
        w, v = 0.05, 0.04
        f[:, 0] = w
        f[:, 2] = v
        f[:, 3] = 0.9
        p = H.recover_from_ric_np(f)
        ang = 2 * w * np.arange(T)          # full angle after k frames (features hold half-angles)
        # step k-1 -> k goes along the heading of frame k: qinv(q_k) applied to (0, 0, v)
        steps = np.stack([v * np.sin(-ang), np.zeros(T), v * np.cos(ang)], axis=-1)
        steps[0] = 0
        expect = np.cumsum(steps, axis=0)
        np.testing.assert_allclose(p[:, 0, [0, 2]], expect[:, [0, 2]], atol=1e-9)


# ======================================================================================
# feature extraction round trips
# ======================================================================================

class GaussianFilterTest(unittest.TestCase):
    def test_scipy_documented_values(self):
        # scipy.ndimage.gaussian_filter1d documentation examples (mode 'reflect', truncate 4)
        np.testing.assert_allclose(H.gaussian_filter1d([1.0, 2, 3, 4, 5], 1),
                                   [1.42704095, 2.06782203, 3.0, 3.93217797, 4.57295905], atol=1e-8)
        np.testing.assert_allclose(H.gaussian_filter1d([1.0, 2, 3, 4, 5], 4),
                                   [2.91948343, 2.95023502, 3.0, 3.04976498, 3.08051657], atol=1e-8)

    def test_modes_by_hand(self):
        x = np.array([0.0, 1.0, 5.0])
        sd = 0.6   # radius int(4*0.6+0.5) = 2
        k = np.exp(-0.5 * np.arange(-2, 3) ** 2 / sd ** 2)
        k /= k.sum()
        pads = {"nearest": [0, 0, 0, 1, 5, 5, 5], "reflect": [1, 0, 0, 1, 5, 5, 1],
                "mirror": [5, 1, 0, 1, 5, 1, 0], "wrap": [1, 5, 0, 1, 5, 0, 1],
                "constant": [0, 0, 0, 1, 5, 0, 0]}
        for mode, pad in pads.items():
            pad = np.array(pad, dtype=float)
            expect = [np.dot(k, pad[i:i + 5]) for i in range(3)]
            np.testing.assert_allclose(H.gaussian_filter1d(x, sd, mode=mode), expect, atol=1e-14, err_msg=mode)
        # sigma 20 on 60 frames: extension longer than the signal; axis handling
        y = np.random.default_rng(0).standard_normal((60, 3))
        a = H.gaussian_filter1d(y, 20, axis=0, mode="nearest")
        b = H.gaussian_filter1d(y.T, 20, axis=1, mode="nearest").T
        np.testing.assert_allclose(a, b, atol=1e-14)
        np.testing.assert_allclose(H.gaussian_filter1d(np.ones((60, 3)), 20, mode="reflect"), 1.0, atol=1e-12)


class FeaturesTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.P = H.synthetic_walk(T=60, twist=0.15, phase=0.8)
        cls.out = H.features_from_positions(cls.P, return_all=True)

    def test_synthetic_walk(self):
        P = self.P
        for j in range(1, 22):
            L = np.linalg.norm(P[:, j] - P[:, H.PARENTS[j]], axis=-1)
            self.assertLess(L.max() - L.min(), 1e-12)
            self.assertAlmostEqual(L[0], H.DEFAULT_BONE_LENGTHS[j], places=12)
        heading = np.arctan2(P[-1, 0, 0] - P[-2, 0, 0], P[-1, 0, 2] - P[-2, 0, 2]) - \
            np.arctan2(P[1, 0, 0] - P[0, 0, 0], P[1, 0, 2] - P[0, 0, 2])
        self.assertGreater(abs(heading), np.deg2rad(40))   # it turns

    def test_shapes_and_canonicalisation(self):
        o = self.out
        f = o["features"]
        self.assertEqual(f.shape, (59, 263))
        G = o["global_positions"]
        self.assertAlmostEqual(G[..., 1].min(), 0.0, places=12)          # on the floor
        np.testing.assert_allclose(G[0, 0, [0, 2]], 0.0, atol=1e-12)      # at the origin
        across = (G[0, 2] - G[0, 1]) + (G[0, 17] - G[0, 16])
        fwd = np.cross([0, 1, 0], across)
        fwd /= np.linalg.norm(fwd)
        np.testing.assert_allclose(fwd, [0, 0, 1], atol=1e-12)            # faces +Z
        # contacts are 0/1 and both values occur
        c = f[:, 259:]
        self.assertTrue(np.all((c == 0) | (c == 1)))
        self.assertTrue(0 < c.mean() < 1)
        # root height and local velocity definitions
        np.testing.assert_allclose(f[:, 3], G[:-1, 0, 1], atol=1e-12)
        q = o["root_quat"]
        lv = H.qrot(np.repeat(q[:-1, None], 22, axis=1), G[1:] - G[:-1]).reshape(59, 66)
        np.testing.assert_allclose(f[:, 193:259], lv, atol=1e-12)
        # root rotations are pure Y rotations
        np.testing.assert_allclose(q[:, [1, 3]], 0.0, atol=1e-15)

    def test_round_trip_ric(self):
        o = self.out
        f = o["features"]
        self.assertLessEqual(np.abs(H.recover_from_ric_np(f) - o["canonical"]).max(), 1e-9)
        self.assertLessEqual(np.abs(H.recover_from_ric(f.astype(np.float32)) - o["canonical"]).max(), 1e-4)
        # first IK root rotation forced to the identity: canonical = the canonicalised positions
        np.testing.assert_array_equal(o["root_quat"][0], [1, 0, 0, 0])
        np.testing.assert_allclose(o["canonical"], o["global_positions"][:-1], atol=1e-15)
        # the smoothed facing differs from the first frame's: frame 0's rotation velocity jumps
        self.assertGreater(abs(f[0, 0]), 3 * abs(f[1, 0]))

    def test_round_trip_ric_other_settings(self):
        for kw in (dict(smooth_forward=False), dict(smooth_mode="reflect"),
                   dict(ik_across_convention="fixed"), dict(feet_thre=0.01),
                   dict(root0_identity=False)):
            with self.subTest(**kw):
                o = H.features_from_positions(self.P, return_all=True, **kw)
                self.assertLessEqual(np.abs(H.recover_from_ric(o["features"].astype(np.float32)) - o["canonical"]).max(), 1e-4)

    def test_round_trip_rot(self):
        # recover_from_rot reproduces the canonicalised motion (own, constant bone lengths);
        # without the identity at frame 0 only where the IK's first facing equals the initial one
        # (no smoothing and an across vector parallel to the facing one)
        cases = [(self.P, {}), (self.P, dict(ik_across_convention="fixed")),
                 (H.synthetic_walk(T=60), dict(smooth_forward=False, root0_identity=False)),
                 (self.P, dict(smooth_forward=False, ik_across_convention="fixed", root0_identity=False))]
        for P, kw in cases:
            with self.subTest(**kw):
                o = H.features_from_positions(P, return_all=True, **kw)
                np.testing.assert_allclose(o["root_quat"][0], [1, 0, 0, 0], atol=1e-12)
                np.testing.assert_allclose(o["canonical"], o["global_positions"][:-1], atol=1e-12)
                f32 = o["features"].astype(np.float32)
                self.assertLessEqual(np.abs(H.recover_from_rot(f32) - o["canonical"]).max(), 0.01)
                self.assertLessEqual(np.abs(H.recover_from_rot(o["features"]) - o["canonical"]).max(), 1e-6)
                offs = H.offsets_from_positions(H.recover_from_ric_np(o["features"]))
                np.testing.assert_allclose(np.linalg.norm(offs, axis=-1), H.DEFAULT_BONE_LENGTHS, atol=1e-9)

    def test_rot_upstream_first_frame_quirk(self):
        # without the identity at frame 0 (root0_identity=False), recover_from_rot rotates the
        # trajectory by r_rot[0] but the body (about the root) by qinv(r_rot[0])
        o = H.features_from_positions(self.P, root0_identity=False, return_all=True)
        self.assertGreater(abs(o["root_quat"][0, 2]), 1e-3)
        G = o["global_positions"][:-1]
        q0 = o["root_quat"][0]
        root = G[:, 0:1].copy()
        root[..., 1] = 0
        expect = H.qrot(np.broadcast_to(q0, (59, 1, 4)), root) + H.qrot(np.broadcast_to(H.qinv(q0), (59, 22, 4)), G - root)
        np.testing.assert_allclose(H.recover_from_rot(o["features"]), expect, atol=1e-9)

    def test_upstream_ik_across(self):
        j = np.zeros((1, 22, 3))
        j[0, 1] = [0.1, 0, 0]
        j[0, 2] = [-0.1, 0, 0]
        j[0, 16] = [0.2, 0.5, 0]
        j[0, 17] = [-0.2, 0.5, 0]
        np.testing.assert_allclose(H.ik_across(j, convention="upstream"), [[-0.2, 0, 0]], atol=1e-15)
        np.testing.assert_allclose(H.ik_across(j, convention="fixed"), [[-0.6, 0, 0]], atol=1e-15)

    def test_retargeting(self):
        tgt = H.RAW_OFFSETS * (1.1 * H.DEFAULT_BONE_LENGTHS)[:, None]
        o = H.features_from_positions(self.P, target_offsets=tgt, return_all=True)
        L = H.offsets_from_positions(o["global_positions"])
        np.testing.assert_allclose(np.linalg.norm(L, axis=-1), 1.1 * H.DEFAULT_BONE_LENGTHS, atol=1e-9)
        self.assertLessEqual(np.abs(H.recover_from_ric(o["features"].astype(np.float32)) - o["canonical"]).max(), 1e-4)

    def test_resampling(self):
        P30 = H.synthetic_walk(T=91, fps=30.0)
        f = H.features_from_positions(P30, fps=30.0)
        self.assertEqual(f.shape, (60, 263))   # 3 s at 20 fps = 61 frames -> 60 features

    def test_rejects(self):
        with self.assertRaises(ValueError):
            H.features_from_positions(np.zeros((10, 21, 3)))
        with self.assertRaises(ValueError):
            H.features_from_positions(np.zeros((1, 22, 3)))


# ======================================================================================
# joint map, uncertainty, metrics
# ======================================================================================

class JointMapTest(unittest.TestCase):
    def test_hand_computed(self):
        v = np.arange(263, dtype=np.float64)
        out = H.joint_map(v)
        self.assertEqual(out.shape, (22,))
        self.assertEqual(out[0], 0 + 1 + 2 + 3 + 193 + 194 + 195)
        self.assertEqual(out[1], (4 + 5 + 6) + sum(range(67, 73)) + (196 + 197 + 198))
        self.assertEqual(out[21], (64 + 65 + 66) + sum(range(187, 193)) + (256 + 257 + 258))
        # every feature except the foot contacts is used exactly once
        counts = np.zeros(263, dtype=int)
        for idx in H.joint_map_indices():
            counts[idx] += 1
        np.testing.assert_array_equal(counts[:259], 1)
        np.testing.assert_array_equal(counts[259:], 0)
        # upstream's bug differs only in the root
        up = H.joint_map_upstream(v)
        self.assertEqual(up[0], 0 + 1 + 2 + 3 + 189 + 190 + 191)
        np.testing.assert_array_equal(up[1:], out[1:])
        # batched
        b = np.stack([v, 2 * v]).reshape(2, 1, 263)
        np.testing.assert_array_equal(H.joint_map(b)[:, 0], np.stack([out, 2 * out]))
        with self.assertRaises(ValueError):
            H.joint_map(np.zeros(262))


class UncertaintyTest(unittest.TestCase):
    def test_mode_divergence_two_reps(self):
        rng = np.random.default_rng(5)
        a = rng.standard_normal((6, 22, 3))
        b = rng.standard_normal((6, 22, 3))
        std, mean = H.mode_divergence(np.stack([a, b]))
        np.testing.assert_allclose(std, np.abs(a - b) / math.sqrt(2), atol=1e-14)
        np.testing.assert_allclose(mean, (np.abs(a - b) / math.sqrt(2)).mean(-1), atol=1e-14)
        std3, _ = H.mode_divergence(np.stack([a, b]), frames=4)
        np.testing.assert_array_equal(std3[4:], 0.0)
        np.testing.assert_allclose(std3[:4], std[:4])
        with self.assertRaises(ValueError):
            H.mode_divergence(a[None])

    def test_denoising(self):
        self.assertEqual(H.denoising_snapshot_steps(50), list(range(30, 50, 2)))
        self.assertEqual([50 - 1 - k for k in H.denoising_snapshot_steps(50)], list(range(19, 0, -2)))
        self.assertEqual(H.denoising_snapshot_steps(10), [0, 2, 4, 6, 8])
        rng = np.random.default_rng(6)
        a = rng.standard_normal((2, 5, 263))
        b = rng.standard_normal((2, 5, 263))
        out = H.denoising_fluctuation(np.stack([a, b]))
        self.assertEqual(out.shape, (2, 5, 22))
        np.testing.assert_allclose(out, H.joint_map((a - b) ** 2 / 2), atol=1e-12)
        np.testing.assert_allclose(H.denoising_fluctuation(np.stack([a, a, a])), 0.0, atol=1e-15)

    def test_predicted_variance(self):
        l = np.full((2, 3, 263), math.log(2.0))
        out = H.predicted_variance(l, np.full(263, 3.0))
        self.assertEqual(out.shape, (2, 3, 22))
        np.testing.assert_allclose(out[..., 0], 7 * 18.0, rtol=1e-14)
        np.testing.assert_allclose(out[..., 1:], 12 * 18.0, rtol=1e-14)

    def test_mpjpe_constant_offset(self):
        rng = np.random.default_rng(7)
        gt = rng.standard_normal((80, 22, 3))
        pred = np.repeat(np.zeros((196, 22, 3))[None], 3, axis=0)
        pred[:, :80] = gt
        pred[..., 0] += 0.1
        hs, mm = H.mpjpe_by_horizon(pred, gt, 50, 20)
        np.testing.assert_array_equal(hs, [0.5, 1.0])
        np.testing.assert_allclose(mm, 100.0, atol=1e-9)
        gt2 = np.zeros((196, 22, 3))
        pred2 = np.zeros((2, 196, 22, 3))
        pred2[..., 0] = 0.1
        hs, mm = H.mpjpe_by_horizon(pred2, gt2, 50, 20)
        np.testing.assert_array_equal(hs, np.arange(1, 12) * 0.5)
        np.testing.assert_allclose(mm, 100.0, atol=1e-9)
        hs, _ = H.mpjpe_by_horizon(pred2[:, :150], gt2, 50, 20)   # N = 150: frames < 150 only
        np.testing.assert_array_equal(hs, np.arange(1, 10) * 0.5)
        hs, _ = H.mpjpe_by_horizon(pred2, gt2[:55], 50, 20)
        self.assertEqual(len(hs), 0)
        # only existing frames count: repetition mean of different errors
        pred3 = np.zeros((2, 196, 22, 3))
        pred3[1, ..., 1] = 0.3
        _, mm = H.mpjpe_by_horizon(pred3, gt2, 50, 20)
        np.testing.assert_allclose(mm, 150.0, atol=1e-9)

    def test_formula_noise(self):
        n = H.formula_noise(3, 2, 5, 7)
        self.assertEqual(n.shape, (3, 2, 5, 7))
        self.assertEqual(n.dtype, np.float32)
        for (k, r, f, c) in [(0, 0, 0, 0), (2, 1, 4, 6), (1, 0, 3, 2)]:
            expect = np.float32(math.sin(0.37 * (k + 1) + 1.3 * (r + 1) + 0.011 * f * (c + 1) + 0.5 * c) * 1.5)
            self.assertEqual(n[k, r, f, c], expect)


# ======================================================================================
# fixtures
# ======================================================================================

class HumanMLFixtureTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        MF.write_all(cls.tmp.name)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def read(self, name):
        return mdmp_format.read_safetensors(os.path.join(self.tmp.name, name))

    def test_humanml_golden_contents(self):
        g, meta = self.read("humanml.golden.safetensors")
        self.assertIn("description", meta)
        shapes = {"positions": (60, 22, 3), "features": (59, 263), "canonical": (59, 22, 3),
                  "ric_xyz": (59, 22, 3), "rot_offsets": (22, 3), "rot_xyz": (59, 22, 3),
                  "random_features": (3, 40, 263), "random_ric_xyz": (3, 40, 22, 3),
                  "joint_map_in": (5, 263), "joint_map_out": (5, 22), "md_pred": (4, 30, 22, 3),
                  "md_std": (30, 22, 3), "md_mean": (30, 22), "mp_pred": (3, 196, 22, 3),
                  "mp_gt": (150, 22, 3), "mp_horizons_s": (9,), "mp_mm": (9,)}
        for k, s in shapes.items():
            self.assertEqual(g[k].shape, s, k)
            self.assertEqual(g[k].dtype, np.float32, k)
        self.assertLessEqual(np.abs(g["ric_xyz"] - g["canonical"]).max(), 1e-4)
        np.testing.assert_allclose(g["ric_xyz"], H.recover_from_ric_np(g["features"]), atol=1e-5)
        np.testing.assert_allclose(g["random_ric_xyz"], H.recover_from_ric_np(g["random_features"]), atol=1e-5)
        np.testing.assert_allclose(g["joint_map_out"], H.joint_map(g["joint_map_in"]), atol=1e-5)
        np.testing.assert_allclose(g["mp_horizons_s"], np.arange(1, 10) * 0.5)
        self.assertLess(os.path.getsize(os.path.join(self.tmp.name, "humanml.golden.safetensors")), 1.5e6)

    def test_tiny_hml_model(self):
        config, tensors = mdmp_format.read_model(os.path.join(self.tmp.name, "tiny_hml.model.safetensors"))
        expect = dict(MF.TINY_HML_CONFIG)
        self.assertEqual(config, expect)
        self.assertEqual(config["representation"], "hml_vec")
        self.assertTrue(config["learned_variance"] and config["use_gcn"])
        self.assertTrue(np.all(tensors["normalization.std"] >= 1e-2 * (1 - 1e-6)))
        self.assertLess(os.path.getsize(os.path.join(self.tmp.name, "tiny_hml.model.safetensors")), 1024 * 1024)

    def test_tiny_hml_golden_consistency(self):
        g, meta = self.read("tiny_hml.golden.safetensors")
        _, tensors = mdmp_format.read_model(os.path.join(self.tmp.name, "tiny_hml.model.safetensors"))
        mean, std = tensors["normalization.mean"], tensors["normalization.std"]
        R, N = 3, 196
        self.assertEqual(g["pred_features"].shape, (R, N, 263))
        self.assertEqual(g["input_features"].shape, (80, 263))
        np.testing.assert_array_equal(g["pred_xyz"], H.recover_from_ric(g["pred_features"]))
        np.testing.assert_array_equal(g["gt_xyz"], H.recover_from_ric(g["input_features"]))
        mn = g["motion_normalized"]
        np.testing.assert_array_equal(mn[:80], H.normalize_features(g["input_features"], mean, std))
        np.testing.assert_array_equal(mn[80:], 0.0)
        sd, sm = H.mode_divergence(g["pred_xyz"])
        np.testing.assert_allclose(g["unc_mode_divergence_xyz"], sd, atol=1e-6)
        np.testing.assert_allclose(g["unc_mode_divergence"], sm, atol=1e-6)
        self.assertGreater(sm.mean(), 1e-3)   # the repetitions really differ
        np.testing.assert_allclose(g["unc_predicted_variance"], H.predicted_variance(g["final_logvar"], std), rtol=1e-5)
        self.assertTrue(np.all((g["final_logvar"] >= -6.7362) & (g["final_logvar"] <= -6.3495)))
        hs, mm = H.mpjpe_by_horizon(g["pred_xyz"], g["gt_xyz"], 50, 20)
        np.testing.assert_array_equal(g["mpjpe_horizons_s"], [0.5, 1.0])
        np.testing.assert_allclose(g["mpjpe_mm"], mm, rtol=1e-5)
        np.testing.assert_array_equal(g["denoising_steps"], np.arange(30, 50, 2))
        self.assertIn("math.sin(0.37*(k+1) + 1.3*(r+1) + 0.011*f*(c+1) + 0.5*c) * 1.5", meta["noise_formula"])
        self.assertEqual(json.loads(meta["mdmp.config"]), MF.TINY_HML_CONFIG)
        self.assertLess(os.path.getsize(os.path.join(self.tmp.name, "tiny_hml.golden.safetensors")), 4e6)

    def test_committed_fixtures_are_current(self):
        names = ["humanml.golden.safetensors", "tiny_hml.model.safetensors", "tiny_hml.golden.safetensors"]
        if not all(os.path.exists(os.path.join(_common.FIXTURES, n)) for n in names):
            self.skipTest("committed HumanML3D fixtures not present")
        # inputs drawn from seeded generators or plain integers: bitwise; everything computed
        # with transcendental functions: tolerance (other CPUs / libm / BLAS builds)
        exact = {"random_features", "joint_map_in", "md_pred", "mp_pred", "mp_gt", "mp_prefix",
                 "mp_fps", "mp_horizons_s", "text_embed", "guidance", "noise_seed",
                 "mpjpe_horizons_s", "denoising_steps"}
        for n in names:
            with self.subTest(n):
                a, ma = mdmp_format.read_safetensors(os.path.join(_common.FIXTURES, n))
                b, mb = mdmp_format.read_safetensors(os.path.join(self.tmp.name, n))
                self.assertEqual(set(a), set(b))
                ma.pop("generator", None), mb.pop("generator", None)
                self.assertEqual(ma, mb)
                for k in a:
                    if k in exact or (n == "tiny_hml.model.safetensors" and not k.startswith("normalization.")):
                        np.testing.assert_array_equal(a[k], b[k], err_msg=n + ":" + k)
                    else:   # computed values: allow other BLAS / libm builds
                        scale = max(1.0, float(np.abs(b[k]).max()))
                        np.testing.assert_allclose(a[k], b[k], rtol=0, atol=1e-4 * scale, err_msg=n + ":" + k)


if __name__ == "__main__":
    unittest.main()
