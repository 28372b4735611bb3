"""The paper's algorithms: the VI-tree (Alg. 1-3), VisIK (Sec. IV-A-2), FOV-PRM (Alg. 4) and FOV-RRT (Alg. 5)."""
