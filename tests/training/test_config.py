"""Stage configs from YAML: the paper's settings and the CPU profile, unknown keys rejected."""

from pathlib import Path

import pytest

from localnav_ros.training import (
    DaggerConfig,
    GrpoConfig,
    QuantizeConfig,
    SftConfig,
    TrainingError,
    config_from_dict,
    config_from_yaml,
    config_to_dict,
)

CONFIG_DIR = Path(__file__).resolve().parents[2] / "config" / "training"


def test_paper_sft_profile_holds_the_paper_settings():
    config = config_from_yaml(SftConfig, CONFIG_DIR / "sft_paper.yaml")
    assert (config.lora.rank, config.lora.alpha, config.learning_rate, config.max_steps) == (16, 16, 2e-5, 500)
    assert config.vision and "visual" in config.freeze_patterns


def test_cpu_sft_profile_trains_the_embedded_model_on_the_cpu():
    config = config_from_yaml(SftConfig, CONFIG_DIR / "sft_cpu.yaml")
    assert config.base_model == "embedded" and config.use_cpu and not config.vision
    assert config.lora.rank == 16


def test_the_checks_profile_trains_the_checks_alone_from_the_shipped_adapter_with_yes_repeated():
    config = config_from_yaml(SftConfig, CONFIG_DIR / "sft_checks_cpu.yaml")
    assert (config.records, config.init_adapter, config.action_repeats) == ("checks", "runs/sft-shipped", {"yes": 3})
    with pytest.raises(TrainingError, match="records 'decision'"):
        SftConfig(records="decision")


def test_sft_on_the_checks_of_traces_without_any_refuses_before_loading_a_model(trace_folder, tmp_path):
    from localnav_ros.training.stages import sft_stage

    with pytest.raises(TrainingError, match="hold no target checks"):
        sft_stage(SftConfig(records="checks"), [trace_folder], tmp_path / "out", tmp_path / "cache")


def test_rl_profiles_hold_the_paper_grpo_settings():
    for name in ("rl_paper.yaml", "rl_cpu.yaml"):
        config = config_from_yaml(GrpoConfig, CONFIG_DIR / name)
        assert (config.group_size, config.kl_beta, config.temperature) == (4, 0.04, 1.0)
        assert (config.lora.rank, config.lora.alpha) == (16, 32)


def test_quantize_config_names_the_three_paper_types():
    assert config_from_yaml(QuantizeConfig, CONFIG_DIR / "quantize.yaml").types == ("Q8_0", "Q4_K_M", "IQ4_XS")


def test_the_dagger_profile_runs_rounds_of_new_student_episodes():
    config = config_from_yaml(DaggerConfig, CONFIG_DIR / "dagger_cpu.yaml")
    assert config.rounds >= 1 and config.episodes >= 100 and config.max_steps == 0


def test_an_unknown_key_is_an_error_naming_it_and_the_closest_valid_key():
    with pytest.raises(TrainingError, match=r"unknown SftConfig keys \['learning_rat'\]; did you mean 'learning_rate'"):
        config_from_dict(SftConfig, {"learning_rat": 1e-3})


def test_an_unknown_nested_key_is_an_error_too():
    with pytest.raises(TrainingError, match=r"unknown LoraSettings keys \['rnak'\]"):
        config_from_dict(SftConfig, {"lora": {"rnak": 8}})


def test_a_missing_config_file_names_the_readme(tmp_path):
    with pytest.raises(TrainingError, match="README"):
        config_from_yaml(SftConfig, tmp_path / "none.yaml")


def test_action_repeats_load_from_yaml_and_round_trip(tmp_path):
    path = tmp_path / "sft.yaml"
    path.write_text("action_repeats: {navigate: 3, done: 2}\n")
    config = config_from_yaml(SftConfig, path)
    assert config.action_repeats == {"navigate": 3, "done": 2}
    assert config_from_dict(SftConfig, config_to_dict(config)) == config
