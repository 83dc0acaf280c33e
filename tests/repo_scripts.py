"""Import a script of the repository (``scripts/``, ``baselines/``) by its path, for the tests
that check a script's own functions: ``load_script("scripts/rbc_onset_map.py")``."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def load_script(relpath: str):
    """The module of ``ROOT / relpath``, freshly executed (named ``flowenvs_<file stem>``)."""
    path = ROOT / relpath
    spec = importlib.util.spec_from_file_location(f"flowenvs_{path.stem}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod
