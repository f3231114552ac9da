"""How the engine's per-frame kernels are compiled.

A frame of one headset costs mostly per call, not per arithmetic operation:
written as NumPy, the engine made about two hundred small array calls a
frame, each with a fixed price far above its arithmetic. The per-frame rules
are therefore written once as plain loops over the users and compiled by
numba, which serves a batch of one (a headset) and a batch of hundreds (the
simulator) with the same code. Results equal NumPy's bit for bit: numba keeps
IEEE semantics (no fast-math, so no fused multiply-adds), and ``cos``,
``sin``, ``hypot``, ``sqrt`` and ``%`` give NumPy's elementwise results on
the platforms we ship; the tests pin each kernel against its rule.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

__all__ = ["compiled"]

F = TypeVar("F", bound=Callable[..., Any])


def compiled(fn: F) -> F:
    """``fn`` compiled by numba on first call, with NumPy's floating-point error
    model (1/0 is inf, not an exception) and cached on disk where the
    package's folder, or the user's cache, is writable (else compiled once per
    process). numba is imported here, on the first kernel's definition."""
    import numba

    try:
        return cast(F, numba.njit(cache=True, error_model="numpy")(fn))
    except RuntimeError:  # "cannot cache function": no writable cache location
        return cast(F, numba.njit(error_model="numpy")(fn))
