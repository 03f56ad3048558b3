"""Fused numba kernel for grounding one relation over many pose pairs (the `ground` hot path).

`symbols.relation_symbols` hands batches of at least `MIN_BATCH` pairs here; smaller ones (a
scene, the planner's path) stay in numpy, so numba (~0.4 s to import) is never imported for them.
The kernel repeats the numpy API operation by operation — `geometry.pose.Pose.relative_to` (so3.rotate
by the conjugate, so3.multiply; `symbols.relative_pose` calls it), `position_symbol`, and the
orientation maps and exact binning of `_orientation_kernel` — so each pair gets the same symbols
as from numpy (tests/test_symbols.py checks it pair by pair). Change one, change the other.
"""

from __future__ import annotations

from functools import lru_cache

import numba as nb
import numpy as np

from symbolctl.symbols._orientation_kernel import KIND_OF_PARTITION, bin_index, binning, symbol_index

MIN_BATCH = 4096


@nb.njit(parallel=True, cache=True)
def _relation(p_ref, q_ref, p_t, q_t, threshold, pn, pedges, plut, pnext, plo, pinv,
              kind, on, oedges, olut, onext, olo, oinv, with_orientation, pos_out, ori_out):
    for i in nb.prange(p_ref.shape[0]):
        # conj(q_ref) = (u, w) with u = -xyz: rotate d = p_t - p_ref by it (so3.rotate).
        ux, uy, uz, w = -q_ref[i, 0], -q_ref[i, 1], -q_ref[i, 2], q_ref[i, 3]
        dx, dy, dz = p_t[i, 0] - p_ref[i, 0], p_t[i, 1] - p_ref[i, 1], p_t[i, 2] - p_ref[i, 2]
        tx = 2.0 * (uy * dz - uz * dy)
        ty = 2.0 * (uz * dx - ux * dz)
        tz = 2.0 * (ux * dy - uy * dx)
        px = dx + w * tx + (uy * tz - uz * ty)
        py = dy + w * ty + (uz * tx - ux * tz)
        pz = dz + w * tz + (ux * ty - uy * tx)
        if max(abs(px), abs(py), abs(pz)) > threshold:
            pos_out[i] = -1
            ori_out[i] = -1
            continue
        ix = bin_index(px, pedges, plut, pnext, plo, pinv)
        iy = bin_index(py, pedges, plut, pnext, plo, pinv)
        iz = bin_index(pz, pedges, plut, pnext, plo, pinv)
        pos_out[i] = (ix * pn + iy) * pn + iz
        if not with_orientation:
            ori_out[i] = 0
            continue
        # conj(q_ref) ⊗ q_t (so3.multiply with a = conj(q_ref)).
        bx, by, bz, bw = q_t[i, 0], q_t[i, 1], q_t[i, 2], q_t[i, 3]
        x = w * bx + ux * bw + uy * bz - uz * by
        y = w * by - ux * bz + uy * bw + uz * bx
        z = w * bz + ux * by - uy * bx + uz * bw
        qw = w * bw - ux * bx - uy * by - uz * bz
        ori_out[i] = symbol_index(kind, x, y, z, qw, oedges, olut, onext, olo, oinv, on)


def relation_symbols(p_ref: np.ndarray, q_ref: np.ndarray, p_t: np.ndarray, q_t: np.ndarray, threshold: float,
                     position_boundaries: np.ndarray, partition: str,
                     orientation_boundaries: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(position, orientation) symbols of N pairs; −1 where the position symbol is inactive."""
    n = p_ref.shape[0]
    pos = np.empty(n, dtype=np.int64)
    ori = np.empty(n, dtype=np.int64)
    pb = _binning(tuple(position_boundaries))
    ob = _binning(tuple(orientation_boundaries))
    args = [np.ascontiguousarray(a, dtype=np.float64) for a in (p_ref, q_ref, p_t, q_t)]
    with_orientation = len(orientation_boundaries) > 2
    _relation(*args, float(threshold), len(position_boundaries) - 1, *pb.args(), KIND_OF_PARTITION[partition],
              len(orientation_boundaries) - 1, *ob.args(), with_orientation, pos, ori)
    return pos, ori


@lru_cache(maxsize=64)
def _binning(bounds: tuple[float, ...]):
    return binning(np.asarray(bounds))
