"""Writing images without extra dependencies: 8-bit PNG (as a GL framebuffer would hold the
values, no colour management) and float32 .npy."""
from __future__ import annotations

import os
import struct
import tempfile
import zlib
from pathlib import Path

import numpy as np


def to_8bit(rgba: np.ndarray) -> np.ndarray:
    """Round to nearest, the conversion GL uses for a fixed-point colour buffer."""
    return np.floor(np.clip(rgba, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def write_png(path: str | Path, rgba: np.ndarray) -> None:
    """rgba: (H,W,3|4) floats in [0,1] or uint8, row 0 = top."""
    img = rgba if rgba.dtype == np.uint8 else to_8bit(rgba)
    h, w, c = img.shape
    color_type = {3: 2, 4: 6}[c]
    raw = b"".join(b"\x00" + img[row].tobytes() for row in range(h))

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, color_type, 0, 0, 0))
           + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))
    write_atomic(Path(path), png)


def _mode_for(path: Path) -> int:
    """The replaced file's permissions, or a new file's (0666 less the umask)."""
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def write_atomic(path: Path, data: bytes) -> None:
    """Writes a temporary file beside `path` and renames it over: a full disk or a file-size
    limit leaves the old file (or none), never a partial one."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, _mode_for(path))  # mkstemp's 0600 would make the image private
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def read_png(path: str | Path) -> np.ndarray:
    """Reads back the PNGs write_png makes (8-bit RGB/RGBA, filter 0) as uint8 (H,W,C)."""
    data = Path(path).read_bytes()
    pos, idat, header = 8, b"", None
    while pos < len(data):
        (length,), tag = struct.unpack(">I", data[pos:pos + 4]), data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        if tag == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif tag == b"IDAT":
            idat += body
        pos += 12 + length
    w, h, depth, color_type = header[:4]
    if depth != 8 or color_type not in (2, 6):
        raise ValueError(f"{path}: only 8-bit RGB/RGBA PNGs are read here")
    c = 4 if color_type == 6 else 3
    rows = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(h, 1 + w * c)
    if np.any(rows[:, 0]):
        raise ValueError(f"{path}: filtered PNG rows are not supported by this reader")
    return rows[:, 1:].reshape(h, w, c).copy()


def write_image(path: str | Path, rgba: np.ndarray) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".npy":
        import io

        buf = io.BytesIO()
        np.save(buf, np.asarray(rgba, dtype=np.float32))
        write_atomic(path, buf.getvalue())
    elif path.suffix == ".png":
        write_png(path, rgba)
    else:
        raise ValueError(f"--out {path}: the file must end in .png or .npy")
