"""`tofmap bag2log BAG ...`: a ROS bag's sonar and pose topics -> the sonar log format."""
from __future__ import annotations

from pathlib import Path

from ..validation import brief
from .common import (EXIT_OK, FORMATTER, UsageError, add_limit_options, add_quiet_option,
                     add_repeat_options, input_files, naming, note)

HELP = """\
Convert a ROS 1 or ROS 2 bag's sonar and pose topics into the documented sonar log, for
`tofmap map` and `tofmap compare --method`. Sonar: sensor_msgs/Range (one topic per
transducer), p2os_msgs/SonarArray or any message with a ranges array (one transducer per
element), sensor_msgs/PointCloud(2) (one point per transducer). Poses: nav_msgs/Odometry,
geometry_msgs/PoseStamped or PoseWithCovarianceStamped. With no topic named, the bag's
candidates are listed and the obvious one is taken (--list shows them). Mountings: --robot
(a preset, with its beam width, no-echo value and driver habits), --mountings FILE, --mount,
or the bag's /tf for Range topics. Values a driver republishes unchanged are marked to be
dropped (drop_repeats in the log; --keep-repeats keeps them). Needs the 'files' extra.

examples:
  tofmap bag2log pioneer.bag --robot pioneer3dx --out run.yaml
  tofmap bag2log run.bag --odom /odom --range /sonar_0=0 --range /sonar_1=1 \\
      --mount 0=0.2,0.05,0.3927 --mount 1=0.2,-0.05,-0.3927 --out run.yaml
  tofmap bag2log run.bag --mountings ring.csv --angle-unit deg --out run.yaml
"""


def add_parser(sub) -> None:
    from ..io.robots import ROBOTS

    b = sub.add_parser("bag2log", help="ROS bag -> sonar log (needs the 'files' extra)",
                       description=HELP, formatter_class=FORMATTER)
    b.add_argument("bag", metavar="BAG", help="a ROS 1 .bag file or a ROS 2 bag folder")
    b.add_argument("--out", metavar="LOG.yaml", help="the log manifest to write")
    b.add_argument("--list", action="store_true", help="list the bag's topics and exit")
    b.add_argument("--robot", choices=ROBOTS, help="a robot preset: mountings, theta0, no-echo "
                   "value, republishing (docs/file_formats.md)")
    b.add_argument("--mountings", metavar="FILE", help="CSV sensor_id, x_m, y_m, angle")
    b.add_argument("--angle-unit", choices=("rad", "deg"), default="rad",
                   help="unit of the angles of --mountings and --mount (default rad)")
    b.add_argument("--mount", action="append", default=[], metavar="ID=X,Y,ANGLE",
                   help="a transducer's mounting in the robot frame (m, m, angle), repeatable")
    b.add_argument("--sonar", metavar="TOPIC", help="the sonar topic (SonarArray, ranges array, "
                   "PointCloud)")
    b.add_argument("--range", dest="ranges", action="append", default=[], metavar="TOPIC=ID",
                   help="a sensor_msgs/Range topic and its sensor id, repeatable")
    b.add_argument("--odom", metavar="TOPIC", help="the pose topic")
    b.add_argument("--base-frame", metavar="FRAME", help="the robot's frame in /tf (default: the "
                   "odometry's child frame, or base_link)")
    add_repeat_options(b, "drop them even when the driver does not seem to republish",
                       "keep values the driver republishes unchanged")
    add_limit_options(b, bags=True)
    add_quiet_option(b)
    b.set_defaults(run=run)


def parse_mounts(specs, angle_unit: str):
    """{id: (x, y, angle rad)} from --mount ID=X,Y,ANGLE options, checked for units."""
    import numpy as np
    import pandas as pd

    from ..io.robots import check_mountings

    rows = []
    for spec in specs:
        ident, sep, rest = spec.partition("=")
        try:
            x, y, a = (float(v) for v in rest.split(","))
            rows.append((int(ident), x, y, np.radians(a) if angle_unit == "deg" else a))
        except ValueError:
            raise UsageError(f"--mount: expected ID=X,Y,ANGLE (m, m, {angle_unit}), got "
                             f"{brief(spec)}") from None
    return check_mountings(pd.DataFrame(rows, columns=["sensor_id", "x", "y", "angle"]), "--mount")


def _range_topics(specs):
    topics = {}
    for spec in specs:
        topic, sep, ident = spec.rpartition("=")
        try:
            topics[topic] = int(ident)
        except ValueError:
            topic = ""
        if not sep or not topic:
            raise UsageError(f"--range: expected TOPIC=ID (an integer id), got {brief(spec)}")
    return topics or None


def list_topics(path) -> None:
    """Print every topic of the bag, its type, message count and kind; names read from the
    bag are printed escaped, and every error names the bag."""
    from ..io.files import shown
    from ..io.rosbag import bag_topics, open_bag

    with naming(path), open_bag(path) as reader:
        topics = bag_topics(reader)
    for t in topics:
        print(f"{shown(t.topic):<32} {shown(t.msgtype):<40} {t.count:>8}  {t.kind}")


def run(args) -> int:
    from ..io import robots, rosbag, sonarlog
    from ..io.files import shown

    if args.list:
        list_topics(args.bag)
        return EXIT_OK
    if not args.out:
        raise UsageError("--out: name the log manifest to write (LOG.yaml), or give --list")
    out = Path(args.out)
    inputs = input_files(args.bag, args.mountings)
    plan = sonarlog.log_outputs(out, inputs=inputs).check()  # before reading the bag
    given = [g for g in ("robot", "mountings", "mount") if getattr(args, g)]
    if len(given) > 1 and "robot" not in given:
        raise UsageError("--mountings and --mount: give one of them")
    mountings = None
    if args.mountings:
        mountings = robots.read_mountings(args.mountings, args.angle_unit)
    elif args.mount:
        mountings = parse_mounts(args.mount, args.angle_unit)
    preset = robots.robot(args.robot) if args.robot else None
    keep = True if args.keep_repeats else False if args.drop_repeats else None
    with naming(args.bag):
        log, report = rosbag.read_sonar_bag(args.bag, _range_topics(args.ranges), args.odom,
                                            mountings, sonar_topic=args.sonar, robot=preset,
                                            base_frame=args.base_frame, keep_repeats=keep)
        # the bag's values checked under its own name, before the log's are under the log's
        sonarlog.check_tables(log.poses, log.mountings, log.ranges, shown(args.bag))
    for text in report["notes"]:
        note(text)
    if report["negative"]:
        note(f"{shown(args.bag)}: dropped {report['negative']} negative ranges (invalid readings)")
    share, drop = report["repeat_share"], log.options["drop_repeats"]
    if drop:
        why = f"the {preset.name} driver republishes stale values" if preset and keep is None \
            else "--drop-repeats" if keep is False else "the driver seems to republish stale values"
        note(f"{shown(args.bag)}: {share:.0%} of the readings repeat their transducer's previous value "
             f"({why}): the log says drop_repeats: true (--keep-repeats keeps them)")
    elif share > rosbag.REPEAT_SHARE:
        why = "--keep-repeats" if keep else (f"the {preset.name} driver does not republish stale "
                                             "values; --drop-repeats drops them")
        note(f"{shown(args.bag)}: {share:.0%} of the readings repeat their transducer's previous value; "
             f"kept ({why})")
    plan.check()
    sonarlog.write_log(out, log.poses, log.mountings, log.ranges, log.max_range, inputs=inputs,
                       **log.options)
    no_echo = "" if log.max_range is None else f", no echo at >= {log.max_range:g} m"
    print(shown(f"{len(log.ranges)} readings of {log.ranges['sensor_id'].nunique()} transducers "
                f"({report['mountings']}{no_echo}), {len(log.poses)} poses -> {out}"))
    return EXIT_OK
