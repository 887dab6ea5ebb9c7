"""Mission upload and download over MAVLink (pymavlink), speaking the mission protocol:

upload: ``MISSION_COUNT`` → the vehicle asks ``MISSION_REQUEST_INT(seq)`` for each item →
``MISSION_ITEM_INT(seq)`` → the vehicle ends with ``MISSION_ACK``; download:
``MISSION_REQUEST_LIST`` → ``MISSION_COUNT`` → ``MISSION_REQUEST_INT(seq)`` /
``MISSION_ITEM_INT(seq)`` for each item → ``MISSION_ACK``. A message that gets no answer within
``timeout`` seconds is sent again, up to ``retries`` times in a row, as the protocol prescribes.

Missions are read from the files ``uavplan export`` writes (QGroundControl ``.plan``,
``QGC WPL 110``). ArduPilot numbers home as item 0 of the uploaded list; PX4 does not.
"""

from __future__ import annotations

import math
import os
import re
import stat
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path as FilePath
from typing import Any, Literal

from uavplan.errors import ParameterError, ScenarioError, import_extra
from uavplan.model.files import parse_json, read_text
from uavplan.outputs.mission import MAV_AUTOPILOT, MissionItem, home_item

__all__ = ["LinkError", "check_address", "check_item", "download_mission", "read_mission_file",
           "upload_mission"]

Autopilot = Literal["px4", "ardupilot"]
#: Frames with latitude/longitude, and their ``*_INT`` counterparts in MISSION_ITEM_INT.
_INT_FRAME = {0: 5, 3: 6, 10: 11}
_FLOAT_FRAME = {v: k for k, v in _INT_FRAME.items()}
MAV_MISSION_ACCEPTED = 0
MAV_MISSION_TYPE_MISSION = 0
#: MAVLink over a network: the protocol, a host name or IPv4 address, a port.
_NETWORK = re.compile(r"(?:udp|udpin|udpout|tcp|tcpin):(?P<host>[A-Za-z0-9](?:[A-Za-z0-9.-]*"
                      r"[A-Za-z0-9])?):(?P<port>[0-9]{1,5})")
#: A serial port (Linux and macOS names, Windows COM ports) and an optional baud rate.
_SERIAL = re.compile(r"(?P<device>/dev/(?:tty[A-Za-z0-9_.-]+|cu\.[A-Za-z0-9_.-]+|"
                     r"serial/[A-Za-z0-9_./:-]+)|COM[0-9]{1,3})(?:,(?P<baud>[0-9]{1,7}))?")
#: Largest MAVLink command number (a uint16) and MAV_FRAME value (common.xml).
MAX_COMMAND = 65_535
MAX_FRAME = 21
BAUD_RATES = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 921600, 1500000)
DEFAULT_BAUD = 57600
GCS_SYSTEM_ID = 255
GCS_COMPONENT_ID = 190


class LinkError(RuntimeError):
    """The link or the vehicle failed the protocol; the text is one line."""


def check_address(address: str) -> tuple[str, int]:
    """The pymavlink device and baud rate of a ``--connect`` address, refusing every other form.

    Accepted: ``udp``/``udpin``/``udpout``/``tcp``/``tcpin`` ``:HOST:PORT`` (PORT 1–65535), or a
    serial device ``/dev/tty*``, ``/dev/cu.*``, ``/dev/serial/...`` or ``COMn`` with an
    optional ``,BAUD`` (one of :data:`BAUD_RATES`; default 57600, the telemetry radios' rate).
    Anything else pymavlink would open as a log file or, for a file under ``/bin/``, run as a
    program, so it is refused with one ParameterError before pymavlink sees it.
    """
    network = _NETWORK.fullmatch(address)
    if network is not None:
        if not 1 <= int(network["port"]) <= 65_535:
            raise ParameterError("--connect", "", "the port must be in 1–65535", address)
        return address, DEFAULT_BAUD
    serial = _SERIAL.fullmatch(address)
    if serial is None:
        raise ParameterError("--connect", "", "expected udp:, udpin:, udpout:, tcp: or tcpin:"
                             "HOST:PORT, or a serial device such as /dev/ttyACM0[,57600]",
                             address)
    baud = int(serial["baud"] or DEFAULT_BAUD)
    if baud not in BAUD_RATES:
        raise ParameterError("--connect", "", "unknown baud rate: use one of "
                             + ", ".join(map(str, BAUD_RATES)), address)
    device = serial["device"]
    if device.upper().startswith("COM"):
        return device, baud
    real = os.path.realpath(device)
    try:
        mode = os.stat(real).st_mode
    except OSError:
        raise ParameterError("--connect", "", "no such serial device", address) from None
    if not stat.S_ISCHR(mode):
        raise ParameterError("--connect", "", "is not a serial device", address)
    return real, baud


def _require(module: str, package: str) -> None:
    """``module`` imported, or one line naming ``package`` and the extra that installs it
    (:func:`~uavplan.errors.import_extra`), whether it is missing or fails to import."""
    import_extra(module, "mavlink", "--connect", package)


def read_mission_file(file: FilePath, autopilot: Autopilot | None = None
                      ) -> tuple[list[MissionItem], Autopilot]:
    """The items to upload from a ``.plan`` or ``QGC WPL 110`` file, in upload order (with
    home as item 0 for ArduPilot), each checked by :func:`check_item`. ``autopilot`` defaults
    to the ``.plan``'s firmware, or to ArduPilot for WPL (that format's home line is
    ArduPilot's item 0)."""
    source = str(file)
    text = read_text(file, "mission file")
    if text.startswith("QGC WPL"):
        items = _wpl_items(text, source)
        chosen = autopilot or "ardupilot"
        return (items if chosen == "ardupilot" else items[1:]), chosen
    document = parse_json(text, source)
    try:
        mission = document["mission"]
        home, entries = mission["plannedHomePosition"], mission["items"]
        firmware = {v: k for k, v in MAV_AUTOPILOT.items()}.get(mission.get("firmwareType"))
    except (KeyError, TypeError):
        raise ScenarioError(source, "mission", "not a QGroundControl .plan or QGC WPL 110 "
                            "mission") from None
    if not isinstance(entries, list) or not entries:
        raise ScenarioError(source, "mission.items", "must be a list of mission items")
    items = [_plan_item(entry, source, f"mission.items[{i}]") for i, entry in enumerate(entries)]
    chosen = autopilot or firmware or "px4"
    if chosen == "ardupilot":
        items.insert(0, _home(home, source))
    return items, chosen


def _number(value: Any, source: str, field: str, nan: bool = False) -> float:
    """``value`` as a float: a JSON number (not a boolean), finite (or NaN, with ``nan``)."""
    if (not isinstance(value, int | float) or isinstance(value, bool)
            or not (math.isfinite(value) or (nan and math.isnan(value)))):
        raise ScenarioError(source, field, "must be a finite number", value)
    return float(value)


def _home(home: Any, source: str) -> MissionItem:
    """The ``.plan``'s ``plannedHomePosition`` [lat, lon, alt] as ArduPilot's item 0."""
    field = "mission.plannedHomePosition"
    if not isinstance(home, list) or len(home) != 3:
        raise ScenarioError(source, field, "must be [lat, lon, alt]", home)
    lat, lon, alt = (_number(v, source, field) for v in home)
    return check_item(home_item(lat, lon, alt), source, field)


def _plan_item(entry: Any, source: str, field: str) -> MissionItem:
    """One ``SimpleItem`` of a ``.plan`` (its ``null`` params read as NaN, "unset")."""
    if not isinstance(entry, dict) or entry.get("type") != "SimpleItem":
        raise ScenarioError(source, field, "only SimpleItem entries are supported")
    params = entry.get("params")
    if not isinstance(params, list) or len(params) != 7:
        raise ScenarioError(source, f"{field}.params", "must be a list of 7 numbers", params)
    values = [math.nan if v is None else _number(v, source, f"{field}.params[{i}]", nan=True)
              for i, v in enumerate(params)]
    command, frame = entry.get("command"), entry.get("frame")
    for name, value in (("command", command), ("frame", frame)):
        if not isinstance(value, int) or isinstance(value, bool):
            raise ScenarioError(source, f"{field}.{name}", "must be an integer", value)
    return check_item(MissionItem(command, frame, tuple(values[:4]), *values[4:]), source,
                      field)


def check_item(item: MissionItem, source: str, field: str) -> MissionItem:
    """``item`` when a vehicle can take it, else one ScenarioError naming ``field``: a MAVLink
    command (0–65535) and frame (0–21), params 1–3 finite and param 4 finite or NaN (MAVLink's
    "unset", e.g. the vehicle's own yaw), and in a geographic frame a latitude in [-90, 90], a
    longitude in [-180, 180] and a finite altitude. Files to upload and missions downloaded
    from a vehicle are held to the same rules."""
    if not 0 <= item.command <= MAX_COMMAND:
        raise ScenarioError(source, f"{field}.command", "must be a MAVLink command "
                            f"(0–{MAX_COMMAND})", item.command)
    if not 0 <= item.frame <= MAX_FRAME:
        raise ScenarioError(source, f"{field}.frame", f"must be a MAV_FRAME (0–{MAX_FRAME})",
                            item.frame)
    for number, value in enumerate(item.params, 1):
        if not (math.isfinite(value) or (number == 4 and math.isnan(value))):
            raise ScenarioError(source, f"{field}.param{number}", "must be a finite number"
                                + (" or NaN" if number == 4 else ""), value)
    for name, value in (("lat", item.lat), ("lon", item.lon), ("alt", item.alt)):
        if not math.isfinite(value):
            raise ScenarioError(source, f"{field}.{name}", "must be a finite number", value)
    if item.frame in _INT_FRAME and not (-90 <= item.lat <= 90 and -180 <= item.lon <= 180):
        raise ScenarioError(source, field, "lat must be in [-90, 90] and lon in [-180, 180]",
                            [item.lat, item.lon])
    return item


def _wpl_items(text: str, source: str) -> list[MissionItem]:
    items = []
    for number, line in enumerate(text.splitlines()[1:], start=2):
        if not line.strip():
            continue
        fields = line.split()
        try:
            values = [float(v) for v in fields[4:11]]
            item = MissionItem(int(fields[3]), int(fields[2]), tuple(values[:4]), values[4],
                               values[5], values[6])
        except (ValueError, IndexError):
            raise ScenarioError(source, f"line {number}", "expected 12 tab-separated fields of "
                                "QGC WPL 110") from None
        items.append(check_item(item, source, f"line {number}"))
    if not items:
        raise ScenarioError(source, "mission", "has no items")
    return items


def _connect(address: str, heartbeat_timeout: float) -> Any:
    """Open ``address`` (one of the forms :func:`check_address` accepts, e.g.
    ``udpout:127.0.0.1:14550``) and wait for the vehicle's heartbeat, sending ours meanwhile
    so that a listening endpoint learns of us."""
    device, baud = check_address(address)
    _require("pymavlink.mavutil", "pymavlink")
    if _NETWORK.fullmatch(address) is None:
        _require("serial", "pyserial (for a serial port)")
    from pymavlink import mavutil

    try:
        link = mavutil.mavlink_connection(device, baud=baud, source_system=GCS_SYSTEM_ID,
                                          source_component=GCS_COMPONENT_ID, autoreconnect=False)
    except (OSError, ValueError) as exc:
        raise LinkError(f"{address}: cannot open the link: {exc}") from None
    except Exception as exc:  # pyserial's SerialException is not an OSError
        raise LinkError(f"{address}: cannot open the link: {type(exc).__name__}: "
                        f"{' '.join(str(exc).split())[:160]}") from None
    deadline = time.monotonic() + heartbeat_timeout
    while time.monotonic() < deadline:
        link.mav.heartbeat_send(6, 8, 0, 0, 0)  # MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID
        beat = link.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        if beat is not None and beat.get_srcSystem() != GCS_SYSTEM_ID:
            link.target_system = beat.get_srcSystem()
            link.target_component = beat.get_srcComponent()
            return link
    link.close()
    raise LinkError(f"{address}: no vehicle heartbeat within {heartbeat_timeout:g} s")


def _exchange(link: Any, send: Callable[[], None], wanted: list[str], timeout: float,
              retries: int, what: str, deadline: float,
              accept: Callable[[Any], bool] = lambda _: True) -> Any:
    """Send, then wait for an accepted message of a ``wanted`` type (others are passed over);
    after ``timeout`` seconds of silence send again, ``retries`` times; never past
    ``deadline`` (a ``time.monotonic()`` instant), the whole transfer's."""
    for _ in range(retries + 1):
        send()
        until = min(time.monotonic() + timeout, deadline)
        while (left := until - time.monotonic()) > 0:
            reply = link.recv_match(type=wanted, blocking=True, timeout=left)
            if reply is not None and accept(reply):
                return reply
        _check_deadline(link, deadline)
    raise LinkError(f"{link.address}: no answer to {what} after {retries + 1} tries")


def transfer_deadline(count: int, timeout: float, retries: int) -> float:
    """Seconds a transfer of ``count`` items may take in all: every message of the protocol
    (the count, each item, the acknowledgement) sent ``retries`` + 1 times, each waiting
    ``timeout`` seconds. A vehicle that asks for the same item again and again is given up on
    when it is spent."""
    return (count + 2) * (retries + 1) * timeout


def _check_deadline(link: Any, deadline: float) -> None:
    if time.monotonic() >= deadline:
        raise LinkError(f"{link.address}: the transfer did not finish in time (a vehicle "
                        "that asks for the same items again and again is given up on)")


def _item_int(link: Any, seq: int, item: MissionItem) -> None:
    geographic = item.frame in _INT_FRAME
    link.mav.mission_item_int_send(
        link.target_system, link.target_component, seq, _INT_FRAME.get(item.frame, item.frame),
        item.command, int(seq == 0), 1, *item.params,
        round(item.lat * 1e7) if geographic else 0, round(item.lon * 1e7) if geographic else 0,
        item.alt, MAV_MISSION_TYPE_MISSION)


def upload_mission(items: list[MissionItem], address: str, *, timeout: float = 1.5,
                   retries: int = 5, heartbeat_timeout: float = 10.0) -> int:
    """Upload ``items`` (in upload order) to the vehicle at ``address``; the item count. The
    transfer after the heartbeat ends within :func:`transfer_deadline` seconds."""
    link = _connect(address, heartbeat_timeout)
    deadline = time.monotonic() + transfer_deadline(len(items), timeout, retries)
    try:
        send = partial(link.mav.mission_count_send, link.target_system, link.target_component,
                       len(items), MAV_MISSION_TYPE_MISSION)
        what = "MISSION_COUNT"
        while True:
            reply = _exchange(link, send, ["MISSION_REQUEST_INT", "MISSION_REQUEST",
                                           "MISSION_ACK"], timeout, retries, what, deadline)
            if reply.get_type() == "MISSION_ACK":
                if reply.type != MAV_MISSION_ACCEPTED:
                    raise LinkError(f"{address}: the vehicle refused the mission "
                                    f"(MAV_MISSION_RESULT {reply.type})")
                return len(items)
            _check_deadline(link, deadline)
            seq = int(reply.seq)
            if not 0 <= seq < len(items):
                raise LinkError(f"{address}: the vehicle asked for item {seq} of {len(items)}")
            send, what = partial(_item_int, link, seq, items[seq]), f"MISSION_ITEM_INT {seq}"
    finally:
        link.close()


def download_mission(address: str, *, timeout: float = 1.5, retries: int = 5,
                     heartbeat_timeout: float = 10.0) -> list[MissionItem]:
    """The mission stored on the vehicle at ``address``, item 0 first, each item held to the
    rules of an upload (:func:`check_item`); the transfer ends within
    :func:`transfer_deadline` seconds of the count."""
    link = _connect(address, heartbeat_timeout)
    target = (link.target_system, link.target_component)
    try:
        deadline = time.monotonic() + transfer_deadline(0, timeout, retries)
        count = _exchange(link, partial(link.mav.mission_request_list_send, *target,
                                        MAV_MISSION_TYPE_MISSION),
                          ["MISSION_COUNT"], timeout, retries, "MISSION_REQUEST_LIST",
                          deadline).count
        deadline = time.monotonic() + transfer_deadline(count, timeout, retries)
        items = []
        for seq in range(count):
            reply = _exchange(link, partial(link.mav.mission_request_int_send, *target, seq,
                                            MAV_MISSION_TYPE_MISSION),
                              ["MISSION_ITEM_INT"], timeout, retries,
                              f"MISSION_REQUEST_INT {seq}", deadline,
                              lambda m, s=seq: m.seq == s)
            items.append(check_item(_from_item_int(reply), address, f"downloaded item {seq}"))
        link.mav.mission_ack_send(*target, MAV_MISSION_ACCEPTED, MAV_MISSION_TYPE_MISSION)
        return items
    finally:
        link.close()


def _from_item_int(message: Any) -> MissionItem:
    frame = _FLOAT_FRAME.get(message.frame, message.frame)
    scale = 1e-7 if frame in _INT_FRAME else 0.0
    return MissionItem(int(message.command), frame,
                       (message.param1, message.param2, message.param3, message.param4),
                       message.x * scale, message.y * scale, float(message.z))
