"""swarmplan: time-optimal, collision-free trajectories for shape-aware robot fleets.

The packages are the stages of the method, in the order a scenario goes
through them; a stage imports only stages earlier in this list, never a later
one, and some fewer still (``tests/test_layout.py`` holds the code to it, in
its table ``BELOW``: ``search`` imports only ``util``; ``output`` only ``util``,
``geometry`` and ``scenario``; the validator in ``check`` no planning stage):

* ``util``: arrays, caches and atomic files that every stage uses;
* ``geometry``: shapes to polygons, placement at many poses, the static world,
  configuration-space contact;
* ``scenario``: format v1 (models, loading and its limits, map files, input
  checks) and the known motions it describes;
* ``roadmap``: PRM and lattice over the static world, query attachment, the
  roadmap cache;
* ``safety``: moving bodies projected onto a roadmap, as safe intervals of
  nodes and safe departures of edges (it knows no search);
* ``search``: SIPP over ``(node, safe interval)`` (it knows no geometry);
* ``fleet``: one robot's mission, and the fleet in priority order, each planned
  robot a moving body for the next;
* ``output``: plan.json and the pictures;
* ``check``: the independent validator (it knows no planner) and the
  regression over a scenario folder;
* ``study``: capacity studies, many drawn fleets planned and validated (as
  Dask jobs) to find how many robots fit on a floor.

``cli`` maps commands onto these and errors onto exit codes.
"""

__version__ = "0.1.0"
