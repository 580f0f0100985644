#!/usr/bin/env python3
"""Numpy-only reader/writer of safetensors files and of the MDMP Studio model format.

The model format is described in docs/model-format.md: one safetensors file whose
``__metadata__`` holds ``mdmp.format_version`` ("1") and ``mdmp.config`` (a JSON object
serialised as a string), with upstream MDMP state-dict key names as tensor names.

Layout written by :func:`write_safetensors`:

    [8 bytes]  N, little-endian uint64: length of the JSON header
    [N bytes]  JSON header, padded with spaces to a multiple of 8 bytes
    [rest]     tensor data, little-endian, C order, tensors in sorted name order, contiguous

Only the dtypes F32, F64, I64 and I32 are supported.
"""

import json
import math
import os
import struct
import tempfile

import numpy as np

FORMAT_VERSION = "1"

_DTYPES = {
    "F32": np.dtype("<f4"),
    "F64": np.dtype("<f8"),
    "I64": np.dtype("<i8"),
    "I32": np.dtype("<i4"),
}


class FormatError(ValueError):
    """A file or a tensor set that does not follow the format."""


def _dtype_name(arr):
    kind = arr.dtype.kind
    size = arr.dtype.itemsize
    if kind == "f" and size == 4:
        return "F32"
    if kind == "f" and size == 8:
        return "F64"
    if kind == "i" and size == 8:
        return "I64"
    if kind == "i" and size == 4:
        return "I32"
    raise FormatError("unsupported dtype %s (supported: float32, float64, int64, int32)" % arr.dtype)


# --------------------------------------------------------------------------------------
# plain safetensors
# --------------------------------------------------------------------------------------

def encode_safetensors(tensors, metadata=None):
    """Return the bytes of a safetensors file holding ``tensors`` (name -> numpy array)."""
    header = {}
    if metadata is not None:
        if not isinstance(metadata, dict):
            raise FormatError("metadata must be a dict of str -> str")
        for k, v in metadata.items():
            if not isinstance(k, str) or not isinstance(v, str):
                raise FormatError("metadata entry %r: keys and values must be strings" % (k,))
        header["__metadata__"] = dict(metadata)
    blobs = []
    offset = 0
    for name in sorted(tensors):
        if not isinstance(name, str) or not name:
            raise FormatError("tensor names must be non-empty strings: %r" % (name,))
        if name == "__metadata__":
            raise FormatError("'__metadata__' is not a valid tensor name")
        arr = np.asarray(tensors[name])
        dname = _dtype_name(arr)
        data = np.ascontiguousarray(arr, dtype=_DTYPES[dname]).tobytes(order="C")
        header[name] = {
            "dtype": dname,
            "shape": [int(s) for s in arr.shape],
            "data_offsets": [offset, offset + len(data)],
        }
        blobs.append(data)
        offset += len(data)
    hjson = json.dumps(header, separators=(",", ":"), ensure_ascii=False, allow_nan=False).encode("utf-8")
    pad = (-len(hjson)) % 8
    hjson += b" " * pad
    return struct.pack("<Q", len(hjson)) + hjson + b"".join(blobs)


def _atomic_write_bytes(path, data):
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=os.path.basename(path) + ".tmp-", dir=directory)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def write_safetensors(path, tensors, metadata=None):
    """Write ``tensors`` (dict name -> numpy array) and ``metadata`` (dict str -> str) to
    ``path``. The file is written under a temporary name in the same folder and then
    renamed, so a reader never sees a partial file."""
    _atomic_write_bytes(path, encode_safetensors(tensors, metadata))


def decode_safetensors(buf, where="<buffer>"):
    """Parse safetensors bytes; returns (tensors, metadata). Raises FormatError."""
    buf = memoryview(buf)
    if len(buf) < 8:
        raise FormatError("%s: file too short (%d bytes) for a safetensors header" % (where, len(buf)))
    (n,) = struct.unpack("<Q", buf[:8])
    if n > len(buf) - 8:
        raise FormatError("%s: header length %d exceeds the file size" % (where, n))
    try:
        header = json.loads(bytes(buf[8:8 + n]).decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as e:
        raise FormatError("%s: header is not valid JSON: %s" % (where, e))
    if not isinstance(header, dict):
        raise FormatError("%s: header is not a JSON object" % where)
    data = buf[8 + n:]
    metadata = header.pop("__metadata__", None) or {}
    if not isinstance(metadata, dict) or not all(isinstance(v, str) for v in metadata.values()):
        raise FormatError("%s: __metadata__ must map strings to strings" % where)
    tensors = {}
    spans = []
    for name, info in header.items():
        if not isinstance(info, dict):
            raise FormatError("%s: tensor %s: entry is not an object" % (where, name))
        dname = info.get("dtype")
        if dname not in _DTYPES:
            raise FormatError("%s: tensor %s: unsupported dtype %r" % (where, name, dname))
        shape = info.get("shape")
        offs = info.get("data_offsets")
        if (not isinstance(shape, list) or not all(isinstance(s, int) and s >= 0 for s in shape)):
            raise FormatError("%s: tensor %s: bad shape %r" % (where, name, shape))
        if (not isinstance(offs, list) or len(offs) != 2 or not all(isinstance(o, int) for o in offs)
                or not 0 <= offs[0] <= offs[1] <= len(data)):
            raise FormatError("%s: tensor %s: bad data_offsets %r (data block is %d bytes)"
                              % (where, name, offs, len(data)))
        dt = _DTYPES[dname]
        count = math.prod(shape) if shape else 1
        if count * dt.itemsize != offs[1] - offs[0]:
            raise FormatError("%s: tensor %s: %d bytes for shape %s of %s" %
                              (where, name, offs[1] - offs[0], shape, dname))
        arr = np.frombuffer(data[offs[0]:offs[1]], dtype=dt, count=count).reshape(shape)
        tensors[name] = arr.astype(dt.newbyteorder("="), copy=True)
        if offs[1] > offs[0]:
            spans.append((offs[0], offs[1], name))
    spans.sort()
    for (b0, e0, n0), (b1, e1, n1) in zip(spans, spans[1:]):
        if b1 < e0:
            raise FormatError("%s: tensors %s and %s overlap" % (where, n0, n1))
    return tensors, dict(metadata)


def read_safetensors(path):
    """Read a safetensors file; returns (tensors: dict name -> numpy array, metadata: dict)."""
    with open(path, "rb") as f:
        buf = f.read()
    return decode_safetensors(buf, where=os.fspath(path))


# --------------------------------------------------------------------------------------
# MDMP model files
# --------------------------------------------------------------------------------------

CONFIG_FIELDS = [
    "arch", "representation", "n_feats", "n_frames", "latent_dim", "num_layers", "num_heads",
    "ff_size", "activation", "learned_variance", "use_gcn", "cond_mode", "text_embed_dim",
    "text_encoder", "text_always_masked", "cond_mask_prob", "prefix_frames", "diffusion_steps",
    "noise_schedule", "guidance", "fps", "layer_norm_eps",
]
OPTIONAL_CONFIG_FIELDS = ["name", "source"]

_FIELD_TYPES = {
    "arch": str, "representation": str, "n_feats": int, "n_frames": int, "latent_dim": int,
    "num_layers": int, "num_heads": int, "ff_size": int, "activation": str,
    "learned_variance": bool, "use_gcn": bool, "cond_mode": str, "text_embed_dim": int,
    "text_encoder": str, "text_always_masked": bool, "cond_mask_prob": float,
    "prefix_frames": int, "diffusion_steps": int, "noise_schedule": str, "guidance": float,
    "fps": float, "layer_norm_eps": float, "name": str, "source": str,
}


def validate_config(config):
    """Check the config fields (types and consistency). Raises FormatError."""
    if not isinstance(config, dict):
        raise FormatError("config must be a dict")
    for k in CONFIG_FIELDS:
        if k not in config:
            raise FormatError("config: missing field %r" % k)
    for k, v in config.items():
        if k not in _FIELD_TYPES:
            raise FormatError("config: unknown field %r" % k)
        t = _FIELD_TYPES[k]
        if t is bool:
            ok = isinstance(v, bool)
        elif t is int:
            ok = isinstance(v, int) and not isinstance(v, bool)
        elif t is float:
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        else:
            ok = isinstance(v, str)
        if not ok:
            raise FormatError("config: field %r has the wrong type (%r)" % (k, v))
    c = config
    checks = [
        (c["arch"] == "mdmp", "arch must be 'mdmp'"),
        (c["representation"] in ("hml_vec", "xyz"), "representation must be 'hml_vec' or 'xyz'"),
        (c["n_feats"] > 0 and c["n_frames"] > 0 and c["latent_dim"] > 0, "sizes must be positive"),
        (c["num_layers"] > 0 and c["num_heads"] > 0 and c["ff_size"] > 0, "sizes must be positive"),
        (c["latent_dim"] % c["num_heads"] == 0, "latent_dim must be divisible by num_heads"),
        (c["activation"] in ("gelu", "relu"), "activation must be 'gelu' or 'relu'"),
        (c["cond_mode"] in ("text", "none"), "cond_mode must be 'text' or 'none'"),
        (c["text_encoder"] in ("clip-vit-b32", "glove-mean-100d", "none"), "unknown text_encoder"),
        (c["cond_mode"] != "text" or c["text_embed_dim"] > 0, "text models need text_embed_dim > 0"),
        (c["cond_mode"] != "none" or c["text_embed_dim"] == 0, "cond_mode 'none' needs text_embed_dim 0"),
        (0 <= c["prefix_frames"] < c["n_frames"], "prefix_frames must be in [0, n_frames)"),
        (c["diffusion_steps"] > 0, "diffusion_steps must be positive"),
        (c["noise_schedule"] in ("cosine", "linear"), "noise_schedule must be 'cosine' or 'linear'"),
        (0.0 <= c["cond_mask_prob"] <= 1.0, "cond_mask_prob must be in [0, 1]"),
        (c["fps"] > 0 and c["layer_norm_eps"] > 0, "fps and layer_norm_eps must be positive"),
        (c["representation"] != "hml_vec" or c["n_feats"] in (263, 251), "hml_vec needs 263 or 251 features"),
    ]
    for ok, msg in checks:
        if not ok:
            raise FormatError("config: " + msg)


def expected_tensor_shapes(config, pe_rows=None):
    """name -> shape of every tensor a model file with ``config`` must hold.
    ``pe_rows`` defaults to max(n_frames + 1, diffusion_steps)."""
    F = config["n_feats"]
    N = config["n_frames"]
    D = config["latent_dim"]
    ff = config["ff_size"]
    Fo = 2 * F if config["learned_variance"] else F
    L = pe_rows if pe_rows is not None else min_pe_rows(config)
    s = {}
    if config["use_gcn"]:
        s["input_process.poseEmbedding.weight"] = (F, D)
        s["input_process.poseEmbedding.att"] = (N, N)
        s["output_process.poseFinal.weight"] = (D, Fo)
        s["output_process.poseFinal.att"] = (N, N)
    else:
        s["input_process.poseEmbedding.weight"] = (D, F)
        s["output_process.poseFinal.weight"] = (Fo, D)
    s["input_process.poseEmbedding.bias"] = (D,)
    s["output_process.poseFinal.bias"] = (Fo,)
    s["sequence_pos_encoder.pe"] = (L, 1, D)
    s["embed_timestep.time_embed.0.weight"] = (D, D)
    s["embed_timestep.time_embed.0.bias"] = (D,)
    s["embed_timestep.time_embed.2.weight"] = (D, D)
    s["embed_timestep.time_embed.2.bias"] = (D,)
    if config["cond_mode"] == "text":
        s["embed_text.weight"] = (D, config["text_embed_dim"])
        s["embed_text.bias"] = (D,)
    for l in range(config["num_layers"]):
        p = "seqTransEncoder.layers.%d." % l
        s[p + "self_attn.in_proj_weight"] = (3 * D, D)
        s[p + "self_attn.in_proj_bias"] = (3 * D,)
        s[p + "self_attn.out_proj.weight"] = (D, D)
        s[p + "self_attn.out_proj.bias"] = (D,)
        s[p + "linear1.weight"] = (ff, D)
        s[p + "linear1.bias"] = (ff,)
        s[p + "linear2.weight"] = (D, ff)
        s[p + "linear2.bias"] = (D,)
        for n in ("norm1", "norm2"):
            s[p + n + ".weight"] = (D,)
            s[p + n + ".bias"] = (D,)
    s["normalization.mean"] = (F,)
    s["normalization.std"] = (F,)
    return s


def min_pe_rows(config):
    return max(config["n_frames"] + 1, config["diffusion_steps"])


def validate_model(config, tensors, where="<model>"):
    """Check a (config, tensors) pair the way the engine does. Raises FormatError."""
    validate_config(config)
    pe = tensors.get("sequence_pos_encoder.pe")
    if pe is None:
        raise FormatError("%s: missing tensor sequence_pos_encoder.pe" % where)
    if pe.ndim != 3 or pe.shape[0] < min_pe_rows(config):
        raise FormatError("%s: sequence_pos_encoder.pe: shape %s, need [>=%d, 1, %d]"
                          % (where, list(pe.shape), min_pe_rows(config), config["latent_dim"]))
    expected = expected_tensor_shapes(config, pe_rows=pe.shape[0])
    for name, arr in tensors.items():
        if name == "embed_timestep.sequence_pos_encoder.pe":
            continue
        if name not in expected:
            raise FormatError("%s: unexpected tensor %s" % (where, name))
    for name, shape in expected.items():
        if name not in tensors:
            raise FormatError("%s: missing tensor %s" % (where, name))
        arr = tensors[name]
        if arr.dtype != np.float32:
            raise FormatError("%s: tensor %s: dtype %s, expected float32" % (where, name, arr.dtype))
        if tuple(arr.shape) != tuple(shape):
            raise FormatError("%s: tensor %s: shape %s, expected %s" % (where, name, list(arr.shape), list(shape)))
    if not np.all(tensors["normalization.std"] > 0):
        raise FormatError("%s: tensor normalization.std: values must be positive" % where)


def write_model(path, config, tensors, extra_metadata=None, validate=True):
    """Write an MDMP model file: ``tensors`` (float32 numpy arrays, upstream key names, plus
    normalization.mean/std) and ``config`` (dict, see docs/model-format.md)."""
    tensors = {k: np.asarray(v) for k, v in tensors.items()}
    if validate:
        validate_model(config, tensors, where=os.fspath(path))
    meta = {"mdmp.format_version": FORMAT_VERSION, "mdmp.config": json.dumps(config, allow_nan=False)}
    if extra_metadata:
        for k, v in extra_metadata.items():
            if k in meta:
                raise FormatError("metadata key %s is reserved" % k)
            meta[k] = v
    write_safetensors(path, tensors, meta)


def read_model(path, validate=True):
    """Read an MDMP model file; returns (config, tensors)."""
    tensors, meta = read_safetensors(path)
    where = os.fspath(path)
    if meta.get("mdmp.format_version") != FORMAT_VERSION:
        raise FormatError("%s: mdmp.format_version is %r, expected %r"
                          % (where, meta.get("mdmp.format_version"), FORMAT_VERSION))
    if "mdmp.config" not in meta:
        raise FormatError("%s: no mdmp.config in __metadata__" % where)
    try:
        config = json.loads(meta["mdmp.config"])
    except ValueError as e:
        raise FormatError("%s: mdmp.config is not valid JSON: %s" % (where, e))
    if validate:
        validate_model(config, tensors, where=where)
    return config, tensors
