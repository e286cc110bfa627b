#!/usr/bin/env python3
# Writes the envelope seeds of the fuzz corpus (tests/dds/fuzz/corpus/envelope_*): CDR samples
# of icom_dds::Envelope2 as a peer would send them, valid ones and one of each defect the
# decoder must name (decode_test.cpp, CorpusVerdicts, expects these verdicts). The ros_* seeds
# are hand-made and not written here. Layout: icom/idl/icom_dds.idl.
# Usage: tests/dds/fuzz/make_corpus.py [corpus dir, default: next to this script]
import os, struct, sys

out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), 'corpus')


def type_id(identity, size0, size1, frame, pattern):  # icom/src/dds/decode.cpp, type_id()
    h = 14695981039346656037
    data = identity.encode() + struct.pack('<4Q', 0 if frame else size0, size1, 1 if frame else 0, pattern)
    for b in data:
        h = ((h ^ b) * 1099511628211) % (1 << 64)
    return h or 1


FRAME = type_id('icom::Frame', 0, 0, True, 0)


def fields(version=2, flags=1, pixel_format=1, type_=FRAME, seq=1, publish=2, correlation=0, origin=0, target=0,
           frame_seq=5, timestamp=6, user_tag=7, payload_size=16, width=4, height=4, stride=4, reserved=0):
    block = struct.pack('<BBHI', version, flags, reserved, pixel_format)
    block += struct.pack('<QQqQQQQqQQ', type_, seq, publish, correlation, origin, target, frame_seq, timestamp,
                         user_tag, payload_size)
    block += struct.pack('<III', width, height, stride)
    assert len(block) == 100
    return block


def sample(block, data=bytes(range(16)), encoding=1, length=None):
    big = encoding in (0, 6)
    n = len(data) if length is None else length
    body = block + struct.pack('>I' if big else '<I', n) + data
    body += bytes(-len(body) % 4)
    return bytes([0, encoding, 0, 0]) + body


seeds = {
    'envelope_ok': sample(fields()),
    'envelope_cdr2': sample(fields(), encoding=7),
    'envelope_big_endian': sample(fields(), encoding=0),  # the block stays little-endian
    'envelope_truncated': sample(fields())[:-5],
    'envelope_huge_length': sample(fields(), length=0xfffffff0),
    'envelope_size_mismatch': sample(fields(payload_size=256)),
    'envelope_absurd_dims': sample(fields(width=1 << 31, height=1 << 31, stride=0)),
    'envelope_bad_format': sample(fields(pixel_format=12345)),
    'envelope_bad_encoding': sample(fields(), encoding=0x42),
    'envelope_empty': b'',
    'envelope_unknown_version': sample(fields(version=3)),
    'envelope_reserved_set': sample(fields(reserved=1)),
    'envelope_bad_flags': sample(fields(flags=3)),
    # The 16-member icom_dds::Envelope of before (its type id first): never matched by Cyclone
    # (another type name), and refused by its first byte if it ever came as an Envelope2.
    'envelope_v1_layout': bytes([0, 1, 0, 0]) + struct.pack('<QQqQQQQqQQIIIIII', FRAME, 1, 2, 0, 0, 0, 5, 6, 7, 16,
                                                             4, 4, 4, 1, 1, 16) + bytes(16),
}
for name, data in seeds.items():
    with open(os.path.join(out, name), 'wb') as f:
        f.write(data)
