#!/usr/bin/python3
"""Steady-state rheology of thicken run files: <shear rate>, eta_r with a block-averaged
error bar, and mean contact numbers. Usage: rheology.py [-from_strain 2] run.h5 [run2.h5 ...]

<shear rate> is strain / time over the window (observables.md); eta_r = sigma_xy /
(eta0 l_z <shear rate>) for stress control. The error bar is the standard error of the mean
of eta_r over 8 contiguous blocks of equal strain (blocks much longer than the correlation
strain of the stress fluctuations are needed for it to be honest)."""
import sys
import numpy as np
import h5py


def steady_rheology(path, from_strain, blocks=8):
    with h5py.File(path, "r") as f:
        ts = f["timeseries"]
        prm = f["parameters"].attrs
        strain, dt = ts["strain"][:], ts["dt"][:]
        rate, stress = ts["shear_rate"][:], ts["stress_xy"][:]
        z_net = ts["z_net"][:]
        state = f.attrs["state"]
        state = state.decode() if isinstance(state, bytes) else str(state)
        eta0 = float(prm["eta0"])
    w = strain >= from_strain
    out = {"file": path, "state": state, "strain_end": float(strain[-1]) if len(strain) else 0.0}
    if w.sum() < blocks:
        out["error"] = "fewer than %d steps at strain >= %g" % (blocks, from_strain)
        return out
    t, s = np.sum(dt[w]), np.sum(rate[w] * dt[w])
    mean_rate = s / t
    sigma = np.sum(stress[w] * dt[w]) / t
    # Block averages of eta_r over equal strain intervals.
    edges = np.linspace(strain[w][0], strain[w][-1], blocks + 1)
    idx = np.clip(np.searchsorted(edges, strain[w], side="right") - 1, 0, blocks - 1)
    eta_blocks = []
    for b in range(blocks):
        m = idx == b
        if m.any():
            eta_blocks.append(np.sum(stress[w][m] * dt[w][m]) / (eta0 * np.sum(rate[w][m] * dt[w][m])))
    eta_blocks = np.array(eta_blocks)
    out.update(
        mean_rate=mean_rate,
        std_rate=float(np.sqrt(np.sum((rate[w] - mean_rate) ** 2 * dt[w]) / t)),
        eta_r=sigma / (eta0 * mean_rate),
        eta_r_err=float(eta_blocks.std(ddof=1) / np.sqrt(len(eta_blocks))),
        z_net=float(np.sum(z_net[w] * dt[w]) / t),
        steps_per_strain=float(w.sum() / max(strain[w][-1] - strain[w][0], 1e-300)),
    )
    return out


def main(argv):
    from_strain = 2.0
    files = []
    k = 0
    while k < len(argv):
        if argv[k] == "-from_strain":
            from_strain = float(argv[k + 1])
            k += 2
        else:
            files.append(argv[k])
            k += 1
    if not files:
        print(__doc__)
        return 2
    print("%-32s %-9s %10s %10s %10s %8s %7s %9s" % ("file", "state", "<rate>", "std", "eta_r", "+-", "Z_net", "steps/γ"))
    for path in files:
        r = steady_rheology(path, from_strain)
        if "error" in r:
            print("%-32s %-9s %s" % (path, r["state"], r["error"]))
            continue
        print("%-32s %-9s %10.4g %10.3g %10.4g %8.2g %7.3f %9.0f" % (
            path, r["state"], r["mean_rate"], r["std_rate"], r["eta_r"], r["eta_r_err"], r["z_net"],
            r["steps_per_strain"]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
