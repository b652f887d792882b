#!/usr/bin/python3
"""Where the hand closed against the named cube, summed over episodes.

  scripts/reach.py RESULTS... [--per-case] [--rows 0.45,0.57] [--failures] [--json FILE]

RESULTS  `slv-sim eval` output folders (episodes/<condition>/<id>.json; only the episodes of
         their spec.json) or `slv-sim trace` output folders (<id>/trace.json).

Each episode's `reach.first_close` gives the tool centre's offset from every cube when the gripper
was first told to close; the hand's place is the named cube's place plus that offset. Per
condition and task (eval; with --per-case per case too) or per task (traces) one row of a
Markdown table:

- `closed`: the episodes whose gripper was told to close at all,
- `hand x, median`: the hand's depth at the close (m, from the robot's base),
- `depth`: the correlation of the hand's x with the cube's x over the closes, and the slope of
  the least-squares line of one on the other (1: the hand follows the cube's depth exactly,
  0: it closes at one depth whatever the cube's),
- `side`: the same correlation for y,
- `right row`: of the closes at a cube on one of the --rows depths (the training slots' two
  rows by default, as in Table II's case 1; case 2's random places are not counted), those
  nearer to the cube's row than to any other (for two rows: on its side of their midpoint).

A model whose reach medians look right can still close at one place for every cube; the slope
tells the two apart (docs/tuning.md). --failures lists the failed episodes that closed, with
the cube's and the hand's place. Needs what report.py needs, whose readers it uses.
"""
import argparse
import json
import sys
from pathlib import Path

import numpy as np

from report import InputError, folder, read_json, require, spec_ids, task_order, vector


def row_list(text):
    """The argparse type of --rows: distinct depths in metres from "0.45,0.57"."""
    try:
        rows = sorted({float(s) for s in text.split(",")})
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a comma-separated list of depths: {text}")
    if len(rows) < 2 or not all(np.isfinite(r) and r > 0 for r in rows):
        raise argparse.ArgumentTypeError(f"needs two or more distinct positive depths: {text}")
    return rows


def reach_of(result, path):
    """(id, task, success, cube xy, hand xy or None) of one episode result or trace."""
    require(isinstance(result, dict), path, "not an episode result (a JSON object)")
    episode = result.get("episode")
    require(isinstance(episode, dict), path, "no episode object")
    cube, layout = episode.get("cube"), episode.get("layout")
    require(isinstance(cube, str) and isinstance(layout, dict) and cube in layout, path,
            "the episode's layout does not place its cube")
    cube_xy = vector(layout[cube], path, f"episode.layout.{cube}", 3)[:2]
    reach = result.get("reach")
    require(isinstance(reach, dict) and "first_close" in reach, path,
            "no reach.first_close (a result of an older slv-sim?)")
    close = reach["first_close"]
    hand = None
    if close is not None:
        offsets = close.get("tcp_offset_m") if isinstance(close, dict) else None
        require(isinstance(offsets, dict) and cube in offsets, path,
                "reach.first_close has no tcp_offset_m for the episode's cube")
        hand = cube_xy + vector(offsets[cube], path, f"reach.first_close.tcp_offset_m.{cube}",
                                3)[:2]
    require(isinstance(result.get("success"), bool), path, "success is not true or false")
    return {"id": str(episode.get("id", path.stem)), "task": str(episode.get("task", "")),
            "case": str(result.get("case", "")), "success": result["success"],
            "cube_xy": cube_xy, "hand_xy": hand}


def load_eval(root, per_case):
    """{(condition, task, case or ""): episodes} of an slv-sim eval folder."""
    ids = spec_ids(root)
    groups = {}
    for condition in sorted(p for p in (root / "episodes").iterdir() if p.is_dir()):
        for path in sorted(condition.glob("*.json")):
            if ids is not None and path.stem not in ids:
                continue
            e = reach_of(read_json(path), path)
            key = (condition.name, e["task"], e["case"] if per_case else "")
            groups.setdefault(key, []).append(e)
    return groups


def load_trace_folder(root):
    """{("trace", task, ""): episodes} of an slv-sim trace folder."""
    groups = {}
    for path in sorted(root.glob("*/trace.json")):
        e = reach_of(read_json(path), path)
        groups.setdefault(("trace", e["task"], ""), []).append(e)
    return groups


def load(path, per_case):
    root = folder(path, "results")
    groups = (load_eval(root, per_case) if (root / "episodes").is_dir()
              else load_trace_folder(root))
    require(groups, root, "holds no episode result (episodes/<condition>/*.json) and no trace "
            "(<id>/trace.json)")
    return groups


def group_order(key):
    """Conditions by name, then the tasks in the paper's order, then the cases."""
    return key[0], task_order(key[1]), key[2]


def correlation(a, b):
    return float(np.corrcoef(a, b)[0, 1]) if len(a) > 2 and a.std() > 0 and b.std() > 0 else None


def nearest_row(rows, x):
    return min(rows, key=lambda r: abs(x - r))


def summary(episodes, rows):
    closes = [e for e in episodes if e["hand_xy"] is not None]
    cube = np.array([e["cube_xy"] for e in closes]).reshape(-1, 2)
    hand = np.array([e["hand_xy"] for e in closes]).reshape(-1, 2)
    s = {"episodes": len(episodes), "done": sum(e["success"] for e in episodes),
         "closed": len(closes), "hand_x_median": float(np.median(hand[:, 0])) if closes else None,
         "depth_correlation": correlation(cube[:, 0], hand[:, 0]),
         "depth_slope": (float(np.polyfit(cube[:, 0], hand[:, 0], 1)[0])
                         if len(closes) > 2 and cube[:, 0].std() > 0 else None),
         "side_correlation": correlation(cube[:, 1], hand[:, 1])}
    on_row = [(c[0], h[0]) for c, h in zip(cube, hand) if min(abs(c[0] - r) for r in rows) < 1e-6]
    s["on_a_row"] = len(on_row)
    s["right_row"] = sum(nearest_row(rows, h) == nearest_row(rows, c) for c, h in on_row)
    return s


def cell(value, digits):
    return "-" if value is None else f"{value:.{digits}f}"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("results", nargs="+", help="slv-sim eval or slv-sim trace output folders")
    parser.add_argument("--per-case", action="store_true",
                        help="one row per case of an evaluation, not one per condition and task")
    parser.add_argument("--rows", type=row_list, default="0.45,0.57",
                        help="the depths of the training slots' rows, m (default 0.45,0.57)")
    parser.add_argument("--failures", action="store_true",
                        help="also list the failed episodes that closed")
    parser.add_argument("--json", help="also write the rows to this file")
    args = parser.parse_args(argv)
    try:
        loaded = [(path, load(path, args.per_case)) for path in args.results]
    except InputError as e:
        sys.exit(f"reach.py: {e}")
    print("| results | condition | task | case | episodes | done | closed | hand x, median (m) "
          "| depth: correlation, slope | side: correlation | right row |\n" + "|" + " --- |" * 11)
    out = []
    for path, groups in loaded:
        for key in sorted(groups, key=group_order):
            s = summary(groups[key], args.rows)
            out.append({"results": str(path), "condition": key[0], "task": key[1], "case": key[2],
                        **s})
            print(f"| {path} | {key[0]} | {key[1]} | {key[2] or '-'} | {s['episodes']} | "
                  f"{s['done']} | {s['closed']} | {cell(s['hand_x_median'], 3)} | "
                  f"{cell(s['depth_correlation'], 2)}, {cell(s['depth_slope'], 2)} | "
                  f"{cell(s['side_correlation'], 2)} | {s['right_row']} of {s['on_a_row']} |")
    if args.failures:
        print("\n| results | condition | episode | cube (x, y) | hand (x, y) |\n|" + " --- |" * 5)
        for path, groups in loaded:
            for key in sorted(groups, key=group_order):
                for e in groups[key]:
                    if not e["success"] and e["hand_xy"] is not None:
                        cube, hand = (", ".join(f"{v:.3f}" for v in e[k])
                                      for k in ("cube_xy", "hand_xy"))
                        print(f"| {path} | {key[0]} | {e['id']} | ({cube}) | ({hand}) |")
    if args.json:
        Path(args.json).write_text(json.dumps({"rows": out}, indent=1) + "\n")


if __name__ == "__main__":
    main()
