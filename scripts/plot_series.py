#!/usr/bin/env python3
"""Plot a run's time series (series.csv) against simulated time, one panel per column.

    python3 scripts/plot_series.py RUN_DIR|series.csv [COLUMN ...] [-o FILE.png] [--list]

Without columns: the kinetic energy, the largest |rho - rho0|/rho0, the fluid particle count,
the injected and removed volumes when the run has any, and with a porous matrix the water
balance's parts and drift. A column may be a prefix glob (`momentum_*`, `water_*`): its
matches of one unit share a panel (`water_*`: the volumes in one, the dimensionless
`water_drift` in another). The PNG goes to RUN_DIR/series.png (or -o FILE). `--list`
prints the columns (a closed stdout, as in `--list | head`, ends it quietly, exit code 0).
Needs matplotlib (Debian: python3-matplotlib, which scripts/install-deps.sh installs).
Exit code 2 on a missing file or an unknown column, naming it.
"""
import argparse
import csv
import fnmatch
import os
import sys

DEFAULT = [["kinetic_energy"], ["max_density_deviation"], ["n_fluid"],
           ["injected_volume", "requested_volume", "removed_volume"],
           ["water_fluid", "water_matrix", "water_removed", "water_boundary_in", "water_carried"], ["water_drift"]]
UNITS = {"time": "s", "dt": "s", "kinetic_energy": "J", "total_mass": "kg",
         "max_speed": "m/s", "injected_volume": "m^3", "requested_volume": "m^3",
         "removed_volume": "m^3", "water_fluid": "m^3", "water_matrix": "m^3",
         "water_boundary_in": "m^3", "water_removed": "m^3", "water_carried": "m^3",
         "buffered_volume": "m^3", "momentum_x": "kg m/s", "momentum_y": "kg m/s", "momentum_z": "kg m/s"}


def fail(msg):
    print(f"plot_series: {msg}", file=sys.stderr)
    sys.exit(2)


def read_series(path):
    try:
        with open(path, newline="") as f:
            text = f.read()
    except OSError as e:
        fail(f"cannot read '{path}': {e.strerror}")
    rows = list(csv.reader(text.splitlines()))
    # A last line without its newline was cut while written (a kill, a full disk): the
    # engine's own reader skips it too.
    if text and not text.endswith("\n") and len(rows) > 1:
        print(f"plot_series: warning: '{path}': its last line is cut (written when the run stopped); "
              "left out", file=sys.stderr)
        rows.pop()
    if len(rows) < 2:
        fail(f"'{path}': no rows (the run wrote none yet, or output.series_every = 0)")
    header = rows[0]
    if "time" not in header:
        fail(f"'{path}': no 'time' column (not a pfsph series.csv?)")
    cols = {name: [] for name in header}
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            fail(f"'{path}':{line}: {len(row)} values, the header has {len(header)}")
        for name, v in zip(header, row):
            try:
                cols[name].append(float(v))
            except ValueError:
                fail(f"'{path}':{line}: column '{name}': '{v}' is not a number")
    return header, cols


def panels_of(requested, header, cols):
    if not requested:  # the defaults that the run has and that are not all zero
        out = []
        porous = any(v != 0 for v in cols.get("water_matrix", []))
        for group in DEFAULT:
            if group[0].startswith("water_") and not porous:
                continue  # (the balance's parts: runs with a porous matrix)
            kept = [c for c in group if c in cols and any(v != 0 for v in cols[c])]
            if kept:
                out.append(kept)
        return out
    out = []
    for r in requested:
        names = [c for c in header if fnmatch.fnmatchcase(c, r)] if any(ch in r for ch in "*?[") else [r]
        missing = [c for c in names if c not in cols]
        if not names or missing:
            fail(f"no column '{r}' in series.csv; it has: {', '.join(header)}")
        # (a glob's matches share a panel by unit: water_drift, dimensionless, is not drawn
        # on the m^3 axis of the balance's parts)
        by_unit = {}
        for c in names:
            by_unit.setdefault(UNITS.get(c, ""), []).append(c)
        out.extend(by_unit.values())
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("source", help="a run directory (its series.csv) or a series.csv file")
    ap.add_argument("columns", nargs="*", help="columns to plot (globs allowed), one panel each")
    ap.add_argument("-o", "--output", help="PNG file (default: series.png beside series.csv)")
    ap.add_argument("--list", action="store_true", help="print the columns and exit")
    a = ap.parse_args()
    path = os.path.join(a.source, "series.csv") if os.path.isdir(a.source) else a.source
    header, cols = read_series(path)
    if a.list:
        print("\n".join(header))
        return
    panels = panels_of(a.columns, header, cols)
    if not panels:
        fail(f"'{path}': every default column is zero; name the columns to plot")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        # (the first python3 on PATH may be another installation, e.g. a pyenv shim, without
        # Debian's packages: the Debian one is tried before giving up)
        alt = "/usr/bin/python3"
        if os.environ.get("PFSPH_PLOT_REEXEC") != "1" and os.path.exists(alt) and os.path.realpath(sys.executable) != os.path.realpath(alt):
            os.environ["PFSPH_PLOT_REEXEC"] = "1"
            os.execv(alt, [alt, os.path.abspath(__file__)] + sys.argv[1:])
        fail("matplotlib is missing (apt-get install python3-matplotlib, or scripts/install-deps.sh)")
    out = a.output or os.path.join(os.path.dirname(os.path.abspath(path)), "series.png")
    if os.path.isdir(out):
        fail(f"-o {out}: a directory; give a file name (FILE.png)")
    if not os.path.isdir(os.path.dirname(os.path.abspath(out))):
        fail(f"-o {out}: the directory {os.path.dirname(os.path.abspath(out))} does not exist")
    if not out.lower().endswith(".png"):
        fail(f"-o {out}: expected a .png file name (the plot is written as PNG)")
    fig, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(7, 1.9 * len(panels) + 0.6), squeeze=False)
    t = cols["time"]
    for ax, names in zip(axes[:, 0], panels):
        for c in names:
            ax.plot(t, cols[c], label=c, lw=1.2)
        units = {UNITS.get(c, "") for c in names}
        label = names[0] if len(names) == 1 else ""
        unit = units.pop() if len(units) == 1 else ""
        ax.set_ylabel(f"{label} ({unit})" if label and unit else (label or unit), fontsize=8)
        if len(names) > 1:
            ax.legend(fontsize=7, loc="best")
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(os.path.relpath(path), fontsize=9)
    fig.tight_layout()
    tmp = out + ".tmp.png"  # (written whole, then renamed: an interrupted plot leaves no half file)
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, out)
    print(f"plot_series: {len(panels)} panel{'' if len(panels) == 1 else 's'} of {len(t)} rows -> {out}")


if __name__ == "__main__":
    try:
        main()
        sys.stdout.flush()
    except BrokenPipeError:
        # (stdout closed by its reader, e.g. `--list | head`: nothing more to say; stdout goes to
        # /dev/null so that the interpreter's own flush at exit does not report it again)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        sys.exit(0)
