"""Flyable missions: item sequences read back by pymavlink, merged waypoints that keep the path
feasible, acceptance radii within the clearance, and upload/download over a real UDP link."""

from __future__ import annotations

import json
import math

import numpy as np
import pymap3d
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pymavlink import mavwp
from pymavlink.dialects.v20 import common as mavlink

from uavplan import ScenarioError, bundled_scenario, load_scenario
from uavplan.cli.main import main
from uavplan.evaluation.evaluate import evaluate, path_times
from uavplan.outputs import mission as m
from uavplan.outputs.export import export_mission
from uavplan.outputs.link import LinkError, download_mission, read_mission_file, upload_mission
from uavplan.planners import get_planner
from uavplan.result import Path
from uavplan.world.core import Problem
from vehicle_endpoint import VehicleEndpoint, free_udp_port

ALTITUDE = 25.0


@pytest.fixture(scope="module")
def planned():
    scenario = load_scenario(bundled_scenario("paper-set1-mixed"))
    return scenario, get_planner("aco-apf", ants=20,
                                 iterations=60).plan(Problem.from_scenario(scenario), seed=3).path


def _enu(scenario, lat, lon):
    o = scenario.geo_origin
    e, n, _ = pymap3d.geodetic2enu(np.asarray(lat), np.asarray(lon), np.zeros(len(lat)), o.lat,
                                   o.lon, o.alt)
    return np.column_stack([e, n])


def test_command_numbers_are_mavlinks() -> None:
    for name in ("MAV_CMD_NAV_WAYPOINT", "MAV_CMD_NAV_RETURN_TO_LAUNCH", "MAV_CMD_NAV_LAND",
                 "MAV_CMD_NAV_TAKEOFF", "MAV_CMD_NAV_VTOL_TAKEOFF", "MAV_CMD_NAV_VTOL_LAND",
                 "MAV_CMD_NAV_DELAY", "MAV_CMD_DO_CHANGE_SPEED", "MAV_FRAME_GLOBAL",
                 "MAV_FRAME_MISSION", "MAV_FRAME_GLOBAL_RELATIVE_ALT"):
        assert getattr(m, name) == getattr(mavlink, name), name
    assert m.MAV_AUTOPILOT == {"px4": mavlink.MAV_AUTOPILOT_PX4,
                               "ardupilot": mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA}
    assert m.MAV_TYPE == {"multirotor": mavlink.MAV_TYPE_QUADROTOR,
                          "fixed-wing": mavlink.MAV_TYPE_FIXED_WING,
                          "vtol": mavlink.MAV_TYPE_VTOL_QUADROTOR}
    assert m.SPEED_TYPE_GROUNDSPEED == mavlink.SPEED_TYPE_GROUNDSPEED


START = {"multirotor": mavlink.MAV_CMD_NAV_TAKEOFF, "fixed-wing": mavlink.MAV_CMD_NAV_TAKEOFF,
         "vtol": mavlink.MAV_CMD_NAV_VTOL_TAKEOFF}
END = {"multirotor": mavlink.MAV_CMD_NAV_LAND, "fixed-wing": mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH,
       "vtol": mavlink.MAV_CMD_NAV_VTOL_LAND}


@pytest.mark.parametrize("autopilot", m.AUTOPILOTS)
@pytest.mark.parametrize("vehicle", m.VEHICLES)
def test_wpl_mission_is_flyable_as_planned(planned, tmp_path, autopilot, vehicle) -> None:
    scenario, path = planned
    mission = m.build_mission(scenario, path, autopilot=autopilot, vehicle=vehicle,
                              altitude=ALTITUDE)
    file = tmp_path / "mission.waypoints"
    file.write_text(export_mission(scenario, mission, "wpl"))
    loader = mavwp.MAVWPLoader()
    count = loader.load(str(file))
    items = [loader.wp(i) for i in range(count)]
    home, takeoff, speed, *rest, last = items
    assert home.seq == 0 and home.frame == mavlink.MAV_FRAME_GLOBAL
    assert (home.z, takeoff.command, takeoff.z) == (scenario.geo_origin.alt, START[vehicle],
                                                    ALTITUDE)
    assert speed.command == mavlink.MAV_CMD_DO_CHANGE_SPEED
    assert (speed.param1, speed.param2) == (mavlink.SPEED_TYPE_GROUNDSPEED, scenario.uav.speed)
    assert last.command == END[vehicle]
    assert all(w.command == mavlink.MAV_CMD_NAV_WAYPOINT for w in rest)
    assert all((w.frame, w.z) == (mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, ALTITUDE) for w in rest)
    flown = _enu(scenario, [w.x for w in rest], [w.y for w in rest])
    assert len(flown) < len(path.waypoints)
    np.testing.assert_allclose(flown, mission.path.waypoints, atol=0.01)
    metrics = evaluate(Problem.from_scenario(scenario), mission.path.waypoints, mission.path.times)
    assert metrics.feasible and metrics.length == pytest.approx(
        evaluate(Problem.from_scenario(scenario), path.waypoints, path.times).length, rel=1e-6)
    radius = rest[0].param2
    assert all(w.param2 == radius for w in rest)
    assert 0 < radius <= min(metrics.min_static_clearance, metrics.min_mobile_clearance)


def test_plan_file_carries_the_autopilot_and_the_mission(planned, tmp_path) -> None:
    scenario, path = planned
    mission = m.build_mission(scenario, path, autopilot="ardupilot", vehicle="vtol",
                              altitude=ALTITUDE)
    plan = json.loads(export_mission(scenario, mission, "plan"))["mission"]
    assert (plan["firmwareType"], plan["vehicleType"]) == (3, mavlink.MAV_TYPE_VTOL_QUADROTOR)
    assert plan["cruiseSpeed"] == scenario.uav.speed
    commands = [item["command"] for item in plan["items"]]
    assert commands[:2] == [84, 178] and commands[-1] == 85
    assert [item["doJumpId"] for item in plan["items"]] == list(range(1, len(commands) + 1))
    assert all(len(item["params"]) == 7 for item in plan["items"])
    positioned = [item for item in plan["items"] if item["frame"] == 3]
    assert all(item["Altitude"] == item["params"][6] for item in positioned)


def test_px4_takeoff_is_over_the_start_and_yaw_is_left_to_the_vehicle(planned) -> None:
    scenario, path = planned
    mission = m.build_mission(scenario, path, autopilot="px4")
    takeoff, waypoint = mission.items[0], mission.items[2]
    np.testing.assert_allclose(_enu(scenario, [takeoff.lat], [takeoff.lon])[0], scenario.start,
                               atol=0.01)
    assert math.isnan(waypoint.params[3])
    plan = json.loads(export_mission(scenario, mission, "plan"))["mission"]
    assert plan["items"][2]["params"][3] is None  # QGC writes NaN as null


def test_departure_time_of_day_is_a_nav_delay_on_ardupilot_only(planned) -> None:
    scenario, path = planned
    mission = m.build_mission(scenario, path, autopilot="ardupilot", departure_utc="14:05:30")
    delay = mission.items[2]
    assert (delay.command, delay.params) == (mavlink.MAV_CMD_NAV_DELAY, (-1.0, 14.0, 5.0, 30.0))
    assert mission.schedule()["departure_utc"] == "14:05:30"
    with pytest.raises(ScenarioError, match="PX4 missions can wait a number of seconds only"):
        m.build_mission(scenario, path, autopilot="px4", departure_utc="14:05:30")
    for clock in ("25:00:00", "\uff11\uff14:05:00", "+1:+2:+3", " 1: 2: 3", "1:2:3"):
        with pytest.raises(ScenarioError, match="HH:MM:SS"):
            m.build_mission(scenario, path, autopilot="ardupilot", departure_utc=clock)


def test_schedule_gives_each_waypoint_its_planned_time(planned) -> None:
    scenario, path = planned
    schedule = m.build_mission(scenario, path).schedule()
    times = [w["t_s"] for w in schedule["waypoints"]]
    json.dumps(schedule, allow_nan=False)
    assert times[0] == path.times[0] and times[-1] == pytest.approx(path.times[-1])
    assert schedule["parameters"] == {}
    ardu = m.build_mission(scenario, path, autopilot="ardupilot").schedule()
    assert ardu["parameters"]["WPNAV_RADIUS"] == pytest.approx(
        100 * ardu["acceptance_radius_m"], abs=0.05)


@pytest.mark.parametrize("altitude", [-50.0, 0.0, 1e6, math.nan])
def test_altitude_out_of_range_is_refused(planned, altitude) -> None:
    scenario, path = planned
    with pytest.raises(ScenarioError, match="altitude: must be above 0"):
        m.build_mission(scenario, path, altitude=altitude)


def test_a_radius_wider_than_the_clearance_is_refused(planned) -> None:
    scenario, path = planned
    allowed = m.build_mission(scenario, path).acceptance_radius
    with pytest.raises(ScenarioError, match="acceptance_radius: the path allows at most"):
        m.build_mission(scenario, path, acceptance_radius=2 * allowed)


def test_a_fast_fixed_wing_that_cannot_turn_tightly_enough_is_refused(planned) -> None:
    scenario, path = planned
    fast = scenario.model_copy(update={"uav": scenario.uav.model_copy(update={"speed": 20.0})})
    fast_path = Path(path.waypoints, path_times(path.waypoints, 20.0))
    floor = m.acceptance_floor("px4", "fixed-wing", 20.0)
    assert floor == pytest.approx(20.0**2 / (9.80665 * math.tan(math.radians(50))))
    with pytest.raises(ScenarioError, match="needs at least") as caught:
        m.build_mission(fast, fast_path, vehicle="fixed-wing")
    assert "(got" not in str(caught.value)  # no radius was given: none is quoted back


lattice_moves = st.lists(st.sampled_from([(1, 0), (1, 1), (0, 1), (-1, 1), (0, -1), (1, -1)]),
                         min_size=1, max_size=30)


@given(lattice_moves)
def test_merging_collinear_steps_keeps_every_position_at_its_time(moves) -> None:
    points = np.cumsum(np.vstack([[0.0, 0.0], np.asarray(moves, dtype=float) * 0.5]), axis=0)
    keep = np.concatenate([[True], np.hypot(*np.diff(points, axis=0).T) > 0])
    points = points[keep]
    times = path_times(points, 1.3)
    merged = m.merge_collinear(Path(points, times))
    assert merged.waypoints[0].tolist() == points[0].tolist()
    assert merged.waypoints[-1].tolist() == points[-1].tolist()
    # every original vertex is where the merged polyline puts the UAV at that time
    x = np.interp(times, merged.times, merged.waypoints[:, 0])
    y = np.interp(times, merged.times, merged.waypoints[:, 1])
    np.testing.assert_allclose(np.column_stack([x, y]), points, atol=1e-9)
    headings = np.diff(merged.waypoints, axis=0)
    turns = headings[:-1, 0] * headings[1:, 1] - headings[:-1, 1] * headings[1:, 0]
    dots = (headings[:-1] * headings[1:]).sum(axis=1)
    assert ((np.abs(turns) > 1e-12) | (dots < 0)).all()  # no straight vertex is left


@pytest.mark.parametrize("autopilot", m.AUTOPILOTS)
def test_upload_and_download_round_trip_over_udp_with_lost_packets(planned, tmp_path,
                                                                   autopilot) -> None:
    scenario, path = planned
    file = tmp_path / "mission.plan"
    file.write_text(export_mission(scenario, m.build_mission(scenario, path,
                                                             autopilot=autopilot), "plan"))
    items, chosen = read_mission_file(file)
    assert chosen == autopilot
    port = free_udp_port()
    vehicle = VehicleEndpoint(port, drop={"MISSION_COUNT", "MISSION_ITEM_INT 2",
                                          "MISSION_REQUEST_INT 1"})
    vehicle.start()
    try:
        address = f"udpout:127.0.0.1:{port}"
        assert upload_mission(items, address, timeout=0.4) == len(items)
        assert [i.seq for i in vehicle.stored] == list(range(len(items)))
        back = download_mission(address, timeout=0.4)
    finally:
        vehicle.stop()
    assert vehicle.dropped == ["MISSION_COUNT", "MISSION_ITEM_INT 2", "MISSION_REQUEST_INT 1"]
    assert [i.command for i in back] == [i.command for i in items]
    assert (back[0].command == mavlink.MAV_CMD_NAV_WAYPOINT) == (autopilot == "ardupilot")
    for sent, got in zip(items, back, strict=True):
        assert got.frame == sent.frame
        np.testing.assert_allclose([got.lat, got.lon], [sent.lat, sent.lon], atol=1e-7)
        np.testing.assert_allclose(got.params, sent.params, atol=1e-6, equal_nan=True)


def test_a_silent_address_fails_fast_with_one_line() -> None:
    with pytest.raises(LinkError, match=r"no vehicle heartbeat within 0\.5 s"):
        upload_mission([], f"udpout:127.0.0.1:{free_udp_port()}", heartbeat_timeout=0.5)


def test_export_writes_the_mission_and_its_schedule(tmp_path, capsys) -> None:
    result = tmp_path / "result.json"
    with pytest.raises(SystemExit) as info:
        main(["plan", "paper-set1-mixed", "--planner", "astar", "--out", str(tmp_path)])
    assert info.value.code == 0
    with pytest.raises(SystemExit) as info:
        main(["export", str(result), "--format", "wpl", "--autopilot", "ardupilot",
              "--vehicle", "fixed-wing", "-o", str(tmp_path / "m.waypoints")])
    assert info.value.code == 0
    schedule = json.loads((tmp_path / "m.waypoints.schedule.json").read_text())
    assert schedule["vehicle"] == "fixed-wing" and "WP_RADIUS" in schedule["parameters"]
    capsys.readouterr()
    with pytest.raises(SystemExit) as info:
        main(["export", str(result), "--format", "plan", "--altitude", "-50",
              "-o", str(tmp_path / "m.plan")])
    assert info.value.code == 2
    assert capsys.readouterr().err.strip().count("\n") == 0


def test_upload_and_download_commands(planned, tmp_path, capsys) -> None:
    scenario, path = planned
    file = tmp_path / "mission.waypoints"
    file.write_text(export_mission(scenario, m.build_mission(scenario, path,
                                                             autopilot="ardupilot"), "wpl"))
    port = free_udp_port()
    vehicle = VehicleEndpoint(port)
    vehicle.start()
    try:
        for argv in (["upload", str(file), "--connect", f"udpout:127.0.0.1:{port}"],
                     ["download", "--connect", f"udpout:127.0.0.1:{port}",
                      "-o", str(tmp_path / "back.waypoints")]):
            with pytest.raises(SystemExit) as info:
                main(argv)
            assert info.value.code == 0
    finally:
        vehicle.stop()
    sent, back = mavwp.MAVWPLoader(), mavwp.MAVWPLoader()
    assert sent.load(str(file)) == back.load(str(tmp_path / "back.waypoints"))
    for i in range(sent.count()):
        a, b = sent.wp(i), back.wp(i)
        assert (a.command, a.frame) == (b.command, b.frame)
        assert (a.x, a.y) == pytest.approx((b.x, b.y), abs=1e-7)
    capsys.readouterr()
    with pytest.raises(SystemExit) as info:
        main(["upload", str(file), "--connect", f"udpout:127.0.0.1:{free_udp_port()}",
              "--wait", "0.3"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("udpout:127.0.0.1:") and ": no vehicle heartbeat within 0.3 s" in err


def test_one_altitude_convention_in_every_format(planned) -> None:
    """Missions: above home (relative frame), home itself AMSL; GIS formats: AMSL heights."""
    from uavplan.outputs.export import export_path

    scenario, path = planned
    amsl = scenario.geo_origin.alt + ALTITUDE
    plan = json.loads(export_path(scenario, path, "plan", ALTITUDE))["mission"]
    assert plan["plannedHomePosition"][2] == scenario.geo_origin.alt
    assert {i["params"][6] for i in plan["items"] if i["command"] == 16} == {ALTITUDE}
    wpl = export_path(scenario, path, "wpl", ALTITUDE).splitlines()
    assert float(wpl[1].split("\t")[10]) == scenario.geo_origin.alt
    rows = export_path(scenario, path, "csv", ALTITUDE).splitlines()
    assert rows[0] == "x,y,t,lat,lon,alt"
    assert {float(r.split(",")[5]) for r in rows[1:]} == {amsl}
    line = json.loads(export_path(scenario, path, "geojson", ALTITUDE))["features"][0]
    assert {c[2] for c in line["geometry"]["coordinates"]} == {amsl}
    assert line["properties"]["height_reference"] == "AMSL"
    assert "<altitudeMode>absolute</altitudeMode>" in export_path(scenario, path, "kml",
                                                                  ALTITUDE)


def test_on_an_occupancy_map_the_radius_keeps_off_the_blocked_cells(tmp_path) -> None:
    import shapely

    from uavplan.model.scenario import scenario_from_dict

    blocked = np.zeros((12, 16), dtype=np.uint8)
    blocked[2:10, 7] = 1  # a wall with a gap at the top and the bottom
    np.save(tmp_path / "grid.npy", blocked)
    scenario = scenario_from_dict({
        "name": "wall", "start": [1.5, 5.5], "goal": [14.5, 6.5],
        "occupancy": {"file": "grid.npy", "format": "npy", "cell_size": 1.0},
        "uav": {"speed": 1.0, "radius": 0.1},
        "geo_origin": {"lat": 47.0, "lon": 8.0, "alt": 400.0}}, "wall", tmp_path)
    path = get_planner("astar").plan(Problem.from_scenario(scenario)).path
    mission = m.build_mission(scenario, path)
    wall = shapely.box(7, 2, 8, 10)
    truth = shapely.distance(shapely.LineString(mission.path.waypoints), wall) - 0.1
    assert 0 < mission.acceptance_radius <= truth + 1e-9


@given(st.lists(st.tuples(st.integers(-3, 3), st.integers(-3, 3)), min_size=3, max_size=12),
       st.floats(0.5, 500.0))
def test_a_plane_path_merges_as_the_same_path_lifted_to_its_cruise_altitude(steps, cruise
                                                                           ) -> None:
    """One merge for (N, d) points: a 2-D path keeps the vertices its lift to a constant z
    keeps, and with_cruise_altitude lifts a 2-D path and leaves a 3-D one as it is."""
    points = np.cumsum(np.array([(0, 0), *steps], dtype=float), axis=0)
    times = np.arange(len(points), dtype=float)
    lifted = m.with_cruise_altitude(points, cruise)
    assert lifted.shape == (len(points), 3) and (lifted[:, 2] == cruise).all()
    np.testing.assert_array_equal(m.with_cruise_altitude(lifted, 1.0), lifted)
    flat = m.merge_collinear(Path(points, times))
    high = m.merge_collinear(Path(lifted, times))
    np.testing.assert_array_equal(flat.times, high.times)
    np.testing.assert_array_equal(flat.waypoints, high.waypoints[:, :2])


def test_csv_refuses_a_plane_path_for_a_3d_scenario_as_every_export_does() -> None:
    from uavplan.errors import OutputError
    from uavplan.outputs.export import export_path

    scenario = load_scenario(bundled_scenario("paper-set1-mixed-3d"))
    points = np.array([scenario.start[:2], scenario.goal[:2]])
    for fmt in ("csv", "geojson"):
        with pytest.raises(OutputError, match="the path is 2-D but the scenario is 3-D"):
            export_path(scenario, Path(points, path_times(points, 1.0)), fmt)


def test_a_radius_that_rounding_left_just_below_the_floor_is_the_floor(planned) -> None:
    """A turn 0.1 m after the start, computed as 0.7999999999999999 − 0.7: half that leg
    falls 7e-17 m short of the multirotor floor of 0.05 m. It is the floor; half a leg of
    0.09 m stays refused."""
    scenario, _ = planned
    field = scenario.model_copy(update={"start": (0.7, 0.7), "goal": (3.0, 3.0),
                                        "static_threats": (), "mobile_threats": ()})

    def mission(rise: float) -> m.Mission:
        points = np.array([[0.7, 0.7], [0.7, 0.7 + rise], [3.0, 3.0]])
        return m.build_mission(field, Path(points, path_times(points, field.uav.speed)))

    assert m.MULTIROTOR_MIN_RADIUS_M > 0.5 * ((0.7 + 0.1) - 0.7)
    assert mission(0.1).acceptance_radius == m.MULTIROTOR_MIN_RADIUS_M
    with pytest.raises(ScenarioError, match=r"the path allows at most 0\.045 m"):
        mission(0.09)


def _flown_arrivals(mission: m.Mission) -> np.ndarray:
    """The time the vehicle reaches each waypoint item, flying the items in order: each leg at
    the ground speed the last DO_CHANGE_SPEED set, after the hold of the waypoint it leaves."""
    points = mission.path.waypoints
    arrivals = [float(mission.path.times[0])]
    speed, hold, reached = math.nan, 0.0, 0
    for item in mission.items:
        if item.command == m.MAV_CMD_DO_CHANGE_SPEED:
            speed = item.params[1]
        elif item.command == m.MAV_CMD_NAV_WAYPOINT:
            if reached:
                leg = float(np.linalg.norm(points[reached] - points[reached - 1]))
                arrivals.append(arrivals[-1] + hold + leg / speed)
            hold, reached = item.params[0], reached + 1
    return np.array(arrivals)


@pytest.mark.parametrize("name", ["paper-set1-mixed", "paper-set1-mixed-3d"])
def test_a_step_time_model_mission_changes_speed_where_the_plan_does(name) -> None:
    """Under ``time_model: step`` a diagonal lattice step lasts h / v like an axis step, so it
    is flown √2 times faster: the mission sets each leg's ground speed, and flying its items
    reaches every waypoint at the planned time (the distance model's missions keep one speed)."""
    base = load_scenario(bundled_scenario(name))
    scenario = base.model_copy(update={"time_model": "step"})
    path = get_planner("optimal").plan(Problem.from_scenario(scenario)).path
    mission = m.build_mission(scenario, path)
    speeds = [i.params[1] for i in mission.items if i.command == m.MAV_CMD_DO_CHANGE_SPEED]
    assert len(speeds) > 1 and max(speeds) == pytest.approx(math.sqrt(2) * scenario.uav.speed)
    np.testing.assert_allclose(_flown_arrivals(mission), mission.path.times, rtol=0, atol=1e-9)
    changes = [w["leaves_at_m_s"] for w in mission.schedule()["waypoints"] if "leaves_at_m_s" in w]
    assert changes == speeds[1:]
    assert evaluate(Problem.from_scenario(scenario), mission.path.waypoints,
                    mission.path.times).feasible
    same = m.build_mission(base, get_planner("optimal").plan(Problem.from_scenario(base)).path)
    assert [i.params[1] for i in same.items if i.command == m.MAV_CMD_DO_CHANGE_SPEED] == [
        base.uav.speed]
    np.testing.assert_allclose(_flown_arrivals(same), same.path.times, rtol=0, atol=1e-9)
