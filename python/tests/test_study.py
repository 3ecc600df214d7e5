"""shareguard.Study from Python: studies of both designs driven end to end on robots that are
python-control systems, on the same store as `shareguard study` (the CLI reads what Python
wrote and gives the same dicts)."""

from __future__ import annotations

import csv
import json
import pathlib

import control
import numpy as np
import pytest

import shareguard as sg
from conftest import ROOT, fly, run_cli

# Per robot and axis: a python-control system and its delay (s).
ROBOTS = {
    "t": {
        "x": (control.tf([16.0], [1.0, 2.4, 16.0]), 0.02),
        "y": (control.tf([9.0], [1.0, 3.0, 9.0]), 0.0),
    },
    "s1": {
        "x": (control.tf([4.0], [1.0, 3.2, 4.0]), 0.1),
        "y": (control.tf([1.0], [0.2, 1.0]), 0.05),
    },
}
# Standard deviation of the measurement noise added to every logged output, m.
NOISE_STD = 1e-3


def envelopes(axes):
    envelope = {
        "max_amplitude": 1.0,
        "max_velocity": 2.0,
        "max_acceleration": 8.0,
        "max_duration_s": 120,
    }
    return {robot: {axis: dict(envelope) for axis in axes} for robot in ROBOTS}


def paper_config():
    """A single-sinusoid study of the x axis, cut at six iterations."""
    return {
        "target": "t",
        "sources": ["s1"],
        "axes": ["x"],
        "band": (0.3, 3.0),
        "amplitude": 0.25,
        "min_amplitude": 0.05,
        "seed": 5,
        "design": "paper",
        "convergence": {"max_iterations": 6},
        "duration": {
            "min_settle_s": 3.0,
            "settle_periods": 0.5,
            "periods": 1.0,
            "min_window_s": 4.0,
        },
        "envelope": envelopes(["x"]),
    }


def multisine_config():
    """A multisine study of x and y (the CLI tests' settings), cut at four flights."""
    return {
        "target": "t",
        "sources": ["s1"],
        "axes": ["x", "y"],
        "band": [0.3, 2.5],
        "amplitude": 0.25,
        "min_amplitude": 0.02,
        "seed": 5,
        "design": "multisine",
        "convergence": {"max_iterations": 4},
        "duration": {
            "min_settle_s": 3.0,
            "settle_periods": 0.5,
            "periods": 1.0,
            "min_window_s": 4.0,
            "sample_period_s": 0.01,
        },
        "envelope": envelopes(["x", "y"]),
    }


def measured(robot, axis, time, reference, rng):
    return fly(*ROBOTS[robot][axis], time, reference) + NOISE_STD * rng.standard_normal(len(time))


def flown(study, item, rng):
    """The log of `item` (an entry of `study.next()`): t, the reference flown, the output."""
    time, reference = item["time"], item["reference"]
    if isinstance(reference, dict):
        output = {
            axis: measured(item["robot"], axis, time, values, rng)
            for axis, values in reference.items()
        }
    else:
        output = measured(item["robot"], item["axis"], time, reference, rng)
    return time, reference, output


def cli_json(*args):
    result = run_cli(*args, "--json")
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def without_arrays(item):
    return {key: value for key, value in item.items() if key not in ("time", "reference")}


def check_references_against_cli(db, items, folder):
    """Python's next() against `study next --out` on the same store: the same items, the same
    reference samples (the CSV the CLI writes reads back to Python's arrays exactly)."""
    report = cli_json("study", "next", str(db), "--out", str(folder))
    assert report["done"] is False
    listed = [{k: v for k, v in e.items() if k != "reference_csv"} for e in report["experiments"]]
    assert listed == [without_arrays(item) for item in items]
    for item, entry in zip(items, report["experiments"]):
        with open(entry["reference_csv"], newline="") as file:
            rows = list(csv.reader(file))
        header, values = rows[0], np.array(rows[1:], dtype=float)
        assert np.array_equal(values[:, 0], item["time"])
        if isinstance(item["reference"], dict):
            for column, axis in enumerate(header[1:], start=1):
                assert np.array_equal(values[:, column], item["reference"][axis])
        else:
            assert np.array_equal(values[:, 1], item["reference"])


def run_study(db, config, folder):
    """Creates the study and flies what it plans until it is done; returns the study and the
    number of logs ingested."""
    study = sg.Study.create(db, config)
    rng = np.random.default_rng(7)
    logs = 0
    while items := study.next():
        if logs == 0:
            check_references_against_cli(db, items, folder)
        for item in items:
            report = study.ingest(item["robot"], item["plan_id"], *flown(study, item, rng))
            assert set(report) == {"plan", "robot", "stored", "log", "axes"}
            assert (report["plan"], report["robot"], report["stored"]) == (
                item["plan_id"],
                item["robot"],
                True,
            )
            logs += 1
    return study, logs


@pytest.fixture(scope="module")
def paper_study(tmp_path_factory):
    folder = tmp_path_factory.mktemp("paper")
    return run_study(folder / "study.db", paper_config(), folder / "references")


@pytest.fixture(scope="module")
def multisine_study(tmp_path_factory):
    folder = tmp_path_factory.mktemp("multisine")
    return run_study(folder / "study.db", multisine_config(), folder / "references")


@pytest.mark.parametrize("name", ["paper_study", "multisine_study"])
def test_a_study_driven_from_python_is_the_clis_study(request, name):
    study, logs = request.getfixturevalue(name)
    status = study.status()
    assert status == cli_json("study", "status", str(study.path))
    assert cli_json("study", "next", str(study.path)) == {"experiments": [], "done": True}
    assert all(axis["finished"] for axis in status["axes"])
    estimates = [source["estimate"] for axis in status["axes"] for source in axis["sources"]]
    assert None not in estimates
    assert set(status["robot_seconds"]) == {"t", "s1"}
    # Every iteration is one log per robot: a sinusoid on the one axis, or a flight of them all.
    assert logs == 2 * status["axes"][0]["iterations"]
    if study.design == "paper":
        assert status["samples"] == logs


def test_create_takes_toml_text_and_describes_the_study_as_the_cli(tmp_path):
    text = (ROOT / "examples" / "study.toml").read_text()
    study = sg.Study.create(str(tmp_path / "python.db"), text)
    config = str(ROOT / "examples" / "study.toml")
    created = cli_json("study", "new", str(tmp_path / "cli.db"), "--config", config)
    description = study.describe()
    assert description["study"] == str(tmp_path / "python.db")
    assert {k: v for k, v in description.items() if k != "study"} == {
        k: v for k, v in created.items() if k != "study"
    }
    assert (study.target, study.sources, study.axes, study.design) == ("t", ["s1"], ["x"], "paper")
    assert isinstance(study.path, pathlib.Path)
    opened = sg.Study.open(tmp_path / "cli.db")
    assert opened.describe()["schema_version"] == created["schema_version"]


def test_bad_studies_raise_input_errors(tmp_path):
    config = paper_config()
    config["sources"] = ["t"]
    with pytest.raises(sg.InputError, match="t"):
        sg.Study.create(tmp_path / "twice.db", config)
    with pytest.raises(sg.InputError, match="unknown key"):
        sg.Study.create(tmp_path / "unknown.db", {**paper_config(), "colour": "red"})
    with pytest.raises(sg.InputError, match="expected a dict"):
        sg.Study.create(tmp_path / "list.db", ["t"])
    assert not (tmp_path / "list.db").exists()
    sg.Study.create(tmp_path / "study.db", paper_config())
    with pytest.raises(sg.InputError):
        sg.Study.create(tmp_path / "study.db", paper_config())
    with pytest.raises(sg.InputError):
        sg.Study.open(tmp_path / "missing.db")


def test_a_refused_log_raises_and_changes_nothing(tmp_path):
    db = tmp_path / "study.db"
    study = sg.Study.create(db, paper_config())
    item = study.next()[0]
    rng = np.random.default_rng(1)
    time, reference, output = flown(study, item, rng)
    before = (db.read_bytes(), study.status())
    half = len(time) // 2
    with pytest.raises(sg.LogRejected, match="fly the whole plan"):
        study.ingest(item["robot"], item["plan_id"], time[:half], reference[:half], output[:half])
    with pytest.raises(sg.InputError, match="no plan `x-0-nope`"):
        study.ingest(item["robot"], "x-0-nope", time, reference, output)
    other = "s1" if item["robot"] == "t" else "t"
    with pytest.raises(sg.InputError, match=f"not `{other}`"):
        study.ingest(other, item["plan_id"], time, reference, output)
    with pytest.raises(sg.InputError, match="samples, but t has"):
        study.ingest(item["robot"], item["plan_id"], time, reference, output[:-1])
    with pytest.raises(sg.InputError, match="axis `x`, not `y`"):
        study.ingest(item["robot"], item["plan_id"], time, {"y": reference}, {"y": output})
    assert issubclass(sg.LogRejected, sg.InputError) and issubclass(sg.InputError, ValueError)
    assert (db.read_bytes(), study.status()) == before
    # The refused flight flown again in full is stored once; the same log again changes nothing.
    assert study.ingest(item["robot"], item["plan_id"], time, reference, output)["stored"] is True
    again = study.ingest(item["robot"], item["plan_id"], time, {"x": reference}, output)
    assert again["stored"] is False
    assert study.status()["samples"] == 1
    assert study.status() == cli_json("study", "status", str(db))


def test_a_log_in_milliseconds_from_any_origin_is_the_same_log(tmp_path):
    """`time_unit` is `study ingest --time-unit`: stamps in ms (or ns) from a robot's clock give
    the fit of the same log in seconds from 0."""
    outcomes, logged = [], None
    for name, unit, scale, origin in [("s", "s", 1.0, 0.0), ("ms", "ms", 1e3, 1234.5), ("ns", "ns", 1e9, 17.0)]:
        study = sg.Study.create(tmp_path / f"{name}.db", paper_config())
        item = study.next()[0]
        if logged is None:
            logged = flown(study, item, np.random.default_rng(6))
        time, reference, output = logged
        stamps = scale * (time + origin)
        outcome = study.ingest(item["robot"], item["plan_id"], stamps, reference, output, time_unit=unit)
        assert outcome["stored"] is True
        outcomes.append(study.status())
    assert outcomes[1] == outcomes[0] and outcomes[2] == approx_json(outcomes[0])
    with pytest.raises(sg.InputError, match="time_unit: time unit `h`"):
        study.ingest(item["robot"], item["plan_id"], time, reference, output, time_unit="h")


def test_a_multisine_log_needs_every_axis(tmp_path):
    study = sg.Study.create(tmp_path / "study.db", multisine_config())
    item = study.next()[0]
    time, reference, output = flown(study, item, np.random.default_rng(2))
    with pytest.raises(sg.InputError, match="expected a dict axis"):
        study.ingest(item["robot"], item["plan_id"], time, reference["x"], output["x"])
    with pytest.raises(sg.InputError, match="no `y`"):
        study.ingest(item["robot"], item["plan_id"], time, {"x": reference["x"]}, output)
    with pytest.raises(sg.InputError, match="`z` is not an axis"):
        extra = {**reference, "z": reference["x"]}
        study.ingest(item["robot"], item["plan_id"], time, extra, output)
    wrong = {axis: 1.2 * values for axis, values in reference.items()}
    with pytest.raises(sg.LogRejected, match="not the planned one"):
        study.ingest(item["robot"], item["plan_id"], time, wrong, output)
    assert study.status()["samples"] == 0


def approx_json(value):
    """`value` with every float compared to 1e-9 relative (two samplings of one trajectory)."""
    if isinstance(value, dict):
        return {key: approx_json(item) for key, item in value.items()}
    if isinstance(value, list):
        return [approx_json(item) for item in value]
    if isinstance(value, float):
        return pytest.approx(value, rel=1e-9, abs=1e-12)
    return value


def write_tracking_log(path, time, y_d, output):
    with open(path, "w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(["t", "x_d", "x_a"])
        writer.writerows(zip(*(map(repr, column.tolist()) for column in (time, y_d, output))))


def test_certify_from_python_is_study_certify(paper_study, tmp_path):
    study, _ = paper_study
    time = np.arange(2000) * 0.01
    y_d = 0.2 * np.sin(1.1 * time)
    baseline = measured("t", "x", time, y_d, np.random.default_rng(3))
    log = tmp_path / "baseline.csv"
    write_tracking_log(log, time, y_d, baseline)
    cli = cli_json(
        "study", "certify", str(study.path), "--trajectory", "x=0.2*sin(1.1*t)",
        "--duration", "20", "--hold", "0", "--ramp", "0", "--baseline-log", str(log),
    )
    report = study.certify(time, y_d, baseline_output=baseline)
    keys = {"baseline_error", "baseline_error_measured", "baseline_noise_std", "certificates"}
    assert set(report) == keys
    assert report == approx_json({key: cli[key] for key in report})
    # The measured baseline loses the target's noise; y_d as a dict is the same trajectory.
    assert report["baseline_error"] < report["baseline_error_measured"]
    assert study.certify(time, {"x": y_d}, {"x": baseline}) == report
    bounds = study.certify(time, y_d)
    assert bounds["baseline_error"] is None
    assert bounds["certificates"][0]["certificate"] is None
    assert bounds["certificates"][0]["bound"] == report["certificates"][0]["bound"]


def test_certify_with_a_source_module_residual_is_study_certify(paper_study, tmp_path):
    """`source_outputs` is `study certify --source-residual`: the source flying y_d with its own
    module gives its learned-module bound; the other source keeps the paper's."""
    study, _ = paper_study
    time = np.arange(2000) * 0.01
    y_d = 0.2 * np.sin(1.1 * time)
    rng = np.random.default_rng(5)
    baseline = measured("t", "x", time, y_d, rng)
    with_module = y_d + 0.004 * np.sin(2.3 * time) + NOISE_STD * rng.standard_normal(len(time))
    write_tracking_log(tmp_path / "baseline.csv", time, y_d, baseline)
    write_tracking_log(tmp_path / "s1.csv", time, y_d, with_module)
    cli = cli_json(
        "study", "certify", str(study.path), "--trajectory", "x=0.2*sin(1.1*t)",
        "--duration", "20", "--hold", "0", "--ramp", "0",
        "--baseline-log", str(tmp_path / "baseline.csv"),
        "--source-residual", f"s1={tmp_path / 's1.csv'}",
    )
    report = study.certify(time, y_d, baseline, source_outputs={"s1": with_module})
    assert report == approx_json({key: cli[key] for key in report})
    assert report != study.certify(time, y_d, baseline)
    assert study.certify(time, y_d, baseline, {"s1": {"x": with_module}}) == report
    with pytest.raises(sg.InputError, match="not a source of this study"):
        study.certify(time, y_d, baseline, {"s9": with_module})
    with pytest.raises(sg.InputError, match="expected a dict source"):
        study.certify(time, y_d, baseline, with_module)
    with pytest.raises(sg.InputError, match=r'source_outputs\["s1"\]'):
        study.certify(time, y_d, baseline, {"s1": with_module[:-1]})


def test_certify_refuses_what_the_study_cannot_certify(paper_study):
    study, _ = paper_study
    time = np.arange(1000) * 0.01
    y_d = 0.2 * np.sin(1.1 * time)
    with pytest.raises(sg.InputError, match="axis z: the trajectory moves along it"):
        study.certify(time, {"x": y_d, "z": y_d})
    with pytest.raises(sg.InputError, match="uniform"):
        study.certify(np.r_[time[:-1], 20.0], y_d)
    with pytest.raises(sg.InputError, match="no `x`"):
        study.certify(time, {"y": y_d})


def test_certify_a_multisine_study_on_every_axis(multisine_study):
    study, _ = multisine_study
    time = np.arange(2000) * 0.01
    y_d = {"x": 0.2 * np.sin(1.1 * time), "y": 0.1 * np.sin(0.7 * time)}
    rng = np.random.default_rng(4)
    baseline = {axis: measured("t", axis, time, values, rng) for axis, values in y_d.items()}
    report = study.certify(time, y_d, baseline)
    (certificate,) = report["certificates"]
    assert [axis["axis"] for axis in certificate["axes"]] == ["x", "y"]
    assert len(report["baseline_noise_std"]) == 2
    assert certificate["certificate"] is not None
    with pytest.raises(sg.InputError, match="expected a dict axis"):
        study.certify(time, y_d["x"])


def test_import_from_another_study(paper_study, tmp_path):
    study, _ = paper_study
    other = sg.Study.create(tmp_path / "other.db", paper_config())
    imported = other.import_from(study.path, "s1")
    source_samples = study.status()["samples"] // 2
    assert imported == source_samples > 0
    assert other.status()["imported"] == imported
    assert other.import_from(str(study.path), "s1") == 0
    with pytest.raises(sg.InputError, match="not a source"):
        other.import_from(study.path, "t")
    # The target flies alone at the imported frequencies first.
    assert {item["robot"] for item in other.next()} == {"t"}
