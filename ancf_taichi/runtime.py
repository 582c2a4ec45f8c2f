"""One ``ti.init`` per process, made on demand by the CLI, the tests or a script, never at import."""
from __future__ import annotations

import logging
import os
import textwrap

log = logging.getLogger(__name__)

_STATE: dict = {}
GENERATION = [0]  # counts ti.init calls: launches bound under an earlier runtime must not be reused

ARCHES = ("cpu", "cuda", "vulkan", "metal", "gpu")


def init_taichi(arch: str = "cpu", precision: str = "f64", **kwargs):
    """Initialise Taichi once; later calls with the same settings are no-ops.

    A later call asking for different settings raises, since Taichi's fields would be invalidated.
    Returns the ``taichi`` module.
    """
    import taichi as ti

    key = (arch, precision)
    if _STATE.get("key") is not None:
        if _STATE["key"] != key:
            raise RuntimeError(
                f"Taichi was already initialised with arch/precision {_STATE['key']}, not {key}"
            )
        return ti
    if arch not in ARCHES:
        from .errors import InputError

        raise InputError(f"arch = {arch!r} is not one of {list(ARCHES)}")
    fp = ti.f64 if precision == "f64" else ti.f32
    ti_arch = {"cpu": ti.cpu, "cuda": ti.cuda, "vulkan": ti.vulkan, "metal": ti.metal, "gpu": ti.gpu}[arch]
    opts = dict(arch=ti_arch, default_fp=fp, default_ip=ti.i32, log_level=ti.WARN)
    opts.update(kwargs)
    # ti.init starts a thread that asks Taichi's server for a newer version once a day, sending an id
    # kept in ~/.taichi: no place in an engineering run (clusters without network, a CPU share and a
    # file write at start-up). The user's own TI_SKIP_VERSION_CHECK wins.
    os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
    ti.init(**opts)
    GENERATION[0] += 1
    got = ti.lang.impl.current_cfg().arch
    if arch != "cpu" and got in (ti.x64, ti.arm64):
        log.warning("arch = %r: no such device here, Taichi runs on the CPU (%s) instead", arch, got.name)
    prepare_front_end()
    _STATE["key"] = key
    log.info("taichi initialised: arch=%s precision=%s", arch, precision)
    return ti


def taichi_settings():
    """The (arch, precision) Taichi was initialised with, or None."""
    return _STATE.get("key")


def install_front_end_hook() -> None:
    """Patch Taichi's kernel_impl (:func:`_memoise_function_sources`) the moment it is imported.

    ``import taichi`` decorates Taichi's own math library (about 90 ``ti.func``), and each decorator runs
    the class-body test (``inspect.getframeinfo``, which walks every loaded module) before any module of
    this package could patch it: a fifth of a fresh process's start-up. An import hook on
    ``taichi.lang.kernel_impl`` patches it right after that module runs, before the decorators. Called
    once from ``ancf_taichi/__init__``; does nothing when Taichi is already imported.
    """
    import importlib.machinery  # (not importlib.abc: it pulls in importlib.resources, 0.1 s)
    import sys

    name = "taichi.lang.kernel_impl"
    if name in sys.modules or any(getattr(f, "_ancf_hook", False) for f in sys.meta_path):
        return

    class _Hook:  # a meta path finder (find_spec is the whole protocol)
        _ancf_hook = True

        def find_spec(self, fullname, path, target=None):
            if fullname != name:
                return None
            spec = importlib.machinery.PathFinder.find_spec(fullname, path)
            if spec is None or spec.loader is None or not hasattr(spec.loader, "exec_module"):
                return spec
            run = spec.loader.exec_module

            def exec_module(module):
                run(module)
                try:
                    sys.meta_path.remove(self)
                except ValueError:  # pragma: no cover
                    pass
                try:
                    _memoise_function_sources(module)
                except Exception:  # pragma: no cover - another Taichi layout: leave it alone
                    log.debug("front-end hook: kernel_impl not patched", exc_info=True)

            spec.loader.exec_module = exec_module
            return spec

    sys.meta_path.insert(0, _Hook())


def prepare_front_end() -> None:
    """Memoise the parts of Taichi's Python front end that repeat the same work (below); idempotent.

    Called by the kernel modules right after ``import taichi`` (their decorators run the class-body test
    at import, before any ``ti.init``: 93 ``inspect.getframeinfo`` calls, each walking every loaded
    module, were a quarter of a fresh process's start-up while the patch waited for ``init_taichi``) and
    again by :func:`init_taichi`. It patches Python functions of Taichi only; no ``ti.init``.
    """
    _memoise_source_positions()
    _memoise_function_sources()


def _memoise_source_positions() -> None:
    """Cache Taichi's source-position messages, which its front end rebuilds for every AST node it visits.

    Taichi 1.7 formats a debug message (file, line, the source line wrapped at 80 columns with a caret
    line under it, by textwrap) for each node it transforms, although the message is only ever shown in
    an error. The unrolled loops of the element kernels visit the same few hundred source nodes tens of
    thousands of times, and the formatting alone took about 40 % of the front end's time in every process
    (docs/performance.md), even when the compiled kernels come from the offline cache. The message
    depends only on the node's position and the function's source, which is what the cache key holds,
    so the messages are the same strings as before.
    """
    try:
        from taichi.lang.ast import ast_transformer_utils
        from taichi.lang.ast.ast_transformer_utils import ASTTransformerContext
    except ImportError:  # pragma: no cover - another Taichi layout: leave it alone
        return
    if getattr(ast_transformer_utils, "TextWrapper", None) is textwrap.TextWrapper:
        ast_transformer_utils.TextWrapper = ShortLineWrapper  # the same lines, faster (below)
    original = ASTTransformerContext.get_pos_info
    if getattr(original, "_ancf_memoised", False):
        return
    cache: dict = {}

    def get_pos_info(self, node):
        key = (self.file, self.lineno_offset, self.indent, self.func.func.__name__, type(node).__name__,
               node.lineno, getattr(node, "end_lineno", None), node.col_offset,
               getattr(node, "end_col_offset", None))
        msg = cache.get(key)
        if msg is None:
            msg = cache[key] = original(self, node)
        return msg

    get_pos_info._ancf_memoised = True
    ASTTransformerContext.get_pos_info = get_pos_info


class ShortLineWrapper(textwrap.TextWrapper):
    """``textwrap.TextWrapper`` whose ``wrap`` answers a short line of plain spaces and printable text
    directly: such a line fits in ``width`` and is not split, and with the default options TextWrapper
    only drops its trailing spaces (its leading ones stay: the paragraph starts there), or returns no
    line at all when the text is blank. Everything else goes to TextWrapper. Taichi's source-position
    messages wrap two such lines for each of the thousands of source nodes its front end visits (about
    a tenth of the kernels' first calls in a fresh process, docs/performance.md); the lines are the same
    (``tests/test_runtime.py`` compares them on this package's kernel sources)."""

    def wrap(self, text):
        if (len(text) <= self.width and text.isascii() and text.isprintable() and self.expand_tabs
                and self.replace_whitespace and self.drop_whitespace and not self.initial_indent
                and not self.subsequent_indent and self.max_lines is None):
            stripped = text.rstrip(" ")
            return [stripped] if stripped.strip(" ") else []
        return super().wrap(text)


def _memoise_function_sources(kernel_impl=None) -> None:
    """Read each Taichi function's source once per process, not at every call site the front end expands.

    Taichi 1.7's front end fetches, re-wraps and dedents a ``ti.func``'s source (``inspect`` walks every
    loaded module to find its file, then tokenizes the file) each time it meets a call to it, and the
    unrolled loops of the element kernels call the same few functions hundreds of times; each decorator
    also asks ``inspect.getframeinfo`` whether it sits in a class body. Together these were about a third
    of the front end and of the CLI's import time (docs/performance.md, "Small models"). A function's
    source does not change while a process runs, so the lookups are memoised here (keyed by the function
    object) and the class-body test reads the one source line it needs through ``linecache``. The
    front end still parses a fresh tree at every call site (it annotates the tree), so the generated IR,
    and with it the offline-cache key, is the same as before.
    """
    import functools
    import linecache
    import sys
    import textwrap
    import types

    if kernel_impl is None:
        try:
            from taichi.lang import kernel_impl
        except ImportError:  # pragma: no cover - another Taichi layout: leave it alone
            return
    if getattr(kernel_impl, "_ancf_memoised", False):
        return
    needed = ("getsourcefile", "getsourcelines", "textwrap", "_inside_class", "_KERNEL_CLASS_STACKFRAME_STMT_RES")
    if not all(hasattr(kernel_impl, name) for name in needed):  # pragma: no cover - another Taichi
        return
    source_file, source_lines = {}, {}
    original_file, original_lines = kernel_impl.getsourcefile, kernel_impl.getsourcelines

    def getsourcefile(obj):
        if obj not in source_file:
            source_file[obj] = original_file(obj)
        return source_file[obj]

    def getsourcelines(obj):
        if obj not in source_lines:
            source_lines[obj] = original_lines(obj)
        lines, start = source_lines[obj]
        return list(lines), start

    kernel_impl.getsourcefile = getsourcefile
    kernel_impl.getsourcelines = getsourcelines
    kernel_impl.textwrap = types.SimpleNamespace(fill=functools.lru_cache(maxsize=None)(textwrap.fill),
                                                 dedent=functools.lru_cache(maxsize=4096)(textwrap.dedent))
    patterns = kernel_impl._KERNEL_CLASS_STACKFRAME_STMT_RES

    def _inside_class(level_of_class_stackframe):  # same frame depth as the function it replaces
        try:
            frame = sys._getframe(level_of_class_stackframe)
        except ValueError:
            return False
        line = linecache.getline(frame.f_code.co_filename, frame.f_lineno).strip()
        return any(p.match(line) for p in patterns)

    kernel_impl._inside_class = _inside_class
    kernel_impl._ancf_memoised = True


def reset_taichi() -> None:
    """``ti.reset()`` (which writes new kernels to the offline cache) and forget the settings, so a
    later :func:`init_taichi` starts afresh. A sweep's workers call it before they exit."""
    if _STATE.get("key") is None:
        return
    import taichi as ti

    ti.reset()
    _STATE.clear()
