#!/usr/bin/env python3
"""Trains a small MDMP on the CMU corpus features (tools/train/prepare_cmu22.py) with the paper's
recipe: x0 prediction, cosine schedule, 50 steps, the first 50 frames injected as the observed prefix,
text (mean-pooled GloVe, assets/text/glove-100d.vocab) masked for 10 % of samples so guidance works,
optional learned variance (hybrid loss). The network is tools/reference/mdmp_ref.py, i.e. exactly
what the engine runs, and the result is written in the engine's model format.

    /usr/bin/python3 tools/train/train.py --data /tmp/mdmp-train/cmu22-features.npz --max-steps 1650 --minutes 82 \\
        -o assets/models/mdmp-cmu22-small.safetensors --log /tmp/mdmp-train/loss.csv

Deterministic for a seed on the CPU (torch.use_deterministic_algorithms; one data order).
"""
import argparse
import csv
import math
import os
import sys
import time

import numpy as np

# Debian's torch runs elementwise ops on an OpenMP pool and GEMMs on OpenBLAS's: busy-waiting
# OpenMP workers steal the cores from the GEMMs (3-4x slower on 2 cores). Must be set before torch.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
import torch  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.path[:0] = [os.path.join(HERE, ".."), os.path.join(HERE, "..", "reference"), os.path.join(HERE, "..", "text")]
import diffusion_ref  # noqa: E402
import glove_reference  # noqa: E402
import humanml_ref  # noqa: E402
import mdmp_ref  # noqa: E402
import sampled_val  # noqa: E402
from windows import Windows  # noqa: E402


def make_config(a):
    return {
        "arch": "mdmp", "representation": "hml_vec", "n_feats": 263, "n_frames": a.frames, "latent_dim": a.latent,
        "num_layers": a.layers, "num_heads": a.heads, "ff_size": a.ff, "activation": "gelu", "learned_variance": bool(a.lv),
        "use_gcn": True, "cond_mode": "text", "text_embed_dim": 100, "text_encoder": "glove-mean-100d", "text_always_masked": False,
        "cond_mask_prob": a.cond_mask_prob, "prefix_frames": a.prefix, "diffusion_steps": 50, "noise_schedule": "cosine",
        "guidance": a.guidance, "fps": 20.0, "layer_norm_eps": 1e-5, "name": a.name,
        "source": "tools/train/train.py on the CMU 22-joint corpus (mocap.cs.cmu.edu)",
    }


POSE = slice(3, 193)  # root height, joint positions and rotations: channels whose change per frame is motion


def velocity_loss(x0, x0_hat, mask, prefix, boundary_weight):
    """MSE of the per-frame change of the pose channels (MDM's velocity loss, in feature space), over
    pairs of valid frames; the pair (prefix - 1, prefix), where the prediction meets the observed
    motion, weighted by boundary_weight."""
    d = (x0[:, 1:, POSE] - x0[:, :-1, POSE]) - (x0_hat[:, 1:, POSE] - x0_hat[:, :-1, POSE])
    w = (mask[:, 1:] * mask[:, :-1]).clone()
    if 0 < prefix < x0.shape[1]:
        w[:, prefix - 1] *= boundary_weight
    return (d ** 2 * w.unsqueeze(-1)).sum() / (w.sum() * d.shape[-1]).clamp(min=1)


def position_loss(x0, x0_hat, mask, prefix, mean, std):
    """Squared distance in m^2 between the global joints of the future as `mdmp predict` assembles it
    (the observed prefix, then the predicted frames, the trajectory integrated across both) and the
    truth's, mean over joints and valid predicted frames. Unlike the feature MSE it sees where the
    integrated root velocities take the body."""
    joined = torch.cat([x0[:, :prefix], x0_hat[:, prefix:]], dim=1) * std + mean
    truth = humanml_ref.recover_from_ric_torch(x0 * std + mean)
    d = ((humanml_ref.recover_from_ric_torch(joined) - truth) ** 2).sum(-1).mean(-1)
    w = mask.clone()
    w[:, :prefix] = 0
    return (d * w).sum() / w.sum().clamp(min=1)


def losses(model, diff, sched, x0, mask, te, keep, t, noise, lv, vb_weight=1.0, root_weight=1.0, vel_weight=0.0, prefix=50,
           boundary_weight=1.0, pos_weight=0.0, norm=None, with_position=False, bf16=False):
    """(loss, feature MSE, variational term[, position loss in m^2 when with_position]). With bf16
    the network's matrix products run in bfloat16 (autocast); its output and every loss are float32."""
    ab = torch.from_numpy(sched.alphas_cumprod)[t.cpu()].float().to(x0.device).view(-1, 1, 1)
    xt = ab.sqrt() * x0 + (1 - ab).sqrt() * noise
    with torch.autocast(x0.device.type, dtype=torch.bfloat16, enabled=bf16):
        out = model(xt, t, x0, te, keep)
    out = out.float()
    F = 263
    x0_hat = out[..., :F]
    m = mask.unsqueeze(-1)
    err = (x0 - x0_hat) ** 2 * m
    mse = err.sum() / (m.sum() * F)
    # Root channels 0..3 (yaw velocity, planar velocity, height) may be weighted up: their errors are
    # integrated into the trajectory. With weight 1 this is exactly the MSE.
    w = torch.ones(F, device=x0.device)
    w[:4] = root_weight
    fit = (err * w).sum() / (m.sum() * w.sum())
    if vel_weight > 0:
        fit = fit + vel_weight * velocity_loss(x0, x0_hat, mask, prefix, boundary_weight)
    pos = position_loss(x0, x0_hat, mask, prefix, *norm) if pos_weight > 0 or with_position else None
    if pos_weight > 0:
        fit = fit + pos_weight * pos
    if not lv:
        return (fit, mse, torch.zeros(())) + ((pos,) if with_position else ())
    # Variational term with the mean detached (upstream's hybrid loss), in bits, mean over elements.
    frozen = torch.cat([x0_hat.detach(), out[..., F:]], dim=-1)
    _, logvar_p = diff.variance_from_output(frozen, t, xt.shape)
    mean_p = diffusion_ref.extract(sched.posterior_mean_coef1, t, xt.shape) * x0_hat.detach() + \
        diffusion_ref.extract(sched.posterior_mean_coef2, t, xt.shape) * xt
    mean_q = diffusion_ref.extract(sched.posterior_mean_coef1, t, xt.shape) * x0 + diffusion_ref.extract(sched.posterior_mean_coef2, t, xt.shape) * xt
    logvar_q = diffusion_ref.extract(sched.posterior_log_variance_clipped, t, xt.shape)
    kl = 0.5 * (-1.0 + logvar_p - logvar_q + torch.exp(logvar_q - logvar_p) + (mean_q - mean_p) ** 2 * torch.exp(-logvar_p)) / math.log(2.0)
    # t = 0: Gaussian negative log-likelihood of x0 (upstream used image-style discretised bins here).
    nll = 0.5 * (logvar_p + (x0 - mean_p) ** 2 * torch.exp(-logvar_p) + math.log(2 * math.pi)) / math.log(2.0)
    vb = torch.where((t == 0).view(-1, 1, 1), nll, kl).mean()
    return (fit + vb_weight * vb, mse, vb) + ((pos,) if with_position else ())


def learning_rate(a, step):
    """Linear warm-up, then cosine decay to 10 % over --max-steps (constant when it is 0)."""
    if step < a.warmup:
        return a.lr * (step + 1) / a.warmup
    if not a.max_steps:
        return a.lr
    p = min(1.0, (step - a.warmup) / max(1, a.max_steps - a.warmup))
    return a.lr * (0.1 + 0.9 * 0.5 * (1.0 + math.cos(math.pi * p)))


def load_checkpoint(path, device, keys):
    """A --checkpoint file, or a one-line exit naming it. torch's default unpickler: torch 1.13's
    weights-only one cannot read floats; torch >= 2.6 uses its weights-only one by default, and a
    checkpoint holds only tensors, numbers, strings and plain containers."""
    if not os.path.isfile(path):
        sys.exit("train: error: %s: no such file" % path)
    try:
        ck = torch.load(path, map_location=device)
    except Exception as e:  # torch raises several kinds for a damaged file
        sys.exit("train: error: %s: not a training checkpoint (%s)" % (path, (str(e).strip().splitlines() or [type(e).__name__])[0][:200]))
    missing = [k for k in keys if not isinstance(ck, dict) or k not in ck]
    if missing:
        sys.exit("train: error: %s: not a training checkpoint (no %s)" % (path, missing[0]))
    return ck


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True)
    ap.add_argument("-o", "--out", required=True)
    ap.add_argument("--log", default="")
    ap.add_argument("--minutes", type=float, default=110.0)
    ap.add_argument("--max-steps", type=int, default=0, help="length of the learning-rate schedule (and a stop)")
    ap.add_argument("--stop-after", type=int, default=0, help="stop after this step without changing the schedule (to repeat a timed run)")
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--lr", type=float, default=5e-4)
    ap.add_argument("--clip", type=float, default=1.0, help="gradient-norm clipping (0: off)")
    ap.add_argument("--latent", type=int, default=256)
    ap.add_argument("--layers", type=int, default=4)
    ap.add_argument("--heads", type=int, default=4)
    ap.add_argument("--ff", type=int, default=512)
    ap.add_argument("--frames", type=int, default=196)
    ap.add_argument("--prefix", type=int, default=50)
    ap.add_argument("--lv", type=int, default=1)
    ap.add_argument("--vb-weight", type=float, default=-1.0,
                    help="weight of the variational term per step; default T/1000 (= the paper's 0.001 on the summed bound)")
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--dropout", type=float, default=0.1, help="dropout of the positional encoding and the transformer layers (upstream: 0.1)")
    ap.add_argument("--cond-mask-prob", type=float, default=0.1)
    ap.add_argument("--guidance", type=float, default=2.5)
    ap.add_argument("--seed", type=int, default=10)
    ap.add_argument("--val-every", type=int, default=200)
    ap.add_argument("--val-sample-every", type=int, default=0,
                    help="every N steps also sample whole futures of --val-sample-windows validation windows and log their error in mm "
                         "(sampled_val.py; 0: off)")
    ap.add_argument("--val-sample-windows", type=int, default=16)
    ap.add_argument("--name", default="mdmp-cmu22-small")
    ap.add_argument("--checkpoint", default="", help="save training state here every --checkpoint-every steps")
    ap.add_argument("--checkpoint-every", type=int, default=500)
    ap.add_argument("--resume", default="", help="continue from a --checkpoint file")
    ap.add_argument("--init", default="", help="start from the weights of a --checkpoint file (fresh optimiser and schedule: fine-tuning)")
    ap.add_argument("--root-weight", type=float, default=1.0, help="loss weight of the root channels 0..3 (1: the paper's plain MSE)")
    ap.add_argument("--init-model", default="",
                    help="start from a model file's weights and normalisation (fresh optimiser and schedule: fine-tuning)")
    ap.add_argument("--vel-weight", type=float, default=0.0, help="weight of the velocity loss on the pose channels (0: the paper's plain MSE)")
    ap.add_argument("--boundary-weight", type=float, default=1.0,
                    help="velocity loss: weight of the step from the last observed frame to the first predicted one")
    ap.add_argument("--pos-weight", type=float, default=0.0,
                    help="weight of the loss on the future's global joint positions in m^2 (MDM's geometric loss, with the trajectory; 0: off)")
    ap.add_argument("--geometric-from", type=int, default=1, metavar="STEP",
                    help="the velocity and position losses count from this step on (steps counted from 1, as in the log); "
                    "before it the plain x0 MSE, within one schedule and optimiser")
    ap.add_argument("--ema", type=float, default=0.0, help="exponential moving average of the weights with this decay (0: off); "
                    "the average is what is validated and written")
    ap.add_argument("--bf16", action="store_true",
                    help="the network's matrix products in bfloat16 (autocast; losses, weights and optimiser in float32): "
                    "2x faster on CPUs with AVX512-BF16")
    a = ap.parse_args(argv)
    if sum(bool(x) for x in (a.resume, a.init, a.init_model)) > 1:
        ap.error("--resume continues a run, --init and --init-model start a new one from weights: give one of them")
    if not 0.0 <= a.dropout < 1.0:
        ap.error("--dropout: must be in [0, 1), got %g" % a.dropout)
    if a.vb_weight < 0:
        a.vb_weight = 50 / 1000.0

    torch.manual_seed(a.seed)
    rng = np.random.default_rng(a.seed)
    device = torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if device.type == "cpu":
        torch.set_num_threads(os.cpu_count())
        torch.use_deterministic_algorithms(True)
    else:
        torch.backends.cuda.matmul.allow_tf32 = True  # the float32 products that autocast leaves
    data = dict(np.load(a.data))
    init_tensors = None
    if a.init_model:
        # The network only knows the normalisation it was trained with: keep it.
        import mdmp_format
        init_config, init_tensors = mdmp_format.read_model(a.init_model)
        for key in ("latent_dim", "num_layers", "num_heads", "ff_size", "n_frames", "prefix_frames", "learned_variance"):
            if init_config[key] != {"latent_dim": a.latent, "num_layers": a.layers, "num_heads": a.heads, "ff_size": a.ff, "n_frames": a.frames,
                                    "prefix_frames": a.prefix, "learned_variance": bool(a.lv)}[key]:
                sys.exit("train: error: %s: %s is %s, the run asks for another (give the same sizes)" % (a.init_model, key, init_config[key]))
        data["mean"], data["std"] = init_tensors["normalization.mean"], init_tensors["normalization.std"]
    encoder = glove_reference.read_vocab(os.path.join(ROOT, "assets", "text", "glove-100d.vocab"))
    train = Windows(data, "train", a.frames, a.prefix + 10, encoder, rng)
    val = Windows(data, "val", a.frames, a.prefix + 10, encoder, np.random.default_rng(a.seed + 1))
    config = make_config(a)
    model = mdmp_ref.build_model(config, seed=a.seed, dropout=a.dropout).to(device)
    if init_tensors is not None:
        model.load_tensors(init_tensors)
        print("initialised from %s (weights and normalisation)" % a.init_model, flush=True)
    model.train()
    ema = None
    if a.ema > 0:
        ema = mdmp_ref.build_model(config, seed=a.seed, dropout=a.dropout).to(device)
        ema.load_state_dict(model.state_dict())
        ema.eval()
        for p in ema.parameters():
            p.requires_grad_(False)
    diff = diffusion_ref.Diffusion(config)
    sched = diff.schedule
    norm = tuple(torch.from_numpy(np.asarray(v, np.float32)).to(device) for v in (data["mean"], data["std"]))
    opt = torch.optim.AdamW(model.parameters(), lr=a.lr, weight_decay=0.0)
    n_params = sum(p.numel() for p in model.parameters())
    print("training %s: %d parameters, %d train / %d val clips, device %s" % (a.name, n_params, len(train.clips), len(val.clips), device), flush=True)
    # A resumed run appends to its log; a new log (a resumed run logging elsewhere) starts with the header.
    append = bool(a.resume and a.log and os.path.isfile(a.log) and os.path.getsize(a.log) > 0)
    log_file = open(a.log, "a" if append else "w", newline="", buffering=1) if a.log else None
    log = csv.writer(log_file) if log_file else None
    if log and not append:
        log.writerow(["step", "seconds", "loss", "mse", "vb", "val_mse", "val_position_m2", "val_sampled_mm", "val_sampled_local_mm"])
    vx, vm, vt = val.batch(64)
    vnoise = torch.randn(vx.shape, generator=torch.Generator().manual_seed(a.seed))
    vts = torch.from_numpy(np.random.default_rng(a.seed).integers(0, 50, 64)).long()
    sw = max(1, min(64, a.val_sample_windows))
    snoise = None
    if a.val_sample_every > 0:
        snoise = sampled_val.fixed_noise((sw,) + tuple(vx.shape[1:]), diff.T, a.seed)
        zv = sampled_val.zero_velocity_errors(vx[:sw].to(device), vm[:sw].to(device), a.prefix, norm)
        print("val sampled: %d windows, first 2 s; the last observed pose held scores %.1f mm, local %.1f mm" % ((sw,) + zv), flush=True)
    t0, step, done_s = time.time(), 0, 0.0
    if a.resume:
        ck = load_checkpoint(a.resume, device, ("model", "opt", "step", "seconds", "seed"))
        model.load_state_dict(ck["model"])
        opt.load_state_dict(ck["opt"])
        if ema is not None:
            ema.load_state_dict(ck.get("ema") or ck["model"])
        step, done_s = ck["step"], ck["seconds"]
        rng = np.random.default_rng(ck["seed"] + step)
        train.rng = rng
        torch.manual_seed(ck["seed"] + step)
        print("resumed from %s at step %d (%.0f min trained)" % (a.resume, step, done_s / 60), flush=True)
        t0 -= done_s
    elif a.init:
        ck = load_checkpoint(a.init, device, ("model", "step"))
        model.load_state_dict(ck["model"])
        print("initialised from %s (step %d of its run)" % (a.init, ck["step"]), flush=True)

    def save_checkpoint():
        if a.checkpoint:
            tmp = a.checkpoint + ".tmp"
            torch.save({"model": model.state_dict(), "ema": ema.state_dict() if ema is not None else None, "opt": opt.state_dict(), "step": step, "seconds": time.time() - t0, "seed": a.seed,
                        "config": config}, tmp)
            os.replace(tmp, a.checkpoint)

    def finished():
        return bool((a.max_steps and step >= a.max_steps) or (a.stop_after and step >= a.stop_after) or time.time() - t0 > a.minutes * 60)

    done = finished()
    while not done:
        x0, mask, te = (v.to(device) for v in train.batch(a.batch))
        keep = torch.from_numpy((rng.random(a.batch) >= a.cond_mask_prob).astype(np.float32)).to(device)
        t = torch.from_numpy(rng.integers(0, 50, a.batch)).long().to(device)
        noise = torch.randn(x0.shape, device=device)
        geometric = step + 1 >= a.geometric_from
        loss, mse, vb = losses(model, diff, sched, x0, mask, te, keep, t, noise, a.lv, a.vb_weight, a.root_weight,
                               a.vel_weight if geometric else 0.0, a.prefix, a.boundary_weight, a.pos_weight if geometric else 0.0, norm,
                               bf16=a.bf16)
        for g in opt.param_groups:
            g["lr"] = learning_rate(a, step)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        if a.clip > 0:
            torch.nn.utils.clip_grad_norm_(model.parameters(), a.clip)
        opt.step()
        if ema is not None:
            # The usual warm-up of the decay, so that the average does not start as the initial weights.
            d = min(a.ema, (1.0 + step) / (10.0 + step))
            with torch.no_grad():
                for pe, pm in zip(ema.parameters(), model.parameters()):
                    pe.mul_(d).add_(pm.detach(), alpha=1.0 - d)
        step += 1
        done = finished()  # the final weights are always validated, whatever the step
        val_mse, sampled = "", ["", ""]
        if a.val_sample_every > 0 and (step % a.val_sample_every == 0 or step == 1 or done):
            errs = sampled_val.sampled_errors(ema if ema is not None else model, diff, vx[:sw].to(device), vm[:sw].to(device), vt[:sw].to(device),
                                              a.prefix, norm, snoise, a.guidance)
            sampled = ["%.1f" % e for e in errs]
            print("step %6d  %6.0f s  val sampled %s mm, local %s mm (%d windows, first 2 s)" % (step, time.time() - t0, sampled[0], sampled[1], sw), flush=True)
        if step % a.val_every == 0 or step == 1 or done:
            model.eval()
            with torch.no_grad():
                _, vmse, _, vpos = losses(ema if ema is not None else model, diff, sched, vx.to(device), vm.to(device), vt.to(device), torch.ones(64, device=device),
                                          vts.to(device), vnoise.to(device), a.lv, prefix=a.prefix, norm=norm, with_position=True)
            model.train()
            val_mse, val_pos = "%.5f" % float(vmse), "%.5f" % float(vpos)
            print("step %6d  %6.0f s  loss %.4f  mse %.4f  vb %.4f  val mse %s  val position %s m^2" % (
                step, time.time() - t0, float(loss), float(mse), float(vb), val_mse, val_pos), flush=True)
        else:
            val_pos = ""
        if log:
            log.writerow([step, "%.3f" % (time.time() - t0), "%.5f" % float(loss), "%.5f" % float(mse), "%.5f" % float(vb), val_mse, val_pos] + sampled)
        if step % a.checkpoint_every == 0:
            save_checkpoint()
    save_checkpoint()
    if log_file:
        log_file.close()
    model.eval()
    final = ema if ema is not None else model
    mdmp_ref.save_model(a.out, final.cpu(), config, data["mean"], data["std"])
    print("wrote %s after %d steps, %.1f min" % (a.out, step, (time.time() - t0) / 60), flush=True)


if __name__ == "__main__":
    main()
