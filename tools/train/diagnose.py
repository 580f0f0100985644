#!/usr/bin/env python3
"""Where a trained model's error comes from, split by split: the denoiser's x0 error at fixed
diffusion steps t, on the observed prefix and on the future, and the error of the future's global
joint positions (the trajectory integrated across the prefix, as `mdmp predict` assembles a future).

The same seeded windows, noise and steps on every split, the text given, eval mode (no dropout):
a train error well below the validation error means the model fits its clips better than new
ones (the data limits it); a train error far above zero at small t, where the input is nearly the
clean motion, means it has not learned to pass its input through (training time or capacity limits
it).

    /usr/bin/python3 tools/train/diagnose.py --model assets/models/mdmp-cmu22-small.safetensors \\
        --data /tmp/mdmp-train/cmu22-features.npz
"""
import argparse
import os
import sys

import numpy as np

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
import torch  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.path[:0] = [HERE, os.path.join(HERE, ".."), os.path.join(HERE, "..", "reference"), os.path.join(HERE, "..", "text")]
import diffusion_ref  # noqa: E402
import glove_reference  # noqa: E402
import mdmp_format  # noqa: E402
import mdmp_ref  # noqa: E402
import train  # noqa: E402
import windows  # noqa: E402


def errors(model, sched, x, mask, te, t_value, noise, prefix, norm):
    """(prefix MSE, future MSE, future position error in m^2) of x0 predicted at step t_value."""
    t = torch.full((x.shape[0],), t_value).long()
    ab = torch.from_numpy(sched.alphas_cumprod)[t].float().view(-1, 1, 1)
    with torch.no_grad():
        x0_hat = model(ab.sqrt() * x + (1 - ab).sqrt() * noise, t, x, te, torch.ones(x.shape[0]))[..., :x.shape[-1]]
        e = (x - x0_hat) ** 2 * mask.unsqueeze(-1)
        pre = e[:, :prefix].sum() / (mask[:, :prefix].sum() * x.shape[-1])
        fut = e[:, prefix:].sum() / (mask[:, prefix:].sum() * x.shape[-1])
        pos = train.position_loss(x, x0_hat, mask, prefix, *norm)
    return float(pre), float(fut), float(pos)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", required=True)
    ap.add_argument("--data", required=True, help="features from prepare_cmu22.py (the model's own Mean/Std are used)")
    ap.add_argument("--windows", type=int, default=96, help="random windows per split")
    ap.add_argument("--steps", default="0,10,25,40,49", help="diffusion steps t to score")
    ap.add_argument("--seed", type=int, default=7)
    a = ap.parse_args(argv)
    torch.set_num_threads(os.cpu_count())
    cfg, tensors = mdmp_format.read_model(a.model)
    model = mdmp_ref.build_model(cfg, seed=1)
    model.load_tensors(tensors)
    model.eval()
    data = dict(np.load(a.data))
    data["mean"], data["std"] = tensors["normalization.mean"], tensors["normalization.std"]
    norm = tuple(torch.from_numpy(np.asarray(v, np.float32)) for v in (data["mean"], data["std"]))
    sched = diffusion_ref.Diffusion(cfg).schedule
    enc = glove_reference.read_vocab(os.path.join(ROOT, "assets", "text", "glove-100d.vocab"))
    N, P = cfg["n_frames"], cfg["prefix_frames"]
    steps = [int(s) for s in a.steps.split(",")]
    print("x0 MSE (normalised features) on the prefix / the future, and the future's global joint error (m^2), %d windows a split" % a.windows)
    print("split  " + "  ".join("%-20s" % ("t = %d" % t) for t in steps))
    for split in ("train", "val", "test"):
        if split not in set(str(s) for s in data["split"]):
            continue
        w = windows.Windows(data, split, N, P + 10, enc, np.random.default_rng(a.seed))
        x, mask, te = w.batch(a.windows)
        noise = torch.randn(x.shape, generator=torch.Generator().manual_seed(a.seed))
        cells = ["%.3f / %.3f / %.2f" % errors(model, sched, x, mask, te, t, noise, P, norm) for t in steps]
        print("%-5s  " % split + "  ".join("%-20s" % c for c in cells), flush=True)


if __name__ == "__main__":
    main()
