"""shareguard.read_bag: a ROS 2 bag's flight log as arrays, against the golden CSV that an
independent writer (Python's mcap_ros2, crates/bag/tests/fixtures/make_bags.py) wrote beside the
bag."""

from __future__ import annotations

import csv

import numpy as np
import pytest

import shareguard as sg
from conftest import ROOT

FIXTURES = ROOT / "crates" / "bag" / "tests" / "fixtures"


def golden(name):
    with open(FIXTURES / f"{name}.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, values = rows[0], np.array(rows[1:], dtype=float)
    return {column: values[:, k] for k, column in enumerate(header)}


@pytest.mark.parametrize("name", ["pose_odometry", "point_transform"])
def test_a_bag_reads_as_its_golden_log(name):
    log = sg.read_bag(FIXTURES / f"{name}.mcap", "/cf/setpoint", "/cf/pose")
    expected = golden(name)
    np.testing.assert_allclose(log["t"], expected["t"], rtol=0, atol=1e-12)
    for axis in "xyz":
        np.testing.assert_allclose(log["reference"][axis], expected[f"{axis}_r"], atol=1e-12)
        np.testing.assert_allclose(log["output"][axis], expected[f"{axis}_a"], atol=1e-12)
    one = sg.read_bag(FIXTURES / f"{name}.mcap", "/cf/setpoint", "/cf/pose", axes=["z"])
    assert list(one["reference"]) == ["z"]
    np.testing.assert_array_equal(one["output"]["z"], log["output"]["z"])


def test_bad_bags_and_topics_are_input_errors(tmp_path):
    bag = FIXTURES / "pose_odometry.mcap"
    with pytest.raises(sg.InputError, match="/cf/setpoint"):
        sg.read_bag(bag, "/nope", "/cf/pose")
    with pytest.raises(sg.InputError, match="axis"):
        sg.read_bag(bag, "/cf/setpoint", "/cf/pose", axes=["w"])
    with pytest.raises(sg.InputError, match="not a file"):
        sg.read_bag(tmp_path, "/cf/setpoint", "/cf/pose")
    text = tmp_path / "log.mcap"
    text.write_text("t,x\n0,0\n")
    with pytest.raises(sg.InputError, match="log.mcap"):
        sg.read_bag(text, "/cf/setpoint", "/cf/pose")
    with pytest.raises(OSError):
        sg.read_bag(tmp_path / "missing.mcap", "/cf/setpoint", "/cf/pose")
