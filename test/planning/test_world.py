"""World: sampling, the beam and the mount from one FK pass, the apex-reach estimate, retraction."""

from __future__ import annotations

import numpy as np

from vistamp_ros.planning.world import World, WorldOptions
from vistamp_ros.robot.kinematics import frame_poses_batch


def test_apex_and_mount_equal_the_beam_and_the_mount(mobile_world):
    rng = np.random.default_rng(9)
    for q in mobile_world.sample(rng, 50):
        apex, mount = mobile_world.apex_and_mount(q)
        np.testing.assert_allclose(apex, mobile_world.beam(q).apex, atol=1e-12)
        want = frame_poses_batch(mobile_world.robot, q[None], [mobile_world.robot.armbase_frame])[0, 0, :3, 3]
        np.testing.assert_allclose(mount, want, atol=1e-12)


def test_samples_stay_in_the_box_and_a_share_keeps_the_arm(mobile_world, cell_world):
    rng = np.random.default_rng(3)
    arm = np.array(mobile_world.robot.stow_arm, dtype=float)
    q = mobile_world.sample(rng, 4000, arm, 0.5)
    assert np.all((q >= mobile_world.sample_lower) & (q <= mobile_world.sample_upper))
    assert np.all(q[:, :2] >= mobile_world.scene.workspace_lo[:2]) and np.all(q[:, :2] <= mobile_world.scene.workspace_hi[:2])
    at_arm = np.all(q[:, 3:] == arm, axis=1)
    assert 0.45 < at_arm.mean() < 0.55
    assert not np.any(np.all(mobile_world.sample(rng, 500)[:, 3:] == arm, axis=1))  # no share: uniform
    assert not np.any(np.all(cell_world.sample(rng, 500, np.zeros(6), 1.0) == 0.0, axis=1))  # a cell_world arm never slices
    # same generator state, same samples
    np.testing.assert_array_equal(mobile_world.sample(np.random.default_rng(5), 8, arm, 0.5),
                                  mobile_world.sample(np.random.default_rng(5), 8, arm, 0.5))


def test_reach_holds_the_apex_of_every_state(cell_world, mobile_world):
    rng = np.random.default_rng(4)
    for world in (cell_world, mobile_world):
        q = world.sample(rng, 3000)
        if world.robot.n_base:
            q[:, :3] = 0.0
        apexes, _ = world.beams(q)
        assert world.reach.contains(apexes).mean() > 0.999  # the estimate is from 20k other states + 2 cm
    far = cell_world.reach.anchor + np.array([cell_world.reach.radial_max + 0.1, 0.0, 0.5 * (cell_world.reach.z_min +
                                                                                   cell_world.reach.z_max)])
    assert not cell_world.reach.contains(far[None])[0]
    # the estimate is a function of its options (seeded), not of any hidden state
    other = World(cell_world.robot, cell_world.scene, options=WorldOptions(reach_seed=8), fast=cell_world.fast, exact=cell_world.exact,
                  occluder=cell_world.occluder)
    again = World(cell_world.robot, cell_world.scene, fast=cell_world.fast, exact=cell_world.exact, occluder=cell_world.occluder)
    assert again.reach.z_max == cell_world.reach.z_max and other.reach.z_max != cell_world.reach.z_max


def test_retracted_keeps_the_base_and_stows_the_arm(mobile_world, cell_world):
    q = mobile_world.sample(np.random.default_rng(6), 1)[0]
    r = mobile_world.retracted(q)
    np.testing.assert_array_equal(r[:3], q[:3])
    np.testing.assert_array_equal(r[3:], mobile_world.robot.stow_arm)
    assert cell_world.retracted(np.zeros(6)) is None or cell_world.robot.stow_arm is not None
