"""A linear layer applied at every step of a recurrence, with one weight-gradient product.

Autograd gives a weight used at L steps its gradient as L products ``g_tᵀ·x_t`` with B rows each,
plus L − 1 additions into the gradient: in the posterior scan (B = 16, L = 50) these are small,
slow products. With :class:`ScanLinear` each step's backward computes only the gradient of its
input and keeps ``(g_t, x_t)``; after the last of them the weight gets ``Gᵀ·X`` over all steps
in one product, and the bias ``Σ G``. Same gradients up to the order of the float sums.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

#: Smaller weights take plain ``F.linear``: their per-step gradient products are cheap, and the
#: Python of the custom autograd steps costs more (the ``nano`` update: 1.7 % slower).
MIN_WEIGHT_SIZE = 16_384


class ScanLinear:
    """``F.linear(x, weight, bias)`` for the steps of one recurrence (one forward pass).

    Make one per pass (the steps' ``(g_t, x_t)`` are kept with it until the weight's gradient is
    formed). Without gradients to form (grad mode off, frozen parameters), under autocast or for
    a weight of fewer than :data:`MIN_WEIGHT_SIZE` elements it is plain ``F.linear``.
    """

    def __init__(self, weight: torch.Tensor, bias: torch.Tensor | None = None):
        self.weight, self.bias = weight, bias
        params = [p for p in (weight, bias) if p is not None]
        self._shared = (
            torch.is_grad_enabled()
            and any(p.requires_grad for p in params)
            and not torch.is_autocast_enabled(weight.device.type)
            and weight.numel() >= MIN_WEIGHT_SIZE
        )
        if self._shared:
            self._tape: list[tuple[int, torch.Tensor, torch.Tensor]] = []
            self._weight = _SharedParameter.apply(weight, self._tape, False)
            self._bias = None if bias is None else _SharedParameter.apply(bias, self._tape, True)

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        """``x`` ``[N, in]`` → ``[N, out]``."""
        if x.dim() != 2:
            raise ValueError(f"ScanLinear takes [N, in] inputs, got shape {tuple(x.shape)}")
        if not self._shared:
            return F.linear(x, self.weight, self.bias)
        return _StepLinear.apply(x, self._weight, self._bias, self._tape)


def _graph_task_id() -> int:
    # The backward pass being run; the same helper torch.utils.checkpoint relies on.
    return torch._C._current_graph_task_id()


class _SharedParameter(torch.autograd.Function):
    """Identity on a weight (or bias) whose gradient is formed from all steps' ``(g_t, x_t)``.

    The steps return no gradient for it, so autograd runs this backward after all of them.
    """

    @staticmethod
    def forward(ctx, param: torch.Tensor, tape: list, is_bias: bool) -> torch.Tensor:
        ctx.tape, ctx.is_bias = tape, is_bias
        ctx.set_materialize_grads(False)
        return param.view_as(param)

    @staticmethod
    def backward(ctx, _unused_grad):
        task = _graph_task_id()
        # Entries of other backward passes (one that did not need this parameter, or an earlier
        # pass over a retained graph) are not this gradient's.
        entries = [(g, x) for t, g, x in ctx.tape if t == task]
        if not entries:
            return None, None, None
        grads = torch.cat([g for g, _ in entries])
        if ctx.is_bias:
            return grads.sum(0), None, None
        inputs = torch.cat([x for _, x in entries])
        return grads.t().mm(inputs), None, None


class _StepLinear(torch.autograd.Function):
    """One step's product; its backward forms the input's gradient and keeps ``(g_t, x_t)``."""

    @staticmethod
    def forward(ctx, x, weight, bias, tape):
        ctx.save_for_backward(x, weight)
        ctx.tape = tape
        return F.linear(x, weight, bias)

    @staticmethod
    @torch.autograd.function.once_differentiable
    def backward(ctx, grad):
        x, weight = ctx.saved_tensors
        if ctx.needs_input_grad[1] or ctx.needs_input_grad[2]:
            # Detached: x's graph node would otherwise hold the tape that holds x, a cycle
            # through autograd's C++ nodes that Python's collector cannot free (every update's
            # graph would stay in memory).
            ctx.tape.append((_graph_task_id(), grad.detach(), x.detach()))
        grad_x = grad.mm(weight) if ctx.needs_input_grad[0] else None
        return grad_x, None, None, None
