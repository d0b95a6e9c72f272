import numpy as np

from marskit.plots import Curve, align, plot_curves


def test_align_keeps_evaluations_that_every_seed_has_and_interpolates_the_offsets() -> None:
    # evaluations land on the first decision boundary past each multiple of 100: a few steps apart
    first = (np.array([103.0, 201.0, 305.0]), np.array([1.0, 2.0, 3.0]))
    second = (np.array([100.0, 207.0]), np.array([10.0, 30.0]))
    grid, values = align([first, second])
    assert grid.tolist() == [103.0, 201.0]  # the second seed has two evaluations, so two points
    assert values[0].tolist() == [1.0, 2.0]
    expected = [10.0 + 20.0 * 3 / 107, 10.0 + 20.0 * 101 / 107]
    np.testing.assert_allclose(values[1], expected)


def test_plot_curves_writes_a_png(tmp_path) -> None:
    curve = Curve("MARS-TD3", np.array([1.0, 2.0]), np.array([0.0, 1.0]), np.array([0.1, 0.2]), 2)
    out = plot_curves([curve], "Hopper-v5 · constant:8", tmp_path / "curves.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
