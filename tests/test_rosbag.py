"""Episodes as ROS 2 bags (MCAP) and maps read from bags (extra ``ros``; CI installs it with ``[test]``)."""

from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np
import pytest

pytest.importorskip("rosbags", reason="the ros extra is not installed: pip install -e '.[ros]'")

from homenav.errors import MapFormatError, OutputExistsError  # noqa: E402
from homenav.maps.grid import GridMap  # noqa: E402
from homenav.rosbag import BAG_TOPICS, WEIGHTS_LABEL, read_bag, read_bag_map, write_episode_bag  # noqa: E402
from homenav.sim import Scenario, run_episode  # noqa: E402


@pytest.fixture(scope="module")
def episode():
    return run_episode(dataclasses.replace(Scenario(), time_limit_s=8.0), seed=3)


@pytest.fixture(scope="module")
def bag(episode, tmp_path_factory):
    return write_episode_bag(tmp_path_factory.mktemp("bag") / "episode", episode, start_time_ns=10**18)


def _ns(t_s: float) -> int:
    return 10**18 + int(round(t_s * 1e9))


def _stamp(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def _yaw(q) -> float:
    return 2.0 * math.atan2(q.z, q.w)


def test_every_message_matches_the_episode(episode, bag):
    msgs = read_bag(bag)
    assert set(msgs) == set(BAG_TOPICS)
    n, log = len(episode.log), episode.log
    dt = episode.scenario.robot.dt_s
    assert sorted(p.name for p in bag.iterdir()) == ["episode.mcap", "metadata.yaml"]

    ((t, grid_msg),) = msgs["/map"]
    grid = episode.scenario.load_grid()
    assert t == _ns(0) and grid_msg.header.frame_id == "map"
    assert (grid_msg.info.width, grid_msg.info.height) == (grid.cols, grid.rows)
    assert grid_msg.info.resolution == pytest.approx(grid.resolution_m, rel=1e-7)
    data = np.asarray(grid_msg.data).reshape(grid.rows, grid.cols)
    np.testing.assert_array_equal(data[::-1] == 100, grid.occupied)
    assert set(np.unique(data)) <= {0, 100}

    ((_, path_msg),) = msgs["/plan"]
    xy = np.array([[p.pose.position.x, p.pose.position.y] for p in path_msg.poses])
    np.testing.assert_array_equal(xy, episode.path_xy_m)
    d = np.diff(episode.path_xy_m, axis=0)
    yaws = [_yaw(p.pose.orientation) for p in path_msg.poses]
    assert yaws[:-1] == pytest.approx(np.arctan2(d[:, 1], d[:, 0]).tolist())

    ((_, goal),) = msgs["/goal_pose"]
    assert (goal.pose.position.x, goal.pose.position.y) == episode.scenario.goal_xy_m
    ((_, tf_static),) = msgs["/tf_static"]
    assert [(tr.header.frame_id, tr.child_frame_id) for tr in tf_static.transforms] == [("map", "odom")]

    odom, tf, movers = msgs["/odom"], msgs["/tf"], msgs["/movers"]
    assert len(odom) == len(tf) == len(movers) == n + 1
    theta = np.append(log.theta_rad, episode.final_state.theta_rad)
    for k in range(n + 1):
        t, o = odom[k]
        assert t == _stamp(o.header) == _ns(k * dt)
        assert (o.pose.pose.position.x, o.pose.pose.position.y) == tuple(episode.trajectory_xy_m[k])
        assert (
            _yaw(o.pose.pose.orientation) == pytest.approx(theta[k], abs=1e-12)
            or abs(abs(_yaw(o.pose.pose.orientation) - theta[k]) - 2 * math.pi) < 1e-9
        )
        v_prev = log.v_mps[k - 1] if k else 0.0
        assert o.twist.twist.linear.x == v_prev
        tr = tf[k][1].transforms[0]
        assert (tr.header.frame_id, tr.child_frame_id) == ("odom", "base_link")
        assert (tr.transform.translation.x, tr.transform.translation.y) == tuple(episode.trajectory_xy_m[k])
        marks = movers[k][1].markers
        assert len(marks) == len(episode.obstacle_radii_m)
        for j, mk in enumerate(marks):
            assert mk.id == j and mk.type == 3
            assert (mk.pose.position.x, mk.pose.position.y) == tuple(episode.obstacle_xy_m[k, j])
            assert mk.scale.x == 2 * episode.obstacle_radii_m[j]

    cmd, wp, weights = msgs["/cmd_vel"], msgs["/waypoint"], msgs["/dwa/weights"]
    assert len(cmd) == len(wp) == len(weights) == n
    for k in range(n):
        assert cmd[k][0] == wp[k][0] == weights[k][0] == _ns(k * dt)
        assert (cmd[k][1].linear.x, cmd[k][1].angular.z) == (log.v_mps[k], log.omega_radps[k])
        assert (wp[k][1].point.x, wp[k][1].point.y) == (log.waypoint_x_m[k], log.waypoint_y_m[k])
        w = weights[k][1]
        assert [dim.label for dim in w.layout.dim] == [WEIGHTS_LABEL]
        np.testing.assert_array_equal(w.data, [log.alpha[k], log.beta[k], log.gamma[k]])


def test_the_mcap_file_alone_is_readable_and_gives_the_map(bag, episode):
    grid = read_bag_map(bag / "episode.mcap")
    ref = episode.scenario.load_grid()
    np.testing.assert_array_equal(grid.occupied, ref.occupied)
    assert (grid.resolution_m, grid.origin_xy_m) == (ref.resolution_m, ref.origin_xy_m)


@pytest.mark.shared_data
def test_a_ros_map_round_trips_through_a_bag(shared_data, tmp_path):
    from homenav.maps import load_map

    src = load_map(shared_data / "ros" / "turtlebot3_world" / "map.yaml")
    s = dataclasses.replace(
        Scenario(), map=src, start_xy_m=(-2.0, -0.5), goal_xy_m=(-1.5, -0.5), obstacles=(), time_limit_s=0.5
    )
    bag = write_episode_bag(tmp_path / "tb3", run_episode(s))
    back = read_bag_map(bag)
    np.testing.assert_array_equal(back.occupied, src.occupied)
    assert back.resolution_m == src.resolution_m
    assert back.origin_xy_m == pytest.approx(src.origin_xy_m, abs=1e-12)


def test_unknown_cells_follow_the_option(tmp_path, episode):
    # a grid carrying an unknown mask (the hook): -1 in the bag, occupied or free when read back
    class Tri(GridMap):
        pass

    occ = np.zeros((6, 8), dtype=bool)
    occ[0, :] = True
    g = Tri(occ, 0.5, (1.0, -2.0), "tri")
    unknown = np.zeros_like(occ)
    unknown[5, 7] = True
    object.__setattr__(g, "unknown", unknown)
    r = dataclasses.replace(episode, obstacle_xy_m=episode.obstacle_xy_m)
    bag = write_episode_bag(tmp_path / "tri", r, grid=g)
    ((_, msg),) = read_bag(bag, ["/map"])["/map"]
    assert np.asarray(msg.data).reshape(6, 8)[0, 7] == -1  # bottom row first
    assert read_bag_map(bag).occupied[5, 7]
    assert not read_bag_map(bag, unknown="free").occupied[5, 7]
    assert read_bag_map(bag, name="x").origin_xy_m == (1.0, -2.0)


def test_bad_bags_name_the_topic(tmp_path, bag, episode):
    with pytest.raises(
        MapFormatError, match=r"topic /cmd_vel is geometry_msgs/msg/Twist, not nav_msgs/msg/OccupancyGrid"
    ):
        read_bag_map(bag, topic="/cmd_vel")
    with pytest.raises(MapFormatError, match="no topic /costmap"):
        read_bag_map(bag, topic="/costmap")
    with pytest.raises(MapFormatError, match="no topic /scan"):
        read_bag(bag, ["/scan"])
    # a bag with no OccupancyGrid at all
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    with Writer(tmp_path / "nomap", version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c = w.add_connection("/cmd_vel", "geometry_msgs/msg/Twist", typestore=ts)
        Vec = ts.types["geometry_msgs/msg/Vector3"]
        twist = ts.types["geometry_msgs/msg/Twist"](
            linear=Vec(x=1.0, y=0.0, z=0.0), angular=Vec(x=0.0, y=0.0, z=0.0)
        )
        w.write(c, 0, ts.serialize_cdr(twist, "geometry_msgs/msg/Twist"))
    with pytest.raises(
        MapFormatError, match=r"no nav_msgs/msg/OccupancyGrid topic.*/cmd_vel \(geometry_msgs/msg/Twist\)"
    ):
        read_bag_map(tmp_path / "nomap")
    (tmp_path / "junk.mcap").write_bytes(b"not a bag")
    with pytest.raises(MapFormatError, match="junk.mcap"):
        read_bag_map(tmp_path / "junk.mcap")
    with pytest.raises(MapFormatError, match="no such bag"):
        read_bag_map(tmp_path / "missing")
    with pytest.raises(OutputExistsError, match="exists"):
        write_episode_bag(bag, episode)


def test_compressed_and_plain_bags_hold_the_same_messages(tmp_path, episode, bag):
    plain = write_episode_bag(tmp_path / "plain", episode, start_time_ns=10**18, compress=False)
    size = {p: sum(f.stat().st_size for f in p.iterdir()) for p in (bag, plain)}
    assert size[bag] < size[plain] / 2
    a, b = read_bag(bag), read_bag(plain)
    assert {t: [s for s, _ in v] for t, v in a.items()} == {t: [s for s, _ in v] for t, v in b.items()}
    assert [m.linear.x for _, m in a["/cmd_vel"]] == [m.linear.x for _, m in b["/cmd_vel"]]


def test_overwrite_and_distributions(tmp_path, episode):
    p = write_episode_bag(tmp_path / "b", episode, distro="humble")
    p = write_episode_bag(p, episode, overwrite=True)
    assert len(read_bag(p, ["/cmd_vel"])["/cmd_vel"]) == len(episode.log)
    from homenav.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="distribution"):
        write_episode_bag(tmp_path / "c", episode, distro="rolling-2")
    assert [x.name for x in tmp_path.iterdir()] == ["b"]  # nothing left behind


def test_missing_rosbags_names_the_extra(monkeypatch, tmp_path, episode):
    from homenav.extras import MissingExtraError

    monkeypatch.setitem(sys.modules, "rosbags", None)
    with pytest.raises(MissingExtraError, match=r"pip install 'homenav\[ros\]'"):
        write_episode_bag(tmp_path / "x", episode)
