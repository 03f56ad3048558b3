"""Table 2 protocol: kernel = numpy API, Haar sampling, determinism, the partitions' ordering."""

import dataclasses
import subprocess
import sys

import numba
import numpy as np
import pytest
from scipy import stats

from symbolctl.geometry import so3
from symbolctl.symbols import cubochoric
from symbolctl.symbols import uniformity_kernel as kernel
from symbolctl.symbols.partitions import PARTITIONS
from symbolctl.symbols.relations import orientation_symbol
from symbolctl.tuning import uniformity as U

KEY = kernel.seed_key(0)


def _special_rotations() -> np.ndarray:
    """Rotations on or next to boundaries: identity, quarter and half turns, w = 0 tie-breaks."""
    axes = np.concatenate([np.eye(3), -np.eye(3), [[1.0, 1.0, 0.0], [1.0, -1.0, 1.0]]])
    angles = np.array([np.pi / 2, np.pi, np.pi - 1e-12, 1e-12, 2 * np.pi / 3])
    q = so3.from_axis_angle(np.repeat(axes, len(angles), axis=0), np.tile(angles, len(axes)))
    w0 = np.array([[0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [-0.6, 0.8, 0.0, 0.0], [0.0, 0.0, 0.0, -1.0]])
    return np.concatenate([q, w0, -q, [[0.0, 0.0, 0.0, 1.0]]])


@pytest.mark.parametrize("bins", [1, 5, 20, 100])
@pytest.mark.parametrize("partition", list(kernel.KIND_OF_PARTITION))
def test_kernel_bins_exactly_like_orientation_symbol(partition, bins):
    q = np.concatenate([kernel.haar_quaternions(KEY, 0, 100_000),
                        so3.haar_random(np.random.default_rng(bins), 20_000), _special_rotations()])
    b = kernel.binning(PARTITIONS[partition].boundaries(bins))
    got = kernel.symbols_of(q, kernel.KIND_OF_PARTITION[partition], *b.args())
    np.testing.assert_array_equal(got, orientation_symbol(q, bins, partition))


def test_kernel_binning_takes_the_upper_bin_on_exact_ties():
    # Coordinates exactly on boundaries: the stretched map of an axis rotation with θ on a
    # boundary (c = (θ, 0, 0)); 0 is a boundary for even bins.
    bins = 6
    bounds = PARTITIONS["stretched-uniform"].boundaries(bins)
    q = so3.from_axis_angle(np.tile([1.0, 0.0, 0.0], (bins - 1, 1)), bounds[1:-1].copy())
    b = kernel.binning(bounds)
    got = kernel.symbols_of(q, kernel.KIND_OF_PARTITION["stretched-uniform"], *b.args())
    np.testing.assert_array_equal(got, orientation_symbol(q, bins, "stretched-uniform"))


def test_kernel_samples_are_haar():
    # Equal-volume cube, 8³ cells: χ²(511) under Haar, beyond the 1e-4 quantile otherwise.
    n, cells = 200_000, 8
    c = cubochoric.to_cube(kernel.haar_quaternions(KEY, 0, n))
    h = cubochoric.HALF_EDGE
    counts, _ = np.histogramdd(c, bins=cells, range=[(-h, h)] * 3)
    expected = n / cells**3
    assert float(((counts - expected) ** 2 / expected).sum()) < stats.chi2.ppf(1 - 1e-4, cells**3 - 1)
    q = kernel.haar_quaternions(KEY, 0, n)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-15)
    # Each component of a uniform point on S³ has E[q²] = 1/4 (sd of the mean ≈ 0.2/√n).
    np.testing.assert_allclose((q * q).mean(axis=0), 0.25, atol=5 * 0.2 / np.sqrt(n))


@pytest.mark.parametrize("partition", ["stretched-adjusted", "cubochoric", "sphere-grid"])
def test_fused_counts_equal_the_numpy_pipeline(partition):
    n, bins = 300_000, 20
    counts = U.activation_counts(partition, bins, n, seed=0)
    q = kernel.haar_quaternions(KEY, 0, n)
    np.testing.assert_array_equal(counts, np.bincount(orientation_symbol(q, bins, partition), minlength=bins**3))


def test_counts_do_not_depend_on_chunk_size_or_threads():
    n, bins = 500_000, 10
    ref = U.activation_counts("stretched-adjusted", bins, n, seed=3)
    assert ref.sum() == n
    np.testing.assert_array_equal(U.activation_counts("stretched-adjusted", bins, n, seed=3, chunk=12_345), ref)
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        np.testing.assert_array_equal(U.activation_counts("stretched-adjusted", bins, n, seed=3, chunk=99_999), ref)
    finally:
        numba.set_num_threads(threads)
    assert not np.array_equal(U.activation_counts("stretched-adjusted", bins, n, seed=4), ref)


def test_table2_ordering_and_poisson_floor_at_small_size():
    # 10^6 rotations, 20³ symbols (mean 125). The std of a std over 8000 symbols is about
    # floor/√(2·8000) ≈ 0.09, so 0.5 is > 5 sd for cubochoric's distance to the floor.
    names = ["sphere-grid", "stretched-uniform", "stretched-adjusted", "haar-percentile", "cubochoric"]
    done = []
    res = U.evaluate_uniformity(names, bins=20, samples=10**6, seed=1, progress=done.append)
    assert sum(done) == 5 * 10**6
    by = {r.partition: r for r in res}
    stds = [by[n].std for n in names]
    assert stds == sorted(stds, reverse=True) and len(set(stds)) == 5
    cubo = by["cubochoric"]
    assert cubo.std == pytest.approx(cubo.poisson_floor, abs=0.5)
    assert cubo.poisson_floor == pytest.approx(np.sqrt(125), rel=1e-3)
    assert by["haar-percentile"].std > cubo.poisson_floor + 3  # the stretch's residual distortion
    for r in res:
        assert r.counts.sum() == 10**6 and len(r.counts) == 8000
        assert r.mean == 125.0 and r.min == r.counts.min() and r.max == r.counts.max()
        assert r.std == pytest.approx(float(np.std(r.counts)))
        assert r.empty == int((r.counts == 0).sum())
        assert r.paper == PARTITIONS[r.partition].paper_std
        assert r.seconds > 0
    # Only the sphere grid has cells outside the ball of radius π: its corners never fire.
    assert by["sphere-grid"].empty > 0 and by["cubochoric"].empty == 0
    assert by["stretched-adjusted"].paper == 24.63 and by["cubochoric"].paper is None


def test_same_seed_same_rotations_for_every_partition():
    a = U.evaluate_uniformity(["stretched-uniform", "cubochoric"], bins=8, samples=50_000, seed=9)
    b = U.evaluate_uniformity(["cubochoric"], bins=8, samples=50_000, seed=9)
    np.testing.assert_array_equal(a[1].counts, b[0].counts)
    assert a[1].to_dict().keys() >= {"partition", "std", "min", "max", "empty", "paper", "seconds"}
    c = U.evaluate_uniformity(["cubochoric"], bins=8, samples=50_000, seed=9, keep_counts=False)
    assert c[0].counts is None and c[0] == dataclasses.replace(b[0], seconds=c[0].seconds)


def test_bad_arguments_are_rejected():
    with pytest.raises(ValueError, match="unknown orientation partition"):
        U.evaluate_uniformity(["nope"], bins=5, samples=10)
    with pytest.raises(ValueError, match="bins"):
        U.evaluate_uniformity(["cubochoric"], bins=0, samples=10)
    with pytest.raises(ValueError, match="samples"):
        U.evaluate_uniformity(["cubochoric"], bins=5, samples=0)
    with pytest.raises(ValueError, match="GiB"):
        U.activation_counts("cubochoric", bins=1000, samples=10)


def test_plot_writes_a_png_atomically(tmp_path):
    res = U.evaluate_uniformity(["sphere-grid", "cubochoric"], bins=10, samples=100_000)
    out = tmp_path / "u.png"
    U.plot_uniformity(res, out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["u.png"]
    with pytest.raises(ValueError, match="no counts"):
        U.plot_uniformity([dataclasses.replace(res[0], counts=None)], out)


def test_numba_stays_off_the_planner_path():
    code = ("import sys, symbolctl.symbols.relations, symbolctl.tuning.uniformity, symbolctl.symbols.cubochoric, "
            "symbolctl.symbols.haar; assert 'numba' not in sys.modules, 'numba imported'")
    subprocess.run([sys.executable, "-c", code], check=True)
