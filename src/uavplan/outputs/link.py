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

import json
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path as FilePath
from typing import Any, Literal

from uavplan.errors import ScenarioError
from uavplan.model.files import read_text
from uavplan.outputs.mission import MAV_AUTOPILOT, MissionItem, home_item

__all__ = ["LinkError", "download_mission", "read_mission_file", "upload_mission"]

Autopilot = Literal["px4", "ardupilot"]
#: Frames with latitude/longitude, and their ``*_INT`` counterparts in MISSION_ITEM_INT.
_INT_FRAME = {0: 5, 3: 6, 10: 11}
_FLOAT_FRAME = {v: k for k, v in _INT_FRAME.items()}
MAV_MISSION_ACCEPTED = 0
MAV_MISSION_TYPE_MISSION = 0
GCS_SYSTEM_ID = 255
GCS_COMPONENT_ID = 190


class LinkError(RuntimeError):
    """The link or the vehicle failed the protocol; the text is one line."""


def read_mission_file(file: FilePath, autopilot: Autopilot | None = None
                      ) -> tuple[list[MissionItem], Autopilot]:
    """The items to upload from a ``.plan`` or ``QGC WPL 110`` file, in upload order (with
    home as item 0 for ArduPilot). ``autopilot`` defaults to the ``.plan``'s firmware, or to
    ArduPilot for WPL (that format's home line is ArduPilot's item 0)."""
    text = read_text(file, "mission file")
    if text.startswith("QGC WPL"):
        items = _wpl_items(text, str(file))
        chosen = autopilot or "ardupilot"
        return (items if chosen == "ardupilot" else items[1:]), chosen
    try:
        mission = json.loads(text)["mission"]
        home = mission["plannedHomePosition"]
        items = [_plan_item(entry) for entry in mission["items"]]
        firmware = {v: k for k, v in MAV_AUTOPILOT.items()}.get(mission.get("firmwareType"))
    except (ValueError, KeyError, TypeError, IndexError):
        raise ScenarioError(str(file), "mission", "not a QGroundControl .plan or QGC WPL 110 "
                            "mission") from None
    chosen = autopilot or firmware or "px4"
    if chosen == "ardupilot":
        items.insert(0, home_item(float(home[0]), float(home[1]), float(home[2])))
    return items, chosen


def _plan_item(entry: dict[str, Any]) -> MissionItem:
    params = [float("nan") if v is None else float(v) for v in entry["params"]]
    if entry.get("type") != "SimpleItem" or len(params) != 7:
        raise ValueError("only SimpleItem entries with 7 params are supported")
    return MissionItem(int(entry["command"]), int(entry["frame"]), tuple(params[:4]),
                       params[4], params[5], params[6])


def _wpl_items(text: str, source: str) -> list[MissionItem]:
    items = []
    for number, line in enumerate(text.splitlines()[1:], start=2):
        if not line.strip():
            continue
        fields = line.split()
        try:
            values = [float(v) for v in fields[4:11]]
            items.append(MissionItem(int(fields[3]), int(fields[2]), tuple(values[:4]),
                                     values[4], values[5], values[6]))
        except (ValueError, IndexError):
            raise ScenarioError(source, f"line {number}", "expected 12 tab-separated fields of "
                                "QGC WPL 110") from None
    if not items:
        raise ScenarioError(source, "mission", "has no items")
    return items


def _connect(address: str, heartbeat_timeout: float) -> Any:
    """Open ``address`` (pymavlink syntax, e.g. ``udpout:127.0.0.1:14550``) and wait for the
    vehicle's heartbeat, sending ours meanwhile so that a listening endpoint learns of us."""
    from pymavlink import mavutil

    try:
        link = mavutil.mavlink_connection(address, source_system=GCS_SYSTEM_ID,
                                          source_component=GCS_COMPONENT_ID, autoreconnect=False)
    except (OSError, ValueError) as exc:
        raise LinkError(f"{address}: cannot open the link: {exc}") from None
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
              retries: int, what: str, accept: Callable[[Any], bool] = lambda _: True) -> Any:
    """Send, then wait for an accepted message of a ``wanted`` type (others are passed over);
    after ``timeout`` seconds of silence send again, ``retries`` times."""
    for _ in range(retries + 1):
        send()
        deadline = time.monotonic() + timeout
        while (left := deadline - time.monotonic()) > 0:
            reply = link.recv_match(type=wanted, blocking=True, timeout=left)
            if reply is not None and accept(reply):
                return reply
    raise LinkError(f"{link.address}: no answer to {what} after {retries + 1} tries")


def _item_int(link: Any, seq: int, item: MissionItem) -> None:
    geographic = item.frame in _INT_FRAME
    link.mav.mission_item_int_send(
        link.target_system, link.target_component, seq, _INT_FRAME.get(item.frame, item.frame),
        item.command, int(seq == 0), 1, *item.params,
        round(item.lat * 1e7) if geographic else 0, round(item.lon * 1e7) if geographic else 0,
        item.alt, MAV_MISSION_TYPE_MISSION)


def upload_mission(items: list[MissionItem], address: str, *, timeout: float = 1.5,
                   retries: int = 5, heartbeat_timeout: float = 10.0) -> int:
    """Upload ``items`` (in upload order) to the vehicle at ``address``; the item count."""
    link = _connect(address, heartbeat_timeout)
    try:
        send = partial(link.mav.mission_count_send, link.target_system, link.target_component,
                       len(items), MAV_MISSION_TYPE_MISSION)
        what = "MISSION_COUNT"
        while True:
            reply = _exchange(link, send, ["MISSION_REQUEST_INT", "MISSION_REQUEST",
                                           "MISSION_ACK"], timeout, retries, what)
            if reply.get_type() == "MISSION_ACK":
                if reply.type != MAV_MISSION_ACCEPTED:
                    raise LinkError(f"{address}: the vehicle refused the mission "
                                    f"(MAV_MISSION_RESULT {reply.type})")
                return len(items)
            seq = int(reply.seq)
            if not 0 <= seq < len(items):
                raise LinkError(f"{address}: the vehicle asked for item {seq} of {len(items)}")
            send, what = partial(_item_int, link, seq, items[seq]), f"MISSION_ITEM_INT {seq}"
    finally:
        link.close()


def download_mission(address: str, *, timeout: float = 1.5, retries: int = 5,
                     heartbeat_timeout: float = 10.0) -> list[MissionItem]:
    """The mission stored on the vehicle at ``address``, item 0 first."""
    link = _connect(address, heartbeat_timeout)
    target = (link.target_system, link.target_component)
    try:
        count = _exchange(link, partial(link.mav.mission_request_list_send, *target,
                                        MAV_MISSION_TYPE_MISSION),
                          ["MISSION_COUNT"], timeout, retries, "MISSION_REQUEST_LIST").count
        items = []
        for seq in range(count):
            reply = _exchange(link, partial(link.mav.mission_request_int_send, *target, seq,
                                            MAV_MISSION_TYPE_MISSION),
                              ["MISSION_ITEM_INT"], timeout, retries,
                              f"MISSION_REQUEST_INT {seq}", lambda m, s=seq: m.seq == s)
            items.append(_from_item_int(reply))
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
