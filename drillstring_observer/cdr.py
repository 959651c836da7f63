"""Vectorised CDR (little-endian XCDR1, as ROS 2 writes it) for fixed-layout messages.

Encoding a whole log's sensor_msgs/JointState one message at a time costs ~7 µs each
in Python; these fixed layouts are computed once and filled with numpy for every
message at once (file adapter, no ROS needed).
"""

from __future__ import annotations

import numpy as np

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
    flat = raw.tobytes()
    return [flat[i * size : (i + 1) * size] for i in range(n)]
