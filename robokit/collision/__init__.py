"""Chapter 7 — collision detection (being assembled)."""
