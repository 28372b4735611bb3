"""Generator blocks: walls with holes and open boxes expand into disjoint boxes filling exactly the solid."""

import itertools

import numpy as np
import pytest

from vistamp_ros.scene.macros import expand_open_box, expand_wall


def volume(boxes):
    return sum(float(np.prod(hi - lo)) for lo, hi in boxes)


def assert_disjoint(boxes):
    for (alo, ahi), (blo, bhi) in itertools.combinations(boxes, 2):
        assert not np.all(np.minimum(ahi, bhi) > np.maximum(alo, blo) + 1e-12), "boxes overlap"


def test_windowed_wall_is_sill_pillars_lintel():
    lo, hi = np.array([0.1, 2.15, 0.0]), np.array([2.15, 2.25, 2.5])
    holes = [((0.2, 0.7), (0.75, 1.65)), ((0.875, 1.375), (0.75, 1.65)), ((1.55, 2.05), (0.75, 1.65))]
    boxes = expand_wall(lo, hi, holes)
    assert len(boxes) == 6
    assert_disjoint(boxes)
    assert volume(boxes) == pytest.approx(2.05 * 0.1 * 2.5 - 3 * 0.5 * 0.1 * 0.9)
    np.testing.assert_allclose(boxes[0], [[0.1, 2.15, 0], [2.15, 2.25, 0.75]])  # sill
    np.testing.assert_allclose(boxes[-1], [[0.1, 2.15, 1.65], [2.15, 2.25, 2.5]])  # lintel


def test_door_along_y_axis_wall():
    lo, hi = np.array([2.15, -2.0, 0.0]), np.array([2.25, 2.0, 2.5])  # runs along y
    boxes = expand_wall(lo, hi, [((-0.5, 0.5), (0.0, 2.1))])
    assert len(boxes) == 3
    assert_disjoint(boxes)
    assert volume(boxes) == pytest.approx(4 * 0.1 * 2.5 - 1 * 0.1 * 2.1)
    for lo_b, hi_b in boxes:  # every piece keeps the full thickness
        assert (lo_b[0], hi_b[0]) == (2.15, 2.25)


def test_holes_at_different_heights():
    lo, hi = np.array([0, 0, 0.0]), np.array([4, 0.1, 3.0])
    holes = [((0.5, 1.0), (1.0, 2.0)), ((2.0, 3.0), (0.0, 2.5)), ((3.2, 3.8), (0.5, 1.5))]
    boxes = expand_wall(lo, hi, holes)
    assert_disjoint(boxes)
    assert volume(boxes) == pytest.approx(4 * 0.1 * 3 - 0.1 * (0.5 * 1 + 1 * 2.5 + 0.6 * 1))


def test_wall_rejects_bad_holes():
    lo, hi = np.array([0, 0, 0.0]), np.array([2, 0.1, 2.0])
    with pytest.raises(ValueError, match="not inside"):
        expand_wall(lo, hi, [((-0.1, 0.5), (0.5, 1.0))])
    with pytest.raises(ValueError, match="overlaps"):
        expand_wall(lo, hi, [((0.2, 0.8), (0.5, 1.0)), ((0.7, 1.0), (0.9, 1.5))])
    with pytest.raises(ValueError, match="increasing"):
        expand_wall(lo, hi, [((0.8, 0.2), (0.5, 1.0))])


def test_open_top_container():
    lo, hi = np.array([-0.51, -0.425, 0.0]), np.array([-0.11, 0.425, 1.0])
    plates = expand_open_box(lo, hi, 0.02, ["+z"])
    assert [f for f, _, _ in plates] == ["-z", "-x", "+x", "-y", "+y"]
    boxes = [(a, b) for _, a, b in plates]
    assert_disjoint(boxes)
    assert volume(boxes) == pytest.approx(0.4 * 0.85 * 1.0 - 0.36 * 0.81 * 0.98)
    for b in boxes:  # every plate is inside the outer box
        assert np.all(b[0] >= lo - 1e-12) and np.all(b[1] <= hi + 1e-12)


def test_open_front_bottomless_shelf_box():
    lo, hi = np.array([0.75, -0.5, 0.75]), np.array([1.15, 0.5, 1.65])
    plates = expand_open_box(lo, hi, 0.02, ["-x", "-z"])
    assert sorted(f for f, _, _ in plates) == ["+x", "+y", "+z", "-y"]
    boxes = [(a, b) for _, a, b in plates]
    assert_disjoint(boxes)
    assert volume(boxes) == pytest.approx(0.4 * 1.0 * 0.9 - 0.38 * 0.96 * 0.88)


def test_open_box_rejects():
    lo, hi = np.zeros(3), np.ones(3)
    with pytest.raises(ValueError, match="unknown face"):
        expand_open_box(lo, hi, 0.02, ["top"])
    with pytest.raises(ValueError, match="repeated"):
        expand_open_box(lo, hi, 0.02, ["+z", "+z"])
    with pytest.raises(ValueError, match="positive"):
        expand_open_box(lo, hi, 0.0, ["+z"])
    with pytest.raises(ValueError, match="too small"):
        expand_open_box(lo, hi, 0.5, ["+z"])
