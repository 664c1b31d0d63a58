#!/usr/bin/env python3
"""An independent reader of TensorBoard event files (no skysep code, no TensorFlow): its own
CRC-32C and protobuf wire decoding. With --golden, checks that a file holds exactly the golden
sequence of tests/common/tfevents_test.cc; otherwise prints every scalar as tag,step,value.
Exit 1 with the reason on any damage."""
import struct
import sys


def crc32c(data: bytes) -> int:
    crc = 0xFFFFFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ 0x82F63B78 if crc & 1 else crc >> 1
    return crc ^ 0xFFFFFFFF


def masked(crc: int) -> int:
    return (((crc >> 15) | (crc << 17)) + 0xA282EAD8) & 0xFFFFFFFF


def varint(buf: bytes, i: int):
    shift = value = 0
    while True:
        b = buf[i]
        i += 1
        value |= (b & 0x7F) << shift
        shift += 7
        if not b & 0x80:
            return value, i


def fields(buf: bytes):
    """(field number, wire type, value) of each field of one message."""
    i = 0
    while i < len(buf):
        key, i = varint(buf, i)
        num, wt = key >> 3, key & 7
        if wt == 0:
            v, i = varint(buf, i)
        elif wt == 1:
            v = buf[i:i + 8]
            i += 8
        elif wt == 2:
            n, i = varint(buf, i)
            v = buf[i:i + n]
            i += n
        elif wt == 5:
            v = buf[i:i + 4]
            i += 4
        else:
            raise ValueError(f"wire type {wt}")
        yield num, wt, v


def read(path: str):
    data = open(path, "rb").read()
    off, events = 0, []
    while off < len(data):
        header = data[off:off + 8]
        if len(header) < 8:
            raise ValueError(f"byte {off}: cut header")
        (n,) = struct.unpack("<Q", header)
        (len_crc,) = struct.unpack("<I", data[off + 8:off + 12])
        if len_crc != masked(crc32c(header)):
            raise ValueError(f"byte {off}: length CRC")
        body = data[off + 12:off + 12 + n]
        (body_crc,) = struct.unpack("<I", data[off + 12 + n:off + 16 + n])
        if body_crc != masked(crc32c(body)):
            raise ValueError(f"byte {off}: data CRC")
        event = {"wall_time": 0.0, "step": 0}
        for num, wt, v in fields(body):
            if num == 1 and wt == 1:
                (event["wall_time"],) = struct.unpack("<d", v)
            elif num == 2 and wt == 0:
                event["step"] = v
            elif num == 3 and wt == 2:
                event["file_version"] = v.decode()
            elif num == 5 and wt == 2:
                for vnum, _, value in fields(v):
                    if vnum != 1:
                        continue
                    tag, simple = None, None
                    for snum, swt, sv in fields(value):
                        if snum == 1:
                            tag = sv.decode()
                        elif snum == 2 and swt == 5:
                            (simple,) = struct.unpack("<f", sv)
                    event.setdefault("scalars", []).append((tag, simple))
        events.append(event)
        off += 16 + n
    return events


GOLDEN = [
    {"wall_time": 1700000000.0, "step": 0, "file_version": "brain.Event:2"},
    {"wall_time": 1700000001.0, "step": 1, "scalars": [("rollout/ep_rew_mean", -12.5)]},
    {"wall_time": 1700000002.5, "step": 100, "scalars": [("train/critic_loss", 0.25)]},
    {"wall_time": 1700000003.0, "step": 2, "scalars": [("rollout/ep_rew_mean", -11.0)]},
]


def main(argv):
    golden = "--golden" in argv
    paths = [a for a in argv if a != "--golden"]
    try:
        for path in paths:
            events = read(path)
            if golden and events != GOLDEN:
                print(f"{path}: not the golden sequence:\n{events}")
                return 1
            if not golden:
                for e in events:
                    for tag, value in e.get("scalars", []):
                        print(f"{tag},{e['step']},{value:.9g}")
    except (ValueError, IndexError, struct.error) as err:
        print(f"{path}: {err}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
