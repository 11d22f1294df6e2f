#!/usr/bin/env python3
"""Writes the hand-made binary seeds of fuzz_canopen_master, fuzz_cannelloni and the small frames
of fuzz_perception_frame (run once; the output is committed under tests/fuzz/corpus/<target>/).
The layouts are the ones the targets' header comments (and perception_frame_format.hpp) describe.
The rendered frames and the MCAP seeds come from make_seeds.cpp.

    tests/fuzz/make_binary_seeds.py tests/fuzz/corpus
"""
import struct
import sys
from pathlib import Path

# fuzz_canopen_master: setup byte, bus seed, then steps (op % 8).
RAW, NODE, RUN, LIFE, ARM, GRIP, BUS, ERR = range(8)
CONFIGURE, ACTIVATE, DEACTIVATE, RECOVER, QSTOP_ON, QSTOP_OFF = range(6)
TPDO1, TPDO2, TPDO3, TPDO4, HEARTBEAT, EMCY, SDO = range(7)
EMULATORS, ESTOP = 0x01, 0x02


def run(cycles):
    out = b""
    while cycles > 0:
        n = min(cycles, 16)
        out += bytes([RUN, n - 1])
        cycles -= n
    return out


def node_frame(function, node, data):
    return bytes([NODE, function, node, len(data)]) + bytes(data)


def raw_frame(cob_id, data, extended=False, remote=False):
    op = RAW | (0x08 if extended else 0) | (0x10 if remote else 0)
    ids = struct.pack("<I", cob_id)
    return bytes([op]) + (ids if extended else ids[:2]) + bytes([len(data)]) + bytes(data)


def canopen_seeds():
    seeds = {}
    # With the drive emulators: bring-up, moves, a quick stop, an e-stop frame, a recovery.
    bring_up = bytes([EMULATORS | ESTOP, 1]) + bytes([LIFE, CONFIGURE]) + run(150) + bytes([LIFE, ACTIVATE]) + run(100)
    seeds["bring_up"] = bring_up + bytes([ARM, 5, 5, 5, 5, 5, 5]) + run(4) + bytes([GRIP, 128, 40]) + run(20)
    seeds["quick_stop"] = bring_up + bytes([LIFE, QSTOP_ON]) + run(20) + bytes([LIFE, QSTOP_OFF]) + run(30)
    seeds["estop_frame"] = bring_up + raw_frame(0x010, [1]) + run(4)
    seeds["emcy_recover"] = (bring_up + node_frame(EMCY, 2, [0x10, 0x23, 0x02, 0, 0, 0, 0, 0]) + run(10) +
                             bytes([LIFE, RECOVER]) + run(150) + bytes([LIFE, ACTIVATE]) + run(60))
    seeds["bus_off"] = bring_up + bytes([BUS, 0x03]) + run(10) + bytes([BUS, 0x01]) + run(40)
    # The fuzzer as the drives: boot-up heartbeats, SDO answers, TPDOs with statuswords.
    alone = bytes([0x00, 7]) + bytes([LIFE, CONFIGURE])
    for node in range(7):
        alone += node_frame(HEARTBEAT, node, [0x00])
    alone += run(2)
    for node in range(7):
        alone += node_frame(SDO, node, [0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0])  # download response
        alone += node_frame(SDO, node, [0x80, 0x17, 0x10, 0x00, 0x11, 0x00, 0x09, 0x06])  # abort
        alone += node_frame(TPDO1, node, [0x37, 0x06, 0x10, 0x27, 0x00, 0x00])  # operation enabled
        alone += node_frame(HEARTBEAT, node, [0x05])
    seeds["frames_only"] = alone + run(30) + bytes([LIFE, ACTIVATE]) + run(30)
    seeds["odd_frames"] = (bytes([0x3C, 9]) + raw_frame(0x1FFFFFFF, [1, 2, 3], extended=True) +
                           raw_frame(0x181, [0, 0], remote=True) + bytes([ERR, 0x40, 0x00, 8]) + bytes(8) + run(30))
    return seeds


def cannelloni_packet(frames, sequence=0, version=2, opcode=0):
    out = bytes([version, opcode, sequence]) + struct.pack(">H", len(frames))
    for can_id, data, fd in frames:
        out += struct.pack(">I", can_id)
        out += bytes([len(data) | (0x80 if fd else 0)]) + (b"\x00" if fd else b"") + bytes(data)
    return out


def cannelloni_seeds():
    eff, rtr, err = 0x80000000, 0x40000000, 0x20000000
    return {
        "sync_and_pdo": cannelloni_packet([(0x080, [], False), (0x201, [0x0F, 0, 0x10, 0x27, 0, 0], False)], 7),
        "eff_rtr_err": cannelloni_packet([(eff | 0x1ABCDEF, [1, 2, 3, 4, 5, 6, 7, 8], False), (rtr | 0x181, [], False),
                                          (err | 0x40, [0, 0, 0, 0, 0, 0, 0, 0], False)], 200),
        "fd_skipped": cannelloni_packet([(0x123, list(range(12)), True), (0x700 + 3, [0x05], False)], 1),
        "truncated": cannelloni_packet([(0x181, [1, 2, 3, 4], False)] * 3)[:-3],
    }


# fuzz_perception_frame flags (perception_frame_format.hpp).
FLOAT_DEPTH, WITH_RGB, NARROW_RGB, ODD_CAMERA, SECOND_FRAME, RAW_DEPTH = 0x01, 0x02, 0x04, 0x20, 0x40, 0x80
PIPELINE_640X480, PIPELINE_320X240, PIPELINE_96X72, PIPELINE_7X5 = (p << 3 for p in range(4))


def frame(width, height, flags, upscale, depth, rgb=b""):
    return bytes([width - 1, height - 1, flags, upscale - 1]) + bytes(depth) + bytes(rgb)


def perception_seeds():
    table = [100] * 35  # 800 mm: the table under the camera
    holes = [0, 254, 255, 200] * 9  # none, inf, NaN, 0.8 m (float depth)
    return {
        "tiny_7x5_table": frame(7, 5, PIPELINE_7X5, 1, table),
        "tiny_7x5_float_holes_rgb": frame(7, 5, PIPELINE_7X5 | FLOAT_DEPTH | WITH_RGB | SECOND_FRAME, 1, holes[:35],
                                          [78, 121, 167] * 35),
        "odd_size_for_reference": frame(13, 1, PIPELINE_640X480 | WITH_RGB | NARROW_RGB, 7, table[:13], [9] * 36),
        "upscaled_96x72_from_32x24": frame(32, 24, PIPELINE_96X72 | WITH_RGB, 3, [100] * 300 + [77] * 168 + [100] * 300,
                                           [120] * 3 * 768),
        "odd_camera_320x240": frame(32, 24, PIPELINE_320X240 | ODD_CAMERA, 10, [0, 1, 2] + [100] * 768),
    }


def main():
    root = Path(sys.argv[1])
    for target, seeds in (("fuzz_canopen_master", canopen_seeds()), ("fuzz_cannelloni", cannelloni_seeds()),
                          ("fuzz_perception_frame", perception_seeds())):
        (root / target).mkdir(parents=True, exist_ok=True)
        for name, data in seeds.items():
            (root / target / (name + ".bin")).write_bytes(data)


if __name__ == "__main__":
    main()
