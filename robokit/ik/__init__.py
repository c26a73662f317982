"""Chapter 4 — inverse kinematics (§4): import from the submodules (``robokit.ik.solver``) for now."""
