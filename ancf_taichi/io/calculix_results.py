"""Running ccx and reading the ``.dat`` and ``.frd`` files it writes (overview: :mod:`ancf_taichi.io.calculix`)."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

CCX_INSTALL_HINT = ("CalculiX is not installed (no 'ccx' on PATH); on Debian/Ubuntu install it with "
                    "'apt-get install -y calculix-ccx'")


# -- running ccx ------------------------------------------------------------------------------------------
def find_ccx(executable: str | None = None) -> str | None:
    """Path of the CalculiX executable, or None: ``executable`` when given (and nothing else), else $CCX,
    else ``ccx`` on PATH."""
    if executable:
        return shutil.which(executable)
    for cand in (os.environ.get("CCX"), "ccx"):
        if cand:
            p = shutil.which(cand)
            if p:
                return p
    return None


class CalculixError(RuntimeError):
    """ccx stopped with an error; ``log`` holds the tail of its output."""

    def __init__(self, message, log=""):
        super().__init__(message)
        self.log = log


def run_ccx(deck, *, executable: str | None = None, threads: int = 2, timeout: float | None = None,
            check: bool = True) -> dict:
    """Run ``ccx -i JOB`` in the deck's folder.

    Returns {"returncode", "wall_s", "log" (path of the captured output), "error" (first *ERROR line or
    "")}. With ``check``, a failed run raises :class:`CalculixError`; the ``.dat`` then still holds the
    steps that converged (a nonlinear static run stops at a limit point: ccx has no arc length).
    """
    import time

    exe = find_ccx(executable)
    if exe is None:
        raise FileNotFoundError(CCX_INSTALL_HINT)
    deck = Path(deck)
    env = dict(os.environ, OMP_NUM_THREADS=str(int(threads)), CCX_NPROC_EQUATION_SOLVER=str(int(threads)))
    t0 = time.perf_counter()
    proc = subprocess.run([exe, "-i", deck.stem], cwd=deck.parent, env=env, capture_output=True, text=True,
                          timeout=timeout)
    wall = time.perf_counter() - t0
    log_path = deck.with_suffix(".log")
    log_path.write_text(proc.stdout + proc.stderr)
    err = next((ln.strip() for ln in (proc.stdout + proc.stderr).splitlines() if "*ERROR" in ln), "")
    out = {"returncode": proc.returncode, "wall_s": wall, "log": str(log_path), "error": err}
    if check and (proc.returncode != 0 or err):
        raise CalculixError(f"ccx failed on {deck.name}: {err or 'exit status ' + str(proc.returncode)}",
                            (proc.stdout + proc.stderr)[-3000:])
    return out


# -- readers ----------------------------------------------------------------------------------------------
_HEADER = re.compile(r"^\s*(?P<what>[a-z][a-z .]*?)\s*\((?P<comp>[^)]*)\)\s*for set\s+(?P<set>\S+)\s+"
                     r"and time\s+(?P<time>\S+)")
_HEADER_NOCOMP = re.compile(r"^\s*(?P<what>total mass|mass|total [a-z ]+?)\s+for set\s+(?P<set>\S+)\s+"
                            r"and time\s+(?P<time>\S+)")


def _float(tok: str) -> float:
    try:
        return float(tok)
    except ValueError:  # ccx writes e.g. 1.234-100 for tiny exponents
        m = re.match(r"^([+-]?\d*\.?\d+)([+-]\d+)$", tok)
        return float(f"{m.group(1)}e{m.group(2)}") if m else float("nan")


@dataclass
class DatBlock:
    """One printed block of a ``.dat`` file: quantity, set, total time, and rows."""

    what: str
    components: tuple
    set: str
    time: float
    rows: dict  # node or element id -> values (tuple); totals: key "total"


@dataclass
class DatResults:
    """Contents of a ccx ``.dat`` file: printed blocks in file order and the eigenvalue tables."""

    blocks: list
    eigen: list  # per *FREQUENCY step: (n_modes, 4) rows [eigenvalue, omega rad/s, f Hz, imaginary]

    def select(self, what: str, set_name: str) -> list:
        """Blocks of one quantity (prefix, case-insensitive: "displacements", "total force") and set."""
        what = what.lower()
        return [b for b in self.blocks if b.what.lower().startswith(what) and b.set.upper() == set_name.upper()]

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Frequencies (Hz) of the last *FREQUENCY step."""
        return np.asarray(self.eigen[-1])[:, 2] if self.eigen else np.zeros(0)

    def history(self, node: int, set_name: str = "TIP", what: str = "displacements"):
        """(times (n,), values (n, 3)) of one node (deck id, 1-based) over the blocks of a set."""
        ts, vs = [], []
        for b in self.select(what, set_name):
            if node in b.rows:
                ts.append(b.time)
                vs.append(b.rows[node])
        return np.asarray(ts), np.asarray(vs, dtype=float).reshape(-1, 3)


def read_dat(path) -> DatResults:
    """Parse a CalculiX ``.dat`` file (``*NODE PRINT``, ``*EL PRINT`` blocks and eigenvalue output)."""
    lines = Path(path).read_text(errors="replace").splitlines()
    blocks, eigen = [], []
    k = 0
    while k < len(lines):
        ln = lines[k]
        m = _HEADER.match(ln) or _HEADER_NOCOMP.match(ln)
        if m:
            what = m.group("what").strip()
            comp = tuple(c.strip() for c in m.groupdict().get("comp", "").split(",")) if "comp" in m.groupdict() \
                and m.group("comp") is not None else ()
            t = _float(m.group("time"))
            rows = {}
            k += 1
            while k < len(lines) and not lines[k].strip():
                k += 1
            while k < len(lines) and lines[k].strip():
                tok = lines[k].split()
                if _HEADER.match(lines[k]) or _HEADER_NOCOMP.match(lines[k]):
                    break
                if what.startswith("total") or len(tok) == len(comp) or (not comp and len(tok) == 1):
                    rows["total"] = tuple(_float(x) for x in tok)
                else:
                    try:
                        key = int(tok[0])
                    except ValueError:
                        break
                    n_id = 2 if len(tok) > 1 + max(len(comp), 1) and comp and what.startswith(("stress", "strain")) else 1
                    rows[key] = tuple(_float(x) for x in tok[n_id:])
                k += 1
            blocks.append(DatBlock(what, comp, m.group("set"), t, rows))
            continue
        if "E I G E N V A L U E   O U T P U T" in ln:
            table = []
            k += 1
            while k < len(lines) and not re.match(r"^\s*\d+\s+\S+", lines[k]):
                k += 1
            while k < len(lines) and re.match(r"^\s*\d+\s+\S+", lines[k]):
                tok = lines[k].split()
                table.append([_float(x) for x in tok[1:5]])
                k += 1
            eigen.append(table)
            continue
        k += 1
    return DatResults(blocks=blocks, eigen=eigen)


@dataclass
class FrdResults:
    """Nodes and nodal result blocks of a ccx ``.frd`` file (ASCII)."""

    nodes: dict  # id -> (3,)
    blocks: list  # dicts: name, step, time, components, values {id: (k,)}

    def select(self, name: str) -> list:
        return [b for b in self.blocks if b["name"].upper() == name.upper()]


def read_frd(path) -> FrdResults:
    """Parse the ASCII ``.frd`` of ``*NODE FILE``: the node block (2C) and result blocks (100C, e.g. DISP).

    Fixed-width records: ``-1`` + id (I10) + values (E12.5 each); ``-4`` name, ``-5`` component, ``-3``
    end of block.
    """
    nodes, blocks = {}, []
    cur = None
    mode = None
    step = 0
    with open(path, errors="replace") as fh:
        for ln in fh:
            tok0 = ln.split(None, 1)
            key = tok0[0] if tok0 else ""
            if key == "2C":
                mode = "nodes"
                continue
            if key == "1PSTEP":
                tok = ln.split()
                step = int(tok[-1]) if tok[-1].isdigit() else step
                continue
            if ln.lstrip().startswith("100CL"):
                tok = ln.split()
                time = _float(tok[2]) if len(tok) > 2 else float("nan")
                cur = {"name": "", "step": step, "time": time, "components": [], "values": {}}
                mode = "result"
                continue
            if key == "-4" and cur is not None:
                cur["name"] = ln.split()[1]
                continue
            if key == "-5" and cur is not None:
                cur["components"].append(ln.split()[1])
                continue
            if key == "-3":
                if mode == "result" and cur is not None:
                    blocks.append(cur)
                cur, mode = None, None
                continue
            if key == "-1" and mode in ("nodes", "result"):
                nid = int(ln[3:13])
                body = ln[13:].rstrip()
                vals = [_float(body[i:i + 12]) for i in range(0, len(body), 12)]
                if mode == "nodes":
                    nodes[nid] = np.asarray(vals[:3])
                else:
                    cur["values"][nid] = np.asarray(vals)
    return FrdResults(nodes=nodes, blocks=blocks)
