#!/usr/bin/env python3
"""Reference of upstream MDMP's diffusion sampler (diffusion/gaussian_diffusion.py,
diffusion/respace.py, model/cfg_sampler.py), written from the upstream definitions.

* Schedules are float64 numpy arrays, built like upstream's SpacedDiffusion (base diffusion,
  then betas recomputed from the cumulative product); see :func:`make_schedule`.
* Every per-step coefficient is gathered in float64 and cast to float32; all arithmetic on
  tensors is float32 (``_extract_into_tensor``).
* Mean type START_X (the network predicts x0), variance FIXED_LARGE or LEARNED_RANGE,
  ``clip_denoised=False``, noise injected from outside (one tensor for x_T plus one per step).
* Classifier-free guidance: out = uncond + s * (cond - uncond) on all output channels, before
  the variance mapping; the conditional pass uses the text (keep 1), the unconditional pass a
  zero embedding (keep 0). With text_always_masked, cond_mode "none" or s == 1: one pass.

Tensors are frame-major: x is [B, N, F], the network output [B, N, Fo].
"""

import math
import os
import sys
import time

import numpy as np
import torch

_HERE = os.path.dirname(os.path.abspath(__file__))
if _HERE not in sys.path:
    sys.path.insert(0, _HERE)


# --------------------------------------------------------------------------------------
# schedule (float64)
# --------------------------------------------------------------------------------------

def betas_for_alpha_bar(num_diffusion_timesteps, alpha_bar, max_beta=0.999):
    betas = []
    for i in range(num_diffusion_timesteps):
        t1 = i / num_diffusion_timesteps
        t2 = (i + 1) / num_diffusion_timesteps
        betas.append(min(1 - alpha_bar(t2) / alpha_bar(t1), max_beta))
    return np.array(betas)


def get_named_beta_schedule(schedule_name, num_diffusion_timesteps, scale_betas=1.0):
    if schedule_name == "linear":
        scale = scale_betas * 1000 / num_diffusion_timesteps
        beta_start = scale * 0.0001
        beta_end = scale * 0.02
        return np.linspace(beta_start, beta_end, num_diffusion_timesteps, dtype=np.float64)
    if schedule_name == "cosine":
        return betas_for_alpha_bar(
            num_diffusion_timesteps,
            lambda t: math.cos((t + 0.008) / 1.008 * math.pi / 2) ** 2,
        )
    raise ValueError("unknown beta schedule: %s" % schedule_name)


class Schedule:
    """The float64 arrays of GaussianDiffusion.__init__ for one set of betas."""

    NAMES = ["betas", "alphas_cumprod", "alphas_cumprod_prev", "posterior_variance",
             "posterior_log_variance_clipped", "posterior_mean_coef1", "posterior_mean_coef2",
             "log_betas", "fixed_large_log_variance"]

    def __init__(self, betas):
        betas = np.array(betas, dtype=np.float64)
        assert betas.ndim == 1 and (betas > 0).all() and (betas <= 1).all()
        self.betas = betas
        self.num_timesteps = int(betas.shape[0])
        alphas = 1.0 - betas
        self.alphas = alphas
        self.alphas_cumprod = np.cumprod(alphas, axis=0)
        self.alphas_cumprod_prev = np.append(1.0, self.alphas_cumprod[:-1])
        self.posterior_variance = betas * (1.0 - self.alphas_cumprod_prev) / (1.0 - self.alphas_cumprod)
        self.posterior_log_variance_clipped = np.log(
            np.append(self.posterior_variance[1], self.posterior_variance[1:]))
        self.posterior_mean_coef1 = betas * np.sqrt(self.alphas_cumprod_prev) / (1.0 - self.alphas_cumprod)
        self.posterior_mean_coef2 = ((1.0 - self.alphas_cumprod_prev) * np.sqrt(alphas)
                                     / (1.0 - self.alphas_cumprod))
        self.log_betas = np.log(betas)
        self.fixed_large_variance = np.append(self.posterior_variance[1], betas[1:])
        self.fixed_large_log_variance = np.log(self.fixed_large_variance)

    def arrays(self):
        return {n: getattr(self, n).copy() for n in self.NAMES}


def make_base_schedule(name, steps):
    """GaussianDiffusion(betas=get_named_beta_schedule(name, steps)) without respacing."""
    return Schedule(get_named_beta_schedule(name, steps))


def make_schedule(name, steps):
    """What upstream actually uses: SpacedDiffusion(space_timesteps(steps, [steps])), i.e. a
    base diffusion whose betas are then recomputed as 1 - abar_i / abar_{i-1}."""
    base = make_base_schedule(name, steps)
    use_timesteps = set(range(steps))
    last_alpha_cumprod = 1.0
    new_betas = []
    for i, alpha_cumprod in enumerate(base.alphas_cumprod):
        if i in use_timesteps:
            new_betas.append(1 - alpha_cumprod / last_alpha_cumprod)
            last_alpha_cumprod = alpha_cumprod
    return Schedule(np.array(new_betas))


def extract(arr, t, shape):
    """_extract_into_tensor: float64 array gathered at t, cast to float32, broadcast (on t's device)."""
    res = torch.from_numpy(arr)[t.cpu()].float().to(t.device)
    while res.dim() < len(shape):
        res = res[..., None]
    return res.expand(shape)


# --------------------------------------------------------------------------------------
# sampler
# --------------------------------------------------------------------------------------

def uses_two_passes(config, guidance):
    return (config["cond_mode"] == "text" and not config["text_always_masked"]
            and float(guidance) != 1.0)


def guided_output(model, config, x, t, motion, text_embed, guidance):
    """Network output with classifier-free guidance. x [B,N,F] float32, t [B] int64,
    motion [B,N,F], text_embed [B,E] or None."""
    B = x.shape[0]
    ones = torch.ones(B, dtype=torch.float32, device=x.device)
    if not uses_two_passes(config, guidance):
        return model(x, t, motion, text_embed, ones)
    cond = model(x, t, motion, text_embed, ones)
    uncond = model(x, t, motion, text_embed, torch.zeros(B, dtype=torch.float32, device=x.device))
    scale = (ones * float(guidance)).view(-1, 1, 1)
    return uncond + (scale * (cond - uncond))


class Diffusion:
    def __init__(self, config):
        self.config = config
        self.T = config["diffusion_steps"]
        self.schedule = make_schedule(config["noise_schedule"], self.T)
        self.learned_variance = config["learned_variance"]
        self.F = config["n_feats"]

    def variance_from_output(self, model_output, t, shape):
        """Returns (x0_raw, log_variance), both [B,N,F] float32."""
        s = self.schedule
        if self.learned_variance:  # LEARNED_RANGE
            assert model_output.shape[-1] == 2 * self.F
            x0_raw, v = torch.split(model_output, self.F, dim=-1)
            min_log = extract(s.posterior_log_variance_clipped, t, shape)
            max_log = extract(s.log_betas, t, shape)
            frac = (v + 1) / 2
            frac = torch.clamp(frac, 0.00001, 1)
            log_var = frac * max_log + (1 - frac) * min_log
        else:  # FIXED_LARGE
            assert model_output.shape[-1] == self.F
            x0_raw = model_output
            log_var = extract(s.fixed_large_log_variance, t, shape)
        return x0_raw, log_var

    def p_mean_variance(self, model_output, x_t, t):
        x0, log_var = self.variance_from_output(model_output, t, x_t.shape)
        s = self.schedule
        mean = extract(s.posterior_mean_coef1, t, x_t.shape) * x0 + extract(s.posterior_mean_coef2, t, x_t.shape) * x_t
        return mean, log_var, x0

    def p_sample(self, model_output, x_t, t, noise):
        mean, log_var, x0 = self.p_mean_variance(model_output, x_t, t)
        nonzero_mask = (t != 0).float().view(-1, *([1] * (x_t.dim() - 1)))
        sample = mean + nonzero_mask * torch.exp(0.5 * log_var) * noise
        return sample, x0, log_var

    def sample_loop(self, model, motion, text_embed, guidance, noise, steps=None, max_seconds=None,
                    min_steps=3):
        """motion [R,N,F], text_embed [E] (or [R,E], or None), noise [T+1,R,N,F] (numpy or
        torch). Runs steps k = 0..steps-1 (t = T-1-k); with max_seconds, stops after min_steps
        steps if the whole loop would take longer. Returns numpy dict xt/x0/logvar [k,R,N,F],
        final [R,N,F], noise [k+1,R,N,F], steps."""
        T = self.T
        steps = T if steps is None else int(steps)
        noise = torch.as_tensor(np.asarray(noise, dtype=np.float32))
        motion = torch.as_tensor(np.asarray(motion, dtype=np.float32))
        R = motion.shape[0]
        te = None
        if text_embed is not None:
            te = torch.as_tensor(np.asarray(text_embed, dtype=np.float32))
            if te.dim() == 1:
                te = te.unsqueeze(0).expand(R, -1).contiguous()
        x = noise[0].clone()
        xts, x0s, lvs = [], [], []
        start = time.perf_counter()
        with torch.inference_mode():
            for k in range(steps):
                t = torch.full((R,), T - 1 - k, dtype=torch.int64)
                out = guided_output(model, self.config, x, t, motion, te, guidance)
                xts.append(x.clone())
                x, x0, lv = self.p_sample(out, x, t, noise[k + 1])
                x0s.append(x0.clone())
                lvs.append(lv.contiguous().clone())
                if max_seconds is not None and k + 1 == 1 and steps > min_steps:
                    if (time.perf_counter() - start) * steps > max_seconds:
                        steps = min_steps
                if k + 1 >= steps:
                    break
        n = len(xts)
        return {
            "xt": torch.stack(xts).numpy(),
            "x0": torch.stack(x0s).numpy(),
            "logvar": torch.stack(lvs).numpy(),
            "final": x.numpy().copy(),
            "noise": noise[:n + 1].numpy().copy(),
            "steps": n,
        }
