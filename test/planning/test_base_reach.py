"""Where the mobile base can drive (base_reach.py): the corridor and the door room from the corridor start, never
the windows room, which has no door (not even just behind its wall, where a cell-sized dilation could leak)."""

from __future__ import annotations

import time

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.base_reach import DrivableBases
from vistamp_ros.planning.query import Query

CORRIDOR = np.array([3.6, 0.0, np.pi, 0.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0])


def test_the_base_drives_the_corridor_and_through_the_door_but_not_into_the_windowless_room(mobile_world):
    query = Query.make(mobile_world, CORRIDOR, Sphere(np.array([1.2, 0.0, 1.2]), 0.08), 0.75,
                       np.random.default_rng(0), time.perf_counter() + 30)
    reach = DrivableBases(query)
    bases = np.array([[3.6, 0.0], [3.5, 3.5], [-3.5, -3.5],  # corridor
                      [-1.125, -1.0], [-1.125, 1.5],  # the door room's passage, behind its door
                      [1.2, 0.0], [1.0, -1.0], [2.05, 0.0]])  # the windows room: no door
    np.testing.assert_array_equal(reach(bases), [True, True, True, True, True, False, False, False])
