"""``burgard``: the ``oens`` robot behaviour with Burgard et al.'s (2005) coordinated assignment on the
server (shared.coordination.burgard_coordinator) instead of the Voronoi one."""

from __future__ import annotations

from shared.strategies.base import register
from shared.strategies.oens import Oens


@register
class Burgard(Oens):
    """Oens robots; server goals by utility minus travel cost with the visibility discount."""

    name = "burgard"
    coordinator = "burgard"
