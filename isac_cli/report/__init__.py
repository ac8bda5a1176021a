"""Aggregation into tidy metric tables, LaTeX numbers files and figures (all I/O lives here)."""
