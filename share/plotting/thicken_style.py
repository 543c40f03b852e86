#!/usr/bin/python3
"""Shared style and helpers for the figures of thicken run files.

Run the plotting scripts with Debian's /usr/bin/python3 (numpy, h5py and matplotlib from
the python3-numpy, python3-h5py and python3-matplotlib packages); another python3 first on
PATH may lack them. Importing this module selects matplotlib's Agg backend (no display).

Units are those of docs/file-format.md: length a_s, time t0 = 6 pi eta0 a_s^2/F0, stresses
(per length) in sigma0 = F0/(6 pi a_s) (sigma~ = sigma/sigma0, so eta_r = sigma~/gamma-dot~),
viscosities in eta0 l_z. Run files are read with share/python/thicken_reader.py, which
converts the stresses of files written before that unit (in F0/a_s).
"""

import logging
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")  # before pyplot: files only, never a window
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import ticker  # noqa: E402

# fontTools (TrueType subsetting for PDF) warns about DejaVu's header dates; not our concern.
logging.getLogger("fontTools").setLevel(logging.ERROR)

# Colour-blind-safe palette (Okabe & Ito) and the roles used across figures.
COLORS = {
    "black": "#000000",
    "orange": "#E69F00",
    "sky": "#56B4E9",
    "green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "purple": "#CC79A7",
    "grey": "#7F7F7F",
}
STEADY_SHADE = "#DDE8F3"  # the steady window

STYLE = {
    "figure.dpi": 100,
    "savefig.dpi": 200,
    "savefig.bbox": "tight",
    "savefig.pad_inches": 0.05,
    "font.size": 10,
    "axes.titlesize": 10,
    "axes.labelsize": 10,
    "legend.fontsize": 8.5,
    "legend.frameon": False,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "xtick.top": True,
    "ytick.right": True,
    "xtick.minor.visible": True,
    "ytick.minor.visible": True,
    "axes.linewidth": 0.8,
    "lines.linewidth": 1.3,
    "lines.markersize": 4,
    "mathtext.fontset": "dejavusans",
    "pdf.fonttype": 42,  # TrueType in PDF: editable text, accepted by journals
    "ps.fonttype": 42,
    "axes.prop_cycle": matplotlib.cycler(
        color=[COLORS[k] for k in ("blue", "vermillion", "green", "orange", "purple", "sky")]
    ),
}


def apply_style():
    """Set the rcParams shared by every thicken figure."""
    matplotlib.rcParams.update(STYLE)


# ---------------------------------------------------------------------------------------
# Reading run files


def text(value):
    """An HDF5 attribute as a Python str (h5py returns bytes for fixed-length strings)."""
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        return text(value[()])
    return str(value)


def attrs(obj):
    """Attributes of an HDF5 object as a dict: strings decoded, numeric scalars as float."""
    out = {}
    for key, value in obj.attrs.items():
        if isinstance(value, (bytes, str)):
            out[key] = text(value)
        elif isinstance(value, np.ndarray) and value.size == 1 and value.dtype.kind in "fiu":
            out[key] = float(value.reshape(-1)[0])
        elif isinstance(value, (np.floating, np.integer, float, int)):
            out[key] = float(value)
        else:
            out[key] = value
    return out


def read_group(group):
    """Every 1-D dataset of an HDF5 group as a float numpy array, by name."""
    out = {}
    for name, obj in group.items():
        if hasattr(obj, "shape"):
            out[name] = np.asarray(obj[()], dtype=float)
    return out


def finite(x):
    """True when x is a finite number."""
    try:
        return x is not None and math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


# ---------------------------------------------------------------------------------------
# Formatting


def fmt(x, digits=3):
    """A number with `digits` significant digits, trailing zeros dropped (0.72, 10, 2.27)."""
    if not finite(x):
        return "n/a"
    s = f"{float(x):.{digits}g}"
    if "e" in s:
        mant, exp = s.split("e")
        s = f"{mant}e{int(exp)}"
    return s.replace("-", "\u2212")  # a minus sign, not a hyphen


def fmt_pm(value, err, digits=3):
    """'value ± err', value rounded to the error's second significant digit when known."""
    if not finite(value):
        return "n/a"
    if not finite(err) or err <= 0:
        return fmt(value, digits)
    exponent = int(math.floor(math.log10(abs(err)))) - 1
    decimals = max(0, -exponent)
    return f"{value:.{decimals}f} ± {err:.{decimals}f}".replace("-", "\u2212")


def state_title(params, analysis=None):
    """The state of a run as one line of mathtext: phi, stress (or rate), friction, N."""
    p = params
    parts = []
    if finite(p.get("phi")):
        parts.append(rf"$\phi = {fmt(p['phi'], 4)}$")
    control = p.get("control", "stress")
    if control == "rate":
        parts.append(rf"$\dot\gamma\,t_0 = {fmt(p.get('shear_rate'))}$ (rate control)")
    elif finite(p.get("stress")):
        parts.append(rf"$\tilde\sigma = {fmt(p['stress'])}$")
    rule = p.get("friction_rule", "min")
    peak = p.get("texture_peak")
    for sym, key in (("s", "mu_s"), ("r", "mu_r")):
        texture = p.get(key + "_texture", "none")
        if texture and texture != "none":
            parts.append(rf"$\mu_{sym}$: {texture} texture (peak {fmt(peak)}, {rule} rule)")
        elif finite(p.get(key)):
            parts.append(rf"$\mu_{sym} = {fmt(p[key])}$")
    if finite(p.get("N")):
        parts.append(rf"$N = {int(round(p['N']))}$")
    line = ",  ".join(parts)
    if analysis is not None:
        state = analysis.get("state", "")
        if state and state != "flowing":
            line += f"  [{state}]"
    return line


# ---------------------------------------------------------------------------------------
# Plotting helpers


def decimate(x, y, max_points=20000):
    """Thin a long curve to about max_points, keeping each bucket's min and max of y.

    Long time series (10^5-10^6 rows) then stay light in vector output while their
    excursions remain visible. Non-finite y are kept where they fall (they break the line).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n = len(x)
    if n <= max_points:
        return x, y
    buckets = max_points // 2
    edges = np.linspace(0, n, buckets + 1).astype(int)
    keep = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        if hi <= lo:
            continue
        seg = y[lo:hi]
        ok = np.isfinite(seg)
        if not ok.any():
            keep.append(lo)
            continue
        idx = np.nonzero(ok)[0]
        i_min = lo + idx[np.argmin(seg[ok])]
        i_max = lo + idx[np.argmax(seg[ok])]
        keep.extend(sorted({i_min, i_max}))
    keep = np.asarray(keep, dtype=int)
    return x[keep], y[keep]


def spans_decades(values, decades=1.5):
    """True when the positive finite values span more than `decades` decades."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v) & (v > 0)]
    if v.size < 2:
        return False
    return math.log10(v.max() / v.min()) > decades


def stairs(ax, lo, hi, density, **kw):
    """A histogram density as a step line over the bins [lo, hi) (bins may be non-uniform).

    Empty or non-finite bins are left out (no drop to zero), so the line also works on a
    log axis.
    """
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    d = np.asarray(density, dtype=float)
    xs, ys = [], []
    for a, b, v in zip(lo, hi, d):
        if np.isfinite(v):
            xs.extend([a, b])
            ys.extend([v, v])
        else:
            xs.append(np.nan)
            ys.append(np.nan)
    return ax.plot(xs, ys, **kw)


def plain_log_ticks(ax, axis="y"):
    """Readable ticks on a log axis that spans less than about a decade and a half.

    matplotlib then labels a single decade with 6x10^1-style minor labels; this puts
    plain-number major ticks at 1, 2, 5 (or finer) times powers of ten instead. Call it once
    the limits are final.
    """
    get_lim = ax.get_ylim if axis == "y" else ax.get_xlim
    set_lim = ax.set_ylim if axis == "y" else ax.set_xlim
    target = ax.yaxis if axis == "y" else ax.xaxis
    lo, hi = sorted(get_lim())
    if lo <= 0 or not math.isfinite(hi) or hi / lo > 10 ** 1.4:
        return
    k0, k1 = int(math.floor(math.log10(lo))) - 1, int(math.ceil(math.log10(hi))) + 1
    for mantissas in ((1, 2, 5), (1, 2, 3, 5, 7), (1, 1.5, 2, 3, 4, 5, 6, 7, 8, 9)):
        ticks = [m * 10.0 ** k for k in range(k0, k1 + 1) for m in mantissas]
        ticks = [t for t in ticks if lo <= t <= hi]
        if len(ticks) >= 3:
            break
    target.set_major_locator(ticker.FixedLocator(ticks))
    target.set_major_formatter(ticker.FuncFormatter(lambda v, _pos: f"{v:g}"))
    target.set_minor_formatter(ticker.NullFormatter())
    set_lim(lo, hi)


def save(fig, outdir, stem, name, formats, written, creator="plot_run.py"):
    """Save `fig` as <outdir>/<stem>.<name>.<fmt> for every format; record the paths."""
    for ext in formats:
        path = os.path.join(outdir, f"{stem}.{name}.{ext}")
        meta = {"Creator": f"thicken share/plotting/{creator}"}
        if ext == "png":
            meta = {"Software": meta["Creator"]}
        fig.savefig(path, format=ext, metadata=meta)
        written.append(path)
    plt.close(fig)


# ---------------------------------------------------------------------------------------
# Command line and the figure loop shared by plot_run.py and plot_sweep.py

FORMATS = ("png", "pdf", "svg", "eps")


def parse_plot_args(argv, prog, description, input_name, input_help, outdir_help):
    """The common command line: <input> [-o outdir] [--format png,pdf] [--dpi 200]."""
    import argparse

    ap = argparse.ArgumentParser(
        prog=prog, description=description,
        epilog="Run with /usr/bin/python3 (Debian's numpy, h5py, matplotlib), or thicken plot.")
    ap.add_argument(input_name, help=input_help)
    ap.add_argument("-o", "--outdir", default=None, help=outdir_help)
    ap.add_argument("--format", default="png,pdf",
                    help="comma-separated formats among %s (default png,pdf)" % ",".join(FORMATS))
    ap.add_argument("--dpi", type=float, default=200, help="resolution of raster output")
    args = ap.parse_args(argv)
    formats = [f.strip().lower().lstrip(".") for f in args.format.split(",") if f.strip()]
    bad = [f for f in formats if f not in FORMATS]
    if bad or not formats:
        ap.error(f"--format: unknown format {','.join(bad) or '(none)'}; choose among "
                 + ",".join(FORMATS))
    args.formats = list(dict.fromkeys(formats))
    return args


def draw_all(figures, data, outdir, stem, args, prog):
    """Draw every (name, make) of `figures` from `data`; print the paths written and the
    figures skipped (make returns (None, why)); returns the paths written."""
    os.makedirs(outdir, exist_ok=True)
    apply_style()
    plt.rcParams["savefig.dpi"] = args.dpi
    written, skipped = [], []
    for name, make in figures:
        fig, why = make(data)
        if fig is None:
            skipped.append(f"{name} ({why})")
            continue
        save(fig, outdir, stem, name, args.formats, written, creator=prog)
    for path in written:
        print(path)
    for item in skipped:
        print(f"{prog}: skipped {item}", file=sys.stderr)
    return written
