"""Factorisations of the symmetric sparse matrices of the solvers: mass, tangent, HHT iteration matrix.

:class:`SPDFactor` orders the matrix by reverse Cuthill-McKee (``scipy.sparse.csgraph``), which turns
the ANCF plate matrices into narrow bands, and factors the band by Cholesky
(``scipy.linalg.cholesky_banded``). The constant mass matrix is factorised once and reused for every
acceleration solve. When Cholesky fails (the matrix is not positive definite: a tangent past a limit
point) the factor falls back to a sparse LU (``scipy.sparse.linalg.splu``) with diagonal pivoting in the
same symmetric ordering, so a solve still works, and the signs of the pivots give the inertia
(Sylvester's law), i.e. the number of negative eigenvalues, used for limit-point detection.

Wide bands (the ``fit`` section model, many elements around the section, 10^4 to 10^5 unknowns) go to
CHOLMOD's supernodal Cholesky (AMD ordering), through ``cvxopt.cholmod`` when cvxopt is installed (the
optional extra ``ancf_taichi[sparse]``): the band costs about n b^2 flops and (b + 1) n entries, where the
supernodal factor's fill and work grow more slowly with the section's width (docs/linear_solvers.md has the
measurements behind :data:`BAND_FLOPS_MAX` and :data:`BAND_ENTRIES_AUTO_MAX`). An indefinite matrix on
that path takes the same LU fallback, so the inertia is counted as before.

Tiny matrices (n <= ``dense_below``) take the dense LAPACK path.
"""
from __future__ import annotations

import logging

import numpy as np
import scipy.linalg as sla
from scipy.linalg.lapack import dpbtrf as _pbtrf
from scipy.linalg.lapack import dpbtrs as _pbtrs
from scipy.linalg.lapack import dpotrs as _potrs
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import reverse_cuthill_mckee

from ..errors import InputError, SolverError

log = logging.getLogger(__name__)

_BLAS_LIMITED = []


def limit_blas_threads() -> None:
    """Put the BLAS/LAPACK behind numpy and scipy on one thread, once per process.

    The banded Cholesky (LAPACK dpbtrf) of these narrow bands ran 2 to 130 times slower with OpenBLAS'
    two threads than with one on the 2-core machine (a 500 x 61 band: 99 ms against 0.74 ms); the
    parallel work of this package is in the Taichi kernels. Set ``ANCF_BLAS_THREADS`` to keep another
    count. Where numpy and scipy both run on OpenBLAS (their wheels) its own setter is called
    (:func:`_set_openblas_threads`, ~2 ms); otherwise threadpoolctl, whose scan of every loaded
    library costs ~12 ms a process.
    """
    if _BLAS_LIMITED:
        return
    import os

    _BLAS_LIMITED.append(True)
    n = os.environ.get("ANCF_BLAS_THREADS")
    count = int(n) if n else 1
    if _set_openblas_threads(count):
        return
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - a declared dependency
        log.warning("threadpoolctl is missing: BLAS keeps its default thread count")
        return
    threadpool_limits(limits=count, user_api="blas")


#: OpenBLAS' thread-count setters: numpy's and scipy's wheels prefix the symbols with ``scipy_``, and the
#: 64-bit-integer build appends ``64_``
_OPENBLAS_SETTERS = ("scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads",
                     "openblas_set_num_threads64_", "openblas_set_num_threads")


def _set_openblas_threads(count: int) -> bool:
    """``openblas_set_num_threads(count)`` in every OpenBLAS the process has mapped (``/proc/self/maps``),
    where numpy and scipy both say they were built on OpenBLAS. False, with nothing changed where a
    library could not be found or set, when this does not apply (no /proc, another BLAS): the caller then
    asks threadpoolctl."""
    import ctypes

    try:
        for module in (np, sla):
            top = __import__(module.__name__.split(".")[0])
            if "openblas" not in str(top.__config__.CONFIG["Build Dependencies"]["blas"]["name"]).lower():
                return False
        with open("/proc/self/maps") as maps:
            paths = {p[5].strip() for p in (line.split(None, 5) for line in maps)
                     if len(p) == 6 and "openblas" in p[5].lower()}
        setters = []
        for path in sorted(paths):
            lib = ctypes.CDLL(path)
            setter = next((getattr(lib, name) for name in _OPENBLAS_SETTERS if hasattr(lib, name)), None)
            if setter is None:
                return False
            setters.append(setter)
    except (OSError, AttributeError, KeyError, TypeError):
        return False
    if not setters:
        return False
    for setter in setters:
        setter.argtypes = [ctypes.c_int]
        setter(count)
    return True


#: matrices up to this size are factorised densely
DENSE_BELOW = 64
#: band storage above this many entries (bandwidth+1) * n uses the sparse LU path instead
MAX_BAND_ENTRIES = 50_000_000
#: largest n for which an unknown inertia is counted by a dense LDL^T
INERTIA_DENSE_MAX = 3000
#: the automatic choice keeps the banded Cholesky while its work n b^2 stays below this many
#: multiply-adds (the crossover with CHOLMOD measured between 6.6e8 and 4.9e9: docs/linear_solvers.md) ...
BAND_FLOPS_MAX = 2.0e9
#: ... and its storage (b + 1) n below this many entries (8 bytes each: 128 MiB); beyond either, the
#: supernodal Cholesky (CHOLMOD) when it is importable
BAND_ENTRIES_AUTO_MAX = 16_000_000
#: accepted values of ``SPDFactor(method=...)``
METHODS = ("auto", "banded", "cholmod", "splu")

_CHOLMOD = []
_LOGGED = set()


def _log_once(key, msg, *args) -> None:
    """log.info(msg, *args) the first time ``key`` is seen in this process."""
    if key not in _LOGGED:
        _LOGGED.add(key)
        log.info(msg, *args)


def cholmod_module():
    """``cvxopt.cholmod`` when cvxopt is importable, else None (looked up once per process)."""
    if not _CHOLMOD:
        try:
            from cvxopt import cholmod
        except ImportError as exc:
            log.info("cvxopt is not importable (%s): wide bands use the banded Cholesky or SuperLU", exc)
            cholmod = None
        _CHOLMOD.append(cholmod)
    return _CHOLMOD[0]


def choose_method(n: int, band: int, have_cholmod) -> str:
    """The sparse factorisation for an SPD candidate of order n and half-bandwidth ``band`` (after RCM).

    ``"banded"`` while the band is cheap (n b^2 <= :data:`BAND_FLOPS_MAX` and (b + 1) n <=
    :data:`BAND_ENTRIES_AUTO_MAX`), else ``"cholmod"`` when CHOLMOD is importable, else ``"banded"`` up to
    :data:`MAX_BAND_ENTRIES` entries and ``"splu"`` beyond. ``have_cholmod``: a bool, or a callable asked
    only where the band is not cheap (:func:`cholmod_module`: importing cvxopt costs a small model's
    first factorisation ~15 ms).
    """
    cheap = float(n) * band * band <= BAND_FLOPS_MAX and (band + 1) * n <= BAND_ENTRIES_AUTO_MAX
    if cheap:
        return "banded"
    if have_cholmod() if callable(have_cholmod) else have_cholmod:
        return "cholmod"
    return "banded" if (band + 1) * n <= MAX_BAND_ENTRIES else "splu"


def bandwidth(A: sp.spmatrix) -> int:
    """Largest |i - j| over the stored entries of a sparse matrix."""
    A = sp.coo_matrix(A)
    if A.nnz == 0:
        return 0
    return int(np.max(np.abs(A.row - A.col)))


def ldl_negative_count(A: sp.spmatrix):
    """Negative entries of D in CHOLMOD's simplicial P A P^T = L D L^T (cvxopt), None on a zero pivot.

    D is read as 1 / (D^{-1} 1), CHOLMOD's solve with ``sys = 6``; no pivoting, so the count is that of
    A's eigenvalues (Sylvester) unless rounding flips a pivot that is zero to working precision.
    """
    import cvxopt

    cholmod = cholmod_module()
    low = sp.tril(sp.csr_matrix(A)).tocoo()
    Ac = cvxopt.spmatrix(low.data, low.row.astype(np.int64), low.col.astype(np.int64), size=A.shape)
    saved = dict(cholmod.options)
    cholmod.options["supernodal"] = 0  # simplicial L D L^T: D may be negative
    try:
        F = cholmod.symbolic(Ac, uplo="L")
        cholmod.numeric(Ac, F)
        B = cvxopt.matrix(1.0, (A.shape[0], 1))
        cholmod.solve(F, B, sys=6)
    except ArithmeticError:
        return None
    finally:
        cholmod.options.clear()
        cholmod.options.update(saved)
    inv_d = np.array(B).ravel()
    if not np.all(np.isfinite(inv_d)):
        return None
    return int(np.sum(inv_d < 0.0))


def _band_map(A: sp.csr_matrix, iperm: np.ndarray, u: int) -> tuple:
    """Where the CSR entries of A go in LAPACK's upper band storage of P A P^T (half-bandwidth u, the
    permutation given by its inverse ``iperm``): (indptr, indices, sel, brow, bcol, u), the band being
    ``ab[brow, bcol] = A.data[sel]`` (entry A_ij at permuted (i', j') = (iperm[i], iperm[j]) with i' <= j'
    goes to ab[u + i' - j', j']). A must be canonical (sorted, no duplicates); its pattern is kept to
    recognise the next matrix of the same pattern."""
    n = A.shape[0]
    rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(A.indptr))
    pi, pj = iperm[rows], iperm[A.indices]
    sel = np.flatnonzero(pi <= pj)
    return A.indptr.copy(), A.indices.copy(), sel, u + pi[sel] - pj[sel], pj[sel], u


class SparseSum:
    """``c_1 A_1 + c_2 A_2 + ...`` of sparse matrices whose patterns repeat from call to call: the HHT
    iteration matrix M + c_K K + c_C C at every tangent refresh (scipy's two sparse additions cost a
    144-unknown plate's refresh ~0.1 ms). The union pattern and each term's positions in it are found on
    the first call and whenever a term's pattern differs from the last call's; a call is then one
    scatter-add per term. The entries are summed in the terms' order, as ``(A_1 + c_2 A_2) + c_3 A_3``
    sums them, and the result keeps the union pattern (entries that cancel stay as explicit zeros, which
    scipy would drop), so its pattern does not change with the values."""

    def __init__(self):
        self._patterns = None  # each term's (shape, indptr, indices) at the last call
        self._union = None  # (indptr, indices, shape) of the sum
        self._positions = None  # each term's entries' positions in the union's data

    def __call__(self, *terms) -> sp.csr_matrix:
        """``terms``: (coefficient, sparse matrix) pairs; a None matrix is skipped."""
        terms = [(float(c), sp.csr_matrix(A, dtype=float)) for c, A in terms if A is not None]
        for _, A in terms:
            A.sum_duplicates()
        if not self._same_patterns(terms):
            self._analyse(terms)
        indptr, indices, shape = self._union
        data = np.zeros(indices.size)
        for (c, A), pos in zip(terms, self._positions):
            data[pos] += A.data if c == 1.0 else c * A.data
        out = sp.csr_matrix((data, indices, indptr), shape=shape, copy=False)
        out.has_canonical_format = True  # rows sorted, no duplicates: the union's pattern
        return out

    def _same_patterns(self, terms) -> bool:
        old = self._patterns
        if old is None or len(old) != len(terms):
            return False
        return all(A.shape == shp and np.array_equal(A.indptr, ip) and np.array_equal(A.indices, ix)
                   for (_, A), (shp, ip, ix) in zip(terms, old))

    def _analyse(self, terms) -> None:
        shape = terms[0][1].shape
        if any(A.shape != shape for _, A in terms):
            raise InputError(f"SparseSum: the terms' shapes differ: {[A.shape for _, A in terms]}")
        n_cols = shape[1]
        keys = []
        for _, A in terms:
            rows = np.repeat(np.arange(shape[0], dtype=np.int64), np.diff(A.indptr))
            keys.append(rows * n_cols + A.indices)
        # the sorted distinct keys (a sort and a mask: numpy 2.4's np.unique hashes, 8x slower here)
        union = np.sort(np.concatenate(keys)) if keys else np.empty(0, dtype=np.int64)
        union = union[np.concatenate(([True], union[1:] != union[:-1]))] if union.size else union
        indices = (union % n_cols).astype(np.int32)
        indptr = np.searchsorted(union // n_cols, np.arange(shape[0] + 1)).astype(np.int32)
        self._union = (indptr, indices, shape)
        self._positions = [np.searchsorted(union, k) for k in keys]
        self._patterns = [(A.shape, A.indptr.copy(), A.indices.copy()) for _, A in terms]


def _method_key(factor) -> str:
    """The ``method`` argument that gives ``factor``'s path."""
    return {"banded-cholesky": "banded", "supernodal-cholesky": "cholmod"}.get(factor.method, "")


class SPDFactor:
    """Factor of a symmetric matrix A, Cholesky when A is positive definite.

    Parameters
    ----------
    A : (n, n) sparse matrix or ndarray, symmetric (only its symmetric part is meaningful).
    dense_below : int
        Factorise densely when ``n <= dense_below``.
    method : {"auto", "banded", "cholmod", "splu"}
        Sparse path: ``"auto"`` (default) picks by size and bandwidth (:func:`choose_method`);
        ``"cholmod"`` needs cvxopt. Every path falls back to the sparse LU when A is not positive
        definite.
    reuse : SPDFactor, optional
        A CHOLMOD factor of a matrix with A's sparsity pattern: A is factorised with its symbolic
        analysis, in its storage (it cannot solve afterwards). Ignored where that does not apply.

    Attributes
    ----------
    n : int
    positive_definite : bool
        True when the Cholesky factorisation succeeded.
    method : str
        ``"dense-cholesky"``, ``"banded-cholesky"``, ``"supernodal-cholesky"`` (CHOLMOD), ``"dense-lu"``
        or ``"sparse-lu"``.
    bandwidth : int or None
        Half-bandwidth after the reverse Cuthill-McKee ordering (sparse path).
    negative_pivots : int or None
        Number of negative eigenvalues of A (0 when positive definite); ``None`` when the LU needed
        off-diagonal pivoting and n is too large for a dense count.
    """

    def __init__(self, A, *, dense_below: int = DENSE_BELOW, method: str = "auto", reuse=None):
        if method not in METHODS:
            raise InputError(f"SPDFactor method = {method!r}; allowed: {', '.join(METHODS)}")
        limit_blas_threads()
        if sp.issparse(A):
            A = sp.csr_matrix(A, dtype=float)
        else:
            A = np.asarray(A, dtype=float)
        if A.ndim != 2 or A.shape[0] != A.shape[1]:
            raise InputError(f"SPDFactor needs a square matrix, got shape {A.shape}")
        self.n = int(A.shape[0])
        self.bandwidth = None
        self._negative = None
        self._perm = None
        self._requested = method
        self._pattern = None  # (indptr, indices) of a CHOLMOD factor's matrix
        self._band_map = None  # its pattern and band layout, for a banded factor (_band_map)
        if reuse is not None and self._refactor(A, reuse):
            return
        if self.n <= dense_below:
            self._factor_dense(A.toarray() if sp.issparse(A) else A)
        else:
            self._factor_sparse(sp.csr_matrix(A))
        log.debug("SPDFactor: n = %d, bandwidth %s, %s", self.n, self.bandwidth, self.method)

    # ------------------------------------------------------------------------------------------------
    def _factor_dense(self, A: np.ndarray) -> None:
        try:
            self._cho = sla.cho_factor(A, lower=False, check_finite=True)
            self.positive_definite = True
            self.negative_pivots = 0
            self.method = "dense-cholesky"
            return
        except sla.LinAlgError:
            pass
        except ValueError as exc:  # non-finite entries
            raise SolverError(f"cannot factorise a matrix with non-finite entries: {exc}") from None
        self.positive_definite = False
        self.method = "dense-lu"
        sym = 0.5 * (A + A.T)
        self.negative_pivots = int(np.sum(np.linalg.eigvalsh(sym) < 0.0))
        lu, piv = sla.lu_factor(A, check_finite=False)
        if np.any(np.diag(lu) == 0.0):
            raise SolverError(f"the {self.n} x {self.n} matrix is singular (zero pivot in LU)")
        self._lu = (lu, piv)

    def _factor_sparse(self, A: sp.csr_matrix) -> None:
        A.sum_duplicates()  # canonical (sorted, no duplicates): the band layout and its pattern need it
        if not np.all(np.isfinite(A.data)):
            raise SolverError("cannot factorise a matrix with non-finite entries")
        perm = reverse_cuthill_mckee(A, symmetric_mode=True).astype(np.int64)
        self._perm = perm
        self._iperm = np.empty_like(perm)
        self._iperm[perm] = np.arange(self.n)
        coo = A.tocoo()
        u = int(np.max(np.abs(self._iperm[coo.row] - self._iperm[coo.col]))) if A.nnz else 0
        del coo
        self.bandwidth = u
        choice = self._requested
        if choice == "auto":
            choice = choose_method(self.n, u, lambda: cholmod_module() is not None)
            if choice != "banded" or (u + 1) * self.n > BAND_ENTRIES_AUTO_MAX or self.n * u * u > BAND_FLOPS_MAX:
                what = {"cholmod": "supernodal Cholesky (CHOLMOD through cvxopt)",
                        "banded": "the banded Cholesky (cvxopt is missing: pip install ancf_taichi[sparse])",
                        "splu": "SuperLU (cvxopt is missing: pip install ancf_taichi[sparse])"}[choice]
                _log_once(choice, "SPDFactor: n = %d, RCM half-bandwidth %d (band: %.1e multiply-adds, %.0f "
                          "MiB): %s", self.n, u, float(self.n) * u * u, (u + 1) * self.n * 8 / 2**20, what)
        if choice == "cholmod":
            if cholmod_module() is None:
                raise InputError("SPDFactor method = 'cholmod' needs cvxopt (pip install cvxopt, or the "
                                 "extra ancf_taichi[sparse])")
            if self._factor_cholmod(A):  # CHOLMOD orders A itself (AMD); RCM only gave the bandwidth
                return
        if choice == "banded" and (self._requested == "banded" or (u + 1) * self.n <= MAX_BAND_ENTRIES):
            self._band_map = _band_map(A, self._iperm, u)
            if self._factor_banded(A.data):
                return
        Ap = A[perm][:, perm].tocsr()
        Ap.sort_indices()
        self._factor_splu(Ap)

    def _factor_banded(self, data) -> bool:
        """Banded Cholesky (LAPACK dpbtrf) of the matrix whose CSR entries are ``data``, laid into band
        storage by ``self._band_map``; False when it is not positive definite."""
        _, _, sel, brow, bcol, u = self._band_map
        ab = np.zeros((u + 1, self.n))
        ab[brow, bcol] = data[sel]
        cb, info = _pbtrf(ab, lower=0, overwrite_ab=1)
        if info != 0:  # a non-positive leading minor (info < 0 only for invalid arguments)
            return False
        self._cb = cb
        self.positive_definite = True
        self.negative_pivots = 0
        self.method = "banded-cholesky"
        return True

    def _factor_cholmod(self, A: sp.csr_matrix, F=None) -> bool:
        """Supernodal L L^T of A in CHOLMOD's AMD ordering; False when A is not positive definite.
        ``F``: a factor of a matrix of A's pattern, refactorised in place (its symbolic analysis kept)."""
        import cvxopt

        cholmod = cholmod_module()
        low = sp.tril(A).tocoo()
        Ac = cvxopt.spmatrix(low.data, low.row.astype(np.int64), low.col.astype(np.int64), size=A.shape)
        saved = dict(cholmod.options)
        cholmod.options["supernodal"] = 2  # L L^T; fails at the first non-positive pivot
        try:
            if F is None:
                F = cholmod.symbolic(Ac, uplo="L")
            cholmod.numeric(Ac, F)
        except ArithmeticError:
            return False
        finally:
            cholmod.options.clear()
            cholmod.options.update(saved)
        self._chol = F
        A.sum_duplicates()  # (the same matrix; a canonical pattern for _refactor's comparison)
        self._pattern = (A.indptr.copy(), A.indices.copy())
        self.positive_definite = True
        self.negative_pivots = 0
        self.method = "supernodal-cholesky"
        return True

    def _refactor(self, A, old: "SPDFactor") -> bool:
        """Factorise A with the analysis of ``old``, a factor of a matrix with A's sparsity pattern (the
        HHT iteration matrix M + c K at a new tangent or step). False (nothing done) where that does not
        apply or A is not positive definite; the caller then factorises from scratch.

        Banded path: ``old``'s ordering and band layout are reused (RCM and the re-indexing cost a small
        model's refresh 20 times the factorisation itself) and ``old`` stays valid. CHOLMOD path: its
        symbolic analysis is reused and ``old`` gives its factor up (it is overwritten in place and
        cannot solve any more)."""
        if not sp.issparse(A) or A.shape != (old.n, old.n) or self._requested not in ("auto", _method_key(old)):
            return False
        band = getattr(old, "_band_map", None)
        pat = band[:2] if band is not None else getattr(old, "_pattern", None)
        if pat is None or (band is None and getattr(old, "_chol", None) is None):
            return False
        A.sum_duplicates()  # canonical (sorted, no duplicates), as the pattern was recorded
        if not (np.array_equal(A.indptr, pat[0]) and np.array_equal(A.indices, pat[1])):
            return False
        if not np.all(np.isfinite(A.data)):
            return False
        if band is not None:
            self._perm, self._iperm, self.bandwidth = old._perm, old._iperm, old.bandwidth
            self._band_map = band
            if self._factor_banded(A.data):
                return True
            self._perm = self._iperm = self._band_map = None
            return False
        F, old._chol, old._pattern = old._chol, None, None
        old.method = "given up"
        self._perm = np.arange(self.n)  # not None: the sparse path (CHOLMOD permutes itself)
        self.bandwidth = old.bandwidth
        if self._factor_cholmod(A, F):
            return True
        self._perm = None
        return False

    def _factor_splu(self, Ap: sp.csr_matrix) -> None:
        # LU in the RCM order without further column permutation and with diagonal pivots preferred
        # (threshold 0.1): when no row interchange happened, U's diagonal holds the pivots of
        # A_p = L D L^T.
        self.method = "sparse-lu"
        try:
            lu = spla.splu(
                Ap.tocsc(), permc_spec="NATURAL", diag_pivot_thresh=0.1,
                options=dict(SymmetricMode=True),
            )
        except RuntimeError as exc:
            raise SolverError(f"the {self.n} x {self.n} matrix is singular: {exc}") from None
        d = lu.U.diagonal()
        self._splu = lu
        self._Ap = Ap
        if np.array_equal(lu.perm_r, np.arange(self.n)) and np.array_equal(lu.perm_c, np.arange(self.n)):
            self._negative = int(np.sum(d < 0.0))
            # A matrix too wide for band storage can still be positive definite.
            self.positive_definite = self._negative == 0
        else:
            self._negative = None  # a row interchange: counted on request by a dense LDL^T
            self.positive_definite = False

    @property
    def negative_pivots(self):
        """Number of negative eigenvalues (Sylvester's law of inertia on the pivots).

        Computed on request when the sparse LU had to interchange rows: by a dense Bunch-Kaufman LDL^T
        for ``n <= INERTIA_DENSE_MAX``, else by CHOLMOD's simplicial L D L^T (AMD ordering, no pivoting;
        the signs of D, a congruence of A) when cvxopt is importable; otherwise, or when that meets a
        zero pivot, ``None``.
        """
        if self._negative is None and not getattr(self, "_inertia_tried", False):
            self._inertia_tried = True
            if self.n <= INERTIA_DENSE_MAX:
                A = self._Ap.toarray()
                _, D, _ = sla.ldl(0.5 * (A + A.T))
                self._negative = int(np.sum(np.linalg.eigvalsh(D) < 0.0))
            elif cholmod_module() is not None:
                self._negative = ldl_negative_count(self._Ap)
        return self._negative

    @negative_pivots.setter
    def negative_pivots(self, value):
        self._negative = value

    # ------------------------------------------------------------------------------------------------
    def solve(self, b) -> np.ndarray:
        """Solve A x = b for b of shape (n,) or (n, k)."""
        b = np.asarray(b, dtype=float)
        if b.shape[0] != self.n or b.ndim not in (1, 2):
            raise InputError(f"right-hand side has shape {b.shape}, expected ({self.n},) or ({self.n}, k)")
        if self.method == "given up":
            raise SolverError("this factor gave its storage to a later SPDFactor(..., reuse=it)")
        if self._perm is None:
            if self.method == "dense-cholesky":
                # LAPACK's solve itself (cho_solve's batching wrapper costs ~25 us a call: a third of a
                # small model's Newton iteration)
                x, info = _potrs(self._cho[0], b, lower=int(self._cho[1]))
                if info != 0:  # pragma: no cover - only for invalid arguments
                    raise RuntimeError(f"LAPACK ?potrs failed, info = {info}")
                return x
            return sla.lu_solve(self._lu, b, check_finite=False)
        if self.method == "supernodal-cholesky":  # CHOLMOD applies its own permutation
            import cvxopt

            B = cvxopt.matrix(np.asfortranarray(b.reshape(self.n, -1)))
            cholmod_module().solve(self._chol, B)
            return np.array(B).reshape(b.shape)
        bp = b[self._perm]
        if self.method == "banded-cholesky":
            # LAPACK's banded Cholesky solve itself: what cho_solve_banded calls, without the wrapper's
            # argument handling (a third of a solve on a small model)
            xp, info = _pbtrs(self._cb, bp, lower=0, overwrite_b=1)
            if info != 0:  # pragma: no cover - only for invalid arguments
                raise RuntimeError(f"LAPACK ?pbtrs failed, info = {info}")
        else:
            xp = self._splu.solve(bp)
            xp = xp + self._splu.solve(bp - self._Ap @ xp)  # one step of iterative refinement
        return xp[self._iperm]

    __call__ = solve

    def __repr__(self) -> str:
        return (
            f"SPDFactor(n={self.n}, method={self.method!r}, positive_definite={self.positive_definite}, "
            f"bandwidth={self.bandwidth}, negative_pivots={self.negative_pivots})"
        )
