#!/usr/bin/env python3
"""Writes the seed corpus of fuzz_core (tests/fuzz/corpus/fuzz_core/): one input per scalar,
design kind and reading mode, encoded as fuzz_core.cpp reads them (byte 0: bit 0 scalar, bits
1-3 mode, bits 4-7 kind; then 2-byte grid values and raw 8-byte doubles). Realistic parameters:
Ic = 1.206 deg, a sensor with K near identity, 5 V/g. Run from anywhere; rewrites the folder."""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "corpus", "fuzz_core")


def grid(value, lo, hi):
    """The 2 bytes that Bytes::in(lo, hi) reads back as (about) value."""
    v = round((value - lo) / (hi - lo) * 65535)
    return struct.pack("<H", max(0, min(65535, v)))


def f64(value):
    return struct.pack("<d", value)


def design_bytes(kind):
    b = grid(1.206, -1.0, 181.0)  # ic
    if kind == 6:  # equiangular: n = 24 (byte - 8), phase 0.5, group size 3, sector rule
        b += bytes([32]) + grid(0.5, -2.0, 2.0) + bytes([3, 1])
    elif kind == 7:  # least squares over 8 positions at 3.006 deg
        b += bytes([8])
        for i in range(8):
            b += f64(3.006) + f64(45.0 * i)
    elif kind >= 8:  # a raw design: 6 positions (byte - 16), 2 groups, mean rule
        b += bytes([22])
        for i in range(6):
            b += grid(2.0, -10.0, 190.0) + grid(60.0 * i + 15, -400.0, 800.0)
        b += bytes([6])  # group count 6 - 4 = 2
        b += bytes([32, 33, 34, 35, 36, 37])  # groups {0,1,2}, {3,4,5} (byte - 32)
        b += bytes([0]) + grid(0.0, -720.0, 720.0)
    return b


def sensor_bytes(mode):
    spread = 0.05 if mode == 0 else 1.0
    b = b""
    for i in range(3):
        for j in range(3):
            b += grid(0.002 if i != j else 0.0, -spread, spread)
    for _ in range(3):
        b += grid(0.001, -0.01, 0.01)
    b += grid(5.0, 0.5, 5.0) if mode == 0 else grid(5.0, -1e3, 1e3)
    return b


def seed(scalar, mode, kind):
    b = bytes([scalar | (mode << 1) | (kind << 4)]) + design_bytes(kind) + sensor_bytes(mode)
    n = {0: 3, 1: 3, 2: 4, 3: 12, 4: 12, 5: 12, 6: 24, 7: 8}.get(kind, 6)
    if mode >= 4:
        for i in range(n):
            b += f64(0.1 * i) + f64(0.05) + f64(5.0)
    elif mode >= 2:
        b += grid(0.0, -1e-3, 1e-3) * (3 * n)
    b += bytes([0, 1, 0, 200])  # default limits, count = n, skip none, averager position 72
    return b


def main():
    os.makedirs(OUT, exist_ok=True)
    for name in os.listdir(OUT):
        os.remove(os.path.join(OUT, name))
    for scalar, sname in ((0, "double"), (1, "float")):
        for kind in range(9):
            for mode in (0, 2, 4):
                path = os.path.join(OUT, f"{sname}_kind{kind}_mode{mode}.bin")
                with open(path, "wb") as f:
                    f.write(seed(scalar, mode, kind))


if __name__ == "__main__":
    main()
