"""A dependency-free TensorBoard event-file writer for scalars.

TensorBoard reads TFRecord files of ``Event`` protocol buffers; scalars are
the only thing a run logs, so the two messages are encoded by hand here
instead of pulling in TensorFlow or tensorboard just to write them.
"""

from __future__ import annotations

import socket
import struct
import time
from pathlib import Path


def _crc32c_table() -> list[int]:
    table = []
    for i in range(256):
        c = i
        for _ in range(8):
            c = (c >> 1) ^ 0x82F63B78 if c & 1 else c >> 1
        table.append(c)
    return table


_TABLE = _crc32c_table()


def crc32c(data: bytes) -> int:
    c = 0xFFFFFFFF
    for b in data:
        c = _TABLE[(c ^ b) & 0xFF] ^ (c >> 8)
    return c ^ 0xFFFFFFFF


def _masked(data: bytes) -> int:
    c = crc32c(data)
    return (((c >> 15) | (c << 17)) + 0xA282EAD8) & 0xFFFFFFFF


def _varint(n: int) -> bytes:
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        out.append(b | (0x80 if n else 0))
        if not n:
            return bytes(out)


def _field(number: int, wire: int) -> bytes:
    return _varint((number << 3) | wire)


def _bytes(number: int, payload: bytes) -> bytes:
    return _field(number, 2) + _varint(len(payload)) + payload


def _event(wall_time: float, step: int, summary: bytes | None = None, version: str | None = None) -> bytes:
    out = _field(1, 1) + struct.pack("<d", wall_time) + _field(2, 0) + _varint(step)
    if version is not None:
        out += _bytes(3, version.encode())
    if summary is not None:
        out += _bytes(5, summary)
    return out


def _scalar(tag: str, value: float) -> bytes:
    # Summary.Value: tag = 1 (string), simple_value = 2 (float)
    return _bytes(1, _bytes(1, tag.encode()) + _field(2, 5) + struct.pack("<f", value))


class EventWriter:
    """Append scalar summaries to ``directory/events.out.tfevents.<time>.<host>``."""

    def __init__(self, directory: Path) -> None:
        directory.mkdir(parents=True, exist_ok=True)
        self.path = directory / f"events.out.tfevents.{int(time.time())}.{socket.gethostname()}"
        self._f = open(self.path, "ab")
        self._write(_event(time.time(), 0, version="brain.Event:2"))

    def _write(self, record: bytes) -> None:
        header = struct.pack("<Q", len(record))
        self._f.write(header + struct.pack("<I", _masked(header)) + record + struct.pack("<I", _masked(record)))

    def scalars(self, step: int, values: dict[str, float]) -> None:
        summary = b"".join(_scalar(k, float(v)) for k, v in values.items())
        self._write(_event(time.time(), int(step), summary=summary))
        self._f.flush()

    def close(self) -> None:
        self._f.close()


def read_scalars(path: Path) -> list[tuple[int, str, float]]:
    """Decode (step, tag, value) triples from an event file (for tests and quick looks)."""
    data = Path(path).read_bytes()
    out: list[tuple[int, str, float]] = []
    pos = 0
    while pos + 12 <= len(data):
        (n,) = struct.unpack_from("<Q", data, pos)
        if struct.unpack_from("<I", data, pos + 8)[0] != _masked(data[pos:pos + 8]):
            raise ValueError(f"bad length checksum at byte {pos}")
        rec = data[pos + 12:pos + 12 + n]
        if struct.unpack_from("<I", data, pos + 12 + n)[0] != _masked(rec):
            raise ValueError(f"bad record checksum at byte {pos}")
        pos += 16 + n
        out.extend(_decode_event(rec))
    return out


def _read_varint(buf: bytes, i: int) -> tuple[int, int]:
    shift = n = 0
    while True:
        b = buf[i]
        i += 1
        n |= (b & 0x7F) << shift
        shift += 7
        if not b & 0x80:
            return n, i


def _messages(buf: bytes):
    i = 0
    while i < len(buf):
        key, i = _read_varint(buf, i)
        number, wire = key >> 3, key & 7
        if wire == 0:
            v, i = _read_varint(buf, i)
        elif wire == 1:
            v, i = buf[i:i + 8], i + 8
        elif wire == 5:
            v, i = buf[i:i + 4], i + 4
        else:
            n, i = _read_varint(buf, i)
            v, i = buf[i:i + n], i + n
        yield number, v


def _decode_event(rec: bytes) -> list[tuple[int, str, float]]:
    step, out = 0, []
    for number, v in _messages(rec):
        if number == 2:
            step = v
        elif number == 5:
            for vn, val in _messages(v):
                if vn == 1:
                    fields = dict(_messages(val))
                    out.append((step, fields[1].decode(), struct.unpack("<f", fields[2])[0]))
    return out
