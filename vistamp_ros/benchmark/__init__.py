"""The benchmark harness (``vistamp-bench``): the paper's experiments (Table II, Table III, Fig. 6) and kernels.

* ``problems``: trials drawn once from a seed and saved to JSON (targets, groups, starts); ``clearance``: exact
  point-to-obstacle distances that size the simulated targets;
* ``worker``: one process per (planner, scene) holding one ``PlanningSession`` for its whole trial sequence;
  ``ompl_baseline`` (planner ``ompl_rrtconnect``): IK goal sampling + OMPL RRTConnect on the same checkers;
  ``ompl_samplers`` (``ompl_ours``, ``ompl_shell``): the same search with our goal samplers (FOV-PRM's VI-tree ones, or
  FOV-RRT-Connect's shell ones) drawn while the trees grow;
* ``runner``: problem sets, processes, trials.jsonl, resume; ``stats`` / ``report``: summary.md and the plots;
  ``kernels``: micro-benchmarks of the robot, collision and visibility layers; ``machine``: what ran it;
* ``cli``: the ``vistamp-bench`` console script.
"""
