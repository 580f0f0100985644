"""Tests of tools/train/gpu_session.py: the whole GPU session at a toy size on the CPU (a made-up
corpus packed, unpacked, its features, the calibration, the timed run, the model split into parts)
and the way back (join checks every part's hash)."""

import json
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import _common

sys.path.insert(0, os.path.join(_common.TOOLS, "train"))
import gpu_session  # noqa: E402
import mdmp_format  # noqa: E402
import pack_corpus  # noqa: E402

SCRIPT = os.path.join(_common.TOOLS, "train", "gpu_session.py")


def make_corpus(d):
    """Walking skeletons: a rest pose (feet on the floor) carried forward, with a little noise."""
    rng = np.random.default_rng(7)
    rest = np.array([[0, 900, 0], [90, 850, 0], [-90, 850, 0], [0, 1000, 0], [90, 480, 0], [-90, 480, 0], [0, 1150, 0],
                     [90, 80, 0], [-90, 80, 0], [0, 1250, 0], [90, 20, 100], [-90, 20, 100], [0, 1450, 0], [80, 1350, 0],
                     [-80, 1350, 0], [0, 1600, 0], [180, 1400, 0], [-180, 1400, 0], [430, 1400, 0], [-430, 1400, 0],
                     [650, 1400, 0], [-650, 1400, 0]], np.float64)
    splits = ["train"] * 6 + ["val"] * 2 + ["test"] * 2
    parts, off, index = [], [0], []
    for k, split in enumerate(splits):
        n = int(rng.integers(70, 110))
        step = rng.uniform(10, 40)
        walk = rest[None] + np.arange(n)[:, None, None] * np.array([0, 0, step]) + rng.normal(0, 5, (n, 22, 3))
        parts.append(np.round(walk).astype(np.int16))
        off.append(off[-1] + n)
        index.append({"id": "c%d" % k, "split": split, "text": "walk forward %d" % k})
    np.savez_compressed(os.path.join(d, "cmu22.npz"), positions_mm=np.concatenate(parts), clip_offsets=np.array(off, np.int64), fps=np.int64(20))
    with open(os.path.join(d, "index.json"), "w", encoding="utf-8") as f:
        json.dump(index, f)


class Session(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        t = cls.tmp.name
        os.makedirs(os.path.join(t, "corpus"))
        make_corpus(os.path.join(t, "corpus"))
        cls.pack = os.path.join(t, "cmu22.pack")
        pack_corpus.pack(os.path.join(t, "corpus"), cls.pack)
        cls.out = os.path.join(t, "out")
        cls.result = subprocess.run([_common.PYTHON, SCRIPT, "run", "--tiny", "--pack", cls.pack, "--out", cls.out, "--minutes", "0.1",
                                  "--calibration-steps", "6", "--compare-windows", "2", "--", "--frames", "64", "--prefix", "20"],
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=600)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_run_returns_few_small_files_and_a_model_that_joins(self):
        self.assertEqual(self.result.returncode, 0, self.result.stdout)
        files = sorted(os.listdir(self.out))
        self.assertLessEqual(len(files), gpu_session.MAX_FILES)
        self.assertTrue({"manifest.json", "loss.csv", "train.log", "session.log", "model.part-0"} <= set(files), files)
        for f in files:
            self.assertLessEqual(os.path.getsize(os.path.join(self.out, f)), 16 * 1024 * 1024, f)
        with open(os.path.join(self.out, "manifest.json"), encoding="utf-8") as f:
            manifest = json.load(f)
        model = os.path.join(self.tmp.name, "joined.safetensors")
        r = subprocess.run([_common.PYTHON, SCRIPT, "join", self.out, "-o", model], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.assertEqual(r.returncode, 0, r.stdout)
        self.assertEqual(os.path.getsize(model), manifest["bytes"])
        config, tensors = mdmp_format.read_model(model)
        self.assertEqual((config["latent_dim"], config["num_layers"], config["n_frames"], config["prefix_frames"]), (32, 1, 64, 20))
        self.assertIn("normalization.mean", tensors)

    def test_the_session_log_compares_the_new_model_with_the_shipped_one(self):
        self.assertEqual(self.result.returncode, 0, self.result.stdout)
        with open(os.path.join(self.out, "session.log"), encoding="utf-8") as f:
            text = f.read()
        for split in ("val", "test"):
            rows = [line.split("sampled %s: " % split, 1)[1] for line in text.splitlines() if "sampled %s: " % split in line]
            self.assertTrue(any(r.startswith("model.safetensors ") for r in rows), text)
            self.assertTrue(any(r.startswith("mdmp-cmu22-small.safetensors ") for r in rows), text)
            self.assertTrue(any(r.startswith("zero velocity") for r in rows), text)

    def test_the_schedule_is_sized_from_the_calibration(self):
        self.assertEqual(self.result.returncode, 0, self.result.stdout)
        with open(os.path.join(self.out, "manifest.json"), encoding="utf-8") as f:
            manifest = json.load(f)
        expected = max(12, int(0.1 * 60 * 0.97 / manifest["seconds_per_step"]))
        self.assertEqual(manifest["max_steps"], expected)
        with open(os.path.join(self.out, "loss.csv"), encoding="utf-8") as f:
            last = f.read().strip().splitlines()[-1].split(",")
        self.assertGreater(int(last[0]), 6)  # the timed run went past the calibration
        self.assertLessEqual(int(last[0]), manifest["max_steps"])
        with open(os.path.join(self.out, "train.log"), encoding="utf-8") as f:
            text = f.read()
        self.assertIn("--max-steps %d" % manifest["max_steps"], text)
        # the x0 MSE alone for the first 60 % of the schedule, then the position loss (the shipped recipe)
        self.assertIn("--geometric-from %d " % (int(manifest["max_steps"] * 0.6) + 1), text)
        self.assertIn("--pos-weight 0.25", text)

    def test_a_damaged_part_fails_the_join_naming_it(self):
        self.assertEqual(self.result.returncode, 0, self.result.stdout)
        with tempfile.TemporaryDirectory() as t:
            for f in ("manifest.json", "model.part-0"):
                with open(os.path.join(self.out, f), "rb") as a, open(os.path.join(t, f), "wb") as b:
                    b.write(a.read())
            with open(os.path.join(t, "model.part-0"), "r+b") as f:
                f.seek(100)
                f.write(b"\x00\x01\x02")
            out = os.path.join(t, "m.safetensors")
            r = subprocess.run([_common.PYTHON, SCRIPT, "join", t, "-o", out], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            self.assertEqual(r.returncode, 1)
            self.assertIn("model.part-0", r.stdout)
            self.assertFalse(os.path.exists(out) or os.path.exists(out + ".tmp"))


class Parts(unittest.TestCase):
    def test_split_and_join_round_trip_at_any_part_size(self):
        data = np.random.default_rng(1).integers(0, 256, 2500, dtype=np.uint8).tobytes()
        for part in (1000, 2500, 4096):
            with self.subTest(part=part), tempfile.TemporaryDirectory() as t:
                src = os.path.join(t, "m.bin")
                with open(src, "wb") as f:
                    f.write(data)
                old, gpu_session.PART_BYTES = gpu_session.PART_BYTES, part
                try:
                    parts = gpu_session.split_file(src, t, "model")
                finally:
                    gpu_session.PART_BYTES = old
                self.assertEqual([p["bytes"] for p in parts], {1000: [1000, 1000, 500], 2500: [2500], 4096: [2500]}[part])
                with open(os.path.join(t, "manifest.json"), "w") as f:
                    json.dump({"bytes": len(data), "parts": parts}, f)
                gpu_session.join(type("A", (), {"dir": t, "out": os.path.join(t, "back.bin")})())
                with open(os.path.join(t, "back.bin"), "rb") as f:
                    self.assertEqual(f.read(), data)

    def test_steps_too_fast_to_time_fail_instead_of_dividing_by_zero(self):
        with tempfile.TemporaryDirectory() as t:
            path = os.path.join(t, "c.csv")
            with open(path, "w") as f:
                f.write("step,seconds\n1,0.500\n2,0.600\n3,0.600\n4,0.600\n")
            with self.assertRaisesRegex(gpu_session.SessionError, "c.csv: steps 2 to 4 took no measurable time"):
                gpu_session.seconds_per_step(path, skip=1)
            with open(path, "w") as f:
                f.write("step,seconds\n1,0.500\n2,0.600\n3,0.800\n4,1.000\n")
            self.assertAlmostEqual(gpu_session.seconds_per_step(path, skip=1), 0.2)

    def test_no_pack_fails_in_one_line_naming_it(self):
        with tempfile.TemporaryDirectory() as t:
            r = subprocess.run([_common.PYTHON, SCRIPT, "run", "--tiny", "--pack", os.path.join(t, "none.pack"), "--out", t],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            self.assertEqual(r.returncode, 1)
            self.assertIn("none.pack", r.stdout)


if __name__ == "__main__":
    unittest.main()
