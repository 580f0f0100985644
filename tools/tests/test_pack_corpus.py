"""Tests of tools/train/pack_corpus.py on a small made-up corpus: pack and unpack give back every
position and the index byte for byte, prepare_cmu22.py reads the unpacked folder, and bad packs fail
with the file named."""

import contextlib
import io
import json
import os
import sys
import tempfile
import unittest

import numpy as np

import _common

sys.path.insert(0, os.path.join(_common.TOOLS, "train"))
import pack_corpus  # noqa: E402


def make_corpus(d, steps_mm=30, clips=(40, 1, 75)):
    rng = np.random.default_rng(5)
    parts, off = [], [0]
    for n in clips:  # random walks from a random start, including a one-frame clip
        start = rng.integers(-3000, 3000, (1, 22, 3))
        walk = start + np.cumsum(rng.integers(-steps_mm, steps_mm + 1, (n, 22, 3)), axis=0)
        parts.append(walk.astype(np.int16))
        off.append(off[-1] + n)
    pos = np.concatenate(parts)
    np.savez_compressed(os.path.join(d, "cmu22.npz"), positions_mm=pos, clip_offsets=np.array(off, np.int64), fps=np.int64(20))
    index = [{"id": "c%d" % k, "split": "train", "text": "walks — %d" % k} for k in range(len(clips))]
    with open(os.path.join(d, "index.json"), "w", encoding="utf-8") as f:
        json.dump(index, f, ensure_ascii=False)
    return pos, np.array(off)


class PackCorpus(unittest.TestCase):
    def test_round_trip_is_exact(self):
        with tempfile.TemporaryDirectory() as t:
            src, dst = os.path.join(t, "src"), os.path.join(t, "dst")
            os.makedirs(src)
            pos, off = make_corpus(src)
            pack_corpus.pack(src, os.path.join(t, "c.pack"))
            self.assertEqual(pack_corpus.unpack(os.path.join(t, "c.pack"), dst), (3, len(pos)))
            with np.load(os.path.join(dst, "cmu22.npz")) as z:
                back = {k: z[k] for k in z.files}
            np.testing.assert_array_equal(back["positions_mm"], pos)
            self.assertEqual(back["positions_mm"].dtype, np.int16)
            np.testing.assert_array_equal(back["clip_offsets"], off)
            self.assertEqual(int(back["fps"]), 20)
            with open(os.path.join(src, "index.json"), "rb") as a, open(os.path.join(dst, "index.json"), "rb") as b:
                self.assertEqual(a.read(), b.read())

    def test_deltas_are_small_where_the_motion_is_smooth(self):
        pos = np.cumsum(np.ones((10, 22, 3), np.int16), axis=0).astype(np.int16) + 1000
        d = pack_corpus.deltas_of(pos, np.array([0, 4, 10]))
        np.testing.assert_array_equal(d[0], pos[0])
        np.testing.assert_array_equal(d[4], pos[4])  # a clip starts as it is
        self.assertTrue(np.all(d[1:4] == 1) and np.all(d[5:] == 1))
        np.testing.assert_array_equal(pack_corpus.positions_of(d, np.array([0, 4, 10])), pos)

    def test_prepare_reads_the_unpacked_folder(self):
        import prepare_cmu22
        with tempfile.TemporaryDirectory() as t:
            src, dst = os.path.join(t, "src"), os.path.join(t, "dst")
            os.makedirs(src)
            make_corpus(src, clips=(60, 70))
            pack_corpus.pack(src, os.path.join(t, "c.pack"))
            pack_corpus.unpack(os.path.join(t, "c.pack"), dst)
            with contextlib.redirect_stdout(io.StringIO()):
                prepare_cmu22.main(["--corpus", src, "-o", os.path.join(t, "a.npz")])
                prepare_cmu22.main(["--corpus", dst, "-o", os.path.join(t, "b.npz")])
            with np.load(os.path.join(t, "a.npz")) as a, np.load(os.path.join(t, "b.npz")) as b:
                np.testing.assert_array_equal(a["features"], b["features"])
                np.testing.assert_array_equal(a["text"], b["text"])

    def test_bad_packs_fail_naming_the_file(self):
        with tempfile.TemporaryDirectory() as t:
            src = os.path.join(t, "src")
            os.makedirs(src)
            make_corpus(src)
            p = os.path.join(t, "c.pack")
            pack_corpus.pack(src, p)
            with np.load(p) as z:
                d = dict(z)
            d["deltas_xz"] = d["deltas_xz"][: len(d["deltas_xz"]) // 2]
            np.savez(os.path.join(t, "cut.npz"), **d)
            with self.assertRaisesRegex(ValueError, "cut.npz: deltas_xz"):
                pack_corpus.unpack(os.path.join(t, "cut.npz"), os.path.join(t, "x"))
            with np.load(p) as z:
                d = dict(z)
            d["version"] = np.int64(7)
            np.savez(os.path.join(t, "v7.npz"), **d)
            with self.assertRaisesRegex(ValueError, "v7.npz: version 7"):
                pack_corpus.unpack(os.path.join(t, "v7.npz"), os.path.join(t, "x"))
            with open(os.path.join(t, "junk"), "wb") as f:
                f.write(b"not a pack")
            with self.assertRaisesRegex(ValueError, "junk: not a corpus pack"):
                pack_corpus.unpack(os.path.join(t, "junk"), os.path.join(t, "x"))


if __name__ == "__main__":
    unittest.main()
