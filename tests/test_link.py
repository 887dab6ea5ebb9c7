"""The MAVLink link's inputs: only the documented addresses, missions checked both ways, and one
deadline for a whole transfer."""

from __future__ import annotations

import json
import math
import sys
import time
from types import SimpleNamespace
from typing import Any

import pytest

from uavplan import ParameterError, ScenarioError
from uavplan.cli.main import main
from uavplan.errors import MissingExtraError
from uavplan.outputs import link
from uavplan.outputs.link import (
    LinkError,
    check_address,
    download_mission,
    read_mission_file,
    upload_mission,
)
from uavplan.outputs.mission import MissionItem
from vehicle_endpoint import VehicleEndpoint, free_udp_port


@pytest.mark.parametrize("address", [
    "udpout:127.0.0.1:14550", "udpin:0.0.0.0:14550", "udp:localhost:1", "tcp:sitl.local:5760",
    "tcpin:127.0.0.1:65535", "COM3", "COM3,115200",
])
def test_the_documented_addresses_are_accepted(address) -> None:
    device, baud = check_address(address)
    assert device == address.split(",")[0] and baud in link.BAUD_RATES


@pytest.mark.parametrize(("address", "problem"), [
    ("udpout:127.0.0.1:99999", "the port must be in 1–65535"),
    ("udpout:127.0.0.1:0", "the port must be in 1–65535"),
    ("", "expected udp:"),
    ("/usr/bin/id", "expected udp:"),
    ("/some/bin/evil", "expected udp:"),
    ("payload.elf", "expected udp:"),
    ("/dev/zero", "expected udp:"),
    ("/dev/urandom", "expected udp:"),
    ("flight.tlog", "expected udp:"),
    ("csv:rows.csv", "expected udp:"),
    ("udpout:127.0.0.1:14550\n", "expected udp:"),
    ("/dev/ttyNOPE0", "no such serial device"),
    ("/dev/ttyNOPE0,57601", "unknown baud rate"),
])
def test_every_other_address_is_one_parameter_error(address, problem) -> None:
    with pytest.raises(ParameterError, match=problem) as info:
        check_address(address)
    assert "\n" not in str(info.value)


def test_a_program_given_as_the_address_is_never_run(tmp_path, capsys) -> None:
    program = tmp_path / "bin" / "evil"
    program.parent.mkdir()
    marker = tmp_path / "ran"
    program.write_text(f"#!/bin/sh\ntouch {marker}\n")
    program.chmod(0o755)
    mission = tmp_path / "m.waypoints"
    mission.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.0\t8.0\t500\t1\n")
    for argv in (["upload", str(mission), "--connect", str(program)],
                 ["download", "--connect", str(program), "-o", str(tmp_path / "o.wpl")]):
        with pytest.raises(SystemExit) as info:
            main(argv)
        assert info.value.code == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "--connect" in err, err
    assert not marker.exists() and not (tmp_path / "o.wpl").exists()


def test_a_serial_port_without_pyserial_names_it(monkeypatch) -> None:
    monkeypatch.setattr(link, "check_address", lambda address: ("/dev/ttyS0", 57600))
    monkeypatch.setitem(sys.modules, "serial", None)  # every import of it fails
    missing = r"needs pyserial \(for a serial port\), which is not installed: pip install "
    with pytest.raises(MissingExtraError, match=missing + r"'uavplan\[mavlink\]'"):
        upload_mission([], "/dev/ttyS0", heartbeat_timeout=0.1)


def test_a_pymavlink_that_does_not_import_names_the_extra(monkeypatch) -> None:
    """A pymavlink that is there but fails to import (a broken or partial install) is one
    line too, not the ImportError of the link's own import."""
    monkeypatch.setitem(sys.modules, "pymavlink.mavutil", None)
    with pytest.raises(MissingExtraError, match=r"--connect: needs pymavlink, whose import "
                                                r"failed .*pip install 'uavplan\[mavlink\]'"):
        upload_mission([], "udpout:127.0.0.1:9", heartbeat_timeout=0.1)


def _plan(**item: Any) -> str:
    entry = {"type": "SimpleItem", "command": 16, "frame": 3,
             "params": [0, 0, 0, None, 47.0, 8.0, 30.0]} | item
    return json.dumps({"fileType": "Plan", "mission": {
        "firmwareType": 3, "plannedHomePosition": [47.0, 8.0, 500.0], "items": [entry]}})


@pytest.mark.parametrize(("text", "field"), [
    ('{"mission": ' + "[" * 100_000 + "]" * 100_000 + "}", "JSON nested too deep"),
    (_plan(command=70000), "mission.items[0].command: must be a MAVLink command"),
    (_plan(command=1e300), "mission.items[0].command: must be an integer"),
    (_plan(command=True), "mission.items[0].command: must be an integer"),
    (_plan(frame=999), "mission.items[0].frame: must be a MAV_FRAME"),
    (_plan(params=[0, 0, 0, None, 1e300, 8.0, 30.0]), "mission.items[0]: lat must be in"),
    (_plan().replace("30.0]", "1e400]"), "params[6]: must be a finite number"),
    (_plan(params=[0, 0, 0, None, 47.0, 8.0]), "params: must be a list of 7 numbers"),
    (_plan().replace("47.0, 8.0, 30.0", "NaN, 8.0, 30.0"), "NaN is not a number"),
    (_plan().replace("[47.0, 8.0, 500.0]", "[1]"),
     "mission.plannedHomePosition: must be [lat, lon, alt]"),
    ("QGC WPL 110\n0\t1\t0\t70000\t0\t0\t0\t0\t47.0\t8.0\t500\t1\n", "line 2.command"),
    ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\tnan\t8.0\t500\t1\n", "line 2.lat: must be"),
    ("QGC WPL 110\n0\t1\t0\t16\tinf\t0\t0\t0\t47\t8.0\t500\t1\n", "line 2.param1: must be"),
])
def test_a_bad_mission_file_is_one_line(tmp_path, text, field) -> None:
    file = tmp_path / ("m.waypoints" if text.startswith("QGC") else "m.plan")
    file.write_text(text)
    with pytest.raises(ScenarioError, match=field.replace("[", r"\[").replace("]", r"\]")
                       ) as info:
        read_mission_file(file, "ardupilot")
    assert "\n" not in str(info.value)


def test_a_mission_with_unset_yaw_is_still_accepted(tmp_path) -> None:
    file = tmp_path / "m.plan"
    file.write_text(_plan())
    items, chosen = read_mission_file(file)
    assert chosen == "ardupilot" and math.isnan(items[1].params[3])


def _stored(**fields: Any) -> SimpleNamespace:
    item = {"frame": 6, "command": 16, "current": 0, "autocontinue": 1, "param1": 0.0,
            "param2": 0.0, "param3": 0.0, "param4": 0.0, "x": 470000000, "y": 80000000,
            "z": 30.0} | fields
    return SimpleNamespace(**item)


@pytest.mark.parametrize(("stored", "problem"), [
    (_stored(param1=math.nan), "downloaded item 0.param1: must be a finite number"),
    (_stored(x=2**31 - 1), "downloaded item 0: lat must be in"),
    (_stored(z=math.inf), "downloaded item 0.alt: must be a finite number"),
])
def test_a_downloaded_mission_is_checked_as_an_upload_is(stored, problem) -> None:
    port = free_udp_port()
    vehicle = VehicleEndpoint(port, stored=[stored])
    vehicle.start()
    try:
        with pytest.raises(ScenarioError, match=problem):
            download_mission(f"udpout:127.0.0.1:{port}", timeout=0.3)
    finally:
        vehicle.stop()


class _StuckVehicle(VehicleEndpoint):
    """A vehicle that asks for item 0 again after every item it is sent."""

    def _handle(self, message: Any) -> None:
        if message.get_type() == "MISSION_ITEM_INT":
            self._request(0)
        else:
            super()._handle(message)


def test_a_vehicle_asking_for_item_0_forever_is_given_up_on() -> None:
    port = free_udp_port()
    vehicle = _StuckVehicle(port)
    vehicle.start()
    items = [MissionItem(16, 3, (0.0, 0.0, 0.0, 0.0), 47.0, 8.0, 30.0)] * 2
    started = time.monotonic()
    try:
        with pytest.raises(LinkError, match="did not finish in time"):
            upload_mission(items, f"udpout:127.0.0.1:{port}", timeout=0.2, retries=1)
    finally:
        vehicle.stop()
    assert time.monotonic() - started < link.transfer_deadline(2, 0.2, 1) + 5


@pytest.mark.parametrize("option", ["--wait", "--timeout"])
def test_an_unbounded_wait_is_refused(tmp_path, capsys, option) -> None:
    with pytest.raises(SystemExit) as info:
        main(["download", "--connect", "udpout:127.0.0.1:14550", option, "inf",
              "-o", str(tmp_path / "o.wpl")])
    assert info.value.code == 2 and capsys.readouterr().err.count("\n") == 1
