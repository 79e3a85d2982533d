"""The paper's published numbers (Barua, Tables 1 and 2 and its two cases), to set beside ours."""

from __future__ import annotations

#: rate -> (average speedup, % cases with a longer path, % cases where A* fails)
TABLE1 = {
    0.2: (1.85, 0, 0), 0.25: (1.97, 0, 0), 0.33: (2.04, 0, 0), 0.5: (2.404, 5, 0),
    0.6: (2.748, 5, 0), 0.75: (2.942, 10, 0), 0.8: (3.155, 15, 0), 0.83: (3.1, 10, 5),
    0.85: (3.36, 20, 15), 0.88: (3.4, 20, 5),
}
#: rate -> % collision cases (warehouse scenario)
TABLE2 = {0.6: 5, 0.75: 20, 0.8: 20}
#: the two cases at rate 0.75: collision time, and what happened to the path lengths
WAREHOUSE_CASE: dict[str, str | int] = {
    "t": 17, "note": "robot1's path 2 hops longer, robot2's the same length on another route"}
ROOM_CASE: dict[str, str | int] = {"t": 13, "note": "a head-on collision beside the table"}
