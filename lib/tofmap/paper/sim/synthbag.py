"""A synthetic Pioneer 3-DX bag, recorded as the p2os driver records a real run.

No p2os bag of a real robot ships with this project, so the tests and notebook 10 make one:
a Pioneer 3-DX drives a loop in a room with a cabinet, its front ring of 8 sonars (ARIA's
``p3dx.p`` mountings, `tofmap.io.robots`) simulated by the project's physical sonar model
(`tofmap.paper.sim.sonar.simulate`), a Hokuyo-like laser on ``/scan`` (`tofmap.paper.sim.laser.scan`), and
the driver's own habits:

- the firmware fires one sonar every 40 ms, in turn [lit: Pioneer 3 Operations Manual, each
  sonar array fires at 25 Hz], and each 100 ms server information packet carries the values
  fired since the last one; p2os publishes the whole array every cycle (``/sonar``,
  ``p2os_msgs/SonarArray``, its definition stored in the bag), so most values are stale
  repeats of the transducer's previous value (p2os ``sip.cpp``);
- ranges in whole millimetres (the firmware's unit), 5.0 m when no echo came back;
- ``/pose`` (``nav_msgs/Odometry``) at 10 Hz, and ``/tf_static`` with the laser's mounting
  (``base_link`` -> ``laser``), as a launch file's static transform publisher gives it; a
  bag recorded without that launch file has none (``tf_static=False``);
- optionally, the laser's timestamps late against the odometry by a known ``laser_delay``
  (s): a laser driver that stamps a scan when its last byte arrives, not when it was taken,
  so that the scan taken at t carries the stamp t + laser_delay (what ``tofmap bag2laser``
  estimates and corrects).

The laser is modelled on a Hokuyo URG-04LX [lit: its data sheet: 240 deg, 0.36 deg steps,
0.02-5.6 m, 10 Hz, +-1 cm to 1 m and 1 % of range beyond]. Poses are exact (no odometry error), so what the criteria
measure is the mapping error alone.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ...readings import wrap

#: The p2os SonarArray message, as p2os_msgs defines it.
SONAR_ARRAY = "p2os_msgs/msg/SonarArray"
SONAR_ARRAY_MSG = "Header header\nint32 ranges_count\nfloat64[] ranges\n"
#: The room (painted walls, 5 x 3.5 m) and a metal cabinet standing in it.
SCENE = [
    {"kind": "polyline", "closed": True, "material": "painted_wall", "name": "room",
     "points": [(0.0, 0.0), (5.0, 0.0), (5.0, 3.5), (0.0, 3.5)]},
    {"kind": "polyline", "closed": True, "material": "metal", "name": "cabinet",
     "points": [(2.2, 1.55), (2.8, 1.55), (2.8, 1.95), (2.2, 1.95)]},
]
#: The loop the robot drives (m), at `SPEED` m/s, turning in place at `TURN_RATE` rad/s.
WAYPOINTS = [(1.0, 0.8), (4.0, 0.8), (4.0, 2.7), (1.0, 2.7), (1.0, 0.8)]
SPEED, TURN_RATE = 0.25, np.radians(45.0)
#: Firing period of one sonar (s), the driver's cycle (s), the start of the clock (s).
FIRE_PERIOD, CYCLE, T0 = 0.04, 0.1, 1_700_000_000.0
#: The laser's mounting on the robot (m, m, rad): on the top plate, 18 cm ahead of the centre.
LASER_MOUNT = (0.18, 0.0, 0.0)


def _laser_params():
    from .laser import LaserParams

    # the simulator's range noise grows as r^2 (triangulation): 2 mm at 1 m gives 5 cm, the
    # data sheet's 1 % of range, at 5 m
    return LaserParams(fov_deg=240.0, step_deg=0.36, r_max=5.6, r_min=0.02, sigma_1m=0.002)


def trajectory(dt: float = 0.02):
    """(t, poses (n, 3)) of the loop: straight legs at `SPEED`, turns in place at `TURN_RATE`."""
    poses = []
    w = np.asarray(WAYPOINTS, float)
    heading = np.arctan2(*(w[1] - w[0])[::-1])
    for a, b in zip(w[:-1], w[1:]):
        goal = np.arctan2(*(b - a)[::-1])
        turn = float(wrap(goal - heading))
        n = int(np.ceil(abs(turn) / (TURN_RATE * dt)))
        poses += [(a[0], a[1], heading + turn * k / n) for k in range(n)]
        heading = heading + turn
        n = int(np.ceil(np.linalg.norm(b - a) / (SPEED * dt)))
        poses += [(*(a + (b - a) * k / n), heading) for k in range(n)]
    poses = np.array(poses)
    return np.arange(len(poses)) * dt, poses


def simulate_run(seed: int = 0, duration: float | None = None, laser_mount=LASER_MOUNT):
    """The run's recorded streams: a dict of ``poses`` (t, x, y, theta at 10 Hz), ``sonar``
    (t, (8,) ranges per cycle, m), ``fresh`` ((n, 8) bool, the values fired in that cycle),
    ``scans`` (t, ranges per scan, taken at t) and the laser's parameters; the laser sits at
    `laser_mount` (x, y, angle in the robot frame, m, m, rad)."""
    from ...io.robots import robot
    from .laser import scan
    from .robot import Firings
    from .scene import Scene
    from .sonar import SonarParams, simulate

    rng = np.random.default_rng(seed)
    scene = Scene.from_spec(SCENE)
    t, poses = trajectory()
    if duration is not None:
        keep = t <= duration
        t, poses = t[keep], poses[keep]
    mounts = robot("pioneer3dx").table()[["x", "y", "angle"]].to_numpy()
    # one firing every 40 ms, sonars in turn, at the pose of that instant
    t_fire = np.arange(0.0, t[-1], FIRE_PERIOD)
    k = np.rint(t_fire / (t[1] - t[0])).astype(int)
    sid = np.arange(len(t_fire)) % len(mounts)
    p, m = poses[k], mounts[sid]
    c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
    xy = p[:, :2] + np.column_stack([c * m[:, 0] - s * m[:, 1], s * m[:, 0] + c * m[:, 1]])
    params = SonarParams(r_max=5.0)  # the Pioneer reports 0-5000 mm
    readings = simulate(scene, Firings(xy, p[:, 2] + m[:, 2], k, sid), rng, params)
    r_mm = np.round(readings.range * 1000.0) / 1000.0  # whole millimetres, as the firmware
    # the driver's array: each cycle carries the values fired since the last one
    cycles = np.arange(CYCLE, t[-1], CYCLE)
    current = np.full(len(mounts), params.r_max)
    sonar, fresh, j = [], [], 0
    for tc in cycles:
        new = np.zeros(len(mounts), bool)
        while j < len(t_fire) and t_fire[j] < tc:
            current[sid[j]], new[sid[j]] = r_mm[j], True
            j += 1
        sonar.append(current.copy())
        fresh.append(new)
    kc = np.rint(cycles / (t[1] - t[0])).astype(int)
    lp = _laser_params()
    lm = np.asarray(laser_mount, dtype=float)
    cp = poses[kc]
    c, s = np.cos(cp[:, 2]), np.sin(cp[:, 2])
    laser = np.column_stack([cp[:, 0] + c * lm[0] - s * lm[1], cp[:, 1] + s * lm[0] + c * lm[1],
                             cp[:, 2] + lm[2]])
    pts, pid = scan(scene, laser, rng, lp)
    angles = lp.angles()
    ranges = np.full((len(cycles), len(angles)), np.inf)
    rel = np.arctan2(pts[:, 1] - laser[pid, 1], pts[:, 0] - laser[pid, 0]) - laser[pid, 2]
    beam = np.rint((wrap(rel) - angles[0]) / (angles[1] - angles[0]))
    ranges[pid, beam.astype(int)] = np.hypot(*(pts - laser[pid, :2]).T)
    return {"poses": (T0 + cycles, cp), "sonar": (T0 + cycles, np.array(sonar)),
            "fresh": np.array(fresh), "scans": (T0 + cycles, ranges), "laser": lp,
            "readings": readings}


def write_pioneer_bag(path, seed: int = 0, duration: float | None = None, ros2: bool = False, *,
                      laser_delay: float = 0.0, tf_static: bool = True, laser_mount=LASER_MOUNT):
    """Write the run as a ROS 1 bag (``path``, a .bag file) or a ROS 2 bag (a folder):
    ``/sonar`` (p2os_msgs/SonarArray), ``/pose`` (nav_msgs/Odometry), ``/scan``
    (sensor_msgs/LaserScan) and, with `tf_static`, ``/tf_static`` holding `laser_mount`.
    Every scan is stamped (and recorded) `laser_delay` seconds after it was taken. Returns
    `path`.

    Examples
    --------
    >>> import tempfile
    >>> from tofmap.io import laserscan
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     bag = write_pioneer_bag(Path(tmp) / "p.bag", duration=3.0, tf_static=False)
    ...     laserscan.read_laser_bag(bag, mount=LASER_MOUNT)[0].shape[1]
    2
    """
    from ...io.bagexample import writer_for
    from ...io.files import need

    need("rosbags", path)
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    run = simulate_run(seed, duration, laser_mount)
    ts = get_typestore(Stores.ROS2_HUMBLE if ros2 else Stores.ROS1_NOETIC)
    ts.register(get_types_from_msg(SONAR_ARRAY_MSG, SONAR_ARRAY))
    if "tf2_msgs/msg/TFMessage" not in ts.fielddefs:  # the ROS 1 store lacks it
        ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms",
                                       "tf2_msgs/msg/TFMessage"))
    T = ts.types
    lp = run["laser"]

    def header(t, frame):
        sec = int(t)
        kw = {} if ros2 else {"seq": 0}
        return T["std_msgs/msg/Header"](**kw, stamp=T["builtin_interfaces/msg/Time"](
            sec=sec, nanosec=int(round((t - sec) * 1e9)) % 1_000_000_000), frame_id=frame)

    def quat(yaw):
        return T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=float(np.sin(yaw / 2)),
                                                 w=float(np.cos(yaw / 2)))

    vec = T["geometry_msgs/msg/Vector3"]
    path = Path(path)
    writer, ser = writer_for(path, ros2, ts)
    with writer:
        topics = [("pose", "/pose", "nav_msgs/msg/Odometry"), ("sonar", "/sonar", SONAR_ARRAY),
                  ("scan", "/scan", "sensor_msgs/msg/LaserScan")]
        if tf_static:
            topics.insert(0, ("tf", "/tf_static", "tf2_msgs/msg/TFMessage"))
        conn = {name: writer.add_connection(topic, kind, typestore=ts) for name, topic, kind in topics}
        t0 = run["poses"][0][0]
        if tf_static:
            mount = T["geometry_msgs/msg/TransformStamped"](
                header=header(t0, "base_link"), child_frame_id="laser",
                transform=T["geometry_msgs/msg/Transform"](
                    translation=vec(x=float(laser_mount[0]), y=float(laser_mount[1]), z=0.3),
                    rotation=quat(float(laser_mount[2]))))
            msg = T["tf2_msgs/msg/TFMessage"](transforms=[mount])
            writer.write(conn["tf"], int(t0 * 1e9), ser(msg, msg.__msgtype__))
        zero = T["geometry_msgs/msg/Twist"](linear=vec(x=0.0, y=0.0, z=0.0), angular=vec(x=0.0, y=0.0, z=0.0))
        for (t, pose), (_, ranges), (_, beams) in zip(zip(*run["poses"]), zip(*run["sonar"]),
                                                      zip(*run["scans"])):
            ns = int(round(t * 1e9))
            odom = T["nav_msgs/msg/Odometry"](
                header=header(t, "odom"), child_frame_id="base_link",
                pose=T["geometry_msgs/msg/PoseWithCovariance"](
                    pose=T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](
                        x=float(pose[0]), y=float(pose[1]), z=0.0), orientation=quat(pose[2])),
                    covariance=np.zeros(36)),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=zero, covariance=np.zeros(36)))
            sonar = T[SONAR_ARRAY](header=header(t, "base_link"), ranges_count=len(ranges),
                                   ranges=np.asarray(ranges, dtype=np.float64))
            angles = lp.angles()
            laser = T["sensor_msgs/msg/LaserScan"](
                header=header(t + laser_delay, "laser"), angle_min=float(angles[0]),
                angle_max=float(angles[-1]), angle_increment=float(angles[1] - angles[0]),
                time_increment=0.0, scan_time=CYCLE, range_min=lp.r_min, range_max=lp.r_max,
                ranges=np.asarray(beams, dtype=np.float32), intensities=np.zeros(0, np.float32))
            for name, m in (("pose", odom), ("sonar", sonar)):
                writer.write(conn[name], ns, ser(m, m.__msgtype__))
            writer.write(conn["scan"], int(round((t + laser_delay) * 1e9)), ser(laser, laser.__msgtype__))
    return path


__all__ = ["SCENE", "WAYPOINTS", "LASER_MOUNT", "SONAR_ARRAY", "SONAR_ARRAY_MSG", "trajectory",
           "simulate_run", "write_pioneer_bag"]
