"""Pictures of the film."""

import math

import numpy as np

from sqfilm.analysis.plotting import plot_film, superquadric_outline


def test_plot_film_writes_a_non_blank_png(tmp_path):
    import matplotlib.image

    t = np.linspace(0, 2 * math.pi, 13)[:-1]
    rim = np.stack([4 * np.cos(t), 4 * np.sin(t), 5 + 0.3 * np.sin(2 * t)], axis=1)
    vertices = np.vstack([[0.0, 0.0, 4.5], rim])
    faces = np.array([(0, 1 + j, 1 + (j + 1) % 12) for j in range(12)])
    outline = superquadric_outline(10, 1.0, (0.0, 0.0, 5.0), np.eye(3))
    path = plot_film(vertices, faces, tmp_path / "film.png", title="test", object_outline=outline)
    assert path == tmp_path / "film.png"
    image = matplotlib.image.imread(str(path))
    assert image.ndim == 3 and image.shape[0] >= 300 and image.shape[1] >= 300 and image.shape[2] in (3, 4)
    assert float(image[..., :3].std()) > 0.0


def test_superquadric_outline_lies_on_the_surface():
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    centre = np.array([0.5, -0.5, 6.0])
    for curve in superquadric_outline(6, 1.5, centre, R):
        body = (curve - centre) @ R
        np.testing.assert_allclose(np.sum(np.abs(body) ** 6, axis=1), 1.5**6, rtol=1e-12)


def test_trajectory_figure_runs_with_the_fall_and_states_units():
    """The object falls, so z0 decreases to the right on every panel (the four panels share x:
    one inversion must leave all of them inverted), and every axis names its quantity and unit."""
    from sqfilm.analysis.plotting import trajectory_figure

    n = 20
    z = np.linspace(6.2, 3.0, n)
    traj = {"centre": np.stack([0.1 * np.ones(n), np.zeros(n), z], axis=1), "Fn": np.random.default_rng(0).normal(size=(n, 3)),
            "Fp": np.zeros((n, 3)), "area": np.linspace(50.0, 48.0, n), "alpha": np.tile([np.pi / 2, np.pi / 2, 0.0], (n, 1))}
    fig = trajectory_figure(traj, events=[("attach", 5.9), ("detach", 3.3)])
    axes = fig.axes
    assert len(axes) == 4
    for ax in axes:
        lo, hi = ax.get_xlim()
        assert ax.xaxis_inverted() and lo > hi
    labels = [ax.get_ylabel() for ax in axes] + [ax.get_xlabel() for ax in axes[2:]]
    assert all(label for label in labels)
    units = [label for label in labels if "[" in label]
    assert len(units) == len(labels) - 1  # all but the angle ratio alpha_k / pi carry a unit
