"""LCM log events with their logger timestamps, and RIG_STATUS's leading fields, read here without
liblcm's Python binding (the tests need the time each message was received, which rig-logcsv does
not give). Imported by the supervision tests."""
import struct

SYNC = 0xEDA1DA01


def events(path):
    """(timestamp us, channel, data) of each whole event, in order; stops at the first that is not."""
    with open(path, "rb") as f:
        b = f.read()
    i = 0
    while i + 28 <= len(b):
        sync, _num, ts, chlen, dlen = struct.unpack(">IqqII", b[i:i + 28])
        end = i + 28 + chlen + dlen
        if sync != SYNC or end > len(b):
            return
        yield ts, b[i + 28:i + 28 + chlen].decode(), b[i + 28 + chlen:end]
        i = end


def status(data):
    """RIG_STATUS: (utime, seq, mode, law, fault) after the 8-byte fingerprint."""
    utime, seq, mode, n = struct.unpack(">qqbi", data[8:29])
    law = data[29:29 + n - 1].decode()
    (fault,) = struct.unpack(">i", data[29 + n:33 + n])
    return utime, seq, mode, law, fault


class Checks:
    """ok / not ok lines as common.bash prints them; failed counts the not ok ones."""

    def __init__(self):
        self.failed = 0

    def __call__(self, ok, what):
        self.failed += not ok
        print(("ok - " if ok else "not ok - ") + what)
