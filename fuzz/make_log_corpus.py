#!/usr/bin/env python3
"""Writes the log-reader seed corpus from the format's description in
record/log_format.hpp, independently of the C++ writer (zlib's CRC-32 is the
same polynomial as boost::crc_32_type). test_hw_record checks that the C++
reader decodes valid.rlog to the values below."""
import struct, zlib, pathlib

out = pathlib.Path(__file__).parent / "corpus" / "log_reader"
out.mkdir(parents=True, exist_ok=True)

def header(index=0, version=12):
    h = b"ROTAHRSL" + struct.pack("<HHIIq", version, 32, index, 0, 1_700_000_000_000_000_000)
    return h + struct.pack("<I", zlib.crc32(h))

def record(rtype, t_ns, payload):
    body = struct.pack("<HHq", rtype, len(payload), t_ns) + payload
    return b"REC1" + body + struct.pack("<I", zlib.crc32(body))

imu = record(1, 1_000_000_000, struct.pack("<7d", 0.01, -0.02, 0.03, 0.1, 0.2, 9.81, 25.5))
enc = record(2, 1_000_500_000, struct.pack("<2d", 3.141592653589793, -1.5707963267948966))
cmd = record(3, 1_001_000_000, struct.pack("<HH", 7, 5) + b"start")
state = record(4, 1_002_000_000, struct.pack("<HHH", 1, 2, 7) + b"aligned")
est = record(5, 1_003_000_000, struct.pack("<9d", 1.0, 0.0, 0.0, 0.0, 0.5, -0.25, 0.1, -0.2, 359.5))
valid = header() + imu + enc + cmd + state + est
files = {
    "valid.rlog": valid,
    "truncated.rlog": valid[:-7],
    "bad_crc.rlog": valid[:40] + bytes([valid[40] ^ 0xFF]) + valid[41:],
    "garbage_between.rlog": header() + imu + b"\x00REC" * 5 + enc + b"REC1\xff\xff" + cmd,
    "no_header.rlog": imu + enc,
    "newer_version.rlog": header(version=13) + imu,
    "older_version.rlog": header(version=1) + imu,
    "bad_length.rlog": header() + record(1, 5, b"\x00" * 10) + record(3, 6, struct.pack("<HH", 1, 400)),
    "unknown_type.rlog": header() + record(99, 1, b"future") + imu,
    "empty.rlog": b"",
}
for name, data in files.items():
    (out / name).write_bytes(data)
print(f"wrote {len(files)} seeds to {out}")
