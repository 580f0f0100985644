#!/usr/bin/env python3
"""PyTorch reference implementation of the MDMP network (upstream leob03/mdmp, model/mdmp.py
and model/gcn.py), written from the upstream definitions.

* Module and parameter names follow upstream exactly, so ``state_dict()`` has upstream's keys
  (including the second copy of the positional table, ``embed_timestep.sequence_pos_encoder.pe``).
* The network is generic in the config fields of docs/model-format.md.
* Public functions take and return frame-major arrays: a motion is [B, N, F].
  Upstream's [bs, F, 1, N] layout is only a different view of the same numbers: upstream's input
  GCN reshapes x to [bs, N, F] (frame-major rows) and its output GCN produces [bs, N, Fo] before
  permuting back, so every arithmetic operation here is the same as upstream's.

Run on CPU in float32 and in eval mode (dropout inactive), like upstream inference.
"""

import json
import math
import os
import sys

import numpy as np
import torch
import torch.nn as nn

_TOOLS = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if _TOOLS not in sys.path:
    sys.path.insert(0, _TOOLS)

import mdmp_format  # noqa: E402

UPSTREAM_PE_ROWS = 5000


# --------------------------------------------------------------------------------------
# building blocks (upstream names)
# --------------------------------------------------------------------------------------

class GraphConvolution(nn.Module):
    """model/gcn.py: out = att @ (x @ weight) + bias; weight [in, out], att [node_n, node_n]."""

    def __init__(self, in_features, out_features, node_n):
        super().__init__()
        self.in_features = in_features
        self.out_features = out_features
        # registration order as upstream: weight, att, bias
        self.weight = nn.Parameter(torch.empty(in_features, out_features))
        self.att = nn.Parameter(torch.empty(node_n, node_n))
        self.bias = nn.Parameter(torch.empty(out_features))
        self.reset_parameters()

    def reset_parameters(self):
        stdv = 1.0 / math.sqrt(self.weight.size(1))
        self.weight.data.uniform_(-stdv, stdv)
        self.att.data.uniform_(-stdv, stdv)
        self.bias.data.uniform_(-stdv, stdv)

    def forward(self, x):  # x [bs, node_n, in]
        support = torch.matmul(x, self.weight)
        output = torch.matmul(self.att, support)
        return output + self.bias


def sinusoid_table(d_model, max_len):
    """Upstream PositionalEncoding table, [max_len, 1, d_model], float32 arithmetic (§1.4).
    Every element depends only on its own (pos, i), so a table with fewer rows equals the first
    rows of upstream's 5000-row table bitwise."""
    pe = torch.zeros(max_len, d_model)
    position = torch.arange(0, max_len, dtype=torch.float).unsqueeze(1)
    div_term = torch.exp(torch.arange(0, d_model, 2).float() * (-np.log(10000.0) / d_model))
    pe[:, 0::2] = torch.sin(position * div_term)
    pe[:, 1::2] = torch.cos(position * div_term)
    return pe.unsqueeze(0).transpose(0, 1).contiguous()


class PositionalEncoding(nn.Module):
    def __init__(self, d_model, dropout=0.1, max_len=UPSTREAM_PE_ROWS):
        super().__init__()
        self.dropout = nn.Dropout(p=dropout)
        self.register_buffer("pe", sinusoid_table(d_model, max_len))

    def forward(self, x):  # x [seq, bs, d]
        x = x + self.pe[:x.shape[0], :]
        return self.dropout(x)


class TimestepEmbedder(nn.Module):
    def __init__(self, latent_dim, sequence_pos_encoder):
        super().__init__()
        self.latent_dim = latent_dim
        self.sequence_pos_encoder = sequence_pos_encoder
        self.time_embed = nn.Sequential(
            nn.Linear(latent_dim, latent_dim),
            nn.SiLU(),
            nn.Linear(latent_dim, latent_dim),
        )

    def forward(self, timesteps):  # [bs] int64 -> [1, bs, d]
        return self.time_embed(self.sequence_pos_encoder.pe[timesteps]).permute(1, 0, 2)


class InputProcessGCN(nn.Module):
    def __init__(self, n_feats, latent_dim, n_frames):
        super().__init__()
        self.poseEmbedding = GraphConvolution(n_feats, latent_dim, node_n=n_frames)

    def forward(self, x):  # x [bs, N, F] -> [N, bs, D]
        return self.poseEmbedding(x).permute(1, 0, 2)


class InputProcessLinear(nn.Module):
    def __init__(self, n_feats, latent_dim):
        super().__init__()
        self.poseEmbedding = nn.Linear(n_feats, latent_dim)

    def forward(self, x):  # x [bs, N, F] -> [N, bs, D]
        return self.poseEmbedding(x.permute(1, 0, 2))


class OutputProcessGCN(nn.Module):
    def __init__(self, latent_dim, out_feats, n_frames):
        super().__init__()
        self.poseFinal = GraphConvolution(latent_dim, out_feats, node_n=n_frames)

    def forward(self, h):  # h [N, bs, D] -> [bs, N, Fo]
        return self.poseFinal(h.permute(1, 0, 2))


class OutputProcessLinear(nn.Module):
    def __init__(self, latent_dim, out_feats):
        super().__init__()
        self.poseFinal = nn.Linear(latent_dim, out_feats)

    def forward(self, h):  # h [N, bs, D] -> [bs, N, Fo]
        return self.poseFinal(h).permute(1, 0, 2)


# --------------------------------------------------------------------------------------
# the network
# --------------------------------------------------------------------------------------

class MDMPRef(nn.Module):
    """MDMP with upstream's module names. ``forward`` takes frame-major tensors."""

    def __init__(self, config, pe_rows=None, dropout=0.1):
        super().__init__()
        mdmp_format.validate_config(config)
        self.config = dict(config)
        F = config["n_feats"]
        N = config["n_frames"]
        D = config["latent_dim"]
        Fo = 2 * F if config["learned_variance"] else F
        self.n_feats, self.n_frames, self.latent_dim, self.out_feats = F, N, D, Fo
        if pe_rows is None:
            pe_rows = mdmp_format.min_pe_rows(config)
        # registration order = upstream's state_dict order
        if config["use_gcn"]:
            self.input_process = InputProcessGCN(F, D, N)
        else:
            self.input_process = InputProcessLinear(F, D)
        self.sequence_pos_encoder = PositionalEncoding(D, dropout, max_len=pe_rows)
        layer = nn.TransformerEncoderLayer(
            d_model=D, nhead=config["num_heads"], dim_feedforward=config["ff_size"],
            dropout=dropout, activation=config["activation"],
            layer_norm_eps=float(config["layer_norm_eps"]))
        self.seqTransEncoder = nn.TransformerEncoder(layer, num_layers=config["num_layers"])
        self.embed_timestep = TimestepEmbedder(D, self.sequence_pos_encoder)
        if config["cond_mode"] == "text":
            self.embed_text = nn.Linear(config["text_embed_dim"], D)
        if config["use_gcn"]:
            self.output_process = OutputProcessGCN(D, Fo, N)
        else:
            self.output_process = OutputProcessLinear(D, Fo)
        self.eval()

    # ---- forward -------------------------------------------------------------------

    def timestep_token(self, t, text_embed=None, text_keep=None):
        """emb [1, bs, D] = time_embed(pe[t]) (+ embed_text(masked text))."""
        emb = self.embed_timestep(t)
        c = self.config
        if c["cond_mode"] == "text":
            bs = t.shape[0]
            E = c["text_embed_dim"]
            if c["text_always_masked"] or text_embed is None:
                cond = torch.zeros(bs, E, dtype=torch.float32, device=t.device)
            else:
                cond = text_embed
                if text_keep is not None:
                    cond = cond * text_keep.to(torch.float32).view(bs, 1)
            emb = emb + self.embed_text(cond)
        return emb

    def inject_prefix(self, x, motion):
        P = self.config["prefix_frames"]
        if motion is None or P == 0:
            return x
        x = x.clone()
        x[:, :P, :] = motion[:, :P, :]
        return x

    def forward(self, x, t, motion=None, text_embed=None, text_keep=None, return_acts=False):
        """x [B, N, F] (x_t), t [B] int64, motion [B, N, F] (normalised observed motion; its
        frames < prefix_frames replace x's), text_embed [B, E], text_keep [B] (1 = use the text,
        0 = masked). Returns out [B, N, Fo] (and a dict of activations with return_acts)."""
        assert x.dim() == 3 and x.shape[1] == self.n_frames and x.shape[2] == self.n_feats, x.shape
        emb = self.timestep_token(t, text_embed, text_keep)
        x = self.inject_prefix(x, motion)
        h = self.input_process(x)  # [N, bs, D]
        acts = {}
        if return_acts:
            acts["input"] = h.permute(1, 0, 2)
        xseq = torch.cat((emb, h), dim=0)  # [N+1, bs, D]
        xseq = self.sequence_pos_encoder(xseq)
        for i, layer in enumerate(self.seqTransEncoder.layers):
            xseq = layer(xseq)
            if return_acts:
                acts["layer%d" % i] = xseq.permute(1, 0, 2)
        out = self.output_process(xseq[1:])  # [bs, N, Fo]
        if return_acts:
            return out, acts
        return out

    # ---- weights -------------------------------------------------------------------

    def model_tensors(self):
        """Tensors for our model file (numpy float32), without the second pe copy."""
        out = {}
        for k, v in self.state_dict().items():
            if k == "embed_timestep.sequence_pos_encoder.pe":
                continue
            out[k] = v.detach().cpu().numpy().astype(np.float32, copy=True)
        return out

    def load_tensors(self, tensors):
        """Load upstream-named weights (numpy arrays or torch tensors); strict except for the
        optional second pe copy and normalization.*."""
        sd = {}
        for k, v in tensors.items():
            if k.startswith("normalization.") or k == "embed_timestep.sequence_pos_encoder.pe":
                continue
            sd[k] = torch.as_tensor(np.asarray(v) if not torch.is_tensor(v) else v).to(torch.float32)
        pe = sd["sequence_pos_encoder.pe"]
        if tuple(pe.shape) != tuple(self.sequence_pos_encoder.pe.shape):
            self.sequence_pos_encoder.pe = torch.empty_like(pe)
        sd["embed_timestep.sequence_pos_encoder.pe"] = pe
        self.load_state_dict(sd, strict=True)
        return self


def build_model(config, pe_rows=None, seed=None, perturb=False, dropout=0.1):
    """Build a model from a config dict with random weights (torch default inits; GCN uniform
    +-1/sqrt(out) as upstream). ``dropout`` acts in train mode only (upstream: 0.1). With
    ``perturb`` every parameter that the default init sets to a constant (attention/linear biases
    that start at 0, LayerNorm weights/biases) gets a small random offset, so golden data
    exercises them."""
    if seed is not None:
        torch.manual_seed(seed)
    model = MDMPRef(config, pe_rows=pe_rows, dropout=dropout)
    # nn.TransformerEncoder deep-copies one layer, so all layers start identical; draw each
    # layer's default init afresh so that layers differ (a layer-indexing bug then shows).
    with torch.no_grad():
        for layer in model.seqTransEncoder.layers:
            layer.self_attn.out_proj.reset_parameters()
            layer.self_attn._reset_parameters()
            layer.linear1.reset_parameters()
            layer.linear2.reset_parameters()
            layer.norm1.reset_parameters()
            layer.norm2.reset_parameters()
    if perturb:
        with torch.no_grad():
            for name, p in model.named_parameters():
                if name.endswith("self_attn.in_proj_bias") or name.endswith("self_attn.out_proj.bias"):
                    p.copy_(0.1 * torch.randn_like(p))
                elif ".norm" in name and name.endswith(".weight"):
                    p.copy_(1.0 + 0.1 * torch.randn_like(p))
                elif ".norm" in name and name.endswith(".bias"):
                    p.copy_(0.1 * torch.randn_like(p))
            if config["cond_mode"] == "text":
                # nonzero, clearly visible text weights
                nn.init.normal_(model.embed_text.weight, 0.0, 1.0 / math.sqrt(config["text_embed_dim"]))
    model.eval()
    return model


# --------------------------------------------------------------------------------------
# model files
# --------------------------------------------------------------------------------------

def load_model(path):
    """Read one of our model files; returns (model, config, normalization dict)."""
    config, tensors = mdmp_format.read_model(path)
    model = MDMPRef(config, pe_rows=tensors["sequence_pos_encoder.pe"].shape[0])
    model.load_tensors(tensors)
    model.eval()
    norm = {"mean": tensors["normalization.mean"], "std": tensors["normalization.std"]}
    return model, config, norm


def save_model(path, model, config, mean, std, extra_metadata=None):
    tensors = model.model_tensors()
    tensors["normalization.mean"] = np.asarray(mean, dtype=np.float32)
    tensors["normalization.std"] = np.asarray(std, dtype=np.float32)
    mdmp_format.write_model(path, config, tensors, extra_metadata=extra_metadata)


# --------------------------------------------------------------------------------------
# numpy front end
# --------------------------------------------------------------------------------------

def _t32(a):
    return None if a is None else torch.from_numpy(np.ascontiguousarray(a, dtype=np.float32))


def run_forward(model, x, t, motion=None, text_embed=None, text_keep=None):
    """numpy in, numpy out: returns {"out": [B,N,Fo], "act.input": [B,N,D], "act.layer{l}": ...}."""
    with torch.inference_mode():
        out, acts = model(_t32(x), torch.from_numpy(np.asarray(t, dtype=np.int64)), _t32(motion),
                          _t32(text_embed), _t32(text_keep), return_acts=True)
    res = {"out": out.numpy().copy()}
    for k, v in acts.items():
        res["act." + k] = v.contiguous().numpy().copy()
    return res


def config_json(config):
    return json.dumps(config, sort_keys=False)
