"""Tasks: what to navigate -- maps named by one grammar, start/goal pairs, generated homes, movers
laid across a route, time limits -- and the scenario each benchmark episode is.

* :mod:`~homenav.tasks.maps` -- the map-spec grammar of every command (``home``, ``paper``,
  ``layouts:N``, ``ros``, ``houseexpo``, files, ...), :func:`~homenav.tasks.maps.load_grid`;
* :mod:`~homenav.tasks.pairs` -- seeded start/goal pairs, pairs files;
* :mod:`~homenav.tasks.layouts` -- seeded generated home layouts, their queries, movers' lanes;
* :mod:`~homenav.tasks.task` -- :class:`~homenav.tasks.task.Task`, suites of them, and the
  scenario of each (crossing movers, time limits).

The simulation (:mod:`homenav.sim`) runs scenarios; the experiments and the Gymnasium environment
build them here.
"""
