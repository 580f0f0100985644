"""Tests of tools/import_upstream_results.py and tools/results_io.py (docs/results-format.md)."""

import contextlib
import io
import json
import os
import re
import subprocess
import tempfile
import unittest
import zipfile

import numpy as np

import _common

import import_upstream_results as IMP
import results_io

DOC = os.path.join(_common.REPO, "docs", "results-format.md")
SCRIPT = os.path.join(_common.TOOLS, "import_upstream_results.py")


def make_upstream(R=3, N=2, F=196, lengths=(196, 120), variances=True, seed=0):
    """A synthetic upstream results dict (generate_w_zones layout)."""
    rng = np.random.default_rng(seed)
    base = rng.standard_normal((N, 22, 3, 1)) * 0.3 + np.linspace(0, 2, F)[None, None, None, :]
    motion = np.zeros((R * N, 22, 3, F), dtype=np.float32)
    lens = np.zeros(R * N, dtype=np.int64)
    for r in range(R):
        for i in range(N):
            m = base[i] + 0.05 * rng.standard_normal((22, 3, F))
            m[..., lengths[i]:] = 0.0
            motion[r * N + i] = m
            lens[r * N + i] = lengths[i]
    d = {"motion": motion, "text": ["caption %d" % (k % N) for k in range(R * N)], "lengths": lens,
         "num_samples": N, "num_repetitions": R}
    if variances:
        v = np.zeros((R * N, 3, F, 22), dtype=np.float32)
        for i in range(N):
            reps = motion[[r * N + i for r in range(R)]].astype(np.float64)   # [R, 22, 3, F]
            s = reps.std(axis=0, ddof=1).astype(np.float32)                  # [22, 3, F]
            for r in range(R):
                v[r * N + i] = s.transpose(1, 2, 0)
        d["variances"] = v
    return d


def save_upstream(path, d):
    np.save(path, d, allow_pickle=True)


def run_main(args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = IMP.main(args)
    return rc, out.getvalue(), err.getvalue()


class ImportTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name
        self.up = make_upstream()
        self.npy = os.path.join(self.dir, "results.npy")
        save_upstream(self.npy, self.up)

    def tearDown(self):
        self.tmp.cleanup()

    def test_round_trip(self):
        out = os.path.join(self.dir, "out")
        rc, stdout, stderr = run_main([self.npy, "-o", out, "--guidance", "3.0"])
        self.assertEqual(rc, 0, stderr)
        self.assertEqual(stderr, "")
        self.assertEqual(sorted(os.listdir(out)), ["sample00.npz", "sample01.npz"])
        R, N = 3, 2
        for i, length in ((0, 196), (1, 120)):
            path = os.path.join(out, "sample%02d.npz" % i)
            r = results_io.read_results(path)
            idx = [k * N + i for k in range(R)]
            np.testing.assert_array_equal(r["pred_xyz"], self.up["motion"][idx].transpose(0, 3, 1, 2))
            self.assertEqual(r["pred_xyz"].dtype, np.float32)
            self.assertEqual(int(r["pred_frames"]), length)
            self.assertEqual(str(r["text"]), "caption %d" % i)
            self.assertEqual(int(r["prefix_frames"]), 50)
            self.assertEqual(float(r["fps"]), 20.0)
            self.assertEqual(int(r["seed"]), -1)
            self.assertEqual(float(r["guidance"]), 3.0)
            self.assertNotIn("gt_xyz", r)
            self.assertNotIn("pred_features", r)
            sd = r["unc_mode_divergence_xyz"]
            self.assertEqual(sd.shape, (196, 22, 3))
            expect = self.up["motion"][idx].astype(np.float64).std(axis=0, ddof=1).transpose(2, 0, 1)
            np.testing.assert_allclose(sd[:length], expect[:length], atol=1e-6)
            np.testing.assert_array_equal(sd[length:], 0.0)
            np.testing.assert_allclose(r["unc_mode_divergence"], sd.mean(-1), atol=1e-7)
            m = r["meta"]
            self.assertEqual(m["format"], "mdmp-results")
            self.assertEqual(m["format_version"], 1)
            self.assertEqual(m["model"], "upstream")
            self.assertEqual(m["noise"], "unknown")
            self.assertEqual(m["input"], self.npy)
            self.assertEqual(m["reps"], 3)
            self.assertEqual(m["frames"], 196)
            self.assertEqual(m["seed"], -1)
            self.assertEqual(m["uncertainty"], ["mode_divergence"])
            self.assertEqual(m["upstream"]["flat_indices"], idx)
            # no pickles, no compression, plain dtypes
            with np.load(path, allow_pickle=False) as z:
                for k in z.files:
                    self.assertNotEqual(z[k].dtype, object, k)
                self.assertEqual(z["meta"].dtype.kind, "U")
                self.assertEqual(z["text"].shape, ())
            with zipfile.ZipFile(path) as zf:
                self.assertTrue(all(info.compress_type == zipfile.ZIP_STORED for info in zf.infolist()))
        self.assertFalse([f for f in os.listdir(out) if ".tmp" in f])

    def test_single_sample_and_options(self):
        out = os.path.join(self.dir, "one")
        rc, _, err = run_main([self.npy, "-o", out, "--sample", "1", "--prefix-frames", "40", "--fps", "12.5"])
        self.assertEqual(rc, 0, err)
        self.assertEqual(os.listdir(out), ["sample01.npz"])
        r = results_io.read_results(os.path.join(out, "sample01.npz"))
        self.assertEqual(int(r["prefix_frames"]), 40)
        self.assertEqual(float(r["fps"]), 12.5)
        self.assertEqual(r["meta"]["prefix_frames"], 40)

    def test_variances_mismatch_warns(self):
        up = make_upstream()
        up["variances"] = up["variances"] * 1.5
        save_upstream(self.npy, up)
        rc, _, err = run_main([self.npy, "-o", os.path.join(self.dir, "w")])
        self.assertEqual(rc, 0)
        self.assertIn("warning", err)
        self.assertIn("variances", err)

    def test_without_variances_and_one_rep(self):
        save_upstream(self.npy, make_upstream(R=1, N=2, variances=False))
        rc, _, err = run_main([self.npy, "-o", os.path.join(self.dir, "r1")])
        self.assertEqual(rc, 0, err)
        r = results_io.read_results(os.path.join(self.dir, "r1", "sample00.npz"))
        self.assertNotIn("unc_mode_divergence", r)
        self.assertEqual(r["meta"]["uncertainty"], [])
        self.assertIn("one repetition", err)

    def assert_refused(self, args, pattern):
        rc, out, err = run_main(args)
        self.assertEqual(rc, 1, err)
        lines = err.strip().splitlines()
        self.assertEqual(len(lines), 1, err)
        self.assertTrue(lines[0].startswith("import_upstream_results: error: "), err)
        self.assertRegex(lines[0], pattern)

    def test_refusals(self):
        o = os.path.join(self.dir, "x")
        self.assert_refused([os.path.join(self.dir, "missing.npy"), "-o", o], "no such file")
        arr = os.path.join(self.dir, "array.npy")
        np.save(arr, np.zeros((2, 3)))
        self.assert_refused([arr, "-o", o], "does not hold a dict")
        lst = os.path.join(self.dir, "list.npy")
        np.save(lst, np.array([1, "a"], dtype=object), allow_pickle=True)
        self.assert_refused([lst, "-o", o], "does not hold a dict")
        junk = os.path.join(self.dir, "junk.npy")
        with open(junk, "wb") as f:
            f.write(b"this is not numpy")
        self.assert_refused([junk, "-o", o], "cannot be read")
        npz = os.path.join(self.dir, "a.npz")
        np.savez(npz, x=np.zeros(3))
        self.assert_refused([npz, "-o", o], "npz")
        d = make_upstream()
        del d["lengths"]
        save_upstream(self.npy, d)
        self.assert_refused([self.npy, "-o", o], "missing key 'lengths'")
        d = make_upstream()
        d["motion"] = d["motion"][:, :21]
        save_upstream(self.npy, d)
        self.assert_refused([self.npy, "-o", o], "'motion' has shape")
        d = make_upstream()
        d["num_samples"] = 3
        save_upstream(self.npy, d)
        self.assert_refused([self.npy, "-o", o], "'motion' has shape")
        d = make_upstream()
        d["variances"] = d["variances"][:, :, :100]
        save_upstream(self.npy, d)
        self.assert_refused([self.npy, "-o", o], "'variances' has shape")
        d = make_upstream()
        d["lengths"] = d["lengths"][:3]
        save_upstream(self.npy, d)
        self.assert_refused([self.npy, "-o", o], "'lengths'")
        d = make_upstream()
        d["text"] = ["a"]
        save_upstream(self.npy, d)
        self.assert_refused([self.npy, "-o", o], "'text'")
        save_upstream(self.npy, make_upstream())
        self.assert_refused([self.npy, "-o", o, "--sample", "2"], "--sample 2 out of range")
        self.assert_refused([self.npy, "-o", o, "--sample", "-1"], "out of range")
        self.assert_refused([self.npy, "-o", o, "--prefix-frames", "196"], "--prefix-frames")
        self.assertFalse(os.path.exists(o))

    def test_cli(self):
        out = os.path.join(self.dir, "cli")
        p = subprocess.run([_common.PYTHON, SCRIPT, self.npy, "-o", out, "--sample", "0"],
                           capture_output=True, text=True, timeout=120)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertTrue(os.path.exists(os.path.join(out, "sample00.npz")))
        p = subprocess.run([_common.PYTHON, SCRIPT, os.path.join(self.dir, "nope.npy"), "-o", out],
                           capture_output=True, text=True, timeout=120)
        self.assertEqual(p.returncode, 1)
        self.assertEqual(len(p.stderr.strip().splitlines()), 1)
        p = subprocess.run([_common.PYTHON, SCRIPT, "--help"], capture_output=True, text=True, timeout=120)
        self.assertEqual(p.returncode, 0)
        self.assertIn("allow_pickle=True", p.stdout)

    def test_reading_snippet_of_the_format_doc(self):
        out = os.path.join(self.dir, "snip")
        rc, _, err = run_main([self.npy, "-o", out, "--sample", "0"])
        self.assertEqual(rc, 0, err)
        path = os.path.join(out, "sample00.npz")
        with open(DOC, encoding="utf-8") as f:
            doc = f.read()
        m = re.search(r"## Reading it.*?```python\n(.*?)```", doc, re.S)
        self.assertIsNotNone(m, "no python snippet under '## Reading it' in docs/results-format.md")
        code = m.group(1)
        self.assertIn('"results.npz"', code)
        code = code.replace('"results.npz"', repr(path))
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            exec(compile(code, "results-format.md", "exec"), {})
        self.assertIn("caption 0", buf.getvalue())


class ReadResultsTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def minimal(self, R=2, N=10):
        rng = np.random.default_rng(0)
        arrays = {
            "pred_xyz": rng.standard_normal((R, N, 22, 3)).astype(np.float32),
            "pred_frames": np.array(N, dtype=np.int64),
            "prefix_frames": np.array(4, dtype=np.int64),
            "fps": np.array(20.0, dtype=np.float32),
            "text": results_io.unicode_scalar("hello"),
            "seed": np.array(10, dtype=np.int64),
            "guidance": np.array(2.5, dtype=np.float32),
        }
        meta = {"format": "mdmp-results", "format_version": 1, "reps": R, "frames": N, "prefix_frames": 4}
        return arrays, meta

    def write(self, arrays, meta, name="r.npz"):
        p = os.path.join(self.dir, name)
        results_io.write_results(p, arrays, meta)
        return p

    def test_full(self):
        arrays, meta = self.minimal()
        R, N = 2, 10
        z = lambda *s: np.zeros(s, dtype=np.float32)  # noqa: E731
        arrays.update(pred_features=z(R, N, 263), gt_xyz=z(8, 22, 3), gt_features=z(8, 263),
                      unc_mode_divergence_xyz=z(N, 22, 3), unc_mode_divergence=z(N, 22),
                      unc_denoising=z(R, N, 22), unc_predicted_variance=z(R, N, 22),
                      mpjpe_horizons_s=z(2), mpjpe_mm=z(2), steps_x0_xyz=z(3, R, N, 22, 3))
        r = results_io.read_results(self.write(arrays, meta))
        self.assertEqual(r["meta"]["reps"], 2)
        self.assertEqual(str(r["text"]), "hello")

    def test_rejects(self):
        cases = []
        a, m = self.minimal()
        del a["seed"]
        cases.append((a, m, "missing array 'seed'"))
        a, m = self.minimal()
        m["format"] = "other"
        cases.append((a, m, "not an MDMP results file"))
        a, m = self.minimal()
        m["format_version"] = 2
        cases.append((a, m, "newer"))
        a, m = self.minimal()
        a["pred_xyz"] = a["pred_xyz"].astype(np.float64)
        cases.append((a, m, "float32"))
        a, m = self.minimal()
        a["pred_xyz"] = a["pred_xyz"][:, :, :21]
        cases.append((a, m, r"\[R, N, 22, 3\]"))
        a, m = self.minimal()
        a["pred_frames"] = np.array(11, dtype=np.int64)
        cases.append((a, m, "pred_frames"))
        a, m = self.minimal()
        a["unc_mode_divergence"] = np.zeros((10, 22), dtype=np.float32)
        cases.append((a, m, "come together"))
        a, m = self.minimal()
        a["unc_denoising"] = np.zeros((2, 9, 22), dtype=np.float32)
        cases.append((a, m, "unc_denoising"))
        a, m = self.minimal()
        a["pred_xyz"][0, 0, 0, 0] = np.nan
        cases.append((a, m, "NaN"))
        a, m = self.minimal()
        m["reps"] = 3
        cases.append((a, m, "meta.reps"))
        for i, (a, m, pat) in enumerate(cases):
            with self.subTest(pat):
                p = self.write(a, m, "bad%d.npz" % i)
                with self.assertRaisesRegex(results_io.ResultsError, pat):
                    results_io.read_results(p)
        # pickled object arrays are refused
        p = os.path.join(self.dir, "pickle.npz")
        a, m = self.minimal()
        a["meta"] = np.array(json.dumps(m))
        a["text"] = np.array({"x": 1}, dtype=object)
        np.savez(p, **a)
        with self.assertRaisesRegex(results_io.ResultsError, "pickles"):
            results_io.read_results(p)
        with self.assertRaises(FileNotFoundError):
            results_io.read_results(os.path.join(self.dir, "none.npz"))
        with self.assertRaises(results_io.ResultsError):
            results_io.write_results(os.path.join(self.dir, "o.npz"), {"x": np.array([None])}, m)

    def test_read_results_exported_by_importer(self):
        self.assertIs(IMP.read_results, results_io.read_results)


class ResultsFromCppTest(unittest.TestCase):
    """Validates a results file written by the C++ `mdmp predict` when MDMP_RESULTS_FILE names one."""

    def test_results_cpp(self):
        path = os.environ.get("MDMP_RESULTS_FILE", "")
        if not path or not os.path.isfile(path):
            self.skipTest("set MDMP_RESULTS_FILE to a results .npz written by mdmp predict to check it")
        r = results_io.read_results(path)
        R, N = r["pred_xyz"].shape[:2]
        m = r["meta"]
        self.assertEqual(m.get("reps", R), R)
        self.assertEqual(m.get("frames", N), N)
        if "pred_features" in r:
            self.assertEqual(r["pred_features"].shape[:2], (R, N))
        if "gt_xyz" in r:
            self.assertLessEqual(r["gt_xyz"].shape[0], N)
        if "unc_mode_divergence_xyz" in r:
            np.testing.assert_allclose(r["unc_mode_divergence"], r["unc_mode_divergence_xyz"].mean(-1), atol=1e-5)
            if R >= 2:
                pf = int(r["pred_frames"])
                sd = r["pred_xyz"][:, :pf].astype(np.float64).std(axis=0, ddof=1)
                np.testing.assert_allclose(r["unc_mode_divergence_xyz"][:pf], sd, atol=1e-4)
        import humanml_ref as H
        # positions are recovered per repetition (each starts at the origin)
        if "pred_features" in r and r["pred_features"].shape[2] == 263:
            np.testing.assert_allclose(r["pred_xyz"], H.recover_from_ric(r["pred_features"]), atol=1e-4,
                                       err_msg="pred_xyz is not recover_from_ric(pred_features) per repetition")
        if "gt_features" in r and r["gt_features"].shape[1] == 263:
            np.testing.assert_allclose(r["gt_xyz"], H.recover_from_ric(r["gt_features"]), atol=1e-4)
        if "mpjpe_mm" in r and "gt_xyz" in r:
            hs, mm = H.mpjpe_by_horizon(r["pred_xyz"], r["gt_xyz"], int(r["prefix_frames"]), float(r["fps"]))
            np.testing.assert_allclose(r["mpjpe_horizons_s"], hs, atol=1e-6)
            np.testing.assert_allclose(r["mpjpe_mm"], mm, rtol=1e-4, atol=1e-3)


if __name__ == "__main__":
    unittest.main()
