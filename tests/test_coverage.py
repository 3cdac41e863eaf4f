"""The surface-coverage measure."""

import numpy as np
import pytest
import trimesh

from drake_tactile.coverage import surface_coverage


def cube() -> trimesh.Trimesh:
    mesh = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    mesh.apply_translation((0, 0, 0.05))  # frame O: base on z = 0
    return mesh


def test_a_cloud_on_half_a_box_covers_half_its_surface():
    mesh = cube()
    cloud, _ = trimesh.sample.sample_surface(mesh, 60_000, seed=1)
    # The x < 0 half of the surface, less a 5 mm band at the cut: the band is covered
    # from across it, so the covered share is the half's area fraction, 0.5.
    half = cloud[cloud[:, 0] < -0.005]
    p_WO = np.array([0.45, 0.0, 0.0])
    assert surface_coverage(mesh, half + p_WO, p_WO) == pytest.approx(0.5, abs=0.02)
    assert surface_coverage(mesh, (half + p_WO).T, p_WO) == pytest.approx(0.5, abs=0.02)  # Drake's 3 x N
    assert surface_coverage(mesh, half, None) == surface_coverage(mesh, half + p_WO, p_WO)


def test_no_points_none_far_points_all_points():
    mesh = cube()
    assert surface_coverage(mesh, np.zeros((0, 3))) == 0.0
    assert surface_coverage(mesh, [[1.0, 1.0, 1.0]]) == 0.0
    dense, _ = trimesh.sample.sample_surface(mesh, 60_000, seed=2)
    assert surface_coverage(mesh, dense) > 0.99
    with pytest.raises(ValueError, match="radius -1"):
        surface_coverage(mesh, dense, radius=-1)
