#!/usr/bin/env python3
"""Fly one planned shareguard flight on a Crazyflie (cflib) and write its log.

shareguard runs this once per planned flight:

    shareguard study run STUDY.db --fly 'python3 examples/crazyflie/fly_plan.py --uri radio://0/80/2M/E7E7E7E7E7'

Contract (environment set by ``shareguard study run --fly``)
-------------------------------------------------------------
SHAREGUARD_STUDY      path of the study file (must exist).
SHAREGUARD_ROBOT      the robot's name in the study (e.g. ``t``, ``s1``).
SHAREGUARD_PLAN       the plan id.
SHAREGUARD_REFERENCE  path of a CSV to fly: header ``t`` then one column per axis, named
                      ``x``, ``y``, ``z`` (any non-empty subset, in that order); positions in
                      metres relative to the hover point, sampled at a steady rate from
                      t = 0 (the excitation is already faded in at the start). A UTF-8 BOM,
                      quoted fields and CRLF line ends are accepted; blank lines are skipped.
SHAREGUARD_LOG        where the flight log is written: CSV, header ``t`` then per axis of the
                      reference ``{axis}_r`` (setpoint actually sent, relative to the hover
                      point, m) and ``{axis}_a`` (measured position, state estimate minus
                      the hover point, m), e.g. ``t,x_r,x_a,z_r,z_a``. ``t`` is in seconds
                      from the first setpoint of the reference; one row every 1/100 s from
                      t = 0 to the last setpoint sent. Written atomically (temporary file in
                      the same folder, flush + fsync, os.replace). Nothing is written unless
                      the flight was flown completely.

Exit status
    0  the flight was flown and logged;
    3  fly it again, no log written: the link could not be opened or dropped, battery
       below ``--min-vbat``, the estimator did not settle, too few estimates or the
       height off by more than ``--max-hover-error`` at hover, the lowest setpoint below
       ``--min-z`` from the measured hover point, or the log has a gap longer than
       ``--max-gap`` (default 0.05 s) in [0, last setpoint];
    2  usage / configuration error (missing or invalid variable, unreadable or invalid
       reference, reference outside the safety limits, cflib not installed); nothing flown;
    1  any other failure, Ctrl-C included (shareguard stops the study). An error in the
       air first tries send_notify_setpoint_stop + land + stop.

``--dry-run`` validates everything above, prints the plan summary and exits 0 without
touching the radio, cflib or SHAREGUARD_LOG.

Safety: the reference is refused (exit 2) before take-off when the distance of any
setpoint from the hover point exceeds ``--max-offset`` (default 0.5 m), when the speed
between consecutive setpoints (including the step from the hover point to the first
setpoint) exceeds ``--max-speed`` (default 1.0 m/s), when ``--height`` plus the lowest z
offset is below ``--min-z`` (default 0.15 m), or when its rate is outside 10..250 Hz.
Someone must stand at the kill switch: this script cannot catch a bad estimator.

The pure functions (read_reference, check_limits, interpolate, align_samples,
resample_log, write_log, environment) need neither cflib nor a radio; cflib is imported
only inside ``fly``.
"""

import argparse
import bisect
import csv
import math
import os
import sys
import tempfile
import threading
import time
from collections import namedtuple

AXES = ("x", "y", "z")
LOG_RATE_HZ = 100
HOLD_AFTER_S = 0.2  # the last setpoint is held this long after the reference ends
MIN_RATE_HZ = 10.0
MAX_RATE_HZ = 250.0
DEFAULT_URI = "radio://0/80/2M/E7E7E7E7E7"

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_USAGE = 2
EXIT_RETRY = 3

ENV_NAMES = (
    "SHAREGUARD_STUDY",
    "SHAREGUARD_ROBOT",
    "SHAREGUARD_PLAN",
    "SHAREGUARD_REFERENCE",
    "SHAREGUARD_LOG",
)

FlightEnv = namedtuple("FlightEnv", "study robot plan reference log")


class UsageError(Exception):
    """A usage or configuration error: exit status 2, nothing flown."""


class RetryFlight(Exception):
    """The flight should be flown again: exit status 3, no log written."""


# ---------------------------------------------------------------------------
# Pure functions (no cflib, no radio)
# ---------------------------------------------------------------------------


def environment(env=None):
    """Read and validate the shareguard flight variables.

    ``env`` is a mapping (default ``os.environ``). Returns a ``FlightEnv`` with the
    study, robot, plan, reference and log values. Raises ``UsageError`` (exit 2) naming
    every missing or empty variable, a study or reference path that is not a file, or a
    log path whose folder does not exist or which is a folder itself.
    """
    if env is None:
        env = os.environ
    missing = [name for name in ENV_NAMES if not str(env.get(name, "")).strip()]
    if missing:
        raise UsageError(
            "missing environment variable%s %s (this script is meant to be run by "
            "`shareguard study run STUDY --fly ...`)"
            % ("s" if len(missing) > 1 else "", ", ".join(missing))
        )
    values = {name: env[name].strip() for name in ENV_NAMES}
    study = values["SHAREGUARD_STUDY"]
    reference = values["SHAREGUARD_REFERENCE"]
    log = values["SHAREGUARD_LOG"]
    if not os.path.isfile(study):
        raise UsageError("SHAREGUARD_STUDY=%s: no such file" % study)
    if not os.path.isfile(reference):
        raise UsageError("SHAREGUARD_REFERENCE=%s: no such file" % reference)
    if os.path.isdir(log):
        raise UsageError("SHAREGUARD_LOG=%s: is a folder, expected a file path" % log)
    folder = os.path.dirname(os.path.abspath(log))
    if not os.path.isdir(folder):
        raise UsageError("SHAREGUARD_LOG=%s: folder %s does not exist" % (log, folder))
    return FlightEnv(
        study=study,
        robot=values["SHAREGUARD_ROBOT"],
        plan=values["SHAREGUARD_PLAN"],
        reference=reference,
        log=log,
    )


def read_reference(path):
    """Read a reference CSV; return ``(times, {axis: values})``.

    The header is ``t`` followed by a non-empty subset of ``x``, ``y``, ``z`` in that
    order. A UTF-8 BOM, quoted fields, surrounding spaces and CRLF line ends are
    accepted; blank lines are skipped. Times must start at 0, increase strictly and be
    steady (every step within 10 % of the mean step); every value must be a finite
    number. Errors raise ``UsageError`` with ``path:line:`` in front of the message.
    """
    try:
        handle = open(path, "r", encoding="utf-8-sig", newline="")
    except OSError as error:
        raise UsageError("%s: cannot read the reference: %s" % (path, error.strerror or error))
    with handle:
        reader = csv.reader(handle, skipinitialspace=True)
        try:
            rows = []
            header = None
            header_line = 0
            for row in reader:
                if not row or all(not field.strip() for field in row):
                    continue
                if header is None:
                    header = [field.strip() for field in row]
                    header_line = reader.line_num
                else:
                    rows.append((reader.line_num, row))
        except UnicodeDecodeError as error:
            raise UsageError("%s: not UTF-8 text (%s)" % (path, error))
        except csv.Error as error:
            raise UsageError("%s:%d: %s" % (path, reader.line_num, error))
    if header is None:
        raise UsageError("%s: empty reference (expected a header `t,x,...`)" % path)
    if header[0] != "t":
        raise UsageError(
            "%s:%d: the first column must be `t`, found `%s`" % (path, header_line, header[0])
        )
    axes = header[1:]
    if not axes:
        raise UsageError("%s:%d: no axis column after `t` (expected x, y and/or z)" % (path, header_line))
    for axis in axes:
        if axis not in AXES:
            raise UsageError(
                "%s:%d: unknown column `%s` (axes are x, y, z)" % (path, header_line, axis)
            )
    if len(set(axes)) != len(axes) or sorted(axes, key=AXES.index) != axes:
        raise UsageError(
            "%s:%d: axis columns must be distinct and in the order x, y, z, found %s"
            % (path, header_line, ",".join(axes))
        )
    times = []
    values = {axis: [] for axis in axes}
    for line, row in rows:
        if len(row) != len(header):
            raise UsageError(
                "%s:%d: %d field%s, the header has %d"
                % (path, line, len(row), "" if len(row) == 1 else "s", len(header))
            )
        numbers = []
        for name, field in zip(header, row):
            try:
                number = float(field.strip())
            except ValueError:
                raise UsageError("%s:%d: column `%s`: `%s` is not a number" % (path, line, name, field))
            if not math.isfinite(number):
                raise UsageError("%s:%d: column `%s`: `%s` is not finite" % (path, line, name, field))
            numbers.append(number)
        if times and numbers[0] <= times[-1]:
            raise UsageError(
                "%s:%d: t = %s does not increase (previous %s)" % (path, line, numbers[0], times[-1])
            )
        times.append(numbers[0])
        for axis, number in zip(axes, numbers[1:]):
            values[axis].append(number)
    if len(times) < 2:
        raise UsageError("%s: the reference needs at least two rows, found %d" % (path, len(times)))
    step = (times[-1] - times[0]) / (len(times) - 1)
    if abs(times[0]) > 0.1 * step:
        raise UsageError("%s:%d: the reference must start at t = 0, found %s" % (path, rows[0][0], times[0]))
    for index in range(1, len(times)):
        if abs((times[index] - times[index - 1]) - step) > 0.1 * step:
            raise UsageError(
                "%s:%d: unsteady sampling: step %.6g s, the mean step is %.6g s"
                % (path, rows[index][0], times[index] - times[index - 1], step)
            )
    return times, values


def check_limits(times, values, max_offset=0.5, max_speed=1.0, height=None, min_z=0.15):
    """Check a reference against the safety limits; return a summary dict.

    ``values`` maps axis -> offsets (m) at ``times`` (s). Refused with ``UsageError``:
    a peak distance from the hover point (Euclidean over the axes) above ``max_offset``;
    a speed between consecutive setpoints, or from the hover point to the first
    setpoint over one step, above ``max_speed``; a rate outside 10..250 Hz; and, when
    ``height`` is given, ``height + min(z)`` (or ``height`` without z) below ``min_z``.
    The summary has ``rate_hz``, ``duration_s``, ``peak_m``, ``speed_m_s`` and
    ``samples``.
    """
    count = len(times)
    if count < 2:
        raise UsageError("the reference needs at least two samples")
    for axis, column in values.items():
        if len(column) != count:
            raise UsageError("axis %s has %d values for %d times" % (axis, len(column), count))
    duration = times[-1] - times[0]
    rate = (count - 1) / duration
    axes = list(values)

    def distance(index):
        return math.sqrt(sum(values[axis][index] ** 2 for axis in axes))

    peak = max(distance(index) for index in range(count))
    step = duration / (count - 1)
    speed = distance(0) / step  # from the hover point to the first setpoint
    for index in range(1, count):
        dt = times[index] - times[index - 1]
        moved = math.sqrt(
            sum((values[axis][index] - values[axis][index - 1]) ** 2 for axis in axes)
        )
        speed = max(speed, moved / dt)
    problems = []
    if not MIN_RATE_HZ <= rate <= MAX_RATE_HZ:
        problems.append(
            "rate %.4g Hz is outside %g..%g Hz" % (rate, MIN_RATE_HZ, MAX_RATE_HZ)
        )
    if peak > max_offset:
        problems.append("peak offset %.4g m exceeds --max-offset %g m" % (peak, max_offset))
    if speed > max_speed:
        problems.append("speed %.4g m/s exceeds --max-speed %g m/s" % (speed, max_speed))
    if height is not None:
        lowest = height + (min(values["z"]) if "z" in values else 0.0)
        if lowest < min_z:
            problems.append(
                "lowest setpoint z = %.4g m (height %g m + min z offset) is below --min-z %g m"
                % (lowest, height, min_z)
            )
    if problems:
        raise UsageError("reference refused before take-off: " + "; ".join(problems))
    return {
        "rate_hz": rate,
        "duration_s": duration,
        "peak_m": peak,
        "speed_m_s": speed,
        "samples": count,
    }


def interpolate(times, values, at):
    """Linearly interpolate ``values`` sampled at increasing ``times`` onto ``at``.

    ``at`` is a number or a sequence of numbers; the result is a float or a list.
    Outside ``[times[0], times[-1]]`` the end values are held (no extrapolation).
    """
    if len(times) != len(values) or not times:
        raise ValueError("interpolate needs as many values as times, at least one")
    single = not hasattr(at, "__iter__")
    points = [at] if single else list(at)
    out = []
    last = len(times) - 1
    for point in points:
        if point <= times[0]:
            out.append(float(values[0]))
        elif point >= times[last]:
            out.append(float(values[last]))
        else:
            right = bisect.bisect_right(times, point)
            left = right - 1
            span = times[right] - times[left]
            weight = (point - times[left]) / span
            out.append(values[left] + weight * (values[right] - values[left]))
    return out[0] if single else out


def align_samples(samples):
    """Put log samples on the host clock; return ``[(host_time, values), ...]``.

    ``samples`` is a list of ``(host_arrival_s, firmware_timestamp_ms, values)``. The
    firmware time stamps are steady but on the Crazyflie's clock; arrival times are on
    the host clock but late by a varying radio latency. The offset is the smallest
    ``arrival - timestamp`` (the sample that arrived fastest), so the result keeps the
    firmware's spacing on the host clock. Samples are returned sorted by time.
    """
    if not samples:
        return []
    offset = min(arrival - stamp / 1000.0 for arrival, stamp, _ in samples)
    aligned = [(stamp / 1000.0 + offset, values) for _, stamp, values in samples]
    aligned.sort(key=lambda item: item[0])
    return aligned


def resample_log(sent, measured, origin, axes, rate_hz=LOG_RATE_HZ, max_gap_s=0.05):
    """Build the log rows from what was sent and what was measured.

    ``sent`` is ``[(t, {axis: offset}), ...]``: each setpoint actually sent, ``t`` in
    seconds from the first one (so ``sent[0][0] == 0``), offsets relative to the hover
    point. ``measured`` is ``[(t, {axis: position}), ...]`` on the same clock, absolute
    state-estimate positions. ``origin`` maps axis -> hover point. Returns
    ``(times, setpoints, measured)`` on a grid ``0, 1/rate, ...`` up to the last
    setpoint: setpoints interpolated from ``sent`` and measured = estimate - origin.
    Raises ``RetryFlight`` when the estimate does not cover the grid or has a gap longer
    than ``max_gap_s`` inside it (linear interpolation bridges shorter gaps).
    """
    if not sent:
        raise RetryFlight("no setpoint was sent")
    end = sent[-1][0]
    count = int(math.floor(end * rate_hz + 1e-9)) + 1
    grid = [index / rate_hz for index in range(count)]
    if not measured:
        raise RetryFlight("no state estimate was logged")
    stamps = [item[0] for item in measured]
    before = [stamp for stamp in stamps if stamp <= 0.0]
    after = [stamp for stamp in stamps if stamp >= end]
    during = [stamp for stamp in stamps if 0.0 < stamp < end]
    points = [max(before) if before else 0.0] + during + [min(after) if after else end]
    worst, worst_at = 0.0, 0.0
    for left, right in zip(points, points[1:]):
        if right - left > worst:
            worst, worst_at = right - left, left
    if worst > max_gap_s + 1e-9:
        raise RetryFlight(
            "the log has a gap of %.3f s at t = %.3f s (longer than --max-gap %g s)"
            % (worst, worst_at, max_gap_s)
        )
    sent_times = [item[0] for item in sent]
    setpoints = {}
    actual = {}
    for axis in axes:
        setpoints[axis] = interpolate(sent_times, [item[1][axis] for item in sent], grid)
        positions = interpolate(stamps, [item[1][axis] - origin[axis] for item in measured], grid)
        actual[axis] = positions
    return grid, setpoints, actual


def write_log(path, times, setpoints, measured):
    """Write the flight log CSV at ``path`` atomically.

    Header ``t`` then ``{axis}_r,{axis}_a`` per axis, axes in x, y, z order (those of
    ``setpoints``); ``t`` and positions with 6 decimals. The rows go to a temporary file
    in the same folder, which is flushed, fsynced and renamed over ``path`` with
    ``os.replace`` (then the folder is fsynced where the OS allows), so a reader sees
    either no log or the whole log. The temporary file is removed on error.
    """
    axes = [axis for axis in AXES if axis in setpoints]
    if not axes or set(axes) != set(setpoints) or set(measured) != set(setpoints):
        raise ValueError("setpoints and measured must have the same axes among x, y, z")
    for axis in axes:
        if len(setpoints[axis]) != len(times) or len(measured[axis]) != len(times):
            raise ValueError("axis %s: columns must have one value per time" % axis)
    header = ["t"]
    for axis in axes:
        header += [axis + "_r", axis + "_a"]
    lines = [",".join(header)]
    for index, stamp in enumerate(times):
        fields = ["%.6f" % stamp]
        for axis in axes:
            fields.append("%.6f" % setpoints[axis][index])
            fields.append("%.6f" % measured[axis][index])
        lines.append(",".join(fields))
    text = "\n".join(lines) + "\n"
    folder = os.path.dirname(os.path.abspath(path))
    descriptor, temporary = tempfile.mkstemp(
        prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=folder
    )
    try:
        with os.fdopen(descriptor, "w", encoding="utf-8", newline="") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    except BaseException:
        try:
            os.unlink(temporary)
        except OSError:
            pass
        raise
    try:
        directory = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(directory)
    except OSError:
        pass
    finally:
        os.close(directory)


def summary_text(flight_env, times, values, limits, args):
    """The plan summary printed by ``--dry-run`` (and before a real flight)."""
    axes = ",".join(values)
    return "\n".join(
        [
            "study      %s" % flight_env.study,
            "robot      %s" % flight_env.robot,
            "plan       %s" % flight_env.plan,
            "reference  %s" % flight_env.reference,
            "axes       %s" % axes,
            "samples    %d at %.4g Hz, %.3f s" % (limits["samples"], limits["rate_hz"], limits["duration_s"]),
            "peak       %.4f m (limit %g m)" % (limits["peak_m"], args.max_offset),
            "speed      %.4f m/s (limit %g m/s)" % (limits["speed_m_s"], args.max_speed),
            "uri        %s" % args.uri,
            "height     %g m, hover %g s before the reference" % (args.height, args.hover_s),
            "log        %s (%d Hz, columns t,%s)"
            % (
                flight_env.log,
                LOG_RATE_HZ,
                ",".join("%s_r,%s_a" % (axis, axis) for axis in values),
            ),
        ]
    )


# ---------------------------------------------------------------------------
# Flying (cflib imported here only)
# ---------------------------------------------------------------------------


def fly(args, flight_env, times, values):
    """Fly the reference on the Crazyflie at ``args.uri``; return the log columns.

    Connects, checks the battery, resets the Kalman estimator and waits for it to
    settle, starts a 100 Hz log of ``stateEstimate.x/y/z``, takes off to
    ``args.height`` with the high-level commander, hovers ``args.hover_s`` seconds,
    takes the mean estimate over the last part of the hover as the origin, streams
    ``origin + reference`` with ``send_position_setpoint`` at the reference's own rate,
    holds the last setpoint for ``HOLD_AFTER_S`` (not logged as sent), hands back to the high-level commander (``send_notify_setpoint_stop``) and lands.
    Returns ``(times, setpoints, measured)`` for ``write_log``; raises ``RetryFlight``
    for a flight to fly again and ``UsageError`` when cflib is missing.
    """
    try:
        import cflib.crtp
        from cflib.crazyflie import Crazyflie
        from cflib.crazyflie.log import LogConfig
        from cflib.crazyflie.syncCrazyflie import SyncCrazyflie
        from cflib.crazyflie.syncLogger import SyncLogger
    except ImportError as error:
        raise UsageError("cflib is not installed (%s); `pip install cflib`" % error)

    axes = list(values)
    lost = threading.Event()
    lost_reason = []

    def on_lost(uri, message):
        lost_reason.append(message)
        lost.set()

    cflib.crtp.init_drivers()
    cache = os.path.join(tempfile.gettempdir(), "shareguard-cflib-cache")
    os.makedirs(cache, exist_ok=True)
    cf = Crazyflie(rw_cache=cache)
    cf.connection_lost.add_callback(on_lost)
    scf = SyncCrazyflie(args.uri, cf=cf)
    try:
        scf.open_link()
    except Exception as error:  # cflib raises a bare Exception when the link fails
        raise RetryFlight("could not connect to %s: %s" % (args.uri, error))

    def check_link():
        if lost.is_set() or not cf.is_connected():
            raise RetryFlight(
                "link to %s lost: %s" % (args.uri, lost_reason[0] if lost_reason else "disconnected")
            )

    def sleep_checking(seconds):
        deadline = time.monotonic() + seconds
        while True:
            check_link()
            left = deadline - time.monotonic()
            if left <= 0:
                return
            time.sleep(min(left, 0.05))

    flying = False
    flight_log = None
    try:
        # battery, before anything moves
        battery = LogConfig(name="shareguard_battery", period_in_ms=100)
        battery.add_variable("pm.vbat", "float")
        vbat = None
        with SyncLogger(scf, battery) as logger:
            for _, data, _ in logger:
                vbat = data["pm.vbat"]
                break
        check_link()
        if vbat is None:
            raise RetryFlight("no battery reading from %s" % args.uri)
        if vbat < args.min_vbat:
            raise RetryFlight(
                "battery %.2f V is below --min-vbat %.2f V: charge or swap it" % (vbat, args.min_vbat)
            )
        print("battery %.2f V" % vbat, flush=True)

        # reset the estimator and wait until the position variance settles
        cf.param.set_value("kalman.resetEstimation", "1")
        time.sleep(0.1)
        cf.param.set_value("kalman.resetEstimation", "0")
        variance = LogConfig(name="shareguard_variance", period_in_ms=100)
        for name in ("kalman.varPX", "kalman.varPY", "kalman.varPZ"):
            variance.add_variable(name, "float")
        window = {name: [] for name in ("kalman.varPX", "kalman.varPY", "kalman.varPZ")}
        deadline = time.monotonic() + args.estimator_timeout_s
        settled = False
        with SyncLogger(scf, variance) as logger:
            for _, data, _ in logger:
                for name, history in window.items():
                    history.append(data[name])
                    del history[:-10]
                if all(len(h) == 10 and max(h) - min(h) < 0.001 for h in window.values()):
                    settled = True
                    break
                if time.monotonic() > deadline:
                    break
        check_link()
        if not settled:
            raise RetryFlight(
                "the position estimate did not settle within %g s" % args.estimator_timeout_s
            )

        # the flight log: state estimate at 100 Hz, firmware stamps + host arrival times
        samples = []
        samples_lock = threading.Lock()

        def on_state(timestamp, data, _config):
            arrival = time.monotonic()
            with samples_lock:
                samples.append(
                    (arrival, timestamp, {axis: data["stateEstimate." + axis] for axis in AXES})
                )

        flight_log = LogConfig(name="shareguard_state", period_in_ms=int(1000 / LOG_RATE_HZ))
        for axis in AXES:
            flight_log.add_variable("stateEstimate." + axis, "float")
        cf.log.add_config(flight_log)
        flight_log.data_received_cb.add_callback(on_state)
        flight_log.start()

        if hasattr(cf, "platform") and hasattr(cf.platform, "send_arming_request"):
            cf.platform.send_arming_request(True)
            time.sleep(1.0)

        commander = cf.high_level_commander
        takeoff_s = max(1.5, args.height / 0.3)
        flying = True
        commander.takeoff(args.height, takeoff_s)
        sleep_checking(takeoff_s + args.hover_s)

        # origin: mean estimate over the last second of the hover (at most)
        now = time.monotonic()
        window_s = min(1.0, max(0.3, args.hover_s))
        with samples_lock:
            recent = [v for arrival, _, v in samples if arrival >= now - window_s]
        if len(recent) < 0.5 * window_s * LOG_RATE_HZ:
            raise RetryFlight(
                "only %d state estimates in the last %.1f s of the hover" % (len(recent), window_s)
            )
        origin = {axis: sum(v[axis] for v in recent) / len(recent) for axis in AXES}
        if abs(origin["z"] - args.height) > args.max_hover_error:
            raise RetryFlight(
                "hovering at z = %.3f m, asked for %.3f m (more than %.2f m off)"
                % (origin["z"], args.height, args.max_hover_error)
            )
        if "z" in values and origin["z"] + min(values["z"]) < args.min_z:
            raise RetryFlight(
                "hovering at z = %.3f m, the lowest setpoint would be below --min-z %g m"
                % (origin["z"], args.min_z)
            )
        print(
            "origin x=%.3f y=%.3f z=%.3f; streaming %d setpoints"
            % (origin["x"], origin["y"], origin["z"], len(times)),
            flush=True,
        )

        # stream origin + reference at the reference's own times
        sent = []
        start = time.monotonic() + 0.05
        first_sent = None
        for index, stamp in enumerate(times):
            target = start + (stamp - times[0])
            while True:
                left = target - time.monotonic()
                if left <= 0:
                    break
                time.sleep(left if left < 0.002 else left - 0.001)
            check_link()
            offset = {axis: (values[axis][index] if axis in values else 0.0) for axis in AXES}
            cf.commander.send_position_setpoint(
                origin["x"] + offset["x"], origin["y"] + offset["y"], origin["z"] + offset["z"], 0.0
            )
            sent_at = time.monotonic()
            if first_sent is None:
                first_sent = sent_at
            sent.append((sent_at - first_sent, {axis: offset[axis] for axis in axes}))

        # hold the last setpoint a little, so the log past the end is not the landing
        last = [origin[axis] + offset[axis] for axis in AXES]
        hold_until = time.monotonic() + HOLD_AFTER_S
        while time.monotonic() < hold_until:
            time.sleep(min(0.02, max(0.0, hold_until - time.monotonic())))
            check_link()
            cf.commander.send_position_setpoint(last[0], last[1], last[2], 0.0)

        # hand back to the high-level commander and land where we are
        cf.commander.send_notify_setpoint_stop()
        land_s = max(1.5, args.height / 0.3)
        commander.land(0.0, land_s)
        sleep_checking(land_s + 0.5)
        commander.stop()
        flying = False
        time.sleep(0.1)
        flight_log.stop()
        with samples_lock:
            recorded = list(samples)
    finally:
        if flying and cf.is_connected():
            # anything went wrong in the air: hand back and land, best effort
            try:
                cf.commander.send_notify_setpoint_stop()
                cf.high_level_commander.land(0.0, max(1.5, args.height / 0.3))
                time.sleep(max(1.5, args.height / 0.3) + 0.5)
                cf.high_level_commander.stop()
            except Exception as error:
                print("landing after an error failed: %s" % error, file=sys.stderr)
        elif flying:
            print(
                "LINK LOST IN THE AIR: the Crazyflie stops its motors after its "
                "setpoint timeout; check it before flying again",
                file=sys.stderr,
            )
        try:
            scf.close_link()
        except Exception:
            pass

    measured = [
        (stamp - first_sent, value) for stamp, value in align_samples(recorded)
    ]
    return resample_log(sent, measured, origin, axes, LOG_RATE_HZ, args.max_gap)


# ---------------------------------------------------------------------------
# Entry point
# ---------------------------------------------------------------------------


def parser(env):
    """The command-line parser (``env`` supplies the ``CF_URI`` default)."""
    result = argparse.ArgumentParser(
        description="Fly one planned shareguard flight on a Crazyflie and write its log "
        "(run by `shareguard study run STUDY --fly ...`).",
    )
    result.add_argument(
        "--uri",
        default=env.get("CF_URI") or DEFAULT_URI,
        help="Crazyflie URI (default: $CF_URI or %s)" % DEFAULT_URI,
    )
    result.add_argument("--height", type=float, default=0.5, help="hover height, m (default 0.5)")
    result.add_argument(
        "--hover-s", type=float, default=2.0, help="settle at hover before the reference, s (default 2)"
    )
    result.add_argument(
        "--dry-run", action="store_true", help="no radio: print the plan summary and write nothing"
    )
    result.add_argument(
        "--max-offset", type=float, default=0.5, help="refuse a reference farther than this from the hover point, m (default 0.5)"
    )
    result.add_argument(
        "--max-speed", type=float, default=1.0, help="refuse a reference faster than this, m/s (default 1.0)"
    )
    result.add_argument(
        "--min-z", type=float, default=0.15, help="refuse setpoints lower than this, m (default 0.15)"
    )
    result.add_argument(
        "--max-gap", type=float, default=0.05, help="longest log gap bridged by interpolation, s (default 0.05); longer: exit 3"
    )
    result.add_argument(
        "--min-vbat", type=float, default=3.6, help="battery voltage below which the flight is not started, V (default 3.6); exit 3"
    )
    result.add_argument(
        "--max-hover-error", type=float, default=0.15, help="largest hover height error before the reference, m (default 0.15); exit 3"
    )
    result.add_argument(
        "--estimator-timeout-s", type=float, default=20.0, help="time allowed for the position estimate to settle, s (default 20); exit 3"
    )
    return result


def main(argv=None, env=None):
    """Run one flight; return the exit status (0, 1, 2 or 3, see the module doc)."""
    if env is None:
        env = os.environ
    try:
        args = parser(env).parse_args(argv)
    except SystemExit as stop:  # argparse: 0 for --help, 2 for a usage error
        return stop.code if isinstance(stop.code, int) else EXIT_USAGE
    try:
        for name in ("height", "hover_s", "max_offset", "max_speed", "max_gap", "estimator_timeout_s"):
            value = getattr(args, name)
            positive = value > 0 or (name == "hover_s" and value == 0)
            if not math.isfinite(value) or not positive:
                raise UsageError("--%s must be a positive number (--hover-s may be 0), got %s" % (name.replace("_", "-"), value))
        flight_env = environment(env)
        times, values = read_reference(flight_env.reference)
        limits = check_limits(
            times, values, args.max_offset, args.max_speed, height=args.height, min_z=args.min_z
        )
        print(summary_text(flight_env, times, values, limits, args), flush=True)
        if args.dry_run:
            print("dry run: nothing flown, nothing written", flush=True)
            return EXIT_OK
        log_times, setpoints, measured = fly(args, flight_env, times, values)
        write_log(flight_env.log, log_times, setpoints, measured)
        print("flown; log written to %s (%d rows)" % (flight_env.log, len(log_times)), flush=True)
        return EXIT_OK
    except UsageError as error:
        print("fly_plan: error: %s" % error, file=sys.stderr)
        return EXIT_USAGE
    except RetryFlight as error:
        print("fly_plan: fly again: %s" % error, file=sys.stderr)
        return EXIT_RETRY
    except KeyboardInterrupt:
        print("fly_plan: interrupted", file=sys.stderr)
        return EXIT_FAILURE
    except Exception as error:  # anything else stops the study
        print("fly_plan: failed: %s: %s" % (type(error).__name__, error), file=sys.stderr)
        return EXIT_FAILURE


if __name__ == "__main__":
    sys.exit(main())
