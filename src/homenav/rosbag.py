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

Step ``k`` is stamped ``start_time_ns + k dt`` (``dt`` the control period). Unknown cells: a
:class:`~homenav.maps.GridMap` holds occupied/free only today, so ``/map`` has no -1; the one hook
is :func:`occupancy_grid_data`, which writes -1 where a grid carries an ``unknown`` boolean mask
(a tri-state grid is planned, with ROS-exact map reading).

:func:`read_bag_map` reads a :class:`~homenav.maps.GridMap` from a bag's OccupancyGrid (the last
message of the topic): value >= 65 occupied (map_server's ``occupied_thresh`` 0.65), -1 unknown
(occupied by default), else free.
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

    100 occupied, 0 free, and -1 where ``grid`` has an ``unknown`` mask (the hook for tri-state
    grids; a plain GridMap has none, so no -1 today).

    Examples
    --------
    >>> occ = np.array([[True, False], [False, False]])        # row 0 is the top
    >>> occupancy_grid_data(GridMap(occ, 0.5)).tolist()         # ROS starts at the bottom row
    [0, 0, 100, 0]
    """
    occ = np.asarray(grid.occupied)[::-1]
    data = np.where(occ, 100, 0).astype(np.int8)
    unknown = getattr(grid, "unknown", None)
    if unknown is not None:
        data[np.asarray(unknown, dtype=bool)[::-1]] = -1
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

    def cylinder(self, ns: int, marker_id: int, xy, radius_m: float):
        """A mover as a CYLINDER marker (the fields a distribution's Marker has, all set)."""
        T = self.T
        cls = T["visualization_msgs/msg/Marker"]
        kw: dict[str, Any] = dict(
            header=self.header(ns, "map"),
            ns="movers",
            id=int(marker_id),
            type=3,
            action=0,
            pose=self.pose(xy[0], xy[1], 0.0),
            scale=self.vec(2 * radius_m, 2 * radius_m, 1.0),
            color=T["std_msgs/msg/ColorRGBA"](r=0.55, g=0.24, b=0.78, a=0.9),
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
                for topic, typ in BAG_TOPICS.items()
            }

            def put(topic: str, ns: int, msg) -> None:
                w.write(conns[topic], ns, ts.serialize_cdr(msg, BAG_TOPICS[topic]))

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
            traj = np.asarray(result.trajectory_xy_m, dtype=float)
            theta = np.append(log.theta_rad, result.final_state.theta_rad)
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
        if out.exists():
            shutil.rmtree(out)
        os.replace(tmp, out)
    finally:
        shutil.rmtree(tmp_root, ignore_errors=True)
    return out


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
    )
