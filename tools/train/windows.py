"""Training windows: random crops of the corpus's clips of one split, normalised, as batches
(tools/train/train.py trains on them; sampled_val.py and diagnose.py score the same windows)."""
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "text"))
import glove_reference  # noqa: E402


class Windows:
    """Random windows of `frames` feature frames from clips of one split; shorter clips are padded
    (zeros in normalised space) and masked in the loss."""

    def __init__(self, data, split, frames, min_frames, encoder, rng):
        self.frames, self.rng = frames, rng
        off = data["offsets"]
        self.clips = [k for k in range(len(off) - 1) if data["split"][k] == split and off[k + 1] - off[k] >= min_frames]
        lengths = np.array([off[k + 1] - off[k] for k in self.clips], np.int64)
        self.p = lengths / lengths.sum()
        # The split's clips normalised once, here: a batch is then copies only (128 windows took 4.6 ms
        # normalised each time, 1.9 ms as copies; on a GPU that is a share of the step).
        self.start = dict(zip(self.clips, np.concatenate([[0], np.cumsum(lengths)[:-1]]).tolist()))
        self.length = dict(zip(self.clips, lengths.tolist()))
        self.feat = np.empty((int(lengths.sum()), data["features"].shape[1]), np.float32)
        mean, std = data["mean"], data["std"]
        for k in self.clips:
            a = self.start[k]
            self.feat[a:a + self.length[k]] = (data["features"][off[k]:off[k + 1]] - mean) / std
        idx, sc, q, dim = encoder
        self.text = {k: glove_reference.encode(str(data["text"][k]), idx, sc, q, dim)[0].astype(np.float32) for k in self.clips}

    def batch(self, B):
        x = np.zeros((B, self.frames, 263), np.float32)
        mask = np.zeros((B, self.frames), np.float32)
        te = np.zeros((B, 100), np.float32)
        for b, k in enumerate(self.rng.choice(self.clips, size=B, p=self.p)):
            a, n = self.start[k], self.length[k]
            s = self.rng.integers(0, n - self.frames + 1) if n > self.frames else 0
            m = min(n, self.frames)
            x[b, :m] = self.feat[a + s:a + s + m]
            mask[b, :m] = 1
            te[b] = self.text[k]
        return torch.from_numpy(x), torch.from_numpy(mask), torch.from_numpy(te)
