#!/usr/bin/env python3
"""Writes the seed corpus of tests/idl/fuzz (fuzz_idl.cpp): first byte the type, then a body.

Run from anywhere: python3 tests/idl/fuzz/make_corpus.py
"""
import pathlib
import struct

HERE = pathlib.Path(__file__).resolve().parent / "corpus"

# issue 16 research §3: Cyclone DDS 0.10.2's XCDR1 of t::Sample, 4-byte header first.
SAMPLE_XCDR1 = bytes.fromhex(
    "00010003aa0000000000000000000000"
    "0000f03f040000006162630002000000"
    "07000000080000000100030000000000"
    "0000f0bf0000803f0000004000004040"
    "02000000030000007879000001000000"
    "050000000000000000000440bb000000")
assert len(SAMPLE_XCDR1) == 96


def pad(buf, align):
    return buf + b"\0" * (-len(buf) % align)


def wide():
    b = b"z" + struct.pack("<b", -5)
    b = pad(b, 2) + struct.pack("<H", 65535)
    b = pad(b, 4) + struct.pack("<I", 7)
    b = pad(b, 8) + struct.pack("<q", -9) + struct.pack("<Q", 10) + struct.pack("<f", 0.5)
    b += struct.pack("<6i", 1, 2, 3, 4, 5, 6)
    b = pad(b, 4) + struct.pack("<I", 2) + struct.pack("<I", 3) + b"ab\0"
    b = pad(b, 4) + struct.pack("<I", 5) + b"abcd\0"
    b = pad(b, 4) + struct.pack("<III", 2, 1, 0)
    return b


SEEDS = {
    "sample_cyclone_xcdr1": b"\x00" + SAMPLE_XCDR1[4:],
    "inner": b"\x01" + struct.pack("<h", 3) + b"\0" * 6 + struct.pack("<d", -1.0),
    "wide": b"\x02" + wide(),
    "point": b"\x03" + struct.pack("<dd", 1.5, -2.0),
}

if __name__ == "__main__":
    HERE.mkdir(exist_ok=True)
    for name, data in SEEDS.items():
        (HERE / name).write_bytes(data)
