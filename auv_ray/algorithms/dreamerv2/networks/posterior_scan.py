"""The RSSM's posterior scan over L steps as one autograd function with a hand-written backward.

Each step of the scan works on B rows only (B = 16 on CPU), so its cost is the number of
operations more than their size: autograd records about 40 graph nodes per step and runs each of
them in its backward. Here the forward runs the operations of :meth:`RSSM.obs_step` in the same
order (the same values, the same random draws) and keeps what the backward needs; the backward
walks the steps in reverse with plain tensor operations and forms each weight's gradient once, as
one product over all B·L rows, instead of L products with B rows each.

One step (``keep`` = 1 − is_first; the reset happens only at steps where some row starts)::

    h, z    = h·keep, z·keep
    x       = ELU(W_z·z + action_in_t)                      (img_in; action_in_t = W_a·a + b)
    parts   = LayerNorm(W_g·[x, h] + b_g; γ, β + shift)     (GRU; shift = the update bias)
    r, c̃, ũ = split(parts)
    c       = tanh(σ(r)·c̃),   u = σ(ũ),   h' = lerp(h, c, u)
    o       = ELU(W_o·h' + embed_in_t)                      (obs_out; embed_in_t = W_e·e + b)
    logits  = W_d·o + b_d                                   (obs_dist)
    z'      = one-hot sample of softmax(logits) per latent, straight-through to the probabilities
"""

from __future__ import annotations

from typing import NamedTuple

import torch
import torch.nn.functional as F

from auv_ray.algorithms.dreamerv2.distributions import categorical_probs, one_hot, sample_index


class ScanShape(NamedTuple):
    """Sizes of the scan and how it draws the latents."""

    deter: int
    stoch: int
    classes: int
    norm_eps: float
    sample: bool  # draw the latents (False: the most likely class)


class ScanWeights(NamedTuple):
    """The RSSM tensors that the steps read (views of its parameters)."""

    img_z: torch.Tensor  # [hidden, stoch·classes]: img_in's z columns
    gru: torch.Tensor  # [3·deter, hidden + deter]
    gru_bias: torch.Tensor  # [3·deter]
    norm_weight: torch.Tensor  # [3·deter]: γ
    norm_shift: torch.Tensor  # [3·deter]: β plus the update bias
    obs_h: torch.Tensor  # [hidden, deter]: obs_out's h columns
    obs_dist: torch.Tensor  # [stoch·classes, hidden]
    obs_dist_bias: torch.Tensor  # [stoch·classes]


#: The scan's tensor inputs start with the weights, in :class:`ScanWeights` order.
_WEIGHTS = len(ScanWeights._fields)


def posterior_scan(
    weights: ScanWeights,
    shape: ScanShape,
    action_in_B_L: torch.Tensor,
    embed_in_B_L: torch.Tensor,
    keep_B_L: torch.Tensor,
    resets: list[bool],
    h0_B: torch.Tensor,
    z0_B: torch.Tensor,
    generator: torch.Generator | None,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """``(h [B, L, deter], z [B, L, stoch·classes], post_logits [B, L, stoch·classes])``.

    ``action_in_B_L`` and ``embed_in_B_L`` ``[B, L, hidden]`` are the parts of the input layers
    that depend on known inputs only; ``keep_B_L`` ``[B, L, 1]`` is 1 − is_first; ``resets[t]``
    says whether any row starts at step t; ``h0_B``, ``z0_B`` are the state before the first
    step. All float32 (the caller turns autocast off).
    """
    tensors = (*weights, action_in_B_L, embed_in_B_L, h0_B, z0_B)
    if torch.is_grad_enabled() and any(t.requires_grad for t in tensors):
        return _PosteriorScanFn.apply(shape, keep_B_L, resets, generator, *tensors)
    with torch.no_grad():
        return _steps(
            weights, shape, action_in_B_L, embed_in_B_L, keep_B_L, resets, h0_B, z0_B, generator
        )


class _Saved(NamedTuple):
    """What one step keeps for the backward (all ``[B, ·]``)."""

    z_in: torch.Tensor  # z after the reset: the input of W_z
    x_h: torch.Tensor  # [x, h]: the input of W_g
    x: torch.Tensor  # ELU output (its backward reads the output)
    lin: torch.Tensor  # W_g·[x, h] + b_g: the norm's input
    mean: torch.Tensor  # the norm's statistics [B, 1]
    rstd: torch.Tensor
    cand: torch.Tensor  # c̃ (a view of the normed parts)
    r: torch.Tensor  # σ(r)
    c: torch.Tensor
    u: torch.Tensor
    h_in: torch.Tensor  # h after the reset
    o: torch.Tensor  # ELU output: the input of W_d
    probs: torch.Tensor  # [B, stoch, classes]


def _steps(
    weights, shape, action_in_B_L, embed_in_B_L, keep_B_L, resets, h, z, generator, saved=None
):
    """The L steps; returns the outputs, and appends each step's :class:`_Saved` to ``saved``
    when it is a list (the backward's)."""
    deter = shape.deter
    latent = (shape.stoch, shape.classes)
    norm_size = (3 * deter,)
    action_in, embed_in, keep = (x.unbind(1) for x in (action_in_B_L, embed_in_B_L, keep_B_L))
    hs, zs, logits_L = [], [], []
    for t in range(len(resets)):
        if resets[t]:
            h = h * keep[t]
            z = z * keep[t]
        x = F.elu(F.linear(z, weights.img_z) + action_in[t])
        x_h = torch.cat([x, h], dim=-1)
        lin = F.linear(x_h, weights.gru, weights.gru_bias)
        parts, mean, rstd = torch.native_layer_norm(
            lin, norm_size, weights.norm_weight, weights.norm_shift, shape.norm_eps
        )
        reset, cand, update = parts.split(deter, dim=-1)
        r = torch.sigmoid(reset)
        c = torch.tanh(r * cand)
        u = torch.sigmoid(update)
        h_next = torch.lerp(h, c, u)
        o = F.elu(F.linear(h_next, weights.obs_h) + embed_in[t])
        logits = F.linear(o, weights.obs_dist, weights.obs_dist_bias)
        logits_latent = logits.unflatten(-1, latent)
        probs = categorical_probs(logits_latent)
        index = sample_index(probs, generator) if shape.sample else logits_latent.argmax(-1)
        z_next = one_hot(index, probs.shape, probs.dtype).flatten(-2)
        if saved is not None:
            saved.append(_Saved(z, x_h, x, lin, mean, rstd, cand, r, c, u, h, o, probs))
        h, z = h_next, z_next
        hs.append(h)
        zs.append(z)
        logits_L.append(logits)
    return torch.stack(hs, 1), torch.stack(zs, 1), torch.stack(logits_L, 1)


def _rows(steps: list[torch.Tensor]) -> torch.Tensor:
    """Per-step ``[B, n]`` tensors as one ``[B·L, n]`` matrix in ``(b, t)`` row order, that of a
    ``[B, L, n]`` tensor's ``flatten(0, 1)``."""
    return torch.stack(steps, 1).flatten(0, 1)


class _PosteriorScanFn(torch.autograd.Function):
    """The scan with a hand-written backward; see the module docstring."""

    @staticmethod
    def forward(ctx, shape, keep_B_L, resets, generator, *tensors):
        weights = ScanWeights(*tensors[:_WEIGHTS])
        action_in_B_L, embed_in_B_L, h0_B, z0_B = tensors[_WEIGHTS:]
        ctx.steps = []
        outputs = _steps(
            weights,
            shape,
            action_in_B_L,
            embed_in_B_L,
            keep_B_L,
            resets,
            h0_B,
            z0_B,
            generator,
            ctx.steps,
        )
        ctx.shape, ctx.resets, ctx.keep = shape, resets, keep_B_L.unbind(1)
        ctx.save_for_backward(*weights, outputs[0])
        return outputs

    @staticmethod
    @torch.autograd.function.once_differentiable
    def backward(ctx, grad_h_B_L, grad_z_B_L, grad_logits_B_L):
        shape, steps = ctx.shape, ctx.steps
        *weight_list, h_B_L = ctx.saved_tensors
        w = ScanWeights(*weight_list)
        hidden = w.img_z.shape[0]
        latent = (shape.stoch, shape.classes)
        grad_h, grad_z, grad_logits = (
            g.unbind(1) for g in (grad_h_B_L, grad_z_B_L, grad_logits_B_L)
        )
        elu_backward = torch.ops.aten.elu_backward
        length = len(ctx.resets)
        # Per step: the gradients at the products' outputs, for the weights' gradients.
        d_logits_L, d_pre_o_L, d_parts_L, d_lin_L, d_pre_x_L = ([None] * length for _ in range(5))
        dh = dz = None  # the gradients that step t + 1 passes back into h_t and z_t
        for t in reversed(range(length)):
            s = steps[t]
            # z_t: its output gradient and step t + 1's input layer; through the straight-through
            # sample to the probabilities, then through the softmax.
            dz_t = grad_z[t] if dz is None else grad_z[t] + dz
            d_probs = dz_t.unflatten(-1, latent)
            d_logits = torch._softmax_backward_data(d_probs, s.probs, -1, torch.float32)
            d_logits = d_logits.flatten(-2) + grad_logits[t]
            d_pre_o = elu_backward(d_logits.mm(w.obs_dist), 1.0, 1, 1, True, s.o)
            dh_t = torch.addmm(grad_h[t] if dh is None else grad_h[t] + dh, d_pre_o, w.obs_h)
            # h' = lerp(h, c, u) = h + u·(c − h)
            d_update = torch.ops.aten.sigmoid_backward(dh_t * (s.c - s.h_in), s.u)
            d_tanh = torch.ops.aten.tanh_backward(dh_t * s.u, s.c)
            d_reset = torch.ops.aten.sigmoid_backward(d_tanh * s.cand, s.r)
            d_parts = torch.cat([d_reset, d_tanh * s.r, d_update], dim=-1)
            d_lin, _, _ = torch.ops.aten.native_layer_norm_backward(
                d_parts,
                s.lin,
                (3 * shape.deter,),
                s.mean,
                s.rstd,
                w.norm_weight,
                None,
                (True, False, False),
            )
            d_x, dh_from_gru = d_lin.mm(w.gru).split((hidden, shape.deter), dim=-1)
            dh = torch.addcmul(dh_t, dh_t, s.u, value=-1.0).add_(dh_from_gru)
            d_pre_x = elu_backward(d_x, 1.0, 1, 1, True, s.x)
            dz = d_pre_x.mm(w.img_z)
            if ctx.resets[t]:
                dh = dh * ctx.keep[t]
                dz = dz * ctx.keep[t]
            d_logits_L[t], d_pre_o_L[t], d_parts_L[t] = d_logits, d_pre_o, d_parts
            d_lin_L[t], d_pre_x_L[t] = d_lin, d_pre_x
        step_grads = _StepGrads(
            _rows(d_logits_L), _rows(d_pre_o_L), _rows(d_parts_L), _rows(d_lin_L), _rows(d_pre_x_L)
        )
        grads = _input_grads(ctx.needs_input_grad[4:], steps, h_B_L, step_grads, dh, dz)
        return (None, None, None, None, *grads)


class _StepGrads(NamedTuple):
    """Gradients at the outputs of the steps' products, ``[B·L, ·]`` in ``(b, t)`` row order."""

    d_logits: torch.Tensor  # obs_dist's output
    d_pre_o: torch.Tensor  # obs_out's (before its ELU)
    d_parts: torch.Tensor  # the norm's output
    d_lin: torch.Tensor  # the GRU product's
    d_pre_x: torch.Tensor  # img_in's (before its ELU)


def _input_grads(need, steps, h_B_L, g: _StepGrads, dh, dz) -> list[torch.Tensor | None]:
    """The gradients of the scan's tensor inputs, in :func:`posterior_scan`'s order (``need``:
    which ones), each weight's as one product over all B·L rows."""

    def saved_rows(name: str) -> torch.Tensor:
        return _rows([getattr(s, name) for s in steps])

    def normed() -> torch.Tensor:
        return (saved_rows("lin") - saved_rows("mean")) * saved_rows("rstd")

    need_weight = ScanWeights(*need[:_WEIGHTS])
    need_action_in, need_embed_in, need_h0, need_z0 = need[_WEIGHTS:]
    d_logits, d_pre_o, d_parts, d_lin, d_pre_x = g
    lead = h_B_L.shape[:2]
    weights = ScanWeights(
        img_z=d_pre_x.t().mm(saved_rows("z_in")) if need_weight.img_z else None,
        gru=d_lin.t().mm(saved_rows("x_h")) if need_weight.gru else None,
        gru_bias=d_lin.sum(0) if need_weight.gru_bias else None,
        norm_weight=(d_parts * normed()).sum(0) if need_weight.norm_weight else None,
        norm_shift=d_parts.sum(0) if need_weight.norm_shift else None,
        obs_h=d_pre_o.t().mm(h_B_L.flatten(0, 1)) if need_weight.obs_h else None,
        obs_dist=d_logits.t().mm(saved_rows("o")) if need_weight.obs_dist else None,
        obs_dist_bias=d_logits.sum(0) if need_weight.obs_dist_bias else None,
    )
    return [
        *weights,
        d_pre_x.unflatten(0, lead) if need_action_in else None,
        d_pre_o.unflatten(0, lead) if need_embed_in else None,
        dh if need_h0 else None,
        dz if need_z0 else None,
    ]
