"""A vehicle's side of the MAVLink mission protocol over a real UDP socket, for the link tests.

It answers heartbeats, takes uploads (``MISSION_COUNT`` → ``MISSION_REQUEST_INT`` per item →
``MISSION_ACK``) and serves downloads (``MISSION_REQUEST_LIST`` → ``MISSION_COUNT``, items on
request). ``drop`` names messages to ignore once, as a lossy link would lose them.
"""

from __future__ import annotations

import socket
import threading
from typing import Any

from pymavlink import mavutil

MAV_MISSION_ACCEPTED = 0


def free_udp_port() -> int:
    """A UDP port on the loopback interface that nothing is bound to right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


class VehicleEndpoint(threading.Thread):
    """A vehicle listening on ``udpin:127.0.0.1:PORT`` that stores one mission."""

    def __init__(self, port: int, stored: list[Any] | None = None,
                 drop: set[str] | None = None, request_timeout: float = 0.5) -> None:
        super().__init__(daemon=True)
        self.link = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=1,
                                               source_component=1)
        self.stored: list[Any] = list(stored or [])
        self.drop = set(drop or ())
        self.dropped: list[str] = []
        self.request_timeout = request_timeout
        self.incoming: list[Any] = []
        self.expected = 0
        self._halt = threading.Event()

    def stop(self) -> None:
        self._halt.set()
        self.join(timeout=5)
        self.link.close()

    def _lose(self, name: str) -> bool:
        if name in self.drop:
            self.drop.discard(name)
            self.dropped.append(name)
            return True
        return False

    def _request(self, seq: int) -> None:
        self.link.mav.mission_request_int_send(255, 190, seq, 0)

    def run(self) -> None:
        while not self._halt.is_set():
            message = self.link.recv_match(blocking=True, timeout=self.request_timeout)
            if message is None:
                if self.expected < len(self.incoming):  # the vehicle asks again
                    self._request(self.expected)
                continue
            self._handle(message)

    def _handle(self, message: Any) -> None:
        kind = message.get_type()
        if kind == "HEARTBEAT":
            self.link.mav.heartbeat_send(2, 3, 0, 0, 0)
        elif kind == "MISSION_COUNT" and not self._lose("MISSION_COUNT"):
            self.incoming, self.expected = [None] * message.count, 0
            self._request(0)
        elif kind == "MISSION_ITEM_INT" and not self._lose(f"MISSION_ITEM_INT {message.seq}"):
            if message.seq == self.expected:
                self.incoming[message.seq] = message
                self.expected += 1
            if self.expected < len(self.incoming):
                self._request(self.expected)
            else:
                self.stored, self.incoming = list(self.incoming), []
                self.expected = 0
                self.link.mav.mission_ack_send(255, 190, MAV_MISSION_ACCEPTED, 0)
        elif kind == "MISSION_REQUEST_LIST":
            self.link.mav.mission_count_send(255, 190, len(self.stored), 0)
        elif (kind == "MISSION_REQUEST_INT"
              and not self._lose(f"MISSION_REQUEST_INT {message.seq}")):
            item = self.stored[message.seq]
            self.link.mav.mission_item_int_send(
                255, 190, message.seq, item.frame, item.command, item.current,
                item.autocontinue, item.param1, item.param2, item.param3, item.param4, item.x,
                item.y, item.z, 0)
