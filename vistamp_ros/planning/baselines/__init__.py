"""The paper's baselines (Sec. V-A): PRM, RRT and VIR."""
