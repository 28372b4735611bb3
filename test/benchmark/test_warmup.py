"""The install-time warm-up plans a real trial per (robot, scene, planner) and reports each status."""

from vistamp_ros.benchmark.warmup import warm_up


def test_warm_up_plans_and_reports_each_planner():
    lines = []
    out = warm_up(plans=(("ur5_fixed", "ur5_cell", ("fov_rrt",)),), time_limit=30.0, log=lines.append)
    assert out == {"ur5_fixed/ur5_cell/fov_rrt": "SUCCESS"}
    assert len(lines) == 1 and "ur5_fixed in ur5_cell: fov_rrt SUCCESS" in lines[0]
