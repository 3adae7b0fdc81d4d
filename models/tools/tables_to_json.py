#!/usr/bin/env python3
"""Builds the mko model files of the paper's two models from the reference tables.

usage: python3 models/tools/tables_to_json.py   (writes models/fullbody47.json, models/upperlimb67.json)

Each table row is one body moved by one single-degree-of-freedom joint:
  revolute:  body in parent = Trans(offset) * Rot(axis, q) * Rot(fixed_axis, fixed_rad)
  prismatic: body in parent = Trans(offset) * Trans(axis * q)
"""
import json
import math
import pathlib

HERE = pathlib.Path(__file__).resolve().parent
REF = HERE.parent / "reference"


def vec(s):
    return [float(x) for x in s.split()]


def limit(s):
    v = float(s)
    return None if math.isinf(v) else v


def rows(path):
    lines = [l.rstrip("\n") for l in path.read_text().splitlines() if l and not l.startswith("#")]
    header = lines[0].split("\t")
    out = []
    for l in lines[1:]:
        f = l.split("\t")
        f += [""] * (len(header) - len(f))
        out.append(dict(zip(header, f)))
    return out


def build(name, description):
    joints = rows(REF / f"{name}.joints.tsv")
    markers = rows(REF / f"{name}.markers.tsv")
    nodes_path = REF / f"{name}.nodes.tsv"
    nodes = {r["node"]: r for r in rows(nodes_path)} if nodes_path.exists() else {}
    coords, bodies, loops = [], [], []
    for r in joints:
        kind = "rotational" if r["type"] == "revolute" else "translational"
        c = {"name": r["name"], "kind": kind, "lower": limit(r["lower"]), "upper": limit(r["upper"]), "default": 0.0}
        c = {k: v for k, v in c.items() if v is not None}
        if r["dependency"].strip():
            c["dependency"] = {"function": {"type": "expression", "expression": r["dependency"].strip()}}
        coords.append(c)
        joint = {
            "name": r["name"],
            "frame_in_parent": {"translation": vec(r["offset_in_parent"])},
            "motions": [{"kind": "rotation" if kind == "rotational" else "translation", "axis": vec(r["axis"]), "coordinate": r["name"]}],
        }
        if r["fixed_rot_axis"].strip() and float(r["fixed_rot_rad"] or 0) != 0:
            joint["post"] = {"rotation": {"axis": vec(r["fixed_rot_axis"]), "angle": float(r["fixed_rot_rad"])}}
        body = {"name": r["name"], "parent": r["parent"], "joint": joint, "mass": float(r["mass_kg"]), "com": vec(r["com"])}
        bodies.append(body)
        if r["closes_loop_on"].strip():
            node = nodes[r["closes_loop_on"].strip()]
            loops.append({"name": node["node"], "shadow": r["name"], "node_body": node["body"], "node": {"translation": vec(node["position"])}})
    mk = [{"name": m["marker"], "body": m["segment"], "position": vec(m["pos_from_joint"])} for m in markers]
    spec = {"format": "mko-model", "version": 1, "name": name, "description": description,
            "coordinates": coords, "bodies": bodies, "markers": mk, "loops": loops}
    (HERE.parent / f"{name}.json").write_text(json.dumps(spec, indent=1) + "\n")


build("fullbody47", "Open-loop full body of Livet et al. 2022 (20 solids, 47 coordinates, 40 markers); generic 1.80 m subject; metres, radians.")
build("upperlimb67", "Closed-loop upper limb of Livet et al. 2022 (67 coordinates, 61 independent, 4 loops, 34 markers); generic 1.80 m subject; metres, radians.")
