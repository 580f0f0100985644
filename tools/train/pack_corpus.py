#!/usr/bin/env python3
"""Packs the CMU 22-joint corpus small enough to travel with the checkout to a GPU machine, and unpacks
it there into the folder prepare_cmu22.py reads (cmu22.npz + index.json, the same arrays).

The positions are int16 millimetres; within a clip a frame differs little from the one before, so the
pack stores each clip's first frame and then frame-to-frame differences, LZMA-compressed: 23 MB for
the whole corpus against the 53 MB of its npz (a checkout travels with at most 64 MiB, the repository
included).

    /usr/bin/python3 tools/train/pack_corpus.py pack --corpus ../shared/data/cmu22 -o gpu/cmu22.pack
    /usr/bin/python3 tools/train/pack_corpus.py unpack gpu/cmu22.pack -o /tmp/cmu22
    /usr/bin/python3 tools/train/prepare_cmu22.py --corpus /tmp/cmu22 -o /tmp/cmu22-features.npz

The pack is one uncompressed npz: `deltas_xz` (uint8, the LZMA stream of the int16 deltas),
`clip_offsets` (int64), `fps` (int64), `shape` (int64 [3]), `index_json` (uint8, UTF-8 JSON) and
`version` (int64, 1). Unpacking checks the size and that no clip's sum leaves int16.
"""
import argparse
import json
import lzma
import os
import sys
import zipfile

import numpy as np

VERSION = 1


def deltas_of(pos, offsets):
    """int16 [N, J, 3] positions -> int16 deltas: each clip's first frame as it is, then differences."""
    d = pos.astype(np.int32)
    for a, b in zip(offsets[:-1], offsets[1:]):
        d[a + 1:b] = pos[a + 1:b].astype(np.int32) - pos[a:b - 1].astype(np.int32)
    if d.min() < -32768 or d.max() > 32767:
        raise ValueError("a frame-to-frame step beyond int16 (%d..%d mm)" % (d.min(), d.max()))
    return d.astype(np.int16)


def positions_of(deltas, offsets):
    pos = np.empty(deltas.shape, np.int16)
    for a, b in zip(offsets[:-1], offsets[1:]):
        s = np.cumsum(deltas[a:b].astype(np.int32), axis=0)
        if len(s) and (s.min() < -32768 or s.max() > 32767):
            raise ValueError("clip at frame %d leaves int16 when its deltas are summed" % a)
        pos[a:b] = s
    return pos


def pack(corpus, out):
    with np.load(os.path.join(corpus, "cmu22.npz")) as d:
        pos, off, fps = d["positions_mm"], d["clip_offsets"].astype(np.int64), np.int64(d["fps"])
    with open(os.path.join(corpus, "index.json"), "rb") as f:
        index = f.read()
    json.loads(index)  # fails here, not on the GPU machine
    if pos.ndim != 3 or pos.dtype != np.int16 or off[0] != 0 or off[-1] != len(pos) or np.any(np.diff(off) < 0):
        raise ValueError("%s: positions_mm int16 [N, J, 3] and clip_offsets 0..N expected" % corpus)
    xz = lzma.compress(deltas_of(pos, off).tobytes(), preset=6)
    tmp = out + ".tmp-%d" % os.getpid()
    np.savez(tmp, version=np.int64(VERSION), deltas_xz=np.frombuffer(xz, np.uint8), clip_offsets=off,
             fps=fps, shape=np.array(pos.shape, np.int64),
             index_json=np.frombuffer(index, np.uint8))
    os.replace(tmp + ".npz", out)
    return os.path.getsize(out)


def unpack(packed, out_dir):
    try:
        with np.load(packed) as z:
            p = {k: z[k] for k in z.files}
    except (OSError, ValueError, zipfile.BadZipFile) as e:
        raise ValueError("%s: not a corpus pack (%s)" % (packed, e))
    if "version" not in p or int(p["version"]) != VERSION:
        raise ValueError("%s: version %s, expected %d" % (packed, p["version"] if "version" in p else "none", VERSION))
    shape = tuple(int(x) for x in p["shape"])
    try:
        raw = lzma.decompress(p["deltas_xz"].tobytes())
    except lzma.LZMAError as e:
        raise ValueError("%s: deltas_xz: %s" % (packed, e))
    if len(raw) != 2 * int(np.prod(shape)):
        raise ValueError("%s: deltas_xz holds %d bytes for shape %s" % (packed, len(raw), shape))
    off = p["clip_offsets"]
    pos = positions_of(np.frombuffer(raw, np.int16).reshape(shape), off)
    os.makedirs(out_dir, exist_ok=True)
    tmp = os.path.join(out_dir, "cmu22.tmp-%d" % os.getpid())
    np.savez(tmp, positions_mm=pos, clip_offsets=off, fps=p["fps"])
    os.replace(tmp + ".npz", os.path.join(out_dir, "cmu22.npz"))
    with open(os.path.join(out_dir, "index.json"), "wb") as f:
        f.write(p["index_json"].tobytes())
    return len(off) - 1, len(pos)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="what", required=True)
    a_pack = sub.add_parser("pack")
    a_pack.add_argument("--corpus", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared", "data", "cmu22"))
    a_pack.add_argument("-o", "--out", required=True)
    a_unpack = sub.add_parser("unpack")
    a_unpack.add_argument("pack")
    a_unpack.add_argument("-o", "--out", required=True)
    a = ap.parse_args(argv)
    try:
        if a.what == "pack":
            print("%s: %.1f MB" % (a.out, pack(a.corpus, a.out) / 1e6))
        else:
            clips, frames = unpack(a.pack, a.out)
            print("%s: %d clips, %d frames" % (a.out, clips, frames))
    except (OSError, ValueError, KeyError) as e:
        sys.exit("pack_corpus: error: %s" % e)


if __name__ == "__main__":
    main()
