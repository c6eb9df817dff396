"""The ablation and profile tables on a handful of made-up episodes."""

import math

import pytest

from localnav_ros.training import EvalConfig, TrainingError, ablation_plot, ablation_table, aggregate, profile_table


def episode(success, spl, queries, tokens, runtime_s, prompt_s=None, gen_s=None):
    values = {
        "success": success, "spl": spl, "queries": queries, "repeats": 1, "tokens_per_query": tokens,
        "generated_tokens_per_query": tokens / 10, "decision_seconds": (prompt_s or 0) + (gen_s or 0),
        "runtime_s": runtime_s,
    }
    if prompt_s is not None:
        values.update(prompt_seconds=prompt_s, generation_seconds=gen_s)
    return values


BASE = EvalConfig("SmolLM2-135M", sft=False, rl=False, quant="Q4_1")
SFT = EvalConfig("SmolLM2-135M", sft=True, rl=False, quant="F16")
RESULTS = {
    BASE: [episode(False, 0.0, 10, 80, 100.0, 20.0, 60.0), episode(True, 0.5, 6, 60, 50.0, 10.0, 30.0)],
    SFT: [episode(True, 0.8, 4, 20, 40.0, 8.0, 8.0), episode(True, 0.6, 5, 30, 60.0, 12.0, 12.0),
          episode(False, 0.0, 9, 25, 100.0, 20.0, 20.0), episode(True, 1.0, 2, 25, 0.0, 0.0, 0.0)],
}


def test_aggregate_means_success_spl_and_shares_of_runtime():
    row = aggregate(BASE, RESULTS[BASE])
    assert (row.episodes, row.success_rate, row.spl, row.queries, row.tokens_per_query) == (2, 0.5, 0.25, 8.0, 70.0)
    assert row.generated_tokens_per_query == 7.0
    assert row.prompt_share == pytest.approx(30 / 150) and row.generation_share == pytest.approx(90 / 150)


def test_ablation_table_has_one_row_per_configuration_in_order():
    table = ablation_table(RESULTS)
    lines = table.strip().splitlines()
    assert lines[0].startswith("| model | SFT | RL | quant | episodes | SR % | SPL %")
    assert lines[2] == "| SmolLM2-135M | no | no | Q4_1 | 2 | 50.0 | 25.0 | 8.00 | 1.00 | 70.0 | 7.0 | 60.00 | 75.0 |"
    assert lines[3] == "| SmolLM2-135M | yes | no | F16 | 4 | 75.0 | 60.0 | 5.00 | 1.00 | 25.0 | 2.5 | 20.00 | 50.0 |"


def test_the_plot_puts_each_configuration_at_its_answer_tokens_and_sr():
    import xml.etree.ElementTree as ET

    svg = ET.fromstring(ablation_plot(RESULTS))
    ns = {"svg": "http://www.w3.org/2000/svg"}
    circles = svg.findall("svg:circle", ns)
    assert [c.find("svg:title", ns).text for c in circles] == ["SmolLM2-135M untrained Q4_1", "SmolLM2-135M SFT F16"]
    (base_x, base_y), (sft_x, sft_y) = [(float(c.get("cx")), float(c.get("cy"))) for c in circles]
    assert sft_x < base_x  # 2.5 answer tokens a query against 7.0
    assert sft_y < base_y  # SR 75% is drawn above 50%
    assert (base_y - sft_y) == pytest.approx((float(svg.get("height")) - 2 * 70) * 0.25)


def test_profile_table_splits_runtime_into_prompt_generation_and_other():
    lines = profile_table(RESULTS, fmt="tsv").strip().splitlines()
    assert lines[0].split("\t")[-3:] == ["prompt %", "generation %", "other %"]
    assert lines[1].split("\t") == ["SmolLM2-135M", "no", "no", "Q4_1", "75.0", "60.0", "20.0", "60.0", "20.0"]
    assert lines[2].split("\t")[-3:] == ["20.0", "20.0", "60.0"]


def test_profile_without_decider_timings_is_an_error():
    results = {BASE: [episode(True, 1.0, 1, 10, 10.0)]}
    assert math.isnan(aggregate(BASE, results[BASE]).prompt_share)
    with pytest.raises(TrainingError, match="lack.*prompt_seconds"):
        profile_table(results)


def test_an_episode_missing_a_metric_is_named():
    with pytest.raises(TrainingError, match=r"episode 0 .* lacks \['spl'\]"):
        aggregate(
            BASE,
            [{"success": True, "queries": 1, "repeats": 0, "tokens_per_query": 1,
              "generated_tokens_per_query": 1, "decision_seconds": 1, "runtime_s": 1}],
        )


def test_an_unknown_format_is_rejected():
    with pytest.raises(TrainingError, match="'html' not in"):
        ablation_table(RESULTS, fmt="html")
