"""Ship developed convection states with the package (``src/flowenvs/data``).

The env's developed start at Ra 1e6 is a spin-up of 150 free-fall times on the 512 x 97 preset:
113 390 solver steps at Pr 7 and 356 035 at Pr 0.71, 15 to 60 minutes on a 2-core machine.
This script builds such a state where the user's cache lacks it (``flowenvs prepare``, with a
progress bar), checks it and copies it into the package under the name of its cache entry, so
that :func:`flowenvs.physics.rbc.developed_state` finds it there first: every user then starts
from the same state, at once.

Checks before a state is shipped: the entry loads for the env's own parameters (the same key
and recorded spec), its file is under ``--max-bytes`` (1 MB), its spectral tails pass the
resolution measure (below ``TAIL_MAX``), and its record ends on its own state (the wall-mean
Nu of ``X`` is the last recorded value).

Usage::

    export OPENBLAS_NUM_THREADS=1 FLOWENVS_FFT_WORKERS=1
    python scripts/ship_rbc_states.py --kw Ra=1e6              # Pr 7
    python scripts/ship_rbc_states.py --kw Ra=1e6 --kw Pr=0.71
    python scripts/ship_rbc_states.py --list                   # what the package ships
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def list_shipped(out=print):
    from flowenvs.physics.rbc_developed import SHIPPED_DIR

    files = sorted(SHIPPED_DIR.glob("rbc-developed-*.npz"))
    if not files:
        out("no developed states shipped")
    for f in files:
        with np.load(f, allow_pickle=False) as z:
            m = json.loads(str(z["meta"]))
            shape = z["X"].shape
        s = m["spec"]
        out(f"{f.name}: Ra {s['Ra']:g}, Pr {s['Pr']:g}, {s['nx']} x {s['nz']}, dt {s['dt']:g}, seed {s['seed']}, "
            f"t_spin {s['t_spin']:.4g}; Nu {m['nusselt_mean']:.4f} +- {m['nusselt_std']:.4f} (last third); "
            f"tails {m['tails']['fourier']:.1e} / {m['tails']['chebyshev']:.1e}; X {shape}; "
            f"{f.stat().st_size / 1e3:.0f} kB; {m.get('shipped', {})}")
    return files


def ship(env_id: str, kw: dict, max_bytes: int, log=print) -> Path:
    """Build (or find) the developed start of ``gym.make(env_id, **kw)``, check it and copy it
    into :data:`~flowenvs.physics.rbc_developed.SHIPPED_DIR`; returns the shipped file."""
    from flowenvs.cache import save_npz_entry
    from flowenvs.envs.rbc_states import developed_start, env_config
    from flowenvs.physics.rbc import RBCPlant
    from flowenvs.physics.rbc_developed import SHIPPED_DIR, shipped_path
    from flowenvs.physics.rbc_presets import TAIL_MAX

    t0 = time.perf_counter()
    cfg = env_config(env_id, **kw)
    if cfg.initial_state != "developed":
        raise SystemExit(f"{env_id} {kw}: its start is {cfg.initial_state!r}, not a developed state (nothing to ship)")
    st = developed_start(cfg)  # the spin-up, with a progress bar, unless cached or shipped (checked there)
    with np.load(st.path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
    target = shipped_path(meta["spec"])  # the entry's own name: developed_state found it by that key
    if Path(st.path).resolve() == target.resolve():
        log(f"already shipped: {target}")
        return target
    if max(st.tails.values()) >= TAIL_MAX:
        raise SystemExit(f"{st.path}: spectral tails {st.tails} fail the resolution measure (< {TAIL_MAX:g})")
    plant = RBCPlant(st.params)
    plant.reset(st.X[None], None if st.Y is None else st.Y[None])
    nu = float(plant.nusselt()[0].mean())
    if abs(nu - st.nusselt[-1]) > 1e-10 * abs(nu):
        raise SystemExit(f"{st.path}: the Nu of its state ({nu!r}) is not the record's last ({st.nusselt[-1]!r})")
    arrays = dict(X=st.X, times=st.times, nusselt=st.nusselt, **({} if st.Y is None else dict(Y=st.Y)))
    extra = dict(nusselt_mean=st.nusselt_mean, nusselt_std=st.nusselt_std, tails=st.tails,
                 shipped=dict(built_by=meta.get("flowenvs"), cpu=cpu_name(), date=time.strftime("%Y-%m-%d")))
    SHIPPED_DIR.mkdir(parents=True, exist_ok=True)
    save_npz_entry(target, meta["spec"], extra, **arrays)
    size = target.stat().st_size
    if size > max_bytes:
        target.unlink()
        raise SystemExit(f"{target.name}: {size} bytes, over the {max_bytes} allowed; not shipped")
    log(f"shipped {target} ({size / 1e3:.0f} kB; from {st.path}; {time.perf_counter() - t0:.0f} s)")
    return target


def parse_kw(items):
    from flowenvs.cli import parse_kwargs

    return parse_kwargs(items or [])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", default="RBCSuppress-v0")
    ap.add_argument("--kw", action="append", help="env keyword argument, KEY=VALUE (repeatable)")
    ap.add_argument("--max-bytes", type=int, default=1 << 20)
    ap.add_argument("--list", action="store_true", help="list the shipped states")
    args = ap.parse_args(argv)
    if args.list or not args.kw:
        list_shipped()
        return 0
    ship(args.env, parse_kw(args.kw), args.max_bytes)
    list_shipped()
    return 0


if __name__ == "__main__":
    sys.exit(main())
