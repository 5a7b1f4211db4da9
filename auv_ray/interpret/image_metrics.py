"""Does a predicted ego image show the path and the obstacles? Per-class recall, precision and
how much of each class's colour is drawn.

A mean-squared image error cannot tell a world model that sees from one that draws water: the
path is a 1-px line and an obstacle a few dozen pixels among 4,096, so an empty prediction scores
well. These metrics count the pixels that matter instead, from the env's exact colours:

- a true pixel of a class is one whose colour equals that class's colour exactly (the env draws
  without anti-aliasing);
- a predicted pixel belongs to the class whose palette colour is nearest (Euclidean RGB);
- a true pixel is *found* when the prediction has that class within ``tolerance_px`` pixels
  (Chebyshev distance, so a one-pixel shift is not a miss), and a predicted pixel is *matched*
  when the truth has that class within the same distance;
- recall = found / true, precision = matched / predicted (NaN where the denominator is 0);
- obstacle pixels are split by obstacle: those of obstacles visible anywhere in the context
  (``seen``) and those of obstacles that enter the view later (``new``), from the env's per-pixel
  obstacle labels;
- *drawn* (when the palette has ``water``): at the true pixels of a class, how far the predicted
  colour lies from water towards the class colour (its projection on the line from one to the
  other: 0 water, 1 the class colour), averaged. It tells a model that draws a class faintly or
  blurred (recall 0, drawn 0.3) from one that does not draw it at all (drawn near 0).

Counts are kept per step, so episodes pool by adding counts (``pooled_rates``) rather than by
averaging ratios of unequal denominators.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from scipy import ndimage

#: The classes scored, by name; each needs a colour in the palette passed in.
CLASSES = ("path", "static_obstacle", "vessel_obstacle")
OBSTACLE_CLASSES = ("static_obstacle", "vessel_obstacle")
DEFAULT_TOLERANCE_PX = 1


def nearest_colour(images_T_H_W_3: np.ndarray, palette: Mapping[str, Sequence[int]]) -> np.ndarray:
    """[T, H, W] index into ``list(palette)`` of each pixel's nearest palette colour."""
    colours_K_3 = np.asarray(list(palette.values()), dtype=np.float32)
    pixels = np.asarray(images_T_H_W_3, dtype=np.float32)[..., None, :]
    return np.argmin(((pixels - colours_K_3) ** 2).sum(axis=-1), axis=-1)


def exact_masks(
    images_T_H_W_3: np.ndarray,
    palette: Mapping[str, Sequence[int]],
    classes: Sequence[str] = CLASSES,
) -> dict[str, np.ndarray]:
    """[T, H, W] bool per class: pixels whose colour is exactly the class's palette colour."""
    images = np.asarray(images_T_H_W_3)
    return {name: (images == np.asarray(palette[name])).all(axis=-1) for name in classes}


def predicted_masks(
    images_T_H_W_3: np.ndarray,
    palette: Mapping[str, Sequence[int]],
    classes: Sequence[str] = CLASSES,
) -> dict[str, np.ndarray]:
    """[T, H, W] bool per class: pixels whose nearest palette colour is the class's."""
    nearest = nearest_colour(images_T_H_W_3, palette)
    names = list(palette)
    return {name: nearest == names.index(name) for name in classes}


def dilate(masks_T_H_W: np.ndarray, tolerance_px: int) -> np.ndarray:
    """Each frame's mask grown by ``tolerance_px`` pixels in every direction (a square)."""
    masks = np.asarray(masks_T_H_W, dtype=bool)
    if tolerance_px <= 0:
        return masks
    size = 2 * int(tolerance_px) + 1
    return ndimage.maximum_filter(masks, size=(1, size, size), mode="constant", cval=False)


def seen_in_context(labels_T_H_W: np.ndarray, context: int) -> np.ndarray:
    """Sorted obstacle labels (> 0) that appear in any of the first ``context`` label maps."""
    labels = np.unique(np.asarray(labels_T_H_W)[:context])
    return labels[labels > 0]


def class_counts(
    true_images_T: np.ndarray,
    pred_images_T: np.ndarray,
    palette: Mapping[str, Sequence[int]],
    labels_T: np.ndarray | None = None,
    context: int = 0,
    tolerance_px: int = DEFAULT_TOLERANCE_PX,
) -> dict[str, np.ndarray]:
    """Per-step pixel counts ``[T]`` for each class (see the module docstring).

    Keys: ``{class}_true``, ``{class}_found``, ``{class}_pred``, ``{class}_matched``, with a
    ``water`` colour in the palette ``{class}_drawn`` (the sum of the drawn shares over the true
    pixels, a float) and, for the obstacle classes when ``labels_T`` (the env's obstacle label
    maps, 0 = none) is given, ``{class}_seen_true`` / ``_seen_found`` (obstacles visible in the
    first ``context`` frames) and ``{class}_new_true`` / ``_new_found`` (the others).
    """
    true_images_T, pred_images_T = np.asarray(true_images_T), np.asarray(pred_images_T)
    if true_images_T.shape != pred_images_T.shape:
        raise ValueError(
            f"true {true_images_T.shape} and predicted {pred_images_T.shape} images must match"
        )
    truth = exact_masks(true_images_T, palette)
    prediction = predicted_masks(pred_images_T, palette)
    seen = None if labels_T is None else np.isin(labels_T, seen_in_context(labels_T, context))
    counts: dict[str, np.ndarray] = {}
    for name in CLASSES:
        true_mask, pred_mask = truth[name], prediction[name]
        found = true_mask & dilate(pred_mask, tolerance_px)
        counts[f"{name}_true"] = true_mask.sum(axis=(1, 2))
        counts[f"{name}_found"] = found.sum(axis=(1, 2))
        counts[f"{name}_pred"] = pred_mask.sum(axis=(1, 2))
        counts[f"{name}_matched"] = (pred_mask & dilate(true_mask, tolerance_px)).sum(axis=(1, 2))
        if "water" in palette:
            share_T_H_W = drawn_share(pred_images_T, palette["water"], palette[name])
            counts[f"{name}_drawn"] = np.where(true_mask, share_T_H_W, 0.0).sum(axis=(1, 2))
        if seen is not None and name in OBSTACLE_CLASSES:
            for group, member in (("seen", seen), ("new", ~seen)):
                counts[f"{name}_{group}_true"] = (true_mask & member).sum(axis=(1, 2))
                counts[f"{name}_{group}_found"] = (found & member).sum(axis=(1, 2))
    return counts


def drawn_share(
    images_T_H_W_3: np.ndarray, water_rgb: Sequence[int], class_rgb: Sequence[int]
) -> np.ndarray:
    """[T, H, W] each pixel's colour projected on the line from water (0) to the class colour
    (1); not clipped, so a colour beyond the class's reads above 1."""
    water = np.asarray(water_rgb, dtype=np.float64)
    towards = np.asarray(class_rgb, dtype=np.float64) - water
    return (np.asarray(images_T_H_W_3, dtype=np.float64) - water) @ towards / (towards @ towards)


def rate_names(counts: Mapping[str, np.ndarray]) -> list[str]:
    """The rate columns ``counts`` supports: ``path_recall``, ``static_obstacle_seen_recall``..."""
    names = []
    for name in CLASSES:
        names += [f"{name}_recall", f"{name}_precision"]
        if f"{name}_drawn" in counts:
            names.append(f"{name}_drawn")
        for group in ("seen", "new"):
            if f"{name}_{group}_true" in counts:
                names.append(f"{name}_{group}_recall")
    return names


def _ratio(numerator: np.ndarray, denominator: np.ndarray) -> np.ndarray:
    numerator, denominator = np.asarray(numerator, float), np.asarray(denominator, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(denominator > 0, numerator / np.maximum(denominator, 1), np.nan)


def rates(counts: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Recall and precision per step from :func:`class_counts` (or pooled) counts."""
    out = {}
    for name in rate_names(counts):
        stem, kind = name.rsplit("_", 1)
        if kind == "recall":
            out[name] = _ratio(counts[f"{stem}_found"], counts[f"{stem}_true"])
        elif kind == "drawn":
            out[name] = _ratio(counts[name], counts[f"{stem}_true"])
        else:
            out[name] = _ratio(counts[f"{stem}_matched"], counts[f"{stem}_pred"])
    return out


def pooled_counts(counts_per_episode: Sequence[Mapping[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Counts added over episodes step by step; a shorter episode adds nothing past its end
    (pixel counts as integers, the drawn sums as floats)."""
    keys = set.intersection(*(set(c) for c in counts_per_episode))
    n_steps = max(len(next(iter(c.values()))) for c in counts_per_episode)
    pooled = {
        key: np.zeros(n_steps, dtype=np.float64 if key.endswith("_drawn") else np.int64)
        for key in sorted(keys)
    }
    for counts in counts_per_episode:
        for key, total in pooled.items():
            total[: len(counts[key])] += np.asarray(counts[key], dtype=total.dtype)
    return pooled
