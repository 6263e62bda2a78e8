"""Robot logs read into a :class:`~symid.data.Dataset`: MCAP files and ROS 1 / ROS 2 bags.

A variable is one numeric field of the messages of one topic, named by a *spec*: the
topic, then a dotted field path with optional list indices, as
``"/joint_states.position[0]"`` or ``"/cmd_vel.linear.x"``.  Reading a log takes five
steps, each a small function below:

1. open the log and list its topics (:func:`_open_mcap`, :func:`_open_bag`);
2. resolve every spec against those topics (:func:`parse_spec`, :func:`select`);
3. collect one time series per topic: the time of each message (its log time, or its
   ``header.stamp``) and the selected fields (:func:`_collect`);
4. cut the span where every topic has messages into sequences at gaps, where a topic is
   silent for longer than ``max_gap`` (:func:`segments`);
5. resample each sequence on a uniform grid of period ``Ts``: states and outputs by linear
   interpolation, inputs by zero-order hold (:func:`interpolate`, :func:`hold`).

Nothing of the user's text is evaluated: specs are read by a small tokenizer.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from symid._utils._optional import require

CLOCKS = ("log", "header")
"""``log``: the time each message was written to the log; ``header``: its ``header.stamp``."""
ROLES = ("states", "inputs", "outputs")
GAP_PERIODS = 3.0
"""Default ``max_gap``: this many times the larger of ``Ts`` and the slowest topic's period."""
MIN_SAMPLES = 2
"""A sequence needs two samples to give one transition."""
HOLD_TOLERANCE = 1e-9
"""A message this close (s) after a grid time counts as at it (the clocks' resolution)."""
LINEAR, HOLD = "linear interpolation", "zero-order hold"
_SEQUENCE = "__log_sequence__"
_NAME = r"[A-Za-z_][A-Za-z0-9_]*"
_TOKEN = re.compile(rf"\.(?P<name>{_NAME})|\[(?P<index>[0-9]+)\]")


# ---------------------------------------------------------------- signal specs
@dataclass(frozen=True)
class Signal:
    """One selected variable: its name, role, spec, and the topic and field path it reads."""

    name: str
    role: str
    spec: str
    topic: str
    path: tuple[str | int, ...]

    @property
    def method(self) -> str:
        """How the signal is resampled: inputs are held, states and outputs interpolated."""
        return HOLD if self.role == "inputs" else LINEAR


def parse_spec(spec: str, topics: Sequence[str]) -> tuple[str, tuple[str | int, ...]]:
    """The topic and the field path of ``spec``, resolved against the log's ``topics``.

    The topic is the longest of ``topics`` that ``spec`` starts with and that is followed
    by ``.`` or ``[`` (so a topic whose name contains a dot is found too); the rest is
    ``.field`` and ``[index]`` parts.

    Parameters
    ----------
    spec : str
        ``"/topic.field.sub[index]"``.
    topics : sequence of str
        The topics of the log.

    Returns
    -------
    topic : str
    path : tuple of str and int
        Field names and list indices, in order.

    Raises
    ------
    ValueError
        No topic of the log matches, or the field path is not ``.name`` and ``[int]`` parts.

    Examples
    --------
    >>> parse_spec("/joint_states.position[0]", ["/joint_states", "/cmd"])
    ('/joint_states', ('position', 0))
    >>> parse_spec("/cmd_vel.linear.x", ["/cmd_vel"])
    ('/cmd_vel', ('linear', 'x'))
    """
    spec = spec.strip()
    if not spec:
        raise ValueError("an empty signal spec; name a signal as /topic.field, "
                         "e.g. /joint_states.position[0]")
    matches = [t for t in topics
               if spec == t or (spec.startswith(t) and spec[len(t)] in ".[")]
    if not matches:
        raise ValueError(f"{spec!r}: no topic {guess_topic(spec)!r} in the log")
    topic = max(matches, key=len)
    return topic, parse_path(spec[len(topic):], spec)


def guess_topic(spec: str) -> str:
    """The topic a spec means by the ROS rule (topic names have no dots): the text up to
    the first ``.`` or ``[`` after the last ``/``."""
    head = spec.rfind("/") + 1
    ends = [i for i in (spec.find(".", head), spec.find("[", head)) if i >= 0]
    return spec[:min(ends)] if ends else spec


def parse_path(text: str, spec: str = "") -> tuple[str | int, ...]:
    """``".position[0]"`` -> ``("position", 0)``; ``ValueError`` naming the bad character.

    Examples
    --------
    >>> parse_path(".pose.position.x")
    ('pose', 'position', 'x')
    >>> parse_path("[2].data")
    (2, 'data')
    """
    parts: list[str | int] = []
    pos = 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:
            raise ValueError(f"{spec or text!r}: cannot read the field path {text!r} at "
                             f"{text[pos:]!r}; write fields as .name and list items as [0], "
                             "e.g. /joint_states.position[0] or /cmd_vel.linear.x")
        parts.append(m["name"] if m["name"] is not None else int(m["index"]))
        pos = m.end()
    return tuple(parts)


def format_path(path: Sequence[str | int]) -> str:
    """``("position", 0)`` -> ``".position[0]"`` (the inverse of :func:`parse_path`)."""
    return "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in path)


def default_name(spec: str) -> str:
    """The variable name of a spec given without one: ``"/joint_states.position[0]"`` ->
    ``"joint_states_position_0"``.

    Examples
    --------
    >>> default_name("/cmd_vel.linear.x")
    'cmd_vel_linear_x'
    """
    name = re.sub(r"\W+", "_", spec.strip()).strip("_")
    return name if name and not name[0].isdigit() else f"_{name}"


def _named(role: str, selection) -> list[tuple[str, str]]:
    """``(name, spec)`` pairs of one role: a mapping ``{name: spec}``, or a sequence whose
    items are specs (named by :func:`default_name`) or ``(name, spec)`` pairs, or one spec."""
    if selection is None:
        return []
    if isinstance(selection, str):
        selection = [selection]
    if isinstance(selection, Mapping):
        pairs = list(selection.items())
    else:
        pairs = [(default_name(s), s) if isinstance(s, str)
                 else tuple(s) if isinstance(s, list | tuple) else (s,) for s in selection]
    for pair in pairs:
        if (len(pair) != 2 or not all(isinstance(v, str) for v in pair)
                or not pair[0].strip()):
            raise ValueError(f"{role}: give signals as {{name: '/topic.field'}} or a list of "
                             f"'/topic.field' specs or (name, spec) pairs; got {pair!r}")
    return [(name.strip(), spec) for name, spec in pairs]


def select(topics: Mapping[str, str], states=None, inputs=None, outputs=None) -> list[Signal]:
    """The signals of the three roles, their specs resolved against ``topics``.

    Parameters
    ----------
    topics : mapping of str to str
        Topic -> message type of the log (the type names the topic in errors).
    states, inputs, outputs : mapping, sequence or str, optional
        ``{name: spec}``, or a sequence of specs (named by :func:`default_name`) and
        ``(name, spec)`` pairs.

    Returns
    -------
    list of Signal
        States, then inputs, then outputs, each in the order given.
    """
    signals: list[Signal] = []
    for role, selection in zip(ROLES, (states, inputs, outputs), strict=True):
        for name, spec in _named(role, selection):
            try:
                topic, path = parse_spec(spec, list(topics))
            except ValueError as exc:
                raise ValueError(f"{role} {name!r}: {exc}; the log's topics: "
                                 f"{describe_topics(topics)}") from None
            signals.append(Signal(name, role, spec.strip(), topic, path))
    seen: dict[str, Signal] = {}
    for s in signals:
        if s.name in seen:
            raise ValueError(f"two signals are named {s.name!r} ({seen[s.name].spec!r} and "
                             f"{s.spec!r}); name them, e.g. {{'theta': '/joint_states."
                             "position[0]'}")
        seen[s.name] = s
    if not any(s.role in ("states", "outputs") for s in signals):
        raise ValueError("select at least one state or output signal, e.g. "
                         "states={'theta': '/joint_states.position[0]'}")
    return signals


def describe_topics(topics: Mapping[str, str]) -> str:
    """``"/cmd (std_msgs/msg/Float64), /joint_states (sensor_msgs/msg/JointState)"``."""
    if not topics:
        return "none"
    return ", ".join(f"{t} ({m})" if m else t for t, m in sorted(topics.items()))


# ---------------------------------------------------------------- message fields
def _fields_of(value) -> list[str]:
    """The field names of a decoded message (a JSON object, a ROS message class)."""
    if isinstance(value, Mapping):
        return [str(k) for k in value]
    return list(_class_fields(type(value)))  # type: ignore[arg-type]  # classes hash


@lru_cache(maxsize=512)
def _class_fields(cls) -> tuple[str, ...]:
    if dataclasses.is_dataclass(cls):            # rosbags messages
        names = [f.name for f in dataclasses.fields(cls)]
    else:                                        # mcap_ros2 messages have __slots__
        names = list(getattr(cls, "__slots__", ()))
    return tuple(n for n in names if not n.startswith("_"))


def _is_list(value) -> bool:
    if isinstance(value, list | tuple):
        return True
    return isinstance(value, np.ndarray) and value.ndim == 1


def field_value(message, path: Sequence[str | int], topic: str, mtype: str = ""):
    """The field of ``message`` (of ``topic``, of type ``mtype``) at ``path``; a
    ``ValueError`` names the field and lists the fields there are."""
    kind = f" ({mtype})" if mtype else ""
    value = message
    for i, part in enumerate(path):
        here = topic + format_path(path[:i])
        if isinstance(part, int):
            if not _is_list(value):
                raise ValueError(f"{here}{kind} is {_kind(value)}, not a list: [{part}] cannot "
                                 "index it")
            if part >= len(value):
                raise ValueError(f"{here}[{part}]{kind}: index out of range, {here} has "
                                 f"{len(value)} value(s)")
            value = value[part]
            continue
        fields = _fields_of(value) if not _is_list(value) else []
        if part not in fields:
            raise ValueError(f"no field {part!r} in {here}{kind}; its fields: "
                             f"{', '.join(fields) if fields else 'none'}")
        value = value[part] if isinstance(value, Mapping) else getattr(value, part)
    return value


def _kind(value) -> str:
    if _is_list(value):
        return f"a list of {len(value)} value(s)"
    if isinstance(value, str | bytes):
        return f"text ({value[:20]!r})"
    fields = _fields_of(value)
    if fields:
        return f"a message with fields {', '.join(fields)}"
    return f"a {type(value).__name__}"


def as_number(value, spec: str, mtype: str = "") -> float:
    """``value`` as a float (numbers and booleans), or a ``ValueError`` that says what the
    field ``spec`` is instead and how to reach a number in it."""
    if isinstance(value, bool | int | float | np.number | np.bool_):
        return float(value)
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return float(value)
    hint = ""
    if _is_list(value):
        hint = f"; add an index, e.g. {spec}[0]"
    elif _fields_of(value):
        hint = f"; add a field, e.g. {spec}.{_fields_of(value)[0]}"
    kind = f" ({mtype})" if mtype else ""
    raise ValueError(f"{spec}{kind} is {_kind(value)}, not a number{hint}")


def header_stamp(message, topic: str, mtype: str = "") -> int:
    """``header.stamp`` of a message in ns (``sec``/``nanosec``; ROS 1 JSON: ``secs``/``nsecs``)."""
    try:
        stamp = field_value(message, ("header", "stamp"), topic)
        names = set(_fields_of(stamp))
        sec, nsec = (("sec", "nanosec") if {"sec", "nanosec"} <= names
                     else ("secs", "nsecs"))
        return (int(field_value(stamp, (sec,), topic)) * 1_000_000_000
                + int(field_value(stamp, (nsec,), topic)))
    except (ValueError, TypeError):
        kind = f" ({mtype})" if mtype else ""
        raise ValueError(f"{topic}{kind} has no header.stamp (sec, nanosec): clock='header' "
                         "needs one in every selected topic; clock='log' uses the time each "
                         "message was logged") from None


# ---------------------------------------------------------------- opening logs
@dataclass
class _Log:
    """An open log: its topics (topic -> message type) and a reader of their messages,
    which yields ``(topic, log time in ns, decoded message)`` in any order (each topic's
    series is sorted afterwards)."""

    path: Path
    topics: dict[str, str]
    read: Callable[[Sequence[str]], Iterator[tuple[str, int, object]]]


def _existing(path) -> Path:
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no such log: {path}")
    return path


def _mcap_channels(reader) -> tuple[dict, dict]:
    """``({channel id: Channel}, {schema id: Schema})`` from the summary, or by a scan of
    the file when it has none (a log whose recording was cut off)."""
    summary = reader.get_summary()
    if summary is not None and summary.channels:
        return dict(summary.channels), dict(summary.schemas)
    channels, schemas = {}, {}
    for schema, channel, _ in reader.iter_messages(log_time_order=False):
        channels[channel.id] = channel
        if schema is not None:
            schemas[schema.id] = schema
    return channels, schemas


def _mcap_decoder(channel, schema, where: str) -> Callable[[bytes], object]:
    """The decoder of one channel: JSON, or ROS 2 CDR by mcap-ros2-support's factory."""
    encoding = channel.message_encoding
    if encoding == "json":
        return json.loads
    if encoding == "cdr" and schema is not None and schema.encoding == "ros2msg":
        factory = require("mcap_ros2.decoder", "reading ROS 2 messages of MCAP files needs")
        return factory.DecoderFactory().decoder_for(encoding, schema)
    schema_encoding = schema.encoding if schema is not None else "none"
    raise ValueError(f"{where}: message encoding {encoding!r} (schema encoding "
                     f"{schema_encoding!r}) is not supported; supported: 'cdr' with "
                     "'ros2msg' schemas (ROS 2) and 'json' (a ROS 2 bag with IDL schemas "
                     "reads with Dataset.from_rosbag)")


@contextmanager
def _open_mcap(path) -> Iterator[_Log]:
    reader_module = require("mcap.reader", "reading MCAP files needs")
    exceptions = require("mcap.exceptions", "reading MCAP files needs")
    path = _existing(path)
    if path.is_dir():
        raise ValueError(f"{path} is a directory, not an MCAP file (a ROS 2 bag folder "
                         "reads with Dataset.from_rosbag)")
    with open(path, "rb") as stream:
        try:
            reader = reader_module.make_reader(stream)
            channels, schemas = _mcap_channels(reader)
        except (exceptions.McapError, ValueError, EOFError) as exc:
            raise ValueError(f"{path}: cannot read as an MCAP file: {exc}") from None
        topics: dict[str, str] = {}
        for ch in channels.values():
            schema = schemas.get(ch.schema_id)
            topics.setdefault(ch.topic, schema.name if schema is not None else "")

        def read(selected):
            decoders = {}
            for ch in channels.values():
                if ch.topic in selected:
                    where = f"{ch.topic} ({topics[ch.topic] or ch.message_encoding})"
                    try:
                        decoders[ch.id] = _mcap_decoder(ch, schemas.get(ch.schema_id), where)
                    except exceptions.McapError as exc:
                        raise ValueError(f"{where}: cannot decode its schema: {exc}") from None
            try:
                # in file order: each topic's series is sorted by time afterwards
                for _, channel, message in reader.iter_messages(topics=list(selected),
                                                                log_time_order=False):
                    yield channel.topic, message.log_time, decoders[channel.id](message.data)
            except exceptions.McapError as exc:
                raise ValueError(f"{path}: cannot read its messages: {exc}") from None

        yield _Log(path, topics, read)


def bag_path(path) -> Path:
    """The path ``rosbags`` opens: a ROS 1 ``.bag`` file or a ROS 2 bag folder (given as
    the folder, its ``metadata.yaml`` or one of its storage files)."""
    path = _existing(path)
    if path.is_file() and path.suffix != ".bag" and (path.parent / "metadata.yaml").exists():
        return path.parent
    if path.is_dir() and not (path / "metadata.yaml").exists():
        raise ValueError(f"{path} is a folder without a metadata.yaml: not a ROS 2 bag")
    if path.is_file() and path.suffix != ".bag":
        raise ValueError(f"{path} is neither a ROS 1 .bag file nor a ROS 2 bag folder "
                         "(with a metadata.yaml); an .mcap file reads with Dataset.from_mcap")
    return path


@contextmanager
def _open_bag(path, typestore=None) -> Iterator[_Log]:
    highlevel = require("rosbags.highlevel", "reading ROS bags needs")
    typesys = require("rosbags.typesys", "reading ROS bags needs")
    path = bag_path(path)
    if typestore is None:  # for bags without message definitions (older ROS 2 bags)
        stores = typesys.Stores
        typestore = typesys.get_typestore(stores.ROS1_NOETIC if path.suffix == ".bag"
                                          else stores.ROS2_HUMBLE)
    try:
        reader = highlevel.AnyReader([path], default_typestore=typestore)
        reader.open()
    except highlevel.AnyReaderError as exc:
        raise ValueError(f"{path}: cannot read as a ROS bag: {exc}") from None
    try:
        topics = {name: info.msgtype or "" for name, info in reader.topics.items()}

        def read(selected):
            connections = [c for c in reader.connections if c.topic in selected]
            for connection, stamp, raw in reader.messages(connections=connections):
                yield connection.topic, stamp, reader.deserialize(raw, connection.msgtype)

        yield _Log(path, topics, read)
    finally:
        reader.close()


# ---------------------------------------------------------------- time series
@dataclass
class Series:
    """The messages of one topic: times (ns, sorted) and the selected fields' values."""

    topic: str
    times: np.ndarray           # int64 ns
    values: np.ndarray          # (n_messages, n_fields)


def _collect(log: _Log, signals: Sequence[Signal], clock: str) -> dict[str, Series]:
    """One :class:`Series` per selected topic, its fields in the order of :func:`_paths`
    (the messages may come in any order)."""
    paths = _paths(signals)
    specs = {(s.topic, s.path): s.spec for s in signals}
    times: dict[str, list[int]] = {t: [] for t in paths}
    rows: dict[str, list[list[float]]] = {t: [] for t in paths}
    for topic, stamp, message in log.read(list(paths)):
        mtype = log.topics[topic]
        try:
            if clock == "header":
                stamp = header_stamp(message, topic, mtype)
            rows[topic].append([as_number(field_value(message, p, topic, mtype),
                                          specs[topic, p], mtype) for p in paths[topic]])
        except ValueError as exc:
            n = len(times[topic])
            raise ValueError(f"{exc}{f' (message {n + 1} of {topic})' if n else ''}") from None
        times[topic].append(int(stamp))
    series = {}
    for topic in paths:
        if len(times[topic]) < 2:
            raise ValueError(f"{topic} has {len(times[topic])} message(s) in {log.path.name}; "
                             "a signal needs at least 2 to be resampled")
        series[topic] = _sorted(topic, np.asarray(times[topic], dtype=np.int64),
                                np.asarray(rows[topic], dtype=float))
    return series


def _paths(signals: Sequence[Signal]) -> dict[str, list[tuple[str | int, ...]]]:
    paths: dict[str, list] = {}
    for s in signals:
        if s.path not in paths.setdefault(s.topic, []):
            paths[s.topic].append(s.path)
    return paths


def _sorted(topic: str, times: np.ndarray, values: np.ndarray) -> Series:
    """Messages in time order (a header clock need not be); of messages with the same
    time the last one is kept."""
    order = np.argsort(times, kind="stable")
    times, values = times[order], values[order]
    last = np.r_[times[1:] != times[:-1], True]
    return Series(topic, times[last], values[last])


def median_period(times_s: np.ndarray) -> float:
    """The median time between messages (s)."""
    return float(np.median(np.diff(times_s)))


# ---------------------------------------------------------------- gaps and the grid
def segments(times: Mapping[str, np.ndarray], max_gap: float):
    """The intervals where every topic has messages no more than ``max_gap`` apart.

    Parameters
    ----------
    times : mapping of str to ndarray
        Sorted message times (s) of each topic.
    max_gap : float
        A topic silent for longer than this (s) cuts the span.

    Returns
    -------
    intervals : list of (float, float)
        ``(start, end)`` of each interval, in order, within ``[latest first message,
        earliest last message]``; an interval starts at a message of the topic whose gap
        ends there.
    gap_topics : dict of str to int
        The number of gaps of each topic that cut the span (only topics that have one).

    Examples
    --------
    >>> import numpy as np
    >>> segments({"/a": np.array([0., 1., 2., 6., 7.]), "/b": np.arange(8.)}, 1.5)
    ([(0.0, 2.0), (6.0, 7.0)], {'/a': 1})
    """
    start = max(float(t[0]) for t in times.values())
    end = min(float(t[-1]) for t in times.values())
    if not start < end:
        spans = ", ".join(f"{k} {float(t[0]):.6g}..{float(t[-1]):.6g} s"
                          for k, t in times.items())
        raise ValueError(f"the selected topics have no time in common ({spans})")
    holes, counts = [], {}
    for topic, t in times.items():
        at = np.flatnonzero(np.diff(t) > max_gap)
        cut = [(float(t[i]), float(t[i + 1])) for i in at if t[i + 1] > start and t[i] < end]
        if cut:
            counts[topic] = len(cut)
            holes.extend(cut)
    intervals, cursor = [], start
    for a, b in sorted(holes):
        if a > cursor:
            intervals.append((cursor, a))
        cursor = max(cursor, b)
    if cursor < end:
        intervals.append((cursor, end))
    return intervals, counts


def grid(start: float, end: float, Ts: float) -> np.ndarray:
    """``start, start + Ts, ...`` up to ``end`` (within a part in 10^9 of ``Ts``)."""
    n = int(math.floor((end - start) / Ts + 1e-9)) + 1
    return start + Ts * np.arange(n)


def interpolate(t: np.ndarray, v: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Linear interpolation of the samples ``(t, v)`` at the times ``at`` (within
    ``[t[0], t[-1]]``), column by column.

    Examples
    --------
    >>> import numpy as np
    >>> interpolate(np.array([0., 1.]), np.array([[0.], [2.]]), np.array([0.25])).tolist()
    [[0.5]]
    """
    return np.column_stack([np.interp(at, t, v[:, j]) for j in range(v.shape[1])])


def hold(t: np.ndarray, v: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Zero-order hold: at each time of ``at``, the last sample at or before it (a sample
    up to :data:`HOLD_TOLERANCE` after it counts as at it).

    Examples
    --------
    >>> import numpy as np
    >>> hold(np.array([0., 1.]), np.array([[5.], [7.]]), np.array([0.5, 1.0])).tolist()
    [[5.0], [7.0]]
    """
    idx = np.searchsorted(t, at + HOLD_TOLERANCE, side="right") - 1
    return v[np.clip(idx, 0, len(t) - 1)]


# ---------------------------------------------------------------- what was done
@dataclass(frozen=True)
class LogResampling:
    """How a :class:`~symid.data.Dataset` was read from a robot log: its ``resampling``.

    Attributes
    ----------
    source : str
        The log's file (or folder) name.
    Ts : float
        The sampling period of the grid (s).
    Ts_from : str or None
        The topic whose median period ``Ts`` is (``None`` when ``Ts`` was given).
    clock : {"log", "header"}
    max_gap : float
        A topic silent for longer than this (s) split the log.
    signals : dict of str to str
        Variable -> spec.
    methods : dict of str to str
        Variable -> ``"linear interpolation"`` (states, outputs) or ``"zero-order hold"``
        (inputs: the last message at or before each grid time).
    origin_ns : int
        Clock time (ns) of the first selected message: the zero of ``starts``.
    starts : tuple of float
        Time (s after ``origin_ns``) of the first sample of each sequence.
    gaps : dict of str to int
        Number of gaps longer than ``max_gap`` of each topic that has one.
    dropped : int
        Sequences dropped because they were shorter than two samples.
    """

    source: str
    Ts: float
    Ts_from: str | None
    clock: str
    max_gap: float
    signals: dict
    methods: dict
    origin_ns: int
    starts: tuple
    gaps: dict
    dropped: int

    def describe(self) -> str:
        """One sentence: the grid, the methods, the clock and the gaps."""
        ts = (f"Ts={self.Ts:g} s (the median period of {self.Ts_from})" if self.Ts_from
              else f"Ts={self.Ts:g} s")
        gaps = sum(self.gaps.values())
        text = (f"{self.source}: resampled to {ts}, states and outputs by linear "
                f"interpolation, inputs by zero-order hold, timed by the messages' "
                f"{'header stamps' if self.clock == 'header' else 'log times'}; "
                f"{len(self.starts)} sequence(s)")
        if gaps:
            text += (f" split at {gaps} gap(s) longer than {self.max_gap:g} s (in "
                     f"{', '.join(self.gaps)})")
        if self.dropped:
            text += f", {self.dropped} shorter than {MIN_SAMPLES} samples dropped"
        return text


# ---------------------------------------------------------------- the dataset
def _check_options(Ts, clock, max_gap) -> None:
    if clock not in CLOCKS:
        raise ValueError(f"unknown clock {clock!r}; known: {list(CLOCKS)}")
    for name, value in (("Ts", Ts), ("max_gap", max_gap)):
        if value is not None and not (isinstance(value, int | float) and math.isfinite(value)
                                      and value > 0):
            raise ValueError(f"{name} must be a positive number of seconds, got {value!r}")


def _period(series: Mapping[str, np.ndarray], Ts: float | None) -> tuple[float, str | None]:
    """``Ts`` given, or the median period of the slowest topic and that topic."""
    if Ts is not None:
        return float(Ts), None
    periods = {topic: median_period(t) for topic, t in series.items()}
    slowest = max(periods, key=periods.__getitem__)
    if not periods[slowest] > 0:
        raise ValueError(f"cannot infer Ts: the messages of {slowest} share one time; give Ts")
    return round(periods[slowest], 9), slowest   # to the ns, as the clocks count


def _resample(signals, series, seconds, intervals, Ts, angles):
    """``[(start, frame)]``: every signal on the grid of each interval that has at least
    :data:`MIN_SAMPLES` grid times, the frame's sequence id counting those."""
    paths = _paths(signals)
    frames: list[tuple[float, pd.DataFrame]] = []
    for a, b in intervals:
        at = grid(a, b, Ts)
        if len(at) < MIN_SAMPLES:
            continue
        columns = {}
        for s in signals:
            v = series[s.topic].values[:, [paths[s.topic].index(s.path)]]
            if s.role == "inputs":
                columns[s.name] = hold(seconds[s.topic], v, at)[:, 0]
            else:
                if s.name in angles:   # across the wrap, interpolate the unwrapped angle
                    v = _unwrapped(v)
                columns[s.name] = interpolate(seconds[s.topic], v, at)[:, 0]
        frame = pd.DataFrame(columns)
        frame[_SEQUENCE] = len(frames)
        frames.append((a, frame))
    return frames


def _unwrapped(v: np.ndarray) -> np.ndarray:
    """An angle column unwrapped over its finite values (a NaN stays where it is instead
    of spreading to every later value)."""
    v = v.copy()
    finite = np.isfinite(v[:, 0])
    v[finite, 0] = np.unwrap(v[finite, 0])
    return v


def _warn_gaps(source: str, counts: dict, max_gap: float, n_kept: int, dropped: int):
    if not counts and not dropped:
        return
    gaps = sum(counts.values())
    text = (f"{source}: {gaps} gap(s) longer than max_gap={max_gap:g} s (in "
            f"{', '.join(f'{t}: {n}' for t, n in counts.items())}) split the log into "
            f"{n_kept + dropped} sequence(s)")
    if dropped:
        text += (f"; {dropped} of them, shorter than {MIN_SAMPLES} samples, were dropped "
                 f"({n_kept} kept)")
    warnings.warn(text, UserWarning, stacklevel=5)   # the caller of Dataset.from_mcap


def dataset_from_log(log: _Log, dataset, *, states=None, inputs=None, outputs=None,
                     Ts: float | None = None, clock: str = "log",
                     max_gap: float | None = None, angles: Sequence[str] = (),
                     drop_nan: bool = False):
    """The ``dataset`` (the :class:`~symid.data.Dataset` class, which calls this module) of
    an open log (see :meth:`Dataset.from_mcap`)."""
    _check_options(Ts, clock, max_gap)
    signals = select(log.topics, states, inputs, outputs)
    series = _collect(log, signals, clock)
    origin = min(int(s.times[0]) for s in series.values())
    seconds = {t: (s.times - origin) / 1e9 for t, s in series.items()}
    Ts, Ts_from = _period(seconds, Ts)
    if max_gap is None:
        max_gap = GAP_PERIODS * max(Ts, max(median_period(t) for t in seconds.values()))
    intervals, gaps = segments(seconds, max_gap)
    kept = _resample(signals, series, seconds, intervals, Ts, set(angles))
    dropped = len(intervals) - len(kept)
    if not kept:
        raise ValueError(f"{log.path.name}: no stretch of the log where every selected topic "
                         f"has messages at most max_gap={max_gap:g} s apart lasts {MIN_SAMPLES} "
                         f"samples of Ts={Ts:g} s ({len(intervals)} too short); give a larger "
                         "max_gap or a smaller Ts")
    _warn_gaps(log.path.name, gaps, max_gap, len(kept), dropped)
    frame = pd.concat([f for _, f in kept], ignore_index=True)
    roles = {r: [s.name for s in signals if s.role == r] for r in ROLES}
    data = dataset(frame, **roles, Ts=Ts, angles=angles, sequence=_SEQUENCE, drop_nan=drop_nan)
    data.resampling = LogResampling(
        source=log.path.name, Ts=Ts, Ts_from=Ts_from, clock=clock, max_gap=float(max_gap),
        signals={s.name: s.spec for s in signals},
        methods={s.name: s.method for s in signals}, origin_ns=origin,
        starts=tuple(a for a, _ in kept), gaps=gaps, dropped=dropped)
    return data


def read_mcap(path, dataset, **options):
    """A ``dataset`` of an MCAP file (options of :meth:`Dataset.from_mcap`)."""
    with _open_mcap(path) as log:
        return dataset_from_log(log, dataset, **options)


def read_rosbag(path, dataset, typestore=None, **options):
    """A ``dataset`` of a ROS bag (see :meth:`Dataset.from_rosbag`)."""
    with _open_bag(path, typestore) as log:
        return dataset_from_log(log, dataset, **options)

