"""The oracle's plan with each routing solver: planned makespan, planned time to 95 %, voxels seen, stops.

Run: .venv/bin/python docs/results/oracle/oracle_solvers.py WORLD ROBOTS SOLVER  (ortools, search or both)
(FINDINGS.md, session 24: thesis-single 1, office 1, cluttered-hall 1, thesis-multi 2 and 3, office 3.)
"""

import sys
import time
from dataclasses import replace

from services.worlds import load_world
from shared.strategies.oracle import PLANNED_SHARE, OraclePlanner, OracleSettings
from sim.world_knowledge import TrueWorldKnowledge


def main(world: str, robots: int, solver: str) -> None:
    """Plan once and print the plan's figures."""
    k = TrueWorldKnowledge(load_world(world), robots=robots)
    t0 = time.perf_counter()
    planner = OraclePlanner(k, k.fleet_starts(), replace(OracleSettings(), solver=solver))
    t1 = time.perf_counter()
    plan = planner.plan()
    t2 = time.perf_counter()
    print(f"{world} {robots}r {solver}: makespan {plan.makespan_s:.2f} s "
          f"t95 {planner.time_to(plan.routes, PLANNED_SHARE):.2f} s seen {plan.seen_voxels} "
          f"stops {sum(len(r) for r in plan.routes)} setup {t1 - t0:.1f} s plan {t2 - t1:.1f} s")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), sys.argv[3])
