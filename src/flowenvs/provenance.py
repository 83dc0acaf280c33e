"""Where a result came from: package version and git commit, recorded beside results.

The commit is read from the ``.git`` folder directly (HEAD, loose refs, packed refs), so
no ``git`` executable is run; it is ``None`` outside a checkout.
"""

from __future__ import annotations

import platform
import sys
from pathlib import Path

__all__ = ["git_commit", "provenance"]


def _git_dir(start: Path) -> Path | None:
    for d in (start, *start.parents):
        g = d / ".git"
        if g.is_dir():
            return g
        if g.is_file():  # a worktree or submodule: "gitdir: PATH"
            text = g.read_text().strip()
            if text.startswith("gitdir:"):
                p = Path(text.split(":", 1)[1].strip())
                return p if p.is_absolute() else (d / p).resolve()
    return None


def git_commit(path: str | Path | None = None) -> str | None:
    """The commit checked out in the repository holding ``path`` (default: this package),
    or ``None`` when there is none (an installed wheel, no ``.git``)."""
    start = Path(path if path is not None else __file__).resolve()
    if start.is_file():
        start = start.parent
    g = _git_dir(start)
    if g is None:
        return None
    try:
        head = (g / "HEAD").read_text().strip()
        if not head.startswith("ref:"):
            return head or None
        ref = head.split(":", 1)[1].strip()
        common = g
        if (g / "commondir").is_file():
            common = (g / (g / "commondir").read_text().strip()).resolve()
        for base in (g, common):
            f = base / ref
            if f.is_file():
                return f.read_text().strip() or None
        for base in (g, common):
            packed = base / "packed-refs"
            if packed.is_file():
                for line in packed.read_text().splitlines():
                    parts = line.strip().split(" ")
                    if len(parts) == 2 and parts[1] == ref:
                        return parts[0]
    except OSError:
        return None
    return None


def provenance() -> dict:
    """Package version, git commit and the interpreter/library versions, as a dict."""
    import gymnasium
    import numpy

    from . import __version__

    out = {
        "flowenvs_version": __version__,
        "git_commit": git_commit(),
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "numpy": numpy.__version__,
        "gymnasium": gymnasium.__version__,
    }
    for name in ("stable_baselines3", "torch"):
        mod = sys.modules.get(name)
        if mod is not None:
            out[name] = getattr(mod, "__version__", None)
    from .core import kernels

    # which code stepped the convection plants (the same numbers to round-off)
    out["kernels"] = f"numba {sys.modules['numba'].__version__}" if kernels.enabled() else "numpy"
    return out
