#!/usr/bin/python3
"""A study's results as one table: a row per metric, a column per variant (docs/validation.md).

    PYTHONPATH=python tools/study_table.py STUDY.json STUDY_FOLDER \
        [--ratio LABEL SUMMARY_KEY AXIS=VALUE [REFERENCE BAND]] [--ratio-from STUDY.json FOLDER]
        [--band-only ROW AXIS=VALUE] [--variants-as-rows] [--against STUDY.json FOLDER] [--into FILE]

Reads the study file (its axes and metrics, with the references and bands it gives) and the
folder's study.csv (`grainflow study STUDY.json` or `--report` writes it). Every cell is the
mean over the variant's finished replicates (status done), its standard error (sample
standard deviation over sqrt(n)) and n; a mean outside the reference's band is in bold.

`--ratio` adds a row of a metric over two variants: the mean of SUMMARY_KEY in the variant
AXIS=VALUE over its mean in each column's variant, with the standard error of the ratio to
first order, (r SE)^2 = r^2 ((SE_a / a)^2 + (SE_b / b)^2). The paper's peak ratio Q*/Q is
`--ratio "peak ratio Q*/Q" hopper.peak_flow_rate_kg_per_s gas=vacuum 1.5 0.3`. With
`--ratio-from STUDY.json FOLDER` the ratios' AXIS=VALUE names a variant of that other study,
read from its folder: the air ablation's columns are all in air and take the vacuum's peak from
the paper study. `--variants-as-rows` turns the table: a row per variant (the paper's
references in the first), a column per metric, for a study of many variants.

`--against STUDY.json FOLDER` adds a second table: each metric's mean against the same
variant's in that other study (another binary, rank count or setting run on the same variants:
issue 34's replicates after a speed-up, issue 35's study on 2 ranks), as the difference and in
units of its standard error, sqrt(SE^2 + SE_other^2); where this study has one run of a
variant its own SE is taken as the other's standard deviation (one run scatters as one of
theirs). A difference beyond two standard errors is in bold.

AXIS=VALUE may name several axes, comma-separated (`floor=mu0.3,recompaction=off`); it must
name one variant. `--band-only ROW AXIS=VALUE` lets a row's band (a metric's name, or a ratio's
label) mark that variant alone, where the paper gives the reference for one gas. Lengths (unit
m) are shown in mm, speeds (m/s) in mm/s. The metrics' reference_source follow the table. `--into FILE` replaces the lines between `<!-- study_table: STUDY_NAME -->`
(the study file's name without .json) and `<!-- end study_table -->` in FILE by the table, so
that a report keeps its prose and takes its numbers from the runs; without it the table goes
to standard output.
"""

import argparse
import csv
import json
import math
import os
import pathlib
import statistics
import sys


def mean_and_error(values):
    """(mean, standard error of the mean, n) of a list of floats; the error is None for n < 2."""
    n = len(values)
    if n == 0:
        return None, None, 0
    mean = statistics.fmean(values)
    error = statistics.stdev(values) / math.sqrt(n) if n > 1 else None
    return mean, error, n


def decimals_for(mean, error):
    """Decimals that show the error to two significant figures, the mean to at most four."""
    at_most = 3 - math.floor(math.log10(abs(mean))) if mean else 2
    if not error:
        return max(0, at_most)
    return max(0, min(1 - math.floor(math.log10(error)), at_most))


def cell(mean, error, n, reference=None, band=None):
    if n == 0 or mean is None:
        return "-"
    digits = decimals_for(mean, error)
    text = f"{mean:.{digits}f}" + (f" +- {error:.{digits}f}" if error is not None else "") + f" ({n})"
    outside = reference is not None and band is not None and abs(mean - reference) > band
    return f"**{text}**" if outside else text


def number(text):
    try:
        value = float(text)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def read_variants(study, csv_path):
    """{variant label: [row, ...]} of the finished runs, variants in the study's order."""
    axes = [axis["name"] for axis in study.get("axes", [])]
    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(f))
    variants = {}
    for row in rows:
        label = ", ".join(f"{axis}={row[axis]}" for axis in axes) or "base"
        variants.setdefault(label, [])
        if row["status"] == "done":
            variants[label].append(row)
    return variants


def column(rows, key, scale=1.0):
    values = [number(row.get(key, "")) for row in rows]
    return [scale * v for v in values if v is not None]


def display_unit(unit):
    """(unit shown, factor): lengths in mm and speeds in mm/s, as the hopper's widths and creep are read."""
    return {"m": ("mm", 1e3), "m/s": ("mm/s", 1e3)}.get(unit, (unit, 1.0))


def variant_matcher(spec, labels, what):
    """The one variant label that AXIS=VALUE[,AXIS=VALUE...] names."""
    wanted = {part.strip() for part in spec.split(",")}
    matches = [v for v in labels if wanted <= set(v.split(", "))]
    if len(matches) != 1:
        sys.exit(f"{what}: {spec!r} names {len(matches)} variants of {labels}, expected one")
    return matches[0]


def reference_text(reference, band):
    if reference is None:
        return ""
    return f"{reference:g}" + (f" +- {band:g}" if band is not None else "")


def parse_ratios(raw):
    ratios = []
    for words in raw or []:
        if len(words) not in (3, 5):
            sys.exit(f"--ratio takes LABEL SUMMARY_KEY AXIS=VALUE [REFERENCE BAND], found {len(words)} words: {words}")
        label, key, numerator = words[:3]
        reference, band = (float(words[3]), float(words[4])) if len(words) == 5 else (None, None)
        ratios.append((label, key, numerator, reference, band))
    return ratios


def banded(name, label, band_only, labels):
    """Whether the band of the row `name` marks the variant `label` (--band-only)."""
    if name not in band_only:
        return True
    return label == variant_matcher(band_only[name], labels, f"--band-only {name!r}")


def table(study, variants, ratios, band_only, numerators=None, variants_as_rows=False):
    """The Markdown table, a row per metric (or with `variants_as_rows` a row per variant); the
    ratios' numerators are variants of `numerators` (another study's (name, variants)) where
    given, else of this study."""
    labels = list(variants)
    numerator_study, numerator_variants = numerators or ("", variants)
    names = [metric["name"] for metric in study["metrics"]] + [ratio[0] for ratio in ratios]
    for name in band_only:
        if name not in names:
            sys.exit(f"--band-only {name!r}: expected a metric's name or a ratio's label, one of {names}")
    rows = []  # (title, the paper's reference, a cell per variant)
    for metric in study["metrics"]:
        unit, scale = display_unit(metric.get("unit", ""))
        title = metric["name"] + (f" [{unit}]" if unit and unit != "1" else "")
        reference, band = metric.get("reference"), metric.get("band")
        if reference is not None:
            reference, band = scale * reference, None if band is None else scale * band
        cells = [cell(*mean_and_error(column(variants[v], metric["summary_key"], scale)),
                      *((reference, band) if banded(metric["name"], v, band_only, labels) else (None, None)))
                 for v in labels]
        rows.append((title, reference_text(reference, band), cells))
    for label, key, numerator, reference, band in ratios:
        over = variant_matcher(numerator, list(numerator_variants), f"--ratio {label!r}")
        a, a_error, a_n = mean_and_error(column(numerator_variants[over], key))
        cells = []
        for v in labels:
            b, b_error, b_n = mean_and_error(column(variants[v], key))
            if (v == over and not numerators) or a_n == 0 or b_n == 0 or not b:
                cells.append("-")
                continue
            ratio = a / b
            error = (ratio * math.hypot(a_error / a, b_error / b)
                     if a_error is not None and b_error is not None else None)
            marked = banded(label, v, band_only, labels)
            cells.append(cell(ratio, error, min(a_n, b_n), *((reference, band) if marked else (None, None))))
        source = f" of {numerator_study}" if numerators else ""
        over_whom = "row's" if variants_as_rows else "column's"
        rows.append((f"{label} ({over}{source} over the {over_whom})", reference_text(reference, band), cells))
    walls = [mean_and_error(column(variants[v], "wall_time_s")) for v in labels]
    rows.append(("wall time of a run [min]", "", ["-" if n == 0 else f"{mean / 60:.1f}" for mean, _, n in walls]))
    if variants_as_rows:
        lines = ["| variant | " + " | ".join(title for title, _, _ in rows) + " |", "|---" * (len(rows) + 1) + "|",
                 "| paper | " + " | ".join(reference for _, reference, _ in rows) + " |"]
        lines += [f"| {v} | " + " | ".join(cells[k] for _, _, cells in rows) + " |" for k, v in enumerate(labels)]
    else:
        lines = ["| metric | paper | " + " | ".join(labels) + " |", "|---" * (len(labels) + 2) + "|"]
        lines += [f"| {title} | {reference} | " + " | ".join(cells) + " |" for title, reference, cells in rows]
    sources = [f"- {metric['name']}: {metric['reference_source']}" for metric in study["metrics"]
               if metric.get("reference_source")]
    if sources:
        lines += ["", "References:", ""] + sources
    return "\n".join(lines)


def against_table(study, variants, other_name, other_variants):
    """Each metric's mean minus the other study's for the variants both have, and that
    difference over its standard error (bold beyond 2)."""
    labels = [v for v in variants if v in other_variants]
    lines = [f"Against {other_name}: the difference of the means (this study's minus {other_name}'s) and, in "
             "parentheses, over its standard error; bold beyond two.", "",
             "| metric | " + " | ".join(labels) + " |", "|---" * (len(labels) + 1) + "|"]
    for metric in study["metrics"]:
        unit, scale = display_unit(metric.get("unit", ""))
        cells = []
        for v in labels:
            mean, error, n = mean_and_error(column(variants[v], metric["summary_key"], scale))
            other, other_error, other_n = mean_and_error(column(other_variants[v], metric["summary_key"], scale))
            if n == 0 or other_n < 2:
                cells.append("-")
                continue
            if error is None:  # one run: it scatters as one of the other study's
                error = other_error * math.sqrt(other_n)
            combined = math.hypot(error, other_error)
            difference = mean - other
            digits = decimals_for(difference or other, combined)
            text = f"{difference:+.{digits}f} ({difference / combined:+.1f})" if combined > 0 else f"{difference:+g}"
            cells.append(f"**{text}**" if combined > 0 and abs(difference) > 2 * combined else text)
        title = metric["name"] + (f" [{unit}]" if unit and unit != "1" else "")
        lines.append(f"| {title} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def replace_between_markers(path, marker, text):
    begin, end = f"<!-- study_table: {marker} -->", "<!-- end study_table -->"
    with open(path) as f:
        lines = f.read().split("\n")
    try:
        first = lines.index(begin)
        last = lines.index(end, first)
    except ValueError:
        sys.exit(f"{path}: expected the lines {begin!r} and then {end!r}, not found")
    lines[first + 1:last] = text.split("\n")
    with open(path, "w") as f:
        f.write("\n".join(lines))


def finished_runs(folders):
    """(run folder, its summary.json, the case its run.json records) of every run
    (<run>_seed<k>) of the study folders that wrote its summary, in name order."""
    for folder in folders:
        for target in sorted(pathlib.Path(folder).glob("*_seed*")):
            if (target / "summary.json").exists():
                yield (target, json.loads((target / "summary.json").read_text()),
                       json.loads((target / "run.json").read_text())["case"])


def read_study(study_path, folder):
    """(the study file, its variants' finished runs from the folder's study.csv)."""
    with open(study_path) as f:
        study = json.load(f)
    csv_path = os.path.join(folder, "study.csv")
    if not os.path.exists(csv_path):
        sys.exit(f"{csv_path}: not found (run `grainflow study {study_path} --report` first)")
    return study, read_variants(study, csv_path)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("study", help="the study file (JSON)")
    parser.add_argument("folder", help="the study's folder of runs, holding study.csv")
    parser.add_argument("--ratio", nargs="+", action="append", metavar="WORD",
                        help="LABEL SUMMARY_KEY AXIS=VALUE [REFERENCE BAND]: a metric of one variant over each column's")
    parser.add_argument("--ratio-from", nargs=2, metavar=("STUDY", "FOLDER"),
                        help="the ratios' AXIS=VALUE names a variant of this other study, read from its folder")
    parser.add_argument("--band-only", nargs=2, action="append", default=[], metavar=("ROW", "AXIS=VALUE"),
                        help="the row's band marks only that variant (a reference the paper gives for one gas)")
    parser.add_argument("--variants-as-rows", action="store_true",
                        help="a row per variant and a column per metric (for studies of many variants)")
    parser.add_argument("--against", nargs=2, metavar=("STUDY", "FOLDER"),
                        help="a second table: each metric's mean against the same variant's in this other study")
    parser.add_argument("--into", metavar="FILE", help="replace the table between the folder's markers in FILE")
    args = parser.parse_args()
    study, variants = read_study(args.study, args.folder)
    numerators = None
    if args.ratio_from:
        _, other_variants = read_study(*args.ratio_from)
        numerators = (os.path.splitext(os.path.basename(args.ratio_from[0]))[0], other_variants)
    text = table(study, variants, parse_ratios(args.ratio), dict(args.band_only), numerators, args.variants_as_rows)
    if args.against:
        _, other_variants = read_study(*args.against)
        text += "\n\n" + against_table(study, variants, args.against[1], other_variants)
    if args.into:
        replace_between_markers(args.into, os.path.splitext(os.path.basename(args.study))[0], text)
    else:
        print(text)


if __name__ == "__main__":
    main()
