"""The runtime's patches of Taichi's Python front end change its speed, not what it produces."""
import textwrap
from pathlib import Path

import ancf_taichi
from ancf_taichi.runtime import ShortLineWrapper

PACKAGE = Path(ancf_taichi.__file__).resolve().parent


def _messages(lines):
    """What Taichi's get_pos_info wraps: each source line, and a caret line under a part of it padded
    with spaces to the line's length (taichi/lang/ast/ast_transformer_utils.py), at several columns."""
    for line in lines:
        yield line
        for a in range(0, len(line) + 1, 7):
            for b in (a, a + 1, a + 5, len(line)):
                hint = " " * a + "^" * max(b - a, 0)
                yield hint + " " * (len(line) - len(hint))


def test_short_line_wrapper_gives_textwrap_lines_on_the_kernel_sources():
    """Every line of the package's Taichi kernel modules (and of the runtime itself), with the caret
    lines Taichi builds under them, wraps to the same lines as textwrap.TextWrapper(width=80); so do the
    cases the fast path must leave alone or answer right: blank, empty, long, tabs, trailing spaces,
    non-ASCII, exactly 80 and 81 columns."""
    sources = [PACKAGE / "element" / "plate_kernels.py", PACKAGE / "element" / "thin_plate.py",
               PACKAGE / "element" / "junction.py",
               PACKAGE / "element" / "shape.py", PACKAGE / "runtime.py"]
    lines = [ln for src in sources for ln in src.read_text().splitlines()]
    lines += ["", "   ", "\t x = 1", "x = 1    ", "    y = f(x)  # é", "a" * 80, "a" * 81, " " * 79 + "b",
              "w " * 45, "  " + "word " * 15 + "   "]
    fast, slow = ShortLineWrapper(width=80), textwrap.TextWrapper(width=80)
    checked = 0
    for text in _messages(lines):
        assert fast.wrap(text) == slow.wrap(text), repr(text)
        checked += 1
    assert checked > 10000


def test_front_end_uses_the_short_line_wrapper_once_taichi_is_initialised():
    from ancf_taichi.runtime import init_taichi

    init_taichi("cpu", "f64")
    from taichi.lang.ast import ast_transformer_utils

    assert ast_transformer_utils.TextWrapper is ShortLineWrapper


def test_taichi_version_check_is_off_unless_the_user_asks():
    """ti.init would start a thread that asks Taichi's server for a newer version (with an id kept in
    ~/.taichi); init_taichi turns it off by TI_SKIP_VERSION_CHECK=ON unless the variable is already set."""
    import os
    import subprocess
    import sys

    code = ("import os; from ancf_taichi.runtime import init_taichi; init_taichi('cpu', 'f64'); "
            "import threading; print(os.environ.get('TI_SKIP_VERSION_CHECK'), "
            "sum(t.name != 'MainThread' and 'check' in str(getattr(t, '_target', '')) for t in threading.enumerate()))")
    env = {k: v for k, v in os.environ.items() if k != "TI_SKIP_VERSION_CHECK"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert out.stdout.split()[-2:] == ["ON", "0"], out.stdout + out.stderr
    out = subprocess.run([sys.executable, "-c", code], env={**env, "TI_SKIP_VERSION_CHECK": "OFF"},
                         capture_output=True, text=True, timeout=120)
    assert out.stdout.split()[-2] == "OFF", out.stdout + out.stderr
