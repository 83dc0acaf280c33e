"""Green's function of the RBC LQG compensator (Appendix A, section 2.4).

Units: docs/units.md (length d, time d^2/kappa, temperature Delta T).  The compensator of
:mod:`flowenvs.controllers.lqg` (Ra* = 1e4, Pr = 7, RBCSuppress-v0's discretisation:
nz = 33, dt = 4e-4, SBDF2, env step 2e-3, sensors z = 0.2, 0.5, 0.8, decay_rate = 20)
is, per wavenumber k, a discrete LTI map from the sensor readings y_j to the wall
temperature u_j:

    s^-_{j+1} = (A - B K)(I - L C) s^-_j + (A - B K) L y_j,    u_j = -K (I - L C) s^-_j - K L y_j.

A unit impulse of theta on one sensor plane at x = 0 (delta(x), every Fourier
coefficient 1 / Lx) gives the wall response

    u(x, t_j) = (1 / Lx) sum_{k != 0} G_k(j) e^{i k x} = (2 / Lx) sum_{k > 0} G_k(j) cos(k x),

with G_k(j) the impulse response of the mode-k compensator from that plane (G_k(0) =
-(K L)_plane, the instantaneous part) and its sum over j, G_k(z = 1), the steady (DC)
kernel.  The mean mode is not actuated (zero-mean action).  The box is Lx = 2 pi / alpha
with alpha = 0.25 (0.5 with --quick), k up to 15 (the env's actuator resolution); the
truncated sum is shown as is (no window).

Command: ``python scripts/rbc_greens_function.py [--quick] [--plane 1]`` (about 20 s).
Writes results/rbc/greens_function.png; prints the kernel's shape numbers.
"""

import argparse
import os
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from flowenvs.controllers.lqg import cached_design  # noqa: E402

HEIGHTS = (0.2, 0.5, 0.8)


def compensator(k, Ra=1e4, decay_rate=20.0):
    d = cached_design(Ra, 7.0, float(k), 33, 4e-4, "sbdf2", 5, HEIGHTS, 0.1, 1e3, "theta", 1e-6, decay_rate)
    m = d.model
    E = np.eye(m.A.shape[0]) - d.L @ m.C
    ABK = m.A - m.B @ d.K
    return ABK @ E, ABK @ d.L, -d.K @ E, -d.K @ d.L


def impulse(k, plane, steps):
    Ac, Bc, Cc, Dc = compensator(k)
    g = np.zeros(steps)
    g[0] = Dc[0, plane]
    x = Bc[:, plane]
    for j in range(1, steps):
        g[j] = Cc[0] @ x
        x = Ac @ x
    dc = (Cc @ np.linalg.solve(np.eye(Ac.shape[0]) - Ac, Bc) + Dc)[0, plane]
    return g, dc


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="box alpha = 0.5 instead of 0.25")
    ap.add_argument("--plane", type=int, default=1, help="sensor plane index (0: z=0.2, 1: z=0.5, 2: z=0.8)")
    ap.add_argument("--kmax", type=float, default=15.0)
    ap.add_argument("--out", default="results/rbc")
    args = ap.parse_args(argv)
    alpha = 0.5 if args.quick else 0.25
    Lx = 2 * np.pi / alpha
    ks = alpha * np.arange(1, int(round(args.kmax / alpha)) + 1)
    steps = 40
    t0 = time.time()
    G = np.zeros((len(ks), steps))
    Gdc = np.zeros(len(ks))
    for i, k in enumerate(ks):
        G[i], Gdc[i] = impulse(k, args.plane, steps)
    x = np.linspace(-Lx / 2, Lx / 2, 2001)
    cos = np.cos(np.outer(x, ks))
    u_dc = (2 / Lx) * cos @ Gdc
    u_t = (2 / Lx) * cos @ G  # (x, j)
    i0 = np.argmin(np.abs(x))
    print(f"plane z = {HEIGHTS[args.plane]}, Lx = {Lx:.3f}, k = {ks[0]:g}..{ks[-1]:g} ({len(ks)} modes), {time.time() - t0:.1f} s")
    print("| kernel | u(0) | min (x at min) | max (x at max) | half-width of the negative core |")
    print("|---|---|---|---|---|")
    for name, u in [("steady (DC)", u_dc), ("instantaneous (j=0)", u_t[:, 0]), ("j=5 (t=0.01)", u_t[:, 5])]:
        imin, imax = np.argmin(u), np.argmax(u)
        neg = u < 0.5 * u[i0] if u[i0] < 0 else u > 0.5 * u[i0]
        # half-width at half the value at x = 0, around x = 0
        r = i0
        while r + 1 < len(x) and neg[r + 1]:
            r += 1
        print(f"| {name} | {u[i0]:.4g} | {u[imin]:.4g} ({x[imin]:.3f}) | {u[imax]:.4g} ({x[imax]:.3f}) | {x[r]:.3f} |")
    print("per-mode steady gains G_k(1):", " ".join(f"{k:g}:{g:.3g}" for k, g in zip(ks[:: max(1, len(ks) // 15)], Gdc[:: max(1, len(ks) // 15)])))
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    axs[0].plot(x, u_dc, "k", lw=1.5, label="steady (DC)")
    for j in (0, 2, 5, 10):
        axs[0].plot(x, u_t[:, j], lw=1, label=f"t = {j * 2e-3:.3f}")
    axs[0].axvline(0, color="grey", ls=":", lw=1)
    axs[0].set_xlabel("x (actuator position; sensor impulse at x = 0)")
    axs[0].set_ylabel(r"$\theta_c(x)$ per unit sensor impulse")
    axs[0].set_title(f"compensator Green's function, sensor z = {HEIGHTS[args.plane]}")
    axs[0].legend(fontsize=8)
    axs[1].plot(ks, Gdc, "o-", ms=3, label="G_k(1) (steady)")
    axs[1].plot(ks, G[:, 0], "s-", ms=3, label="G_k(0) (instantaneous)")
    axs[1].axhline(0, color="grey", lw=0.5)
    axs[1].set_xlabel("k")
    axs[1].set_title("per-mode compensator gain from that plane")
    axs[1].legend(fontsize=8)
    fig.tight_layout()
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "greens_function.png")
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")
    return x, u_dc, u_t


if __name__ == "__main__":
    main()
