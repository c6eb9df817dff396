import re

from localnav_ros.decider.config import DeciderConfig, TeacherConfig
from localnav_ros.decider.factory import make_backend
from localnav_ros.decider.prompt_view import read_prompt
from localnav_ros.decider.teacher import TeacherBackend, parse_goal
from localnav_ros.decider.types import DecisionInput
from localnav_ros.navigator.history import HistoryEntry, Outcome

LABELS = {"chair", "person", "table", "sofa", "bed", "bathtub", "toilet", "tv_monitor", "dining_table", "plant"}


def prompt(goal, location, nearby, rooms, history=()):
    lines = [
        "ROLE: You are the navigation brain.",
        f"OBJECTIVE: Find and navigate to the closest: {goal}",
        "CURRENT STATE:",
        f"Current Location: {location}",
        f"Objects within 1.0 m: {nearby or 'none'}",
        "PREVIOUS ACTIONS (oldest first):" if history else "PREVIOUS ACTIONS: none yet",
        *[f"- {h}" for h in history],
        "ROOMS (Scene Graph):",
        *rooms,
        "AVAILABLE ACTIONS:",
        "- navigate(object_id): go to a listed object, e.g. navigate(3).",
        "DECISION RULES:",
        "- Valid room ids: R(0), R(1), R(2).",
    ]
    return "\n".join(lines)


def decide(text, objects=(), rooms=(0, 1, 2), request_id="r-1", config=TeacherConfig()):
    inp = DecisionInput(text=text, valid_object_ids=frozenset(objects), valid_room_ids=frozenset(rooms), request_id=request_id)
    return TeacherBackend(config, labels=LABELS).decide(inp)


def test_goal_texts_become_a_target_label_and_its_context():
    assert parse_goal("a chair with a person sitting on it", LABELS).target == "chair"
    assert parse_goal("a chair with a person sitting on it", LABELS).context == ("person",)
    assert parse_goal("a person sitting at a table", LABELS).context == ("table",)
    assert parse_goal("the dining table", LABELS).target == "dining_table"


def test_the_prompt_view_reads_rooms_objects_location_and_history_only_from_their_sections():
    view = read_prompt(prompt("a sofa", "R(1)", "tv_monitor_O(4)", ["R(0): bed_O(2)", "R(1) (living room): tv_monitor_O(4)",
                                                                "Unassigned objects: plant_O(9)"], ["explore(R(0)): reached"]))
    assert view.goal == "a sofa" and view.current_room_id == 1 and view.nearby_ids == {4}
    assert {o.id: o.room_id for o in view.objects.values()} == {2: 0, 4: 1, 9: None}
    assert view.rooms == {0: "", 1: "living room"}
    assert view.history == ("explore(R(0)): reached",)


def test_a_listed_goal_object_is_navigated_to():
    result = decide(prompt("a sofa", "R(0)", "", ["R(0): bed_O(2)", "R(1): sofa_O(5)"]), objects={2, 5})
    assert (result.action, result.argument, result.valid) == ("navigate", "5", True)
    assert "<REASONING>" in result.raw_text and "O(5)" in result.raw_text


def test_the_goal_within_reach_ends_the_task():
    result = decide(prompt("a sofa", "R(1)", "sofa_O(5)", ["R(1): sofa_O(5)"], ["navigate(O(5)): reached"]), objects={5})
    assert result.action == "done"


def test_a_chair_without_a_person_next_to_it_is_ruled_out_for_one_with_a_person():
    rooms = ["R(0): chair_O(1)", "R(1): chair_O(3), person_O(4), table_O(6)"]
    result = decide(prompt("a chair with a person sitting on it", "R(0)", "chair_O(1)", rooms), objects={1, 3, 4, 6})
    assert (result.action, result.argument) == ("navigate", "3")
    done = decide(prompt("a chair with a person sitting on it", "R(1)", "chair_O(3), person_O(4)", rooms,
                         ["navigate(O(3)): reached"]), objects={1, 3, 4, 6})
    assert done.action == "done"


def test_a_goal_listed_within_reach_is_walked_up_to_before_done():
    rooms = ["R(0): sofa_O(2), table_O(5)"]
    near = decide(prompt("a sofa", "R(0)", "sofa_O(2)", rooms, ["explore(R(0)): reached (looked around)"]), objects={2, 5})
    assert (near.action, near.argument) == ("navigate", "2")
    arrived = decide(prompt("a sofa", "R(0)", "sofa_O(2)", rooms, ["explore(R(0)): reached (looked around)",
                                                                  "navigate(O(2)): reached"]), objects={2, 5})
    assert arrived.action == "done"


def test_an_unreachable_goal_is_tried_again_only_after_moving_and_never_a_third_time():
    rooms = ["R(0): sofa_O(2)", "R(1): table_O(5)"]
    failed = ["navigate(O(2)): invalid (unreachable)"]
    assert decide(prompt("a sofa", "R(1)", "", rooms, failed), objects={2, 5}).action != "navigate"
    moved = failed + ["explore(R(0)): reached (looked around)"]
    assert decide(prompt("a sofa", "R(1)", "", rooms, moved), objects={2, 5}).argument == "2"
    twice = moved + ["navigate(O(2)): invalid (unreachable)", "explore(R(1)): reached (looked around)"]
    assert decide(prompt("a sofa", "R(1)", "", rooms, twice), objects={2, 5}).action != "navigate"


def test_a_listed_goal_that_could_not_be_reached_has_its_room_explored_first():
    rooms = ["R(0): table_O(5)", "R(1): sofa_O(2)"]
    result = decide(prompt("a sofa", "R(0)", "", rooms, ["navigate(O(2)): invalid (unreachable)"]), objects={2, 5})
    assert (result.action, result.argument) == ("explore", "1")


def test_a_goal_without_a_usual_room_searches_the_known_rooms_before_new_ones():
    rooms = ["R(0): sofa_O(1)", "R(1): toilet_O(2)"]
    history = ["explore(R(0)): reached (looked around)"]
    result = decide(prompt("a lighting", "R(0)", "", rooms, history), objects={1, 2}, rooms={0, 1})
    assert (result.action, result.argument) == ("explore", "1")


def test_without_the_goal_the_most_likely_room_is_explored():
    rooms = ["R(0): sofa_O(1)", "R(1): toilet_O(2)", "R(2): bed_O(3)"]
    result = decide(prompt("a bathtub", "R(0)", "", rooms), objects={1, 2, 3})
    assert (result.action, result.argument) == ("explore", "1")


def test_with_no_promising_room_the_start_room_is_looked_at_then_new_rooms_are_sought():
    first = decide(prompt("a bathtub", "R(0)", "", ["R(0): sofa_O(1)"]), objects={1}, rooms={0})
    assert (first.action, first.argument) == ("explore", "0")
    later = decide(prompt("a bathtub", "R(0)", "", ["R(0): sofa_O(1)"], ["explore(R(0)): reached, looked around"]),
                   objects={1}, rooms={0})
    assert later.action == "find_new_rooms"


def test_when_frontiers_run_out_the_remaining_rooms_are_explored_then_the_teacher_gives_up():
    history = [HistoryEntry("explore", "R(0)", Outcome.REACHED, "looked around").line(),
               HistoryEntry("find_new_rooms", "", Outcome.INVALID, "no frontier left").line()]
    rooms = ["R(0): sofa_O(1)", "R(1): chair_O(2)"]
    result = decide(prompt("a bathtub", "R(0)", "", rooms, history), objects={1, 2}, rooms={0, 1})
    assert (result.action, result.argument) == ("explore", "1")
    history.append(HistoryEntry("explore", "R(1)", Outcome.REACHED, "looked around").line())
    assert decide(prompt("a bathtub", "R(0)", "", rooms, history), objects={1, 2}, rooms={0, 1}).action == "done"


def test_a_drive_to_frontiers_that_found_no_room_does_not_use_the_frontiers_up():
    history = [HistoryEntry("explore", "R(0)", Outcome.REACHED, "looked around").line(),
               HistoryEntry("find_new_rooms", "", Outcome.NO_NEW_ROOM, "no frontier left").line()]
    result = decide(prompt("a bathtub", "R(0)", "", ["R(0): sofa_O(1)"], history), objects={1}, rooms={0})
    assert result.action == "find_new_rooms"


def test_a_goal_within_reach_that_navigate_failed_to_reach_is_not_tried_again():
    rooms = ["R(0): sofa_O(5), sofa_O(7)"]
    result = decide(prompt("a sofa", "R(0)", "sofa_O(5)", rooms, ["navigate(O(5)): failed (timed out)"]),
                    objects={5, 7}, rooms={0})
    assert (result.action, result.argument) == ("navigate", "7")


def test_failed_navigation_targets_are_not_tried_again():
    rooms = ["R(0): sofa_O(1), sofa_O(7)"]
    result = decide(prompt("a sofa", "R(0)", "", rooms, ["navigate(1): failed (unreachable)"]), objects={1, 7}, rooms={0})
    assert (result.action, result.argument) == ("navigate", "7")


def test_wording_varies_with_the_request_but_is_reproducible():
    text = prompt("a sofa", "R(0)", "", ["R(0): bed_O(2)", "R(1): sofa_O(5)"])
    answers = {decide(text, objects={2, 5}, request_id=f"r-{i}").raw_text for i in range(12)}
    assert len(answers) > 1
    assert decide(text, objects={2, 5}, request_id="r-3").raw_text == decide(text, objects={2, 5}, request_id="r-3").raw_text


def test_fixed_wording_answers_a_situation_the_same_whatever_the_request():
    text = prompt("a sofa", "R(0)", "", ["R(0): bed_O(2)", "R(1): sofa_O(5)"])
    fixed = TeacherConfig(varied_wording=False)
    answers = {decide(text, objects={2, 5}, request_id=f"r-{i}", config=fixed).raw_text for i in range(12)}
    assert answers == {"<HISTORY>Just started.</HISTORY>\n<REASONING>The scene graph lists sofa O(5); going to it."
                       "</REASONING>\n<ACTION>navigate(5)</ACTION>"}


def test_the_goal_lookup_opens_the_reasoning_and_leaves_the_action_as_it_was():
    lookup = TeacherConfig(list_goal_objects=True)
    listed = prompt("a sofa", "R(0)", "", ["R(0): bed_O(2), sofa_O(8)", "R(1): sofa_O(5)"])
    result, plain = decide(listed, objects={2, 5, 8}, config=lookup), decide(listed, objects={2, 5, 8})
    assert "<REASONING>Goal in the graph: sofa_O(5), sofa_O(8). " in result.raw_text
    assert (result.action, result.argument) == (plain.action, plain.argument)
    absent = decide(prompt("a sofa", "R(0)", "", ["R(0): bed_O(2)"]), objects={2}, config=lookup)
    assert "<REASONING>Goal in the graph: none. " in absent.raw_text and absent.action == "explore"


def test_the_last_action_follows_the_lookup_and_leaves_the_action_as_it_was():
    both = TeacherConfig(list_goal_objects=True, quote_last_action=True)
    arrived = prompt("a sofa", "R(1)", "sofa_O(5)", ["R(1): sofa_O(5)"], ["explore(R(0)): reached (looked around)", "navigate(O(5)): reached"])
    result = decide(arrived, objects={5}, config=both)
    assert "<REASONING>Goal in the graph: sofa_O(5). Last action: navigate(O(5)): reached. " in result.raw_text
    assert result.action == "done"
    start = decide(prompt("a sofa", "R(0)", "", ["R(0): bed_O(2)"]), objects={2}, config=TeacherConfig(quote_last_action=True))
    assert "<REASONING>Last action: none. " in start.raw_text and start.action == "explore"


def test_the_decider_config_reaches_the_teacher():
    text = prompt("a sofa", "R(0)", "", ["R(0): bed_O(2)"])
    inp = DecisionInput(text=text, valid_object_ids=frozenset({2}), valid_room_ids=frozenset({0}), request_id="r-1")
    backend = make_backend(DeciderConfig(backend="teacher", teacher=TeacherConfig(list_goal_objects=True)))
    assert "Goal in the graph: none." in backend.decide(inp).raw_text


SOFAS = ["R(0): sofa_O(2), table_O(3)", "R(1): sofa_O(5), sofa_O(8)"]


def sofas(colours):
    """The SOFAS rooms with a colour word after the sofas in colours ({id: word})."""
    return [re.sub(r"sofa_O\((\d+)\)", lambda m: m.group(0) + (f" ({colours[int(m.group(1))]})" if int(m.group(1)) in colours else ""), r)
            for r in SOFAS]


def test_a_colour_goal_keeps_its_colour():
    goal = parse_goal("a blue sofa", LABELS)
    assert (goal.target, goal.context, goal.colour) == ("sofa", (), "blue")


def test_the_prompt_view_reads_the_colour_words_after_object_names():
    view = read_prompt(prompt("a blue sofa", "R(0)", "sofa_O(2) (red)", sofas({2: "red", 5: "colour unclear"})))
    assert view.colours == {2: "red", 5: "colour unclear"}
    assert {o.id: o.label for o in view.objects.values()} == {2: "sofa", 3: "table", 5: "sofa", 8: "sofa"}
    assert view.nearby_ids == {2}


def test_a_candidate_seen_in_the_goals_colour_goes_first():
    result = decide(prompt("a blue sofa", "R(0)", "", sofas({2: "red", 5: "grey", 8: "blue"})), objects={2, 3, 5, 8})
    assert (result.action, result.argument) == ("navigate", "8")


def test_a_candidate_seen_in_another_colour_is_not_chosen():
    result = decide(prompt("a blue sofa", "R(0)", "", sofas({2: "red", 5: "grey"})), objects={2, 3, 5, 8})
    assert (result.action, result.argument) == ("navigate", "8")


def test_a_candidate_of_unclear_colour_is_gone_to_and_checked():
    result = decide(prompt("a blue sofa", "R(0)", "", sofas({2: "colour unclear", 5: "red", 8: "red"})),
                    objects={2, 3, 5, 8})
    assert (result.action, result.argument) == ("navigate", "2")
    assert "colour" in result.raw_text


def test_on_arrival_the_goals_colour_ends_the_task_and_another_colour_moves_on():
    history = ["navigate(O(2)): reached"]
    right = decide(prompt("a blue sofa", "R(0)", "sofa_O(2) (blue)", sofas({2: "blue"}), history), objects={2, 3, 5, 8})
    assert right.action == "done"
    wrong = decide(prompt("a blue sofa", "R(0)", "sofa_O(2) (red)", sofas({2: "red"}), history), objects={2, 3, 5, 8})
    assert (wrong.action, wrong.argument) == ("navigate", "5")


def test_on_arrival_an_unclear_colour_ends_the_task_unless_another_candidate_shows_the_goals_colour():
    history = ["navigate(O(5)): reached"]
    alone = decide(prompt("a blue sofa", "R(1)", "sofa_O(5) (colour unclear)", sofas({5: "colour unclear"}), history),
                   objects={2, 3, 5, 8})
    assert alone.action == "done"
    other = decide(prompt("a blue sofa", "R(1)", "sofa_O(5) (colour unclear)", sofas({5: "colour unclear", 8: "blue"}),
                          history), objects={2, 3, 5, 8})
    assert (other.action, other.argument) == ("navigate", "8")


def test_a_candidate_reached_before_and_left_is_not_gone_back_to():
    history = ["navigate(O(2)): reached", "navigate(O(5)): reached"]
    result = decide(prompt("a blue sofa", "R(1)", "", sofas({5: "red"}), history), objects={2, 3, 5, 8})
    assert (result.action, result.argument) == ("navigate", "8")


def check(goal, target, near="none"):
    text = "\n".join([f"OBJECTIVE: Find and navigate to the closest: {goal}",
                      f"TARGET: {target} in R(0), 0.4 m from you",
                      f"Objects within 1.0 m of it: {near}",
                      f"QUESTION: Is {target.split()[0]} {goal}? Answer yes or no."])
    inp = DecisionInput(text=text, valid_object_ids=frozenset({5}), request_id="r-check1", check=True)
    return TeacherBackend(TeacherConfig(), labels=LABELS).decide(inp)


def test_the_teacher_answers_a_target_check_by_label_context_and_colour():
    assert check("a sofa", "sofa_O(5)").action == "yes"
    assert check("a sofa", "bed_O(5)").action == "no"
    assert check("a chair with a person sitting on it", "chair_O(5)", "person_O(6) at 0.0 m, table_O(7) at 0.4 m"
                 ).action == "yes"
    assert check("a chair with a person sitting on it", "chair_O(5)", "table_O(7) at 0.4 m").action == "no"
    assert check("a red sofa", "sofa_O(5) (blue)").action == "no"
    assert check("a red sofa", "sofa_O(5) (red)").action == "yes"
    assert check("a red sofa", "sofa_O(5) (colour unclear)").action == "yes"
    answer = check("a sofa", "object_O(5), no longer in the scene graph")
    assert (answer.action, answer.valid, answer.raw_text) == ("no", True, "no")


def test_a_person_on_the_next_chair_is_not_on_the_checked_one():
    goal = "a chair with a person sitting on it"
    assert check(goal, "chair_O(5)", "table_O(7) at 0.1 m, person_O(6) at 0.3 m").action == "no"
    assert check(goal, "chair_O(5)", "person_O(6) at 0.2 m").action == "yes"
    # A relation that is not "on it" takes the whole radius the question lists.
    assert check("a person sitting at a table", "person_O(5)", "table_O(7) at 0.9 m").action == "yes"
