"""URDF/SRDF files of robokit's own course robots, shipped as package data (see robokit.load)."""
