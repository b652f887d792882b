#!/usr/bin/python3
"""The analysis of the model (the paper's section V-B) as images; docs/report.md.

  scripts/report.py --model BUNDLE --eval EVAL --trace TRACES --out DIR [--gif-every N]

BUNDLE  the model bundle; its training_slvs.json (written by slv-train) holds the SLV of every
        training sequence. Without it the SLV figure shows the ER's SLVs alone, with a note.
EVAL    results of `slv-sim eval --out` (episodes/er/*.json) or of `slv-sim run --out` (*.json):
        the SLV and the loss per iteration that the error regression found in each episode.
TRACES  the output of `slv-sim trace --out`: one folder per episode with trace.json and frames.

Writes into DIR: fig9_slv_pca.png (Fig. 9), fig8_lstm_pca.png (Fig. 8), fig10_attention.png
(Fig. 10), fig5_frames.png (Fig. 5) and episode_<id>.gif for the first traced episode of each
task. The same inputs give the same files. Needs only Debian's python3-matplotlib,
python3-numpy and python3-pil; nothing is downloaded.
"""
import argparse
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.animation as animation  # noqa: E402
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

TASKS = ["lift", "roll", "stack"]
ARM_JOINTS = 7  # of the 8 joint values, the gripper's last
TASK_COLOURS = {"lift": "#7b3294", "roll": "#e08214", "stack": "#1b9e77"}
CUBE_MARKERS = {"red": "o", "green": "s", "blue": "^"}
# Points 1-3 come from encoder (i-b), 4-6 from encoder (i-c).
ENCODER_COLOURS = ["red"] * 3 + ["cyan"] * 3
PNG_METADATA = {"Software": None}  # no version string: the same image from the same inputs


class InputError(Exception):
    """A missing or malformed input; the message names the file."""


# ---- Inputs ------------------------------------------------------------------------------------


def read_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as e:
        raise InputError(f"{path}: cannot read it ({e.strerror})")
    except json.JSONDecodeError as e:
        raise InputError(f"{path}: not valid JSON ({e})")


def require(condition, path, message):
    if not condition:
        raise InputError(f"{path}: {message}")


def step_list(text):
    """The argparse type of --steps: sorted distinct control steps from "0,8"."""
    try:
        steps = sorted({int(s) for s in text.split(",")})
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a comma-separated list of steps: {text}")
    if steps[0] < 0:
        raise argparse.ArgumentTypeError(f"steps must not be negative: {text}")
    return steps


def folder(path, what):
    p = Path(path)
    require(p.is_dir(), p, f"the {what} folder does not exist")
    return p


def vector(value, path, what, size=None):
    ok = isinstance(value, list) and all(isinstance(v, (int, float)) for v in value)
    require(ok and value and (size is None or len(value) == size), path,
            f"{what} must be a list of {size or 'some'} numbers")
    return np.asarray(value, dtype=float)


def task_order(task):
    return (TASKS.index(task) if task in TASKS else len(TASKS), task)


def load_training_slvs(model_dir):
    """The training sequences' SLVs, or None when the bundle has no training_slvs.json."""
    path = folder(model_dir, "--model") / "training_slvs.json"
    if not path.exists():
        return None
    doc = read_json(path)
    require(isinstance(doc, dict) and doc.get("format") == "slv-training-slvs"
            and doc.get("version") == 1, path, 'not {"format": "slv-training-slvs", "version": 1}')
    sequences = doc.get("sequences")
    require(isinstance(sequences, list) and sequences, path, "no sequences")
    out = []
    for i, s in enumerate(sequences):
        require(isinstance(s, dict), path, f"sequences[{i}] is not an object")
        out.append({"task": str(s.get("task", "")), "cube": str(s.get("cube", "")),
                    "slv": vector(s.get("slv"), path, f"sequences[{i}].slv")})
    require(len({len(s["slv"]) for s in out}) == 1, path, "the SLVs differ in length")
    return out


def regression_of(result):
    """(slv, losses) of an episode result, in the form of slv-sim eval or of slv-sim run."""
    policy = result.get("policy")
    regression = policy.get("regression") if isinstance(policy, dict) else None
    regression = regression if isinstance(regression, dict) else {}
    er = regression.get("er") if isinstance(regression.get("er"), dict) else {}
    return result.get("slv", regression.get("slv")), result.get("er_loss", er.get("loss"))


def spec_ids(root):
    """The episode ids of an slv-sim eval folder's spec.json, None without one. Only those count: a
    folder reused with other episodes keeps the result files of the earlier ones."""
    path = root / "spec.json"
    if not path.is_file():
        return None
    spec = read_json(path)
    episodes = spec.get("episodes") if isinstance(spec, dict) else None
    require(isinstance(episodes, list), path, "no episodes list")
    return {str(e.get("id")) for e in episodes if isinstance(e, dict)}


def load_er_results(eval_dir):
    """Every episode result in which the error regression took at least one step."""
    root = folder(eval_dir, "--eval")
    er = root / "episodes" / "er"
    files = sorted(er.rglob("*.json")) if er.is_dir() else sorted(root.glob("*.json"))
    out = []
    ids = spec_ids(root) if er.is_dir() else None
    if ids is not None:
        files = [p for p in files if p.stem in ids]
    for path in files:
        result = read_json(path)
        if not isinstance(result, dict) or not isinstance(result.get("episode"), dict):
            continue  # summary.json and other files that are not an episode's result
        slv, losses = regression_of(result)
        if slv is None or not isinstance(losses, list) or len(losses) < 2:
            continue  # no regression (no-er, the scripted expert)
        episode = result["episode"]
        out.append({"id": str(episode.get("id", path.stem)), "task": str(episode.get("task", "")),
                    "cube": str(episode.get("cube", "")), "slv": vector(slv, path, "slv"),
                    "losses": vector(losses, path, "the ER losses")})
    require(out, root, "no episode result with an error regression (episodes/er/*.json of "
            "slv-sim eval, or *.json of slv-sim run with the model)")
    require(len({len(s["slv"]) for s in out}) == 1, root, "the SLVs differ in length")
    return out


def load_traces(trace_dir):
    """The traces of slv-sim trace, sorted by episode id, each checked for what the figures use."""
    root = folder(trace_dir, "--trace")
    traces = []
    for path in sorted(root.glob("*/trace.json")):
        t = read_json(path)
        require(isinstance(t, dict) and t.get("format") == "slv-trace" and t.get("version") == 1,
                path, 'not {"format": "slv-trace", "version": 1}')
        try:
            steps, model, frames = t["steps"], t["model"], t["frames"]
            t["task"], t["id"] = str(t["episode"]["task"]), str(t["episode"]["id"])
            tokens = list(model["tokens"])
            for s in steps:
                s["lstm_top_h"] = vector(s["lstm_top_h"], path, "lstm_top_h")
                s["attention"] = np.asarray(s["attention"], dtype=float)
                require(s["attention"].ndim == 4 and s["attention"].shape[2:] ==
                        (len(tokens), len(tokens)), path, "attention is not [layer][head][t][t]")
                for key in ("encoded_points", "predicted_points"):
                    s[key] = np.asarray(s[key], dtype=float).reshape(-1, 2)
            count = int(frames["count"])
        except (KeyError, TypeError, ValueError) as e:
            raise InputError(f"{path}: malformed trace ({type(e).__name__}: {e})")
        require(steps and count >= len(steps), path, "a trace needs steps and their frames")
        t["dir"] = path.parent
        traces.append(t)
    require(traces, root, "no <id>/trace.json in it (write traces with slv-sim trace)")
    require(len({len(s["lstm_top_h"]) for t in traces for s in t["steps"]}) == 1, root,
            "the traces' lstm_top_h differ in length (traces of different models?)")
    return traces


def cube_position(trace):
    """The (x, y) in metres of the trace's named cube, from its episode's layout."""
    episode = trace["episode"]
    try:
        return [float(v) for v in episode["layout"][episode["cube"]][:2]]
    except (KeyError, TypeError, ValueError, IndexError):
        raise InputError(f"{trace['dir'] / 'trace.json'}: the episode has no layout position for "
                         "its named cube")


def frame(trace, i, camera="model"):
    path = trace["dir"] / trace["frames"][camera] / f"{i:04d}.png"
    require(path.exists(), path, "a frame of the trace is missing")
    return mpimg.imread(path)


def first_per_task(traces):
    seen = {}
    for t in traces:
        seen.setdefault(t["task"], t)
    return [seen[k] for k in sorted(seen, key=task_order)]


# ---- Figures -----------------------------------------------------------------------------------


def pca(fit, components):
    """Mean and principal axes of the rows of `fit` (signs fixed: largest loading positive)."""
    mean = fit.mean(axis=0)
    _, s, vt = np.linalg.svd(fit - mean, full_matrices=False)
    vt = vt * np.where(vt[np.arange(len(vt)), np.abs(vt).argmax(axis=1)] < 0, -1.0, 1.0)[:, None]
    variance = s**2 / max((s**2).sum(), 1e-30)
    axes = np.zeros((components, fit.shape[1]))
    axes[:min(components, len(vt))] = vt[:components]
    share = np.zeros(components)
    share[:min(components, len(variance))] = variance[:components]
    return mean, axes, share


def task_legend(tasks):
    return [Line2D([], [], color=TASK_COLOURS.get(t, "grey"), lw=3, label=t.capitalize())
            for t in sorted(set(tasks), key=task_order)]


def fig9_slv_pca(training, er, out):
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.6))
    fit = np.stack([s["slv"] for s in (training or er)])
    mean, axes, share = pca(fit, 2)
    project = lambda v: (np.asarray(v) - mean) @ axes.T  # noqa: E731
    for group, filled in ((training or [], True), (er, False)):
        for s in group:
            colour = TASK_COLOURS.get(s["task"], "grey")
            style = (dict(s=55, facecolors=colour, edgecolors="black", linewidths=0.5) if filled
                     else dict(s=34, facecolors="none", edgecolors=colour, linewidths=1.4))
            left.scatter(*project(s["slv"]), marker=CUBE_MARKERS.get(s["cube"], "D"), **style)
    x0, y0 = project(np.zeros(fit.shape[1]))
    left.scatter(x0, y0, s=60, c="black", zorder=4)
    left.set_xlabel(f"PC1 ({100 * share[0]:.0f} %)")
    left.set_ylabel(f"PC2 ({100 * share[1]:.0f} %)")
    left.set_title("SLV by PCA" + (" (fitted on the training SLVs)" if training else ""))
    marker = lambda label, **style: Line2D([], [], ls="", label=label, **style)  # noqa: E731
    handles = task_legend([s["task"] for s in (training or []) + er])
    handles += [marker(f"{c} cube", marker=m, color="grey") for c, m in CUBE_MARKERS.items()]
    if training:
        handles.append(marker("training (filled)", marker="o", color="grey"))
    handles += [marker("after the ER (open)", marker="o", mfc="none", color="grey"),
                marker("SLV = 0, the ER's start", marker="o", color="black")]
    left.legend(handles=handles, fontsize=7, loc="best")
    for s in er:
        right.plot(np.arange(len(s["losses"])), s["losses"], lw=1, alpha=0.7,
                   color=TASK_COLOURS.get(s["task"], "grey"))
    right.xaxis.set_major_locator(MaxNLocator(integer=True))
    right.set_xlabel("ER iteration")
    right.set_ylabel("$L_{ER}$")
    right.set_title(f"ER loss of {len(er)} episodes")
    right.legend(handles=task_legend([s["task"] for s in er]), fontsize=8)
    if training is None:
        fig.text(0.01, 0.01, "No training_slvs.json in the model folder: the PCA is fitted on the "
                 "ER's SLVs, and the training SLVs are not shown.", fontsize=8, color="darkred")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    fig.savefig(out / "fig9_slv_pca.png", dpi=120, metadata=PNG_METADATA)
    plt.close(fig)


def fig8_lstm_pca(traces, out):
    mean, axes, share = pca(np.concatenate([[s["lstm_top_h"] for s in t["steps"]]
                                            for t in traces]), 3)
    tasks = sorted({t["task"] for t in traces}, key=task_order)
    fig = plt.figure(figsize=(4.6 * len(tasks), 4.8))
    paths = {t["id"]: (np.stack([s["lstm_top_h"] for s in t["steps"]]) - mean) @ axes.T
             for t in traces}
    every = np.concatenate(list(paths.values()))
    for k, task in enumerate(tasks):
        ax = fig.add_subplot(1, len(tasks), k + 1, projection="3d")
        ax.set_box_aspect(None, zoom=0.82)
        episodes = [t for t in traces if t["task"] == task]
        for t in episodes:
            p = paths[t["id"]]
            ax.plot(p[:, 0], p[:, 1], p[:, 2], color=TASK_COLOURS.get(task, "grey"), lw=1.2)
            ax.scatter(*p[0], color="black", s=14)
            ax.scatter(*p[-1], color=TASK_COLOURS.get(task, "grey"), marker="x", s=30)
        for axis, set_lim in enumerate((ax.set_xlim, ax.set_ylim, ax.set_zlim)):
            low, high = every[:, axis].min(), every[:, axis].max()
            set_lim(low - 1e-6, high + 1e-6)
        ax.set_xlabel(f"PC1 ({100 * share[0]:.0f} %)", fontsize=8)
        ax.set_ylabel(f"PC2 ({100 * share[1]:.0f} %)", fontsize=8)
        ax.set_zlabel(f"PC3 ({100 * share[2]:.0f} %)", fontsize=8)
        ax.tick_params(labelsize=6)
        ax.set_title(f"{task.capitalize()}: {len(episodes)} episode(s)")
    fig.suptitle("LSTM top layer's h by PCA over all traced steps (dot: the first step, "
                 "x: the last)", fontsize=10)
    fig.subplots_adjust(left=0.01, right=0.97, bottom=0.02, top=0.88, wspace=0.1)
    fig.savefig(out / "fig8_lstm_pca.png", dpi=120, metadata=PNG_METADATA)
    plt.close(fig)


def pick_steps(n, count=3):
    return sorted({round(i * (n - 1) / max(count - 1, 1)) for i in range(count)})


def fig10_attention(traces, out):
    rows = [(t, i) for t in first_per_task(traces) for i in pick_steps(len(t["steps"]))]
    layers = max(t["steps"][i]["attention"].shape[0] for t, i in rows)
    fig, grid = plt.subplots(len(rows), layers, figsize=(1.9 * layers + 1.2, 1.9 * len(rows) + 0.6),
                             squeeze=False, layout="constrained")
    # One scale for every map, up to the largest weight shown (uniform attention is 1/7).
    top = max(t["steps"][i]["attention"].mean(axis=1).max() for t, i in rows)
    image = None
    for r, (t, i) in enumerate(rows):
        attention = t["steps"][i]["attention"]
        tokens = t["model"]["tokens"]
        for layer in range(layers):
            ax = grid[r][layer]
            if layer >= attention.shape[0]:
                ax.axis("off")
                continue
            image = ax.imshow(attention[layer].mean(axis=0), vmin=0, vmax=top, cmap="viridis")
            ax.set_xticks(range(len(tokens)), tokens, fontsize=6, rotation=90)
            ax.set_yticks(range(len(tokens)), tokens, fontsize=6)
            if r == 0:
                ax.set_title(f"layer {layer + 1}", fontsize=9)
            if layer == 0:
                ax.set_ylabel(f"{t['id']}\nstep {i}", fontsize=8)
    fig.colorbar(image, ax=grid, shrink=0.6, label="attention weight")
    fig.suptitle("Transformer self-attention, mean over the heads\n(row: the token that attends; "
                 "ja: joints, pt1-3: encoder (i-b), pt4-6: encoder (i-c))", fontsize=9)
    fig.savefig(out / "fig10_attention.png", dpi=120, metadata=PNG_METADATA)
    plt.close(fig)


def draw_points(ax, step):
    limits = ax.get_xlim(), ax.get_ylim()  # the frame's: points off the image are clipped
    for points, marker in ((step["encoded_points"], "o"), (step["predicted_points"], "x")):
        colours = ENCODER_COLOURS[:len(points)]
        if marker == "o":
            ax.scatter(points[:, 0], points[:, 1], s=22, marker="o", facecolors="none",
                       edgecolors=colours, linewidths=1.0)
        else:
            ax.scatter(points[:, 0], points[:, 1], s=26, marker="x", c=colours, linewidths=1.2)
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])


def show_frame(ax, image):
    # Points are pixel coordinates with (0, 0) the top-left corner of the top-left pixel.
    ax.imshow(image, extent=(0, image.shape[1], image.shape[0], 0), interpolation="nearest")
    ax.set_xticks([])
    ax.set_yticks([])


def fig5_frames(traces, out, columns=8):
    rows = first_per_task(traces)
    fig, grid = plt.subplots(len(rows), columns, figsize=(1.35 * columns, 1.9 * len(rows) + 0.4),
                             squeeze=False)
    for r, t in enumerate(rows):
        shown = pick_steps(len(t["steps"]), columns)  # from the first step to the last
        for c in range(columns):
            ax = grid[r][c]
            if c >= len(shown):
                ax.axis("off")
                continue
            i = shown[c]
            show_frame(ax, frame(t, i))
            draw_points(ax, t["steps"][i])
            ax.set_title(f"step {i}", fontsize=7)
        outcome = "success" if t.get("success") else "failure"
        grid[r][0].set_ylabel(f"{t['task'].capitalize()}\n{outcome}", fontsize=8)
        label = grid[r][0].annotate(f"{t['id']}: \"{t['episode'].get('instruction', '')}\"",
                                    (0, 1.3), xycoords="axes fraction", ha="left", fontsize=8)
        label.set_in_layout(False)
    fig.legend(handles=[
        Line2D([], [], ls="", marker="o", mfc="none", color="red", label="encoded, (i-b)"),
        Line2D([], [], ls="", marker="o", mfc="none", color="cyan", label="encoded, (i-c)"),
        Line2D([], [], ls="", marker="x", color="red", label="predicted next, (i-b)"),
        Line2D([], [], ls="", marker="x", color="cyan", label="predicted next, (i-c)")],
        loc="lower center", ncol=4, fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.savefig(out / "fig5_frames.png", dpi=120, metadata=PNG_METADATA)
    plt.close(fig)


def episode_gif(trace, out, every):
    count, steps = int(trace["frames"]["count"]), trace["steps"]
    video = trace["frames"].get("video")
    fig, axes = plt.subplots(1, 2 if video else 1, figsize=(8, 3.6) if video else (3.6, 3.9),
                             squeeze=False, gridspec_kw={"width_ratios": [4, 3]} if video else {})
    axes = axes[0]
    if video:
        big = axes[0].imshow(frame(trace, 0, "video"))
        axes[0].set_axis_off()
    ax = axes[-1]
    small = ax.imshow(frame(trace, 0), extent=(0, trace["model"]["image_size"],
                                               trace["model"]["image_size"], 0))
    ax.set_xticks([])
    ax.set_yticks([])
    encoded = ax.scatter([], [], s=40, marker="o", facecolors="none", linewidths=1.2)
    predicted = ax.scatter([], [], s=46, marker="x", linewidths=1.5)
    title = fig.suptitle("", fontsize=9)

    def update(i):
        if video:
            big.set_data(frame(trace, i, "video"))
        small.set_data(frame(trace, i))
        step = steps[min(i, len(steps) - 1)]
        for artist, key in ((encoded, "encoded_points"), (predicted, "predicted_points")):
            artist.set_offsets(step[key] if i < len(steps) else np.empty((0, 2)))
            artist.set_edgecolors(ENCODER_COLOURS[:len(step[key])])
        title.set_text(f"{trace['id']}: \"{trace['episode'].get('instruction', '')}\" "
                       f"step {i}/{len(steps)}")
        return []

    fig.tight_layout(rect=(0, 0, 1, 0.92))
    # Every `every`-th frame at a tenth of `every` frames per second: the control rate is 10 Hz,
    # so the GIF keeps real time with fewer frames.
    movie = animation.FuncAnimation(fig, update, frames=range(0, count, every), blit=False)
    movie.save(out / f"episode_{trace['id']}.gif", writer=animation.PillowWriter(fps=10 / every),
               dpi=80)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--model", required=True, help="model bundle folder")
    parser.add_argument("--eval", required=True, help="slv-sim eval (or run) output folder")
    parser.add_argument("--trace", required=True, help="slv-sim trace output folder")
    parser.add_argument("--out", required=True, help="folder for the PNGs and GIFs")
    parser.add_argument("--gif-every", type=int, default=1, metavar="N",
                        help="GIFs show every N-th frame, in real time (default 1: every frame)")
    args = parser.parse_args(argv)
    if args.gif_every < 1:
        parser.error("--gif-every must be at least 1")
    try:
        training = load_training_slvs(args.model)
        er = load_er_results(args.eval)
        if training is not None:
            require(len(training[0]["slv"]) == len(er[0]["slv"]), args.eval,
                    "the ER's SLVs and the training SLVs differ in length")
        traces = load_traces(args.trace)
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        fig9_slv_pca(training, er, out)
        fig8_lstm_pca(traces, out)
        fig10_attention(traces, out)
        fig5_frames(traces, out)
        for t in first_per_task(traces):
            episode_gif(t, out, args.gif_every)
    except InputError as e:
        sys.exit(f"report.py: {e}")
    if training is None:
        print(f"report.py: no training_slvs.json in {args.model}: Fig. 9 shows the ER's SLVs alone")
    print(f"report.py: wrote 4 figures and {len(first_per_task(traces))} GIFs to {out}")


if __name__ == "__main__":
    main()
