#!/usr/bin/python3
"""Where the model holds the named cube's position: a linear read-out over traced episodes.

  scripts/probe.py --trace TRACES [--steps 0,8] [--fit-share 0.75] [--json FILE]

TRACES  the output of `slv-sim trace --out` over many layouts, for example
        `slv-sim specs --task lift --positions test --count 200 --seed 7 --step-limit 10`.

For each of three things the model computes, a ridge regression is fitted to the named cube's
depth x and side y on the first episodes (sorted by id; --fit-share of them) and scored on the
others, and the held-out R^2 is printed as a Markdown table:

- the encoded attention points of the first frame (what the image encoder sees),
- the LSTM top layer's state after each of --steps (what the recurrent state keeps),
- the move commanded at each of --steps, joint targets minus measured joints of the arm
  (what reaches the motion).

R^2 near 1 means the position can be read linearly from it, near 0 or below that it cannot. The
penalty is light, so fit on more episodes than the LSTM is wide (200 traces of a 100-wide LSTM
fit on 150). Why it helps: a model whose LSTM holds the depth but whose move does not has lost it
on the way to the joint head (docs/tuning.md). Needs what report.py needs, whose trace reader it
uses.
"""
import argparse
import json
import sys
from pathlib import Path

import numpy as np

from report import ARM_JOINTS, InputError, cube_position, load_traces, require, step_list


def ridge_r2(features, target, fit_count, penalty=1e-3):
    """Held-out R^2 of a ridge regression on standardised features, fitted on the first rows."""
    fit, test = features[:fit_count], features[fit_count:]
    mean, spread = fit.mean(axis=0), np.maximum(fit.std(axis=0), 1e-9)
    design = lambda x: np.hstack([np.ones((len(x), 1)), (x - mean) / spread])  # noqa: E731
    a = design(fit)
    regulariser = penalty * len(fit) * np.eye(a.shape[1])
    regulariser[0, 0] = 0  # the intercept is not shrunk
    weights = np.linalg.solve(a.T @ a + regulariser, a.T @ target[:fit_count])
    residual = design(test) @ weights - target[fit_count:]
    spread_of_target = ((target[fit_count:] - target[fit_count:].mean()) ** 2).sum()
    return 1.0 - (residual**2).sum() / max(spread_of_target, 1e-30)


def readouts(traces, steps):
    """(what is read, [episodes, dimensions]) for the first points and each step's state, move."""
    for t in traces:
        require(len(t["steps"]) > max(steps), t["dir"] / "trace.json",
                f"the trace has {len(t['steps'])} steps, fewer than step {max(steps)} needs")
    points = ("encoded points of the first frame", [t["steps"][0]["encoded_points"].ravel()
                                                    for t in traces])
    found = [points]
    for k in steps:
        found.append((f"LSTM top state after step {k}",
                      [t["steps"][k]["lstm_top_h"] for t in traces]))
    for k in steps:
        moves = []
        for t in traces:
            s = t["steps"][k]
            moves.append(np.asarray(s["joint_targets"][:ARM_JOINTS], dtype=float) -
                         np.asarray(s["joints"][:ARM_JOINTS], dtype=float))
        found.append((f"move commanded at step {k}", moves))
    return [(name, np.stack(rows)) for name, rows in found]


def probe(traces, steps, fit_share):
    positions = np.array([cube_position(t) for t in traces])
    found = readouts(traces, steps)
    fit_count = int(len(traces) * fit_share)
    require(fit_count >= 2 and len(traces) - fit_count >= 2, traces[0]["dir"].parent,
            f"{len(traces)} traces leave too few to fit or to score (at least 2 each)")
    return [{"read_from": name, "dimensions": rows.shape[1],
             "r2_depth_x": ridge_r2(rows, positions[:, 0], fit_count),
             "r2_side_y": ridge_r2(rows, positions[:, 1], fit_count)}
            for name, rows in found], fit_count


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trace", required=True, help="slv-sim trace output folder")
    parser.add_argument("--steps", type=step_list, default="0,8",
                        help="comma-separated control steps (default 0,8)")
    parser.add_argument("--fit-share", type=float, default=0.75,
                        help="share of the episodes the regression is fitted on (default 0.75)")
    parser.add_argument("--json", help="also write the rows to this file")
    args = parser.parse_args(argv)
    if not 0 < args.fit_share < 1:
        parser.error("--fit-share must be between 0 and 1")
    try:
        traces = load_traces(args.trace)
        rows, fit_count = probe(traces, args.steps, args.fit_share)
    except InputError as e:
        sys.exit(f"probe.py: {e}")
    print(f"Held-out R^2 of the named cube's position: fitted on {fit_count} episodes, "
          f"scored on {len(traces) - fit_count}.\n")
    print("| read from | dimensions | depth x | side y |\n| --- | --- | --- | --- |")
    for r in rows:
        print(f"| {r['read_from']} | {r['dimensions']} | {r['r2_depth_x']:.2f} | "
              f"{r['r2_side_y']:.2f} |")
    if args.json:
        Path(args.json).write_text(json.dumps({"fitted_on": fit_count,
                                               "scored_on": len(traces) - fit_count,
                                               "rows": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()
