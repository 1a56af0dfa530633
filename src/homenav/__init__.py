"""homenav: navigation for home service robots on indoor occupancy grids.

Three layers (see docs/architecture.md):

* :mod:`homenav.search` -- global grid search (Dijkstra, A*, JPS, adaptive-Octile JPS);
* :mod:`homenav.coordination` -- which jump point the local planner tracks;
* :mod:`homenav.local` -- the Dynamic Window Approach and its weight policies;

plus :mod:`homenav.maps` (grids and file formats), :mod:`homenav.sim` (episodes with moving
obstacles), :mod:`homenav.experiments` (the paper's tables), :mod:`homenav.plotting` and
:mod:`homenav.cli`.
"""

from homenav.errors import HomenavError

__version__ = "0.1.0"
__all__ = ["HomenavError", "__version__"]
