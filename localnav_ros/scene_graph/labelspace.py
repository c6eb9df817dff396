"""Label spaces in Hydra's YAML layout: category index <-> name, and which labels are objects."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

DEFAULT_LABELSPACE = Path(__file__).resolve().parents[2] / "config" / "label_spaces" / "localnav_mpcat40.yaml"


@dataclass(frozen=True)
class LabelSpace:
    """Names of semantic labels and the subset that become object nodes."""

    names: dict[int, str]
    object_labels: frozenset[int]
    invalid_labels: frozenset[int] = frozenset()

    def name(self, label: int) -> str:
        """Name of a label, or 'label_<n>' for one the file does not name."""
        return self.names.get(label, f"label_{label}")

    def index(self, name: str) -> int:
        """Label index of a name; raises KeyError naming the label space's size."""
        for label, label_name in self.names.items():
            if label_name == name:
                return label
        raise KeyError(f"label {name!r} is not in this label space of {len(self.names)} labels")


def load_labelspace(path: Path | str = DEFAULT_LABELSPACE) -> LabelSpace:
    """Read a Hydra label-space YAML file (label_names, object_labels)."""
    data = yaml.safe_load(Path(path).read_text())
    names = {int(entry["label"]): str(entry["name"]) for entry in data.get("label_names", [])}
    objects = frozenset(int(v) for v in data.get("object_labels", names))
    invalid = frozenset(int(v) for v in data.get("invalid_labels", []))
    return LabelSpace(names=names, object_labels=objects, invalid_labels=invalid)
