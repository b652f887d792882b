#!/usr/bin/python3
"""How far a replayed training layout drifts from its demonstration, step by step.

  scripts/drift.py --trace TRACES --demonstrations DIR --model BUNDLE
                   [--steps 2,5,8,12,20,30] [--json FILE]

TRACES  the output of `slv-sim trace --model BUNDLE --training-slvs` over the episodes of
        `slv-sim specs --demonstrations DIR` (ids seq_000, ...: the sequences' files).

For each traced episode whose id names a sequence of DIR, two distances are printed as a Markdown
table, both the L2 norm over the 7 arm joints in the model's normalised units (the bundle's
config.json; the units of the joint loss):

- `first target`: the model's first joint target against the demonstration's posture at step 1
  (the error of one step from the same start),
- `step k`: the measured joints at step k against the demonstration's at step k (how far the
  closed loop of model and simulator has carried the arm from the demonstrated motion).

A model whose first target is as good as another's but whose later steps drift further has a
loop that compounds its errors (docs/tuning.md). Needs what report.py needs, whose readers it
uses.
"""
import argparse
import json
import struct
import sys
from pathlib import Path

import numpy as np

from report import (ARM_JOINTS, InputError, cube_position, folder, load_traces, read_json, require,
                    step_list, vector)


def demonstration_joints(path):
    """The [T, 8] float32 joints of one sequence file of slv-sim collect (a safetensors file)."""
    try:
        with open(path, "rb") as f:
            size = struct.unpack("<Q", f.read(8))[0]
            require(size < 1 << 20, path, "the safetensors header is implausibly long")
            header = json.loads(f.read(size))
            entry = header["joints"]
            require(entry["dtype"] == "F32" and len(entry["shape"]) == 2, path,
                    "joints is not a float32 matrix")
            start, end = (int(v) for v in entry["data_offsets"])
            rows, columns = (int(v) for v in entry["shape"])
            require(end - start == 4 * rows * columns and columns > ARM_JOINTS, path,
                    "the joints' offsets do not match their shape")
            f.seek(8 + size + start)
            raw = f.read(end - start)
    except OSError as e:
        raise InputError(f"{path}: cannot read it ({e.strerror})")
    except (struct.error, json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError,
            ValueError) as e:
        raise InputError(f"{path}: not a sequence file ({type(e).__name__}: {e})")
    require(len(raw) == end - start, path, "the file ends inside the joints")
    return np.frombuffer(raw, dtype="<f4").reshape(rows, columns).astype(float)


def normaliser(model_dir):
    """Maps joints to the model's units: low + (high - low) (q - joint_min) / (joint_max - ...)."""
    path = folder(model_dir, "--model") / "config.json"
    n = read_json(path).get("normalisation")
    require(isinstance(n, dict), path, "no normalisation object")
    try:
        low, high = float(n["low"]), float(n["high"])
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{path}: normalisation.low and .high must be numbers")
    lo = vector(n.get("joint_min"), path, "normalisation.joint_min")[:ARM_JOINTS]
    hi = vector(n.get("joint_max"), path, "normalisation.joint_max")[:ARM_JOINTS]
    require(len(lo) == len(hi) == ARM_JOINTS and (hi > lo).all(), path,
            "joint_min and joint_max must give the 7 arm joints a range")

    def normalise(q):
        return low + (high - low) * (np.asarray(q, dtype=float)[..., :ARM_JOINTS] - lo) / (hi - lo)
    return normalise


def drift(traces, demonstrations, normalise, steps):
    rows = []
    for t in traces:
        path = demonstrations / f"{t['id']}.safetensors"
        if not path.is_file():
            continue  # an episode that is no replay of a sequence
        demo = normalise(demonstration_joints(path))
        trace_path = t["dir"] / "trace.json"
        try:
            run = normalise([s["joints"] for s in t["steps"]])
            first = normalise(t["steps"][0]["joint_targets"])
        except (KeyError, TypeError, ValueError) as e:
            raise InputError(f"{trace_path}: malformed joints ({type(e).__name__}: {e})")
        require(len(demo) > 1, path, "a sequence needs at least two postures")
        try:
            cube = cube_position(t)
        except InputError:
            cube = []  # only shown, so a trace without it still counts
        rows.append({"id": t["id"], "cube_xy": cube,
                     "first_target": float(np.linalg.norm(first - demo[1])),
                     "steps": {str(k): float(np.linalg.norm(run[k] - demo[k]))
                               for k in steps if k < len(run) and k < len(demo)}})
    require(rows, demonstrations, "no traced episode's id names one of its sequence files "
            "(trace the episodes of `slv-sim specs --demonstrations`)")
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trace", required=True, help="slv-sim trace output folder")
    parser.add_argument("--demonstrations", required=True, help="slv-sim collect output folder")
    parser.add_argument("--model", required=True, help="the bundle the traces were run with")
    parser.add_argument("--steps", type=step_list, default="2,5,8,12,20,30",
                        help="comma-separated control steps (default 2,5,8,12,20,30)")
    parser.add_argument("--json", help="also write the rows to this file")
    args = parser.parse_args(argv)
    try:
        rows = drift(load_traces(args.trace), folder(args.demonstrations, "--demonstrations"),
                     normaliser(args.model), args.steps)
    except InputError as e:
        sys.exit(f"drift.py: {e}")
    print("L2 over the arm joints (normalised) from the demonstration; '-' past either's end.\n")
    header = ["episode", "cube (x, y)", "first target"] + [f"step {k}" for k in args.steps]
    print("| " + " | ".join(header) + " |\n|" + " --- |" * len(header))
    for r in rows:
        xy = ", ".join(f"{v:.2f}" for v in r["cube_xy"])
        cells = [f"{r['steps'][str(k)]:.3f}" if str(k) in r["steps"] else "-"
                 for k in args.steps]
        print(f"| {r['id']} | ({xy}) | {r['first_target']:.3f} | " + " | ".join(cells) + " |")
    if args.json:
        Path(args.json).write_text(json.dumps({"rows": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()
