"""SPDFactor against numpy: Cholesky of banded (RCM-ordered) sparse matrices, LU fallback, inertia;
SparseSum against scipy's sums; the BLAS thread limit against threadpoolctl's report."""
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import scipy.sparse as sp

from ancf_taichi.errors import InputError, SolverError
from ancf_taichi.solvers.linalg import SparseSum, SPDFactor, bandwidth


def grid_laplacian(nx, ny, shift=0.0, seed=0):
    """5-point Laplacian of an nx x ny grid plus ``(1 - shift) I``, rows shuffled symmetrically."""
    def lap1(m):
        return sp.diags([-np.ones(m - 1), 2 * np.ones(m), -np.ones(m - 1)], [-1, 0, 1])

    A = sp.kron(sp.identity(ny), lap1(nx)) + sp.kron(lap1(ny), sp.identity(nx))
    A = (A + (1.0 - shift) * sp.identity(nx * ny)).tocsr()
    p = np.random.default_rng(seed).permutation(nx * ny)
    return A[p][:, p].tocsr()


def test_banded_cholesky_matches_numpy():
    A = grid_laplacian(30, 8)  # n = 240 > the dense threshold
    F = SPDFactor(A)
    assert F.positive_definite and F.method == "banded-cholesky" and F.negative_pivots == 0
    # RCM recovers a narrow band from the shuffled ordering
    assert bandwidth(A) > 100
    assert F.bandwidth <= 2 * 8 + 2
    rng = np.random.default_rng(1)
    Ad = A.toarray()
    b = rng.standard_normal(240)
    B = rng.standard_normal((240, 4))
    np.testing.assert_allclose(F.solve(b), np.linalg.solve(Ad, b), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(F.solve(B), np.linalg.solve(Ad, B), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("shift", [1.3, 2.5, 6.0])
def test_indefinite_falls_back_and_counts_negative_eigenvalues(shift):
    A = grid_laplacian(20, 6, shift=shift)
    F = SPDFactor(A)
    Ad = A.toarray()
    n_neg = int(np.sum(np.linalg.eigvalsh(Ad) < 0.0))
    assert n_neg > 0
    assert not F.positive_definite and F.method == "sparse-lu"
    assert F.negative_pivots == n_neg
    b = np.random.default_rng(2).standard_normal((120, 2))
    np.testing.assert_allclose(F.solve(b), np.linalg.solve(Ad, b), rtol=1e-8, atol=1e-10)


def test_dense_path_for_tiny_matrices():
    A = grid_laplacian(4, 3)
    F = SPDFactor(A)
    assert F.method == "dense-cholesky" and F.positive_definite
    b = np.arange(12.0)
    np.testing.assert_allclose(F.solve(b), np.linalg.solve(A.toarray(), b), rtol=1e-12)
    G = SPDFactor(grid_laplacian(4, 3, shift=3.0).toarray())
    n_neg = int(np.sum(np.linalg.eigvalsh(grid_laplacian(4, 3, shift=3.0).toarray()) < 0))
    assert G.method == "dense-lu" and not G.positive_definite and G.negative_pivots == n_neg
    np.testing.assert_allclose(
        G.solve(b), np.linalg.solve(grid_laplacian(4, 3, shift=3.0).toarray(), b), rtol=1e-10
    )


def test_errors():
    with pytest.raises(InputError):
        SPDFactor(np.ones((3, 4)))
    with pytest.raises(InputError):
        SPDFactor(np.eye(3)).solve(np.ones(4))
    singular = sp.diags([1.0] * 99 + [0.0]).tocsr()
    with pytest.raises(SolverError):
        SPDFactor(singular)
    with pytest.raises(SolverError):
        SPDFactor(np.array([[1.0, np.nan], [np.nan, 1.0]]))


def test_cholmod_refactorisation_reuses_the_symbolic_analysis():
    """SPDFactor(B, reuse=F_A) for B of A's pattern: the same solution as a fresh factor of B (and as a
    dense solve); F_A gives its storage up and refuses to solve; another pattern or an indefinite B
    falls back to a fresh factorisation."""
    pytest.importorskip("cvxopt")
    A = grid_laplacian(30, 20, shift=1.0)
    B = sp.csr_matrix(A + sp.diags(np.linspace(0.5, 2.0, A.shape[0])))
    b = np.random.default_rng(1).standard_normal(A.shape[0])
    FA = SPDFactor(A, method="cholmod")
    FB = SPDFactor(B, method="cholmod", reuse=FA)
    assert FB.method == "supernodal-cholesky" and FB.positive_definite
    np.testing.assert_allclose(FB.solve(b), np.linalg.solve(B.toarray(), b), rtol=1e-10, atol=1e-12)
    with pytest.raises(SolverError, match="gave its storage"):
        FA.solve(b)
    C = sp.csr_matrix(B + sp.eye(A.shape[0], k=5))  # another pattern: a fresh factor
    C = sp.csr_matrix(0.5 * (C + C.T))
    FC = SPDFactor(C, method="cholmod", reuse=FB)
    np.testing.assert_allclose(FC.solve(b), np.linalg.solve(C.toarray(), b), rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(FB.solve(b), np.linalg.solve(B.toarray(), b), rtol=1e-10, atol=1e-12)
    D = sp.csr_matrix(B - 10.0 * sp.eye(A.shape[0]))  # same pattern, indefinite: the LU fallback
    FD = SPDFactor(D, method="cholmod", reuse=FB)
    assert not FD.positive_definite
    np.testing.assert_allclose(FD.solve(b), np.linalg.solve(D.toarray(), b), rtol=1e-8, atol=1e-10)


def test_banded_refactorisation_reuses_the_ordering():
    """SPDFactor(B, reuse=F_A) for B of A's pattern on the banded path: the solution of a dense solve of B,
    A's ordering kept, and F_A still solving A; another pattern or an indefinite B: a fresh factor."""
    A = grid_laplacian(30, 8)
    B = sp.csr_matrix(A + sp.diags(np.linspace(0.5, 2.0, A.shape[0])))
    b = np.random.default_rng(3).standard_normal(A.shape[0])
    FA = SPDFactor(A)
    FB = SPDFactor(B, reuse=FA)
    assert FB.method == "banded-cholesky" and FB.positive_definite and FB.bandwidth == FA.bandwidth
    assert FB._perm is FA._perm  # the ordering was not recomputed
    np.testing.assert_allclose(FB.solve(b), np.linalg.solve(B.toarray(), b), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(FA.solve(b), np.linalg.solve(A.toarray(), b), rtol=1e-10, atol=1e-12)
    # the same bits as a factor from scratch (the same ordering, the same band)
    np.testing.assert_array_equal(FB.solve(b), SPDFactor(B).solve(b))
    C = sp.csr_matrix(B + sp.eye(A.shape[0], k=3) + sp.eye(A.shape[0], k=-3))  # another pattern
    FC = SPDFactor(C, reuse=FB)
    assert FC._perm is not FB._perm
    np.testing.assert_allclose(FC.solve(b), np.linalg.solve(C.toarray(), b), rtol=1e-10, atol=1e-12)
    D = sp.csr_matrix(B - 2.5 * sp.eye(A.shape[0]))  # B's pattern, indefinite: the LU fallback
    FD = SPDFactor(D, reuse=FB)
    n_neg = int(np.sum(np.linalg.eigvalsh(D.toarray()) < 0.0))
    assert not FD.positive_definite and FD.negative_pivots == n_neg > 0
    np.testing.assert_allclose(FD.solve(b), np.linalg.solve(D.toarray(), b), rtol=1e-8, atol=1e-10)


def test_sparse_sum_matches_scipy_on_repeated_and_changed_patterns():
    rng = np.random.default_rng(4)
    n = 60

    def rand(density, seed):
        R = sp.random(n, n, density=density, random_state=seed, format="csr")
        return sp.csr_matrix(R + R.T)

    M, K, C = rand(0.05, 1), rand(0.1, 2), rand(0.02, 3)
    total = SparseSum()
    for trial in range(3):
        K = sp.csr_matrix((rng.standard_normal(K.nnz), K.indices, K.indptr), shape=K.shape)  # new values
        cK, cC = float(rng.uniform(1e-7, 1e-3)), float(rng.uniform(1e-4, 1e-2))
        S = total((1.0, M), (cK, K), (cC, C))
        np.testing.assert_array_equal(S.toarray(), (M + cK * K + cC * C).toarray())  # the same bits
    K2 = rand(0.15, 5)  # another pattern: found again
    np.testing.assert_array_equal(total((1.0, M), (0.3, K2), (0.2, None)).toarray(), (M + 0.3 * K2).toarray())
    with pytest.raises(InputError, match="shapes"):
        SparseSum()((1.0, M), (1.0, sp.identity(n + 1, format="csr")))


def test_limit_blas_threads_puts_every_blas_on_one_thread():
    """Checked by threadpoolctl's own report, in a fresh process whose BLAS threadpoolctl first set to 2."""
    threadpoolctl = pytest.importorskip("threadpoolctl")
    del threadpoolctl
    code = textwrap.dedent("""
        import numpy, scipy.linalg, threadpoolctl
        threadpoolctl.threadpool_limits(limits=2, user_api="blas")
        before = [d["num_threads"] for d in threadpoolctl.threadpool_info() if d["user_api"] == "blas"]
        from ancf_taichi.solvers.linalg import limit_blas_threads
        limit_blas_threads()
        after = [d["num_threads"] for d in threadpoolctl.threadpool_info() if d["user_api"] == "blas"]
        print(before, after)
    """)
    env = {k: v for k, v in __import__("os").environ.items() if k != "ANCF_BLAS_THREADS"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    before, after = (eval(part + "]") for part in out.stdout.strip().rstrip("]").split("] "))
    if not before or max(before) < 2:
        pytest.skip(f"BLAS would not take 2 threads here ({before})")
    assert after == [1] * len(before)
