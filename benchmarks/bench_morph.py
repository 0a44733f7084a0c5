"""MorphShape re-evaluation speed: ``python -m benchmarks.bench_morph``.

Case 1: 1M vertices, 16 dense targets — compared with ``numpy.tensordot``
over the same dense float32 deltas, measured in this run (goal ≤ 1.25×).
Case 2: 1M vertices, 64 sparse targets each moving 2 % of the vertices —
compared with case 1 (goal ≤ 0.3×, issue 25; the bytes the sparse deltas and the
output need are 0.2× the dense case's).
Effective bandwidth counts the delta bytes read (values, plus row and target
indices for sparse storage). Times are medians of alternating rounds
(:func:`benchmarks.common.alternate`): dense vs tensordot, then sparse vs dense.
"""

from __future__ import annotations


import numpy as np

from pyafx.morph import MorphModel

from .common import alternate, print_load, record
from pyafx.scene.node import Node


def _morph(points: np.ndarray, targets: list[np.ndarray]) -> Node:
    shape = lambda p: Node("Shape", geometry=Node("PointSet", coord=Node("Coordinate", point=p)))  # noqa: E731
    return Node("MorphShape", baseShape=shape(points), targetShapes=[shape(t) for t in targets],
                weights=np.zeros(len(targets)))




def main(n_vertices: int = 1_000_000, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    base = rng.normal(size=(n_vertices, 3)).astype(np.float32)

    # ---- dense: 16 targets moving every vertex
    n_dense = 16
    dense_targets = [base + rng.normal(scale=0.1, size=base.shape).astype(np.float32) for _ in range(n_dense)]
    model = MorphModel(_morph(base, dense_targets))
    del dense_targets
    (ch,) = model.channels
    deltas = ch.dense                      # (16, 3M) float32: the same data tensordot reads
    w = rng.uniform(0.1, 1.0, n_dense)      # all non-zero: no skipping in the comparison
    w32 = w.astype(np.float32)
    la0 = print_load("start")
    med = alternate({"dense": lambda: model.evaluate_arrays(w),
                     "tensordot": lambda: np.tensordot(w32, deltas, axes=1)})
    t_dense, t_td = med["dense"], med["tensordot"]
    got = model.evaluate_arrays(w)[0][1]
    ref = base + np.tensordot(w, deltas.astype(np.float64), axes=1).reshape(base.shape)
    err_dense = float(np.abs(got - ref).max())
    dense_bytes = deltas.nbytes
    del deltas, ch

    # ---- sparse: 64 targets, each moving 2 % of the vertices
    n_sparse, frac = 64, 0.02
    k = int(frac * n_vertices)
    sparse_targets, moved = [], []
    for _ in range(n_sparse):
        rows = rng.choice(n_vertices, k, replace=False)
        t = base.copy()
        t[rows] += rng.normal(scale=0.1, size=(k, 3)).astype(np.float32)
        sparse_targets.append(t)
        moved.append(rows)
    smodel = MorphModel(_morph(base, sparse_targets))
    (sch,) = smodel.channels
    assert sch.dense.shape[0] == 0, "sparse targets must be stored sparsely"
    sw = rng.uniform(0.1, 1.0, n_sparse)
    med = alternate({"sparse": lambda: smodel.evaluate_arrays(sw),
                     "dense": lambda: model.evaluate_arrays(w)})
    t_sparse, t_dense2 = med["sparse"], med["dense"]
    cpu_ratio = med.cpu["sparse"] / med.cpu["dense"]
    del model
    got = smodel.evaluate_arrays(sw)[0][1].astype(np.float64)
    want = base.astype(np.float64)
    for wi, t in zip(sw, sparse_targets):
        want += wi * (t.astype(np.float64) - base)
    err_sparse = float(np.abs(got - want).max())
    sparse_bytes = sch.delta_nbytes

    res = {
        "dense_s": t_dense, "tensordot_s": t_td, "dense_vs_tensordot": t_dense / t_td,
        "dense_GBps": dense_bytes / t_dense / 1e9, "tensordot_GBps": dense_bytes / t_td / 1e9,
        "sparse_s": t_sparse, "dense_again_s": t_dense2, "sparse_vs_dense": t_sparse / t_dense2,
        "sparse_vs_dense_cpu": cpu_ratio,
        "sparse_GBps": sparse_bytes / t_sparse / 1e9,
        "max_abs_err_dense": err_dense, "max_abs_err_sparse": err_sparse,
    }
    print(f"MorphShape re-evaluation, {n_vertices:,} vertices")
    print(f"  dense  {n_dense} targets : {t_dense * 1e3:8.2f} ms  {res['dense_GBps']:6.2f} GB/s of deltas   "
          f"(numpy.tensordot {t_td * 1e3:.2f} ms, {res['tensordot_GBps']:.2f} GB/s)  "
          f"ratio {res['dense_vs_tensordot']:.2f}x  [goal <= 1.25x]  max err {err_dense:.1e}")
    print(f"  sparse {n_sparse} targets x {frac:.0%}: {t_sparse * 1e3:8.2f} ms  {res['sparse_GBps']:6.2f} GB/s "
          f"of deltas   ratio to dense (alternating, {t_dense2 * 1e3:.2f} ms) {res['sparse_vs_dense']:.3f}x wall, {cpu_ratio:.3f}x CPU  [goal <= 0.3x]  max err {err_sparse:.1e}")
    res["load_average_start"], res["load_average_end"] = la0, print_load("end")
    return record("bench_morph", **res)


if __name__ == "__main__":
    main()
