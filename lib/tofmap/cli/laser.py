"""`tofmap bag2laser BAG --out REF.csv`: a ROS bag's laser scans -> the reference point map."""
from __future__ import annotations

from pathlib import Path

from ..validation import brief
from .common import EXIT_OK, FORMATTER, UsageError, add_limit_options, input_files, naming, note

HELP = """\
Turn a bag's sensor_msgs/LaserScan messages, the robot's poses and the laser's mounting
(from /tf or /tf_static, else --laser-mount) into the reference point map the criteria
compare with (x, y in metres, one point per beam that hit something: ranges at or beyond the
scan's range_max, inf and NaN are dropped). Beside it, REF_view.csv records the laser's pose
and field of view at each scan, for `tofmap compare --crop`. Needs the 'files' extra.

examples:
  tofmap bag2laser pioneer.bag --out laser.csv
  tofmap bag2laser run.bag --scan /scan --odom /pose --laser-mount 0.018,0,0 --out laser.csv
"""


def add_parser(sub) -> None:
    b = sub.add_parser("bag2laser", help="ROS bag laser scans -> reference map (needs 'files')",
                       description=HELP, formatter_class=FORMATTER)
    b.add_argument("bag", metavar="BAG", help="a ROS 1 .bag file or a ROS 2 bag folder")
    b.add_argument("--out", required=True, metavar="REF.csv", help="the reference map to write")
    b.add_argument("--scan", metavar="TOPIC", help="the LaserScan topic")
    b.add_argument("--odom", metavar="TOPIC", help="the pose topic")
    b.add_argument("--laser-mount", metavar="X,Y,ANGLE",
                   help="the laser's mounting in the robot frame (m, m, rad), if /tf lacks it")
    b.add_argument("--base-frame", metavar="FRAME", help="the robot's frame in /tf")
    add_limit_options(b, bags=True)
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
    with naming(args.bag):
        points, view, report = laserscan.read_laser_bag(args.bag, args.scan, args.odom, mount,
                                                        args.base_frame)
    if report["dropped_scans"]:
        note(f"{shown(args.bag)}: {report['dropped_scans']} scans outside the pose times were "
             "dropped")
    plan.check()
    laserscan.write_reference(out, points, view, inputs=inputs)
    print(shown(f"{len(points)} laser points from {report['scans']} scans (mounting: "
                f"{report['mount']}) -> {out}, view -> {laserscan.view_path(out)}"))
    return EXIT_OK
