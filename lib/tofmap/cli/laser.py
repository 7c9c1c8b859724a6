"""`tofmap bag2laser BAG --out REF.csv`: a ROS bag's laser scans -> the reference point map."""
from __future__ import annotations

from pathlib import Path

from ..validation import brief
from .common import (EXIT_OK, FORMATTER, UsageError, add_limit_options, add_quiet_option, input_files,
                     naming, note)

HELP = """\
Turn a bag's sensor_msgs/LaserScan messages, the robot's poses and the laser's mounting
(--laser-mount, else /tf or /tf_static, else the --robot preset's documented one, said on
stderr) into the reference point map the criteria compare with (x, y in metres, one point
per beam that hit something: ranges at or beyond the scan's range_max, inf and NaN are
dropped). Beside it, REF_view.csv records the laser's pose and field of view at each scan,
for `tofmap compare --crop`. Needs the 'files' extra.

Laser timing: a laser driver may stamp its scans late against the odometry; the walls then
smear as the robot turns. The offset that makes the map sharpest (fewest occupied 1 cm
cells, searched from -0.2 to 0.2 s in 5 ms steps and refined) is estimated and reported on
stderr, and applied only when it is clearly better than none (fewer cells by more than 3
times the count's own noise; docs/file_formats.md). --laser-delay SECONDS sets it (0: none).

examples:
  tofmap bag2laser pioneer.bag --robot pioneer3dx --out laser.csv
  tofmap bag2laser run.bag --scan /scan --odom /pose --laser-mount 0.018,0,0 --out laser.csv
  tofmap bag2laser run.bag --laser-mount 0.018,0,0 --laser-delay 0.07 --out laser.csv
"""


def add_parser(sub) -> None:
    from ..io.robots import ROBOTS

    b = sub.add_parser("bag2laser", help="ROS bag laser scans -> reference map (needs 'files')",
                       description=HELP, formatter_class=FORMATTER)
    b.add_argument("bag", metavar="BAG", help="a ROS 1 .bag file or a ROS 2 bag folder")
    b.add_argument("--out", required=True, metavar="REF.csv", help="the reference map to write")
    b.add_argument("--scan", metavar="TOPIC", help="the LaserScan topic")
    b.add_argument("--odom", metavar="TOPIC", help="the pose topic")
    b.add_argument("--laser-mount", metavar="X,Y,ANGLE",
                   help="the laser's mounting in the robot frame (m, m, rad), if /tf lacks it")
    b.add_argument("--robot", choices=ROBOTS, help="a robot preset: its documented laser "
                   "mounting, used when the bag's /tf has none (docs/file_formats.md)")
    b.add_argument("--laser-delay", metavar="SECONDS", help="how late the laser's stamps are "
                   "against the odometry, s (default: estimated, applied when clearly better)")
    b.add_argument("--base-frame", metavar="FRAME", help="the robot's frame in /tf")
    add_limit_options(b, bags=True)
    add_quiet_option(b)
    b.set_defaults(run=run)


def run(args) -> int:
    import numpy as np

    from ..io import laserscan
    from ..io.files import shown

    out = Path(args.out)
    inputs = input_files(args.bag)
    plan = laserscan.reference_outputs(out, inputs=inputs).check()  # before reading the bag
    mount = None
    if args.laser_mount:
        try:
            mount = tuple(float(v) for v in args.laser_mount.split(","))
        except ValueError:
            mount = ()
        if len(mount) != 3 or not np.isfinite(mount).all():
            raise UsageError(f"--laser-mount: expected X,Y,ANGLE (m, m, rad), got "
                             f"{brief(args.laser_mount)}")
        if abs(mount[2]) > 2 * np.pi or max(abs(mount[0]), abs(mount[1])) > 2.0:
            raise UsageError(f"--laser-mount: {brief(args.laser_mount)} is not in metres and radians")
    delay = None
    if args.laser_delay is not None:
        try:
            delay = float(args.laser_delay)
        except ValueError:
            delay = np.nan
        if not (np.isfinite(delay) and abs(delay) <= 10.0):
            raise UsageError(f"--laser-delay: expected seconds (a number within +-10), got "
                             f"{brief(args.laser_delay)}")
    preset = preset_robot = None
    if args.robot:
        from ..io.robots import robot

        preset_robot = robot(args.robot)
        preset = preset_robot.laser()
        if preset is None:
            raise UsageError(f"--robot: the preset {args.robot} documents no laser mounting; give "
                             "--laser-mount X,Y,ANGLE")
    with naming(args.bag):
        points, view, report = laserscan.read_laser_bag(args.bag, args.scan, args.odom, mount,
                                                        args.base_frame, preset_mount=preset,
                                                        delay=delay)
    name = shown(args.bag)
    if report["preset"]:
        x, y, a = preset[0]
        note(f"{name}: no laser mounting in /tf: the {args.robot} preset's is used, x {x:g} m, "
             f"y {y:g} m, angle {a:g} rad ({preset_robot.laser_source})")
    est = report["delay"]
    if isinstance(est, float):
        note(f"{name}: laser stamps taken as {est * 1000:.1f} ms late against the odometry "
             "(--laser-delay)")
    elif est.accepted:
        note(f"{name}: the laser's stamps run {est.delay * 1000:.1f} ms late against the odometry "
             f"(the sharpest map: {est.cells_best:.0f} occupied 1 cm cells against "
             f"{est.cells_zero:.0f} with no offset): applied (--laser-delay 0 not to)")
    else:
        note(f"{name}: laser timing: the sharpest map lies at {est.delay * 1000:.1f} ms, not "
             f"clearly better than none ({est.why}): no offset applied (--laser-delay sets one)")
    if report["dropped_scans"]:
        n = report["dropped_scans"]
        note(f"{name}: {n} scan{'s' if n != 1 else ''} outside the pose times "
             f"{'were' if n != 1 else 'was'} dropped")
    plan.check()
    laserscan.write_reference(out, points, view, inputs=inputs)
    applied = est if isinstance(est, float) else est.applied
    print(shown(f"{len(points)} laser points from {report['scans']} scans (mounting: "
                f"{report['mount']}; laser delay {applied * 1000:.1f} ms) -> {out}, view -> "
                f"{laserscan.view_path(out)}"))
    return EXIT_OK
