#include "case.hpp"

namespace grainflow {

// The schema of a case file: the one place where its keys, units, defaults and ranges
// are declared. Validation, `grainflow schema` and docs/cases.md all come from it.
const nlohmann::ordered_json& case_schema() {
  static const nlohmann::ordered_json schema = nlohmann::ordered_json::parse(R"json(
{
  "type": "object",
  "description": "A grainflow case.",
  "required": ["geometry", "bed"],
  "properties": {
    "description": {"type": "string", "default": "", "description": "Free text, copied to run.json and the log."},
    "plugin_path": {"type": "array", "items": {"type": "string"}, "default": [],
      "description": "Extra folders searched for plugin libraries, relative to the case file."},
    "material": {"type": "object", "description": "The real grains (paper Table 1).", "properties": {
      "particle_diameter_m": {"type": "number", "unit": "m", "default": 2.0e-4, "exclusiveMinimum": 0,
        "description": "Grain diameter Dp."},
      "particle_density_kg_per_m3": {"type": "number", "unit": "kg/m^3", "default": 2500, "exclusiveMinimum": 0, "maximum": 100000,
        "description": "Density of the grain material rho_p."}
    }},
    "refused_constitutive_laws": {"type": "object", "default": {},
      "additionalProperties": {"type": "string", "description": "Keyed by a constitutive plugin's name: why this case cannot give a sound run with that law, and where that was measured. Choosing the law is refused before anything runs; --set refused_constitutive_laws={} runs it anyway."},
      "description": "Constitutive laws (plugin names) this case cannot give a sound run with, each with its reason: choosing one is refused before anything runs. --set refused_constitutive_laws={} runs them anyway."},
    "dimensions": {"type": "integer", "minimum": 2, "maximum": 3, "default": 3,
      "description": "3, or 2 for the plane x-z: one layer of particles on the domain's mid-plane in y, each standing for the whole depth of the slab (2-D kernel, no front and rear faces; docs/model.md section 9). bed.counts[1] must then be 1."},
    "gravity_m_per_s2": {"type": "array", "unit": "m/s^2", "minItems": 3, "maxItems": 3,
      "items": {"type": "number"}, "default": [0, 0, -9.8],
      "description": "Gravitational acceleration g; its direction is the 'vertical' of the constitutive law."},
    "geometry": {"type": "object", "description": "The apparatus, one description for every model: the domain box, its six faces and the named patches inside it (docs/cases.md, geometry). Each model chooses its treatment per patch name, by default the one the patch's type implies.", "required": ["domain"], "properties": {
      "domain": {"type": "object", "description": "The computational box.", "required": ["min_m", "max_m"], "properties": {
        "min_m": {"type": "array", "unit": "m", "minItems": 3, "maxItems": 3, "items": {"type": "number"},
          "description": "Lower corner (x, y, z)."},
        "max_m": {"type": "array", "unit": "m", "minItems": 3, "maxItems": 3, "items": {"type": "number"},
          "description": "Upper corner (x, y, z)."}
      }},
      "faces": {"type": "object", "description": "Type of each face of the domain box, a patch named after the face: wall (solid), symmetry (a plane of symmetry: no friction, the air slips), open (nothing: grains leave, ambient air), periodic (joined to the opposite face, which must be periodic too).", "properties": {
        "x_min": {"type": "string", "enum": ["wall", "symmetry", "open", "periodic"], "default": "wall", "description": "Face x = domain min (side wall)."},
        "x_max": {"type": "string", "enum": ["wall", "symmetry", "open", "periodic"], "default": "wall", "description": "Face x = domain max (side wall)."},
        "y_min": {"type": "string", "enum": ["wall", "symmetry", "open", "periodic"], "default": "symmetry", "description": "Face y = domain min (front; section 3: the slab's faces are planes of symmetry)."},
        "y_max": {"type": "string", "enum": ["wall", "symmetry", "open", "periodic"], "default": "symmetry", "description": "Face y = domain max (rear)."},
        "z_min": {"type": "string", "enum": ["wall", "symmetry", "open", "periodic"], "default": "wall", "description": "Face z = domain min (floor of the bin)."},
        "z_max": {"type": "string", "enum": ["wall", "symmetry", "open", "periodic"], "default": "open", "description": "Face z = domain max (top of the hopper)."}
      }},
      "patches": {"type": "array", "default": [], "description": "Named flat patches inside the domain: an axis-aligned rectangle (min_m and max_m, equal along its normal) or a convex polygon at any orientation (vertices_m).",
        "items": {"type": "object", "required": ["name"], "properties": {
          "name": {"type": "string", "description": "The name models and events refer to (not one of the faces' names)."},
          "type": {"type": "string", "enum": ["wall", "symmetry", "open"], "default": "wall",
            "description": "wall: solid on both sides; symmetry: frictionless on both sides; open: a plane that only measures (mass_flow), solid for no model."},
          "min_m": {"type": "array", "unit": "m", "minItems": 3, "maxItems": 3, "items": {"type": "number"},
            "description": "Rectangle: lower corner; equal to max_m along the normal."},
          "max_m": {"type": "array", "unit": "m", "minItems": 3, "maxItems": 3, "items": {"type": "number"},
            "description": "Rectangle: upper corner."},
          "vertices_m": {"type": "array", "unit": "m", "minItems": 3,
            "items": {"type": "array", "minItems": 3, "maxItems": 3, "items": {"type": "number"}},
            "description": "Polygon: its corners in order, in one plane, convex."},
          "removable": {"type": "boolean", "default": false, "description": "A gate: an event (run.events remove_wall) may remove it, for every model at once."}
        }}},
      "hopper_bottom": {"type": "object", "description": "Generator of the hopper's bottom with a central slit along x, across the whole depth: patches hopper_bottom_left, slit (removable) and hopper_bottom_right.", "properties": {
        "enabled": {"type": "boolean", "default": false, "description": "Add the hopper bottom."},
        "height_m": {"type": "number", "unit": "m", "default": 0.1, "exclusiveMinimum": 0, "description": "z of the slit (paper: 100 mm)."},
        "slit_width_m": {"type": "number", "unit": "m", "default": 0.04, "exclusiveMinimum": 0, "description": "Width of the slit along x (not given by the paper; model-notes: 40 mm)."},
        "slit_centre_x_m": {"type": "number", "unit": "m", "default": 0.05, "description": "x of the slit's centre line (paper: 50 mm)."},
        "wall_angle_from_vertical_deg": {"type": "number", "unit": "deg", "default": 90, "exclusiveMinimum": 0, "maximum": 90,
          "description": "90: the paper's flat bottom, rectangles at height_m. Less: a wedge hopper, the walls hopper_bottom_left and _right rising from the slit's edges at this angle from the vertical to the side walls (or the top)."}
      }}
    }},
    "bed": {"type": "object", "description": "The initial regular lattice of SPH particles, at rest.",
      "required": ["min_m", "counts"], "properties": {
      "min_m": {"type": "array", "unit": "m", "minItems": 3, "maxItems": 3, "items": {"type": "number"},
        "description": "Lower corner of the lattice; particles sit at min_m + (i + 1/2) spacing_m."},
      "counts": {"type": "array", "minItems": 3, "maxItems": 3, "items": {"type": "integer", "minimum": 1, "maximum": 1000000},
        "description": "Particles along x, y and z (Table 1: 60 x 3 x 50)."},
      "spacing_m": {"type": "number", "unit": "m", "default": 1.6667e-3, "exclusiveMinimum": 0,
        "description": "Lattice spacing; the particle mass is m0 = rho_p packing spacing^3 (2-D: rho_p packing spacing^2 times the domain's depth in y)."},
      "packing_fraction": {"type": "number", "unit": "1", "default": 0.6, "exclusiveMinimum": 0, "maximum": 0.74,
        "description": "Initial rho_b/rho_p."},
      "fill_from_m": {"type": "array", "unit": "m", "minItems": 3, "maxItems": 3, "items": {"type": "number"},
        "description": "A seed point: only the lattice points connected to the one nearest it without crossing a wall patch are kept, and none closer than half a spacing to a wall patch (the region a hopper's inclined walls enclose). It must lie inside the lattice, on no wall and on the same side of each as the lattice point nearest it. Absent: the whole lattice, none of whose points may be closer than half a spacing to a wall patch."}
    }},
    "sph": {"type": "object", "description": "The SPH discretisation of the granular continuum (section 2.1).", "properties": {
      "courant_number": {"type": "number", "unit": "1", "default": 0.3, "exclusiveMinimum": 0, "maximum": 1,
        "description": "dt = courant_number min(h / (c + |u|)) with c the constitutive law's wave speed."},
      "force_time_step_factor": {"type": "number", "unit": "1", "default": 0.25, "exclusiveMinimum": 0, "maximum": 1,
        "description": "dt <= force_time_step_factor min(sqrt(h / |du/dt|))."},
      "min_time_step_s": {"type": "number", "unit": "s", "default": 1e-9, "exclusiveMinimum": 0,
        "description": "The shortest time step a run may take: a case whose first step is shorter is refused before anything is written, and a run whose step falls below it (or below 1e-3 of its first) stops with a diagnosis of the particle that sets it. The paper's hopper steps at 1e-6 to 1e-5 s."},
      "artificial_viscosity_alpha": {"type": "number", "unit": "1", "default": 0.1, "minimum": 0,
        "description": "Linear coefficient of Monaghan's artificial viscosity."},
      "artificial_viscosity_beta": {"type": "number", "unit": "1", "default": 0.2, "minimum": 0,
        "description": "Quadratic coefficient of Monaghan's artificial viscosity."},
      "stabilisation": {"type": "string", "enum": ["monaghan", "balsara"],
        "description": "How the method damps its noise and impacts, with the coefficients artificial_viscosity_alpha and _beta: monaghan, Monaghan's artificial viscosity on every approaching pair (the paper's); balsara, the same term times Balsara's switch |div u| / (|div u| + |curl u|), which takes it off smooth shear (docs/model.md section 1, Stabilisation). Absent: the constitutive law's own default (almansi and infinitesimal: monaghan; mu_i, drucker_prager and any law that does not say: balsara)."},
      "integrator": {"type": "string", "enum": ["midpoint_rk2", "leapfrog"], "default": "midpoint_rk2",
        "description": "Time integration: the paper's midpoint Runge-Kutta (two evaluations of the rates per step) or a symplectic leapfrog (one; docs/model.md section 1, time integration)."},
      "deformation_gradient": {"type": "string", "enum": ["half_sphere", "rate_integration"], "default": "rate_integration",
        "description": "F from the paper's half-sphere estimator (Appendix A) or from integrating dF/dt = L F."},
      "half_sphere_radius_factor": {"type": "number", "unit": "1", "default": 1.2, "exclusiveMinimum": 0, "maximum": 2,
        "description": "Radius of the estimator's sphere over h (Appendix A: 1.2)."},
      "velocity_gradient_correction": {"type": "boolean", "default": true,
        "description": "Multiply the SPH velocity gradient by the kernel-gradient correction matrix (exact for linear fields)."},
      "smoothing_length_factor": {"type": "number", "unit": "1", "default": 1.0, "minimum": 1, "maximum": 2,
        "description": "eta in h = eta (m0/rho_b)^(1/d): the paper's h is eta = 1 (section 2.1: 20-60 neighbours in 3-D, about 12 in 2-D); 2-D cases that need a smoother velocity gradient take 1.3-1.5 (docs/model.md section 1, \"Kernel\")."},
      "smoothing_length_min_factor": {"type": "number", "unit": "1", "default": 0.8, "exclusiveMinimum": 0, "maximum": 1,
        "description": "h is kept at or above this times its value in the bed, eta times the lattice spacing."},
      "smoothing_length_max_factor": {"type": "number", "unit": "1", "default": 1.5, "minimum": 1, "maximum": 3,
        "description": "h is kept at or below this times its value in the bed (dilute stream)."},
      "neighbour_skin_factor": {"type": "number", "unit": "1", "default": 0.2, "minimum": 0, "maximum": 1,
        "description": "Verlet skin over the lattice spacing: lists are rebuilt when particles have moved half of it."}
    }},
    "constitutive": {"type": "model", "kind": "constitutive", "default": {"model": "almansi"},
      "description": "Constitutive law of the granular continuum."},
    "boundary": {"type": "model", "kind": "boundary", "default": {"model": "mirror_walls"},
      "description": "Walls and boundaries."},
    "drag": {"type": "model", "kind": "drag", "description": "Drag law between air and grains; absent: none."},
    "air": {"type": "model", "kind": "air", "description": "Air solver; absent: a vacuum."},
    "run": {"type": "object", "description": "What the run does.", "properties": {
      "end_time_s": {"type": "number", "unit": "s", "default": 0, "minimum": 0,
        "description": "Simulated time after settling (t = 0 is the end of settling)."},
      "max_memory_GiB": {"type": "number", "unit": "GiB", "default": 0, "minimum": 0,
        "description": "The most memory the run may need, estimated from the case's sizes before anything is allocated (particles at the measured 3.5 KB each in 3-D and 2.1 KB in 2-D, the neighbour search's and grids' cells); 0: the memory this process may use, the least of the machine's physical memory, its cgroup's limit (a container, a Slurm task's --mem) and its address-space limit (ulimit -v). A case beyond it is refused with the estimate. Raised past that memory, it is honoured as far as the system gives the estimate (allocated once, untouched, before anything is built; else exit code 4)."},
      "threads": {"type": "integer", "unit": "1", "default": 0, "minimum": 0, "maximum": 4096,
        "description": "OpenMP threads; 0: OMP_NUM_THREADS or every core."},
      "seed": {"type": "integer", "unit": "1", "default": 0, "minimum": 0, "maximum": 4294967295,
        "description": "Replicate: 0 the unperturbed initial state, bit for bit; any other value a reproducible perturbation of it (run.perturbation), the same bits on any thread count. Two seeds differ by chance alone."},
      "perturbation": {"type": "object", "description": "What a seed other than 0 perturbs (docs/model.md, \"Replicates\").", "properties": {
        "lattice_jitter_fraction": {"type": "number", "unit": "1", "default": 0.05, "minimum": 0, "maximum": 0.25,
          "description": "Each point of the bed's lattice moved along each axis (in the plane, in 2-D) by up to this fraction of the spacing, uniformly at random, before settling; not applied to a run that starts from a checkpoint."},
        "velocity_m_per_s": {"type": "number", "unit": "m/s", "default": 5.0e-4, "minimum": 0,
          "description": "Each particle's velocity changed at t = 0 (after settling, or on the t = 0 checkpoint it branches from) by up to this along each axis (in the plane, in 2-D), uniformly at random; the default is settling's own threshold, run.settle.max_speed_m_per_s."}
      }},
      "settle": {"type": "object", "description": "Settling of the bed under gravity before t = 0 (section 3).", "properties": {
        "enabled": {"type": "boolean", "default": true, "description": "Settle first."},
        "max_speed_m_per_s": {"type": "number", "unit": "m/s", "default": 5.0e-4, "exclusiveMinimum": 0,
          "description": "Settled when the largest particle speed stays below this for hold_time_s."},
        "hold_time_s": {"type": "number", "unit": "s", "default": 0.005, "minimum": 0,
          "description": "How long the speed must stay below the threshold."},
        "min_time_s": {"type": "number", "unit": "s", "default": 0.005, "minimum": 0,
          "description": "Settling lasts at least this long."},
        "max_time_s": {"type": "number", "unit": "s", "default": 1.0, "exclusiveMinimum": 0,
          "description": "Settling ends at the latest then (see on_timeout)."},
        "on_timeout": {"type": "string", "enum": ["fail", "continue"], "default": "fail",
          "description": "At max_time_s unsettled: stop with an error, or go on with the bed as it is (quick checks)."},
        "damping_time_s": {"type": "number", "unit": "s", "default": 0.002, "minimum": 0,
          "description": "Dynamic relaxation while settling: velocities decay as exp(-t/damping_time_s); 0: none. Off after settling."},
        "checkpoint": {"type": "boolean", "default": true,
          "description": "Write settled.chk in the output folder: other runs start from it with --from."}
      }},
      "events": {"type": "array", "default": [], "description": "Changes at set times; t = 0 is the end of settling.",
        "items": {"type": "object", "required": ["time_s", "remove_wall"], "properties": {
          "time_s": {"type": "number", "unit": "s", "minimum": 0, "description": "When."},
          "remove_wall": {"type": "string", "description": "The name of a removable patch of the geometry (the slit gate: \"slit\"); every model sees it go."}
        }}}
    }},
    "output": {"type": "object", "description": "What the run writes.", "properties": {
      "directory": {"type": "string", "default": "output", "description": "Output folder, relative to the working folder (plugin_path and vacuum_reference are relative to the case file); --out overrides."},
      "series_interval_s": {"type": "number", "unit": "s", "default": 1.0e-3, "exclusiveMinimum": 0,
        "description": "Interval of the rows of series.csv (and settle.csv)."},
      "snapshot_interval_s": {"type": "number", "unit": "s", "default": 0.05, "minimum": 0,
        "description": "Interval of the VTU particle snapshots; 0: first and last only."},
      "force_balance_window_s": {"type": "number", "unit": "s", "default": 0.005, "exclusiveMinimum": 0,
        "description": "The wall force in summary.json is averaged over this last stretch of the run, as a load cell would."},
      "progress_interval_s": {"type": "number", "unit": "s", "default": 5, "exclusiveMinimum": 0,
        "description": "Wall-clock interval of progress log lines when not on a terminal."},
      "snapshot_times_s": {"type": "array", "unit": "s", "default": [], "items": {"type": "number", "minimum": 0},
        "description": "Extra particle snapshots at these times (Fig. 4: 0, 0.17, 0.2, 0.3, 0.4, 0.5, 1.0 s)."},
      "checkpoint_interval_s": {"type": "number", "unit": "s", "default": 0, "minimum": 0,
        "description": "Write checkpoints/t_<time>.chk at this interval; 0: none. final.chk is always written."},
      "grid": {"type": "object", "description": "Particle fields sampled on a uniform grid (the paper's air grid), as VTI.", "properties": {
        "enabled": {"type": "boolean", "default": false, "description": "Write grid files."},
        "cell_size_m": {"type": "number", "unit": "m", "default": 1.25e-3, "exclusiveMinimum": 0,
          "description": "Cell size (Table 1: 1.25 mm); the grid spans the domain."},
        "times_s": {"type": "array", "unit": "s", "default": [], "items": {"type": "number", "minimum": 0},
          "description": "Times of the grid files (Fig. 8, 9: 0, 0.2, 1.0 s)."}
      }}
    }},
    "observers": {"type": "array", "default": [], "description": "Measurements, each an observer plugin with its own columns of series.csv, entry of summary.json and state in checkpoints (docs/plugin-guide.md).",
      "items": {"type": "model", "kind": "observer", "named": true,
        "description": "{\"model\": NAME, \"name\": its name in the outputs (default: the model's), \"parameters\": {...}}"}}
  }
}
)json");
  return schema;
}

}  // namespace grainflow
