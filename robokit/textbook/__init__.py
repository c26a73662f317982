"""The textbook layer: the course notes' formulas in plain numpy, one module per chapter.

Each function cites the section and equation it implements and has the same name and signature as its
fast-path twin (``robokit.spatial.exp3`` ↔ ``robokit.textbook.spatial.exp3``), so tests and benchmarks can take
either. Where the notes print a wrong formula, this layer keeps the corrected one; the printed one lives in
``robokit.errata`` with its measured error.
"""
