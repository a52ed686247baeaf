#!/usr/bin/env python3
"""Rewrite a grainflow case file of the layout before grainflow 0.2 (the domain, faces,
plates and hopper bottom declared by the boundary and air models; the hopper's measurements
in "analysis") into the current one (one "geometry" section for every model; the
measurements as observers), printing what moved.

    tools/migrate_case.py OLD.json > NEW.json      # or --in-place

grainflow itself refuses an old case with exit code 2 and names every key that moved;
this script does the move. The faces that the boundary and the air declared differently
cannot both survive: the boundary's win, and the air's differing treatment is kept as a
per-patch treatment of the air (its "patches"), with a note on stderr.
"""

import argparse
import json
import sys

GRAIN_FACE_TYPES = {"solid": "wall", "free": "symmetry", "periodic": "periodic", "open": "open"}
AIR_FACE_TYPES = {"wall": "wall", "free": "symmetry", "periodic": "periodic", "open": "open"}
AIR_TREATMENT_OF_TYPE = {"wall": "no_slip", "symmetry": "slip", "open": "open"}
FACES = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"]
DEFAULT_FACES = {"x_min": "wall", "x_max": "wall", "y_min": "symmetry", "y_max": "symmetry",
                 "z_min": "wall", "z_max": "open"}


def note(text):
    print(f"migrate_case: {text}", file=sys.stderr)


def migrate(case):
    out = {}
    geometry = dict(case.get("geometry", {}))
    for key, value in case.items():
        if key == "geometry":
            continue
        if key == "domain":
            geometry["domain"] = value
            note("/domain -> /geometry/domain")
        else:
            out[key] = value
    boundary = out.get("boundary", {}).get("parameters", {})
    air = out.get("air", {}).get("parameters", {})
    faces = {}
    for f, t in boundary.pop("faces", {}).items():
        faces[f] = GRAIN_FACE_TYPES[t]
    if faces:
        note("/boundary/parameters/faces -> /geometry/faces")
    air_faces = air.pop("faces", None)
    if air_faces is not None:
        note("/air/parameters/faces -> /geometry/faces")
        for f, t in air_faces.items():
            kind = AIR_FACE_TYPES[t]
            grain = faces.get(f, DEFAULT_FACES[f])
            if f not in faces:
                faces[f] = kind
            elif kind != grain:
                note(f"face {f}: the grains' {grain}, the air's {kind}: kept as the air's treatment")
                air.setdefault("patches", {}).setdefault(f, {})["treatment"] = AIR_TREATMENT_OF_TYPE[kind]
    for f, v in air.pop("wall_velocity_m_per_s", {}).items():
        if any(v):
            air.setdefault("patches", {}).setdefault(f, {})["wall_velocity_m_per_s"] = v
            note(f"/air/parameters/wall_velocity_m_per_s/{f} -> /air/parameters/patches/{f}")
    if faces:
        geometry["faces"] = {f: faces[f] for f in FACES if f in faces}
    for source in (boundary, air):
        if "hopper_bottom" in source:
            geometry["hopper_bottom"] = source.pop("hopper_bottom")
            note("hopper_bottom -> /geometry/hopper_bottom")
    patches = []
    for plate in boundary.pop("plates", []):
        patches.append(plate)
        note(f"/boundary/parameters/plates ({plate['name']}) -> /geometry/patches")
    for k, plate in enumerate(air.pop("plates", [])):
        if not any(p.get("min_m") == plate["min_m"] and p.get("max_m") == plate["max_m"] for p in patches):
            patches.append({"name": f"air_plate_{k}", **plate})
            note(f"/air/parameters/plates/{k} -> /geometry/patches (air_plate_{k}: now a wall for the grains too)")
    if patches:
        geometry["patches"] = patches
    for model in ("boundary", "air"):
        if model in out and out[model].get("parameters") == {}:
            del out[model]["parameters"]
    analysis = out.pop("analysis", None)
    if analysis is not None:
        parameters = dict(analysis)
        outlet = parameters.pop("outlet_wall", "")
        if outlet:
            if outlet != "slit":
                parameters["outlet_patch"] = outlet
            if "interaction_region_x_m" in parameters:
                parameters["interaction_region_m"] = parameters.pop("interaction_region_x_m")
            observer = {"model": "hopper"}
            if parameters:
                observer["parameters"] = parameters
            out["observers"] = out.get("observers", []) + [observer]
            note("/analysis -> /observers [{\"model\": \"hopper\"}] (outlet_wall -> outlet_patch)")
        else:
            note("/analysis without an outlet_wall measured nothing: dropped")
    result = {}
    for key, value in out.items():
        if key == "bed":
            result["geometry"] = geometry
        result[key] = value
    if "geometry" not in result:
        result["geometry"] = geometry
    return result


def dumps(value, indent=0, width=110):
    """JSON as the shipped cases are written: a value on one line where it fits."""
    flat = json.dumps(value)
    if len(flat) + indent <= width or not isinstance(value, (dict, list)) or not value:
        return flat
    pad = " " * (indent + 2)
    if isinstance(value, list):
        items = [pad + dumps(v, indent + 2, width) for v in value]
        return "[\n" + ",\n".join(items) + "\n" + " " * indent + "]"
    items = [pad + json.dumps(k) + ": " + dumps(v, indent + 2, width) for k, v in value.items()]
    return "{\n" + ",\n".join(items) + "\n" + " " * indent + "}"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("case")
    parser.add_argument("--in-place", action="store_true", help="rewrite the file instead of printing")
    args = parser.parse_args()
    with open(args.case) as f:
        case = json.load(f)
    text = dumps(migrate(case)) + "\n"
    if args.in_place:
        with open(args.case, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
