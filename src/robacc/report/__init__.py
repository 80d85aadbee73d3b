"""Writing results: CSV and JSON files (atomically), and figures."""

__all__ = []
