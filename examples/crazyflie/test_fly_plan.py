"""Tests of fly_plan.py without hardware, network or cflib (standard library only).

Run: cd examples/crazyflie && python3 -m unittest -v test_fly_plan
"""

import contextlib
import csv
import io
import math
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import fly_plan  # noqa: E402  (cflib must not be needed to import it)

SCRIPT = os.path.join(HERE, "fly_plan.py")


def write(path, text, mode="w", **kwargs):
    with open(path, mode, **kwargs) as handle:
        handle.write(text)
    return path


def sine_reference(path, axes=("x", "z"), rate=50.0, seconds=2.0, amplitude=0.1, freq=0.5):
    """A faded-in sine reference CSV (starts at 0, speed well under the limits)."""
    count = int(round(seconds * rate)) + 1
    lines = [",".join(("t",) + tuple(axes))]
    for index in range(count):
        t = index / rate
        value = amplitude * math.sin(2 * math.pi * freq * t)
        lines.append(",".join(["%.6f" % t] + ["%.6f" % value for _ in axes]))
    return write(path, "\n".join(lines) + "\n")


class TempDir(unittest.TestCase):
    def setUp(self):
        self._dir = tempfile.TemporaryDirectory()
        self.dir = self._dir.name

    def tearDown(self):
        self._dir.cleanup()

    def path(self, name):
        return os.path.join(self.dir, name)

    def fake_env(self, **overrides):
        study = write(self.path("study.db"), "")
        reference = sine_reference(self.path("reference.csv"))
        env = {
            "SHAREGUARD_STUDY": study,
            "SHAREGUARD_ROBOT": "t",
            "SHAREGUARD_PLAN": "7",
            "SHAREGUARD_REFERENCE": reference,
            "SHAREGUARD_LOG": self.path("flight.csv"),
        }
        env.update(overrides)
        return {key: value for key, value in env.items() if value is not None}


class ReadReference(TempDir):
    def test_plain(self):
        path = write(self.path("r.csv"), "t,x,y,z\n0,0,0,0\n0.01,0.001,0.002,0.003\n0.02,0.002,0.004,0.006\n")
        times, values = fly_plan.read_reference(path)
        self.assertEqual(times, [0.0, 0.01, 0.02])
        self.assertEqual(list(values), ["x", "y", "z"])
        self.assertEqual(values["z"], [0.0, 0.003, 0.006])

    def test_bom_quotes_crlf_and_blank_lines(self):
        text = '\ufeff"t","x","z"\r\n"0","0","0"\r\n\r\n"0.02", "0.01" ,"-0.01"\r\n0.04,0.02,-0.02\r\n\r\n'
        path = write(self.path("r.csv"), text, encoding="utf-8", newline="")
        times, values = fly_plan.read_reference(path)
        self.assertEqual(times, [0.0, 0.02, 0.04])
        self.assertEqual(values, {"x": [0.0, 0.01, 0.02], "z": [0.0, -0.01, -0.02]})

    def test_single_axis(self):
        path = write(self.path("r.csv"), "t,y\n0,0\n0.1,0.01\n")
        times, values = fly_plan.read_reference(path)
        self.assertEqual(list(values), ["y"])

    def assertRefused(self, text, *fragments):
        path = write(self.path("bad.csv"), text, encoding="utf-8", newline="")
        with self.assertRaises(fly_plan.UsageError) as caught:
            fly_plan.read_reference(path)
        message = str(caught.exception)
        self.assertIn(path, message)
        for fragment in fragments:
            self.assertIn(fragment, message)
        return message

    def test_bad_number_names_file_and_line(self):
        self.assertRefused("t,x\r\n0,0\r\n0.01,abc\r\n0.02,0\r\n", ":3:", "`abc`", "column `x`")

    def test_bad_line_after_quoted_header_and_bom(self):
        self.assertRefused('\ufeff"t","x"\n0,0\n0.01,0.1,7\n', ":3:", "3 fields")

    def test_line_numbers_count_blank_lines(self):
        self.assertRefused("t,x\n0,0\n\n0.01,nan\n", ":4:", "not finite")

    def test_header_errors(self):
        self.assertRefused("time,x\n0,0\n1,0\n", ":1:", "`t`")
        self.assertRefused("t,w\n0,0\n1,0\n", ":1:", "`w`")
        self.assertRefused("t,z,x\n0,0,0\n1,0,0\n", ":1:", "order")
        self.assertRefused("t\n0\n1\n", ":1:", "no axis")
        self.assertRefused("", "empty")

    def test_time_errors(self):
        self.assertRefused("t,x\n0,0\n0.01,0\n0.01,0\n", ":4:", "does not increase")
        self.assertRefused("t,x\n0.5,0\n0.51,0\n0.52,0\n", ":2:", "t = 0")
        self.assertRefused("t,x\n0,0\n0.01,0\n0.03,0\n0.04,0\n", "unsteady")
        self.assertRefused("t,x\n0,0\n", "at least two rows")

    def test_missing_and_not_utf8(self):
        with self.assertRaises(fly_plan.UsageError) as caught:
            fly_plan.read_reference(self.path("nope.csv"))
        self.assertIn("nope.csv", str(caught.exception))
        path = write(self.path("latin.csv"), b"t,x\n0,0\n0.1,\xe9\n", mode="wb")
        with self.assertRaises(fly_plan.UsageError) as caught:
            fly_plan.read_reference(path)
        self.assertIn("latin.csv", str(caught.exception))


class CheckLimits(unittest.TestCase):
    times = [index * 0.01 for index in range(101)]

    def test_within_limits_summary(self):
        values = {"x": [0.1 * math.sin(t) for t in self.times]}
        summary = fly_plan.check_limits(self.times, values, 0.5, 1.0, height=0.5)
        self.assertAlmostEqual(summary["rate_hz"], 100.0)
        self.assertAlmostEqual(summary["duration_s"], 1.0)
        self.assertAlmostEqual(summary["peak_m"], 0.1 * math.sin(1.0))
        self.assertLess(summary["speed_m_s"], 0.11)
        self.assertEqual(summary["samples"], 101)

    def test_peak_is_euclidean(self):
        values = {"x": [0.4] * 101, "y": [0.4] * 101}  # each axis < 0.5, together 0.566
        with self.assertRaises(fly_plan.UsageError) as caught:
            fly_plan.check_limits(self.times, values, 0.5, 100.0)
        self.assertIn("--max-offset", str(caught.exception))

    def test_speed(self):
        values = {"x": [0.9 * t for t in self.times]}
        fly_plan.check_limits(self.times, values, 1.0, 1.0)
        values = {"x": [1.1 * t for t in self.times]}
        with self.assertRaises(fly_plan.UsageError) as caught:
            fly_plan.check_limits(self.times, values, 1.0, 1.0)
        self.assertIn("--max-speed", str(caught.exception))

    def test_step_from_hover_to_first_setpoint_counts(self):
        values = {"x": [0.05] * 101}  # 0.05 m in 0.01 s = 5 m/s at the start
        with self.assertRaises(fly_plan.UsageError) as caught:
            fly_plan.check_limits(self.times, values, 0.5, 1.0)
        self.assertIn("speed", str(caught.exception))

    def test_floor_and_rate(self):
        values = {"z": [-0.4 * math.sin(math.pi * t) for t in self.times]}
        with self.assertRaises(fly_plan.UsageError) as caught:
            fly_plan.check_limits(self.times, values, 0.5, 2.0, height=0.5, min_z=0.15)
        self.assertIn("--min-z", str(caught.exception))
        with self.assertRaises(fly_plan.UsageError):
            fly_plan.check_limits(self.times, {"x": [0.0] * 101}, 0.5, 1.0, height=0.1, min_z=0.15)
        slow = [index * 0.2 for index in range(10)]
        with self.assertRaises(fly_plan.UsageError) as caught:
            fly_plan.check_limits(slow, {"x": [0.0] * 10}, 0.5, 1.0)
        self.assertIn("Hz", str(caught.exception))


class Interpolate(unittest.TestCase):
    def test_linear_and_held_ends(self):
        times = [0.0, 1.0, 3.0]
        values = [0.0, 2.0, -2.0]
        self.assertEqual(fly_plan.interpolate(times, values, 0.5), 1.0)
        self.assertEqual(fly_plan.interpolate(times, values, [1.0, 2.0, 3.0]), [2.0, 0.0, -2.0])
        self.assertEqual(fly_plan.interpolate(times, values, [-1.0, 4.0]), [0.0, -2.0])
        self.assertEqual(fly_plan.interpolate(times, values, [0.0]), [0.0])

    def test_single_sample_and_mismatch(self):
        self.assertEqual(fly_plan.interpolate([1.0], [5.0], [0.0, 2.0]), [5.0, 5.0])
        with self.assertRaises(ValueError):
            fly_plan.interpolate([0.0, 1.0], [1.0], 0.5)


class AlignAndResample(unittest.TestCase):
    def test_align_uses_fastest_arrival(self):
        samples = [(10.030, 1000, {"x": 0}), (10.025, 1010, {"x": 1}), (10.060, 1020, {"x": 2})]
        aligned = fly_plan.align_samples(samples)
        self.assertEqual([round(t, 6) for t, _ in aligned], [10.015, 10.025, 10.035])

    def test_resample_grid_and_origin(self):
        sent = [(index * 0.02, {"x": index * 0.001}) for index in range(51)]  # to t = 1.0
        measured = [(-0.5 + index * 0.01, {"x": 2.0 + 0.01 * index, "z": 0.5}) for index in range(200)]
        grid, setpoints, actual = fly_plan.resample_log(sent, measured, {"x": 2.0, "z": 0.5}, ["x"])
        self.assertEqual(len(grid), 101)
        self.assertAlmostEqual(grid[-1], 1.0)
        self.assertAlmostEqual(setpoints["x"][50], 0.025)
        self.assertAlmostEqual(actual["x"][0], 0.5)  # sample at t = 0 is index 50
        self.assertEqual(set(setpoints), {"x"})

    def test_gap_bridged_or_retried(self):
        sent = [(index * 0.01, {"x": 0.0}) for index in range(101)]
        stamps = [index * 0.01 for index in range(-10, 111)]
        short = [t for t in stamps if not 0.40 < t < 0.44]  # 0.04 s gap
        long_gap = [t for t in stamps if not 0.40 < t < 0.47]  # 0.07 s gap
        as_log = lambda ts: [(t, {"x": 0.0}) for t in ts]
        fly_plan.resample_log(sent, as_log(short), {"x": 0.0}, ["x"], max_gap_s=0.05)
        with self.assertRaises(fly_plan.RetryFlight) as caught:
            fly_plan.resample_log(sent, as_log(long_gap), {"x": 0.0}, ["x"], max_gap_s=0.05)
        self.assertIn("gap", str(caught.exception))
        with self.assertRaises(fly_plan.RetryFlight):  # log ends before the reference does
            fly_plan.resample_log(sent, as_log([t for t in stamps if t < 0.9]), {"x": 0.0}, ["x"])
        with self.assertRaises(fly_plan.RetryFlight):  # log starts after it
            fly_plan.resample_log(sent, as_log([t for t in stamps if t > 0.1]), {"x": 0.0}, ["x"])
        with self.assertRaises(fly_plan.RetryFlight):
            fly_plan.resample_log(sent, [], {"x": 0.0}, ["x"])


class WriteLog(TempDir):
    def test_atomic_write_parses_back(self):
        path = self.path("flight.csv")
        write(path, "old contents\n")
        times = [0.0, 0.01, 0.02]
        setpoints = {"z": [0.0, 0.1, 0.2], "x": [0.0, -0.1, -0.2]}
        measured = {"z": [0.0, 0.05, 0.15], "x": [0.0, -0.05, -0.15]}
        fly_plan.write_log(path, times, setpoints, measured)
        self.assertEqual(os.listdir(self.dir), ["flight.csv"])  # no temporary file left
        with open(path, newline="") as handle:
            text = handle.read()
        self.assertEqual(text.splitlines()[0], "t,x_r,x_a,z_r,z_a")
        self.assertNotIn("\r", text)
        rows = list(csv.DictReader(io.StringIO(text)))
        self.assertEqual(len(rows), 3)
        self.assertEqual([float(row["t"]) for row in rows], times)
        self.assertEqual([float(row["x_r"]) for row in rows], setpoints["x"])
        self.assertEqual([float(row["z_a"]) for row in rows], measured["z"])

    def test_all_axes_header(self):
        path = self.path("flight.csv")
        columns = {axis: [0.0] for axis in "xyz"}
        fly_plan.write_log(path, [0.0], columns, columns)
        with open(path) as handle:
            self.assertEqual(handle.readline().strip(), "t,x_r,x_a,y_r,y_a,z_r,z_a")

    def test_failure_leaves_no_temporary_and_keeps_old_log(self):
        path = self.path("flight.csv")
        write(path, "old\n")
        with self.assertRaises(ValueError):
            fly_plan.write_log(path, [0.0, 0.01], {"x": [0.0]}, {"x": [0.0]})

        class Boom(Exception):
            pass

        real_replace = fly_plan.os.replace

        def failing_replace(source, target):
            raise Boom()

        fly_plan.os.replace = failing_replace
        try:
            with self.assertRaises(Boom):
                fly_plan.write_log(path, [0.0], {"x": [0.0]}, {"x": [0.0]})
        finally:
            fly_plan.os.replace = real_replace
        self.assertEqual(os.listdir(self.dir), ["flight.csv"])
        with open(path) as handle:
            self.assertEqual(handle.read(), "old\n")


class Environment(TempDir):
    def run_main(self, argv, env):
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = fly_plan.main(argv, env)
        return code, out.getvalue(), err.getvalue()

    def test_valid(self):
        env = self.fake_env()
        flight = fly_plan.environment(env)
        self.assertEqual(flight.robot, "t")
        self.assertEqual(flight.plan, "7")
        self.assertEqual(flight.log, env["SHAREGUARD_LOG"])

    def test_each_missing_variable_is_exit_2(self):
        for name in fly_plan.ENV_NAMES:
            with self.subTest(name=name):
                env = self.fake_env(**{name: None})
                code, out, err = self.run_main(["--dry-run"], env)
                self.assertEqual(code, 2)
                self.assertIn(name, err)
                code, _, err = self.run_main([], env)  # also without --dry-run
                self.assertEqual(code, 2)
                self.assertIn(name, err)
                env[name] = "  "
                self.assertEqual(self.run_main(["--dry-run"], env)[0], 2)

    def test_all_missing_named_at_once(self):
        with self.assertRaises(fly_plan.UsageError) as caught:
            fly_plan.environment({})
        for name in fly_plan.ENV_NAMES:
            self.assertIn(name, str(caught.exception))

    def test_bad_paths_are_exit_2(self):
        cases = {
            "SHAREGUARD_STUDY": self.path("missing.db"),
            "SHAREGUARD_REFERENCE": self.path("missing.csv"),
            "SHAREGUARD_LOG": os.path.join(self.dir, "no-such-folder", "flight.csv"),
        }
        for name, value in cases.items():
            with self.subTest(name=name):
                code, _, err = self.run_main(["--dry-run"], self.fake_env(**{name: value}))
                self.assertEqual(code, 2)
                self.assertIn(name, err)
        code, _, _ = self.run_main(["--dry-run"], self.fake_env(SHAREGUARD_LOG=self.dir))
        self.assertEqual(code, 2)

    def test_unreadable_or_unsafe_reference_is_exit_2(self):
        env = self.fake_env()
        write(env["SHAREGUARD_REFERENCE"], "t,x\n0,0\n0.01,oops\n")
        code, _, err = self.run_main(["--dry-run"], env)
        self.assertEqual(code, 2)
        self.assertIn(":3:", err)
        sine_reference(env["SHAREGUARD_REFERENCE"], amplitude=0.6, freq=0.1)
        code, _, err = self.run_main(["--dry-run"], env)
        self.assertEqual(code, 2)
        self.assertIn("--max-offset", err)
        sine_reference(env["SHAREGUARD_REFERENCE"], amplitude=0.3, freq=1.0)  # 1.9 m/s
        code, _, err = self.run_main(["--dry-run", "--max-offset", "0.5"], env)
        self.assertEqual(code, 2)
        self.assertIn("--max-speed", err)

    def test_bad_options_are_exit_2(self):
        env = self.fake_env()
        self.assertEqual(self.run_main(["--height", "-1", "--dry-run"], env)[0], 2)
        self.assertEqual(self.run_main(["--height", "nan", "--dry-run"], env)[0], 2)
        self.assertEqual(self.run_main(["--no-such-option"], env)[0], 2)
        self.assertEqual(self.run_main(["--hover-s", "0", "--dry-run"], env)[0], 0)

    def test_uri_default_from_cf_uri(self):
        env = self.fake_env(CF_URI="radio://0/42/2M/E7E7E7E701")
        code, out, _ = self.run_main(["--dry-run"], env)
        self.assertEqual(code, 0)
        self.assertIn("radio://0/42/2M/E7E7E7E701", out)
        code, out, _ = self.run_main(["--dry-run", "--uri", "radio://0/1/2M"], env)
        self.assertIn("radio://0/1/2M", out)
        code, out, _ = self.run_main(["--dry-run"], self.fake_env())
        self.assertIn(fly_plan.DEFAULT_URI, out)

    def test_without_cflib_a_real_flight_is_exit_2(self):
        # cflib is absent here (or hidden): fly() must report it as a config error.
        saved = {name: module for name, module in sys.modules.items() if name.split(".")[0] == "cflib"}
        for name in saved:
            del sys.modules[name]
        sys.modules["cflib"] = None  # makes `import cflib...` raise ImportError
        try:
            code, _, err = self.run_main([], self.fake_env())
        finally:
            del sys.modules["cflib"]
            sys.modules.update(saved)
        self.assertEqual(code, 2)
        self.assertIn("cflib", err)
        self.assertFalse(os.path.exists(self.path("flight.csv")))


class Caller:
    """Stand-in for cflib's Caller (add_callback / remove_callback / call)."""

    def __init__(self):
        self.callbacks = []

    def add_callback(self, callback):
        self.callbacks.append(callback)

    def remove_callback(self, callback):
        self.callbacks.remove(callback)

    def call(self, *args):
        for callback in list(self.callbacks):
            callback(*args)


class SimulatedCrazyflie:
    """A simulated Crazyflie behind a fake cflib, on a virtual clock.

    It is not cflib and not a flight model: it checks the script's use of the API
    (order of calls, what is streamed, how the log is built), not how a Crazyflie flies.
    The position follows the active target with a 30 ms first-order lag.
    """

    def __init__(self, start=(1.0, -0.5, 0.0), vbat=4.0):
        self.now = 100.0
        self.position = list(start)
        self.target = list(start)
        self.vbat = vbat
        self.configs = []
        self.calls = []
        self.setpoints = []
        self.connected = False
        self.drop_after_setpoints = None  # link lost after this many setpoints
        self.silent = None  # (from, to) in seconds after the first setpoint: no log data
        self.fail_at_setpoint = None
        self.first_setpoint_at = None
        self.connection_lost = Caller()
        self.lost = False

    # virtual time
    def monotonic(self):
        return self.now

    def sleep(self, seconds):
        end = self.now + max(0.0, seconds)
        while True:
            tick = math.floor(self.now * 100 + 1e-9) / 100 + 0.01
            if tick > end + 1e-12:
                break
            self.step(tick)
        self.now = end

    def step(self, tick):
        dt = tick - self.now
        self.now = tick
        gain = 1 - math.exp(-dt / 0.03)
        for axis in range(3):
            self.position[axis] += (self.target[axis] - self.position[axis]) * gain
        stamp = int(round(tick * 1000))
        quiet = False
        if self.silent and self.first_setpoint_at is not None:
            since = tick - self.first_setpoint_at
            quiet = self.silent[0] <= since < self.silent[1]
        for config in self.configs:
            if config.started and stamp % config.period_in_ms == 0 and not quiet:
                config.data_received_cb.call(stamp, self.data(config), config)

    def data(self, config):
        values = {
            "stateEstimate.x": self.position[0],
            "stateEstimate.y": self.position[1],
            "stateEstimate.z": self.position[2],
            "pm.vbat": self.vbat,
            "kalman.varPX": 1e-4,
            "kalman.varPY": 1e-4,
            "kalman.varPZ": 1e-4,
        }
        return {name: values[name] for name in config.variables}

    def lose_link(self):
        self.connected = False
        if not self.lost:
            self.lost = True
            self.connection_lost.call("radio://sim", "Too many packets lost")

    # the fake cflib modules
    def modules(self):
        sim = self
        types = type(sys)
        cflib = types("cflib")
        crtp = types("cflib.crtp")
        crtp.init_drivers = lambda *a, **k: sim.calls.append("init_drivers")
        crazyflie = types("cflib.crazyflie")
        log = types("cflib.crazyflie.log")
        sync_cf = types("cflib.crazyflie.syncCrazyflie")
        sync_logger = types("cflib.crazyflie.syncLogger")

        class LogConfig:
            def __init__(self, name, period_in_ms):
                self.name, self.period_in_ms = name, period_in_ms
                self.variables, self.started = [], False
                self.data_received_cb = Caller()

            def add_variable(self, name, fetch_as=None):
                self.variables.append(name)

            def start(self):
                self.started = True

            def stop(self):
                self.started = False

            def delete(self):
                self.started = False

        class Log:
            def add_config(self, config):
                sim.configs.append(config)

        class Param:
            def set_value(self, name, value):
                sim.calls.append("param %s=%s" % (name, value))

        class HighLevel:
            def takeoff(self, height, duration, *a, **k):
                sim.calls.append("takeoff")
                sim.target[2] = height

            def land(self, height, duration, *a, **k):
                sim.calls.append("land")
                sim.target[2] = height

            def stop(self, *a, **k):
                sim.calls.append("stop")

        class Commander:
            def send_position_setpoint(self, x, y, z, yaw):
                if sim.fail_at_setpoint is not None and len(sim.setpoints) == sim.fail_at_setpoint:
                    raise RuntimeError("simulated failure")
                if sim.first_setpoint_at is None:
                    sim.first_setpoint_at = sim.now
                sim.setpoints.append((sim.now, x, y, z, yaw))
                sim.target = [x, y, z]
                if sim.drop_after_setpoints is not None and len(sim.setpoints) >= sim.drop_after_setpoints:
                    sim.lose_link()

            def send_notify_setpoint_stop(self, *a, **k):
                sim.calls.append("notify_setpoint_stop")

        class Platform:
            def send_arming_request(self, armed):
                sim.calls.append("arm")

        class Crazyflie:
            def __init__(self, rw_cache=None):
                self.log, self.param = Log(), Param()
                self.high_level_commander, self.commander = HighLevel(), Commander()
                self.platform = Platform()
                self.connection_lost = sim.connection_lost

            def is_connected(self):
                return sim.connected

        class SyncCrazyflie:
            def __init__(self, uri, cf=None):
                self.cf = cf

            def open_link(self):
                sim.calls.append("open_link")
                sim.connected = True

            def close_link(self):
                sim.calls.append("close_link")
                sim.connected = False

        class SyncLogger:
            def __init__(self, scf, config):
                self.config, self.queue = config, []

            def __enter__(self):
                sim.configs.append(self.config)
                self.config.data_received_cb.add_callback(self.receive)
                self.config.start()
                return self

            def __exit__(self, *exc):
                self.config.stop()
                self.config.data_received_cb.remove_callback(self.receive)

            def receive(self, stamp, data, config):
                self.queue.append((stamp, data, config))

            def __iter__(self):
                return self

            def __next__(self):
                for _ in range(1000):
                    if self.queue:
                        return self.queue.pop(0)
                    sim.sleep(0.01)
                raise StopIteration

        crazyflie.Crazyflie = Crazyflie
        log.LogConfig = LogConfig
        sync_cf.SyncCrazyflie = SyncCrazyflie
        sync_logger.SyncLogger = SyncLogger
        cflib.crtp, cflib.crazyflie = crtp, crazyflie
        crazyflie.log, crazyflie.syncCrazyflie, crazyflie.syncLogger = log, sync_cf, sync_logger
        return {
            "cflib": cflib,
            "cflib.crtp": crtp,
            "cflib.crazyflie": crazyflie,
            "cflib.crazyflie.log": log,
            "cflib.crazyflie.syncCrazyflie": sync_cf,
            "cflib.crazyflie.syncLogger": sync_logger,
        }


class SimulatedFlight(TempDir):
    """fly() against a fake cflib on a virtual clock (no radio, runs in milliseconds)."""

    def fly(self, sim, argv=(), **env_overrides):
        env = self.fake_env(**env_overrides)
        saved_modules = {name: sys.modules.get(name) for name in sim.modules()}
        sys.modules.update(sim.modules())
        real_time = fly_plan.time
        fly_plan.time = sim  # monotonic() and sleep() on the virtual clock
        out, err = io.StringIO(), io.StringIO()
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                code = fly_plan.main(["--hover-s", "1"] + list(argv), env)
        finally:
            fly_plan.time = real_time
            for name, module in saved_modules.items():
                if module is None:
                    sys.modules.pop(name, None)
                else:
                    sys.modules[name] = module
        return code, out.getvalue(), err.getvalue(), env

    def read_log(self, path):
        with open(path, newline="") as handle:
            text = handle.read()
        return text.splitlines()[0], list(csv.DictReader(io.StringIO(text)))

    def test_flight_is_flown_and_logged(self):
        sim = SimulatedCrazyflie(start=(1.0, -0.5, 0.0))
        code, out, err, env = self.fly(sim)
        self.assertEqual(code, 0, err)
        self.assertEqual(
            [c for c in sim.calls if not c.startswith("param")],
            ["init_drivers", "open_link", "arm", "takeoff", "notify_setpoint_stop", "land", "stop", "close_link"],
        )
        self.assertIn("param kalman.resetEstimation=1", sim.calls)
        times, values = fly_plan.read_reference(env["SHAREGUARD_REFERENCE"])
        # one setpoint per reference row, at the reference's rate, origin + reference
        held = len(sim.setpoints) - len(times)  # then the last one, held a little
        self.assertTrue(5 <= held <= 12, held)
        self.assertEqual({p[1:] for p in sim.setpoints[-held - 1:]}, {sim.setpoints[-1][1:]})
        first = sim.setpoints[0][0]
        for (at, x, y, z, yaw), t, rx, rz in zip(sim.setpoints, times, values["x"], values["z"]):
            self.assertAlmostEqual(at - first, t, delta=0.002)
            self.assertAlmostEqual(x, 1.0 + rx, delta=1e-3)
            self.assertAlmostEqual(y, -0.5, delta=1e-3)
            self.assertAlmostEqual(z, 0.5 + rz, delta=1e-3)
            self.assertEqual(yaw, 0.0)
        header, rows = self.read_log(env["SHAREGUARD_LOG"])
        self.assertEqual(header, "t,x_r,x_a,z_r,z_a")
        self.assertEqual(len(rows), 201)  # 2 s at 100 Hz, both ends
        self.assertEqual(float(rows[0]["t"]), 0.0)
        self.assertAlmostEqual(float(rows[-1]["t"]), 2.0, places=3)
        for row in rows:
            t = float(row["t"])
            self.assertAlmostEqual(float(row["x_r"]), fly_plan.interpolate(times, values["x"], t), delta=2e-3)
            self.assertAlmostEqual(float(row["x_a"]), float(row["x_r"]), delta=0.02)  # lagging follower
            self.assertAlmostEqual(float(row["z_a"]), float(row["z_r"]), delta=0.02)
        self.assertEqual(sorted(os.listdir(self.dir)), ["flight.csv", "reference.csv", "study.db"])

    def test_link_lost_is_exit_3_without_log(self):
        sim = SimulatedCrazyflie()
        sim.drop_after_setpoints = 30
        code, _, err, env = self.fly(sim)
        self.assertEqual(code, 3, err)
        self.assertIn("link", err)
        self.assertLessEqual(len(sim.setpoints), 31)
        self.assertFalse(os.path.exists(env["SHAREGUARD_LOG"]))

    def test_low_battery_is_exit_3_before_take_off(self):
        sim = SimulatedCrazyflie(vbat=3.4)
        code, _, err, env = self.fly(sim)
        self.assertEqual(code, 3, err)
        self.assertIn("battery", err)
        self.assertNotIn("takeoff", sim.calls)
        self.assertFalse(os.path.exists(env["SHAREGUARD_LOG"]))

    def test_log_gap_is_exit_3(self):
        sim = SimulatedCrazyflie()
        sim.silent = (0.5, 0.6)  # 0.1 s without state estimates during the reference
        code, _, err, env = self.fly(sim)
        self.assertEqual(code, 3, err)
        self.assertIn("gap", err)
        self.assertIn("land", sim.calls)
        self.assertFalse(os.path.exists(env["SHAREGUARD_LOG"]))
        sim = SimulatedCrazyflie()
        sim.silent = (0.5, 0.54)  # short enough to bridge
        self.assertEqual(self.fly(sim)[0], 0)

    def test_error_in_the_air_lands_and_is_exit_1(self):
        sim = SimulatedCrazyflie()
        sim.fail_at_setpoint = 10
        code, _, err, env = self.fly(sim)
        self.assertEqual(code, 1, err)
        self.assertIn("simulated failure", err)
        self.assertEqual(sim.calls[-4:], ["notify_setpoint_stop", "land", "stop", "close_link"])
        self.assertFalse(os.path.exists(env["SHAREGUARD_LOG"]))

    def test_unsafe_reference_never_connects(self):
        sim = SimulatedCrazyflie()
        code, _, err, _ = self.fly(sim, ["--max-offset", "0.05"])
        self.assertEqual(code, 2)
        self.assertEqual(sim.calls, [])


class DryRunEndToEnd(TempDir):
    def test_dry_run_subprocess_without_cflib(self):
        env = dict(os.environ)
        env.update(self.fake_env())
        env.pop("CF_URI", None)
        # a `cflib` that cannot be imported, first on the path, so it is absent even
        # on a machine that has the real one installed
        blocker = os.path.join(self.dir, "blocker", "cflib")
        os.makedirs(blocker)
        write(os.path.join(blocker, "__init__.py"), "raise ImportError('cflib hidden by the test')\n")
        env["PYTHONPATH"] = os.path.dirname(blocker)
        before = sorted(os.listdir(self.dir))
        result = subprocess.run(
            [sys.executable, SCRIPT, "--dry-run", "--height", "0.6"],
            env=env,
            cwd=self.dir,
            capture_output=True,
            text=True,
            timeout=30,
        )
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("dry run: nothing flown, nothing written", result.stdout)
        self.assertIn("robot      t", result.stdout)
        self.assertIn("plan       7", result.stdout)
        self.assertIn("axes       x,z", result.stdout)
        self.assertIn("101 at 50 Hz, 2.000 s", result.stdout)
        self.assertIn("columns t,x_r,x_a,z_r,z_a", result.stdout)
        self.assertIn(fly_plan.DEFAULT_URI, result.stdout)
        self.assertEqual(sorted(os.listdir(self.dir)), before)  # nothing written
        self.assertFalse(os.path.exists(env["SHAREGUARD_LOG"]))

    def test_missing_variable_subprocess_exit_2(self):
        env = dict(os.environ)
        for name in fly_plan.ENV_NAMES:
            env.pop(name, None)
        result = subprocess.run(
            [sys.executable, SCRIPT, "--dry-run"], env=env, capture_output=True, text=True, timeout=30
        )
        self.assertEqual(result.returncode, 2)
        self.assertIn("SHAREGUARD_REFERENCE", result.stderr)


if __name__ == "__main__":
    unittest.main()
