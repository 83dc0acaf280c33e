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

__all__ = ["CACHE_VERSION", "cache_dir", "cache_key", "cache_path", "load_npz_entry", "save_npz_entry"]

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


def load_npz_entry(path, spec: dict, arrays: tuple, instead: str = "rebuilding it") -> dict | None:
    """Read a cache entry written by :func:`save_npz_entry`; ``None`` if absent.  A file that
    does not load, lacks an array, records another spec or holds non-finite values is
    reported (``RuntimeWarning``, ending with ``instead``: what the caller does then) and
    treated as absent, so the caller rebuilds it."""
    import warnings

    import numpy as np

    path = Path(path)
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            got = {k: z[k] for k in arrays if k in z.files}
        want = json.loads(json.dumps(spec, sort_keys=True, default=float))
        if meta.get("spec") != want:
            raise ValueError("its recorded parameters differ from the requested ones (stale entry)")
        for k in arrays:
            if k not in got:
                raise ValueError(f"array {k!r} missing")
            if got[k].dtype.kind in "fc" and not np.all(np.isfinite(got[k])):
                raise ValueError(f"array {k!r} is not finite")
        got["meta"] = meta
        return got
    except Exception as e:  # noqa: BLE001  (any unreadable entry is rebuilt, never used)
        warnings.warn(f"flowenvs cache entry {path} is unusable ({e}); {instead}", RuntimeWarning, stacklevel=3)
        return None


def save_npz_entry(path, spec: dict, extra_meta: dict | None = None, **arrays) -> None:
    """Write a cache entry atomically (a temporary file, then a rename): the arrays plus a
    JSON ``meta`` holding ``spec`` (checked on load) and ``extra_meta``."""
    import numpy as np

    from . import __version__

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = dict(spec=json.loads(json.dumps(spec, sort_keys=True, default=float)), flowenvs=__version__,
                **(extra_meta or {}))
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    try:
        with open(tmp, "wb") as fh:
            np.savez(fh, meta=np.array(json.dumps(meta, sort_keys=True, default=float)), **arrays)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
