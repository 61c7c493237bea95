"""The node-tree block LU of the FE balance's Jacobian against dense and SuperLU solves."""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spl
from threadpoolctl import threadpool_info, threadpool_limits

import fem.corotational.blocklu as blocklu
from fem.corotational.blocklu import block_plan
from fem.corotational.frc import case_model
from fem.corotational.hb import FeHbSystem
from validate.case import load_case
from validate.continuation import Factor, bordered

B = 5


def tree_matrix(edges, nodes, seed=0, symmetric=False):
    """A dense matrix of random B x B node blocks wherever ``edges`` (and the diagonal) couple."""
    rng = np.random.default_rng(seed)
    A = np.zeros((nodes * B, nodes * B))
    for p in range(nodes):
        A[p * B:(p + 1) * B, p * B:(p + 1) * B] = rng.standard_normal((B, B)) + 4 * np.eye(B)
    for p, q in edges:
        A[p * B:(p + 1) * B, q * B:(q + 1) * B] = rng.standard_normal((B, B))
        A[q * B:(q + 1) * B, p * B:(p + 1) * B] = rng.standard_normal((B, B))
    return (A + A.T) / 2 if symmetric else A


#: a T of three chains meeting at node 3, numbered out of order
T_EDGES = [(0, 1), (1, 3), (3, 2), (2, 4), (3, 5), (5, 6), (6, 7)]


def csc(A, size=B):
    """A as CSC with its block plan attached, as the FE balance attaches it."""
    J = sp.csc_matrix(A)
    J.sort_indices()
    J.block_plan = block_plan(J.indices, J.indptr, size)
    return J


def test_block_lu_solves_the_bordered_tree_system_as_dense_lu():
    A = tree_matrix(T_EDGES, 8)
    J = csc(A)
    plan = J.block_plan
    assert plan is not None and plan.parent[plan.order[-1]] == -1
    rng = np.random.default_rng(1)
    col, row, r = rng.standard_normal(len(A)), rng.standard_normal(len(A)), rng.standard_normal(len(A) + 1)
    full = np.block([[A, col[:, None]], [row[None, :], np.array([[0.7]])]])
    x = Factor(bordered(J, col, row, 0.7)).solve(r)
    assert np.linalg.norm(x - np.linalg.solve(full, r)) <= 1e-11 * np.linalg.norm(x)
    x = Factor(J).solve(r[:-1])
    assert np.linalg.norm(x - np.linalg.solve(A, r[:-1])) <= 1e-11 * np.linalg.norm(x)


def test_the_bordered_system_factors_where_J_is_singular():
    """At a fold J is singular and the bordered matrix is not: the border joins the root's block."""
    A = tree_matrix(T_EDGES, 8, symmetric=True)
    lam, V = np.linalg.eigh(A)
    A = A - lam[3] * np.eye(len(A))                     # J with a null vector V[:, 3]
    J = csc(A)
    assert J.block_plan is not None
    rng = np.random.default_rng(2)
    col, row, r = V[:, 3] + 0.1 * rng.standard_normal(len(A)), V[:, 3], rng.standard_normal(len(A) + 1)
    full = np.block([[A, col[:, None]], [row[None, :], np.array([[0.0]])]])
    assert np.linalg.cond(full) < 1e6 and np.linalg.cond(A) > 1e12
    x = Factor(bordered(J, col, row, 0.0)).solve(r)
    assert np.linalg.norm(x - np.linalg.solve(full, r)) <= 1e-9 * np.linalg.norm(x)


@pytest.mark.parametrize("edges, nodes, size", [
    ([(0, 1), (1, 2), (2, 0)], 3, B),          # a loop: no leaves-first order without fill
    (T_EDGES, 8, B + 1),                       # blocks that are not the nodes'
])
def test_a_pattern_that_is_not_a_node_tree_is_left_to_superlu(edges, nodes, size):
    assert csc(tree_matrix(edges, nodes), size).block_plan is None


def test_the_fe_balance_jacobian_is_solved_as_by_superlu():
    """The T-beam's dR/dx (H = 3, at twice the linear orbit at the resonance) and its bordered
    matrix: block LU and SuperLU agree to the round-off of the matrix's conditioning."""
    system = FeHbSystem(case_model(load_case("cases/tbeam_chen2022.toml")), 3)
    x = 2 * system.linear(32.0, 1e-3)
    ev = system.evaluate(x, 32.0, 1e-3)
    assert ev.J.block_plan is not None
    rng = np.random.default_rng(3)
    m = system.size
    for A, r in [(ev.J, -ev.R), (bordered(ev.J, ev.R_omega, rng.standard_normal(m), 0.0), rng.standard_normal(m + 1))]:
        x_block = Factor(A).solve(r)
        plain = bordered(ev.J.copy(), ev.R_omega, A.row, 0.0) if len(r) > m else sp.csc_matrix(ev.J)
        x_lu = spl.splu(plain, permc_spec="NATURAL").solve(r)
        assert np.linalg.norm(x_block - x_lu) <= 1e-8 * np.linalg.norm(x_lu)


def test_the_block_products_run_on_one_blas_thread(monkeypatch):
    """b x b blocks: a second BLAS thread costs more than it saves, so factor and solve hold the
    pools to one thread whatever the caller's setting."""
    seen = []
    for name in ("_factor", "_solve"):
        kernel = getattr(blocklu, name)
        monkeypatch.setattr(blocklu, name, lambda *a, _k=kernel: seen.append(
            max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas")) or _k(*a))
    J = csc(tree_matrix(T_EDGES, 8))
    with threadpool_limits(2):
        Factor(J).solve(np.ones(J.shape[0]))
    assert seen == [1, 1]
