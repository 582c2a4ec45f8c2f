"""Kernel launches with their arguments bound once: the CPU fast path for small models (issue 17).

A Taichi 1.7 kernel call does its work in Python before the compiled code runs: it derives the
instance key from every argument (type, dtype, dimension checks), makes a new launch context and sets
every argument on it again. For the 13 arguments of the thin-plate force kernel this costs about four
times what the kernel itself takes on a 6-element model (docs/performance.md, "Small models").

:class:`BoundLaunch` makes the first call the ordinary way (which compiles, or loads from the offline
cache, and checks the arguments), then keeps that launch context, with every argument already set, and
runs the compiled kernel on it directly: one call into Taichi's C++ per launch. The arguments must then
stay the same objects: numpy arrays that the caller owns and updates in place (``np.copyto``), never
reallocates (:func:`load_into` copies a caller's vector into such a buffer). Scalars may change between
launches through :meth:`BoundLaunch.set_scalar`.

Why numpy arrays and not Taichi ndarrays: on the CPU, Taichi's launcher overwrites the "device
allocation" marker of an ndarray argument with the raw address during the launch, so a context reused
with ndarrays would read an allocation handle as a data address on the second launch. Numpy arguments
are raw host addresses from the start, and a context holding only those launches any number of times.

The fast path is taken on Taichi's CPU backends (x64, arm64) with Taichi 1.7, the version pinned in
pyproject.toml. Elsewhere (a GPU backend, another Taichi, ``ANCF_TAICHI_BOUND_LAUNCH=0`` in the
environment) every launch is an ordinary kernel call with the same arguments: same results, the old
cost. ``tests/test_launch.py`` checks both paths give bit-identical results.
"""
from __future__ import annotations

import inspect
import logging
import os

import numpy as np

from .runtime import GENERATION

log = logging.getLogger(__name__)

ENV_SWITCH = "ANCF_TAICHI_BOUND_LAUNCH"


def bound_launch_available() -> bool:
    """Whether launches can be bound here: Taichi 1.7 on a CPU backend, not switched off."""
    if os.environ.get(ENV_SWITCH, "1").strip().lower() in ("0", "false", "no", "off"):
        return False
    import taichi as ti

    if tuple(ti.__version__)[:2] != (1, 7):
        return False
    return ti.lang.impl.current_cfg().arch in (ti.x64, ti.arm64)


def load_into(buffer: np.ndarray, values, what: str = "q") -> None:
    """Copy ``values`` into a bound launch's input ``buffer`` in place (its address is in the context)."""
    if not isinstance(values, np.ndarray):
        values = np.asarray(values)
    if values.shape != buffer.shape:
        raise ValueError(f"{what} has shape {values.shape}, expected {buffer.shape}")
    np.copyto(buffer, values)


class BoundLaunch:
    """One kernel with its arguments, launched many times.

    Parameters
    ----------
    kernel : a ``@ti.kernel`` function
    *args : the kernel's arguments, in order. Arrays: C-contiguous numpy arrays of the kernel's dtypes,
        owned by the caller and updated in place between launches. Template (compile-time) arguments:
        as for an ordinary call.
    bind : bool, optional
        Whether to bind; by default when :func:`bound_launch_available` and every argument is a numpy
        array or a number (a Taichi ndarray among them: ordinary calls).

    Attributes
    ----------
    bound : bool
        True once launches go straight to the compiled kernel (after the first, ordinary, call).
    """

    def __init__(self, kernel, *args, bind: bool | None = None):
        self.kernel = kernel
        self.args = list(args)  # keeps the arrays alive: the bound context holds their addresses
        self.bound = False
        self._use = bind  # None: decided at the first launch (Taichi is initialised by then)
        self._launch = None
        self._positions = None  # argument name -> position, on the first set_scalar

    def set_scalar(self, name: str, value) -> None:
        """Change the scalar argument ``name`` (as in the kernel's signature) for the next launches."""
        if self._positions is None:
            self._positions = {p: i for i, p in enumerate(inspect.signature(self.kernel).parameters)}
        position = self._positions[name]
        self.args[position] = value
        if self.bound:
            i, setter = self._scalars[position]
            setter((i,), value)

    def __call__(self) -> None:
        if self._launch is not None and self._generation == GENERATION[0]:
            self._launch(self._ckd, self._ctx)
            return
        self._launch, self.bound = None, False
        self.kernel(*self.args)  # the ordinary call: compiles or loads, checks every argument
        if self._use is None:
            self._use = bound_launch_available() and all(
                isinstance(a, (np.ndarray, float, int, np.floating, np.integer)) for a in self.args)
        if self._use:
            try:
                self._bind()
            except Exception as exc:  # pragma: no cover - a Taichi whose internals differ: stay ordinary
                log.warning("bound kernel launch unavailable (%s); ordinary launches", exc)
                self._use = False

    def _bind(self) -> None:
        import taichi as ti
        from taichi.lang import impl
        from taichi.types import primitive_types

        primal = self.kernel._primal
        key = primal.ensure_compiled(*self.args)
        t_kernel = primal.compiled_kernels[key]
        ctx = t_kernel.make_launch_context()
        scalars = {}
        slot = 0
        for pos, (value, argument) in enumerate(zip(self.args, primal.arguments)):
            needed = argument.annotation
            if isinstance(needed, ti.template):
                continue
            if isinstance(value, np.ndarray):
                if not value.flags.c_contiguous:
                    raise ValueError(f"argument {argument.name} is not C-contiguous")
                dtype = getattr(needed, "dtype", None)
                element_dim = 0 if dtype is None or id(dtype) in primitive_types.type_ids else dtype.ndim
                shape = value.shape[: value.ndim - element_dim]
                ctx.set_arg_external_array_with_shape((slot,), int(value.ctypes.data), value.nbytes,
                                                      list(shape), 0)
            elif id(needed) in primitive_types.real_type_ids:
                ctx.set_arg_float((slot,), float(value))
                scalars[pos] = (slot, lambda i, v, c=ctx: c.set_arg_float(i, float(v)))
            elif id(needed) in primitive_types.integer_type_ids:
                ctx.set_arg_int((slot,), int(value))
                scalars[pos] = (slot, lambda i, v, c=ctx: c.set_arg_int(i, int(v)))
            else:
                raise TypeError(f"argument {argument.name}: {type(value).__name__} cannot be bound")
            slot += 1
        prog = impl.get_runtime().prog
        self._ckd = prog.compile_kernel(prog.config(), prog.get_device_caps(), t_kernel)
        self._ctx, self._scalars, self._t_kernel = ctx, scalars, t_kernel
        self._launch = prog.launch_kernel
        self._generation = GENERATION[0]
        self.bound = True
