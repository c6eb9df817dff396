"""Model class names -> label-space indices: the table that lets any segmentation model feed the builder.

A Mask2Former checkpoint names its classes in its own vocabulary (ADE20K's "windowpane",
COCO's "dining table"); the scene-graph builder reads indices of its label space (mpcat40 by
default). The mapping is by name, so it survives models whose class order differs: a YAML table
renames model classes to label-space names, names already in the label space map to themselves,
and everything else falls to one fallback label (void), counted so a user sees what the model
sees that the graph ignores.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from localnav_ros.segmentation.errors import SegmentationError
from localnav_ros.vocab import LabelSpace


def normalise_name(name: str) -> str:
    """A class name in the label-space spelling: first synonym, lower case, words joined by '_'.

    ADE20K names carry synonyms ("windowpane, window") and stray spaces ("bed "); label spaces
    use snake_case ("chest_of_drawers").
    """
    first = str(name).split(",")[0].strip().lower()
    return re.sub(r"[\s\-/]+", "_", first)


def load_mapping_table(path: Path | str) -> dict[str, str]:
    """The `mapping: {model_name: labelspace_name}` table of a YAML file, names normalised.

    Raises SegmentationError naming the file when it is missing or not such a table.
    """
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise SegmentationError(f"cannot read label mapping table {path}: {exc}") from exc
    table = data.get("mapping") if isinstance(data, dict) else None
    if not isinstance(table, dict):
        raise SegmentationError(f"{path} has no 'mapping:' table of model class name -> label-space name")
    return {normalise_name(k): normalise_name(v) for k, v in table.items()}


@dataclass(frozen=True)
class LabelMapping:
    """A lookup table from model class ids to label-space indices.

    Attributes:
        lut: (num_model_classes,) uint16; lut[model_id] is the label-space index.
        unmapped: model class names that fell to the fallback label, in model id order.
        fallback_label: the label-space index of everything unmapped.
    """

    lut: np.ndarray
    unmapped: tuple[str, ...]
    fallback_label: int

    def apply(self, class_ids: np.ndarray) -> np.ndarray:
        """A (H, W) uint16 label image for a (H, W) image of model class ids.

        Raises SegmentationError when an id lies outside the model's classes (a model whose
        id2label does not cover its outputs).
        """
        ids = np.asarray(class_ids)
        if ids.size and (ids.min() < 0 or ids.max() >= self.lut.size):
            raise SegmentationError(
                f"model class ids span {ids.min()}..{ids.max()}, but its id2label names only {self.lut.size} "
                "classes; fix the model's config.json id2label"
            )
        return self.lut[ids.astype(np.intp)]


def build_label_mapping(
    id2label: Mapping[int, str],
    labelspace: LabelSpace,
    table: Mapping[str, str] | None = None,
    fallback_name: str = "void",
) -> LabelMapping:
    """The mapping of a model's id2label onto labelspace through table (normalised names).

    Raises SegmentationError when the fallback or a table target is not in the label space
    (a typo in the table would otherwise silently drop a class), or when id2label has gaps.
    """
    by_name = {normalise_name(name): index for index, name in labelspace.names.items()}
    if normalise_name(fallback_name) not in by_name:
        raise SegmentationError(f"fallback label {fallback_name!r} is not in the label space; use one of {sorted(by_name)}")
    fallback = by_name[normalise_name(fallback_name)]
    table = dict(table or {})
    bad_targets = sorted({v for v in table.values() if v not in by_name})
    if bad_targets:
        raise SegmentationError(f"mapping table targets {bad_targets} are not label-space names; known: {sorted(by_name)}")
    ids = sorted(int(i) for i in id2label)
    if ids != list(range(len(ids))):
        raise SegmentationError(f"model id2label must number its classes 0..{len(ids) - 1}, got ids {ids[:10]}...")
    lut = np.full(len(ids), fallback, dtype=np.uint16)
    unmapped = []
    for model_id in ids:
        name = normalise_name(id2label[model_id])
        target = table.get(name, name)
        if target in by_name:
            lut[model_id] = by_name[target]
        else:
            unmapped.append(name)
    return LabelMapping(lut=lut, unmapped=tuple(unmapped), fallback_label=fallback)
