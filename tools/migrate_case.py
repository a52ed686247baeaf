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

What it cannot migrate (a number beyond a double's range, an unknown face or face type, a
section of the wrong type) is refused with exit code 2 and the key's JSON pointer, and
nothing is written: what it writes always parses as JSON.
"""

import argparse
import json
import math
import sys

GRAIN_FACE_TYPES = {"solid": "wall", "free": "symmetry", "periodic": "periodic", "open": "open"}
AIR_FACE_TYPES = {"wall": "wall", "free": "symmetry", "periodic": "periodic", "open": "open"}
AIR_TREATMENT_OF_TYPE = {"wall": "no_slip", "symmetry": "slip", "open": "open"}
FACES = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"]
DEFAULT_FACES = {"x_min": "wall", "x_max": "wall", "y_min": "symmetry", "y_max": "symmetry",
                 "z_min": "wall", "z_max": "open"}


def note(text):
    print(f"migrate_case: {text}", file=sys.stderr)


def refuse(text):
    """Stops with exit code 2, grainflow's for bad input, before anything is written."""
    print(f"migrate_case: error: {text}; nothing written", file=sys.stderr)
    sys.exit(2)


class Refusal(Exception):
    """What cannot be migrated: the JSON pointer of the place, what was expected, what was found."""

    def __init__(self, path, expected, found):
        super().__init__(f"{path or '/'}: expected {expected}, found {found}")


class BeyondDouble:
    """A number of the file that a double cannot hold (1e400, NaN, Infinity): kept as its text
    until refused with its path, so that it is never written as Infinity."""

    def __init__(self, text):
        self.text = text


def parse_number(text):
    value = float(text)
    return value if math.isfinite(value) else BeyondDouble(text)


def refuse_beyond_double(value, path=""):
    """Refuses the first number of `value` that a double cannot hold, with its path."""
    if isinstance(value, BeyondDouble):
        raise Refusal(path, "a number within a double's range (magnitude below 1.8e308)", value.text)
    children = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else []
    for key, item in children:
        refuse_beyond_double(item, f"{path}/{str(key).replace('~', '~0').replace('/', '~1')}")


def described(value):
    kind = {dict: "an object", list: "an array", str: "a string", bool: "a boolean", type(None): "null"}
    return f"{kind.get(type(value), 'a number')} {json.dumps(value)[:60]}"


def expect(value, kind, path):
    """`value` when it is of `kind` (dict, list), refused with its path otherwise."""
    if not isinstance(value, kind):
        raise Refusal(path, "an object" if kind is dict else "an array", described(value))
    return value


def section(parent, key, path, kind=dict):
    """parent[key] (empty when absent), refused with its path unless it is of `kind`."""
    return expect(parent.get(key, kind()), kind, f"{path}/{key}")


def lookup(table, key, path):
    """table[key], refused with its path and the keys the table knows otherwise."""
    if not isinstance(key, str) or key not in table:
        raise Refusal(path, "one of " + ", ".join(f'"{k}"' for k in table), described(key))
    return table[key]


def migrate(case):
    expect(case, dict, "")
    out = {}
    geometry = dict(section(case, "geometry", ""))
    for key, value in case.items():
        if key == "geometry":
            continue
        if key == "domain":
            geometry["domain"] = value
            note("/domain -> /geometry/domain")
        else:
            out[key] = value
    boundary = section(section(out, "boundary", ""), "parameters", "/boundary")
    air = section(section(out, "air", ""), "parameters", "/air")
    faces = {}
    for f, t in section(boundary, "faces", "/boundary/parameters").items():
        lookup(DEFAULT_FACES, f, f"/boundary/parameters/faces/{f}")
        faces[f] = lookup(GRAIN_FACE_TYPES, t, f"/boundary/parameters/faces/{f}")
    boundary.pop("faces", None)
    if faces:
        note("/boundary/parameters/faces -> /geometry/faces")
    if "faces" in air:
        note("/air/parameters/faces -> /geometry/faces")
        for f, t in section(air, "faces", "/air/parameters").items():
            grain = faces.get(f, lookup(DEFAULT_FACES, f, f"/air/parameters/faces/{f}"))
            kind = lookup(AIR_FACE_TYPES, t, f"/air/parameters/faces/{f}")
            if f not in faces:
                faces[f] = kind
            elif kind != grain:
                note(f"face {f}: the grains' {grain}, the air's {kind}: kept as the air's treatment")
                air.setdefault("patches", {}).setdefault(f, {})["treatment"] = AIR_TREATMENT_OF_TYPE[kind]
        air.pop("faces")
    for f, v in section(air, "wall_velocity_m_per_s", "/air/parameters").items():
        if any(expect(v, list, f"/air/parameters/wall_velocity_m_per_s/{f}")):
            air.setdefault("patches", {}).setdefault(f, {})["wall_velocity_m_per_s"] = v
            note(f"/air/parameters/wall_velocity_m_per_s/{f} -> /air/parameters/patches/{f}")
    air.pop("wall_velocity_m_per_s", None)
    if faces:
        geometry["faces"] = {f: faces[f] for f in FACES if f in faces}
    for source in (boundary, air):
        if "hopper_bottom" in source:
            geometry["hopper_bottom"] = source.pop("hopper_bottom")
            note("hopper_bottom -> /geometry/hopper_bottom")
    patches = []
    for k, plate in enumerate(section(boundary, "plates", "/boundary/parameters", list)):
        name = expect(plate, dict, f"/boundary/parameters/plates/{k}").get("name")
        if not isinstance(name, str):
            raise Refusal(f"/boundary/parameters/plates/{k}/name", "a string", described(name) if "name" in plate else "nothing")
        patches.append(plate)
        note(f"/boundary/parameters/plates ({name}) -> /geometry/patches")
    boundary.pop("plates", None)
    for k, plate in enumerate(section(air, "plates", "/air/parameters", list)):
        expect(plate, dict, f"/air/parameters/plates/{k}")
        if not any(p.get("min_m") == plate.get("min_m") and p.get("max_m") == plate.get("max_m") for p in patches):
            patches.append({"name": f"air_plate_{k}", **plate})
            note(f"/air/parameters/plates/{k} -> /geometry/patches (air_plate_{k}: now a wall for the grains too)")
    air.pop("plates", None)
    if patches:
        geometry["patches"] = patches
    for model in ("boundary", "air"):
        if model in out and out[model].get("parameters") == {}:
            del out[model]["parameters"]
    analysis = out.pop("analysis", None)
    if analysis is not None:
        parameters = dict(expect(analysis, dict, "/analysis"))
        outlet = parameters.pop("outlet_wall", "")
        if outlet:
            if outlet != "slit":
                parameters["outlet_patch"] = outlet
            if "interaction_region_x_m" in parameters:
                parameters["interaction_region_m"] = parameters.pop("interaction_region_x_m")
            observer = {"model": "hopper"}
            if parameters:
                observer["parameters"] = parameters
            out["observers"] = section(out, "observers", "", list) + [observer]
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
    flat = json.dumps(value, allow_nan=False)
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
    try:
        with open(args.case, encoding="utf-8") as f:
            case = json.load(f, parse_float=parse_number, parse_constant=BeyondDouble)
        refuse_beyond_double(case)
        text = dumps(migrate(case)) + "\n"
        json.loads(text)  # what is written parses, whatever the case held
    except OSError as e:
        refuse(f"{args.case}: cannot be read ({e.strerror})")
    except UnicodeDecodeError as e:
        refuse(f"{args.case}: expected UTF-8 text, found {e.reason} at byte {e.start}")
    except json.JSONDecodeError as e:
        refuse(f"{args.case}:{e.lineno}:{e.colno}: expected valid JSON, found a syntax error ({e.msg})")
    except Refusal as e:
        refuse(f"{args.case}: {e}")
    if args.in_place:
        with open(args.case, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
