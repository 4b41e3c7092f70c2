"""Output functions for test_study.py, importable by worker processes."""

import os


def peak_over_displacement(series):
    """An output computed from two series."""
    i = series["axial_stress"].argmax()
    return float(series["axial_stress"][i] / max(series["axial_displacement"][i], 1e-12))


def kill_the_worker(series):
    """Ends the worker process: a member whose worker dies."""
    os._exit(3)
