#!/usr/bin/env python3
"""Convert an upstream MDM/MDMP ``results.npy`` into MDMP Studio results files
(docs/results-format.md), one per sample:

    import_upstream_results.py results.npy -o OUT_DIR [--sample I] [--prefix-frames 50]
                               [--fps 20] [--guidance 2.5]

writes OUT_DIR/sample{I:02d}.npz (every sample, or only --sample I).

The input is what upstream's generate_w_gt.py / generate_w_zones.py / generate_for_meshes.py
save: a pickled dict written with np.save, holding ``motion`` float32 [R*N, 22, 3, frames] (xyz
metres), ``text`` (R*N captions), ``lengths`` int [R*N], ``num_samples`` N, ``num_repetitions`` R
and optionally ``variances`` [R*N, 3, frames, 22] (mode-divergence std, generate_w_zones). The
flat index is rep * N + sample (repetition-major).

Loading it needs numpy's allow_pickle=True, because that is upstream's format: unpickling can run
arbitrary code, so only import files you trust. The files written here contain no pickles (plain
arrays; strings as 0-d unicode arrays; meta as JSON in a 0-d unicode array).

Each output holds pred_xyz [R, frames, 22, 3], pred_frames (the sample's length), text,
prefix_frames, fps, seed -1, guidance, and, for R >= 2, unc_mode_divergence_xyz / _mean recomputed
from the repetitions (unbiased std over the first `length` frames, zero beyond). If the input has
``variances`` they are compared with the recomputed std (warning above 1e-4). There is no gt_xyz
(upstream does not save the ground truth) and no pred_features.
"""

import argparse
import os
import sys

import numpy as np

_HERE = os.path.dirname(os.path.abspath(__file__))
if _HERE not in sys.path:
    sys.path.insert(0, _HERE)

import results_io  # noqa: E402
from results_io import read_results, write_results  # noqa: E402,F401  (read_results re-exported)

PROG = "import_upstream_results"
N_JOINTS = 22
VARIANCE_TOLERANCE = 1e-4
REQUIRED_KEYS = ["motion", "text", "lengths", "num_samples", "num_repetitions"]


class ImportFailure(Exception):
    """A one-line, user-facing error."""


def _as_int(name, v):
    try:
        a = np.asarray(v)
        if a.shape != () or a.dtype.kind not in "iu":
            raise TypeError
        return int(a)
    except (TypeError, ValueError):
        raise ImportFailure("key '%s' must be an integer, got %r" % (name, v))


def load_upstream(path):
    """Read and validate an upstream results.npy. Returns a dict with motion [R*N, 22, 3, F]
    float32, text (list of str), lengths int64 [R*N], num_samples, num_repetitions, variances
    (or None)."""
    if not os.path.exists(path):
        raise ImportFailure("%s: no such file" % path)
    if not os.path.isfile(path):
        raise ImportFailure("%s: not a file" % path)
    try:
        obj = np.load(path, allow_pickle=True)
    except Exception as e:  # noqa: BLE001 - any failure to parse is reported the same way
        raise ImportFailure("%s: cannot be read as a .npy file (%s)" % (path, str(e).splitlines()[0] if str(e) else type(e).__name__))
    if isinstance(obj, np.lib.npyio.NpzFile):
        obj.close()
        raise ImportFailure("%s: is an .npz archive, not an upstream results.npy (pickled dict)" % path)
    if isinstance(obj, np.ndarray) and obj.dtype == object and obj.shape == ():
        obj = obj.item()
    if not isinstance(obj, dict):
        what = "array of shape %s" % (list(obj.shape),) if isinstance(obj, np.ndarray) else type(obj).__name__
        raise ImportFailure("%s: does not hold a dict (found %s); expected upstream's results.npy" % (path, what))
    missing = [k for k in REQUIRED_KEYS if k not in obj]
    if missing:
        raise ImportFailure("%s: missing key%s %s" % (path, "s" if len(missing) > 1 else "", ", ".join(repr(k) for k in missing)))
    N = _as_int("num_samples", obj["num_samples"])
    R = _as_int("num_repetitions", obj["num_repetitions"])
    if N < 1 or R < 1:
        raise ImportFailure("%s: num_samples (%d) and num_repetitions (%d) must be >= 1" % (path, N, R))
    motion = obj["motion"]
    if hasattr(motion, "detach"):   # a torch tensor slipped in
        motion = motion.detach().cpu().numpy()
    motion = np.asarray(motion)
    if motion.dtype.kind != "f":
        raise ImportFailure("%s: 'motion' must be a float array, got dtype %s" % (path, motion.dtype))
    if motion.ndim != 4 or motion.shape[0] != R * N or motion.shape[1] != N_JOINTS or motion.shape[2] != 3 or motion.shape[3] < 1:
        raise ImportFailure("%s: 'motion' has shape %s, expected [num_repetitions*num_samples = %d, 22, 3, frames]"
                            % (path, list(motion.shape), R * N))
    if not np.all(np.isfinite(motion)):
        raise ImportFailure("%s: 'motion' has NaN or Inf" % path)
    F = motion.shape[3]
    text = obj["text"]
    if isinstance(text, str) or not hasattr(text, "__len__") or len(text) != R * N:
        raise ImportFailure("%s: 'text' must be a list of %d captions" % (path, R * N))
    text = [str(t) for t in text]
    lengths = np.asarray(obj["lengths"])
    if hasattr(obj["lengths"], "detach"):
        lengths = obj["lengths"].detach().cpu().numpy()
    if lengths.shape != (R * N,) or lengths.dtype.kind not in "iu":
        raise ImportFailure("%s: 'lengths' has shape %s / dtype %s, expected %d integers"
                            % (path, list(lengths.shape), lengths.dtype, R * N))
    lengths = lengths.astype(np.int64)
    if lengths.min() < 1 or lengths.max() > F:
        raise ImportFailure("%s: 'lengths' must lie in [1, %d]" % (path, F))
    variances = None
    if "variances" in obj and obj["variances"] is not None:
        variances = np.asarray(obj["variances"])
        if variances.shape != (R * N, 3, F, N_JOINTS):
            raise ImportFailure("%s: 'variances' has shape %s, expected [%d, 3, %d, 22]"
                                % (path, list(variances.shape), R * N, F))
    return {"motion": motion.astype(np.float32, copy=False), "text": text, "lengths": lengths,
            "num_samples": N, "num_repetitions": R, "frames": F, "variances": variances}


def convert_sample(up, i, prefix_frames, fps, guidance, input_path, warn):
    """Arrays and meta of one sample's results file."""
    N, R, F = up["num_samples"], up["num_repetitions"], up["frames"]
    idx = [r * N + i for r in range(R)]
    pred = np.ascontiguousarray(up["motion"][idx].transpose(0, 3, 1, 2), dtype=np.float32)  # [R, F, 22, 3]
    lens = up["lengths"][idx]
    length = int(lens.min())
    if np.any(lens != lens[0]):
        warn("sample %d: the repetitions have different lengths %s; using %d" % (i, lens.tolist(), length))
    text = up["text"][idx[0]]
    arrays = {
        "pred_xyz": pred,
        "pred_frames": np.array(length, dtype=np.int64),
        "prefix_frames": np.array(int(prefix_frames), dtype=np.int64),
        "fps": np.array(float(fps), dtype=np.float32),
        "text": results_io.unicode_scalar(text),
        "seed": np.array(-1, dtype=np.int64),
        "guidance": np.array(float(guidance), dtype=np.float32),
    }
    unc = []
    if R >= 2:
        p = pred[:, :length].astype(np.float64)
        std = np.zeros((F, N_JOINTS, 3), dtype=np.float64)
        std[:length] = p.std(axis=0, ddof=1)
        arrays["unc_mode_divergence_xyz"] = std.astype(np.float32)
        arrays["unc_mode_divergence"] = std.mean(axis=-1).astype(np.float32)
        unc.append("mode_divergence")
        if up["variances"] is not None:
            v = np.asarray(up["variances"][idx[0]], dtype=np.float64).transpose(1, 2, 0)  # [F, 22, 3]
            d = float(np.abs(v[:length] - std[:length]).max())
            if not d <= VARIANCE_TOLERANCE:
                warn("sample %d: the file's 'variances' differ from the std recomputed from the "
                     "repetitions by up to %.3g (> %g)" % (i, d, VARIANCE_TOLERANCE))
    else:
        warn("sample %d: only one repetition, no mode divergence" % i)
    meta = {
        "format": results_io.FORMAT, "format_version": results_io.FORMAT_VERSION,
        "created_by": "tools/import_upstream_results.py",
        "model": "upstream", "model_file": "", "config_hash": "", "representation": "hml_vec",
        "reps": R, "frames": F, "prefix_frames": int(prefix_frames), "fps": float(fps),
        "text": text, "seed": -1, "guidance": float(guidance), "noise": "unknown",
        "input": input_path, "uncertainty": unc,
        "upstream": {"sample": i, "num_samples": N, "num_repetitions": R,
                     "flat_indices": idx, "lengths": lens.tolist(),
                     "had_variances": up["variances"] is not None},
    }
    return arrays, meta


def main(argv=None):
    ap = argparse.ArgumentParser(prog="import_upstream_results.py", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("input", help="upstream results.npy (pickled dict; loaded with allow_pickle=True)")
    ap.add_argument("-o", "--out", required=True, help="output folder (created if missing)")
    ap.add_argument("--sample", type=int, default=None, help="convert only this sample (0-based)")
    ap.add_argument("--prefix-frames", type=int, default=50, help="observed prefix frames P (default 50)")
    ap.add_argument("--fps", type=float, default=20.0, help="frames per second (default 20)")
    ap.add_argument("--guidance", type=float, default=2.5, help="guidance scale recorded in the files (default 2.5)")
    args = ap.parse_args(argv)

    def warn(msg):
        print("%s: warning: %s" % (PROG, msg), file=sys.stderr)

    try:
        if not args.fps > 0 or not np.isfinite(args.fps):
            raise ImportFailure("--fps must be > 0")
        if not np.isfinite(args.guidance):
            raise ImportFailure("--guidance must be finite")
        up = load_upstream(args.input)
        N, F = up["num_samples"], up["frames"]
        if not 0 <= args.prefix_frames < F:
            raise ImportFailure("--prefix-frames %d outside [0, %d)" % (args.prefix_frames, F))
        if args.sample is not None and not 0 <= args.sample < N:
            raise ImportFailure("--sample %d out of range: the file has %d sample%s (0..%d)"
                                % (args.sample, N, "" if N == 1 else "s", N - 1))
        samples = [args.sample] if args.sample is not None else list(range(N))
        if os.path.exists(args.out) and not os.path.isdir(args.out):
            raise ImportFailure("%s: exists and is not a folder" % args.out)
        try:
            os.makedirs(args.out, exist_ok=True)
        except OSError as e:
            raise ImportFailure("%s: cannot create the output folder (%s)" % (args.out, e.strerror or e))
        for i in samples:
            arrays, meta = convert_sample(up, i, args.prefix_frames, args.fps, args.guidance, args.input, warn)
            out = os.path.join(args.out, "sample%02d.npz" % i)
            try:
                write_results(out, arrays, meta)
            except OSError as e:
                raise ImportFailure("%s: cannot write (%s)" % (out, e.strerror or e))
            print("%s  (%d repetitions, %d frames, length %d)" % (out, up["num_repetitions"], F, int(arrays["pred_frames"])))
    except ImportFailure as e:
        print("%s: error: %s" % (PROG, e), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
