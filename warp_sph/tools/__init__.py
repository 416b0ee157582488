"""Tools beside the solver: generators of die geometry (``python -m warp_sph.tools.hub_dies``)."""
