#!/usr/bin/python3
"""Pictures of a hopper run, as the paper's figures (one command makes all of them).

    PYTHONPATH=python tools/plot_hopper.py OUTPUT_DIR [--out FIGURE_DIR] [--label NAME]

From series.csv, particles.pvd and grids.pvd in OUTPUT_DIR, writes into FIGURE_DIR
(default OUTPUT_DIR/figures):
  flow_rate.png         Q(t) through the outlet (Fig. 6)
  outlet_velocity.png   vertical grain velocity at the outlet centre (Fig. 7)
  surface_angle.png     free-surface angle in the hopper against time (Fig. 5)
  side_views.png        the grains at t = 0, 0.17, 0.2, 0.3, 0.4, 0.5, 1.0 s coloured by packing (Fig. 4)
  packing_contours.png  iso-contours of packing fraction at the grid times, y mid-plane (Fig. 8)
  tau_zz_contours.png   iso-contours of tau_zz at the grid times, y mid-plane (Fig. 9)
and, for a run with air (grid files holding the air's fields):
  air_vectors.png       air velocity vectors in the y mid-plane at t = 0.17 and 1.0 s (Fig. 10)
  air_pressure.png      air pressure against z at x = 31 mm and against x at z = 50 mm, t = 0.2 s (Fig. 11)
  velocity_profiles.png vertical grain and air velocity against x, 20 mm above the outlet, t = 0.2 s (Fig. 12)
  interaction.png       S_pz over gravity, 20 mm above the outlet, x = 20-80 mm, against time
--vacuum VACUUM_OUTPUT_DIR adds the vacuum run's Q* to flow_rate.png, its outlet velocity to
outlet_velocity.png and its grain velocity to velocity_profiles.png (Fig. 6, 7, 12).
Uses Debian's python3-matplotlib and python3-numpy, and the package python/grainflow
(PYTHONPATH=python from the repository root, or installed: python/README.md).
"""

import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import grainflow  # noqa: E402

SIDE_VIEW_TIMES_S = [0.0, 0.17, 0.2, 0.3, 0.4, 0.5, 1.0]


OUTLET_HEIGHT_M = 0.1


def series_plot(series, column, ylabel, path, title, scale=1.0, reference=None):
    """One column against time; reference = (label, series) of another run drawn beside it."""
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(series["t_s"], scale * series[column], lw=1, label="this run")
    if reference is not None:
        ax.plot(reference[1]["t_s"], scale * reference[1][column], lw=1, label=reference[0])
        ax.legend()
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


def side_views(pvd, path):
    times, files = grainflow.read_pvd(pvd)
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
        p = grainflow.read_vtu(f)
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
    times, files = grainflow.read_pvd(grid_pvd)
    if not files:
        return
    fig, axes = plt.subplots(1, len(files), figsize=(2.6 * len(files), 5.2), sharey=True)
    axes = np.atleast_1d(axes)
    filled = None
    for ax, t, f in zip(axes, times, files):
        arrays, origin, spacing, cells = grainflow.read_vti(f)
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


def cell_centres_mm(origin, spacing, cells, axis):
    return (origin[axis] + spacing[axis] * (np.arange(cells[axis]) + 0.5)) * 1e3


def air_vectors(grid_pvd, path, times=(0.17, 1.0)):
    chosen = [g for g in (grainflow.grid_at(grid_pvd, t) for t in times) if g is not None and "air_velocity_m_per_s" in g[1]]
    if not chosen:
        return
    fig, axes = plt.subplots(1, len(chosen), figsize=(3.4 * len(chosen), 6), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, (t, arrays, origin, spacing, cells) in zip(axes, chosen):
        u = arrays["air_velocity_m_per_s"][:, cells[1] // 2, :, :]  # (nz, nx, 3), y mid-plane
        x, z = cell_centres_mm(origin, spacing, cells, 0), cell_centres_mm(origin, spacing, cells, 2)
        step = 2  # every second cell, so that the arrows are legible
        X, Z = np.meshgrid(x[::step], z[::step])
        ux, uz = u[::step, ::step, 0], u[::step, ::step, 2]
        speed = np.hypot(ux, uz)
        ax.quiver(X, Z, ux, uz, speed, cmap="viridis", scale=None, width=0.004)
        ax.axhline(OUTLET_HEIGHT_M * 1e3, color="k", lw=0.5)
        ax.set_title(f"air velocity, t = {t:.2f} s (max {speed.max():.2f} m/s)", fontsize=9)
        ax.set_xlim(0, 100)
        ax.set_ylim(0, 200)
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm]")
    axes[0].set_ylabel("z [mm]")
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


def air_pressure(grid_pvd, path, t=0.2, x_m=0.031, z_m=0.05):
    g = grainflow.grid_at(grid_pvd, t)
    if g is None or "air_pressure_Pa" not in g[1]:
        return
    t, arrays, origin, spacing, cells = g
    p = arrays["air_pressure_Pa"][:, cells[1] // 2, :]  # (nz, nx)
    x, z = cell_centres_mm(origin, spacing, cells, 0), cell_centres_mm(origin, spacing, cells, 2)
    i = int(np.argmin(abs(x - x_m * 1e3)))
    k = int(np.argmin(abs(z - z_m * 1e3)))
    fig, (ax_z, ax_x) = plt.subplots(1, 2, figsize=(10, 3.8))
    ax_z.plot(p[:, i], z)
    ax_z.axhline(OUTLET_HEIGHT_M * 1e3, color="k", lw=0.5)
    ax_z.set_xlabel("P - P_ambient [Pa]")
    ax_z.set_ylabel("z [mm]")
    ax_z.set_title(f"x = {x[i]:.1f} mm, t = {t:.2f} s (Fig. 11a)", fontsize=9)
    ax_x.plot(x, p[k, :])
    ax_x.set_xlabel("x [mm]")
    ax_x.set_ylabel("P - P_ambient [Pa]")
    ax_x.set_title(f"z = {z[k]:.1f} mm, t = {t:.2f} s (Fig. 11b)", fontsize=9)
    for ax in (ax_z, ax_x):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


def velocity_profiles(grid_pvd, path, vacuum_grid_pvd=None, t=0.2, above_outlet_m=0.02):
    g = grainflow.grid_at(grid_pvd, t)
    if g is None:
        return
    height_mm = (OUTLET_HEIGHT_M + above_outlet_m) * 1e3

    def profile(grid, name):
        """x [mm] and the y-mean of the z component of `name` in the layer at height_mm."""
        _, arrays, origin, spacing, cells = grid
        z = cell_centres_mm(origin, spacing, cells, 2)
        k = int(np.argmin(abs(z - height_mm)))
        return cell_centres_mm(origin, spacing, cells, 0), arrays[name][k, :, :, 2].mean(axis=0)

    fig, ax = plt.subplots(figsize=(6, 3.8))
    ax.plot(*profile(g, "velocity_m_per_s"), label="grains u_pz")
    if vacuum_grid_pvd and os.path.exists(vacuum_grid_pvd):
        v = grainflow.grid_at(vacuum_grid_pvd, t)
        if v is not None:
            ax.plot(*profile(v, "velocity_m_per_s"), label="grains u_pz* (vacuum)")
    if "air_velocity_m_per_s" in g[1]:
        ax.plot(*profile(g, "air_velocity_m_per_s"), label="air u_z")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("vertical velocity [m/s]")
    ax.set_title(f"z = {height_mm:.0f} mm ({above_outlet_m * 1e3:.0f} mm above the outlet), t = {t:.2f} s (Fig. 12)",
                 fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("output_dir")
    parser.add_argument("--out", default=None, help="figure folder (default OUTPUT_DIR/figures)")
    parser.add_argument("--label", default="", help="added to the titles")
    parser.add_argument("--vacuum", default=None, help="output folder of the vacuum run from the same bed")
    args = parser.parse_args()
    out = args.out or os.path.join(args.output_dir, "figures")
    os.makedirs(out, exist_ok=True)
    series = grainflow.read_csv(os.path.join(args.output_dir, "series.csv"))
    label = f" ({args.label})" if args.label else ""
    vacuum = ("vacuum", grainflow.read_csv(os.path.join(args.vacuum, "series.csv"))) if args.vacuum else None
    series_plot(series, "flow_rate_kg_per_s", "Q [g/s]", os.path.join(out, "flow_rate.png"),
                "Flow rate through the outlet, 10 ms windows" + label, 1e3, vacuum)
    series_plot(series, "outlet_centre_velocity_z_m_per_s", "u_pz [m/s]", os.path.join(out, "outlet_velocity.png"),
                "Vertical grain velocity at the outlet centre" + label, reference=vacuum)
    if "interaction_over_gravity" in series:
        series_plot(series, "interaction_over_gravity", "S_pz / (rho_b g)", os.path.join(out, "interaction.png"),
                    "Drag against gravity, 20 mm above the outlet, x = 20-80 mm" + label)
    series_plot(series, "hopper_surface_angle_deg", "angle [deg]", os.path.join(out, "surface_angle.png"),
                "Free-surface angle in the hopper" + label)
    side_views(os.path.join(args.output_dir, "particles.pvd"), os.path.join(out, "side_views.png"))
    grids = os.path.join(args.output_dir, "grids.pvd")
    if os.path.exists(grids):
        contours(grids, "packing_fraction", "packing fraction", os.path.join(out, "packing_contours.png"),
                 np.linspace(0.3, 0.7, 9))
        contours(grids, "tau_zz_Pa", "tau_zz [Pa]", os.path.join(out, "tau_zz_contours.png"),
                 np.linspace(-2000, 0, 11))
        air_vectors(grids, os.path.join(out, "air_vectors.png"))
        air_pressure(grids, os.path.join(out, "air_pressure.png"))
        velocity_profiles(grids, os.path.join(out, "velocity_profiles.png"),
                          os.path.join(args.vacuum, "grids.pvd") if args.vacuum else None)
    print(f"figures in {out}")


if __name__ == "__main__":
    main()
