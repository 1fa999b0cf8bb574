"""The parts (WORK IN PROGRESS, issue 24)."""
__all__ = []
