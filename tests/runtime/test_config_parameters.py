"""declare_config: a config dataclass as ROS parameters, one per field, with the dataclass's defaults."""

import enum
import math
from dataclasses import dataclass, field

import pytest

from localnav_ros.runtime import RuntimeGraphError
from localnav_ros.runtime.parameters import config_parameters, declare_config, degrees, zero_means_none


class Colour(enum.Enum):
    RED = "red"
    BLUE = "blue"


@dataclass(frozen=True)
class Inner:
    gain: float = 0.5
    steps: int = 3


@dataclass(frozen=True)
class Outer:
    name: str = "robot"
    inner: Inner = field(default_factory=Inner)
    floor_z_m: float | None = None
    label: str | None = None
    band_m: tuple[float, float] = (0.1, 1.2)
    colour: Colour = Colour.RED
    enabled: bool = True


@dataclass(frozen=True)
class Angles:
    pitch_rad: float = math.radians(25.0)
    timeout_s: float | None = None


def declared(values: dict | None = None):
    """A declare callable over values; what it was asked for lands in .asked (name -> default)."""
    values = values or {}
    asked: dict = {}

    def declare(name, default):
        asked[name] = default
        return values.get(name, default)

    declare.asked = asked
    return declare


def test_every_field_is_declared_with_its_default_and_nested_ones_dotted():
    declare = declared()
    assert declare_config(declare, Outer) == Outer()
    assert list(declare.asked) == ["name", "inner.gain", "inner.steps", "floor_z_m", "label", "band_m", "colour",
                                   "enabled"]
    assert declare.asked["inner.gain"] == 0.5 and declare.asked["band_m"] == [0.1, 1.2]


def test_values_reach_the_config_in_the_fields_types():
    config = declare_config(declared({"inner.gain": 2, "band_m": [0, 0.8], "colour": "blue", "floor_z_m": 0.1,
                                      "label": "door"}), Outer)
    assert config.inner == Inner(gain=2.0, steps=3) and isinstance(config.inner.gain, float)
    assert config.band_m == (0.0, 0.8) and isinstance(config.band_m, tuple)
    assert config.colour is Colour.BLUE and (config.floor_z_m, config.label) == (0.1, "door")


def test_none_is_nan_for_a_float_and_empty_for_a_string():
    declare = declared()
    declare_config(declare, Outer)
    assert math.isnan(declare.asked["floor_z_m"]) and declare.asked["label"] == ""
    config = declare_config(declared({"floor_z_m": math.nan, "label": ""}), Outer)
    assert (config.floor_z_m, config.label) == (None, None)


def test_an_optional_field_without_a_ros_stand_in_for_none_is_refused():
    @dataclass(frozen=True)
    class Bad:
        count: int | None = None

    with pytest.raises(RuntimeGraphError, match="'count' .* no ROS value stands for None"):
        config_parameters(Bad)


def test_a_prefix_and_names_keep_the_names_users_have():
    declare = declared({"gain_x": 4.0, "top_steps": 5})
    config = declare_config(declare, Outer, prefix="outer.", names={"inner": "top_", "inner.gain": "gain_x"})
    assert config.inner == Inner(gain=4.0, steps=5)
    assert {"outer.name", "gain_x", "top_steps", "outer.enabled"} <= set(declare.asked)


def test_a_degrees_parameter_fills_a_radians_field_and_declares_the_default_as_written():
    declare = declared()
    names = {"pitch_rad": degrees("pitch_deg"), "timeout_s": zero_means_none("timeout_s")}
    assert declare_config(declare, Angles, names=names) == Angles()
    assert declare.asked == {"pitch_deg": 25.0, "timeout_s": 0.0}
    config = declare_config(declared({"pitch_deg": 10, "timeout_s": 0.3}), Angles, names=names)
    assert config == Angles(pitch_rad=math.radians(10.0), timeout_s=0.3)


def test_given_fields_are_not_declared():
    declare = declared()
    config = declare_config(declare, Outer, given={"inner": Inner(steps=9), "enabled": False})
    assert config == Outer(inner=Inner(steps=9), enabled=False)
    assert not {"inner.gain", "inner.steps", "enabled"} & set(declare.asked)


def test_a_field_without_a_default_must_be_given():
    @dataclass(frozen=True)
    class Model:
        path: str
        device: str = "cpu"

    with pytest.raises(RuntimeGraphError, match="Model.path has no default"):
        config_parameters(Model)
    assert declare_config(declared(), Model, given={"path": "/m"}) == Model("/m")


@pytest.mark.parametrize("values, message", [
    ({"inner.steps": 2.5}, "parameter 'inner.steps' must be int like its default 3, got 2.5"),
    ({"enabled": "yes"}, "parameter 'enabled' must be a bool, got 'yes'"),
    ({"band_m": "0.1 1.2"}, "parameter 'band_m' must be a list .* got '0.1 1.2'"),
    ({"band_m": [0.1, "high"]}, r"parameter 'band_m\[1\]' must be float .* got 'high'"),
    ({"colour": "green"}, "parameter 'colour' must be one of 'red', 'blue', got 'green'"),
])
def test_a_mistyped_value_is_refused_naming_the_parameter_and_the_value(values, message):
    with pytest.raises(RuntimeGraphError, match=message):
        declare_config(declared(values), Outer)


def test_names_or_given_that_are_no_field_and_names_declared_twice_are_refused():
    with pytest.raises(RuntimeGraphError, match=r"\['inner.gian'\] in names or given are not declared fields of Outer"):
        config_parameters(Outer, names={"inner.gian": "gain"})
    with pytest.raises(RuntimeGraphError, match="'name' would be declared for both name and inner.gain"):
        config_parameters(Outer, names={"inner.gain": "name"})
