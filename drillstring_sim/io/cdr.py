"""Vectorised CDR (little-endian XCDR1, as ROS 2 writes it) for fixed-layout messages.

Encoding a whole log's sensor_msgs/JointState one message at a time costs ~7 µs each
in Python; these fixed layouts are computed once and filled with numpy for every
message at once (file adapter, no ROS needed).
"""

from __future__ import annotations

import numpy as np
from rosbags.interfaces import Nodetype

_ENCAP = b"\x00\x01\x00\x00"


def _align(off: int, n: int) -> int:
    return (off + n - 1) // n * n


def _string(buf: bytearray, s: str) -> None:
    body_off = len(buf) - 4
    pad = _align(body_off, 4) - body_off
    buf += b"\x00" * pad
    data = s.encode() + b"\x00"
    buf += len(data).to_bytes(4, "little") + data


def joint_state_layout(frame_id: str, names: list[str], counts: tuple[int, int, int]):
    """Template bytes and offsets (from the buffer start) of stamp and the 3 float arrays."""
    buf = bytearray(_ENCAP)
    buf += b"\x00" * 8  # stamp sec, nanosec
    _string(buf, frame_id)
    body = len(buf) - 4
    buf += b"\x00" * (_align(body, 4) - body)
    buf += len(names).to_bytes(4, "little")
    for nm in names:
        _string(buf, nm)
    offsets = []
    for c in counts:
        body = len(buf) - 4
        buf += b"\x00" * (_align(body, 4) - body)
        buf += c.to_bytes(4, "little")
        if c:
            body = len(buf) - 4
            buf += b"\x00" * (_align(body, 8) - body)
        offsets.append(len(buf))
        buf += b"\x00" * (8 * c)
    return bytes(buf), offsets


def encode_joint_states(t_ns: np.ndarray, frame_id: str, names: list[str], position, velocity, effort) -> list[bytes]:
    """CDR bytes of N JointState messages; each of position/velocity/effort is None or a
    list of len(names) arrays of shape (N,)."""
    raw = encode_joint_states_array(t_ns, frame_id, names, position, velocity, effort)
    size = raw.shape[1]
    flat = raw.tobytes()
    return [flat[i * size : (i + 1) * size] for i in range(raw.shape[0])]


def encode_joint_states_array(
    t_ns: np.ndarray, frame_id: str, names: list[str], position, velocity, effort
) -> np.ndarray:
    """``encode_joint_states`` as an (N, message size) uint8 array (all N share one layout)."""
    t_ns = np.asarray(t_ns, dtype=np.int64)
    n = t_ns.size
    cols = [position, velocity, effort]
    counts = tuple(0 if c is None else len(names) for c in cols)
    template, offsets = joint_state_layout(frame_id, names, counts)
    size = len(template)
    raw = np.empty((n, size), dtype=np.uint8)
    raw[:] = np.frombuffer(template, dtype=np.uint8)
    stamps = np.empty((n, 2), dtype="<u4")
    stamps[:, 0] = (t_ns // 1_000_000_000).astype("<i4").view("<u4")
    stamps[:, 1] = (t_ns % 1_000_000_000).astype("<u4")
    raw[:, 4:12] = stamps.view(np.uint8).reshape(n, 8)
    for c, off in zip(cols, offsets):
        if c is None:
            continue
        vals = np.column_stack([np.asarray(v, dtype="<f8") for v in c])
        raw[:, off : off + 8 * len(names)] = vals.view(np.uint8).reshape(n, -1)
    return raw


# ---------------------------------------------------------------------------------------
# Field extraction from many serialized messages at once (reading logs)

_SIZES = {
    "bool": 1,
    "byte": 1,
    "char": 1,
    "int8": 1,
    "uint8": 1,
    "octet": 1,
    "int16": 2,
    "uint16": 2,
    "int32": 4,
    "uint32": 4,
    "float32": 4,
    "int64": 8,
    "uint64": 8,
    "float64": 8,
}
_DTYPES = {
    "int8": "<i1",
    "uint8": "<u1",
    "byte": "<u1",
    "char": "<u1",
    "octet": "<u1",
    "bool": "<u1",
    "int16": "<i2",
    "uint16": "<u2",
    "int32": "<i4",
    "uint32": "<u4",
    "float32": "<f4",
    "int64": "<i8",
    "uint64": "<u8",
    "float64": "<f8",
}


class Layout:
    """Where every primitive field and every length prefix sits in one CDR message.

    Messages of the same type whose length prefixes (of strings and sequences) are equal
    have the same layout, so one walk of a template message serves them all."""

    def __init__(self, typestore, msgtype: str, template: bytes) -> None:
        self.fields: dict[tuple, tuple[int, str]] = {}
        self.prefixes: list[int] = []
        self.size = len(template)
        self._ts = typestore
        self._buf = template
        end = self._walk_type(msgtype, 0, ())
        if 4 + end > len(template):
            raise ValueError("template shorter than its layout")

    def _u32(self, pos: int) -> int:
        return int.from_bytes(self._buf[4 + pos : 8 + pos], "little")

    def _walk_type(self, typename: str, pos: int, path: tuple) -> int:
        for name, (nt, desc) in self._ts.fielddefs[typename][1]:
            pos = self._walk(nt, desc, pos, path + (name,))
        return pos

    def _walk(self, nt: Nodetype, desc, pos: int, path: tuple) -> int:
        """Walk one field of node type ``nt`` (rosbags' field definitions) from ``pos``."""
        if nt == Nodetype.BASE:
            tname = desc[0]
            if tname in ("string", "wstring"):
                pos = _align(pos, 4)
                self.prefixes.append(4 + pos)
                return pos + 4 + self._u32(pos) * (1 if tname == "string" else 4)
            size = _SIZES[tname]
            pos = _align(pos, size)
            self.fields[path] = (4 + pos, _DTYPES[tname])
            return pos + size
        if nt == Nodetype.NAME:  # a nested message
            return self._walk_type(desc, pos, path)
        sub, count = desc  # Nodetype.ARRAY: a fixed count; SEQUENCE: the count is in the message
        if nt == Nodetype.SEQUENCE:
            pos = _align(pos, 4)
            self.prefixes.append(4 + pos)
            count = self._u32(pos)
            pos += 4
        for i in range(count):
            pos = self._walk(sub[0], sub[1], pos, path + (i,))
        return pos


def extract(
    raws: list[bytes], layout: Layout, template: bytes, paths: dict[str, tuple]
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Values of the fields ``paths`` for messages of the template's length, and the mask of
    rows laid out like the template (same length prefixes); other rows need the slow path."""
    return extract_rows(
        np.frombuffer(b"".join(raws), dtype=np.uint8).reshape(len(raws), layout.size), layout, template, paths
    )


def extract_rows(
    arr: np.ndarray, layout: Layout, template: bytes, paths: dict[str, tuple]
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """``extract`` of messages given as the rows of an (N, message size) uint8 array (a
    strided view of a chunk will do: each field is read in place, only its values copied)."""
    n = arr.shape[0]
    ok = arr[:, 1] == 1  # little-endian CDR
    for p in layout.prefixes:  # each length prefix read as one uint32 per row, in place
        ok &= arr[:, p : p + 4].view("<u4").reshape(n) == int.from_bytes(template[p : p + 4], "little")
    vals = {}
    for name, path in paths.items():
        off, dtype = layout.fields[path]
        width = np.dtype(dtype).itemsize
        vals[name] = arr[:, off : off + width].view(dtype).reshape(n).astype(float)
    return vals, ok


def encode_like(template: bytes, layout: Layout, columns: dict[tuple, np.ndarray]) -> list[bytes]:
    """N messages laid out like ``template`` with the given field columns (path -> (N,) values)."""
    arr = encode_like_array(template, layout, columns)
    size = arr.shape[1]
    flat = arr.tobytes()
    return [flat[i * size : (i + 1) * size] for i in range(arr.shape[0])]


def encode_like_array(template: bytes, layout: Layout, columns: dict[tuple, np.ndarray]) -> np.ndarray:
    """``encode_like`` as an (N, message size) uint8 array."""
    n = len(next(iter(columns.values())))
    size = len(template)
    arr = np.empty((n, size), dtype=np.uint8)
    arr[:] = np.frombuffer(template, dtype=np.uint8)
    for path, values in columns.items():
        off, dtype = layout.fields[path]
        col = np.asarray(values).astype(dtype)
        arr[:, off : off + col.itemsize] = col.view(np.uint8).reshape(n, col.itemsize)
    return arr
