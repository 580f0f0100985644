#!/usr/bin/env python3
"""Convert an upstream MDMP checkpoint (leob03/mdmp, model*.pt) into an MDMP Studio model file.

    /usr/bin/python3 tools/convert_checkpoint.py CHECKPOINT.pt [--args args.json] \
        --mean Mean.npy --std Std.npy [--heads 4] [--name NAME] [--prefix-frames P] \
        -o OUT.safetensors

* args.json defaults to the one next to the checkpoint (upstream writes it into the training
  folder). Mean.npy / Std.npy are the HumanML3D dataset statistics (dataset/HumanML3D/, not the
  evaluator's t2m_mean.npy / t2m_std.npy) and must be given.
* Tensor names stay upstream's; clip_model.* tensors are dropped; the two copies of the
  positional table must be identical, one is kept, cut to max(n_frames + 1, diffusion_steps)
  rows. Sizes are read from the weights and checked against args.json.
* Anything not understood is refused with one line naming the file and the key, exit code 1,
  and no output file. See docs/converting.md.
"""

import argparse
import json
import math
import os
import re
import sys
import zipfile

import numpy as np

_HERE = os.path.dirname(os.path.abspath(__file__))
if _HERE not in sys.path:
    sys.path.insert(0, _HERE)

import mdmp_format  # noqa: E402

PE_KEY = "sequence_pos_encoder.pe"
PE_COPY_KEY = "embed_timestep.sequence_pos_encoder.pe"

_LAYER_RE = re.compile(r"^seqTransEncoder\.layers\.(\d+)\.(.+)$")
_LAYER_SUFFIXES = {
    "self_attn.in_proj_weight", "self_attn.in_proj_bias", "self_attn.out_proj.weight",
    "self_attn.out_proj.bias", "linear1.weight", "linear1.bias", "linear2.weight", "linear2.bias",
    "norm1.weight", "norm1.bias", "norm2.weight", "norm2.bias",
}
_FIXED_KEYS = {
    "input_process.poseEmbedding.weight", "input_process.poseEmbedding.att",
    "input_process.poseEmbedding.bias", PE_KEY, PE_COPY_KEY,
    "embed_timestep.time_embed.0.weight", "embed_timestep.time_embed.0.bias",
    "embed_timestep.time_embed.2.weight", "embed_timestep.time_embed.2.bias",
    "embed_text.weight", "embed_text.bias",
    "output_process.poseFinal.weight", "output_process.poseFinal.att", "output_process.poseFinal.bias",
}

# upstream parser defaults (utils/parser_util.py) for arguments missing from args.json
_ARG_DEFAULTS = {"diffusion_steps": 50, "noise_schedule": "cosine", "cond_mask_prob": 0.1,
                 "unconstrained": False, "arch": "trans_enc"}

_DATASETS = {"humanml": (263, 20.0), "kit": (251, 12.5)}
UPSTREAM_N_FRAMES = 196  # max_frames of every upstream script (GCN node_n)


class Refusal(Exception):
    def __init__(self, where, key, what):
        super().__init__("%s: %s: %s" % (where, key, what) if key else "%s: %s" % (where, what))


def _warn(msg):
    print("convert_checkpoint: warning: " + msg, file=sys.stderr)


def load_checkpoint(path):
    """Returns an ordered dict name -> torch tensor (the state_dict)."""
    import torch
    if not os.path.isfile(path):
        raise Refusal(path, None, "no such file")
    with open(path, "rb") as f:
        head = f.read(2)
    if not zipfile.is_zipfile(path) and not (len(head) == 2 and head[0] == 0x80):
        raise Refusal(path, None, "not a torch checkpoint (neither a torch.save zip archive nor a pickle)")
    try:
        # weights_only: tensors and plain containers only, never arbitrary pickled objects
        obj = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:
        msg = " ".join(str(e).split())
        if "Weights only load failed" in msg:
            raise Refusal(path, None, "holds pickled objects other than tensors and plain containers "
                                      "(only weights-only loading is done); not an MDMP model checkpoint")
        raise Refusal(path, None, "not a loadable torch checkpoint (%s)" % (msg[:160] or type(e).__name__))
    if not isinstance(obj, dict):
        raise Refusal(path, None, "holds a %s, not a state_dict" % type(obj).__name__)
    if obj and all(torch.is_tensor(v) for v in obj.values()):
        sd = obj
    else:
        wrapped = [k for k in ("model", "state_dict") if k in obj and isinstance(obj[k], dict)]
        others_tensors = [k for k, v in obj.items() if torch.is_tensor(v)]
        if len(wrapped) != 1 or others_tensors:
            raise Refusal(path, None, "not a bare state_dict nor a dict with one 'model' or "
                                      "'state_dict' entry (top-level keys: %s)"
                          % ", ".join(sorted(map(str, obj.keys())))[:300])
        sd = obj[wrapped[0]]
        bad = [k for k, v in sd.items() if not torch.is_tensor(v)]
        if not sd or bad:
            raise Refusal(path, "%s.%s" % (wrapped[0], bad[0]) if bad else wrapped[0],
                          "entry is not a tensor" if bad else "empty state_dict")
    for k in sd:
        if not isinstance(k, str):
            raise Refusal(path, repr(k), "tensor name is not a string")
    return sd


def _bool_arg(v):
    # upstream parses --use_gcn etc. with type=bool: any non-empty string is True
    if isinstance(v, bool):
        return v
    if isinstance(v, str):
        return bool(v)
    if isinstance(v, (int, float)):
        return bool(v)
    raise ValueError(repr(v))


def convert(ckpt_path, args_path, mean_path, std_path, heads=4, name=None, prefix_frames=None):
    """Returns (config, tensors as numpy, notes). Raises Refusal."""
    import torch

    if not mean_path or not std_path:
        raise Refusal("Mean.npy/Std.npy", None,
                      "the dataset statistics are required: give --mean and --std "
                      "(dataset/HumanML3D/Mean.npy and Std.npy)")

    # ---- args.json ----
    if not os.path.isfile(args_path):
        raise Refusal(args_path, None, "args.json not found (give --args)")
    try:
        with open(args_path) as f:
            targs = json.load(f)
    except (OSError, ValueError) as e:
        raise Refusal(args_path, None, "not readable JSON (%s)" % e)
    if not isinstance(targs, dict):
        raise Refusal(args_path, None, "not a JSON object")

    def arg(key, required=False):
        if key in targs:
            return targs[key]
        if required:
            raise Refusal(args_path, key, "missing")
        if key in _ARG_DEFAULTS:
            _warn("%s: %s missing, using upstream's default %r" % (args_path, key, _ARG_DEFAULTS[key]))
            return _ARG_DEFAULTS[key]
        return None

    dataset = arg("dataset", required=True)
    if not isinstance(dataset, str) or dataset not in _DATASETS:
        raise Refusal(args_path, "dataset", "%r is not supported (humanml or kit)" % (dataset,))
    n_feats_ds, fps = _DATASETS[dataset]
    if arg("arch") != "trans_enc":
        raise Refusal(args_path, "arch", "%r is not supported (trans_enc)" % (targs.get("arch"),))
    if targs.get("emb_trans_dec") not in (None, False):
        raise Refusal(args_path, "emb_trans_dec", "must be false")
    try:
        unconstrained = _bool_arg(arg("unconstrained"))
    except ValueError:
        raise Refusal(args_path, "unconstrained", "not a boolean")
    T = arg("diffusion_steps")
    if not isinstance(T, int) or isinstance(T, bool) or T < 1:
        raise Refusal(args_path, "diffusion_steps", "must be a positive integer, got %r" % (T,))
    schedule = arg("noise_schedule")
    if schedule not in ("cosine", "linear"):
        raise Refusal(args_path, "noise_schedule", "%r is not supported (cosine or linear)" % (schedule,))
    cmp_ = arg("cond_mask_prob")
    if not isinstance(cmp_, (int, float)) or isinstance(cmp_, bool) or not 0 <= cmp_ <= 1:
        raise Refusal(args_path, "cond_mask_prob", "must be a number in [0, 1], got %r" % (cmp_,))
    if prefix_frames is None:
        prefix_frames = arg("emb_motion_len")
        if prefix_frames is None:
            raise Refusal(args_path, "emb_motion_len", "missing (give --prefix-frames)")
    if not isinstance(prefix_frames, int) or isinstance(prefix_frames, bool):
        raise Refusal(args_path, "emb_motion_len", "not an integer: %r" % (prefix_frames,))

    # ---- checkpoint ----
    sd = load_checkpoint(ckpt_path)
    P = ckpt_path
    notes = []
    dropped = [k for k in sd if k.startswith("clip_model.")]
    if dropped:
        notes.append("dropped %d clip_model.* tensors" % len(dropped))
    sd = {k: v for k, v in sd.items() if not k.startswith("clip_model.")}

    layer_ids = set()
    for k, v in sd.items():
        m = _LAYER_RE.match(k)
        if m:
            if m.group(2) not in _LAYER_SUFFIXES:
                raise Refusal(P, k, "unknown key")
            layer_ids.add(int(m.group(1)))
        elif k not in _FIXED_KEYS:
            raise Refusal(P, k, "unknown key")
        if v.dtype != torch.float32:
            raise Refusal(P, k, "dtype %s, expected float32" % str(v.dtype).replace("torch.", ""))

    def need(k):
        if k not in sd:
            raise Refusal(P, k, "missing key")
        return sd[k]

    def ndim(k, n):
        t = need(k)
        if t.dim() != n:
            raise Refusal(P, k, "shape %s, expected %d dimensions" % (list(t.shape), n))
        return t

    use_gcn = "input_process.poseEmbedding.att" in sd or "output_process.poseFinal.att" in sd
    w_in = ndim("input_process.poseEmbedding.weight", 2)
    if use_gcn:
        F, D = w_in.shape
        N = ndim("input_process.poseEmbedding.att", 2).shape[0]
    else:
        D, F = w_in.shape
        N = UPSTREAM_N_FRAMES
    b_out = ndim("output_process.poseFinal.bias", 1)
    Fo = b_out.shape[0]
    if Fo == 2 * F:
        lv = True
    elif Fo == F:
        lv = False
    else:
        raise Refusal(P, "output_process.poseFinal.bias",
                      "shape %s, expected [%d] or [%d] (features from input_process.poseEmbedding.weight)"
                      % (list(b_out.shape), F, 2 * F))
    if not layer_ids:
        raise Refusal(P, "seqTransEncoder.layers.0.linear1.weight", "missing key")
    num_layers = max(layer_ids) + 1
    for l in range(num_layers):
        if l not in layer_ids:
            raise Refusal(P, "seqTransEncoder.layers.%d.*" % l, "missing layer")
    ff = ndim("seqTransEncoder.layers.0.linear1.weight", 2).shape[0]
    has_text = "embed_text.weight" in sd or "embed_text.bias" in sd
    E = ndim("embed_text.weight", 2).shape[1] if has_text else 0
    pe = ndim(PE_KEY, 3)

    # ---- cross-checks with args.json ----
    if F != n_feats_ds:
        raise Refusal(P, "input_process.poseEmbedding.weight",
                      "%d features, but dataset %r in %s has %d" % (F, dataset, args_path, n_feats_ds))
    if arg("latent_dim", required=True) != D:
        raise Refusal(P, "input_process.poseEmbedding.weight",
                      "latent width %d, but %s says latent_dim %r" % (D, args_path, targs["latent_dim"]))
    if arg("layers", required=True) != num_layers:
        raise Refusal(P, "seqTransEncoder.layers",
                      "%d layers, but %s says layers %r" % (num_layers, args_path, targs["layers"]))
    if "use_gcn" in targs:
        try:
            a_gcn = _bool_arg(targs["use_gcn"])
        except ValueError:
            raise Refusal(args_path, "use_gcn", "not a boolean")
        if a_gcn != use_gcn:
            raise Refusal(P, "input_process.poseEmbedding.att",
                          "%s, but %s says use_gcn %r" % ("present" if use_gcn else "absent",
                                                         args_path, targs["use_gcn"]))
    for key in ("lv", "learning_var"):
        if key in targs:
            try:
                if _bool_arg(targs[key]) != lv:
                    _warn("%s says %s %r but output_process.poseFinal.bias has %d channels: using %s "
                          "(upstream does not restore %s from args.json)"
                          % (args_path, key, targs[key], Fo, "learned variance" if lv else "fixed variance", key))
            except ValueError:
                pass
    if unconstrained and has_text:
        raise Refusal(P, "embed_text.weight", "present, but %s says unconstrained" % args_path)
    if not unconstrained and not has_text:
        raise Refusal(P, "embed_text.weight", "missing key (text model: dataset %r, not unconstrained)" % dataset)
    if has_text and E != 512:
        raise Refusal(P, "embed_text.weight", "text width %d, expected 512 (CLIP ViT-B/32)" % E)
    if heads < 1 or D % heads != 0:
        raise Refusal(P, "seqTransEncoder.layers.0.self_attn.in_proj_weight",
                      "latent width %d is not divisible by --heads %d" % (D, heads))
    if not 0 <= prefix_frames < N:
        raise Refusal(args_path, "emb_motion_len", "%d is not in [0, %d)" % (prefix_frames, N))

    guidance = 2.5 if cmp_ > 0 else 1.0  # upstream: guidance_param = 1 if cond_mask_prob == 0
    config = {
        "arch": "mdmp",
        "representation": "hml_vec",
        "n_feats": F,
        "n_frames": N,
        "latent_dim": D,
        "num_layers": num_layers,
        "num_heads": heads,
        "ff_size": ff,
        "activation": "gelu",
        "learned_variance": lv,
        "use_gcn": use_gcn,
        "cond_mode": "text" if has_text else "none",
        "text_embed_dim": E,
        "text_encoder": "clip-vit-b32" if has_text else "none",
        "text_always_masked": True,
        "cond_mask_prob": float(cmp_),
        "prefix_frames": prefix_frames,
        "diffusion_steps": T,
        "noise_schedule": schedule,
        "guidance": guidance,
        "fps": fps,
        "layer_norm_eps": 1e-5,
        "name": name if name else os.path.splitext(os.path.basename(ckpt_path))[0],
        "source": "upstream MDMP checkpoint %s" % os.path.join(
            os.path.basename(os.path.dirname(os.path.abspath(ckpt_path))), os.path.basename(ckpt_path)),
    }
    try:
        mdmp_format.validate_config(config)
    except mdmp_format.FormatError as e:
        raise Refusal(P, None, str(e))

    # ---- shapes of every key ----
    L = mdmp_format.min_pe_rows(config)
    expected = mdmp_format.expected_tensor_shapes(config, pe_rows=pe.shape[0])
    del expected["normalization.mean"], expected["normalization.std"]
    for k in sd:
        if k != PE_COPY_KEY and k not in expected:
            raise Refusal(P, k, "unexpected key for this configuration")
    for k, shape in expected.items():
        t = need(k)
        if tuple(t.shape) != tuple(shape):
            raise Refusal(P, k, "shape %s, expected %s" % (list(t.shape), list(shape)))
    if pe.shape[0] < L:
        raise Refusal(P, PE_KEY, "%d rows, need at least max(n_frames + 1, diffusion_steps) = %d" % (pe.shape[0], L))
    if PE_COPY_KEY in sd:
        cp = sd[PE_COPY_KEY]
        if tuple(cp.shape) != tuple(pe.shape) or not torch.equal(cp, pe):
            raise Refusal(P, PE_COPY_KEY, "differs from %s" % PE_KEY)
    else:
        notes.append("no %s (upstream stores the table twice)" % PE_COPY_KEY)

    # ---- values ----
    tensors = {}
    for k in expected:
        a = sd[k].detach().contiguous().numpy().astype(np.float32, copy=True)
        if not np.all(np.isfinite(a)):
            bad = int(np.size(a) - np.count_nonzero(np.isfinite(a)))
            raise Refusal(P, k, "%d non-finite values (NaN/Inf)" % bad)
        tensors[k] = a
    if PE_COPY_KEY in sd and not np.all(np.isfinite(sd[PE_COPY_KEY].numpy())):
        raise Refusal(P, PE_COPY_KEY, "non-finite values (NaN/Inf)")
    tensors[PE_KEY] = tensors[PE_KEY][:L].copy()
    ref = _sinusoid(L, D)
    err = float(np.max(np.abs(tensors[PE_KEY][:, 0, :].astype(np.float64) - ref)))
    if err > 1e-4:
        raise Refusal(P, PE_KEY, "is not the sinusoidal table (max deviation %.3g)" % err)

    # ---- normalisation ----
    for what, path in (("mean", mean_path), ("std", std_path)):
        if not os.path.isfile(path):
            raise Refusal(path, None, "no such file (--%s)" % what)
        try:
            a = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as e:
            raise Refusal(path, None, "not a numpy .npy array (%s)" % e)
        if a.shape != (F,):
            raise Refusal(path, None, "shape %s, expected (%d,)" % (a.shape, F))
        if a.dtype.kind not in "fiu":
            raise Refusal(path, None, "dtype %s is not numeric" % a.dtype)
        if a.dtype != np.float32:
            notes.append("%s: %s cast to float32" % (os.path.basename(path), a.dtype))
        a = a.astype(np.float64)
        if not np.all(np.isfinite(a)):
            raise Refusal(path, None, "non-finite values")
        if what == "std" and not np.all(a > 0):
            raise Refusal(path, None, "std must be positive (%d values <= 0)" % int(np.sum(~(a > 0))))
        a32 = a.astype(np.float32)
        if what == "std" and not np.all(a32 > 0):
            raise Refusal(path, None, "std underflows to 0 in float32")
        tensors["normalization." + what] = a32

    try:
        mdmp_format.validate_model(config, tensors, where=P)
    except mdmp_format.FormatError as e:
        raise Refusal(P, None, str(e))
    return config, tensors, notes


def _sinusoid(rows, d):
    pos = np.arange(rows, dtype=np.float64)[:, None]
    div = np.exp(np.arange(0, d, 2, dtype=np.float64) * (-math.log(10000.0) / d))
    pe = np.zeros((rows, d))
    pe[:, 0::2] = np.sin(pos * div)
    pe[:, 1::2] = np.cos(pos * div)
    return pe


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoint", help="upstream model*.pt")
    ap.add_argument("--args", help="training args.json (default: next to the checkpoint)")
    ap.add_argument("--mean", help="dataset Mean.npy (HumanML3D), required")
    ap.add_argument("--std", help="dataset Std.npy (HumanML3D), required")
    ap.add_argument("--heads", type=int, default=4, help="attention heads (upstream hard-codes 4)")
    ap.add_argument("--name", help="model name stored in the config (default: checkpoint file name)")
    ap.add_argument("--prefix-frames", type=int, default=None,
                    help="observed prefix frames (default: emb_motion_len from args.json)")
    ap.add_argument("-o", "--output", required=True, help="output .safetensors")
    a = ap.parse_args(argv)
    args_path = a.args or os.path.join(os.path.dirname(os.path.abspath(a.checkpoint)), "args.json")
    try:
        out_dir = os.path.dirname(os.path.abspath(a.output))
        if not os.path.isdir(out_dir):
            raise Refusal(a.output, None, "output folder %s does not exist" % out_dir)
        config, tensors, notes = convert(a.checkpoint, args_path, a.mean, a.std, heads=a.heads,
                                         name=a.name, prefix_frames=a.prefix_frames)
        mdmp_format.write_model(a.output, config, tensors)
    except (Refusal, OSError, mdmp_format.FormatError) as e:
        print("convert_checkpoint: error: %s" % " ".join(str(e).split()), file=sys.stderr)
        return 1
    for n in notes:
        print("convert_checkpoint: " + n, file=sys.stderr)
    print("wrote %s: %s, %d features, %d frames, latent %d, %d layers, %s variance, text %s" % (
        a.output, config["name"], config["n_feats"], config["n_frames"], config["latent_dim"],
        config["num_layers"], "learned" if config["learned_variance"] else "fixed",
        "always masked (upstream)" if config["cond_mode"] == "text" else "none"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
