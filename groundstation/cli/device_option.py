"""--device: one check for every command that runs the planner (gs launch, gs worker, gs bench ...)."""

from __future__ import annotations

from groundstation.errors import InputError


def check_device(value: str) -> str:
    """cpu, cuda or cuda:N, CUDA only where this torch sees a GPU; InputError naming --device otherwise. Other
    torch device types (mps, meta, xpu, ...) are refused: the planner is built and tested on these two."""
    import torch  # here, not at import: `gs --help` and the operator commands do not load torch

    try:
        device = torch.device(value)
    except (RuntimeError, TypeError):
        raise InputError(f"expected cpu, cuda or cuda:N, found {value!r}", where="--device") from None
    if device.type not in ("cpu", "cuda"):
        raise InputError(f"expected cpu, cuda or cuda:N, found {value!r}", where="--device")
    if device.type == "cuda" and not torch.cuda.is_available():
        raise InputError(f"{value} asked for, but torch sees no CUDA device here", where="--device")
    return value
