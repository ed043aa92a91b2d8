"""The study's basic configuration: every default of a run, defined once.

The model, the run configuration and the command line all take their defaults
from here (this module imports nothing heavy, so ``--help`` can show them).
The arena file gives the box count (10 in the study's arenas) and the
controller gives the cluster size and the join rule.
"""

from __future__ import annotations

#: Built-in arena of a run: the study's basic arena, four landmarks by one wall.
ARENA = "side"
#: Swarm size.
ROBOTS = 30
#: Expected cluster size N.
CLUSTER_SIZE = 3
#: Ticks of 0.1 s in a run (T).
TICKS = 3000
#: Join rules: "always" is the study's controller code, "formula" the paper's P2.
JOIN_RULES = ("always", "formula")
#: The study's join rule.
JOIN = "always"
