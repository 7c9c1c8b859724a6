"""Files: map files (text, .npy, PLY, ROS map_server), real robots' sonar logs and ROS bags.

- `maps`: read and write point maps by extension (`read_map`, `write_map`), re-exported here;
- `text`: text tables, parsed fast and explained carefully when they are wrong;
- `ply`: PLY point clouds (ASCII and binary); `pcd`, `las`, `e57`: LiDAR clouds (PCD, LAS/LAZ,
  E57; the ``lidar`` extra); `chunks`: any map as chunks, for maps larger than memory;
- `rosmap`: ROS map_server occupancy maps (YAML + PGM/PNG);
- `sonarlog`: a robot's sonar log on disk (a YAML manifest and three tables); `sonartables`:
  the tables checked and turned into `Readings` (poses, transducer mountings, raw ranges);
- `robots`: mounting presets of common robots (Pioneer rings, the Nomad 200);
- `rosbag`, `bagmsgs`, `laserscan`: the same from a ROS 1 or ROS 2 bag, and the laser's
  reference map from its scans;
- `files`: what every reader and writer shares (regular files only, size limits, optional
  packages, checked and atomic writes); `lines`: text lines read with bounds; `yamlsafe`:
  YAML without Python objects or alias bombs; `baglimits`: a bag's files checked and its
  decompression bounded.

Every format is documented in docs/file_formats.md; every problem is one of the exception
types of `tofmap.validation`, with a message that starts with the file's name.
"""
from .files import (LIMITS, Limits, OutputPlan, atomic_path, limits, need, shown,
                    writable_target)
from .maps import (EXTENSIONS, FORMATS, format_for, output_plan, read_map, read_npy, read_ply,
                   read_text, write_map, write_npy, write_ply, write_text)
from .maps import read_e57, read_las, read_pcd, write_e57, write_las, write_pcd  # LiDAR clouds
from .rosmap import map_outputs, occupied_cells, read_pgm, read_ros_map, write_ros_map
from .yamlsafe import read_yaml

__all__ = ["FORMATS", "EXTENSIONS", "format_for", "read_map", "write_map", "output_plan",
           "read_text", "write_text", "read_npy", "write_npy", "read_ply", "write_ply", "read_pgm",
           "occupied_cells", "read_ros_map", "write_ros_map", "map_outputs", "atomic_path",
           "writable_target", "read_yaml", "LIMITS", "Limits", "limits", "need", "shown",
           "OutputPlan", "read_pcd", "write_pcd", "read_las", "write_las", "read_e57", "write_e57"]
