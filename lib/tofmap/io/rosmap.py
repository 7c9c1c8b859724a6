"""ROS map_server occupancy maps: a YAML (resolution, origin, thresholds) and a grey image
(PGM, or PNG by Pillow); the map points are the centres of the occupied cells, in metres.
"""
from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np

from ..grid import pixel_index
from ..validation import (FormatError, LimitError, OutputError, as_points, brief, clip, flag,
                          positive)
from .files import OutputPlan, check_limit, existing, need, read_bytes, shown
from .yamlsafe import read_yaml


def _pgm_tokens(data: bytes, count: int, pos: int):
    """`count` white-space separated header tokens of a PGM from byte `pos` (skips comments)."""
    tokens = []
    while len(tokens) < count:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if pos < len(data) and data[pos:pos + 1] == b"#":
            while pos < len(data) and data[pos:pos + 1] not in (b"\n", b"\r"):
                pos += 1
            continue
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace() and data[pos:pos + 1] != b"#":
            pos += 1
        if start == pos:
            break
        tokens.append(data[start:pos])
    return tokens, pos


def _pgm_int(token: bytes, what: str, path) -> int:
    if not token.isdigit() or len(token) > 9:
        raise FormatError(f"{shown(path)}: the PGM header's {what} is {shown(token.decode('latin-1'))!r}"
                          ", not a number up to 9 digits")
    return int(token)


def read_pgm(path) -> tuple[np.ndarray, int]:
    """A grey image from a PGM file (P5 binary or P2 ASCII): (rows, cols) array in its own
    dtype (uint8 for maxval < 256, else uint16) and maxval.

    See Also
    --------
    occupied_cells : which of its cells map_server counts as occupied.

    Examples
    --------
    An ASCII PGM, 3 wide and 2 high, with a comment in its header:

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = (Path(tmp) / "m.pgm").write_bytes(b"P2\\n# map\\n3 2\\n255\\n0 254 205\\n254 0 254\\n")
    ...     image, maxval = read_pgm(Path(tmp) / "m.pgm")
    >>> image.tolist(), image.dtype, maxval
    ([[0, 254, 205], [254, 0, 254]], dtype('uint8'), 255)
    """
    path = existing(path)
    data = read_bytes(path)
    if not data:
        raise FormatError(f"{shown(path)}: the file is empty")
    magic = data[:2]
    if magic not in (b"P5", b"P2"):
        raise FormatError(f"{shown(path)}: not a PGM image (magic {shown(magic)!r}, expected b'P5' or "
                          "b'P2')")
    tokens, pos = _pgm_tokens(data, 3, 2)
    if len(tokens) < 3:
        raise FormatError(f"{shown(path)}: the PGM header is incomplete")
    width, height, maxval = (_pgm_int(t, w, path) for t, w in zip(tokens, ("width", "height", "maxval")))
    if width < 1 or height < 1 or not 0 < maxval < 65536:
        raise FormatError(f"{shown(path)}: bad PGM header (width {width}, height {height}, maxval "
                          f"{maxval})")
    check_limit("pixels", width * height, path, f"the image's {width} x {height} pixels")
    dtype = np.dtype(np.uint16) if maxval > 255 else np.dtype(np.uint8)
    if magic == b"P5":
        raw = np.dtype(">u2") if maxval > 255 else np.dtype("u1")
        body = memoryview(data)[pos + 1:]  # exactly one white-space byte after maxval
        need_bytes = width * height * raw.itemsize
        if len(body) < need_bytes:
            raise FormatError(f"{shown(path)}: the PGM image is truncated ({len(body)} of "
                              f"{need_bytes} bytes)")
        img = np.frombuffer(body[:need_bytes], dtype=raw).reshape(height, width).astype(dtype)
    else:
        words = data[pos:].split(maxsplit=width * height)[: width * height]
        if len(words) < width * height:
            raise FormatError(f"{shown(path)}: the PGM image is truncated ({len(words)} of "
                              f"{width * height} pixels)")
        try:
            img = np.array(words, dtype=np.int64).reshape(height, width)
        except (ValueError, OverflowError):  # a word that is no number, or 20 digits long
            bad = next(w for w in words if not w.isdigit() or len(w) > 18)
            raise FormatError(f"{shown(path)}: the ASCII PGM holds the pixel value "
                              f"{shown(bad[:24].decode('latin-1'))!r}, not a number up to maxval "
                              f"{maxval}") from None
        if img.size and (img.max() > maxval or img.min() < 0):
            worst = int(img.max()) if img.max() > maxval else int(img.min())
            raise FormatError(f"{shown(path)}: the ASCII PGM holds the pixel value {worst}, outside "
                              f"0..{maxval} (its maxval)")
        img = img.astype(dtype)
    return img, maxval


#: The image formats map_server reads (SDL_image's) that Pillow decodes; others (DDS, ICNS,
#: PSD ...) are refused before a decoder runs.
IMAGE_FORMATS = ("PNG", "BMP", "GIF", "JPEG", "TIFF", "PPM", "TGA", "WEBP", "PCX", "XPM")


def _read_image(path) -> tuple[np.ndarray, int]:
    """A map image as grey levels in its own dtype (uint8 or uint16, never widened): PGM by
    our reader, other formats (`IMAGE_FORMATS`: PNG ...) by Pillow, with the size checked
    from the header before the pixels are decoded (``LIMITS.pixels`` replaces Pillow's bomb
    check); any failure of a decoder is a FormatError naming the image."""
    path = existing(path, "map image")
    if path.suffix.lower() == ".pgm":
        return read_pgm(path)
    from PIL import Image  # Pillow comes with matplotlib

    old = Image.MAX_IMAGE_PIXELS
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            Image.MAX_IMAGE_PIXELS = None
            with Image.open(path, formats=IMAGE_FORMATS) as im:
                width, height = im.size
                check_limit("pixels", width * height, path, f"the image's {width} x {height} pixels")
                if im.mode in ("I;16", "I;16B", "I;16L", "I;16N"):
                    arr = np.asarray(im).astype(np.uint16, copy=False)
                elif im.mode in ("I", "F"):
                    arr = np.asarray(im)
                    if arr.size and (arr.min() < 0 or arr.max() > 65535 or np.any(arr != np.round(arr))):
                        raise FormatError(f"{shown(path)}: the image holds values outside 0..65535")
                    arr = arr.astype(np.uint16)
                else:
                    arr = np.asarray(im if im.mode == "L" else im.convert("L"))
    except (FormatError, LimitError, MemoryError):
        raise
    except Exception as exc:  # noqa: BLE001 - a decoder of a crafted file may raise anything
        text = " ".join(str(exc).split()) or type(exc).__name__
        raise FormatError(f"{shown(path)}: not a readable image ({shown(clip(text))})") from None
    finally:
        Image.MAX_IMAGE_PIXELS = old
    if arr.dtype == np.uint8:
        return arr, 255
    return arr, 255 if arr.max(initial=0) <= 255 else 65535


def _ros_yaml(path) -> dict:
    path = existing(path)
    meta = read_yaml(path, "map_server YAML file")
    if meta.get("format") == "tofmap-sonar-log":
        raise FormatError(f"{shown(path)}: is a sonar log, not a map: give --method to map it first "
                          "(tofmap compare LOG REF --method directional), or map it with tofmap map")
    missing = [k for k in ("image", "resolution", "origin") if k not in meta]
    if missing:
        raise FormatError(f"{shown(path)}: the map YAML lacks {', '.join(missing)}")
    return meta


def _p_occupied(v, maxval: int, negate: bool, mode: str) -> np.ndarray:
    """map_server's occupancy probability of grey values `v` (float, exactly as it computes)."""
    v = np.asarray(v, dtype=float)
    if mode == "raw":
        return np.where(v <= 100, v / 100.0, -1.0)  # > 100 (e.g. 255) is "unknown"
    return v / maxval if negate else (maxval - v) / maxval


def occupied_cells(image, maxval: int = 255, occupied_thresh: float = 0.65, negate: bool = False,
                   mode: str = "trinary") -> np.ndarray:
    """Boolean mask of the occupied cells of a map_server image, as map_server decides it.

    With p = (maxval - v) / maxval (dark is occupied), or p = v / maxval when `negate`, a cell is
    occupied when p > occupied_thresh ("trinary" and "scale" modes); in "raw" mode the pixel
    value is the occupancy in percent (0..100), and occupied when v / 100 > occupied_thresh.
    An 8- or 16-bit image is thresholded through a table of its 256 or 65536 grey levels, so
    it is never widened to floats (a 16000 x 11000 map costs its own 176 MB, not 4 GB).

    See Also
    --------
    read_ros_map : the occupied cells' centres, in metres.

    Examples
    --------
    Black (0) is occupied, free (254) and map_server's "unknown" grey (205) are not; in "raw"
    mode the value is the occupancy in percent (255: unknown):

    >>> occupied_cells(np.array([[0, 254, 205], [254, 0, 254]], np.uint8)).tolist()
    [[True, False, False], [False, True, False]]
    >>> occupied_cells(np.array([[0, 100, 255]], np.uint8), mode="raw").tolist()
    [[False, True, False]]
    """
    img = np.asarray(image)
    if img.dtype in (np.uint8, np.uint16):
        levels = np.arange(np.iinfo(img.dtype).max + 1)
        table = _p_occupied(levels, maxval, negate, mode) > occupied_thresh
        return table[img]
    return _p_occupied(img, maxval, negate, mode) > occupied_thresh


def _fraction(meta, key, default, path) -> float:
    value = meta.get(key, default)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise FormatError(f"{shown(path)}: {key} must be a number, got {brief(value)}") from None
    if not 0.0 <= v <= 1.0:
        raise FormatError(f"{shown(path)}: {key} must lie in [0, 1], got {v!r}")
    return v


def read_ros_map(path) -> np.ndarray:
    """Occupied cells of a ROS map_server map as points (m): centres of the occupied cells.

    `path` is the map's YAML (``image, resolution, origin [x, y, yaw], occupied_thresh,
    negate, mode``) or its ``.pgm`` when a YAML of the same name sits beside it. The image's
    row 0 is the top of the map; `origin` is the pose of the lower-left corner of the
    lower-left cell, and `yaw` (often 0, and ignored by parts of ROS) rotates the grid about it.

    See Also
    --------
    write_ros_map : the other way.
    maps.read_map : reads it by the ``.yaml`` (or ``.pgm``) extension.

    Examples
    --------
    Two occupied cells of 5 cm, the grid's lower-left corner at (1, 2) m; image row 0 is the
    top of the map:

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = (Path(tmp) / "m.pgm").write_bytes(b"P2\\n3 2\\n255\\n0 254 205\\n254 0 254\\n")
    ...     _ = (Path(tmp) / "m.yaml").write_text(
    ...         "image: m.pgm\\nresolution: 0.05\\norigin: [1.0, 2.0, 0.0]\\n")
    ...     read_ros_map(Path(tmp) / "m.yaml").round(4).tolist()
    [[1.025, 2.075], [1.075, 2.025]]
    """
    path = Path(path)
    if path.suffix.lower() == ".pgm":
        for ext in (".yaml", ".yml"):
            if path.with_suffix(ext).is_file():
                path = path.with_suffix(ext)
                break
        else:
            existing(path)
            raise FormatError(f"{shown(path)}: a ROS map image needs its YAML "
                              f"({shown(path.with_suffix('.yaml').name)}) beside it; or read it as "
                              "--read-as text/npy/ply")
    meta = _ros_yaml(path)
    resolution = _number(meta, "resolution", path)
    if not (math.isfinite(resolution) and resolution > 0):
        raise FormatError(f"{shown(path)}: resolution must be a finite number > 0, got {resolution!r}")
    raw_origin = meta["origin"]
    if not isinstance(raw_origin, (list, tuple)) or len(raw_origin) not in (2, 3):
        raise FormatError(f"{shown(path)}: origin must be [x, y, yaw], got {brief(raw_origin)}")
    origin = [_number({"origin": v}, "origin", path) for v in raw_origin]
    if not all(math.isfinite(v) for v in origin):
        raise FormatError(f"{shown(path)}: origin must be finite numbers, got {origin!r}")
    occ = _fraction(meta, "occupied_thresh", 0.65, path)
    if "free_thresh" in meta:
        _fraction(meta, "free_thresh", 0.196, path)
    negate = flag(meta.get("negate", 0), f"{shown(path)}: negate")
    mode = meta.get("mode", "trinary")
    if mode not in ("trinary", "scale", "raw"):
        raise FormatError(f"{shown(path)}: unknown map mode {brief(mode)}; use trinary, scale "
                          "or raw")
    if not isinstance(meta["image"], str) or not meta["image"].strip() or "\0" in meta["image"]:
        raise FormatError(f"{shown(path)}: image must name the map's image file, got "
                          f"{brief(meta['image'])}")
    image_path = Path(meta["image"])
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    if not image_path.exists():
        raise FileNotFoundError(f"{shown(path)}: its image {shown(image_path)}: no such file")
    img, maxval = _read_image(image_path)
    mask = occupied_cells(img, maxval, occ, negate, mode)
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        raise FormatError(f"{shown(path)}: the map has no occupied cells (occupied_thresh {occ})")
    check_limit("points", rows.size, path, "the map's occupied cells")
    height = img.shape[0]
    # Cell centres in the map frame (x right, y up; image row 0 is the top).
    local = np.column_stack([(cols + 0.5) * resolution, (height - 1 - rows + 0.5) * resolution])
    yaw = origin[2] if len(origin) == 3 else 0.0
    c, s = math.cos(yaw), math.sin(yaw)
    world = local @ np.array([[c, s], [-s, c]]) + np.array(origin[:2])
    return as_points(world, name=shown(path))


def _number(meta, key, path) -> float:
    value = meta[key]
    if isinstance(value, bool):
        raise FormatError(f"{shown(path)}: {key} must be a number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        raise FormatError(f"{shown(path)}: {key} must be a number, got {brief(value)}") from None
    if isinstance(value, int) and math.isfinite(number) and int(number) != value:
        raise FormatError(f"{shown(path)}: {key} holds the integer {brief(value)}, which float64 "
                          "cannot hold exactly; write it as a float if rounding is meant")
    return number


def _map_yaml_names(yaml_path: Path, image: Path) -> bool:
    """Does the existing map YAML `yaml_path` name `image` as its image? (Then writing the
    map replaces that image with it; any other existing image is left alone.)"""
    try:
        meta = read_yaml(yaml_path)
        named = Path(str(meta.get("image", "")))
    except (ValueError, OSError):
        return False
    return (yaml_path.parent / named).resolve() == image.resolve() if not named.is_absolute() \
        else named.resolve() == image.resolve()


def map_outputs(path, inputs=()) -> OutputPlan:
    """The two files of a ROS map, NAME.yaml (named) and NAME.pgm (its sidecar), as a plan.

    An existing NAME.pgm is replaced only when the existing NAME.yaml names it: a previous
    map written there. Any other file of that name is kept, and the plan refuses.

    See Also
    --------
    write_ros_map : writes them.

    Examples
    --------
    >>> import tempfile
    >>> tmp = tempfile.TemporaryDirectory()
    >>> [target.name for target, *_ in map_outputs(Path(tmp.name) / "room.yaml").targets]
    ['room.yaml', 'room.pgm']
    >>> _ = (Path(tmp.name) / "room.pgm").write_bytes(b"someone else's image")
    >>> map_outputs(Path(tmp.name) / "room.yaml").check()
    Traceback (most recent call last):
        ...
    tofmap.errors.OutputError: .../room.pgm: exists and would be replaced by the map ...
    >>> tmp.cleanup()
    """
    path = Path(path)
    if path.suffix.lower() not in (".yaml", ".yml"):
        raise OutputError(f"{shown(path)}: a ROS map is written as NAME.yaml (with NAME.pgm beside it)")
    need("yaml", path)  # before any work: the YAML cannot be written without it
    pgm = path.with_suffix(".pgm")
    plan = OutputPlan(tuple(inputs))
    plan.add(path)
    plan.add(pgm, named=False, belongs=lambda p: _map_yaml_names(path, p), label=f"the map {shown(path)}")
    return plan


def write_ros_map(path, points, resolution: float = 0.05, margin: int = 1,
                  origin: tuple[float, float] | None = None) -> Path:
    """Write 2-D points as a ROS map_server map: ``NAME.yaml`` and ``NAME.pgm`` (P5).

    Each point marks its cell occupied (black, 0); every other cell is free (white, 254).
    `origin` (the lower-left corner, m) defaults to the points' minimum less `margin` cells,
    snapped to the grid, so points at cell centres read back exactly (`read_ros_map`). Both
    files are checked first and written together (`map_outputs`).

    See Also
    --------
    read_ros_map : reads it back.
    maps.write_map : writes it for a ``.yaml`` name, at 5 cm.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_ros_map(Path(tmp) / "m.yaml", [(0.025, 0.025), (0.125, 0.075)])
    ...     print(path.read_text().split("negate")[0], end="")
    ...     image, _ = read_pgm(Path(tmp) / "m.pgm")
    ...     back = read_ros_map(path)
    image: m.pgm
    resolution: 0.05
    origin:
    - -0.05
    - -0.05
    - 0.0
    >>> image.tolist()  # one free cell of margin around the map
    [[254, 254, 254, 254, 254], [254, 254, 254, 0, 254], [254, 0, 254, 254, 254],
     [254, 254, 254, 254, 254]]
    >>> back.round(4).tolist()
    [[0.125, 0.075], [0.025, 0.025]]
    """
    path = Path(path)
    plan = map_outputs(path).check()
    yaml = need("yaml", path)
    P = as_points(points, name=shown(path))
    if P.shape[1] != 2:
        raise ValueError(f"{shown(path)}: a ROS occupancy map is 2-D, got {P.shape[1]}-D points")
    resolution = positive(resolution, "resolution")
    if origin is None:
        # rounded so the YAML reads cleanly; the grid stays the same to 1e-12 m
        origin = np.round((np.floor(P.min(axis=0) / resolution) - margin) * resolution, 12)
    origin = np.asarray(origin, dtype=float)
    span = (P.max(axis=0) - origin) / resolution + 1 + margin
    check_limit("pixels", int(min(np.prod(span), 2**62)), path, "the map image's cells")
    ij = pixel_index(P - origin, resolution)
    if (ij < 0).any():
        raise ValueError(f"{shown(path)}: some points lie below or left of the origin {origin.tolist()}")
    width, height = (ij.max(axis=0) + 1 + margin)
    img = np.full((height, width), 254, dtype=np.uint8)
    img[height - 1 - ij[:, 1], ij[:, 0]] = 0
    pgm = path.with_suffix(".pgm")
    meta = {"image": pgm.name, "resolution": float(resolution),
            "origin": [float(origin[0]), float(origin[1]), 0.0],
            "negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196, "mode": "trinary"}
    with plan.write() as temps:
        temps[pgm].write_bytes(f"P5\n{width} {height}\n255\n".encode() + img.tobytes())
        temps[path].write_text(yaml.safe_dump(meta, sort_keys=False))
    return path


__all__ = ["read_pgm", "occupied_cells", "read_ros_map", "write_ros_map", "map_outputs"]
