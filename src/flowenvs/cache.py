"""The user's cache directory for states that take long to compute (turbulent spin-ups).

Location: ``$FLOWENVS_CACHE`` if set, else ``$XDG_CACHE_HOME/flowenvs`` (``~/.cache/flowenvs``
when unset), then a subfolder ``v{CACHE_VERSION}``: a new layout or a change in what a
cached state means bumps the version, and old entries are simply never read.  Entries are
named by a key derived from every parameter that changes the state (:func:`cache_key`), and
each file records those parameters, so a lookup can verify what it found.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

__all__ = ["CACHE_VERSION", "cache_dir", "cache_key", "cache_path"]

CACHE_VERSION = 1


def cache_dir(create: bool = True) -> Path:
    """The versioned cache folder (created unless ``create=False``)."""
    root = os.environ.get("FLOWENVS_CACHE")
    if root:
        base = Path(root).expanduser()
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (Path(xdg).expanduser() if xdg else Path.home() / ".cache") / "flowenvs"
    d = base / f"v{CACHE_VERSION}"
    if create:
        d.mkdir(parents=True, exist_ok=True)
    return d


def cache_key(kind: str, spec: dict) -> str:
    """``kind-<12 hex>``: a stable digest of ``spec`` (sorted JSON)."""
    text = json.dumps(spec, sort_keys=True, default=float)
    return f"{kind}-{hashlib.sha1(text.encode()).hexdigest()[:12]}"


def cache_path(kind: str, spec: dict, suffix: str = ".npz", create: bool = True) -> Path:
    """Where the entry for ``spec`` lives (the file may not exist yet)."""
    return cache_dir(create) / (cache_key(kind, spec) + suffix)
