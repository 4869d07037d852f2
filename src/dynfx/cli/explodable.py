"""`dynfx explodable MODEL --json`: what the explodable conversion found and made."""

from __future__ import annotations

import argparse
import json
import sys

HELP = "convert a model to the explodable form and report what was found and made"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "model", metavar="MODEL", help="OpenFlight .flt, egg, bam, glTF or OBJ file"
    )
    parser.add_argument("--json", action="store_true", help="print the report as one JSON object")
    parser.add_argument(
        "--triangles",
        action="store_true",
        help="convert the triangles Panda3D draws (default: an egg/flt/obj source's own polygons, "
        "flat convex quads kept as quads)",
    )


def run(args: argparse.Namespace) -> int:
    from dynfx.viewer.models import load_model, load_source_polygons, require_surface

    model = load_model(args.model) if args.triangles else load_source_polygons(args.model)
    for warning in model.warnings:
        print(f"dynfx explodable: warning: {warning}", file=sys.stderr)
    form = model.explodable()
    require_surface(args.model, form)
    doc = {"model": args.model, **form.report.as_json(), "fragments": form.num_fragments}
    doc["source"] = "panda3d-geometry" if model.source_primitives is None else "source-polygons"
    if model.source_primitives is not None:  # polygons by corner count, as the file has them
        doc["primitives_before"] = dict(sorted(model.source_primitives.items()))
    lo, hi = form.bounds()
    doc["bounds"] = {
        "min": [round(float(v), 6) for v in lo],
        "max": [round(float(v), 6) for v in hi],
    }
    if args.json:
        print(json.dumps(doc))
    else:
        before = ", ".join(f"{v} {k}" for k, v in doc["primitives_before"].items())
        print(f"{args.model}: {before}")
        print(
            f"  -> {doc['triangles_after']} triangles, {doc['quads_after']} quads "
            f"({doc['degenerate_dropped']} degenerate dropped)"
        )
        print(
            f"  colours: {doc['color_bindings']}; normals: one per polygon; "
            f"texture coordinates {'kept' if doc['texcoords_kept'] else 'none'}"
        )
    return 0
