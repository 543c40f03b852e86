"""Read thicken run files (<output>.h5) into plain Python values and numpy arrays.

    import sys; sys.path.insert(0, "<thicken>/share/python")
    import thicken_reader

    with thicken_reader.open_run("r50.h5") as run:
        print(run.parameters["phi"], run.parameters["stress"], run.attrs["state"])
        ts = run.timeseries()                   # dict: column -> 1-D array, equal lengths
        eta = ts["stress_xy"] / ts["shear_rate"]  # eta_r = sigma~/gamma-dot~ (== ts["eta_r"])
        last = run.snapshot()                   # the last snapshot; or index=k, strain=g
        for snap in run.snapshots():            # in strain order
            ...

Needs numpy and h5py only (Debian: /usr/bin/python3 with python3-numpy, python3-h5py).
The layout is docs/file-format.md.

Stress unit. Every stress the reader returns is in units of sigma0 = F0/(6 pi a_s), in which
eta_r = stress/shear_rate (shear rate in 1/t0). Files written since thicken stored stresses
in that unit carry the numeric attribute /parameters/sigma0 (= 1/(6 pi), sigma0 in F0/a_s)
and the text /parameters/stress_unit; they are returned as stored. Older files lack them and
store stresses in F0/a_s: the reader multiplies the `stress` parameter, the stress columns of
/timeseries (STRESS_COLUMNS) and, when /analysis does not name its own unit, the stress
attributes of /analysis by 6 pi, and sets `legacy_stress_unit`.
"""

import math
import os

import h5py
import numpy as np

__all__ = [
    "open_run", "Run", "Group", "SIGMA0", "STRESS_UNIT", "LEGACY_STRESS_FACTOR",
    "STRESS_COLUMNS",
]

SIGMA0 = 1.0 / (6.0 * math.pi)
"""The stress unit sigma0 = F0/(6 pi a_s), expressed in the code unit F0/a_s."""

STRESS_UNIT = "sigma0 = F0/(6 pi a_s)"
"""The unit of every stress returned by the reader (the text new files store)."""

LEGACY_STRESS_FACTOR = 6.0 * math.pi
"""A stress in F0/a_s (files without /parameters/sigma0) times this is in sigma0."""

STRESS_COLUMNS = (
    "stress_xy", "stress_solvent", "stress_hydro", "stress_contact", "stress_repulsion",
    "sigma_xx", "sigma_yy", "pressure",
)
"""The /timeseries columns that are stresses (converted from F0/a_s in older files)."""

# Stress attributes of /analysis (steady means and their error bars), converted like the
# columns when a file without sigma0 was analysed by a thicken that wrote no unit there.
_ANALYSIS_STRESSES = ("stress_xy", "particle_shear_stress", "pressure") + STRESS_COLUMNS

# Numeric attributes that count things: returned as int when their value is integral.
_INTEGER_NAMES = {
    "N", "seed", "ranks", "step", "steps", "jam_steps", "timeseries_every", "thicken_pc_lag", "pc_lag",
    "blocks", "intervals", "jammed", "contact_pairs", "corr_bins", "mu_bins", "omega_bins",
    "omega_samples", "snapshots_total", "snapshots_used", "mu_r_contacts", "mu_s_contacts",
    "total", "above", "below", "format_version", "complete",
}
_INTEGER_SUFFIXES = ("_steps", "_count", "_bins", "_samples", "_rows")

# Time-series columns that count things: int64 arrays when every value is integral.
_INTEGER_COLUMNS = (
    "step", "contacts", "sliding_capped", "rolling_capped", "ksp_iterations",
    "ksp_iterations_E", "ksp_iterations_P", "step_rejections",
)


# ---------------------------------------------------------------------------------------
# Conversion of HDF5 values to plain Python


# The units of the numeric parameters, for files written before /parameters/units.
DEFAULT_UNITS = {
    "a_small": "a_s", "a_large": "a_s", "h_r": "a_s", "h_cut": "a_s", "h_min": "a_s", "lambda_D": "a_s",
    "disp_max": "a_s", "pair_skin": "a_s", "stress": "sigma0", "shear_rate": "1/t0", "dt_max": "t0",
    "kn": "F0/a_s^1.5", "overlap_max": "h_r", "checkpoint_every_minutes": "min",
    "thicken_pc_lag_factor_cost": "CG iterations", "pc_lag_factor_cost": "CG iterations", "sigma0": "F0/a_s", "eta0": "F0 t0/a_s^2", "l_z": "a_s",
}


def _is_integer_name(name):
    return name in _INTEGER_NAMES or name.endswith(_INTEGER_SUFFIXES)


def _plain(name, value):
    """An attribute value as str, int, float (or a list of them for array attributes).

    Bytes become str; numeric scalars become float, or int for the counting attributes
    (N, seed, step, ...) when their value is integral.
    """
    if isinstance(value, (bytes, np.bytes_)):
        return bytes(value).decode("utf-8", "replace")
    if isinstance(value, str):
        return str(value)
    if isinstance(value, np.ndarray):
        if value.shape == () or value.size == 1 and value.ndim <= 1 and value.dtype.kind in "fiub":
            return _plain(name, value.reshape(-1)[0] if value.shape else value[()])
        return [_plain(name, v) for v in value.tolist()]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        x = float(value)
        if _is_integer_name(name) and math.isfinite(x) and x == int(x):
            return int(x)
        return x
    return value


def _attributes(obj):
    """The attributes of an HDF5 object as a dict of plain Python values, by name."""
    return {key: _plain(key, value) for key, value in obj.attrs.items()}


def _dataset(obj):
    """A dataset as a numpy array; text datasets as lists of str."""
    data = obj[()]
    if obj.dtype.kind in "SO" or obj.dtype.kind == "U":
        if np.ndim(data) == 0:
            return _plain(obj.name, data)
        return [_plain(obj.name, v) for v in np.asarray(data).ravel().tolist()]
    return np.asarray(data)


def _snapshot_key(name):
    """Sort key of a snapshot group name: numeric ("2" before "10"), others after."""
    try:
        return (0, int(name), "")
    except ValueError:
        return (1, 0, name)


class Group(dict):
    """The datasets and subgroups of an HDF5 group by name, with its attributes in `.attrs`.

    A dict (name -> numpy array, or Group for a subgroup) that also accepts paths:
    g["contacts/mu_r"] is g["contacts"]["mu_r"].
    """

    def __init__(self, items=(), attrs=None):
        super().__init__(items)
        self.attrs = dict(attrs or {})

    def _walk(self, path):
        node = self
        for part in path.strip("/").split("/"):
            node = dict.__getitem__(node, part)
        return node

    def __getitem__(self, key):
        if isinstance(key, str) and "/" in key.strip("/"):
            return self._walk(key)
        return dict.__getitem__(self, key)

    def __contains__(self, key):
        try:
            self[key]
        except (KeyError, TypeError, AttributeError):
            return False
        return True

    def get(self, key, default=None):
        """self[key] (a name or a path) if present, else default."""
        try:
            return self[key]
        except (KeyError, TypeError, AttributeError):
            return default


def _read_group(group):
    out = Group(attrs=_attributes(group))
    for name, obj in group.items():
        out[name] = _read_group(obj) if isinstance(obj, h5py.Group) else _dataset(obj)
    return out


# ---------------------------------------------------------------------------------------
# The run file


class Run:
    """An open thicken run file. Use as a context manager, or call close().

    Attributes read when the file is opened:
      parameters          /parameters as a dict of str, int and float (stress in sigma0)
      attrs               the root attributes (state, state_message, run_id, ...)
      stress_unit         the unit of every stress returned, "sigma0 = F0/(6 pi a_s)"
      legacy_stress_unit  True when the file stores stresses in F0/a_s (no /parameters
                          sigma0) and the reader multiplies them by 6 pi
      parameter_units     the unit of each numeric parameter (/parameters/units; "1":
                          dimensionless); files before it get the units of this version
      provenance          a list, one dict per start of the run (its creation, then each
                          restart): command_line, host, ranks, code_build, options files
                          and their contents (/provenance); [] for older files
      path                the file's path
    """

    def __init__(self, path):
        if not os.path.exists(path):
            raise FileNotFoundError(f"{path}: no such file")
        self.path = path
        self._file = h5py.File(path, "r")
        try:
            raw = self._file["parameters"] if "parameters" in self._file else None
            self.legacy_stress_unit = raw is None or "sigma0" not in raw.attrs
            self.parameters = _attributes(raw) if raw is not None else {}
            if self.legacy_stress_unit:
                if isinstance(self.parameters.get("stress"), (int, float)):
                    self.parameters["stress"] = self.parameters["stress"] * LEGACY_STRESS_FACTOR
                self.stress_unit = STRESS_UNIT
            else:
                self.stress_unit = str(self.parameters.get("stress_unit") or STRESS_UNIT)
            self.attrs = _attributes(self._file)
            units = raw["units"] if raw is not None and "units" in raw else None
            self.parameter_units = _attributes(units) if units is not None else dict(DEFAULT_UNITS)
            prov = self._file["provenance"] if "provenance" in self._file else {}
            self.provenance = [_attributes(prov[k]) for k in sorted(prov, key=int)]
            self._snapshot_names = self._list_snapshots()
        except Exception:
            self._file.close()
            raise

    # -- lifetime ---------------------------------------------------------------------

    def close(self):
        """Close the HDF5 file (idempotent)."""
        if self._file is not None:
            self._file.close()
            self._file = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __repr__(self):
        state = self.attrs.get("state", "?")
        return f"<thicken run {self.path!r}: {state}, {len(self._snapshot_names)} snapshots>"

    @property
    def file(self):
        """The underlying h5py.File (open until close()), for anything not covered here."""
        if self._file is None:
            raise ValueError(f"{self.path}: the run file is closed")
        return self._file

    # -- time series ------------------------------------------------------------------

    def timeseries(self, columns=None):
        """The /timeseries columns as a dict name -> 1-D numpy array, all of one length.

        Ready for pandas: pandas.DataFrame(run.timeseries()). Stress columns (STRESS_COLUMNS)
        are in sigma0 (converted from F0/a_s for older files); counting columns (step,
        contacts, ksp_iterations, ...) are int64 when every value is integral, the others
        float64. `columns` (an iterable of names) restricts the result to those present. A
        column longer than the others (a file read while a step was being appended) is cut
        to the common length. A file without /timeseries (a packing) gives {}.
        """
        if "timeseries" not in self.file:
            return {}
        group = self.file["timeseries"]
        wanted = list(group.keys()) if columns is None else [c for c in columns if c in group]
        out = {}
        for name in wanted:
            obj = group[name]
            if not isinstance(obj, h5py.Dataset) or obj.ndim != 1:
                continue
            out[name] = np.asarray(obj[()], dtype=float)
        if not out:
            return out
        rows = min(len(v) for v in out.values())
        for name, values in out.items():
            values = values[:rows]
            if self.legacy_stress_unit and name in STRESS_COLUMNS:
                values = values * LEGACY_STRESS_FACTOR
            elif name in _INTEGER_COLUMNS and np.all(np.isfinite(values)) \
                    and np.all(values == np.round(values)):
                values = values.astype(np.int64)
            out[name] = values
        return out

    # -- snapshots --------------------------------------------------------------------

    def _list_snapshots(self):
        """Snapshot group names in strain order (numeric name order breaks ties)."""
        if "snapshots" not in self._file:
            return []
        group = self._file["snapshots"]
        names = [n for n in group.keys() if isinstance(group[n], h5py.Group)]
        index = self._file["snapshot_index"].attrs if "snapshot_index" in self._file else {}
        order = [_plain("order", n) for n in index.get("order", [])]
        if order and sorted(order) == sorted(names):  # the index of this version's files
            return order
        names.sort(key=_snapshot_key)

        def strain_of(name):
            s = group[name].attrs.get("strain")
            return float(s) if s is not None else math.nan

        strains = [strain_of(n) for n in names]
        if all(math.isfinite(s) for s in strains):
            order = sorted(range(len(names)), key=lambda i: (strains[i], i))
            names = [names[i] for i in order]
        return names

    def __len__(self):
        """The number of snapshots."""
        return len(self._snapshot_names)

    def snapshot_names(self):
        """The /snapshots group names ("0", "1", ..., "10") in strain order."""
        return list(self._snapshot_names)

    def snapshot_strains(self):
        """The strains of the snapshots as a sorted float numpy array (empty when none)."""
        group = self.file["snapshots"] if self._snapshot_names else None
        return np.asarray([float(group[n].attrs["strain"]) if "strain" in group[n].attrs
                           else math.nan for n in self._snapshot_names], dtype=float)

    def snapshot(self, index=None, strain=None):
        """One snapshot as a dict: its datasets as numpy arrays and its scalar attributes.

        index:  the position in strain order (0 the first, -1 the last; for files written
                by thicken the same as the k of /snapshots/<k>)
        strain: instead, the snapshot whose strain is nearest this value (the earlier one
                on a tie)
        Neither: the last snapshot. Both: ValueError.

        Keys: the per-particle datasets (id, position, radius, orientation, velocity, omega,
        contact_force, contact_count), "contacts" (a dict of the per-contact datasets i, j,
        delta, fn, ft, fr, xi_t, xi_r, mu_s, mu_r), the attributes (strain, time, step as
        int, shear_rate, Lx, Ly, le_offset) and "index" and "name" (the group name).
        Raises LookupError when the file has no snapshots, IndexError for a bad index.
        """
        if index is not None and strain is not None:
            raise ValueError("snapshot(): give index or strain, not both")
        n = len(self._snapshot_names)
        if n == 0:
            raise LookupError(f"{self.path}: no snapshots")
        if strain is not None:
            strains = self.snapshot_strains()
            distance = np.abs(strains - float(strain))
            distance[~np.isfinite(distance)] = np.inf
            position = int(np.argmin(distance))
        elif index is not None:
            position = int(index)
            if position < 0:
                position += n
            if not 0 <= position < n:
                raise IndexError(f"snapshot index {index} out of range ({n} snapshots)")
        else:
            position = n - 1
        return self._read_snapshot(position)

    def _read_snapshot(self, position):
        name = self._snapshot_names[position]
        group = self.file["snapshots"][name]
        out = {}
        for key, obj in group.items():
            if isinstance(obj, h5py.Group):
                out[key] = {k: _dataset(v) for k, v in obj.items() if isinstance(v, h5py.Dataset)}
            else:
                out[key] = _dataset(obj)
        out.update(_attributes(group))
        out["index"] = position
        out["name"] = name
        return out

    def snapshots(self):
        """Iterate over the snapshots in strain order, each as snapshot() returns it."""
        for position in range(len(self._snapshot_names)):
            yield self._read_snapshot(position)

    # -- analysis ---------------------------------------------------------------------

    def analysis(self):
        """/analysis (written by `thicken analyze`) as a Group, or None when absent.

        The Group's .attrs are the steady-state observables (eta_r, mean_shear_rate,
        stress_xy, pressure, mu_macro, z_net, ... with their *_err); its items are the
        subgroups (rheology, omega_pdf, correlation, contacts/mu_r, contacts/mu_s,
        snapshots), each a Group of numpy arrays with its own .attrs. Stresses are in
        sigma0: for a file without /parameters/sigma0 whose /analysis names no
        stress_unit, the stress attributes are multiplied by 6 pi.
        """
        if "analysis" not in self.file:
            return None
        group = _read_group(self.file["analysis"])
        if self.legacy_stress_unit and "stress_unit" not in group.attrs \
                and "sigma0" not in group.attrs:
            for key in list(group.attrs):
                base = key[:-4] if key.endswith("_err") else key
                base = base[4:] if base.startswith("std_") else base
                value = group.attrs[key]
                if base in _ANALYSIS_STRESSES and isinstance(value, (int, float)):
                    group.attrs[key] = value * LEGACY_STRESS_FACTOR
        return group


def open_run(path):
    """Open the run file `path` (<output>.h5 of thicken run, or a pack file) for reading.

    Returns a Run; use it as a context manager (`with open_run(p) as run:`) or close() it.
    Raises FileNotFoundError for a missing file and OSError for one HDF5 cannot read.
    """
    return Run(path)
