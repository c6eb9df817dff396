"""Prompt text: the exact golden text, the styles, the sections and the token budget."""

from __future__ import annotations

import os
import re
from dataclasses import replace
from pathlib import Path

import pytest

from localnav_ros.prompting import (
    WORDINGS,
    ImageSummary,
    PromptError,
    PromptStyle,
    SectionOrder,
    TextConfig,
    estimate_tokens,
    parse_style,
    prompt_text,
)
from localnav_ros.scene_graph.types import RoomNode
from tests.prompting.scenes import fixed_graph, fixed_history, large_graph

GOLDEN = Path(__file__).resolve().parents[1] / "resources" / "prompting"


def check_golden(name: str, text: str) -> None:
    """Compare text with a golden file; LOCALNAV_UPDATE_GOLDEN=1 rewrites it instead."""
    path = GOLDEN / name
    if os.environ.get("LOCALNAV_UPDATE_GOLDEN") == "1":
        path.write_text(text)
    assert text == path.read_text()


@pytest.mark.parametrize("style", list(PromptStyle))
def test_text_of_the_fixed_graph_matches_its_golden_file(style: PromptStyle) -> None:
    text = prompt_text(fixed_graph(), "a sofa", fixed_history(), TextConfig(style=style))
    check_golden(f"fixed_graph_{style.value}.txt", text.text)


def test_text_with_images_matches_its_golden_file() -> None:
    text = prompt_text(
        fixed_graph(),
        "a chair with a person sitting on it",
        fixed_history(),
        camera=ImageSummary((1, 2)),
        panorama=ImageSummary((3, 5, 7), views=6, room_id=1),
    )
    check_golden("fixed_graph_with_images.txt", text.text)


def test_sections_come_in_the_papers_order() -> None:
    text = prompt_text(fixed_graph(), "a sofa", camera=ImageSummary(()), panorama=ImageSummary((), 4)).text
    heads = ["ROLE:", "OBJECTIVE: Find and navigate to the closest: a sofa", "Current Location: R(0)",
             "Objects within 1.0 m: chair_O(1)", "ROOMS (Scene Graph):", "LOOKAROUND PANORAMA:",
             "AVAILABLE ACTIONS:", "DECISION RULES:", "<HISTORY>", "<REASONING>", "<ACTION>"]
    positions = [text.index(h) for h in heads]
    assert positions == sorted(positions)
    for action in ("navigate(object_id)", "explore(room_id)", "find_new_rooms()", "done()"):
        assert action in text
    assert "Valid room ids: R(0), R(1)." in text


def test_the_cache_friendly_order_puts_what_changes_at_each_decision_last() -> None:
    config = TextConfig(section_order=SectionOrder.CACHE_FRIENDLY)
    text = prompt_text(fixed_graph(), "a sofa", fixed_history(), config, camera=ImageSummary((1,))).text
    heads = ["ROLE:", "OBJECTIVE:", "AVAILABLE ACTIONS:", "<ACTION>", "DECISION RULES:", "ROOMS (Scene Graph):",
             "Current Location: R(0)", "- navigate(2): reached", "CAMERA"]
    positions = [text.index(h) for h in heads]
    assert positions == sorted(positions)
    paper = prompt_text(fixed_graph(), "a sofa", fixed_history(), camera=ImageSummary((1,))).text
    assert sorted(text.strip().split("\n\n")) == sorted(paper.strip().split("\n\n"))  # the same, reordered


def test_the_cache_friendly_order_shares_a_longer_prefix_between_decisions() -> None:
    def shared_prefix(order: SectionOrder) -> int:
        config = TextConfig(section_order=order)
        before = prompt_text(fixed_graph(), "a sofa", fixed_history()[:1], config).text
        after = prompt_text(fixed_graph(), "a sofa", fixed_history(), config).text  # one more action done
        return len(os.path.commonprefix([before, after]))

    assert shared_prefix(SectionOrder.CACHE_FRIENDLY) > 2 * shared_prefix(SectionOrder.PAPER)


def test_panorama_paragraph_appears_only_with_a_panorama() -> None:
    without = prompt_text(fixed_graph(), "a sofa").text
    with_pano = prompt_text(fixed_graph(), "a sofa", panorama=ImageSummary((3,), views=6, room_id=1)).text
    assert "LOOKAROUND PANORAMA" not in without
    assert "The first image is a 360 degree panorama from your last look-around in R(1): 6 views" in with_pano
    assert "Marked ids: 3." in with_pano


def test_no_cot_style_asks_for_no_reasoning() -> None:
    text = prompt_text(fixed_graph(), "a sofa", config=TextConfig(style=PromptStyle.NO_COT)).text
    assert "<REASONING>" not in text
    assert "<HISTORY>" in text and "<ACTION>" in text


def test_caveman_style_drops_articles_but_keeps_the_goal_and_ids() -> None:
    normal = prompt_text(fixed_graph(), "a sofa").text
    caveman = prompt_text(fixed_graph(), "a sofa", config=TextConfig(style=PromptStyle.CAVEMAN)).text
    assert not re.search(r"\b(the|an)\b", caveman, flags=re.IGNORECASE)
    assert "closest: a sofa" in caveman
    assert "sofa_O(3)" in caveman and "Valid room ids: R(0), R(1)" in caveman
    assert estimate_tokens(caveman) < estimate_tokens(normal)


def test_unknown_location_when_the_agent_has_no_room() -> None:
    graph = replace(fixed_graph(), current_room_id=None, agent_position_m=None)
    text = prompt_text(graph, "a sofa").text
    assert "Current Location: Unknown" in text
    assert "Objects within 1.0 m: none" in text


def test_empty_room_says_so() -> None:
    graph = fixed_graph()
    graph.rooms[4] = RoomNode(id=4, position_m=(0.0, 9.0, 0.0))
    assert "R(4): no objects seen yet" in prompt_text(graph, "a sofa").text


def test_history_shows_only_the_last_entries() -> None:
    lines = [f"navigate({i}): reached" for i in range(20)]
    text = prompt_text(fixed_graph(), "a sofa", lines, TextConfig(max_history=3)).text
    assert "navigate(16)" not in text
    assert "- navigate(17): reached\n- navigate(18): reached\n- navigate(19): reached" in text


def test_budget_keeps_goal_matches_and_nearest_whole_entries_and_counts_the_rest() -> None:
    graph = large_graph(200)
    full = prompt_text(graph, "a bed")
    cut = prompt_text(graph, "a bed", config=TextConfig(token_budget=full.token_count // 2))
    assert cut.token_count <= full.token_count // 2
    assert cut.token_count == estimate_tokens(cut.text)
    listed = set(cut.listed_object_ids)
    beds = {i for i, o in graph.objects.items() if o.label == "bed"}
    assert beds <= listed
    chairs = sorted(set(graph.objects) - beds)
    shown_chairs = [i for i in chairs if i in listed]
    assert shown_chairs == chairs[: len(shown_chairs)] and 0 < len(shown_chairs) < len(chairs)
    assert cut.omitted_objects == len(graph.objects) - len(listed)
    assert f"{cut.omitted_objects} objects are left out to fit the prompt" in cut.text
    more = sum(int(n) for n in re.findall(r"\(\+(\d+) more not shown\)", cut.text))
    assert more == cut.omitted_objects
    # Every entry is whole: each object named appears as label_O(id) of a real object.
    for label, oid in re.findall(r"(\w+)_O\((\d+)\)", cut.text):
        assert graph.objects[int(oid)].label == label


@pytest.mark.parametrize("cut_tokens", [30, 200, 500])
def test_budget_takes_the_most_entries_that_fit(cut_tokens: int) -> None:
    graph = large_graph(120)
    budget = prompt_text(graph, "a bed").token_count - cut_tokens
    cut = prompt_text(graph, "a bed", config=TextConfig(token_budget=budget))
    # One entry costs about 8 tokens: a fuller prompt would have fitted if the gap were larger.
    assert budget - 12 < cut.token_count <= budget


def test_budget_below_the_fixed_sections_is_an_error() -> None:
    with pytest.raises(PromptError, match="over the token budget of 100; raise token_budget"):
        prompt_text(fixed_graph(), "a sofa", config=TextConfig(token_budget=100))


def test_empty_goal_is_an_error() -> None:
    with pytest.raises(PromptError, match="goal text is empty"):
        prompt_text(fixed_graph(), "   ")


def test_unknown_style_is_an_error() -> None:
    with pytest.raises(PromptError, match="'pirate' is unknown; use one of normal, caveman, no_cot"):
        parse_style("pirate")


def test_every_style_has_wording() -> None:
    assert set(WORDINGS) == set(PromptStyle)
