#!/usr/bin/python3
"""Figures of a sweep made by `thicken sweep` (docs/analysis.md, sections 11-17).

    /usr/bin/python3 share/plotting/plot_sweep.py <sweep dir> [-o outdir] [--format png,pdf]
    thicken plot <sweep dir>                      # the same, choosing the interpreter

Reads <sweep dir>/sweep.h5 and writes, in the sweep directory or in outdir, each in every
requested format:

    sweep.eta_phi.*         eta_r versus phi per stress, Maron-Pierce fits, phi_m marked (log y)
    sweep.phi_m.*           phi_m(stress) per surface condition with error bars (log x)
    sweep.flow_curves.*     shear rate and eta_r versus stress at each phi (log-log), +-std
                            bands, the classification of each curve
    sweep.state_diagram.*   every (phi, stress) point: flowing (by class) or jammed, phi_m line
    sweep.matched.*         eta_r and mu = Sigma_xy/P versus dphi = phi - phi_m(stress)
    sweep.microstructure.*  Z_net, C_omega(contact), T_g, T_rot, T_g/T_rot versus dphi
    sweep.distributions.*   at the largest stress, per surface: P(omega') and C_vx, C_vy,
                            C_omega by surface gap h at two dphi (from each run's /analysis)
    sweep.contact_friction.* for a textured surface: the PDF of mu_r^ij at contacts at three
                            stresses against the random-pairing prediction, with the means

The last two read the run files that sweep.h5 lists (/runs/file, relative to the directory
sweep was run in, or to the sweep directory's parent); they are skipped, with the reason,
when those files or their snapshot statistics are missing.

Needs numpy, h5py and matplotlib (Debian: python3-numpy, python3-h5py, python3-matplotlib).
Exit status: 0 when figures were written, 2 for a missing or unreadable sweep, 1 otherwise.
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

try:
    import h5py
    import numpy as np
    import thicken_style as ts
    from matplotlib import pyplot as plt
    from matplotlib import ticker
    from matplotlib.lines import Line2D
except ImportError as err:  # the wrong interpreter is the usual cause
    sys.stderr.write(
        f"plot_sweep.py: {err}.\n"
        "It needs numpy, h5py and matplotlib: run it with Debian's /usr/bin/python3\n"
        "(apt-get install python3-numpy python3-h5py python3-matplotlib), or use thicken plot.\n"
    )
    sys.exit(2)

PROG = "plot_sweep.py"
C = ts.COLORS
SURFACE_COLORS = [C[k] for k in ("blue", "vermillion", "green", "purple", "orange", "sky")]
STRESS_MARKERS = ["o", "s", "^", "D", "v", "P", "X"]
CLASS_STYLE = {  # marker, colour, legend text
    "newtonian": ("o", C["blue"], "Newtonian ($|s| <$ tol)"),
    "thinning": ("v", C["sky"], "shear thinning"),
    "CST": ("s", C["orange"], "continuous shear thickening"),
    "DST": ("D", C["vermillion"], "DST"),
    "undetermined": ("o", C["grey"], "flowing, unclassified"),
}
RATE_LABEL = r"$\tilde{\dot\gamma} = \dot\gamma\,t_0$"
STRESS_LABEL = r"$\tilde\sigma = \sigma/\sigma_0$,  $\sigma_0 = F_0/(6\pi a_s)$"
ETA_LABEL = r"$\eta_r = \tilde\sigma/\tilde{\dot\gamma}$"
DPHI_LABEL = r"$\Delta\phi = \phi - \phi_m(\tilde\sigma)$"


class InputError(Exception):
    """A problem with the input that the user can fix: exit status 2."""


# ---------------------------------------------------------------------------------------
# Reading


def read_table(group):
    """Every dataset of a group: numbers as float arrays, strings as lists of str."""
    out = {}
    for name, obj in group.items():
        data = obj[()]
        if obj.dtype.kind in "SOU":
            out[name] = [ts.text(v) for v in data]
        else:
            out[name] = np.asarray(data, dtype=float)
    return out


def load(path):
    sweep_h5 = path if path.endswith(".h5") else os.path.join(path, "sweep.h5")
    if not os.path.exists(sweep_h5):
        raise InputError(f"{sweep_h5}: no such file (make it with thicken sweep <runs> "
                         f"-sweep_output {os.path.dirname(sweep_h5) or '.'})")
    try:
        f = h5py.File(sweep_h5, "r")
    except OSError as err:
        raise InputError(f"{sweep_h5}: not a readable HDF5 file ({err})")
    with f:
        need = ("points", "fits", "flow_class", "matched", "runs", "surfaces")
        missing = [n for n in need if n not in f]
        if missing:
            raise InputError(f"{sweep_h5}: not a sweep file (missing {', '.join(missing)})")
        s = {"path": sweep_h5, "attrs": ts.attrs(f)}
        s["surfaces"] = [ts.text(v) for v in f["surfaces"][()]]
        for name in ("points", "fits", "flow_class", "flow_slopes", "matched", "runs"):
            s[name] = read_table(f[name]) if name in f else {}
    return s


def rows(table, **match):
    """Indices of the rows whose columns equal the given values."""
    n = len(next(iter(table.values()))) if table else 0
    idx = []
    for i in range(n):
        ok = True
        for key, value in match.items():
            v = table[key][i]
            if isinstance(value, float):
                ok = ok and abs(v - value) <= 1e-9 * max(1.0, abs(value))
            else:
                ok = ok and v == value
        if ok:
            idx.append(i)
    return np.asarray(idx, dtype=int)


def stresses_of(table, surface=None):
    if not table:
        return []
    sel = range(len(table["stress"])) if surface is None else rows(table, surface=surface)
    return sorted({float(table["stress"][i]) for i in sel})


def fit_of(s, surface, stress):
    i = rows(s["fits"], surface=surface, stress=stress)
    if len(i) == 0:
        return None
    i = i[0]
    f = {k: s["fits"][k][i] for k in s["fits"]}
    return f if f["ok"] > 0 and ts.finite(f["phi_m"]) else None


def stress_text(x):
    return rf"$\tilde\sigma = {ts.fmt(x)}$"


def surface_text(label):
    """mu_r=0.3, mu_s=0.5 mu_r=0.3, textured -> mathtext."""
    parts = []
    for token in label.split():
        if "=" not in token:
            parts.append(token)
            continue
        k, v = token.split("=", 1)
        sym = {"mu_s": r"$\mu_s$", "mu_r": r"$\mu_r$"}.get(k, k)
        parts.append(f"{sym} = {v}" if k in ("mu_s", "mu_r") else f"{k} {v}")
    return ", ".join(parts)


def panels(n, width=4.6, height=3.8):
    cols = min(n, 3)
    nrows = int(math.ceil(n / cols))
    fig, axes = plt.subplots(nrows, cols, figsize=(width * cols, height * nrows), squeeze=False)
    axes = axes.ravel()
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig, axes[:n]


def log_ok(values):
    v = np.asarray(values, dtype=float)
    return v.size > 0 and np.all(v[np.isfinite(v)] > 0) and np.isfinite(v).any()


# ---------------------------------------------------------------------------------------
# Figures


def fig_eta_phi(s):
    pts = s["points"]
    if not pts:
        return None, "no points"
    fig, axes = panels(len(s["surfaces"]), height=5.6)
    for ax, surface in zip(axes, s["surfaces"]):
        top = 1.0
        for k, stress in enumerate(stresses_of(pts, surface)):
            color = SURFACE_COLORS[k % len(SURFACE_COLORS)]
            idx = rows(pts, surface=surface, stress=stress)
            phi, eta, err = pts["phi"][idx], pts["eta_r"][idx], pts["eta_r_err"][idx]
            fit = fit_of(s, surface, stress)
            label = stress_text(stress)
            if fit is not None:
                form = "fixed" if fit["alpha_err"] == 0 else "±" + ts.fmt(fit["alpha_err"], 2)
                label += (rf": $\phi_m$ = {ts.fmt_pm(fit['phi_m'], fit['phi_m_err'])}, "
                          rf"$\alpha$ = {ts.fmt(fit['alpha'])} ({form})")
            used = pts["in_fit"][idx] > 0
            ok = np.isfinite(eta)
            ax.errorbar(phi[used], eta[used], yerr=err[used], fmt=STRESS_MARKERS[k], color=color,
                        capsize=2, label=label, zorder=3)
            other = ok & ~used
            if other.any():
                ax.errorbar(phi[other], eta[other], yerr=err[other], fmt=STRESS_MARKERS[k],
                            mfc="white", color=color, capsize=2, zorder=3)
            if ok.any():
                top = max(top, np.nanmax(eta[ok] + np.nan_to_num(err[ok])))
            if fit is not None:
                lo = phi[used].min() - 0.03
                x = fit["phi_m"] - np.geomspace(fit["phi_m"] - lo, 1e-3, 300)
                y = fit["C"] * (1 - x / fit["phi_m"]) ** (-fit["alpha"])
                ax.plot(x, y, color=color, lw=1.1, ls="--", zorder=2)
                ax.axvline(fit["phi_m"], color=color, lw=0.8, ls=":", zorder=1)
        ax.set_yscale("log")
        ax.set_ylim(bottom=max(1.0, ax.get_ylim()[0]), top=top * 12)
        # jammed φ (no η_r) as × in a strip along the top edge, labelled
        strip = ax.get_xaxis_transform()
        any_jam = False
        for k, stress in enumerate(stresses_of(pts, surface)):
            idx = rows(pts, surface=surface, stress=stress)
            jam = [i for i in idx if pts["state"][i] == "jammed"]
            if jam:
                any_jam = True
                ax.plot(pts["phi"][jam], [0.95 - 0.05 * k] * len(jam), transform=strip, ls="none",
                        marker="x", ms=7, mew=1.6, color=SURFACE_COLORS[k % len(SURFACE_COLORS)],
                        clip_on=False, zorder=4)
        if any_jam:
            ax.axhspan(top * 3, top * 12, color="0.94", lw=0, zorder=0)
            ax.text(0.02, 0.95, "jammed", transform=ax.transAxes, va="center", fontsize=8, color="0.35")
        ax.set_xlabel(r"area fraction $\phi$")
        ax.set_ylabel(ETA_LABEL)
        ax.set_title(surface_text(surface))
        handles, labels = ax.get_legend_handles_labels()
        handles += [Line2D([], [], color="0.3", ls="--", lw=1.1),
                    Line2D([], [], color="0.3", ls="none", marker="o", mfc="white"),
                    Line2D([], [], color="0.3", ls="none", marker="x", mew=1.6)]
        labels += [r"fit $C(1-\phi/\phi_m)^{-\alpha}$; dotted: $\phi_m$", "not fitted (some seeds jammed)",
                   "jammed: every seed (grey strip)"]
        ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.16), fontsize=7.5)
    fig.tight_layout()
    return fig, None


def fig_phi_m(s):
    fits = s["fits"]
    if not fits or not np.any(fits["ok"] > 0):
        return None, "no Maron-Pierce fit"
    fig, ax = plt.subplots(figsize=(5.2, 3.8))
    for k, surface in enumerate(s["surfaces"]):
        idx = [i for i in rows(fits, surface=surface) if fits["ok"][i] > 0]
        if not idx:
            continue
        order = np.argsort(fits["stress"][idx])
        idx = np.asarray(idx)[order]
        ax.errorbar(fits["stress"][idx], fits["phi_m"][idx], yerr=fits["phi_m_err"][idx],
                    fmt="-" + STRESS_MARKERS[k % len(STRESS_MARKERS)],
                    color=SURFACE_COLORS[k % len(SURFACE_COLORS)], capsize=3,
                    label=surface_text(surface))
        for i in idx:
            free = "free" if fits["alpha_err"][i] > 0 else "fixed"
            ax.annotate(f"{int(fits['n_points'][i])} pts, α {free}", (fits["stress"][i], fits["phi_m"][i]),
                        textcoords="offset points", xytext=(6, -10), fontsize=7, color="0.35")
    ax.set_xscale("log")
    ax.set_xlabel(STRESS_LABEL)
    ax.set_ylabel(r"$\phi_m$ (Maron–Pierce fit)")
    ax.set_title(r"$\eta_r = C\,(1-\phi/\phi_m)^{-\alpha}$ fitted at each $\tilde\sigma$")
    lo, hi = ax.get_xlim()
    ax.set_xlim(lo / 2, hi * 2)
    ax.legend(loc="best")
    fig.tight_layout()
    return fig, None


def class_of(s, surface, phi):
    i = rows(s["flow_class"], surface=surface, phi=phi)
    return s["flow_class"]["class"][i[0]] if len(i) else "undetermined"


def fig_flow_curves(s):
    pts = s["points"]
    if not pts:
        return None, "no points"
    n = len(s["surfaces"])
    fig, axes = plt.subplots(2, n, figsize=(6.8 * n, 6.6), squeeze=False, sharex="col")
    for col, surface in enumerate(s["surfaces"]):
        ax_rate, ax_eta = axes[0, col], axes[1, col]
        phis = sorted({float(pts["phi"][i]) for i in rows(pts, surface=surface)})
        cmap = plt.get_cmap("viridis")
        jam_y = []
        for k, phi in enumerate(phis):
            color = cmap(0.85 * k / max(1, len(phis) - 1))
            idx = rows(pts, surface=surface, phi=phi)
            idx = idx[np.argsort(pts["stress"][idx])]
            sig, rate = pts["stress"][idx], pts["shear_rate"][idx]
            std, eta, eerr = pts["shear_rate_std"][idx], pts["eta_r"][idx], pts["eta_r_err"][idx]
            ok = np.isfinite(rate) & (rate > 0)
            cls = class_of(s, surface, phi)
            marker = CLASS_STYLE.get(cls, CLASS_STYLE["undetermined"])[0]
            label = rf"$\phi = {ts.fmt(phi)}$: {cls}"
            if ok.any():
                lo = np.maximum(rate[ok] - np.nan_to_num(std[ok]), rate[ok] * 0.05)
                ax_rate.fill_between(sig[ok], lo, rate[ok] + np.nan_to_num(std[ok]), color=color,
                                     alpha=0.18, lw=0)
                ax_rate.plot(sig[ok], rate[ok], "-" + marker, color=color, label=label)
                ax_eta.errorbar(sig[ok], eta[ok], yerr=eerr[ok], fmt="-" + marker, color=color,
                                capsize=2)
                jam_y.extend(rate[ok])
            else:
                ax_rate.plot([], [], marker, color=color, label=label)
            jam = [i for i in idx if pts["state"][i] == "jammed"]
            if jam:
                s.setdefault("_jam", []).append((ax_rate, pts["stress"][jam], color))
        bottom = (min(jam_y) / 8) if jam_y else 1e-3
        for ax, sig, color in s.pop("_jam", []):
            ax.plot(sig, [bottom * 1.6] * len(sig), ls="none", marker="x", ms=7, mew=1.6, color=color)
        ax_rate.set_xscale("log")
        ax_rate.set_yscale("log")
        ax_rate.set_ylim(bottom=bottom)
        ax_eta.set_xscale("log")
        ax_eta.set_yscale("log")
        ax_rate.set_ylabel(RATE_LABEL + r" (band: $\pm$ std over time)")
        ax_eta.set_ylabel(ETA_LABEL)
        ax_eta.set_xlabel(STRESS_LABEL)
        ax_rate.set_title(surface_text(surface))
        handles, labels = ax_rate.get_legend_handles_labels()
        handles.append(Line2D([], [], color="0.3", ls="none", marker="x", mew=1.6))
        labels.append("jammed (rate 0)")
        ax_rate.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7.5)
        lo, hi = ax_eta.get_xlim()
        ax_eta.set_xlim(lo / 1.5, hi * 1.5)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    tol = s["attrs"].get("newtonian_tol", "0.1")
    fig.text(0.5, 0.005, r"s = d ln $\eta_r$ / d ln $\tilde\sigma$ = 1 − d ln $\dot\gamma$ / d ln $\tilde\sigma$"
             f" between neighbouring stresses:\nNewtonian |s| < {tol}, CST (continuous thickening) "
             f"{tol} ≤ s < 1, DST s ≥ 1 or jams at a higher stress",
             ha="center", va="bottom", fontsize=7.5, color="0.3")
    return fig, None


def fig_state_diagram(s):
    runs = s["runs"]
    if not runs:
        return None, "no runs"
    fig, axes = panels(len(s["surfaces"]), width=6.8, height=3.9)
    for ax, surface in zip(axes, s["surfaces"]):
        idx = rows(runs, surface=surface)
        seen = set()
        for i in idx:
            phi, sig = runs["phi"][i], runs["stress"][i]
            if runs["jammed"][i] > 0:
                key = "jammed"
                ax.plot(phi, sig, ls="none", marker="x", ms=8, mew=1.8, color=C["black"],
                        label=None if key in seen else "jammed")
            else:
                key = runs["flow_class"][i] or "undetermined"
                marker, color, text = CLASS_STYLE.get(key, CLASS_STYLE["undetermined"])
                ax.plot(phi, sig, ls="none", marker=marker, ms=8, color=color,
                        label=None if key in seen else f"flowing: {text}")
            seen.add(key)
        fits = s["fits"]
        fi = [i for i in rows(fits, surface=surface) if fits["ok"][i] > 0]
        if fi:
            fi = np.asarray(fi)[np.argsort(fits["stress"][fi])]
            ax.errorbar(fits["phi_m"][fi], fits["stress"][fi], xerr=fits["phi_m_err"][fi], fmt="-|",
                        color=C["purple"], lw=1.6, capsize=3, label=r"$\phi_m(\tilde\sigma)$")
        ax.set_yscale("log")
        ys = runs["stress"][idx]
        ax.set_ylim(ys.min() / 3, ys.max() * 3)
        xs = list(runs["phi"][idx]) + ([v for v in fits["phi_m"][fi] if np.isfinite(v)] if len(fi) else [])
        ax.set_xlim(min(xs) - 0.02, max(xs) + 0.03)
        ax.set_xlabel(r"area fraction $\phi$")
        ax.set_ylabel(STRESS_LABEL)
        ax.set_title(surface_text(surface))
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7.5)
    fig.tight_layout()
    return fig, None


def matched_axes(s, axes, quantities, logs):
    """Points (markers, error bars) and the interpolated common grid (lines) versus dphi."""
    pts, grid = s["points"], s["matched"]
    for ax, (q, label), log in zip(axes, quantities, logs):
        values = []
        for k, surface in enumerate(s["surfaces"]):
            color = SURFACE_COLORS[k % len(SURFACE_COLORS)]
            for m, stress in enumerate(stresses_of(pts, surface)):
                idx = [i for i in rows(pts, surface=surface, stress=stress)
                       if pts["in_fit"][i] > 0 and np.isfinite(pts["dphi"][i])]
                if not idx:
                    continue
                x, y, e = pts["dphi"][idx], pts[q][idx], pts[q + "_err"][idx]
                ax.errorbar(x, y, yerr=e, fmt=STRESS_MARKERS[m % len(STRESS_MARKERS)], color=color,
                            mfc=color if m == 0 else "white", capsize=2, zorder=3)
                values.extend(y[np.isfinite(y)])
                if grid:
                    g = rows(grid, surface=surface, stress=stress)
                    if len(g):
                        gx, gy = grid["dphi"][g], grid[q][g]
                        ax.plot(gx, gy, color=color, lw=1.0, ls="-" if m == 0 else "--", zorder=2)
        if log and log_ok(values) and ts.spans_decades(values, 1.0):
            ax.set_yscale("log")
        ax.set_xlabel(DPHI_LABEL)
        ax.set_ylabel(label)
        ax.xaxis.set_major_locator(ticker.MaxNLocator(5))


def legend_handles(s):
    handles, labels = [], []
    for k, surface in enumerate(s["surfaces"]):
        handles.append(Line2D([], [], color=SURFACE_COLORS[k % len(SURFACE_COLORS)], lw=2))
        labels.append(surface_text(surface))
    for m, stress in enumerate(stresses_of(s["points"])):
        handles.append(Line2D([], [], color="0.3", marker=STRESS_MARKERS[m % len(STRESS_MARKERS)],
                              mfc="0.3" if m == 0 else "white", ls="-" if m == 0 else "--"))
        labels.append(stress_text(stress))
    handles.append(Line2D([], [], color="0.3", lw=1.0))
    labels.append("interpolated (linear in φ) on the common Δφ grid")
    return handles, labels


def has_matched(s):
    pts = s["points"]
    return bool(pts) and np.any((pts["in_fit"] > 0) & np.isfinite(pts["dphi"]))


def fig_matched(s):
    if not has_matched(s):
        return None, "no phi_m, hence no dphi"
    fig, axes = plt.subplots(1, 3, figsize=(12.6, 3.9),
                             gridspec_kw={"width_ratios": [1, 1, 0.5]})
    matched_axes(s, axes[:2], [("eta_r", ETA_LABEL), ("mu_macro", r"$\mu = \Sigma_{xy}/P$")],
                 [True, False])
    axes[2].axis("off")
    handles, labels = legend_handles(s)
    axes[2].legend(handles, labels, loc="center left", fontsize=8)
    fig.suptitle(r"at matched distance from jamming $\Delta\phi = \phi - \phi_m(\tilde\sigma)$",
                 fontsize=10)
    fig.tight_layout()
    return fig, None


def fig_microstructure(s):
    if not has_matched(s):
        return None, "no phi_m, hence no dphi"
    fig, axes = plt.subplots(2, 3, figsize=(12.6, 7.2))
    axes = axes.ravel()
    quantities = [("z_net", r"$Z_{net}$ (contacts per contacting particle)"),
                  ("C_omega_contact", r"$C_\omega$(contact) $= \langle\omega'_i\omega'_j\rangle_{h<h_r}/\langle\omega'^2\rangle$"),
                  ("T_g", r"$T_g = \frac{1}{2}\langle v_x'^2 + v_y'^2\rangle$"),
                  ("T_rot", r"$T_{rot} = \langle\omega'^2\rangle$"),
                  ("T_ratio", r"$T_g/T_{rot}$")]
    matched_axes(s, axes[:5], quantities, [False, False, True, True, True])
    axes[1].axhline(0, color="0.6", lw=0.7, zorder=0)
    axes[5].axis("off")
    handles, labels = legend_handles(s)
    axes[5].legend(handles, labels, loc="center left", fontsize=8)
    fig.suptitle(r"microstructure and fluctuations versus $\Delta\phi = \phi - \phi_m(\tilde\sigma)$ "
                 r"(v' = Ũ/($\dot\gamma a_s$), ω' = Ω̃/$\dot\gamma$)", fontsize=10)
    fig.tight_layout()
    return fig, None


# ---------------------------------------------------------------------------------------
# Distributions from the run files


def run_path(s, name):
    """A run file named in /runs/file: as given (relative to the working directory), else
    relative to the sweep directory and its parent; None when none exists."""
    base = os.path.dirname(os.path.abspath(s["path"]))
    for p in (name, os.path.join(base, name), os.path.join(os.path.dirname(base), name)):
        if os.path.exists(p):
            return p
    return None


def run_analysis(path, groups):
    """The datasets and attributes of /analysis/<group> for each of `groups` of one run file, or
    None when the file has no such analysis or no snapshot was analysed."""
    try:
        with h5py.File(path, "r") as f:
            if "analysis" not in f or float(f["analysis"].attrs.get("snapshots_used", 0)) < 1:
                return None
            out = {}
            for g in groups:
                if g not in f["analysis"]:
                    return None
                grp = f["analysis"][g]
                out[g] = {k: np.asarray(v[()], dtype=float) for k, v in grp.items()
                          if isinstance(v, h5py.Dataset)}
                out[g]["attrs"] = ts.attrs(grp)
            return out
    except OSError:
        return None


def seed_mean(s, surface, stress, phi, groups):
    """/analysis groups averaged over the flowing seeds of one state ({} when none can be read)."""
    r = s["runs"]
    found = []
    for i in rows(r, surface=surface, stress=stress, phi=phi):
        if r["jammed"][i] > 0:
            continue
        p = run_path(s, r["file"][i])
        a = run_analysis(p, groups) if p else None
        if a is not None:
            found.append(a)
    if not found:
        return {}
    out = {}
    for g in groups:
        out[g] = {k: np.nanmean([a[g][k] for a in found], axis=0) for k in found[0][g] if k != "attrs"
                  and all(a[g][k].shape == found[0][g][k].shape for a in found)}
        out[g]["attrs"] = found[0][g]["attrs"]
        out[g]["seeds"] = len(found)
    return out


def nearest_states(s, surface, stress, targets):
    """For each target dphi, the flowing phi of (surface, stress) nearest to it: [(phi, dphi)]."""
    pts = s["points"]
    idx = [i for i in rows(pts, surface=surface, stress=stress)
           if pts["flowing"][i] > 0 and ts.finite(pts["dphi"][i])]
    chosen = []
    for t in targets:
        if idx:
            i = min(idx, key=lambda k: abs(pts["dphi"][k] - t))
            if (pts["phi"][i], pts["dphi"][i]) not in chosen:
                chosen.append((float(pts["phi"][i]), float(pts["dphi"][i])))
    return chosen


DPHI_TARGETS = (-0.02, -0.06)


def fig_distributions(s):
    if not has_matched(s) or not s["runs"]:
        return None, "no phi_m, hence no dphi"
    stress = max(stresses_of(s["points"]))
    panels_data = []
    for surface in s["surfaces"]:
        curves = []
        for phi, dphi in nearest_states(s, surface, stress, DPHI_TARGETS):
            a = seed_mean(s, surface, stress, phi, ("omega_pdf", "correlation"))
            if a:
                curves.append((phi, dphi, a))
        if curves:
            panels_data.append((surface, curves))
    if not panels_data:
        return None, "the run files or their snapshot statistics are not at hand"
    n = len(panels_data)
    fig, axes = plt.subplots(2, n, figsize=(4.2 * n, 7.0), squeeze=False)
    colors = [C["blue"], C["vermillion"], C["green"]]
    for col, (surface, curves) in enumerate(panels_data):
        top, bottom = axes[0][col], axes[1][col]
        for k, (phi, dphi, a) in enumerate(curves):
            c = colors[k % len(colors)]
            o = a["omega_pdf"]
            mid = 0.5 * (o["bin_lo"] + o["bin_hi"])
            label = rf"$\phi = {ts.fmt(phi)}$, $\Delta\phi = {dphi:+.3f}$ ({a['omega_pdf']['seeds']} seed(s))"
            ok = o["density"] > 0
            top.semilogy(mid[ok], o["density"][ok], color=c, label=label)
            g = a["correlation"]
            h = g["bin_mid"]
            bottom.plot(h, g["C_omega"], color=c, ls="-", marker="o", ms=3,
                        label=rf"$C_\omega$, $\Delta\phi = {dphi:+.3f}$")
            bottom.plot(h, g["C_vx"], color=c, ls="--", label=rf"$C_{{vx}}$")
            bottom.plot(h, g["C_vy"], color=c, ls=":", label=rf"$C_{{vy}}$")
        top.axvline(0.5, color="0.6", lw=0.7, zorder=0)  # Ω = 0: not rotating
        top.set_xlabel(r"$\omega' = (\Omega - \Omega_\infty)/\dot\gamma$")
        top.set_ylabel(r"$P(\omega')$")
        top.set_title(f"{surface_text(surface)}, {stress_text(stress)}", fontsize=9)
        top.legend(fontsize=7)
        bottom.axhline(0, color="0.6", lw=0.7, zorder=0)
        bottom.set_xscale("log")
        bottom.set_xlabel(r"surface gap $h/a_s$")
        bottom.set_ylabel("velocity correlation of pairs at gap h")
        bottom.legend(fontsize=6, ncol=2)
    fig.suptitle(r"P($\omega'$) and pair correlations $C(h)$ near jamming "
                 r"($\omega'$ = 0: co-rotating with the vorticity, 1/2: not rotating)", fontsize=10)
    fig.tight_layout()
    return fig, None


def textured_surfaces(s):
    """Surfaces whose runs realise a texture of mu_r (their /analysis/contacts/mu_r says so)."""
    out = []
    for surface in s["surfaces"]:
        for i in rows(s["runs"], surface=surface):
            p = run_path(s, s["runs"]["file"][i])
            a = run_analysis(p, ("contacts/mu_r",)) if p else None
            if a is not None:
                if a["contacts/mu_r"]["attrs"].get("texture", "none") != "none":
                    out.append(surface)
                break
    return out


def fig_contact_friction(s):
    if not s["runs"]:
        return None, "no runs"
    surfaces = textured_surfaces(s)
    if not surfaces:
        return None, "no textured surface with snapshot statistics at hand"
    fig, axes = panels(len(surfaces), width=5.0, height=4.0)
    for ax, surface in zip(axes, surfaces):
        have = stresses_of(s["points"], surface)
        wanted = [x for x in (1.0, 10.0, 100.0) if any(abs(x - h) < 1e-9 * x for h in have)]
        if len(wanted) < 2:
            wanted = sorted({have[0], have[len(have) // 2], have[-1]})
        pts = s["points"]
        common = None  # the densest phi flowing at every chosen stress
        flowing = [{float(pts["phi"][i]) for i in rows(pts, surface=surface, stress=x) if pts["flowing"][i] > 0}
                   for x in wanted]
        if flowing and set.intersection(*flowing):
            common = max(set.intersection(*flowing))
        if common is None:
            ax.set_visible(False)
            continue
        drawn = None  # the last stress drawn: its bins carry the random-pairing prediction
        for k, stress in enumerate(wanted):
            a = seed_mean(s, surface, stress, common, ("contacts/mu_r",))
            if not a:
                continue
            drawn = a["contacts/mu_r"]
            mid = 0.5 * (drawn["bin_lo"] + drawn["bin_hi"])
            mean = drawn["attrs"].get("mean", float("nan"))
            ax.step(mid, drawn["density"], where="mid", color=SURFACE_COLORS[k % len(SURFACE_COLORS)],
                    label=rf"{stress_text(stress)}: $\langle\mu_r^{{ij}}\rangle = {mean:.3f}$")
        if drawn is None:
            ax.set_visible(False)
            continue
        pred_mean = drawn["attrs"].get("predicted_mean", float("nan"))
        ax.plot(0.5 * (drawn["bin_lo"] + drawn["bin_hi"]), drawn["predicted"], color="0.2", ls="--",
                label=rf"random pairing: $\langle\mu_r^{{ij}}\rangle = {pred_mean:.3f}$")
        ax.set_xlabel(r"$\mu_r^{ij}$ at contacts")
        ax.set_ylabel("probability density")
        ax.set_title(rf"{surface_text(surface)}, $\phi = {ts.fmt(common)}$", fontsize=9)
        ax.legend(fontsize=7)
    fig.suptitle("rolling-friction coefficients realised at contacts", fontsize=10)
    fig.tight_layout()
    return fig, None


FIGURES = (
    ("eta_phi", fig_eta_phi),
    ("phi_m", fig_phi_m),
    ("flow_curves", fig_flow_curves),
    ("state_diagram", fig_state_diagram),
    ("matched", fig_matched),
    ("microstructure", fig_microstructure),
    ("distributions", fig_distributions),
    ("contact_friction", fig_contact_friction),
)


def main(argv=None):
    args = ts.parse_plot_args(
        sys.argv[1:] if argv is None else argv, PROG, "Figures (PNG/PDF) of a thicken sweep.",
        "sweep", "directory written by thicken sweep (or its sweep.h5)",
        "directory for the figures (default: the sweep directory)")
    try:
        s = load(args.sweep)
    except InputError as err:
        sys.stderr.write(f"{PROG}: {err}\n")
        return 2
    outdir = args.outdir or os.path.dirname(os.path.abspath(s["path"]))
    if not ts.draw_all(FIGURES, s, outdir, "sweep", args, PROG):
        sys.stderr.write(f"{PROG}: {args.sweep}: nothing to plot\n")
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
