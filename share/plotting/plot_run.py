#!/usr/bin/python3
"""Figures of one analysed thicken run.

    /usr/bin/python3 share/plotting/plot_run.py run1.h5 [-o outdir] [--format png,pdf]

Reads /analysis (written by `thicken analyze run1.h5`), /timeseries and /parameters of the
run file and writes, beside the run file or in outdir, each in every requested format:

    <run>.timeseries.*        shear rate, eta_r and Z, Z_net versus strain, steady window shaded
    <run>.omega_pdf.*         P(omega') on a log axis
    <run>.correlations.*      C_vx, C_vy, C_omega and g (total, per species pair) versus gap h
    <run>.contact_friction.*  PDF of mu_r^ij (and mu_s^ij when textured) with the
                              random-pairing prediction

The file is read with share/python/thicken_reader.py, so stresses are in units of
sigma0 = F0/(6 pi a_s) (eta_r = sigma~/gamma-dot~) also for files written before thicken
stored them in that unit.

Needs numpy, h5py and matplotlib: use Debian's /usr/bin/python3 (packages python3-numpy,
python3-h5py, python3-matplotlib). Definitions: docs/analysis.md; units: docs/file-format.md.
Exit status: 0 when figures were written, 2 for a missing or unreadable file or one without
/analysis (run `thicken analyze` first), 1 for an unexpected error.
"""

import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "python"))  # share/python: the reader

try:
    import numpy as np
    import thicken_reader
    import thicken_style as ts
    from matplotlib import pyplot as plt
    from matplotlib.patches import Patch
except ImportError as err:  # the wrong interpreter is the usual cause
    sys.stderr.write(
        f"plot_run.py: {err}.\n"
        "It needs numpy, h5py and matplotlib: run it with Debian's /usr/bin/python3\n"
        "(apt-get install python3-numpy python3-h5py python3-matplotlib).\n"
    )
    sys.exit(2)

PROG = "plot_run.py"
C = ts.COLORS


class InputError(Exception):
    """A problem with the input file that the user can fix: exit status 2."""


# ---------------------------------------------------------------------------------------
# Reading


def load(path):
    """Everything the figures need from a run file, as plain dicts of numbers and arrays.

    Read through share/python/thicken_reader.py, so stresses are in sigma0 = F0/(6 pi a_s)
    whatever the unit the file stores them in.
    """
    if not os.path.exists(path):
        raise InputError(f"{path}: no such file")
    try:
        f = thicken_reader.open_run(path)
    except OSError as err:
        raise InputError(f"{path}: not a readable HDF5 file ({err})")
    with f:
        an = f.analysis()
        if an is None:
            raise InputError(
                f"{path} has no /analysis: run thicken analyze first "
                f"(thicken analyze {path} -from_strain <steady strain>)"
            )
        run = {"path": path, "stress_unit": f.stress_unit}
        run["params"] = f.parameters
        run["root"] = f.attrs
        run["analysis"] = an.attrs
        run["timeseries"] = f.timeseries()

        def group(name):
            g = an.get(name)
            if not isinstance(g, thicken_reader.Group):
                return {}, {}
            data = {k: np.asarray(v, dtype=float) for k, v in g.items()
                    if not isinstance(v, (thicken_reader.Group, list, str))}
            return data, g.attrs

        run["blocks"], _ = group("rheology")
        run["omega"], run["omega_attrs"] = group("omega_pdf")
        run["corr"], run["corr_attrs"] = group("correlation")
        run["mu_r"], run["mu_r_attrs"] = group("contacts/mu_r")
        run["mu_s"], run["mu_s_attrs"] = group("contacts/mu_s")
    return run


def has_values(*arrays):
    """True when any of the arrays holds a finite value."""
    return any(a is not None and np.size(a) and np.isfinite(a).any() for a in arrays)


# ---------------------------------------------------------------------------------------
# 1. Time series


def shade_steady(ax, a):
    lo, hi = a.get("strain_start"), a.get("strain_end")
    if ts.finite(lo) and ts.finite(hi) and hi > lo:
        ax.axvspan(lo, hi, color=ts.STEADY_SHADE, zorder=0, lw=0)


def mean_line(ax, a, value, err, color, label, band=None):
    """The steady mean as a line over the steady window, with a band (err, or `band`)."""
    lo, hi = a.get("strain_start"), a.get("strain_end")
    if not (ts.finite(value) and ts.finite(lo) and ts.finite(hi)):
        return
    width = band if ts.finite(band) else err
    if ts.finite(width) and width > 0:
        ax.fill_between([lo, hi], value - width, value + width, color=color, alpha=0.18,
                        lw=0, zorder=1)
    ax.plot([lo, hi], [value, value], color=color, lw=1.6, ls="--", label=label, zorder=4)


def fig_timeseries(run):
    t = run["timeseries"]
    a = run["analysis"]
    if "strain" not in t or len(t["strain"]) < 2:
        return None, "no /timeseries rows"
    strain = t["strain"]
    fig, axes = plt.subplots(3, 1, figsize=(6.4, 7.2), sharex=True,
                             gridspec_kw={"height_ratios": [1, 1, 0.8], "hspace": 0.08})
    ax_rate, ax_eta, ax_z = axes

    # shear rate
    shade_steady(ax_rate, a)
    rate = t.get("shear_rate")
    rate_log = False
    if rate is not None:
        x, y = ts.decimate(strain, rate)
        ax_rate.plot(x, y, color=C["blue"], lw=0.8, label=r"$\dot\gamma\,t_0$ (per step)",
                     rasterized=len(x) > 5000)
        positive = np.isfinite(rate) & (rate > 0)
        rate_log = positive.all() and ts.spans_decades(rate)
    # band: the std over time on a linear axis; on a log axis (where mean - std is often
    # below zero) the error bar of the mean instead
    std = a.get("std_shear_rate")
    std_band = not rate_log and ts.finite(std) and std > 0
    mean_line(ax_rate, a, a.get("mean_shear_rate"), a.get("mean_shear_rate_err"),
              C["vermillion"],
              r"$\langle\dot\gamma\rangle t_0 = $" + ts.fmt_pm(a.get("mean_shear_rate"),
                                                               a.get("mean_shear_rate_err"))
              + ("  (band: " if std_band else "  (") + "std over time " + ts.fmt(std) + ")",
              band=std if std_band else None)
    ax_rate.set_ylabel(r"shear rate $\dot\gamma\,t_0$")
    if rate is not None and rate_log:  # limits from the data, not from a band below zero
        ax_rate.set_yscale("log")
        ax_rate.set_ylim(rate.min() / 2, rate.max() * 2)

    # relative viscosity
    shade_steady(ax_eta, a)
    eta = t.get("eta_r")
    if eta is not None:
        eta = np.where(np.isfinite(eta) & (eta > 0), eta, np.nan)  # log axis
        x, y = ts.decimate(strain, eta)
        ax_eta.plot(x, y, color=C["blue"], lw=0.8, label=r"$\eta_r$ (per step)",
                    rasterized=len(x) > 5000)
    b = run["blocks"]
    if has_values(b.get("block_eta_r")):
        first = True
        for lo, hi, v in zip(b["block_strain_lo"], b["block_strain_hi"], b["block_eta_r"]):
            if ts.finite(v) and v > 0:
                ax_eta.plot([lo, hi], [v, v], color=C["green"], lw=2.2, solid_capstyle="butt",
                            label="block means (error bar)" if first else None, zorder=3)
                first = False
    mean_line(ax_eta, a, a.get("eta_r"), a.get("eta_r_err"), C["vermillion"],
              r"$\eta_r = \langle\tilde\sigma_{xy}\rangle/\langle\tilde{\dot\gamma}\rangle = $"
              + ts.fmt_pm(a.get("eta_r"), a.get("eta_r_err")))
    if has_values(eta):
        ax_eta.set_yscale("log")
        ts.plain_log_ticks(ax_eta)
    ax_eta.set_ylabel(r"$\eta_r = \tilde\sigma_{xy}/\tilde{\dot\gamma}$")

    # contacts
    shade_steady(ax_z, a)
    for key, color, label in (("z", C["grey"], r"$Z$ = 2 contacts / $N$"),
                              ("z_net", C["blue"], r"$Z_{net}$ (particles with contacts)")):
        if key in t:
            x, y = ts.decimate(strain, t[key])
            ax_z.plot(x, y, color=color, lw=0.8, label=label, rasterized=len(x) > 5000)
    mean_line(ax_z, a, a.get("z_net"), a.get("z_net_err"), C["vermillion"],
              r"$\langle Z_{net}\rangle = $" + ts.fmt_pm(a.get("z_net"), a.get("z_net_err")))
    ax_z.set_ylabel("contacts per particle")
    ax_z.set_xlabel(r"strain $\gamma$")
    ax_z.set_xlim(strain[0], strain[-1])

    steady = Patch(facecolor=ts.STEADY_SHADE, edgecolor="0.55", lw=0.6,
                   label=r"steady window $\gamma \geq " + ts.fmt(a.get("from_strain")) + "$")
    for ax in axes:
        handles, labels = ax.get_legend_handles_labels()
        if ax is ax_rate:
            handles.append(steady)
            labels.append(steady.get_label())
        ax.legend(handles, labels, loc="best", ncol=1)
    ax_rate.set_title(ts.state_title(run["params"], a), fontsize=9.5)
    blocks = int(a["blocks"]) if ts.finite(a.get("blocks")) else "the"
    note = [r"time in $t_0 = 6\pi\eta_0 a_s^2/F_0$ ($\tilde{\dot\gamma} = \dot\gamma t_0$), "
            r"stress in $\sigma_0 = F_0/(6\pi a_s)$ ($\tilde\sigma = \sigma/\sigma_0$)",
            f"bands: error bar of the mean ({blocks} blocks of equal strain), "
            r"for $\dot\gamma$ on a linear axis its std over time"]
    if ts.finite(a.get("mu_macro")):
        note.append(r"steady macroscopic friction $\mu = \Sigma_{xy}/P = $"
                    + ts.fmt_pm(a.get("mu_macro"), a.get("mu_macro_err"))
                    + r",  $P = $" + ts.fmt(a.get("pressure")))
    fig.text(0.5, 0.035, "\n".join(note), ha="center", va="top", fontsize=8, color="0.3")
    return fig, None


# ---------------------------------------------------------------------------------------
# 2. P(omega')


def fig_omega_pdf(run):
    o = run["omega"]
    oa = run["omega_attrs"]
    a = run["analysis"]
    if not ("density" in o and np.any(o.get("counts", np.zeros(1)) > 0)):
        return None, "no omega' samples (no steady snapshots with velocities)"
    lo, hi, dens = o["bin_lo"], o["bin_hi"], o["density"]
    fig, ax = plt.subplots(figsize=(6.0, 4.4))
    shown = np.where(dens > 0, dens, np.nan)
    positive = dens[dens > 0]
    top = positive.max() * 12  # headroom for the legend and the numbers
    bottom = min(positive.min() / 4, top / 1e3)
    edges = np.r_[lo, hi[-1]]
    ax.stairs(np.where(dens > 0, dens, bottom), edges, baseline=bottom, fill=True,
              color=C["blue"], alpha=0.15, lw=0)
    ts.stairs(ax, lo, hi, shown, color=C["blue"], lw=1.4,
              label=rf"measured, {int(oa.get('total', 0))} particle-snapshots")
    T_rot = a.get("T_rot")
    if ts.finite(T_rot) and 0 < T_rot <= max(abs(lo[0]), abs(hi[-1])) ** 2:
        w = np.linspace(lo[0], hi[-1], 400)
        gauss = np.exp(-w * w / (2 * T_rot)) / math.sqrt(2 * math.pi * T_rot)
        ax.plot(w, gauss, color=C["black"], ls=":", lw=1.2,
                label=r"Gaussian, mean 0, variance $T_{rot}$")
    ax.set_yscale("log")
    ax.vlines([0.0], bottom, 1.5 * positive.max(), color=C["grey"], lw=0.8, ls="--")
    ax.vlines([0.5], bottom, 1.5 * positive.max(), color=C["vermillion"], lw=0.8, ls="--")
    ax.set_ylim(bottom, top)
    ax.set_xlim(lo[0], hi[-1])
    ytext = bottom * 1.3
    ax.text(-0.04, ytext, r"$\Omega = \Omega^\infty$ (affine)", color=C["grey"], fontsize=8,
            ha="right", va="bottom", rotation=90)
    ax.text(0.54, ytext, r"$\Omega = 0$ (not rotating)", color=C["vermillion"], fontsize=8,
            ha="left", va="bottom", rotation=90)
    ax.set_xlabel(r"$\omega' = \tilde\Omega/\dot\gamma = (\Omega-\Omega^\infty)/\dot\gamma$,"
                  r"   $\Omega^\infty = -\dot\gamma/2$  ($\hat z$ out of the plane)")
    ax.set_ylabel(r"probability density $P(\omega')$")
    info = [
        r"$T_{rot} = \langle\omega'^2\rangle = $" + ts.fmt_pm(T_rot, a.get("T_rot_err")),
        r"$T_g = $" + ts.fmt_pm(a.get("T_g"), a.get("T_g_err")),
        r"$T_g/T_{rot} = $" + ts.fmt(a.get("T_ratio")),
        f"{int(a.get('snapshots_used', 0))} steady snapshots",
    ]
    outside = a.get("omega_outside_fraction")
    if ts.finite(outside) and outside > 0:
        info.append(f"outside the axis: {ts.fmt(100 * outside)} %")
    ax.text(0.02, 0.97, "\n".join(info), transform=ax.transAxes, ha="left", va="top",
            fontsize=8.5)
    ax.legend(loc="upper right")
    ax.set_title(ts.state_title(run["params"], a), fontsize=9)
    fig.text(0.5, -0.02,
             r"$u^\infty = \dot\gamma y\,\hat x$; papers with $\hat z$ into the plane quote "
             r"$\Omega^\infty = +\dot\gamma/2$ and an $\omega'$ of opposite sign",
             ha="center", va="top", fontsize=8, color="0.3")
    return fig, None


# ---------------------------------------------------------------------------------------
# 3. Correlations by surface gap


def contact_axes(fig, spec):
    """A narrow axis for the contact bin beside the main h axis, sharing its y."""
    ax_c = fig.add_subplot(spec[0])
    ax = fig.add_subplot(spec[1], sharey=ax_c)
    ax_c.set_xlim(-1.2, 1.2)
    ax_c.set_xticks([0])
    ax_c.minorticks_off()
    ax_c.tick_params(axis="x", which="both", top=False)
    ax_c.tick_params(axis="y", which="both", right=False)
    ax.tick_params(axis="y", which="both", left=False, labelleft=False)
    ax_c.spines["right"].set_visible(False)
    ax.spines["left"].set_visible(False)
    # break marks between the two axes
    d = 0.015
    kw = dict(color="k", clip_on=False, lw=0.8)
    for y0 in (0, 1):
        ax_c.plot([1 - 0.1, 1 + 0.1], [y0 - d, y0 + d], transform=ax_c.transAxes, **kw)
        ax.plot([-d, d], [y0 - d, y0 + d], transform=ax.transAxes, **kw)
    return ax_c, ax


def fig_correlations(run):
    c = run["corr"]
    ca = run["corr_attrs"]
    a = run["analysis"]
    if "bin_mid" not in c or not has_values(c.get("g"), c.get("C_vx"), c.get("C_omega")):
        return None, "no pairs in the steady snapshots"
    h_r = ca.get("h_r", run["params"].get("h_r"))
    mid = c["bin_mid"][1:]
    edges = c.get("bin_edges")
    h_max = edges[-1] if edges is not None and len(edges) else c["bin_hi"][-1]

    fig = plt.figure(figsize=(6.6, 7.0))
    outer = fig.add_gridspec(2, 1, hspace=0.42)
    top = outer[0].subgridspec(1, 2, width_ratios=[1.3, 9], wspace=0.04)
    bot = outer[1].subgridspec(1, 2, width_ratios=[1.3, 9], wspace=0.04)
    axc_C, ax_C = contact_axes(fig, top)
    axc_g, ax_g = contact_axes(fig, bot)
    contact_label = "contact\n" + r"$h<h_r$"

    series_C = (("C_vx", r"$C_{vx}$", C["blue"], "o"),
                ("C_vy", r"$C_{vy}$", C["green"], "s"),
                ("C_omega", r"$C_\omega$", C["vermillion"], "^"))
    for k, (key, label, color, marker) in enumerate(series_C):
        v = c.get(key)
        if not has_values(v):
            continue
        axc_C.plot([0.6 * (k - 1)], [v[0]], marker=marker, ms=8, color=color, ls="none",
                   markeredgecolor="k", markeredgewidth=0.6)
        ax_C.plot(mid, v[1:], color=color, marker=marker, ms=2.8, lw=1.1,
                  label=f"{label}   (contact: {ts.fmt(v[0], 2)})")
    for ax in (axc_C, ax_C):
        ax.axhline(0, color=C["grey"], lw=0.7)
    axc_C.set_ylabel("velocity correlation $C(h)$")
    axc_C.set_xticklabels([contact_label])
    ax_C.set_xlim(0, h_max)
    ax_C.set_xlabel(r"surface gap $h/a_s$,  $h = r_{ij} - a_i - a_j$")
    ax_C.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=3, borderaxespad=0.2,
                handlelength=1.6, columnspacing=1.2)

    series_g = (("g", "all pairs", C["black"], "o"),
                ("g_ss", "small–small", C["blue"], "s"),
                ("g_sl", "small–large", C["green"], "D"),
                ("g_ll", "large–large", C["vermillion"], "^"))
    all_g = []
    for k, (key, label, color, marker) in enumerate(series_g):
        v = c.get(key)
        if not has_values(v):
            continue
        all_g.append(v)
        lw = 1.5 if key == "g" else 1.0
        axc_g.plot([0.5 * (k - 1.5)], [v[0]], marker=marker, ms=8 if key == "g" else 6.5, color=color,
                   ls="none", markeredgecolor="k", markeredgewidth=0.6, alpha=0.9)
        ax_g.plot(mid, v[1:], color=color, marker=marker, ms=2.5, lw=lw,
                  label=f"{label}   (contact: {ts.fmt(v[0], 3)})", zorder=3 if key == "g" else 2)
    for ax in (axc_g, ax_g):
        ax.axhline(1, color=C["grey"], lw=0.7)
    if all_g:
        v = np.concatenate(all_g)
        v = v[np.isfinite(v) & (v > 0)]
        if v.size and ts.spans_decades(v):
            axc_g.set_yscale("log")
            axc_g.set_ylim(v.min() / 1.6, v.max() * 1.6)
            ts.plain_log_ticks(axc_g)
    axc_g.set_ylabel("pair correlation $g(h)$")
    axc_g.set_xticklabels([contact_label])
    ax_g.set_xlim(0, h_max)
    ax_g.set_xlabel(r"surface gap $h/a_s$")
    ax_g.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=2, borderaxespad=0.2,
                handlelength=1.6, columnspacing=1.2)
    fig.suptitle(ts.state_title(run["params"], a), fontsize=9.5, y=0.965)
    n_pairs = int(np.nansum(c.get("pairs", [0])))
    note = [r"$C_{vx}(h) = \langle v'_{x,i} v'_{x,j}\rangle_h/\langle v_x'^2\rangle$, "
            r"$C_\omega(h) = \langle\omega'_i\omega'_j\rangle_h/\langle\omega'^2\rangle$, "
            r"$v' = \tilde U/(\dot\gamma a_s)$, $\omega' = \tilde\Omega/\dot\gamma$; "
            r"$g(h)$: pairs / ideal-gas count"]
    contact = "contact bin: h < h_r"
    if ts.finite(h_r):
        contact = rf"contact bin: $h < h_r = {ts.fmt(h_r)}\,a_s$"
    note.append(f"{contact} (overlaps included); {n_pairs} pairs in "
                f"{int(a.get('snapshots_used', 0))} steady snapshots")
    fig.text(0.5, 0.035, "\n".join(note), ha="center", va="top", fontsize=8, color="0.3")
    return fig, None


# ---------------------------------------------------------------------------------------
# 4. Contact friction


def friction_panel(ax, data, at, sym, params):
    """PDF of mu_sym^ij with the random-pairing prediction (or the uniform value)."""
    n = int(at.get("contacts", 0) or 0)
    texture = at.get("texture", params.get(f"mu_{sym}_texture", "none"))
    rule = params.get("friction_rule", "min")
    ax.set_xlabel(rf"$\mu_{sym}^{{ij}}$ realised at the contact")
    ax.set_ylabel(rf"probability density of $\mu_{sym}^{{ij}}$")
    if n == 0 or "density" not in data:
        ax.text(0.5, 0.5, "no contacts in the steady window", transform=ax.transAxes,
                ha="center", va="center")
        return
    lo, hi, dens = data["bin_lo"], data["bin_hi"], data["density"]
    edges = np.r_[lo, hi[-1]]
    ax.stairs(np.nan_to_num(dens), edges, fill=True, color=C["blue"], alpha=0.25, lw=0,
              label=f"measured, {n} contacts")
    ax.stairs(np.nan_to_num(dens), edges, color=C["blue"], lw=1.3)
    pred = data.get("predicted")
    mean_pred = at.get("predicted_mean")
    textured = texture != "none"
    if textured and has_values(pred):
        ax.plot(0.5 * (lo + hi), pred, color=C["black"], lw=1.4, ls="--",
                label=f"random pairing ({rule} rule)")
    mean = at.get("mean")
    if ts.finite(mean):
        ax.axvline(mean, color=C["blue"], lw=1.2, ls="-",
                   label=rf"measured mean $\langle\mu_{sym}\rangle = $" + ts.fmt(mean))
    if ts.finite(mean_pred):
        what = "random-pairing mean" if textured else rf"uniform $\mu_{sym}$ (no texture)"
        ax.axvline(mean_pred, color=C["black"], lw=1.2, ls=":",
                   label=f"{what} = " + ts.fmt(mean_pred))
    ymax = np.nanmax(np.r_[dens, pred if has_values(pred) else []])
    ax.set_xlim(edges[0], edges[-1])
    ax.set_ylim(0, 1.35 * ymax if ts.finite(ymax) and ymax > 0 else 1)
    outside = (at.get("below", 0) or 0) + (at.get("above", 0) or 0)
    if outside > 0:
        ax.text(0.98, 0.6, f"{int(outside)} contacts outside the axis", transform=ax.transAxes,
                ha="right", fontsize=8)
    ax.legend(loc="upper right")
    title = (f"{texture} texture" if texture != "none" else "uniform")
    ax.set_title(rf"$\mu_{sym}$: {title}", fontsize=9)


def fig_friction(run):
    a = run["analysis"]
    p = run["params"]
    panels = [("r", run["mu_r"], run["mu_r_attrs"])]
    mu_s_texture = run["mu_s_attrs"].get("texture", p.get("mu_s_texture", "none"))
    if mu_s_texture != "none":
        panels.append(("s", run["mu_s"], run["mu_s_attrs"]))
    if not run["mu_r_attrs"]:
        return None, "no /analysis/contacts"
    if not any((at.get("contacts", 0) or 0) > 0 for _, _, at in panels):
        return None, "no contacts in the steady snapshots"
    textured = any(at.get("texture", "none") != "none" for _, _, at in panels)
    fig, axes = plt.subplots(1, len(panels), figsize=(5.6 * len(panels), 4.2), squeeze=False)
    for ax, (sym, data, at) in zip(axes[0], panels):
        friction_panel(ax, data, at, sym, p)
    fig.suptitle(ts.state_title(p, a), fontsize=9.5, y=0.995)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    if not textured:
        return fig, None
    fig.text(0.5, 0.0,
             "random pairing: both surfaces at independent uniform angles θ,\n"
             r"$\mu^{(i)} = \mathrm{peak}\cdot\frac{1}{2}[\sin 4\theta + 1]$, combined by the "
             f"run's {p.get('friction_rule', 'min')} rule (model.md §5)",
             ha="center", va="top", fontsize=8, color="0.3")
    return fig, None


# ---------------------------------------------------------------------------------------


FIGURES = (
    ("timeseries", fig_timeseries),
    ("omega_pdf", fig_omega_pdf),
    ("correlations", fig_correlations),
    ("contact_friction", fig_friction),
)


def main(argv=None):
    args = ts.parse_plot_args(
        sys.argv[1:] if argv is None else argv, PROG,
        "Figures (PNG/PDF) of one run file analysed by `thicken analyze`.", "run",
        "run file <output>.h5 with /analysis",
        "directory for the figures (default: the run file's directory)")
    try:
        run = load(args.run)
    except InputError as err:
        sys.stderr.write(f"{PROG}: {err}\n")
        return 2
    outdir = args.outdir or os.path.dirname(os.path.abspath(args.run))
    stem = os.path.basename(args.run)
    if stem.endswith(".h5"):
        stem = stem[:-3]
    if not ts.draw_all(FIGURES, run, outdir, stem, args, PROG):
        a = run["analysis"]
        sys.stderr.write(f"{PROG}: {args.run}: nothing to plot (analysis state "
                         f"'{a.get('state', '?')}', {int(a.get('snapshots_used', 0) or 0)} "
                         f"steady snapshots, from_strain {ts.fmt(a.get('from_strain'))})\n")
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
