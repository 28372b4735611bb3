"""The benchmark harness (``vistamp-bench``): the paper's experiments (Table II, Table III, Fig. 6) and kernels.

* ``problems``: trials drawn once from a seed and saved to JSON (targets, groups, starts); ``clearance``: exact
  point-to-obstacle distances that size the simulated targets;
* ``worker``: one process per (planner, scene) holding one ``PlanningSession`` for its whole trial sequence (the
  OMPL peers ``ompl_rrtconnect``, ``ompl_ours``, ``ompl_shell`` are planners of the registry like ours:
  ``planning/baselines/ompl_rrtconnect.py``; ``name~R`` sets a peer's range);
* ``runner``: problem sets, processes, trials.jsonl, resume; ``stats`` / ``report``: summary.md and the plots;
  ``kernels``: micro-benchmarks of the robot, collision and visibility layers; ``machine``: what ran it;
* ``cli``: the ``vistamp-bench`` console script.
"""
