"""Plant states on disk: checkpoints of long runs and cached initial states.

A file is a NumPy ``.npz`` archive holding the arrays of ``plant.get_state()`` and one
JSON string ``meta`` that records what produced them: the plant class, its parameters
(every field of the params dataclass), the batch size, the linear flag, the package
version and any caller's entries (for example the time already simulated).  Loading
checks the recorded parameters against the plant's and refuses a mismatch with a message
that names the differing fields, so a state from another grid, Re or time step is never
used silently.  Files are written atomically (a temporary file, then a rename), so an
interrupted write leaves the previous checkpoint intact.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import asdict
from pathlib import Path

import numpy as np

__all__ = ["save_state", "load_state", "read_meta", "StateMismatch", "FORMAT_VERSION"]

FORMAT_VERSION = 1
"""Version of the file layout (bumped when the layout or the meaning of a state changes)."""


class StateMismatch(ValueError):
    """A stored state does not belong to the plant it is loaded into."""


def _plant_meta(plant) -> dict:
    from .. import __version__

    return {
        "format": FORMAT_VERSION,
        "plant": type(plant).__name__,
        "params": asdict(plant.params),
        "batch": int(plant.batch),
        "linear": bool(getattr(plant, "linear", False)),
        "package_version": __version__,
    }


def save_state(path, plant, arrays=None, **meta) -> Path:
    """Write ``plant.get_state()`` and its metadata (plus ``meta``, JSON-serialisable) to
    ``path`` (``.npz``); ``arrays`` (a dict) is stored beside it (keys ``extra/...``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    info = _plant_meta(plant)
    info["extra"] = meta
    state = plant.get_state()
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    os.close(fd)
    try:
        with open(tmp, "wb") as fh:
            extra = {"extra/" + k: np.asarray(v) for k, v in (arrays or {}).items()}
            np.savez(fh, meta=np.array(json.dumps(info, default=float)), **state, **extra)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return path


def read_meta(path) -> dict:
    """The metadata of a state file (raises ``StateMismatch`` on an unreadable file)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            return json.loads(str(z["meta"]))
    except (OSError, KeyError, ValueError) as e:
        raise StateMismatch(f"{path}: not a readable flowenvs state file ({e})") from e


def load_state(path, plant, *, ignore=()) -> tuple[dict, dict]:
    """Restore the state in ``path`` into ``plant``; returns ``(meta, arrays)``, the
    caller's entries given to :func:`save_state`.

    The file's plant class, parameters, batch and linear flag must equal the plant's
    (fields named in ``ignore`` excepted), and its format version must be this one.
    """
    path = Path(path)
    info = read_meta(path)
    if info.get("format") != FORMAT_VERSION:
        raise StateMismatch(f"{path}: state format {info.get('format')} (this version reads {FORMAT_VERSION})")
    mine = _plant_meta(plant)
    diffs = []
    for key in ("plant", "batch", "linear"):
        if info.get(key) != mine[key]:
            diffs.append(f"{key}: file {info.get(key)!r}, plant {mine[key]!r}")
    for key, val in mine["params"].items():
        if key in ignore:
            continue
        got = info["params"].get(key)
        if got != json.loads(json.dumps(val, default=float)):  # as the file holds it (a tuple is a list)
            diffs.append(f"{key}: file {got!r}, plant {val!r}")
    if diffs:
        raise StateMismatch(f"{path} was written by another plant configuration: " + "; ".join(diffs))
    with np.load(path, allow_pickle=False) as z:
        plant.set_state({k: z[k] for k in z.files if k != "meta" and not k.startswith("extra/")})
        arrays = {k[6:]: z[k] for k in z.files if k.startswith("extra/")}
    return info.get("extra", {}), arrays
