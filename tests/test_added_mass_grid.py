"""The panel method's grid path (each vertex and side evaluated once) against the ring-by-ring
Biot-Savart sum and an analytic ring, and the folded solve against the unfolded one."""

from __future__ import annotations

import math

import numpy as np
import pytest

from magfin.core.errors import MagfinError
from magfin.design.files import load_design, paper_design
from magfin.fluid.added_mass3d import (
    PanelLattice,
    added_mass_matrix,
    influence_matrix,
    rectangle_lattice,
    wall_image,
)


def _design_lattices() -> list[PanelLattice]:
    """The fine lattices fin_structure builds (16 panels across): the paper's fin with the
    report's 20 mm thrust section of its own chord, PET's fin with a narrower 6 mm chord
    section (a non-conforming join), and a lone off-centre patch."""
    out = []
    for design, sec_len, chord in ((paper_design(), 0.02, None),
                                   (load_design("examples/pet_fin.toml"), 0.015, 0.006)):
        ln, wd = design.fin.length, design.fin.width
        assert ln is not None and wd is not None
        c = wd if chord is None else chord
        out.append(rectangle_lattice([(0.0, ln, wd), (ln, ln + sec_len, c)],
                                     along=round(16 * (ln + sec_len) / c), across=16))
    out.append(rectangle_lattice([(0.002, 0.05, 0.02)], along=7, across=4))
    return out


@pytest.mark.parametrize("index", [0, 1, 2])
def test_grid_path_is_the_ring_sum(index: int) -> None:
    # the grid path regroups the same expression (Katz & Plotkin eq. 10.115 on axis-parallel
    # sides), so it agrees with the ring-by-ring sum to rounding: some tens of terms of O(1/d)
    # each, 1e-12 of the largest entry (measured 5e-15); at the panel centres, at points off the
    # plate and at the vertices themselves (0 where the ring sum's limit is 0)
    lat = _design_lattices()[index]
    rng = np.random.default_rng(index)
    span = np.ptp(lat.corners.reshape(-1, 2), axis=0)
    # every 4th centre: the PET lattice has ~3,000 panels, and the ring sum costs panels x points
    pts = np.concatenate([lat.centres[::4], rng.uniform(-span, 2 * span, (40, 2)),
                          lat.corners.reshape(-1, 2)[::7]])
    for lt in (lat, wall_image(lat, -1e-3)):
        assert lt.grids is not None
        with np.errstate(divide="ignore", invalid="ignore"):  # the ring sum on its vertices
            ref = influence_matrix(PanelLattice(lt.corners), pts)
        got = influence_matrix(lt, pts)
        assert np.all(np.isfinite(got))
        assert np.max(np.abs(got - ref)) <= 1e-12 * np.max(np.abs(ref))


@pytest.mark.parametrize(("a", "b"), [(0.01, 0.01), (0.03, 0.01)])
def test_one_ring_at_its_centre(a: float, b: float) -> None:
    # a unit ring a x b at its centre: each straight side of length L at distance d induces
    # (1/(4 pi d)) 2 (L/2)/sqrt((L/2)^2 + d^2) (Biot-Savart for a segment, Katz & Plotkin
    # eq. 2.69); the square's sum is 2 sqrt(2)/(pi a). Rounding only: 1e-12
    def side(length: float, d: float) -> float:
        return 2 * (length / 2) / math.hypot(length / 2, d) / (4 * math.pi * d)

    exact = 2 * side(a, b / 2) + 2 * side(b, a / 2)
    if a == b:
        assert exact == pytest.approx(2 * math.sqrt(2) / (math.pi * a), rel=1e-14)
    corners = np.array([[[0.0, -b / 2], [a, -b / 2], [a, b / 2], [0.0, b / 2]]])
    ring = PanelLattice(corners, ((np.array([0.0, a]), np.array([-b / 2, b / 2]), 1),))
    for lat in (ring, PanelLattice(corners)):
        assert float(influence_matrix(lat, [[a / 2, 0.0]])[0, 0]) == pytest.approx(exact,
                                                                                   rel=1e-12)


def test_grids_must_rebuild_the_corners() -> None:
    lat = rectangle_lattice([(0.0, 0.03, 0.01)], along=6, across=2)
    assert lat.grids is not None
    xe, ye, _ = lat.grids[0]
    with pytest.raises(MagfinError, match="grids"):
        PanelLattice(lat.corners, ((xe, ye, -1),))
    with pytest.raises(MagfinError, match="grids"):
        PanelLattice(lat.corners, ((xe * 1.01, ye, 1),))


def test_folded_solve_is_the_full_one() -> None:
    # a symmetric shape alone takes the folded (half-plate) solve; with an antisymmetric one
    # beside it the full lattice is solved: the same added mass to the solve's rounding
    # (1e-10), and no coupling between the two by symmetry (potential flow, the plate even
    # about y = 0)
    lat = _design_lattices()[1]
    x, y = lat.centres[:, 0], lat.centres[:, 1]
    sym = x * (0.04 - x)
    both = added_mass_matrix(lat, np.stack([sym, y], axis=1), 998.0)
    alone = float(added_mass_matrix(lat, sym, 998.0))
    assert alone == pytest.approx(both[0, 0], rel=1e-10)
    assert abs(both[0, 1]) < 1e-10 * both[0, 0]
