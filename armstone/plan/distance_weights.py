"""The authors' weights of the TCPP distance (:mod:`armstone.plan.distance`), apart from it so the
planner's settings, whose defaults they are, load without numpy."""

from __future__ import annotations

import math

#: The authors' weights on (x, y, cos theta, sin theta, s), applied to squared differences
#: (TCPPBasic +RRT/Node.m: ``weights = [1 1 0.3 0.3 0.1]``, ``sqrt(sum((m.^2) .* weights))``).
AUTHORS_NODE_WEIGHTS = (1.0, 1.0, 0.3, 0.3, 0.1)
#: The weights of tcpp_distance's norm that give the authors' distance: their square roots.
AUTHORS_WEIGHTS = tuple(float(math.sqrt(w)) for w in AUTHORS_NODE_WEIGHTS)
