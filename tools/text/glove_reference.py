#!/usr/bin/env python3
"""Reference of the C++ GloVe text encoder (engine/prediction/text-encoder.cpp), for its golden test:
writes tests/fixtures/glove-phrases.json with the encoding of a few phrases.

    /usr/bin/python3 tools/text/glove_reference.py assets/text/glove-100d.vocab -o tests/fixtures/glove-phrases.json
"""
import argparse
import json
import re
import struct

import numpy as np

STOP = set("a an the of to and in on at with is are was were be been s it its his her their this that as by".split())
PHRASES = [
    "a person walks forward",
    "Walk",
    "playground - forward jumps, turn around",
    "the man is running in a circle counterclockwise",
    "xyzzy qwertz",
    "JumpTwist walkFigure8 CleanedGRS",
    "",
]


def read_vocab(path):
    with open(path, "rb") as f:
        b = f.read()
    assert b[:8] == b"MDMPGLV1"
    n, dim = struct.unpack("<II", b[8:16])
    at, words = 16, []
    for _ in range(n):
        ln = b[at]
        words.append(b[at + 1:at + 1 + ln].decode())
        at += 1 + ln
    scale = np.frombuffer(b, "<f4", n, at).astype(np.float64)
    q = np.frombuffer(b, "i1", n * dim, at + 4 * n).reshape(n, dim).astype(np.float64)
    return {w: i for i, w in enumerate(words)}, scale, q, dim


def tokenize(text):
    """Runs of ASCII letters, lower-cased; a run is also split where a capital starts a new word
    (run-together names: "JumpTwist" -> jump twist, "CleanedGRS" -> cleaned grs, "ABCdef" -> ab cdef)."""
    return [w.lower() for w in re.findall(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+", text)]


def encode(text, index, scale, q, dim):
    words = [w for w in tokenize(text) if w not in STOP and w in index]
    if not words:
        return np.zeros(dim), words
    v = np.mean([scale[index[w]] * q[index[w]] for w in words], axis=0)
    return v, words


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("vocab")
    ap.add_argument("-o", "--out", required=True)
    a = ap.parse_args()
    index, scale, q, dim = read_vocab(a.vocab)
    cases = []
    for p in PHRASES:
        v, words = encode(p, index, scale, q, dim)
        cases.append({"text": p, "known": words, "vector": [float(x) for x in v]})
    with open(a.out, "w") as f:
        json.dump({"vocab": "assets/text/glove-100d.vocab", "cases": cases}, f)


if __name__ == "__main__":
    main()
