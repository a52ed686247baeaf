#!/usr/bin/python3
"""Pictures of a hopper run, as the paper's figures (one command makes all of them).

    tools/plot_hopper.py OUTPUT_DIR [--out FIGURE_DIR] [--label NAME]

From series.csv, particles.pvd and grids.pvd in OUTPUT_DIR, writes into FIGURE_DIR
(default OUTPUT_DIR/figures):
  flow_rate.png         Q(t) through the outlet (Fig. 6)
  outlet_velocity.png   vertical grain velocity at the outlet centre (Fig. 7)
  surface_angle.png     free-surface angle in the hopper against time (Fig. 5)
  side_views.png        the grains at t = 0, 0.17, 0.2, 0.3, 0.4, 0.5, 1.0 s coloured by packing (Fig. 4)
  packing_contours.png  iso-contours of packing fraction at the grid times, y mid-plane (Fig. 8)
  tau_zz_contours.png   iso-contours of tau_zz at the grid times, y mid-plane (Fig. 9)
Uses Debian's python3-matplotlib and python3-numpy.
"""

import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import grainflow_io as gio  # noqa: E402

SIDE_VIEW_TIMES_S = [0.0, 0.17, 0.2, 0.3, 0.4, 0.5, 1.0]


def series_plot(series, column, ylabel, path, title, scale=1.0):
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(series["t_s"], scale * series[column], lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


def side_views(pvd, path):
    times, files = gio.read_pvd(pvd)
    chosen = []
    for t in SIDE_VIEW_TIMES_S:
        k = int(np.argmin([abs(s - t) for s in times]))
        if abs(times[k] - t) < 0.02:
            chosen.append((times[k], files[k]))
    if not chosen:
        return
    fig, axes = plt.subplots(1, len(chosen), figsize=(2.2 * len(chosen), 5.2), sharey=True)
    axes = np.atleast_1d(axes)
    scatter = None
    for ax, (t, f) in zip(axes, chosen):
        p = gio.read_vtu(f)
        x, z = p["position_m"][:, 0] * 1e3, p["position_m"][:, 2] * 1e3
        scatter = ax.scatter(x, z, c=p["packing_fraction"], s=2, cmap="viridis", vmin=0.3, vmax=0.7, lw=0)
        ax.axhline(100, color="k", lw=0.5)
        ax.set_title(f"t = {t:.2f} s", fontsize=9)
        ax.set_xlim(0, 100)
        ax.set_ylim(0, 200)
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm]")
    axes[0].set_ylabel("z [mm]")
    fig.colorbar(scatter, ax=list(axes), label="packing fraction", shrink=0.6)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def contours(grid_pvd, name, label, path, levels):
    times, files = gio.read_pvd(grid_pvd)
    if not files:
        return
    fig, axes = plt.subplots(1, len(files), figsize=(2.6 * len(files), 5.2), sharey=True)
    axes = np.atleast_1d(axes)
    filled = None
    for ax, t, f in zip(axes, times, files):
        arrays, origin, spacing, cells = gio.read_vti(f)
        field = arrays[name][:, cells[1] // 2, :]  # the y mid-plane, (nz, nx)
        x = (origin[0] + spacing[0] * (np.arange(cells[0]) + 0.5)) * 1e3
        z = (origin[2] + spacing[2] * (np.arange(cells[2]) + 0.5)) * 1e3
        filled = ax.contourf(x, z, field, levels=levels, cmap="viridis", extend="both")
        ax.axhline(100, color="k", lw=0.5)
        ax.set_title(f"t = {t:.2f} s", fontsize=9)
        ax.set_ylim(0, 200)
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm]")
    axes[0].set_ylabel("z [mm]")
    fig.colorbar(filled, ax=list(axes), label=label, shrink=0.6)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("output_dir")
    parser.add_argument("--out", default=None, help="figure folder (default OUTPUT_DIR/figures)")
    parser.add_argument("--label", default="", help="added to the titles")
    args = parser.parse_args()
    out = args.out or os.path.join(args.output_dir, "figures")
    os.makedirs(out, exist_ok=True)
    series = gio.read_csv(os.path.join(args.output_dir, "series.csv"))
    label = f" ({args.label})" if args.label else ""
    series_plot(series, "flow_rate_kg_per_s", "Q [g/s]", os.path.join(out, "flow_rate.png"),
                "Flow rate through the outlet, 10 ms windows" + label, 1e3)
    series_plot(series, "outlet_centre_velocity_z_m_per_s", "u_pz [m/s]", os.path.join(out, "outlet_velocity.png"),
                "Vertical grain velocity at the outlet centre" + label)
    series_plot(series, "hopper_surface_angle_deg", "angle [deg]", os.path.join(out, "surface_angle.png"),
                "Free-surface angle in the hopper" + label)
    side_views(os.path.join(args.output_dir, "particles.pvd"), os.path.join(out, "side_views.png"))
    grids = os.path.join(args.output_dir, "grids.pvd")
    if os.path.exists(grids):
        contours(grids, "packing_fraction", "packing fraction", os.path.join(out, "packing_contours.png"),
                 np.linspace(0.3, 0.7, 9))
        contours(grids, "tau_zz_Pa", "tau_zz [Pa]", os.path.join(out, "tau_zz_contours.png"),
                 np.linspace(-2000, 0, 11))
    print(f"figures in {out}")


if __name__ == "__main__":
    main()
