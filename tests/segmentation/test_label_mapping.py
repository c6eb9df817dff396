"""Model class names mapped into the builder's label space by name."""

import numpy as np
import pytest

from localnav_ros.segmentation import (
    DEFAULT_MAPPING,
    SegmentationError,
    build_label_mapping,
    load_mapping_table,
    normalise_name,
)
from localnav_ros.vocab import load_labelspace

LABELSPACE = load_labelspace()


def test_names_are_normalised_to_the_label_space_spelling():
    assert normalise_name("windowpane, window") == "windowpane"
    assert normalise_name("Chest of Drawers ") == "chest_of_drawers"
    assert normalise_name("tv-monitor") == "tv_monitor"


def test_label_space_names_map_to_themselves_and_table_entries_rename():
    mapping = build_label_mapping({0: "sofa", 1: "armchair", 2: "chest of drawers"}, LABELSPACE, {"armchair": "chair"})
    assert mapping.lut.tolist() == [LABELSPACE.index("sofa"), LABELSPACE.index("chair"),
                                    LABELSPACE.index("chest_of_drawers")]
    assert mapping.unmapped == ()


def test_unknown_classes_fall_to_void_and_are_listed():
    mapping = build_label_mapping({0: "spaceship", 1: "bed"}, LABELSPACE)
    assert mapping.lut.tolist() == [0, LABELSPACE.index("bed")]
    assert mapping.unmapped == ("spaceship",)


def test_a_table_target_outside_the_label_space_is_an_error():
    with pytest.raises(SegmentationError, match=r"targets \['sofaa'\] are not label-space names"):
        build_label_mapping({0: "couch"}, LABELSPACE, {"couch": "sofaa"})


def test_gaps_in_id2label_are_an_error():
    with pytest.raises(SegmentationError, match="must number its classes 0..1"):
        build_label_mapping({0: "sofa", 2: "bed"}, LABELSPACE)


def test_class_ids_beyond_id2label_are_an_error():
    mapping = build_label_mapping({0: "sofa", 1: "bed"}, LABELSPACE)
    assert mapping.apply(np.array([[1, 0]])).tolist() == [[11, 10]]
    with pytest.raises(SegmentationError, match=r"span 0..5, but its id2label names only 2"):
        mapping.apply(np.array([[0, 5]]))


def test_a_file_without_a_mapping_table_is_an_error(tmp_path):
    path = tmp_path / "table.yaml"
    path.write_text("renames: {a: b}\n")
    with pytest.raises(SegmentationError, match="has no 'mapping:' table"):
        load_mapping_table(path)


def test_every_target_of_the_shipped_ade20k_table_is_an_mpcat40_name():
    table = load_mapping_table(DEFAULT_MAPPING)
    mapping = build_label_mapping(dict(enumerate(table)), LABELSPACE, table)
    assert mapping.unmapped == ()
    assert len(table) > 40
