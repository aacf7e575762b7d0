#!/usr/bin/env python3
"""A pure-Python reader of rotahrsd's shared-memory snapshot, written from
docs/snapshot-layout.md alone (layout version 4), with no library.

    snapshot_reader.py [NAME [OWNER]]

Prints the same line as examples/snapshot_reader.c and exits with the same
status: the read result (0 ok, 1 stale, 2 no writer, 3 version mismatch or
not ours, 4 busy, 5 permission denied), 64 on bad arguments.

Without fences the seqlock is sound only where the hardware keeps loads in
order (x86-64); on AArch64 use the C reader through ctypes instead. Every
word is read with one 8-byte load (memoryview.cast("Q")), never a byte
range, which could tear."""
import errno
import fcntl
import math
import mmap
import os
import platform
import pwd
import stat
import struct
import sys
import time

OK, STALE, NO_WRITER, VERSION_MISMATCH, BUSY, PERMISSION_DENIED = range(6)
NAMES = ["ok", "stale", "no writer", "version mismatch", "busy", "permission denied"]
MAGIC = 0x3153524841544F52  # "ROTAHRS1"
LAYOUT_VERSION, SEGMENT_SIZE, SNAPSHOT_SIZE, HEADER_SIZE = 4, 448, 320, 128
SNAPSHOT_WORD, SNAPSHOT_WORDS = 16, 40  # the snapshot block: words 16..55
STALE_AFTER_NS, FUTURE_TOLERANCE_NS, MAX_RETRIES = 500_000_000, 10_000_000, 1000


def f64(word):
    return struct.unpack("<d", struct.pack("<Q", word))[0]


def read(name, owner):
    """(result, reason or the snapshot's words)."""
    path = "/dev/shm/" + name
    # 1. Open without blocking on a FIFO, without following a link.
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOFOLLOW)
    except FileNotFoundError:
        return NO_WRITER, path + " does not exist"
    except PermissionError:
        return PERMISSION_DENIED, "permission denied: " + path
    except OSError as e:
        if e.errno == errno.ELOOP:
            return VERSION_MISMATCH, path + " is a symbolic link, not a regular file"
        raise
    try:
        return read_open(fd, path, owner)
    finally:
        os.close(fd)


def read_open(fd, path, owner):
    # 2. A regular file of the daemon's user or ours, that nobody else may write.
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode):
        return VERSION_MISMATCH, path + " is not a regular file"
    try:
        trusted_uid = pwd.getpwnam(owner).pw_uid
    except KeyError:
        trusted_uid = None
    if st.st_uid not in (os.getuid(), trusted_uid):
        return VERSION_MISMATCH, "%s belongs to uid %d, neither %s nor this user" % (path, st.st_uid, owner)
    if st.st_mode & 0o022:
        return VERSION_MISMATCH, "%s may be written by group or others (mode %04o)" % (path, st.st_mode & 0o7777)
    # 3. Too small to hold a header: a writer is starting. Never map more
    # than the file holds.
    if st.st_size < HEADER_SIZE:
        return NO_WRITER, path + " has no header yet"
    with mmap.mmap(fd, st.st_size, mmap.MAP_SHARED, mmap.PROT_READ) as mm, memoryview(mm) as view:
        with view.cast("Q") as w:
            return read_mapped(fd, path, st.st_size, w)


def read_mapped(fd, path, size, w):
    # 4. Ours, this layout, big enough for it.
    if w[0] == 0:
        return NO_WRITER, path + ": the writer is still initialising"
    if w[0] != MAGIC or w[1] != LAYOUT_VERSION or w[3] != SNAPSHOT_SIZE or w[2] < SEGMENT_SIZE:
        return VERSION_MISMATCH, "%s: layout version %d, this reader reads %d" % (
            path, w[1] if w[0] == MAGIC else 0, LAYOUT_VERSION)
    if size < SEGMENT_SIZE:
        return VERSION_MISMATCH, "%s holds %d bytes, the layout %d" % (path, size, SEGMENT_SIZE)
    # 5. The writer's lock: free means nobody writes this segment.
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        fcntl.flock(fd, fcntl.LOCK_UN)
        return NO_WRITER, path + ": no writer holds its lock"
    except BlockingIOError:
        pass  # the writer is alive
    # The seqlock: an even sequence unchanged across the copy.
    for _ in range(MAX_RETRIES):
        s1 = w[8]
        if s1 & 1:
            time.sleep(0)
            continue
        words = [w[SNAPSHOT_WORD + i] for i in range(SNAPSHOT_WORDS)]
        if w[8] != s1:
            continue
        # The heartbeat after the copy, then the clock again.
        heartbeat = struct.unpack("<q", struct.pack("<Q", w[7]))[0]
        now = time.clock_gettime_ns(time.CLOCK_MONOTONIC)
        if heartbeat - now > FUTURE_TOLERANCE_NS:
            return NO_WRITER, path + ": heartbeat in the future"
        if s1 == 0:
            return STALE, path + ": nothing published yet"
        if now - heartbeat > STALE_AFTER_NS:
            return STALE, path + ": heartbeat %.3f s old" % ((now - heartbeat) * 1e-9)
        return OK, words
    return BUSY, path + ": the writer kept writing"


def main(argv):
    if len(argv) > 3:
        print("usage: %s [NAME [OWNER]]" % argv[0], file=sys.stderr)
        return 64
    if platform.machine() not in ("x86_64", "AMD64"):
        print("snapshot_reader.py: loads are not ordered on %s; use the C reader" % platform.machine(),
              file=sys.stderr)
        return 64
    name = argv[1] if len(argv) > 1 else "rotahrs"
    owner = argv[2] if len(argv) > 2 else "rotahrs"
    result, got = read(name, owner)
    if result != OK:
        print("%s: %s" % (NAMES[result], got))
        return result
    deg = 180.0 / math.pi
    # Offsets in the snapshot block (docs/snapshot-layout.md): words 6-8
    # pitch, roll, heading; 15-17 their 1-sigma; 20 the state.
    angles = [f64(got[i]) * deg for i in (6, 7, 8, 15, 16, 17)]
    print("ok " + " ".join("%.6f" % a for a in angles) + " %d" % got[20])
    return OK


if __name__ == "__main__":
    sys.exit(main(sys.argv))
