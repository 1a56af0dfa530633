"""ROS 2 bags without ROS: an episode as a rosbag2 (MCAP storage), and maps read from bags.

Optional extra ``ros`` (``pip install 'homenav[ros]'``: the pure-Python ``rosbags`` library, which
ships the standard message definitions). :func:`write_episode_bag` writes a rosbag2 folder --
``metadata.yaml`` and ``<name>.mcap`` -- that ``ros2 bag play`` plays and Foxglove opens (the
``.mcap`` file alone). Topics (frames: ``map``; ``odom`` = ``map``, the simulation knows the pose); chunks
zstd-compressed by default:

==================  ===================================  =============================================
topic               type                                 content
==================  ===================================  =============================================
``/map``            nav_msgs/msg/OccupancyGrid           the raw map, once at t = 0 (transient local):
                                                         100 occupied, 0 free (-1 unknown: see below)
``/plan``           nav_msgs/msg/Path                    the global path, once at t = 0 (transient
                                                         local); yaw of each pose toward the next
``/goal_pose``      geometry_msgs/msg/PoseStamped        the goal, once at t = 0
``/tf_static``      tf2_msgs/msg/TFMessage               ``map`` -> ``odom`` identity, at t = 0
``/tf``             tf2_msgs/msg/TFMessage               ``odom`` -> ``base_link`` at every pose
``/odom``           nav_msgs/msg/Odometry                pose and velocities (base_link frame) at
                                                         every pose, ``n + 1`` messages
``/cmd_vel``        geometry_msgs/msg/Twist              the command chosen at each step, ``n``
``/waypoint``       geometry_msgs/msg/PointStamped       the tracked waypoint at each step, ``n``
``/dwa/weights``    std_msgs/msg/Float64MultiArray       ``[alpha, beta, gamma]`` of each step, ``n``
                                                         (NaN: no DWA weighed that step), one
                                                         dimension labelled :data:`WEIGHTS_LABEL`
``/movers``         visualization_msgs/msg/MarkerArray   one CYLINDER per moving obstacle (id = its
                                                         index, diameter = 2 radius, 1 m tall) at
                                                         every pose, ``n + 1``
==================  ===================================  =============================================

An episode of a robot sensing through a LiDAR (``sensing: lidar``) is recorded as a real robot's
bag would be: ``/tf`` and ``/odom`` carry its *estimated* pose (what it navigated by), and four more
topics carry the truth and its perception:

=======================  ===================================  ========================================
topic                    type                                 content
=======================  ===================================  ========================================
``/ground_truth/odom``   nav_msgs/msg/Odometry                the true pose at every pose, ``n + 1``
``/scan``                sensor_msgs/msg/LaserScan            each scan (frame ``base_link``), stamped
                                                              when taken; no return: ``+inf``
``/tracks``              visualization_msgs/msg/MarkerArray   per scan, one CYLINDER per confirmed
                                                              track (id = track id) and one flat
                                                              SPHERE of its 2-sigma position ellipse
``/local_map``           nav_msgs/msg/OccupancyGrid           per scan, the local map's cells the map
                                                              lacks (100), cut to their bounding box
=======================  ===================================  ========================================

Step ``k`` is stamped ``start_time_ns + k dt`` (``dt`` the control period). Unknown cells:
:func:`occupancy_grid_data` writes -1 where the grid carries an ``unknown`` mask
(:attr:`GridMap.unknown`, kept by :func:`~homenav.maps.read_ros_map`); a grid without one has no -1.

:func:`read_bag_map` reads a :class:`~homenav.maps.GridMap` from a bag's OccupancyGrid (the last
message of the topic): value >= 65 occupied (map_server's ``occupied_thresh`` 0.65), -1 unknown
(occupied by default, and kept as the grid's ``unknown`` mask), else free.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from homenav.errors import InvalidParameterError, MapFormatError
from homenav.extras import require
from homenav.maps.grid import GridMap

__all__ = [
    "BAG_TOPICS",
    "WEIGHTS_LABEL",
    "occupancy_grid_data",
    "read_bag",
    "read_bag_map",
    "write_episode_bag",
]

#: the label of the one dimension of every ``/dwa/weights`` message
WEIGHTS_LABEL = "alpha_heading,beta_clearance,gamma_velocity"
OCCUPANCY_GRID = "nav_msgs/msg/OccupancyGrid"
#: topic -> message type of an episode bag
BAG_TOPICS = {
    "/map": OCCUPANCY_GRID,
    "/plan": "nav_msgs/msg/Path",
    "/goal_pose": "geometry_msgs/msg/PoseStamped",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/odom": "nav_msgs/msg/Odometry",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/waypoint": "geometry_msgs/msg/PointStamped",
    "/dwa/weights": "std_msgs/msg/Float64MultiArray",
    "/movers": "visualization_msgs/msg/MarkerArray",
}
#: the topics an episode of a LiDAR robot adds (module docstring)
PERCEPTION_TOPICS = {
    "/ground_truth/odom": "nav_msgs/msg/Odometry",
    "/scan": "sensor_msgs/msg/LaserScan",
    "/tracks": "visualization_msgs/msg/MarkerArray",
    "/local_map": OCCUPANCY_GRID,
}
_LATCHED = ("/map", "/plan", "/goal_pose", "/tf_static")
_DISTROS = ("humble", "iron", "jazzy", "kilted")


def _typestore(distro: str):
    require("rosbags", "ros", "writing and reading ROS 2 bags")
    from rosbags.typesys import Stores, get_typestore

    if distro not in _DISTROS:
        raise InvalidParameterError(f"unknown ROS 2 distribution {distro!r}; valid: {', '.join(_DISTROS)}")
    return get_typestore(getattr(Stores, f"ROS2_{distro.upper()}"))


def occupancy_grid_data(grid: GridMap) -> np.ndarray:
    """The ``data`` of a nav_msgs/OccupancyGrid for ``grid``: int8, row-major from the bottom row.

    100 occupied, 0 free, and -1 where ``grid`` has an ``unknown`` mask (:attr:`GridMap.unknown`).

    Examples
    --------
    >>> occ = np.array([[True, False], [False, False]])        # row 0 is the top
    >>> occupancy_grid_data(GridMap(occ, 0.5)).tolist()         # ROS starts at the bottom row
    [0, 0, 100, 0]
    """
    occ = np.asarray(grid.occupied)[::-1]
    data = np.where(occ, 100, 0).astype(np.int8)
    if grid.unknown is not None:
        data[grid.unknown[::-1]] = -1
    return data.reshape(-1)


def _yaws(path_xy: np.ndarray) -> np.ndarray:
    """Heading of each pose toward the next (the last keeps the one before it)."""
    if len(path_xy) < 2:
        return np.zeros(len(path_xy))
    d = np.diff(path_xy, axis=0)
    yaw = np.arctan2(d[:, 1], d[:, 0])
    return np.append(yaw, yaw[-1])


class _Msgs:
    """Message builders over one typestore."""

    def __init__(self, ts):
        self.ts = ts
        self.T = ts.types

    def time(self, ns: int):
        return self.T["builtin_interfaces/msg/Time"](
            sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000)
        )

    def header(self, ns: int, frame: str):
        return self.T["std_msgs/msg/Header"](stamp=self.time(ns), frame_id=frame)

    def quat(self, yaw: float):
        return self.T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))

    def pose(self, x: float, y: float, yaw: float):
        return self.T["geometry_msgs/msg/Pose"](
            position=self.T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0),
            orientation=self.quat(float(yaw)),
        )

    def vec(self, x: float = 0.0, y: float = 0.0, z: float = 0.0):
        return self.T["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))

    def twist(self, v: float, w: float):
        return self.T["geometry_msgs/msg/Twist"](linear=self.vec(v), angular=self.vec(0.0, 0.0, w))

    def transform(self, ns: int, parent: str, child: str, x: float, y: float, yaw: float):
        T = self.T
        tf = T["geometry_msgs/msg/Transform"](translation=self.vec(x, y), rotation=self.quat(yaw))
        return T["geometry_msgs/msg/TransformStamped"](
            header=self.header(ns, parent), child_frame_id=child, transform=tf
        )

    def cylinder(self, ns: int, marker_id: int, xy, radius_m: float, group: str = "movers",
                 kind: int = 3, scale=None, yaw: float = 0.0, rgba=(0.55, 0.24, 0.78, 0.9)):
        """A mover as a CYLINDER marker (or ``kind``, ``scale``: another shape) with every field a
        distribution's Marker has set."""
        T = self.T
        cls = T["visualization_msgs/msg/Marker"]
        kw: dict[str, Any] = dict(
            header=self.header(ns, "map"),
            ns=group,
            id=int(marker_id),
            type=int(kind),
            action=0,
            pose=self.pose(xy[0], xy[1], yaw),
            scale=self.vec(*(scale or (2 * radius_m, 2 * radius_m, 1.0))),
            color=T["std_msgs/msg/ColorRGBA"](r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3]),
            lifetime=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
            frame_locked=False,
            points=[],
            colors=[],
            text="",
            mesh_resource="",
            mesh_use_embedded_materials=False,
        )
        fields = cls.__dataclass_fields__
        if "texture" in fields:  # Iron and later
            kw.update(
                texture_resource="",
                uv_coordinates=[],
                texture=T["sensor_msgs/msg/CompressedImage"](
                    header=self.header(0, ""), format="", data=np.zeros(0, dtype=np.uint8)
                ),
                mesh_file=T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, dtype=np.uint8)),
            )
        return cls(**{k: v for k, v in kw.items() if k in fields})

    def grid(self, grid: GridMap, ns: int):
        T = self.T
        info = T["nav_msgs/msg/MapMetaData"](
            map_load_time=self.time(ns),
            resolution=float(grid.resolution_m),
            width=int(grid.cols),
            height=int(grid.rows),
            origin=self.pose(grid.origin_xy_m[0], grid.origin_xy_m[1], 0.0),
        )
        return T[OCCUPANCY_GRID](header=self.header(ns, "map"), info=info, data=occupancy_grid_data(grid))


def _qos(latched: bool):
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    zero = QosTime(0, 0)
    return [
        Qos(
            QosHistory.KEEP_LAST,
            1 if latched else 10,
            QosReliability.RELIABLE,
            QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
            zero,
            zero,
            QosLiveliness.AUTOMATIC,
            zero,
            False,
        )
    ]


def write_episode_bag(
    path: str | os.PathLike,
    result,
    grid: GridMap | None = None,
    *,
    start_time_ns: int = 0,
    distro: str = "jazzy",
    compress: bool = True,
    overwrite: bool = False,
) -> Path:
    """Write an episode as a rosbag2 folder with MCAP storage (topics: module docstring).

    Parameters
    ----------
    path : path-like
        The bag folder to create; it holds ``metadata.yaml`` and ``<folder name>.mcap``.
    result : homenav.sim.EpisodeResult
        The episode (``run_episode(...)`` or ``Episode.result()``).
    grid : GridMap, optional
        The map of ``/map`` (default: the scenario's).
    start_time_ns : int
        Stamp of step 0 [ns].
    distro : {"humble", "iron", "jazzy", "kilted"}
        The ROS 2 distribution whose message definitions are recorded.
    compress : bool
        Compress the MCAP chunks with zstd (MCAP's own chunk compression, which ``ros2 bag play``
        and Foxglove read as they are).
    overwrite : bool
        Replace an existing bag folder at ``path``.

    Returns
    -------
    pathlib.Path
        ``path``. Written atomically: the bag is built beside it and moved into place.

    Raises
    ------
    homenav.extras.MissingExtraError
        ``rosbags`` is not installed.
    homenav.errors.OutputExistsError
        ``path`` exists and ``overwrite`` is false.
    homenav.errors.InvalidParameterError
        An unknown ``distro`` or a negative ``start_time_ns``.

    Examples
    --------
    >>> import dataclasses, tempfile, pathlib
    >>> from homenav.sim import Scenario, run_episode
    >>> result = run_episode(dataclasses.replace(Scenario(), time_limit_s=1.0))
    >>> bag = write_episode_bag(pathlib.Path(tempfile.mkdtemp()) / "episode", result)
    >>> sorted(p.name for p in bag.iterdir())
    ['episode.mcap', 'metadata.yaml']
    >>> msgs = read_bag(bag)
    >>> len(msgs["/odom"]), len(msgs["/cmd_vel"]), read_bag_map(bag).shape
    (11, 10, (40, 40))
    """
    from homenav.errors import OutputExistsError

    ts = _typestore(distro)
    from rosbags.rosbag2 import StoragePlugin, Writer

    if (
        isinstance(start_time_ns, bool)
        or not isinstance(start_time_ns, int | np.integer)
        or start_time_ns < 0
    ):
        raise InvalidParameterError(f"start_time_ns must be a non-negative integer, got {start_time_ns!r}")
    out = Path(path)
    if out.exists() and not overwrite:
        raise OutputExistsError(f"bag {out} exists; pass overwrite=True (--force) to replace it")
    grid = result.scenario.load_grid() if grid is None else grid
    pl = getattr(result, "perception", None)
    m = _Msgs(ts)
    T = m.T
    dt_ns = int(round(result.scenario.robot.dt_s * 1e9))
    t0 = int(start_time_ns)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp_root = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
    tmp = tmp_root / out.name
    try:
        writer = Writer(tmp, version=9, storage_plugin=StoragePlugin.MCAP)
        if compress:
            from rosbags.rosbag2 import CompressionFormat, CompressionMode

            writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        with writer as w:
            conns = {
                topic: w.add_connection(
                    topic, typ, typestore=ts, offered_qos_profiles=_qos(topic in _LATCHED)
                )
                for topic, typ in {**BAG_TOPICS, **(PERCEPTION_TOPICS if pl is not None else {})}.items()
            }

            def put(topic: str, ns: int, msg) -> None:
                typ = BAG_TOPICS.get(topic) or PERCEPTION_TOPICS[topic]
                w.write(conns[topic], ns, ts.serialize_cdr(msg, typ))

            put("/map", t0, m.grid(grid, t0))
            path_xy = np.asarray(result.path_xy_m, dtype=float).reshape(-1, 2)
            poses = [
                T["geometry_msgs/msg/PoseStamped"](header=m.header(t0, "map"), pose=m.pose(x, y, yaw))
                for (x, y), yaw in zip(path_xy, _yaws(path_xy), strict=True)
            ]
            put("/plan", t0, T["nav_msgs/msg/Path"](header=m.header(t0, "map"), poses=poses))
            gx, gy = result.scenario.goal_xy_m
            put(
                "/goal_pose",
                t0,
                T["geometry_msgs/msg/PoseStamped"](header=m.header(t0, "map"), pose=m.pose(gx, gy, 0.0)),
            )
            put(
                "/tf_static",
                t0,
                T["tf2_msgs/msg/TFMessage"](transforms=[m.transform(t0, "map", "odom", 0, 0, 0)]),
            )
            log = result.log
            n = len(log)
            true_traj = np.asarray(result.trajectory_xy_m, dtype=float)
            true_theta = np.append(log.theta_rad, result.final_state.theta_rad)
            # a LiDAR robot's /tf and /odom are its estimate; the truth has its own topic
            traj = true_traj if pl is None else np.asarray(pl.est_xy_m, dtype=float)
            theta = true_theta if pl is None else np.asarray(pl.est_theta_rad, dtype=float)
            # the velocities at pose k are those applied in step k - 1 (at rest before step 0)
            v_at = np.concatenate([[0.0], log.v_mps])
            w_at = np.concatenate([[0.0], log.omega_radps])
            obs_xy = np.asarray(result.obstacle_xy_m, dtype=float)
            radii = np.asarray(result.obstacle_radii_m, dtype=float)
            zero_cov = np.zeros(36)
            for k in range(n + 1):
                ns = t0 + k * dt_ns
                x, y, th = float(traj[k, 0]), float(traj[k, 1]), float(theta[k])
                put(
                    "/tf",
                    ns,
                    T["tf2_msgs/msg/TFMessage"](transforms=[m.transform(ns, "odom", "base_link", x, y, th)]),
                )
                odom = T["nav_msgs/msg/Odometry"](
                    header=m.header(ns, "odom"),
                    child_frame_id="base_link",
                    pose=T["geometry_msgs/msg/PoseWithCovariance"](
                        pose=m.pose(x, y, th), covariance=zero_cov
                    ),
                    twist=T["geometry_msgs/msg/TwistWithCovariance"](
                        twist=m.twist(v_at[k], w_at[k]), covariance=zero_cov
                    ),
                )
                put("/odom", ns, odom)
                if pl is not None:
                    truth = T["nav_msgs/msg/Odometry"](
                        header=m.header(ns, "map"), child_frame_id="base_link",
                        pose=T["geometry_msgs/msg/PoseWithCovariance"](
                            pose=m.pose(true_traj[k, 0], true_traj[k, 1], true_theta[k]),
                            covariance=zero_cov),
                        twist=T["geometry_msgs/msg/TwistWithCovariance"](
                            twist=m.twist(v_at[k], w_at[k]), covariance=zero_cov))
                    put("/ground_truth/odom", ns, truth)
                markers = [m.cylinder(ns, j, obs_xy[k, j], float(radii[j])) for j in range(len(radii))]
                put("/movers", ns, T["visualization_msgs/msg/MarkerArray"](markers=markers))
                if k == n:
                    break
                put("/cmd_vel", ns, m.twist(log.v_mps[k], log.omega_radps[k]))
                put(
                    "/waypoint",
                    ns,
                    T["geometry_msgs/msg/PointStamped"](
                        header=m.header(ns, "map"),
                        point=T["geometry_msgs/msg/Point"](
                            x=float(log.waypoint_x_m[k]), y=float(log.waypoint_y_m[k]), z=0.0
                        ),
                    ),
                )
                dim = T["std_msgs/msg/MultiArrayDimension"](label=WEIGHTS_LABEL, size=3, stride=3)
                put(
                    "/dwa/weights",
                    ns,
                    T["std_msgs/msg/Float64MultiArray"](
                        layout=T["std_msgs/msg/MultiArrayLayout"](dim=[dim], data_offset=0),
                        data=np.array([log.alpha[k], log.beta[k], log.gamma[k]], dtype=np.float64),
                    ),
                )
            if pl is not None:
                _put_perception(put, m, pl, grid, t0, dt_ns)
        if out.exists():
            shutil.rmtree(out)
        os.replace(tmp, out)
    finally:
        shutil.rmtree(tmp_root, ignore_errors=True)
    return out


def _put_perception(put, m: _Msgs, pl, grid: GridMap, t0: int, dt_ns: int) -> None:
    """The scans, tracks and local-map marks of a LiDAR episode (module docstring)."""
    T = m.T
    angles = np.asarray(pl.angles_rad, dtype=float)
    inc = float(angles[1] - angles[0]) if len(angles) > 1 else 0.0
    for i, k in enumerate(pl.scan_steps):
        ns = t0 + int(k) * dt_ns
        ranges = np.asarray(pl.ranges_m[i], dtype=np.float32)
        put("/scan", ns, T["sensor_msgs/msg/LaserScan"](
            header=m.header(ns, "base_link"), angle_min=float(angles[0]), angle_max=float(angles[-1]),
            angle_increment=inc, time_increment=0.0, scan_time=0.0, range_min=0.0,
            range_max=float(pl.range_max_m), ranges=ranges, intensities=np.zeros(0, dtype=np.float32)))
        snap, cov = pl.tracks[i], pl.track_cov_m2[i]
        markers = []
        for j in range(len(snap)):
            tid, xy, r = int(snap.track_ids[j]), snap.positions_xy_m[j], float(snap.radii_m[j])
            markers.append(m.cylinder(ns, tid, xy, r, group="tracks", rgba=(0.44, 0.28, 0.91, 0.8)))
            if j < len(cov):
                w, v = np.linalg.eigh(cov[j])
                a, b = 4.0 * np.sqrt(np.maximum(w, 1e-12))  # 2-sigma, as diameters
                markers.append(m.cylinder(ns, tid, xy, r, group="track_uncertainty", kind=2,
                                          scale=(float(b), float(a), 0.02),
                                          yaw=math.atan2(v[1, 1], v[0, 1]) - math.pi / 2,
                                          rgba=(0.44, 0.28, 0.91, 0.35)))
        put("/tracks", ns, T["visualization_msgs/msg/MarkerArray"](markers=markers))
        put("/local_map", ns, _marks_grid(m, grid, np.asarray(pl.marks[i]).reshape(-1, 2), ns))


def _marks_grid(m: _Msgs, grid: GridMap, marks: np.ndarray, ns: int):
    """An OccupancyGrid of the marked cells cut to their bounding box (one free cell: none)."""
    if len(marks):
        r0, c0 = marks.min(axis=0)
        r1, c1 = marks.max(axis=0)
    else:
        r0 = c0 = r1 = c1 = 0
    sub = np.zeros((int(r1 - r0 + 1), int(c1 - c0 + 1)), dtype=bool)
    if len(marks):
        sub[marks[:, 0] - r0, marks[:, 1] - c0] = True
    res = grid.resolution_m
    x0 = grid.origin_xy_m[0] + c0 * res
    y0 = grid.origin_xy_m[1] + (grid.rows - 1 - r1) * res  # the bottom row of the box
    piece = GridMap(sub, res, (float(x0), float(y0)))
    T = m.T
    info = T["nav_msgs/msg/MapMetaData"](map_load_time=m.time(ns), resolution=float(res),
                                          width=int(piece.cols), height=int(piece.rows),
                                          origin=m.pose(x0, y0, 0.0))
    return T[OCCUPANCY_GRID](header=m.header(ns, "map"), info=info, data=occupancy_grid_data(piece))


def _open(path: str | os.PathLike):
    require("rosbags", "ros", "reading ROS 2 bags")
    from rosbags.highlevel import AnyReader

    p = Path(path)
    if not p.exists():
        raise MapFormatError(p, "no such bag (a rosbag2 folder or an .mcap file)")
    try:
        reader = AnyReader([p])
        reader.open()
    except Exception as exc:  # rosbags raises several kinds for a file that is not a bag
        raise MapFormatError(p, f"not a readable ROS 2 bag: {exc}") from None
    return reader


def read_bag(path: str | os.PathLike, topics=None) -> dict[str, list[tuple[int, Any]]]:
    """Every message of a bag, deserialised: ``{topic: [(stamp_ns, message), ...]}`` in log order.

    Parameters
    ----------
    path : path-like
        A rosbag2 folder or an ``.mcap`` file.
    topics : iterable of str, optional
        Only these topics (each must exist).

    Returns
    -------
    dict

    Raises
    ------
    homenav.errors.MapFormatError
        Not a bag, or a requested topic is not in it (the message names the topic).
    """
    reader = _open(path)
    try:
        present = {c.topic for c in reader.connections}
        want = present if topics is None else set(topics)
        missing = sorted(want - present)
        if missing:
            raise MapFormatError(
                path, f"no topic {', '.join(missing)} in the bag; topics: {', '.join(sorted(present))}"
            )
        conns = [c for c in reader.connections if c.topic in want]
        out: dict[str, list[tuple[int, Any]]] = {t: [] for t in sorted(want)}
        for conn, stamp, raw in reader.messages(connections=conns):
            out[conn.topic].append((int(stamp), reader.deserialize(raw, conn.msgtype)))
        return out
    finally:
        reader.close()


def read_bag_map(
    path: str | os.PathLike, topic: str | None = None, unknown: str = "occupied", name: str | None = None
) -> GridMap:
    """A :class:`GridMap` from the (last) nav_msgs/OccupancyGrid of a bag.

    Parameters
    ----------
    path : path-like
        A rosbag2 folder or an ``.mcap`` file.
    topic : str, optional
        The topic (default: the only OccupancyGrid topic, ``/map`` when there are several).
    unknown : {"occupied", "free"}
        What a cell of value -1 becomes.
    name : str, optional
        The grid's name (default: the bag's name).

    Returns
    -------
    GridMap
        Its resolution (float32 in the message, rounded to 7 significant digits) and origin are the
        message's; the origin's rotation must be zero.

    Raises
    ------
    homenav.errors.MapFormatError
        No OccupancyGrid topic, ``topic`` missing or of another type, an empty topic, a rotated
        origin or data of the wrong size (each message names the topic).
    """
    if unknown not in ("occupied", "free"):
        raise InvalidParameterError(f"unknown must be 'occupied' or 'free', got {unknown!r}")
    reader = _open(path)
    try:
        types = {c.topic: c.msgtype for c in reader.connections}
        grids = sorted(t for t, ty in types.items() if ty == OCCUPANCY_GRID)
        if topic is None:
            if not grids:
                raise MapFormatError(
                    path,
                    f"no {OCCUPANCY_GRID} topic in the bag; topics: "
                    + ", ".join(f"{t} ({ty})" for t, ty in sorted(types.items())),
                )
            topic = grids[0] if len(grids) == 1 else ("/map" if "/map" in grids else grids[0])
        elif topic not in types:
            raise MapFormatError(
                path, f"no topic {topic} in the bag; {OCCUPANCY_GRID} topics: {', '.join(grids) or 'none'}"
            )
        elif types[topic] != OCCUPANCY_GRID:
            raise MapFormatError(path, f"topic {topic} is {types[topic]}, not {OCCUPANCY_GRID}")
        conns = [c for c in reader.connections if c.topic == topic]
        last = None
        for conn, _, raw in reader.messages(connections=conns):
            last = reader.deserialize(raw, conn.msgtype)
        if last is None:
            raise MapFormatError(path, f"topic {topic} has no message")
    finally:
        reader.close()
    info = last.info
    h, w = int(info.height), int(info.width)
    data = np.asarray(last.data, dtype=np.int16)
    if h < 1 or w < 1 or data.size != h * w:
        raise MapFormatError(path, f"topic {topic}: {data.size} cells for a {w} x {h} (width x height) grid")
    q = info.origin.orientation
    if abs(q.z) > 1e-9 or abs(q.x) > 1e-9 or abs(q.y) > 1e-9:
        raise MapFormatError(path, f"topic {topic}: a rotated map origin is not supported")
    cells = data.reshape(h, w)[::-1]
    occ = cells >= 65
    if unknown == "occupied":
        occ |= cells < 0
    res = float(f"{float(info.resolution):.7g}")
    return GridMap(
        occ,
        res,
        (float(info.origin.position.x), float(info.origin.position.y)),
        Path(path).stem if name is None else name,
        cells < 0,
    )
