import dataclasses

import pytest

from usdrake.scenario import Scenario, ScenarioError, apply_overrides, dump_scenario, load_scenario


def test_defaults_are_table1_and_validate():
    s = Scenario().validate()
    assert (s.m, s.b, s.k, s.k_e_hat0, s.alpha, s.beta, s.k_i, s.f_d, s.time_step) == (
        4.0,
        450.0,
        1000.0,
        1000.0,
        1.0,
        1.0,
        0.2,
        20.0,
        0.002,
    )


@pytest.mark.parametrize(
    "field, value, match",
    [
        ("m", -1.0, r"m = -1.0 is outside \[1e-06, inf\]"),
        ("time_step", 0.0, r"time_step = 0.0 is outside"),
        ("surface", "wavy", r"surface = 'wavy' is not one of flat, slope, sine"),
        ("controller", "pid", r"controller = 'pid' is not one of ac, aac, iaac"),
        ("k_e", float("nan"), r"k_e = nan must be finite"),
        ("k_e_hat0", 1.0, r"k_e_hat0 = 1.0 is outside \[100, 1e\+06\]"),
        ("f_d", 500.0, r"f_d = 500.0 is outside \[0, 200\]"),
        ("servo_damping", 0.0, r"servo_damping = 0.0 is outside"),
        ("duration", "long", r"duration = 'long' must be a number"),
    ],
)
def test_bad_values_name_field_value_and_range(field, value, match):
    with pytest.raises(ScenarioError, match=match):
        dataclasses.replace(Scenario(), **{field: value}).validate()


def test_yaml_round_trip_and_unknown_field(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(dump_scenario(Scenario(controller="aac", surface="sine", k_e=3000.0)))
    loaded = load_scenario(path)
    assert loaded == Scenario(controller="aac", surface="sine", k_e=3000.0)
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller: aac\nmass: 4.0\n")
    with pytest.raises(ScenarioError, match="mass"):
        load_scenario(bad)
    bad.write_text("m: -4.0\n")
    with pytest.raises(ScenarioError, match=r"m = -4.0 is outside"):
        load_scenario(bad)


def test_overrides():
    s = apply_overrides(Scenario(), ["surface=slope", "k_e=1500", "continuous=true"])
    assert (s.surface, s.k_e, s.continuous) == ("slope", 1500.0, True)
    with pytest.raises(ScenarioError, match="unknown field 'mass'"):
        apply_overrides(Scenario(), ["mass=3"])
    with pytest.raises(ScenarioError, match="expected field=value"):
        apply_overrides(Scenario(), ["surface"])
    with pytest.raises(ScenarioError, match="must be of type float"):
        apply_overrides(Scenario(), ["k_e=soft"])


def test_k_i_effective_by_controller():
    assert Scenario(controller="ac").k_i_effective == 0.0
    assert Scenario(controller="aac").k_i_effective == 0.0
    assert Scenario(controller="iaac", k_i=0.3).k_i_effective == 0.3


def test_k_i_guard_refuses_or_warns_beyond_the_stability_bound():
    with pytest.raises(ScenarioError, match=r"k_i = 160.0 is not below the stability bound"):
        Scenario(k_i=160.0).validate()  # bound 151.1 at k_e = 2000 N/m, T = 2 ms
    with pytest.warns(RuntimeWarning, match="stability bound"):
        Scenario(k_i=160.0, allow_unstable_k_i=True).validate()
    Scenario(controller="aac", k_i=160.0).validate()  # k_i unused by AAC (eq. 9)
    with pytest.raises(ScenarioError, match="second-order servo 20 Hz"):
        Scenario(k_i=100.0, servo="second_order").validate()  # the servo lowers it to ~63
