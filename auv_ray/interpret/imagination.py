"""Pictures and numbers for world-model predictions against what really happened (thesis §5.2).

Inputs are plain arrays for one episode window of ``C + H`` steps: the true observations, the
decoded predictions (posterior reconstructions for the ``C`` context steps, open-loop imagination
for the ``H`` steps after), and ``context`` = C. Outputs: a truth / prediction / error strip
(PNG), an animated GIF of truth beside prediction, a dense-feature plot, per-step errors, and a
summary of how the error grows with the horizon across episodes.

Error definitions: ``image_mse`` is the mean over pixels and channels of the squared difference of
the images scaled to [0, 1]; ``dense_mse`` is the mean over the dense features of the squared
difference in the observation's own (scaled) units; ``range_mse`` the same for the rangefinder's
closeness (per ray or per sector, 0 = nothing within range). Two yardsticks that a world model
must beat to be informative:

- ``*_hold``: the trivial forecast "nothing changes after the context" (the last context
  observation repeated), defined after the context;
- ``*_empty``: a *nothing-there* forecast, defined at every step: for the image the frame of
  water, own trail and own vessel only (what a model that has not learned the path and the
  obstacles draws), for the rangefinder closeness 0 on every ray. An empty prediction matches it.

Whether the prediction shows the path and the obstacles at all is counted per class by
:mod:`auv_ray.interpret.image_metrics`; ``class_summary`` and ``summary_markdown`` report it.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from auv_ray.evaluation.formatting import shown
from auv_ray.interpret import image_metrics

STRIP_COLUMNS = 9  # time steps shown in a strip
STRIP_SCALE = 3  # nearest-neighbour upscaling of each 64x64 frame
GIF_SCALE = 3
GIF_FRAME_MS = 250
ERROR_GAIN = 2.0  # error images show min(1, gain * |truth - prediction|) (mean over channels)
LABEL_HEIGHT_PX = 16
ROW_LABEL_WIDTH_PX = 78
BACKGROUND = (255, 255, 255)
ERROR_NAMES = (
    "image_mse",
    "dense_mse",
    "image_mse_hold",
    "dense_mse_hold",
    "image_mse_empty",
    "range_mse",
    "range_mse_hold",
    "range_mse_empty",
)
#: Marked steps after the context in tables: +1, +5, +10, +15, +30 and the last.
HORIZON_MARKS = (1, 5, 10, 15, 30)
ERROR_FIELDS = ("step", "phase") + ERROR_NAMES


def _mse_per_step(a_T: np.ndarray, b_T: np.ndarray, scale: float) -> np.ndarray:
    diff = (np.asarray(a_T, dtype=np.float64) - np.asarray(b_T, dtype=np.float64)) / scale
    if not len(diff):
        return np.zeros(0)
    return (diff**2).reshape(len(diff), -1).mean(axis=1)


def per_step_errors(
    true_images_T: np.ndarray | None,
    pred_images_T: np.ndarray | None,
    true_dense_T: np.ndarray | None,
    pred_dense_T: np.ndarray | None,
    context: int,
    *,
    empty_images_T: np.ndarray | None = None,
    true_ranges_T: np.ndarray | None = None,
    pred_ranges_T: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """Per step ``[T]``: the model's errors and their yardsticks (:data:`ERROR_NAMES`).

    ``empty_images_T`` are the nothing-there frames of the same steps; ``*_ranges_T`` the true
    and predicted rangefinder closeness ``[T, rays or sectors]``. Entries are NaN where a
    modality is absent and, for ``*_hold``, in the context.
    """
    lengths = [len(a) for a in (true_images_T, true_dense_T, true_ranges_T) if a is not None]
    if not lengths:
        raise ValueError("need true images, dense features or ranges to compute errors")
    n_steps = lengths[0]
    if not 1 <= context <= n_steps:
        raise ValueError(f"context must lie in [1, {n_steps}], got {context}")
    errors = {name: np.full(n_steps, np.nan) for name in ERROR_NAMES}
    for key, truth, pred, scale in (
        ("image", true_images_T, pred_images_T, 255.0),
        ("dense", true_dense_T, pred_dense_T, 1.0),
        ("range", true_ranges_T, pred_ranges_T, 1.0),
    ):
        if truth is None or pred is None:
            continue
        errors[f"{key}_mse"] = _mse_per_step(truth, pred, scale)
        held = np.repeat(np.asarray(truth)[context - 1 : context], n_steps - context, axis=0)
        errors[f"{key}_mse_hold"][context:] = _mse_per_step(
            np.asarray(truth)[context:], held, scale
        )
    if true_images_T is not None and empty_images_T is not None:
        errors["image_mse_empty"] = _mse_per_step(true_images_T, empty_images_T, 255.0)
    if true_ranges_T is not None:
        errors["range_mse_empty"] = _mse_per_step(
            true_ranges_T, np.zeros_like(np.asarray(true_ranges_T, dtype=float)), 1.0
        )
    return errors


def write_errors_csv(errors: dict[str, np.ndarray], context: int, path: Path) -> Path:
    """One row per step: ``step, phase (context|imagined)`` and the :data:`ERROR_NAMES` errors."""
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(ERROR_FIELDS)
        for t in range(len(errors["image_mse"])):
            phase = "context" if t < context else "imagined"
            writer.writerow([t, phase, *(_csv_float(errors[name][t]) for name in ERROR_NAMES)])
    return path


def _csv_float(value: float) -> str:
    return "" if not math.isfinite(value) else f"{value:.6g}"


def strip_steps(n_steps: int, context: int, columns: int = STRIP_COLUMNS) -> list[int]:
    """Readable subset of steps: the last context step, then evenly over the imagined horizon."""
    if n_steps <= columns:
        return list(range(n_steps))
    start = max(context - 1, 0)
    steps = np.unique(np.round(np.linspace(start, n_steps - 1, columns)).astype(int))
    return [int(s) for s in steps]


def error_image(true_HxWx3: np.ndarray, pred_HxWx3: np.ndarray) -> np.ndarray:
    """|truth − prediction| as a heat image [H, W, 3] uint8 (black = equal, yellow = large)."""
    import matplotlib

    diff = (
        np.abs(true_HxWx3.astype(np.float64) - pred_HxWx3.astype(np.float64)).mean(axis=-1) / 255.0
    )
    heat = matplotlib.colormaps["inferno"](np.clip(ERROR_GAIN * diff, 0.0, 1.0))[..., :3]
    return (heat * 255).round().astype(np.uint8)


def _upscale(image_HxWx3: np.ndarray, scale: int) -> Image.Image:
    image = Image.fromarray(np.asarray(image_HxWx3, dtype=np.uint8))
    return image.resize((image.width * scale, image.height * scale), Image.NEAREST)


def image_strip(
    true_images_T: np.ndarray,
    pred_images_T: np.ndarray,
    context: int,
    path: Path,
    columns: int = STRIP_COLUMNS,
    scale: int = STRIP_SCALE,
) -> Path:
    """Rows truth / prediction / |error| at a subset of steps, each frame upscaled ``scale``×."""
    steps = strip_steps(len(true_images_T), context, columns)
    tile_h, tile_w = true_images_T.shape[1] * scale, true_images_T.shape[2] * scale
    gap = 2
    width = ROW_LABEL_WIDTH_PX + len(steps) * (tile_w + gap)
    height = LABEL_HEIGHT_PX + 3 * (tile_h + gap)
    canvas = Image.new("RGB", (width, height), BACKGROUND)
    draw = ImageDraw.Draw(canvas)
    for row, name in enumerate(("truth", "prediction", "|error|")):
        draw.text(
            (4, LABEL_HEIGHT_PX + row * (tile_h + gap) + tile_h // 2 - 6), name, fill=(0, 0, 0)
        )
    for column, t in enumerate(steps):
        x = ROW_LABEL_WIDTH_PX + column * (tile_w + gap)
        phase = "ctx" if t < context else f"+{t - context + 1}"
        draw.text((x + 2, 2), f"t={t} ({phase})", fill=(0, 0, 0) if t < context else (170, 0, 0))
        tiles = (
            true_images_T[t],
            pred_images_T[t],
            error_image(true_images_T[t], pred_images_T[t]),
        )
        for row, tile in enumerate(tiles):
            canvas.paste(_upscale(tile, scale), (x, LABEL_HEIGHT_PX + row * (tile_h + gap)))
    canvas.save(path)
    return path


def truth_vs_prediction_gif(
    true_images_T: np.ndarray,
    pred_images_T: np.ndarray,
    context: int,
    path: Path,
    scale: int = GIF_SCALE,
) -> Path:
    """Animated GIF: truth (left) beside prediction (right), a caption with step and phase."""
    frames = []
    tile_h, tile_w = true_images_T.shape[1] * scale, true_images_T.shape[2] * scale
    for t in range(len(true_images_T)):
        frame = Image.new("RGB", (2 * tile_w + 6, tile_h + LABEL_HEIGHT_PX), BACKGROUND)
        frame.paste(_upscale(true_images_T[t], scale), (0, LABEL_HEIGHT_PX))
        frame.paste(_upscale(pred_images_T[t], scale), (tile_w + 6, LABEL_HEIGHT_PX))
        phase = "context (observed)" if t < context else f"imagined +{t - context + 1}"
        ImageDraw.Draw(frame).text((4, 2), f"truth | prediction   t={t}  {phase}", fill=(0, 0, 0))
        frames.append(frame)
    palette = _shared_palette(true_images_T, pred_images_T)
    indexed = [frame.quantize(palette=palette, dither=Image.Dither.NONE) for frame in frames]
    indexed[0].save(
        path, save_all=True, append_images=indexed[1:], duration=GIF_FRAME_MS, loop=0, optimize=True
    )
    return path


def _shared_palette(true_images_T: np.ndarray, pred_images_T: np.ndarray) -> Image.Image:
    """One GIF palette for a whole animation, used without dithering (a third of the size of
    per-frame palettes): every exact colour of the true frames (the env draws a handful), white and
    black for the caption, and the rest median-cut from a sample of predicted frames."""
    exact = np.unique(
        np.concatenate(
            [true_images_T.reshape(-1, 3), np.array([[255, 255, 255], [0, 0, 0]], dtype=np.uint8)]
        ),
        axis=0,
    )[:64]
    sample = np.asarray(pred_images_T[:: max(1, len(pred_images_T) // 8)], dtype=np.uint8)
    quantized = Image.fromarray(sample.reshape(-1, sample.shape[2], 3)).quantize(
        256 - len(exact), dither=Image.Dither.NONE
    )
    learned = np.array(quantized.getpalette()[: 3 * (256 - len(exact))], dtype=np.uint8).reshape(
        -1, 3
    )
    colours = np.concatenate([exact, learned]).astype(np.uint8)
    palette = Image.new("P", (1, 1))
    palette.putpalette(colours.flatten().tolist() + [0] * (768 - colours.size))
    return palette


def dense_plot(
    true_dense_TxD: np.ndarray,
    pred_dense_TxD: np.ndarray,
    context: int,
    names: Sequence[str],
    path: Path,
) -> Path:
    """One panel per dense feature: truth and prediction over time, context end marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n_features = true_dense_TxD.shape[1]
    n_cols = min(4, n_features)
    n_rows = math.ceil(n_features / n_cols)
    fig, axes = plt.subplots(
        n_rows, n_cols, figsize=(3.2 * n_cols, 2.4 * n_rows), dpi=90, squeeze=False
    )
    steps = np.arange(len(true_dense_TxD))
    for i, ax in enumerate(axes.flat):
        if i >= n_features:
            ax.axis("off")
            continue
        ax.plot(steps, true_dense_TxD[:, i], color="black", label="truth")
        ax.plot(steps, pred_dense_TxD[:, i], color="tab:red", linestyle="--", label="prediction")
        ax.axvspan(-0.5, context - 0.5, color="tab:blue", alpha=0.1, label="context")
        ax.set_title(names[i] if i < len(names) else f"dense[{i}]", fontsize=9)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7)
    fig.supxlabel("step", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def rangefinder_plot(
    true_closeness_TxR: np.ndarray,
    pred_closeness_TxR: np.ndarray,
    angles_rad_R: np.ndarray,
    range_m: float,
    context: int,
    path: Path,
    columns: int = STRIP_COLUMNS,
) -> Path:
    """The rangefinder around the vessel (bow up, starboard right) at the strip's steps: the
    measured distance per ray or sector (grey, filled) and the predicted one (red).

    Closeness ``c`` is drawn at distance ``(1 − c)·range_m``; 0 (nothing within range) lies on
    the outer circle.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = strip_steps(len(true_closeness_TxR), context, columns)
    order = np.argsort(angles_rad_R)
    theta = np.append(angles_rad_R[order], angles_rad_R[order][0] + 2 * np.pi)
    fig, axes = plt.subplots(
        1, len(steps), figsize=(2.2 * len(steps), 2.6), dpi=90, subplot_kw={"projection": "polar"}
    )
    for ax, t in zip(np.atleast_1d(axes), steps, strict=True):
        for values, style in ((true_closeness_TxR[t], "truth"), (pred_closeness_TxR[t], "pred")):
            ordered = np.clip(np.asarray(values, dtype=float)[order], 0.0, 1.0)
            distance_m = np.append(ordered, ordered[0])
            distance_m = (1.0 - distance_m) * range_m
            if style == "truth":
                ax.fill(theta, distance_m, color="0.75", label="measured")
            else:
                ax.plot(theta, distance_m, color="tab:red", linewidth=1.2, label="predicted")
        ax.set_theta_zero_location("N")
        ax.set_theta_direction(-1)  # positive body angles to starboard, on the right
        ax.set_ylim(0, range_m)
        ax.set_xticks([])
        ax.set_yticks([range_m / 2, range_m])
        ax.tick_params(labelsize=6)
        phase = "context" if t < context else f"+{t - context + 1}"
        ax.set_title(f"t={t} ({phase})", fontsize=8, color="black" if t < context else "darkred")
    np.atleast_1d(axes)[0].legend(fontsize=6, loc="lower left", bbox_to_anchor=(-0.3, -0.35))
    fig.suptitle(f"rangefinder distance [m], bow up, {range_m:g} m range", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def horizon_summary(
    errors_per_episode: list[dict[str, np.ndarray]], context: int
) -> dict[str, np.ndarray]:
    """Per step across episodes: mean and std of each error, and how many episodes reached it."""
    n_steps = max(len(e["image_mse"]) for e in errors_per_episode)
    lengths = np.array([len(e["image_mse"]) for e in errors_per_episode])
    summary: dict[str, np.ndarray] = {"step": np.arange(n_steps)}
    summary["episodes"] = (lengths[:, None] > np.arange(n_steps)[None, :]).sum(axis=0)
    for name in ERROR_NAMES:
        table = np.full((len(errors_per_episode), n_steps), np.nan)
        for row, errors in enumerate(errors_per_episode):
            table[row, : len(errors[name])] = errors[name]
        counts = np.isfinite(table).sum(axis=0)
        with np.errstate(invalid="ignore"):
            mean = np.where(counts > 0, np.nansum(table, axis=0) / np.maximum(counts, 1), np.nan)
            var = np.where(
                counts > 0, np.nansum((table - mean) ** 2, axis=0) / np.maximum(counts, 1), np.nan
            )
        summary[f"{name}_mean"] = mean
        summary[f"{name}_std"] = np.sqrt(var)
    summary["phase"] = np.array(["context" if t < context else "imagined" for t in range(n_steps)])
    return summary


def write_summary_csv(summary: dict[str, np.ndarray], path: Path) -> Path:
    fields = (
        "step",
        "phase",
        "episodes",
        *(f"{name}_{stat}" for name in ERROR_NAMES for stat in ("mean", "std")),
    )
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(fields)
        for t in range(len(summary["step"])):
            writer.writerow(
                [
                    int(summary["step"][t]),
                    summary["phase"][t],
                    int(summary["episodes"][t]),
                    *(_csv_float(float(summary[f][t])) for f in fields[3:]),
                ]
            )
    return path


_PANELS = (
    ("image_mse", "image MSE [0-1 scale]", "nothing there (water, own trail and vessel)"),
    ("dense_mse", "dense MSE", None),
    ("range_mse", "rangefinder closeness MSE", "nothing there (closeness 0)"),
)


def plot_summary(summary: dict[str, np.ndarray], context: int, path: Path) -> Path:
    """Mean error (± std across episodes) against step, one panel per modality present, with
    the hold-last-frame and, where defined, the nothing-there yardsticks."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [p for p in _PANELS if np.isfinite(summary[f"{p[0]}_mean"]).any()] or [_PANELS[0]]
    fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 3.6), dpi=90, squeeze=False)
    for ax, (name, title, empty_label) in zip(axes[0], panels, strict=True):
        mean, std = summary[f"{name}_mean"], summary[f"{name}_std"]
        ax.plot(summary["step"], mean, color="tab:red", label="world model")
        ax.fill_between(
            summary["step"], np.maximum(mean - std, 0), mean + std, color="tab:red", alpha=0.2
        )
        ax.plot(
            summary["step"],
            summary[f"{name}_hold_mean"],
            color="grey",
            linestyle="--",
            label="hold last context frame",
        )
        if empty_label and np.isfinite(summary[f"{name}_empty_mean"]).any():
            ax.plot(
                summary["step"],
                summary[f"{name}_empty_mean"],
                color="tab:blue",
                linestyle=":",
                label=empty_label,
            )
        ax.set_xlabel("step (imagination starts after the shaded context)")
        ax.set_title(
            f"{title}, mean ± std over {int(summary['episodes'].max())} episodes", fontsize=9
        )
        _finish_axes(ax, context)
    return _save(fig, path)


def _finish_axes(ax, context: int) -> None:
    """The context shaded, a grid and the legend."""
    ax.axvspan(-0.5, context - 0.5, color="tab:blue", alpha=0.1, label="context (posterior)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def class_summary(
    counts_per_episode: Sequence[dict[str, np.ndarray]], context: int
) -> dict[str, np.ndarray]:
    """Per step: recall, precision and drawn share per class from counts pooled over episodes, plus
    ``"context"``, the same rates pooled over the context's reconstructions (one value each)."""
    pooled = image_metrics.pooled_counts(counts_per_episode)
    summary: dict[str, np.ndarray] = {"step": np.arange(len(next(iter(pooled.values()))))}
    summary.update(image_metrics.rates(pooled))
    context_counts = {key: value[:context].sum(keepdims=True) for key, value in pooled.items()}
    summary["context"] = {k: float(v[0]) for k, v in image_metrics.rates(context_counts).items()}
    summary["true_pixels"] = {
        key: int(value.sum()) for key, value in pooled.items() if key.endswith("_true")
    }
    return summary


def write_class_csv(classes: dict, context: int, path: Path) -> Path:
    """One row per step: ``step, phase`` and every recall, precision and drawn column."""
    names = [k for k in classes if k not in ("step", "context", "true_pixels")]
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(("step", "phase", *names))
        for t in classes["step"].tolist():
            phase = "context" if t < context else "imagined"
            writer.writerow([t, phase, *(_csv_float(float(classes[n][t])) for n in names)])
    return path


def plot_class_summary(classes: dict, context: int, path: Path) -> Path:
    """Recall (solid), precision (dotted) and drawn share (grey) per class against step."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(14, 3.6), dpi=90)
    for ax, name in zip(axes, image_metrics.CLASSES, strict=True):
        for column, style, label in (
            (f"{name}_recall", "-", "recall"),
            (f"{name}_seen_recall", "--", "recall, obstacles seen in the context"),
            (f"{name}_new_recall", "-.", "recall, obstacles entering later"),
            (f"{name}_precision", ":", "precision"),
            (f"{name}_drawn", "-", "drawn share of the colour at true pixels"),
        ):
            if column in classes and np.isfinite(classes[column]).any():
                colour = "0.55" if column.endswith("_drawn") else None
                ax.plot(
                    classes["step"], classes[column], linestyle=style, color=colour, label=label
                )
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(name.replace("_", " "), fontsize=9)
        ax.set_xlabel("step")
        _finish_axes(ax, context)
    return _save(fig, path)


def _marks(n_steps: int, context: int) -> list[int]:
    horizon = n_steps - context
    return sorted({k for k in (*HORIZON_MARKS, horizon) if 0 < k <= horizon})


def _cell(value: float) -> str:
    return shown(value, significant=4)


_ERROR_ROWS = (
    ("image_mse", "image MSE, world model"),
    ("image_mse_hold", "image MSE, hold last context frame"),
    ("image_mse_empty", "image MSE, nothing there"),
    ("dense_mse", "dense MSE, world model"),
    ("dense_mse_hold", "dense MSE, hold last context frame"),
    ("range_mse", "rangefinder MSE, world model"),
    ("range_mse_hold", "rangefinder MSE, hold last context frame"),
    ("range_mse_empty", "rangefinder MSE, nothing there"),
)


def summary_table(
    summary: dict[str, np.ndarray], context: int, classes: dict | None = None
) -> list[str]:
    """Markdown rows: each error and yardstick, and each class rate, in the context (mean over
    its steps; pooled counts for rates) and at the marked steps after it."""
    marks = _marks(len(summary["step"]), context)
    lines = [
        "| quantity | context (posterior) | " + " | ".join(f"+{k}" for k in marks) + " |",
        "|---|---|" + "---|" * len(marks),
    ]
    for name, label in _ERROR_ROWS:
        mean = summary[f"{name}_mean"]
        if not np.isfinite(mean).any():
            continue
        ctx = float(np.nanmean(mean[:context])) if np.isfinite(mean[:context]).any() else math.nan
        cells = [_cell(ctx), *(_cell(float(mean[context + k - 1])) for k in marks)]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    for name in [] if classes is None else classes["context"]:
        values = classes[name]
        cells = [
            _cell(classes["context"][name]),
            *(_cell(float(values[context + k - 1])) for k in marks),
        ]
        lines.append(f"| {name.replace('_', ' ')} | " + " | ".join(cells) + " |")
    return lines


def summary_markdown(
    summary: dict[str, np.ndarray], context: int, checkpoint: str, classes: dict | None = None
) -> str:
    """The error table, the per-class table and a few lines on how the error grows."""
    lines = [f"# Imagination: `{checkpoint}`", ""]
    n_steps = len(summary["step"])
    lines += [
        f"Episodes: {int(summary['episodes'].max())}; context {context} real steps "
        f"(reconstructed by the posterior), horizon {n_steps - context} imagined steps (the prior "
        "driven by the actions really taken). Rates pool the pixel counts of all episodes; a true "
        f"pixel is found when the prediction has its class within "
        f"{image_metrics.DEFAULT_TOLERANCE_PX} px; *drawn* is how far the predicted colour at "
        "the true pixels lies from water towards the class's colour (0 water, 1 the colour).",
        "",
        *summary_table(summary, context, classes),
        "",
    ]
    for name, label in (
        ("image_mse", "Image"),
        ("range_mse", "Rangefinder"),
        ("dense_mse", "Dense"),
    ):
        mean = summary[f"{name}_mean"]
        finite = np.flatnonzero(np.isfinite(mean[context:]))
        ctx = float(np.nanmean(mean[:context])) if finite.size else math.nan
        if not finite.size or not ctx > 0:
            continue
        last = context + finite[-1]
        hold = summary[f"{name}_hold_mean"][last]
        lines.append(
            f"- {label}: at the last imagined step (+{last - context + 1}) the error is "
            f"{mean[last] / ctx:.1f}× the context (reconstruction) error; holding the last "
            f"context frame would give {hold:.4g} there."
        )
    if classes is not None:
        pixels = ", ".join(f"{k[:-5]} {v}" for k, v in classes["true_pixels"].items())
        lines.append(f"- True pixels over all steps and episodes: {pixels}.")
    lines += ["", "![error over the horizon](error_vs_horizon.png)", ""]
    if classes is not None:
        lines += ["![recall and precision over the horizon](classes_vs_horizon.png)", ""]
    return "\n".join(lines)
