"""Chapter 6 — motion planning (§6): the configuration space, samplers, nearest neighbours, planners."""
