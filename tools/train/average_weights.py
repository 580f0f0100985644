#!/usr/bin/env python3
"""A weighted average of the weights of model files of one lineage, as one model file.

Averaging a run's weights with those of its own fine-tuning (the same starting point, the same
normalisation) interpolates between the two models: docs/training.md, "The plain run and its
position-loss continuation averaged", measures what it does to the futures. The files must share
the architecture, the tensor names and shapes and the normalisation (Mean/Std) exactly: weights
trained against different normalisations do not mean the same thing, and the tool refuses them.
The config (and so the name and the default guidance) is the first file's unless --name is given.

    /usr/bin/python3 tools/train/average_weights.py /tmp/mdmp-train/plain/plain.safetensors \\
        /tmp/mdmp-train/pos/pos.safetensors --weights 0.5 0.5 -o /tmp/mdmp-train/average.safetensors
"""
import argparse
import json
import math
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.normpath(os.path.join(HERE, "..")))
import mdmp_format  # noqa: E402

# Not learned: copied from the first file after checking the others hold the same values.
FIXED = ("normalization.mean", "normalization.std", "sequence_pos_encoder.pe")
# Config fields that say what a file is called or how it is sampled, not what its weights compute.
DESCRIPTIVE = ("name", "source", "guidance")


class AverageError(Exception):
    pass


def average(paths, weights):
    """(config of the first file, averaged tensors). Raises AverageError naming the file and the field."""
    if len(paths) != len(weights):
        raise AverageError("%d files but %d weights" % (len(paths), len(weights)))
    if any(not math.isfinite(w) or w < 0 for w in weights) or abs(sum(weights) - 1.0) > 1e-6:
        raise AverageError("--weights must be non-negative and sum to 1 (got %s)" % " ".join("%g" % w for w in weights))
    files = []
    for p in paths:
        try:
            files.append(mdmp_format.read_model(p))
        except (OSError, ValueError) as e:
            raise AverageError(str(e) if str(e).startswith(p) else "%s: %s" % (p, e))
    (config0, tensors0), path0 = files[0], paths[0]
    for path, (config, tensors) in zip(paths[1:], files[1:]):
        for key in sorted(set(config0) | set(config)):
            if key not in DESCRIPTIVE and config0.get(key) != config.get(key):
                raise AverageError("%s: config field %s is %s, %s has %s" % (
                    path, key, json.dumps(config.get(key)), path0, json.dumps(config0.get(key))))
        if set(tensors) != set(tensors0):
            name = sorted(set(tensors) ^ set(tensors0))[0]
            raise AverageError("%s: tensor %s is in one file only (%s is the first)" % (path, name, path0))
        for name in FIXED:
            if name in tensors0 and not np.array_equal(tensors[name], tensors0[name]):
                raise AverageError("%s: tensor %s differs from %s's: not of one lineage" % (path, name, path0))
    out = {}
    for name, arr in tensors0.items():
        if name in FIXED:
            out[name] = arr
            continue
        acc = np.zeros(arr.shape, dtype=np.float64)
        for w, (_, tensors) in zip(weights, files):
            acc += w * tensors[name].astype(np.float64)
        out[name] = acc.astype(np.float32)
    return config0, out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("models", nargs="+", help="model files (.safetensors) of one lineage")
    ap.add_argument("--weights", type=float, nargs="+", required=True, help="one per file, non-negative, summing to 1")
    ap.add_argument("-o", "--out", required=True)
    ap.add_argument("--name", default="", help="the config's name (default: the first file's)")
    a = ap.parse_args(argv)
    try:
        config, tensors = average(a.models, a.weights)
        config = dict(config)
        if a.name:
            config["name"] = a.name
        meta = {"mdmp.averaged_from": json.dumps([{"file": os.path.basename(p), "weight": w} for p, w in zip(a.models, a.weights)])}
        mdmp_format.write_model(a.out, config, tensors, extra_metadata=meta)
    except AverageError as e:
        sys.exit("average_weights: error: %s" % e)
    except (OSError, ValueError) as e:
        sys.exit("average_weights: error: %s: %s" % (a.out, e))
    print("wrote %s: %s" % (a.out, ", ".join("%g x %s" % (w, p) for p, w in zip(a.models, a.weights))))


if __name__ == "__main__":
    main()
