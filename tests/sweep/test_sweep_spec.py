"""The sweep spec: what a valid spec expands to, and a clear error for every way a spec can be wrong."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import write_spec

from harness.sweep import prepare
from harness.sweep.spec import SpecError, design_points, load_spec, parse_spec, sample_points


def parse(data: dict, base: Path | None = None):
    return parse_spec(data, base or Path("."), "test.toml")


def flights_of(tmp_path: Path, extra: str, built_fmus) -> list:
    spec = write_spec(tmp_path, "[flight]\nsetpoints = 'step_y.csv'\nduration_s = 1.0\n" + extra)
    _, flights, _, _ = prepare(spec, built_fmus["CrazyfliePlant"], built_fmus["CrazyflieController"])
    return flights


# ------------------------------------------------------------------ what a spec expands to


def test_grid_is_the_full_factorial_in_order():
    spec = parse({"flight": {}, "grid": {"mass": [0.03, 0.032, 0.034], "pid_rate.roll_kp": [100, 250]}})
    points = design_points(spec)
    assert len(points) == 6
    assert points[0] == {"mass": 0.03, "pid_rate.roll_kp": 100}
    assert points[1] == {"mass": 0.03, "pid_rate.roll_kp": 250}
    assert points[-1] == {"mass": 0.034, "pid_rate.roll_kp": 250}


def test_range_axis_is_an_inclusive_linspace():
    spec = parse({"flight": {}, "grid": {"mass": {"start": 0.02, "stop": 0.04, "num": 5}}})
    assert spec.grid["mass"] == pytest.approx([0.02, 0.025, 0.03, 0.035, 0.04])


def test_latin_hypercube_puts_one_sample_in_each_of_n_strata():
    spec = parse(
        {"flight": {}, "sample": {"method": "lhs", "n": 10, "seed": 3,
                                  "params": {"mass": {"dist": "uniform", "low": 0.02, "high": 0.04}}}}
    )  # fmt: skip
    values = np.array([p["mass"] for p in sample_points(spec.sample)])
    strata = np.floor((values - 0.02) / 0.002).astype(int)
    assert sorted(strata) == list(range(10))


def test_sampling_is_reproducible_from_the_seed_and_changes_with_it():
    def draw(seed: int, method: str) -> list[float]:
        dist = {"dist": "normal", "mean": 1.0, "std": 0.1}
        sample = {"method": method, "n": 5, "seed": seed, "params": {"g": dist}}
        return [p["g"] for p in sample_points(parse({"flight": {}, "sample": sample}).sample)]

    for method in ("lhs", "random"):
        assert draw(1, method) == draw(1, method)
        assert draw(1, method) != draw(2, method)


def test_truncated_normal_stays_within_its_bounds_and_keeps_its_centre():
    dist = {"dist": "normal", "mean": 5.0, "std": 2.0, "low": 4.0, "high": 6.0}
    spec = parse({"flight": {}, "sample": {"method": "random", "n": 2000, "seed": 0, "params": {"g": dist}}})
    values = np.array([p["g"] for p in sample_points(spec.sample)])
    assert values.min() >= 4.0 and values.max() <= 6.0
    assert values.mean() == pytest.approx(5.0, abs=0.03)  # symmetric truncation keeps the mean
    # variance of a normal truncated at +-a std: σ²·(1 - 2a·φ(a) / (2Φ(a) - 1)), here a = 0.5
    a = 0.5
    phi, cdf = math.exp(-a * a / 2) / math.sqrt(2 * math.pi), 0.5 * (1 + math.erf(a / math.sqrt(2)))
    assert values.std() == pytest.approx(2.0 * math.sqrt(1 - 2 * a * phi / (2 * cdf - 1)), rel=0.05)


def test_scenarios_multiply_the_design_and_points_are_explicit_sets():
    spec = parse(
        {
            "flight": {},
            "points": [{"mass": 0.03, "g": 9.0}, {"mass": 0.034, "g": 9.81}],
            "scenario": [{"name": "a", "params": {"release": "2023.11"}}, {"name": "b"}],
        }
    )
    flights = spec.flights()
    assert [(f.scenario, f.varied.get("mass")) for f in flights] == [
        ("a", 0.03), ("a", 0.034), ("b", 0.03), ("b", 0.034),
    ]  # fmt: skip
    assert flights[0].params["release"] == "2023.11" and "release" not in flights[2].params


def test_paper_start_puts_the_plant_at_hover_height():
    assert parse({"flight": {"start": "paper"}}).base_params()["z0"] == 0.5


def test_flight_ids_are_stable_and_distinct(tmp_path, built_fmus):
    extra = "[grid]\nmass = [0.030, 0.032]\n'pid_rate.roll_kp' = [250, 300.0]\n"
    first = flights_of(tmp_path / "a", extra, built_fmus)
    again = flights_of(tmp_path / "b", extra.replace("[250,", "[250.0,"), built_fmus)
    assert [f.flight_id for f in first] == [f.flight_id for f in again]  # 250 and 250.0: the same flight
    assert len({f.flight_id for f in first}) == 4
    spec = write_spec(tmp_path / "d", "[flight]\nsetpoints = 'step_y.csv'\nduration_s = 2.0\n" + extra)
    _, longer, _, _ = prepare(spec, built_fmus["CrazyfliePlant"], built_fmus["CrazyflieController"])
    assert longer[0].flight_id != first[0].flight_id


# ------------------------------------------------------------------ errors found while parsing


def sampled(**dist) -> dict:
    return {"flight": {}, "sample": {"n": 5, "seed": 1, "params": {"mass": dist}}}


PARSE_ERRORS = [
    ({}, "missing table [flight]"),
    ({"flight": {}, "gird": {}}, "unknown table [gird] (did you mean 'grid'?)"),
    ({"flight": {"duration": 5}}, "unknown key 'duration' (did you mean 'duration_s'?)"),
    ({"flight": {"duration_s": 0}}, "duration_s must be > 0"),
    ({"flight": {"start": "floor"}}, "start = 'floor' is not yet supported"),
    ({"flight": {"start": "moon"}}, "unknown start protocol 'moon'"),
    ({"flight": {"setpoints": "nope.csv"}}, "setpoints = 'nope.csv': no such file"),
    ({"flight": {}, "config": {"params": "nope.json"}}, "params = 'nope.json': no such file"),
    ({"flight": {}, "config": {"release": 2023}}, "release must be a string"),
    ({"flight": {}, "grid": {"mass": []}}, "'mass': empty list of values"),
    ({"flight": {}, "grid": {"mass": {"start": 1, "stop": 2, "num": 0}}}, "empty range, num must be"),
    ({"flight": {}, "grid": {"mass": {"start": 1, "stop": 1, "num": 3}}}, "empty range, start and stop"),
    ({"flight": {}, "grid": {"mass": {"start": 1, "num": 3}}}, "missing 'stop'"),
    ({"flight": {}, "grid": {"mass": 0.03}}, "give a list of values or {start, stop, num}"),
    ({"flight": {}, "sample": {"n": 5, "seed": 1}}, "[sample.params] is empty"),
    ({"flight": {}, "sample": {"n": 0, "seed": 1, "params": {}}}, "n must be an integer >= 1"),
    ({"flight": {}, "sample": {"n": 5, "params": {}}}, "needs an integer seed"),
    ({"flight": {}, "sample": {"method": "sobol", "n": 5, "seed": 1}}, "method 'sobol' unknown"),
    (sampled(dist="uniform", low=2, high=1), "empty range, low = 2 is not below high = 1"),
    (sampled(dist="uniform", low=1), "a uniform distribution needs low and high"),
    (sampled(dist="normal", mean=1, std=0), "std must be > 0"),
    (sampled(dist="normal", mean=1), "a normal distribution needs mean and std"),
    (sampled(dist="normal", mean=1, std=1, low=3, high=2), "empty range, low = 3 is not below high = 2"),
    (sampled(dist="beta"), "dist must be uniform or normal"),
    (sampled(dist="normal", mean=5, std=1, high=4), "the mean 5 lies outside [low, high]"),
    ({"flight": {}, "grid": {"mass": [1]}, "points": [{"mass": 2}]}, "'mass' is varied in both [grid] and"),
    (
        {"flight": {}, "grid": {"mass": [1]}, "scenario": [{"name": "s", "params": {"mass": 1}}]},
        "scenario 's' fixes 'mass', which [grid] varies",
    ),
    ({"flight": {}, "scenario": [{"name": "s"}, {"name": "s"}]}, "two scenarios are named 's'"),
    ({"flight": {}, "scenario": [{"params": {}}]}, "[[scenario]] #1 needs a name"),
    ({"flight": {}, "points": []}, "[[points]] must be an array of tables with at least one entry"),
]  # fmt: skip


@pytest.mark.parametrize(("data", "message"), PARSE_ERRORS, ids=[m for _, m in PARSE_ERRORS])
def test_parse_error_names_the_problem(data, message, tmp_path):
    with pytest.raises(SpecError) as err:
        parse(data, tmp_path)
    assert message in str(err.value)
    assert str(err.value).startswith("sweep spec test.toml: ")


def test_setpoints_and_log_together_are_refused(tmp_path):
    (tmp_path / "a.csv").write_text("t_s\n")
    with pytest.raises(SpecError, match="`setpoints` or `log`, not both"):
        parse({"flight": {"setpoints": "a.csv", "log": "a.csv"}}, tmp_path)


def test_bad_toml_and_missing_file_are_spec_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[flight\n")
    with pytest.raises(SpecError, match="not valid TOML"):
        load_spec(bad)
    with pytest.raises(SpecError, match="cannot be read"):
        load_spec(tmp_path / "missing.toml")


def test_params_file_must_hold_an_object(tmp_path):
    (tmp_path / "p.json").write_text("[1, 2]")
    with pytest.raises(SpecError, match="must hold a JSON object"):
        parse({"flight": {}, "config": {"params": "p.json"}}, tmp_path)


# ------------------------------------------------------------------ errors found against the FMUs

FMU_ERRORS = [
    ("[grid]\n'pid_rate.rol_kp' = [1.0]\n", "parameter 'pid_rate.rol_kp'", "mean 'pid_rate.roll_kp'?"),
    ("[grid]\nmas = [0.03]\n", "unknown parameter 'mas'", "did you mean 'mass'?"),
    # physical validity of the plant (crazyflie_plant.params.validate): mass > 0, inertia a rigid body's
    ("[grid]\nmass = [0.03, -0.01]\n", "flight 1 (scenario 'default', mass = -0.01)", "mass must be > 0"),
    ("[grid]\nizz = [40e-6]\n", "izz = 4e-05", "triangle inequality"),
    # a normal without bounds reaches a negative mass in 200 draws of std 0.02 around 0.032
    (
        "[sample]\nn = 200\nseed = 1\n[sample.params]\nmass = {dist = 'normal', mean = 0.032, std = 0.02}\n",
        "mass = -",
        "must be > 0",
    ),
    # types and ranges the FMU declares
    ("[grid]\n'posCtlPid.thrustBase' = [36000.5]\n", "thrustBase' is an Integer parameter", "36000.5"),
    ("[grid]\n'posCtlPid.thrustBase' = [70000]\n", "is a uint16: an integer in 0..65535", "70000"),
    ("[grid]\nground = [1.0]\n", "'ground' is a Boolean parameter", "1.0"),
    ("[grid]\nmass = ['heavy']\n", "'mass' is a Real parameter", "'heavy'"),
    ("[grid]\nrelease = ['2099.01']\n", "unknown controller release '2099.01'", "2023.11"),
    ("[grid]\npreset = ['fast']\n", "unknown plant preset 'fast'", "best"),
    ("[grid]\nmass = [0.03, 0.03]\n", "the same flight as flight 0", "listed twice"),
]  # fmt: skip


@pytest.mark.parametrize(("extra", "first", "second"), FMU_ERRORS, ids=[e[1] for e in FMU_ERRORS])
def test_fmu_check_error_names_the_parameter(extra, first, second, tmp_path, built_fmus):
    with pytest.raises(SpecError) as err:
        flights_of(tmp_path, extra, built_fmus)
    assert first in str(err.value) and second in str(err.value)


def test_params_file_values_are_checked_like_the_rest(tmp_path, built_fmus):
    (tmp_path / "p.json").write_text('{"pid_rate.roll_kp": 300.0, "masss": 1.0}')
    with pytest.raises(SpecError, match="unknown parameter 'masss'.*did you mean 'mass'"):
        flights_of(tmp_path, "[config]\nparams = 'p.json'\n", built_fmus)


def test_valid_spec_splits_values_between_the_fmus(tmp_path, built_fmus):
    spec = write_spec(
        tmp_path,
        "[flight]\nsetpoints = 'step_y.csv'\n[config]\nrelease = '2026.08'\n[grid]\nmass = [0.03]\n"
        "'posCtlPid.thrustBase' = [36000.0]\n",
    )
    _, flights, catalog, ctx = prepare(spec, built_fmus["CrazyfliePlant"], built_fmus["CrazyflieController"])
    plant, ctrl = catalog.split(flights[0].params)
    assert plant == {"x0": 0.0, "y0": 0.0, "z0": 0.5, "mass": 0.03}
    assert ctrl == {"release": "2026.08", "posCtlPid.thrustBase": 36000}
    assert isinstance(ctrl["posCtlPid.thrustBase"], int)
    assert ctx.duration_s == 1.0  # the setpoint file's last row, as `cfsim run` does
    assert not math.isnan(ctx.duration_s)


def test_fmu_declared_bounds_are_enforced():
    from harness.sweep.fmu_params import Param, coerce

    gain = Param("k", "controller", "Real", 0.0, 10.0)
    assert coerce(gain, 10) == 10.0 and isinstance(coerce(gain, 10), float)
    with pytest.raises(ValueError, match="'k' = 10.5 is above the FMU's maximum 10"):
        coerce(gain, 10.5)
    with pytest.raises(ValueError, match="'k' = -1.0 is below the FMU's minimum 0"):
        coerce(gain, -1.0)


def test_a_spec_given_as_a_dict_flies_like_its_toml(tmp_path, built_fmus, monkeypatch):
    write_spec(tmp_path)
    monkeypatch.chdir(tmp_path)
    data = {"flight": {"setpoints": "step_y.csv", "duration_s": 2.0}, "grid": {"mass": [0.03, 0.034]}}
    spec, flights, _, _ = prepare(data, built_fmus["CrazyfliePlant"], built_fmus["CrazyflieController"])
    assert [f.varied for f in flights] == [{"mass": 0.03}, {"mass": 0.034}]
    assert '"mass": [0.03, 0.034]' in spec.text
