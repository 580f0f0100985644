#!/usr/bin/env python3
"""Read and write MDMP results files (docs/results-format.md) with numpy only.

    from results_io import read_results, write_results
    r = read_results("results.npz")      # dict: arrays + r["meta"] (parsed JSON object)

The archive is a plain, uncompressed .npz without pickles: read with allow_pickle=False; strings
are 0-d unicode arrays; ``meta`` is a JSON object in a 0-d unicode array. Written under a
temporary name in the target folder and renamed when complete.
"""

import io
import json
import os
import sys
import zipfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mdmp_format  # noqa: E402

FORMAT = "mdmp-results"
FORMAT_VERSION = 1
N_JOINTS = 22

REQUIRED = ["meta", "pred_xyz", "pred_frames", "prefix_frames", "fps", "text", "seed", "guidance"]
OPTIONAL = ["pred_features", "gt_xyz", "gt_features", "unc_mode_divergence_xyz",
            "unc_mode_divergence", "unc_denoising", "unc_predicted_variance", "mpjpe_horizons_s",
            "mpjpe_mm", "steps_x0_xyz"]


class ResultsError(ValueError):
    """A results file that does not follow docs/results-format.md."""


# --------------------------------------------------------------------------------------
# writing
# --------------------------------------------------------------------------------------

def unicode_scalar(s):
    """A 0-d numpy unicode array holding ``s`` (never an object array)."""
    return np.array(str(s), dtype=np.str_)


def write_results(path, arrays, meta):
    """Write ``arrays`` (name -> numpy array; no object arrays) and ``meta`` (dict, stored as JSON
    in the 0-d unicode array ``meta``) to ``path`` (an .npz, uncompressed), atomically."""
    out = {"meta": unicode_scalar(json.dumps(meta, ensure_ascii=False, allow_nan=False))}
    for k, v in arrays.items():
        if k == "meta":
            raise ResultsError("write_results: 'meta' is written from the meta argument")
        a = np.asarray(v)
        if a.dtype == object:
            raise ResultsError("write_results: array %r is an object array (pickles are not allowed)" % k)
        out[k] = a
    buf = io.BytesIO()
    np.savez(buf, **out)
    mdmp_format._atomic_write_bytes(os.fspath(path), buf.getvalue())


# --------------------------------------------------------------------------------------
# reading
# --------------------------------------------------------------------------------------

def _fail(path, msg):
    raise ResultsError("%s: %s" % (path, msg))


def _check_f32(path, name, a, shape=None, ndim=None):
    if a.dtype != np.float32:
        _fail(path, "array '%s' has dtype %s, expected float32" % (name, a.dtype))
    if ndim is not None and a.ndim != ndim:
        _fail(path, "array '%s' has shape %s, expected %d dimensions" % (name, list(a.shape), ndim))
    if shape is not None and tuple(a.shape) != tuple(shape):
        _fail(path, "array '%s' has shape %s, expected %s" % (name, list(a.shape), list(shape)))
    if not np.all(np.isfinite(a)):
        _fail(path, "array '%s' has NaN or Inf" % name)


def _scalar(path, name, a, kind):
    if a.shape != ():
        _fail(path, "array '%s' should be a 0-d scalar, has shape %s" % (name, list(a.shape)))
    if kind == "i64" and a.dtype != np.int64:
        _fail(path, "array '%s' has dtype %s, expected int64" % (name, a.dtype))
    if kind == "f32" and a.dtype != np.float32:
        _fail(path, "array '%s' has dtype %s, expected float32" % (name, a.dtype))
    if kind == "str" and a.dtype.kind != "U":
        _fail(path, "array '%s' has dtype %s, expected a unicode string" % (name, a.dtype))
    return a[()]


def read_results(path):
    """Load and validate a results file. Returns a dict: every array of the file (numpy; 0-d
    arrays for scalars) and ``meta`` as the parsed JSON dict. Raises ResultsError (or
    FileNotFoundError) naming the file and the array."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise FileNotFoundError("%s: no such file" % path)
    if not zipfile.is_zipfile(path):
        _fail(path, "not an .npz archive")
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except ValueError as e:   # object arrays need pickles
        _fail(path, "cannot be read without pickles: %s" % e)
    except (OSError, zipfile.BadZipFile) as e:
        _fail(path, "not a readable .npz archive: %s" % e)
    for k in REQUIRED:
        if k not in arrays:
            _fail(path, "missing array '%s'" % k)
    try:
        meta = json.loads(str(_scalar(path, "meta", arrays["meta"], "str")))
    except ValueError as e:
        if isinstance(e, ResultsError):
            raise
        _fail(path, "array 'meta' is not valid JSON: %s" % e)
    if not isinstance(meta, dict):
        _fail(path, "array 'meta' is not a JSON object")
    if meta.get("format") != FORMAT:
        _fail(path, "not an MDMP results file (meta.format is %r, expected %r)" % (meta.get("format"), FORMAT))
    ver = meta.get("format_version")
    if not isinstance(ver, int) or isinstance(ver, bool) or ver < 1:
        _fail(path, "meta.format_version is %r, expected an integer >= 1" % (ver,))
    if ver > FORMAT_VERSION:
        _fail(path, "results format_version %d is newer than this reader (%d)" % (ver, FORMAT_VERSION))

    p = arrays["pred_xyz"]
    _check_f32(path, "pred_xyz", p, ndim=4)
    if p.shape[2] != N_JOINTS or p.shape[3] != 3:
        _fail(path, "array 'pred_xyz' has shape %s, expected [R, N, 22, 3]" % list(p.shape))
    R, N, J = p.shape[0], p.shape[1], p.shape[2]
    if R < 1 or N < 1:
        _fail(path, "array 'pred_xyz' is empty")
    pred_frames = int(_scalar(path, "pred_frames", arrays["pred_frames"], "i64"))
    if not 1 <= pred_frames <= N:
        _fail(path, "pred_frames %d outside [1, %d]" % (pred_frames, N))
    P = int(_scalar(path, "prefix_frames", arrays["prefix_frames"], "i64"))
    if not 0 <= P <= N:
        _fail(path, "prefix_frames %d outside [0, %d]" % (P, N))
    fps = float(_scalar(path, "fps", arrays["fps"], "f32"))
    if not fps > 0:
        _fail(path, "fps must be > 0")
    _scalar(path, "text", arrays["text"], "str")
    _scalar(path, "seed", arrays["seed"], "i64")
    g = float(_scalar(path, "guidance", arrays["guidance"], "f32"))
    if not np.isfinite(g):
        _fail(path, "guidance is not finite")

    F = None
    if "pred_features" in arrays:
        f = arrays["pred_features"]
        _check_f32(path, "pred_features", f, ndim=3)
        if f.shape[:2] != (R, N):
            _fail(path, "array 'pred_features' has shape %s, does not match pred_xyz [%d, %d, ...]" % (list(f.shape), R, N))
        F = f.shape[2]
    if "gt_xyz" in arrays:
        gt = arrays["gt_xyz"]
        _check_f32(path, "gt_xyz", gt, ndim=3)
        if gt.shape[1:] != (J, 3) or not 1 <= gt.shape[0] <= N:
            _fail(path, "array 'gt_xyz' has shape %s, expected [G, 22, 3] with 1 <= G <= %d" % (list(gt.shape), N))
        if "gt_features" in arrays:
            gf = arrays["gt_features"]
            _check_f32(path, "gt_features", gf, ndim=2)
            if gf.shape[0] != gt.shape[0] or (F is not None and gf.shape[1] != F):
                _fail(path, "array 'gt_features' has shape %s, does not match gt_xyz / pred_features" % list(gf.shape))
    elif "gt_features" in arrays:
        _fail(path, "array 'gt_features' without 'gt_xyz'")
    a, b = "unc_mode_divergence_xyz" in arrays, "unc_mode_divergence" in arrays
    if a != b:
        _fail(path, "unc_mode_divergence_xyz and unc_mode_divergence must come together")
    if a:
        _check_f32(path, "unc_mode_divergence_xyz", arrays["unc_mode_divergence_xyz"], shape=(N, J, 3))
        _check_f32(path, "unc_mode_divergence", arrays["unc_mode_divergence"], shape=(N, J))
    for k in ("unc_denoising", "unc_predicted_variance"):
        if k in arrays:
            _check_f32(path, k, arrays[k], shape=(R, N, J))
    a, b = "mpjpe_horizons_s" in arrays, "mpjpe_mm" in arrays
    if a != b:
        _fail(path, "mpjpe_horizons_s and mpjpe_mm must come together")
    if a:
        h = arrays["mpjpe_horizons_s"]
        _check_f32(path, "mpjpe_horizons_s", h, ndim=1)
        _check_f32(path, "mpjpe_mm", arrays["mpjpe_mm"], shape=h.shape)
    if "steps_x0_xyz" in arrays:
        s = arrays["steps_x0_xyz"]
        _check_f32(path, "steps_x0_xyz", s, ndim=5)
        if s.shape[1:] != (R, N, J, 3):
            _fail(path, "array 'steps_x0_xyz' has shape %s, expected [T, %d, %d, 22, 3]" % (list(s.shape), R, N))
    for key, val in (("reps", R), ("frames", N), ("prefix_frames", P)):
        if key in meta and meta[key] != val:
            _fail(path, "meta.%s is %r but the arrays say %d" % (key, meta[key], val))
    arrays["meta"] = meta
    return arrays
