"""Decoding the mapped fields of serialized messages into per-signal (times, values):
vectorised for CDR messages laid out alike (``drillstring_sim.io.cdr``), message by
message through rosbags' deserializer otherwise (file adapter)."""

from __future__ import annotations

import math
import time
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drillstring_observer.io.logs.field_map import FieldMap, SignalSpec, extract
from drillstring_observer.io.logs.read_stats import SourceStats
from drillstring_sim.errors import BagError

_NS = 1_000_000_000


@dataclass(frozen=True)
class Bucket:
    """Serialized messages of one connection held for decoding: their bytes, log times
    (ns) and positions in the log's read order; messages handed over as rows of one uint8
    array (all of one length) are held as such in ``rows``."""

    conn: object  # a rosbags Connection
    datas: list = field(default_factory=list)
    log_ns: list[int] = field(default_factory=list)
    index: list[int] = field(default_factory=list)
    rows: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list)  # (messages, log ns, index)

    def add(self, data, log_ns: int, index: int) -> None:
        self.datas.append(data)
        self.log_ns.append(log_ns)
        self.index.append(index)

    def extend(self, datas, log_ns, index) -> None:
        if isinstance(datas, np.ndarray):
            self.rows.append((datas, np.asarray(log_ns, dtype=np.int64), np.asarray(index, dtype=np.int64)))
            return
        self.datas.extend(datas)
        self.log_ns.extend(np.asarray(log_ns).tolist())
        self.index.extend(np.asarray(index).tolist())

    def __len__(self) -> int:
        return len(self.datas) + sum(r[0].shape[0] for r in self.rows)


# per signal: pieces of (positions in read order, times ns, values), in any order
Parts = dict[str, list[tuple[np.ndarray, np.ndarray, np.ndarray]]]


class Decoder:
    """Turns buckets of serialized messages of one topic into (index, time, value) arrays;
    counts ``fast_decoded``, ``skipped_messages`` and ``decode_s`` in its source's ``stats``."""

    def __init__(self, reader, fmap: FieldMap, label: Path, stats: SourceStats) -> None:
        self.reader = reader  # an open rosbags AnyReader: is2, typestore, deserialize
        self.fmap = fmap
        self.label = label
        self.stats = stats
        self.checked: set[str] = set()
        self.layouts: dict[tuple[str, int], object] = {}  # (type, length): (Layout, template) or False

    def decode(self, bucket: Bucket, specs: list[SignalSpec], parts: Parts) -> None:
        conn, datas = bucket.conn, bucket.datas
        logs = np.asarray(bucket.log_ns, dtype=np.int64)
        idxs = np.asarray(bucket.index, dtype=np.int64)
        groups: dict[int, list] = defaultdict(list)  # message length -> [(rows, log ns, index)]
        slow: list[tuple[int, object, int]] = []  # (index, data, log ns), decoded one by one
        for arr, lg, ix in bucket.rows:
            groups[arr.shape[1]].append((arr, lg, ix))
        if datas:
            lengths = np.fromiter((len(d) for d in datas), dtype=np.int64, count=len(datas))
            for length in np.unique(lengths).tolist():
                rows = np.flatnonzero(lengths == length)
                if not length or not self.reader.is2:
                    slow.extend((int(idxs[i]), datas[i], int(logs[i])) for i in rows.tolist())
                    continue
                arr = np.frombuffer(b"".join([bytes(datas[i]) for i in rows.tolist()]), dtype=np.uint8).reshape(
                    rows.size, length
                )
                groups[length].append((arr, logs[rows], idxs[rows]))
        for pieces in groups.values():
            for (
                arr,
                lg,
                ix,
            ) in pieces:  # each piece on its own: a chunk's rows may be a view of it, only its fields are copied
                done = self._fast(conn, arr, lg, ix, specs, parts) if self.reader.is2 else None
                left = np.ones(arr.shape[0], dtype=bool)
                if done is not None:
                    left[done] = False
                slow.extend((int(ix[i]), arr[i].tobytes(), int(lg[i])) for i in np.flatnonzero(left).tolist())
        for index, data, log_ns in sorted(slow, key=lambda m: m[0]):
            self._slow(conn, data, log_ns, index, specs, parts)

    def _layout(self, conn, template: bytes):
        """(layout, its template) for messages of ``template``'s type and length, or False."""
        from drillstring_sim.io.cdr import Layout

        key = (conn.msgtype, len(template))
        layout = self.layouts.get(key)
        if layout is None:
            try:
                layout = (Layout(self.reader.typestore, conn.msgtype, template), template)
            except Exception:
                layout = False
            self.layouts[key] = layout
        return layout

    def _fast(self, conn, arr: np.ndarray, logs, idxs, specs, parts: Parts):
        """The rows of ``arr`` (messages of one length) decoded with one CDR layout, or None
        (the slow path takes them all)."""
        from drillstring_sim.io.cdr import extract_rows

        found = self._layout(conn, arr[0].tobytes())
        if found is False:
            return None
        layout, template = found  # rows laid out as the layout's own template (same length prefixes) are read with it
        paths = {s.name: tuple(s.path()) for s in specs}
        if self.fmap.time == "header":
            paths["__sec"] = ("header", "stamp", "sec")
            paths["__nsec"] = ("header", "stamp", "nanosec")
        if any(pth not in layout.fields for pth in paths.values()):
            return None  # the slow path explains what is wrong
        vals, ok = extract_rows(arr, layout, template, paths)
        if not ok.any():
            return None
        t = (
            vals["__sec"].astype(np.int64) * _NS + vals["__nsec"].astype(np.int64)
            if self.fmap.time == "header"
            else logs
        )
        for spec in specs:
            v = vals[spec.name][ok]
            if spec.null:
                v = np.where(np.isin(v, spec.null), np.nan, v)
            parts[spec.name].append((idxs[ok], t[ok], v * spec.scale + spec.offset))
            self.checked.add(spec.name)
        self.stats.fast_decoded += int(ok.sum())
        return np.flatnonzero(ok)

    def _slow(self, conn, data, log_ns: int, index: int, specs, parts: Parts) -> None:
        try:
            msg = self.reader.deserialize(data, conn.msgtype)
        except Exception:
            self.stats.skipped_messages += 1
            return
        if self.fmap.time == "header":
            hdr = getattr(msg, "header", None)
            if hdr is None:
                raise BagError(
                    f"{self.label}: topic {conn.topic} ({conn.msgtype}) has no header: use 'time: log' in the map"
                )
            t_ns = int(hdr.stamp.sec) * _NS + int(hdr.stamp.nanosec)
        else:
            t_ns = log_ns
        for spec in specs:
            try:
                v = extract(msg, spec.path())
            except (AttributeError, IndexError, TypeError):
                self._explain_missing(conn, msg, spec)
                self.stats.skipped_messages += 1
                continue
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise BagError(
                    f"{self.label}: signal {spec.name}: field {spec.field} of {conn.topic} is {type(v).__name__}, not "
                    "a number"
                )
            self.checked.add(spec.name)
            v = float(v)
            if spec.null and any(v == nv for nv in spec.null):
                v = math.nan
            parts[spec.name].append(
                (np.array([index]), np.array([t_ns], dtype=np.int64), np.array([v * spec.scale + spec.offset]))
            )

    def _explain_missing(self, conn, msg, spec: SignalSpec) -> None:
        """A field the message type does not have is an error in the map (until the signal
        was once found: then a message without it, a short array, is skipped)."""
        if spec.name in self.checked:
            return
        fields = [f for f in getattr(msg, "__dataclass_fields__", {}) if f != "__msgtype__"]
        try:
            extract(msg, spec.path()[:1])
        except (AttributeError, TypeError):
            raise BagError(
                f"{self.label}: signal {spec.name}: topic {conn.topic} ({conn.msgtype}) has no field {spec.field} "
                f"(fields: {', '.join(fields)})"
            ) from None
        except IndexError:
            pass


def decode_all(
    dec: Decoder, buckets: dict[int, Bucket], by_topic: dict[str, list[SignalSpec]]
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Decode every held message and empty the buckets; per signal (times, values) in the
    log's read order."""
    t0 = time.perf_counter()
    parts: Parts = defaultdict(list)
    for cid, b in list(buckets.items()):
        if b.datas or b.rows:
            dec.decode(b, by_topic[b.conn.topic], parts)
            buckets[cid] = Bucket(b.conn)
    out = {}
    for name, chunks in parts.items():
        idx = np.concatenate([c[0] for c in chunks])
        t, v = np.concatenate([c[1] for c in chunks]), np.concatenate([c[2] for c in chunks])
        if idx.size > 1 and np.any(np.diff(idx) < 0):  # pieces already in read order need no sort
            order = np.argsort(idx, kind="stable")
            t, v = t[order], v[order]
        out[name] = (t, v)
    dec.stats.decode_s += time.perf_counter() - t0
    return out
