"""Robot logs (MCAP, ROS 2 and ROS 1 bags) read into a Dataset: written here from known
signals with the mcap, mcap-ros2-support and rosbags packages, then read back."""

import json
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from symid.cli import main
from symid.data import Dataset
from symid.data._logs import (
    HOLD,
    LINEAR,
    grid,
    hold,
    interpolate,
    parse_path,
    parse_spec,
    segments,
)

pytest.importorskip("mcap")
pytest.importorskip("mcap_ros2")
pytest.importorskip("rosbags")

from mcap.writer import Writer as McapWriter  # noqa: E402
from mcap_ros2.writer import Writer as Ros2McapWriter  # noqa: E402
from rosbags.rosbag1 import Writer as Bag1Writer  # noqa: E402
from rosbags.rosbag2 import StoragePlugin  # noqa: E402
from rosbags.rosbag2 import Writer as Bag2Writer  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

T0 = 1_700_000_000 * 10**9          # log times are ns since 1970, as a robot's
ROS2 = get_typestore(Stores.ROS2_HUMBLE)
ROS1 = get_typestore(Stores.ROS1_NOETIC)
JOINTS, FLOAT = "sensor_msgs/msg/JointState", "std_msgs/msg/Float64"
STATES = {"theta": "/joint_states.position[0]", "omega": "/joint_states.velocity[0]"}
INPUTS = {"u": "/cmd.data"}


def theta(t):
    return np.sin(np.pi * t)


def omega(t):
    return np.pi * np.cos(np.pi * t)


# ---------------------------------------------------------------- known logs
def joint_state(stamp_ns, position, velocity):
    return {"header": {"stamp": {"sec": stamp_ns // 10**9, "nanosec": stamp_ns % 10**9},
                       "frame_id": "base"},
            "name": ["shoulder", "elbow"], "position": [float(position), 0.5],
            "velocity": [float(velocity), 0.0], "effort": []}


def pendulum_log(seed=0, latency=0.0, gaps=((1.0, 1.3),)):
    """``{topic: (type, [(log time ns, message)])}``: joint states at 100 Hz (silent inside
    each of ``gaps``, stamped at the sample time, logged ``latency`` s (plus up to 1 ms of
    jitter when it is not 0) later) and a random piecewise-constant command at 25 Hz."""
    rng = np.random.default_rng(seed)
    t = np.round(np.arange(0, 301) * 0.01, 9)
    keep = np.ones(t.size, bool)
    for a, b in gaps:
        keep &= ~((t > a + 1e-9) & (t < b - 1e-9))
    states = []
    for tk in t[keep]:
        stamp = T0 + round(tk * 1e9)
        delay = round((latency + (rng.uniform(0, 1e-3) if latency else 0.0)) * 1e9)
        states.append((stamp + delay, joint_state(stamp, theta(tk), omega(tk))))
    tc = 0.005 + 0.04 * np.arange(75)
    commands = [(T0 + round(tk * 1e9), {"data": float(v)})
                for tk, v in zip(tc, rng.uniform(-2, 2, tc.size), strict=True)]
    return {"/joint_states": (JOINTS, states), "/cmd": (FLOAT, commands)}


def _merged(log):
    items = [(ns, topic, msg) for topic, (_, msgs) in log.items() for ns, msg in msgs]
    return sorted(items, key=lambda x: x[0])


def write_ros2_mcap(path, log):
    with open(path, "wb") as f:
        writer = Ros2McapWriter(f)
        schemas = {topic: writer.register_msgdef(msgtype, ROS2.generate_msgdef(msgtype, 2)[0])
                   for topic, (msgtype, _) in log.items()}
        for ns, topic, msg in _merged(log):
            writer.write_message(topic, schemas[topic], msg, log_time=ns, publish_time=ns)
        writer.finish()
    return path


def write_json_mcap(path, log, encoding="json"):
    with open(path, "wb") as f:
        writer = McapWriter(f)
        writer.start()
        channels = {}
        for topic, (msgtype, _) in log.items():
            schema = writer.register_schema(msgtype, "jsonschema", b"{}")
            channels[topic] = writer.register_channel(topic, encoding, schema)
        for ns, topic, msg in _merged(log):
            writer.add_message(channels[topic], log_time=ns, data=json.dumps(msg).encode(),
                               publish_time=ns)
        writer.finish()
    return path


def _ros_message(store, msgtype, msg):
    """A rosbags message object of the dict ``msg`` (JointState or Float64)."""
    types = store.types
    if msgtype == FLOAT:
        return types[FLOAT](data=msg["data"])
    stamp = msg["header"]["stamp"]
    time = types["builtin_interfaces/msg/Time"](sec=stamp["sec"], nanosec=stamp["nanosec"])
    header = (types["std_msgs/msg/Header"](stamp=time, frame_id="base") if store is ROS2
              else types["std_msgs/msg/Header"](seq=0, stamp=time, frame_id="base"))
    return types[JOINTS](header=header, name=msg["name"],
                         position=np.array(msg["position"]),
                         velocity=np.array(msg["velocity"]), effort=np.array([], float))


def write_ros2_bag(path, log, storage=StoragePlugin.SQLITE3):
    with Bag2Writer(path, version=9, storage_plugin=storage) as writer:
        conns = {topic: writer.add_connection(topic, msgtype, typestore=ROS2)
                 for topic, (msgtype, _) in log.items()}
        for ns, topic, msg in _merged(log):
            msgtype = log[topic][0]
            data = ROS2.serialize_cdr(_ros_message(ROS2, msgtype, msg), msgtype)
            writer.write(conns[topic], ns, data)
    return path


def write_ros1_bag(path, log):
    with Bag1Writer(path) as writer:
        conns = {topic: writer.add_connection(topic, msgtype, typestore=ROS1)
                 for topic, (msgtype, _) in log.items()}
        for ns, topic, msg in _merged(log):
            msgtype = log[topic][0]
            data = ROS1.serialize_ros1(_ros_message(ROS1, msgtype, msg), msgtype)
            writer.write(conns[topic], ns, data)
    return path


WRITERS = {
    "mcap-cdr": (lambda d, log: write_ros2_mcap(d / "log.mcap", log), Dataset.from_mcap),
    "mcap-json": (lambda d, log: write_json_mcap(d / "log.mcap", log), Dataset.from_mcap),
    "ros2-sqlite3": (lambda d, log: write_ros2_bag(d / "bag", log), Dataset.from_rosbag),
    "ros2-mcap": (lambda d, log: write_ros2_bag(d / "bag", log, StoragePlugin.MCAP),
                  Dataset.from_rosbag),
    "ros1": (lambda d, log: write_ros1_bag(d / "log.bag", log), Dataset.from_rosbag),
}


@pytest.fixture(scope="module")
def cdr_log(tmp_path_factory):
    return write_ros2_mcap(tmp_path_factory.mktemp("log") / "log.mcap", pendulum_log())


def grid_times(data):
    """Each sequence's sample times (s since T0), from the dataset's ``resampling``."""
    r = data.resampling
    zero = (r.origin_ns - T0) / 1e9
    return [zero + start + data.Ts * np.arange(len(frame))
            for start, (_, frame) in zip(r.starts, data.sequences(), strict=True)]


def last_command(log, t):
    """The command of ``log`` at or before each time ``t`` (s since T0), by a plain scan."""
    msgs = log["/cmd"][1]
    out = []
    for tk in t:
        before = [m["data"] for ns, m in msgs if (ns - T0) / 1e9 <= tk + 1e-9]
        out.append(before[-1])
    return np.array(out)


# ---------------------------------------------------------------- reading
@pytest.mark.parametrize("kind", sorted(WRITERS))
def test_states_are_interpolated_inputs_held_and_the_gap_splits(kind, tmp_path):
    write, read = WRITERS[kind]
    log = pendulum_log()
    path = write(tmp_path, log)
    with pytest.warns(UserWarning, match=r"1 gap\(s\) longer than max_gap=0\.12 s "
                                         r"\(in /joint_states: 1\).* 2 sequence"):
        data = read(path, states=STATES, inputs=INPUTS, Ts=0.015)
    assert data.states == ("theta", "omega") and data.inputs == ("u",)
    assert data.Ts == 0.015 and len(data.sequence_ids) == 2
    times = grid_times(data)
    assert times[0][0] == pytest.approx(0.005) and times[1][0] == pytest.approx(1.3)
    assert times[0][-1] <= 1.0 + 1e-9 and times[1][-1] <= 2.965 + 1e-9
    for t, (_, frame) in zip(times, data.sequences(), strict=True):
        # linear interpolation of 100 Hz samples: error <= h^2/8 max|f''|
        assert np.max(np.abs(frame["theta"] - theta(t))) < 0.01**2 / 8 * np.pi**2 * 1.01
        assert np.max(np.abs(frame["omega"] - omega(t))) < 0.01**2 / 8 * np.pi**3 * 1.01
        np.testing.assert_array_equal(frame["u"], last_command(log, t))
    assert data.resampling.methods == {"theta": LINEAR, "omega": LINEAR, "u": HOLD}


def test_the_held_input_is_a_command_not_a_blend(cdr_log):
    """Halfway between two commands the input is the earlier one, never their mean."""
    data = Dataset.from_mcap(cdr_log, states=STATES, inputs=INPUTS, Ts=0.02, max_gap=1.0)
    log = pendulum_log()
    sent = {m["data"] for _, m in log["/cmd"][1]}
    assert set(data.frame["u"]) <= sent
    t = grid_times(data)[0]
    np.testing.assert_array_equal(data.frame["u"], last_command(log, t))


def test_ts_is_the_median_period_of_the_slowest_topic(cdr_log):
    with pytest.warns(UserWarning, match="gap"):
        data = Dataset.from_mcap(cdr_log, states=STATES, inputs=INPUTS)
    assert data.Ts == pytest.approx(0.04, abs=1e-9)
    assert data.resampling.Ts_from == "/cmd" and data.resampling.max_gap == pytest.approx(0.12)
    assert "the median period of /cmd" in data.resampling.describe()
    only_states = Dataset.from_mcap(cdr_log, states=STATES, max_gap=1.0)
    assert only_states.Ts == pytest.approx(0.01, abs=1e-9)
    assert only_states.resampling.Ts_from == "/joint_states"


def test_no_gap_no_split_no_warning(tmp_path, recwarn):
    path = write_ros2_mcap(tmp_path / "log.mcap", pendulum_log(gaps=()))
    data = Dataset.from_mcap(path, states=STATES, inputs=INPUTS, Ts=0.02)
    assert len(data.sequence_ids) == 1 and not recwarn.list
    assert data.resampling.gaps == {} and data.resampling.dropped == 0


def test_a_stretch_too_short_for_a_transition_is_dropped_with_a_count(tmp_path):
    path = write_ros2_mcap(tmp_path / "log.mcap",
                           pendulum_log(gaps=((1.0, 1.3), (1.32, 1.6))))
    with pytest.warns(UserWarning, match=r"2 gap\(s\).* 3 sequence\(s\); 1 of them, shorter "
                                         r"than 2 samples, were dropped \(2 kept\)"):
        data = Dataset.from_mcap(path, states=STATES, inputs=INPUTS, Ts=0.04)
    assert len(data.sequence_ids) == 2 and data.resampling.dropped == 1
    assert [round(s, 6) for s in data.resampling.starts] == [0.005, 1.6]


def test_header_clock_removes_the_logging_latency(tmp_path):
    """Messages logged 2-3 ms after their stamp: on the header clock the samples are where
    the signal was; on the log clock they are late by the latency."""
    log = pendulum_log(latency=0.002)
    del log["/cmd"]
    path = write_json_mcap(tmp_path / "log.mcap", log)
    errors = {}
    for clock in ("header", "log"):
        with pytest.warns(UserWarning, match="gap"):
            data = Dataset.from_mcap(path, states=STATES, Ts=0.01, clock=clock)
        t = np.concatenate(grid_times(data))
        errors[clock] = np.max(np.abs(data.frame["theta"] - theta(t)))
    assert errors["header"] < 2e-4 < 4e-3 < errors["log"]


def test_angles_are_interpolated_across_the_wrap(tmp_path):
    """An angle that wraps from pi to -pi between two messages is interpolated along the
    short way (unwrapped), then wrapped."""
    steps = np.arange(200)
    angle = (2.0 * steps * 0.01 + np.pi) % (2 * np.pi) - np.pi     # 2 rad/s, wraps
    log = {"/joint_states": (JOINTS, [(T0 + int(k) * 10**7, joint_state(0, a, 2.0))
                                      for k, a in zip(steps, angle, strict=True)])}
    path = write_ros2_mcap(tmp_path / "log.mcap", log)
    data = Dataset.from_mcap(path, states=STATES, Ts=0.015, angles=["theta"])
    t = grid_times(data)[0]
    want = (2.0 * t + np.pi) % (2 * np.pi) - np.pi
    diff = (data.frame["theta"].to_numpy() - want + np.pi) % (2 * np.pi) - np.pi
    assert np.max(np.abs(diff)) < 1e-9
    plain = Dataset.from_mcap(path, states=STATES, Ts=0.015)
    wrong = (plain.frame["theta"].to_numpy() - want + np.pi) % (2 * np.pi) - np.pi
    assert np.max(np.abs(wrong)) > 1.0       # the naive blend across the wrap is far off


def test_a_nan_in_an_angle_stays_local_with_drop_nan(tmp_path):
    """A NaN message spoils only the grid samples next to it: later samples of the
    (unwrapped, interpolated) angle are still right, and drop_nan drops the spoiled ones."""
    steps = np.arange(200)
    angle = (2.0 * steps * 0.01 + np.pi) % (2 * np.pi) - np.pi
    angle[50] = np.nan
    log = {"/joint_states": (JOINTS, [(T0 + int(k) * 10**7, joint_state(0, a, 2.0))
                                      for k, a in zip(steps, angle, strict=True)])}
    path = write_json_mcap(tmp_path / "log.mcap", log)
    with pytest.warns(UserWarning, match=r"dropped 1 row\(s\) with NaN"):
        data = Dataset.from_mcap(path, states=STATES, Ts=0.015, angles=["theta"],
                                 drop_nan=True)
    t = grid(0.0, 1.99, 0.015)
    t = t[np.abs(t - 0.5) > 0.01]       # the one grid time between 0.49 s and 0.51 s
    assert len(data.sequence_ids) == 2 and data.n_samples == len(t)
    want = (2.0 * t + np.pi) % (2 * np.pi) - np.pi
    diff = (data.frame["theta"].to_numpy() - want + np.pi) % (2 * np.pi) - np.pi
    assert np.max(np.abs(diff)) < 1e-9


def test_a_list_of_specs_names_the_variables_by_their_specs(cdr_log):
    data = Dataset.from_mcap(cdr_log, states=["/joint_states.position[0]",
                                              ("w", "/joint_states.velocity[0]")],
                             inputs="/cmd.data", outputs=["/joint_states.position[1]"],
                             Ts=0.02, max_gap=1.0)
    assert data.states == ("joint_states_position_0", "w")
    assert data.inputs == ("cmd_data",) and data.outputs == ("joint_states_position_1",)
    np.testing.assert_allclose(data.frame["joint_states_position_1"], 0.5)


# ---------------------------------------------------------------- errors
@pytest.mark.parametrize("states, message", [
    ({"x": "/joint_state.position[0]"},
     r"no topic '/joint_state' in the log; the log's topics: /cmd \(std_msgs/msg/Float64\), "
     r"/joint_states \(sensor_msgs/msg/JointState\)"),
    ({"x": "/joint_states.positon[0]"},
     r"no field 'positon' in /joint_states \(sensor_msgs/msg/JointState\); its fields: "
     r"header, name, position, velocity, effort"),
    ({"x": "/joint_states.header.stamp.secs"},
     r"no field 'secs' in /joint_states.header.stamp .*; its fields: sec, nanosec"),
    ({"x": "/joint_states.position"},
     r"/joint_states.position \(.*\) is a list of 2 value\(s\), not a number; add an index, "
     r"e.g. /joint_states.position\[0\]"),
    ({"x": "/joint_states.name[0]"}, r"/joint_states.name\[0\] .* is text \('shoulder'\)"),
    ({"x": "/joint_states.position[2]"},
     r"/joint_states.position\[2\] .*index out of range, /joint_states.position has 2"),
    ({"x": "/joint_states.header"}, r"is a message with fields stamp, frame_id, not a number"),
    ({"x": "/joint_states.position[0]+1"}, r"cannot read the field path '.position\[0\]\+1'"),
    ({"x": "/joint_states..position"}, r"cannot read the field path"),
    ({"x": ""}, r"an empty signal spec"),
])
def test_a_bad_signal_is_refused_naming_topic_and_field(cdr_log, states, message):
    with pytest.raises(ValueError, match=message):
        Dataset.from_mcap(cdr_log, states=states, Ts=0.02)


def test_other_bad_arguments_are_refused(cdr_log, tmp_path):
    with pytest.raises(ValueError, match="at least one state or output"):
        Dataset.from_mcap(cdr_log, inputs=INPUTS)
    with pytest.raises(ValueError, match="two signals are named 'u'"):
        Dataset.from_mcap(cdr_log, states={"u": STATES["theta"]}, inputs=INPUTS)
    with pytest.raises(ValueError, match="unknown clock 'wall'"):
        Dataset.from_mcap(cdr_log, states=STATES, clock="wall")
    with pytest.raises(ValueError, match="Ts must be a positive number"):
        Dataset.from_mcap(cdr_log, states=STATES, Ts=-0.1)
    with pytest.raises(ValueError, match=r"/cmd \(std_msgs/msg/Float64\) has no header.stamp"):
        Dataset.from_mcap(cdr_log, states=STATES, inputs=INPUTS, clock="header")
    with pytest.raises(ValueError, match="no stretch of the log"):
        Dataset.from_mcap(cdr_log, states=STATES, Ts=0.02, max_gap=0.001)
    with pytest.raises(FileNotFoundError, match="no such log"):
        Dataset.from_mcap(tmp_path / "missing.mcap", states=STATES)
    (tmp_path / "folder").mkdir()
    with pytest.raises(ValueError, match="without a metadata.yaml: not a ROS 2 bag"):
        Dataset.from_rosbag(tmp_path / "folder", states=STATES)
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file at all")
    with pytest.raises(ValueError, match="cannot read as an MCAP file"):
        Dataset.from_mcap(tmp_path / "junk.mcap", states=STATES)


def test_an_unsupported_encoding_is_named(tmp_path):
    path = write_json_mcap(tmp_path / "log.mcap", pendulum_log(), encoding="protobuf")
    with pytest.raises(ValueError, match=r"message encoding 'protobuf' .* not supported"):
        Dataset.from_mcap(path, states=STATES)


def test_a_missing_package_names_the_extra(cdr_log, monkeypatch):
    monkeypatch.setitem(sys.modules, "mcap", None)
    monkeypatch.setitem(sys.modules, "mcap.reader", None)
    with pytest.raises(ImportError, match=r'needs mcap: pip install "symid\[logs\]"'):
        Dataset.from_mcap(cdr_log, states=STATES)


def test_a_ros2_bag_reads_from_its_storage_file_too(tmp_path):
    bag = write_ros2_bag(tmp_path / "bag", pendulum_log(gaps=()))
    (db,) = bag.glob("*.db3")
    a = Dataset.from_rosbag(db, states=STATES, inputs=INPUTS, Ts=0.02)
    b = Dataset.from_rosbag(bag, states=STATES, inputs=INPUTS, Ts=0.02)
    assert a.frame.equals(b.frame) and a.resampling.source == "bag"


# ---------------------------------------------------------------- properties
def test_spec_parser():
    assert parse_spec("/a.b[1].c", ["/a", "/a.b"]) == ("/a.b", (1, "c"))  # longest topic
    assert parse_spec("/a", ["/a"]) == ("/a", ())
    assert parse_path("[0][1].x_2") == (0, 1, "x_2")
    for bad in (".1x", ".a[-1]", ".a[]", "a", ".a.", ".__import__('os')"):
        with pytest.raises(ValueError):
            parse_path(bad)


times_st = st.lists(st.floats(0, 100, allow_nan=False), min_size=2, max_size=40,
                    unique=True).map(sorted).map(np.array)


@settings(max_examples=60, deadline=None)
@given(times_st, st.lists(st.floats(-50, 110, allow_nan=False), min_size=1, max_size=30),
       st.integers(0, 2**32 - 1))
def test_hold_is_the_last_sample_at_or_before(t, at, seed):
    v = np.random.default_rng(seed).normal(size=(len(t), 2))
    at = np.array([a for a in at if a >= t[0]] or [t[0]])
    got = hold(t, v, at)
    for a, row in zip(at, got, strict=True):
        k = max(i for i in range(len(t)) if t[i] <= a + 1e-9)
        np.testing.assert_array_equal(row, v[k])


@settings(max_examples=60, deadline=None)
@given(times_st, st.floats(-3, 3), st.floats(-3, 3), st.floats(0.01, 5))
def test_interpolation_reproduces_a_linear_signal_on_any_grid(t, a, b, Ts):
    v = (a + b * t)[:, None]
    at = grid(t[0], t[-1], Ts)
    assert at[0] == t[0] and at[-1] <= t[-1] + 1e-9 * Ts and len(at) >= 1
    np.testing.assert_allclose(interpolate(t, v, at)[:, 0], a + b * at, atol=1e-9)


@settings(max_examples=80, deadline=None)
@given(st.lists(times_st, min_size=1, max_size=3), st.floats(0.5, 20))
def test_segments_hold_no_gap_and_miss_no_covered_time(series, max_gap):
    times = {f"/t{i}": t for i, t in enumerate(series)}
    start = max(t[0] for t in series)
    end = min(t[-1] for t in series)
    if not start < end:
        with pytest.raises(ValueError, match="no time in common"):
            segments(times, max_gap)
        return
    intervals, counts = segments(times, max_gap)
    for a, b in intervals:
        assert start <= a < b <= end
        for t in series:   # no silence longer than max_gap inside an interval
            d = np.diff(t)
            assert not np.any((d > max_gap) & (t[:-1] < b) & (t[1:] > a))
    for x in np.linspace(start, end, 50):  # a time in no gap (nor at its ends) is covered
        in_gap = any(np.any((np.diff(t) > max_gap) & (t[:-1] <= x) & (t[1:] >= x))
                     for t in series)
        inside = any(a <= x <= b for a, b in intervals)
        assert in_gap or inside
    assert sum(counts.values()) >= len(intervals) - 1


# ---------------------------------------------------------------- end to end
def linear_log(Ts=0.02):
    """A known linear system, x' = A x + B u, logged exactly: states at 100 Hz (silent
    from 2 s to 2.5 s), a piecewise-constant command at 10 Hz."""
    A = np.array([[0.0, 1.0], [-4.0, -0.4]])
    B = np.array([[0.0], [1.0]])
    h = 0.01
    M = expm(np.block([[A, B], [np.zeros((1, 3))]]) * h)
    Ah, Bh = M[:2, :2], M[:2, 2:]
    rng = np.random.default_rng(3)
    u = rng.uniform(-1, 1, 41)
    x, states = np.array([0.3, 0.0]), []
    for k in range(401):
        if not 200 < k < 250:
            states.append((T0 + k * 10**7, joint_state(T0 + k * 10**7, x[0], x[1])))
        x = Ah @ x + Bh[:, 0] * u[k // 10]
    commands = [(T0 + j * 10**8, {"data": float(u[j])}) for j in range(41)]
    Md = expm(np.block([[A, B], [np.zeros((1, 3))]]) * Ts)
    return {"/joint_states": (JOINTS, states), "/cmd": (FLOAT, commands)}, Md[:2, :2], Md[:2, 2]


def test_a_state_space_model_fit_on_the_log_recovers_the_system(tmp_path):
    from sklearn.linear_model import LinearRegression

    from symid.dynamics import StateSpaceModel

    log, Ad, Bd = linear_log()
    path = write_ros2_mcap(tmp_path / "log.mcap", log)
    with pytest.warns(UserWarning, match="2 sequence"):
        data = Dataset.from_mcap(path, states=STATES, inputs=INPUTS, Ts=0.02)
    model = StateSpaceModel(LinearRegression(), target="next").fit(data)
    for i, name in enumerate(("theta", "omega")):
        fitted = model.models_[name]
        np.testing.assert_allclose(fitted.coef_, [*Ad[i], Bd[i]], atol=1e-6)
        assert abs(fitted.intercept_) < 1e-6


# ---------------------------------------------------------------- the command line
TINY = ["--n-epochs", "1", "--epoch-length", "20", "--population-size", "20", "-q"]


def test_symid_fit_reads_a_log(tmp_path, capsys):
    log, _, _ = linear_log()
    path = write_ros2_mcap(tmp_path / "log.mcap", log)
    with pytest.warns(UserWarning, match=r"1 gap\(s\)"):
        code = main(["fit", str(path), "--states", "theta=/joint_states.position[0],"
                     "omega=/joint_states.velocity[0]", "--inputs", "u=/cmd.data",
                     "--ts", "0.02", *TINY])
    text = capsys.readouterr().out
    assert code == 0, text
    assert "resampled to Ts=0.02 s" in text and "inputs by zero-order hold" in text
    assert "theta_next" in text and "omega_next" in text and "RMSE_sim" in text


def test_symid_fit_reads_a_ros2_bag_folder_with_bare_specs(tmp_path, capsys):
    bag = write_ros2_bag(tmp_path / "bag", pendulum_log(gaps=()))
    code = main(["fit", str(bag), "--states", "/joint_states.position[0]",
                 "--inputs", "/cmd.data", *TINY])
    text = capsys.readouterr().out
    assert code == 0, text
    assert "Ts=0.04 s (the median period of /cmd)" in text
    assert "joint_states_position_0" in text   # the variable named by its spec


@pytest.mark.parametrize("args, message", [
    (["--states", "x=/joint_states.positon[0]"], "no field 'positon' in /joint_states"),
    (["--states", "theta"], "no topic 'theta' in the log; the log's topics: /cmd"),
    (["--states", "=/cmd.data"], "needs a name and a signal"),
    (["--states", "x=/cmd.data", "--time", "t"], "--time is the clock"),
    (["--states", "x=/cmd.data", "--sequence", "run"], "--sequence does not apply"),
    (["--target", "x"], "is a robot log: fit a dynamic model"),
])
def test_symid_fit_log_errors_are_one_line(cdr_log, capsys, args, message):
    code = main(["fit", str(cdr_log), *args, *TINY])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("error:") and message in err and len(err.strip().splitlines()) == 1
