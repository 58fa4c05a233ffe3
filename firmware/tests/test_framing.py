#!/usr/bin/env python3
"""The serial framing (firmware/src/framing.c) against docs/protocol.md's
rules, written out here in Python: the datagrams built by struct and
zlib.crc32 from the page's tables, framed and deframed by this file's own
reading of "Over a serial line", and the C code (through frame_tool) held to
the same bytes and the same verdicts, on the page's worked example, on
random datagrams, and on streams damaged as a line damages them.

usage: test_framing.py FRAME_TOOL docs/protocol.md"""

import random
import re
import struct
import subprocess
import sys
import zlib

MAX_DATAGRAM = 64  # "more than 64 bytes (the longest datagram a receiver takes)"


def frame(datagram: bytes) -> bytes:
    """The page's encoding: a zero after the datagram, cut at its zeros, each
    piece its length + 1 then its bytes; then the delimiter."""
    out = b""
    for piece in (datagram + b"\x00").split(b"\x00")[:-1]:
        assert len(piece) < 254
        out += bytes([len(piece) + 1]) + piece
    return out + b"\x00"


def deframe(line: bytes):
    """The page's decoding, as events: ("frame", bytes) or ("malformed",),
    and the counts (frames, cut short, too long, bytes thrown away)."""
    events, counts = [], [0, 0, 0, 0]
    data, left, in_frame, zero_after, discarding = bytearray(), 0, False, False, False
    for b in line:
        if discarding:
            if b == 0:
                discarding = False
                data, left, in_frame = bytearray(), 0, False
            else:
                counts[3] += 1
            continue
        if b == 0:
            if in_frame and left == 0 and data:
                events.append(("frame", bytes(data)))
                counts[0] += 1
            elif in_frame:  # cut short inside a block, or no datagram in it
                events.append(("malformed",))
                counts[1] += 1
            data, left, in_frame = bytearray(), 0, False  # zeros in a row: skipped
            continue
        if left > 0:
            left -= 1
            add = [b]
        else:
            add = [0] if in_frame and zero_after else []
            in_frame, left, zero_after = True, b - 1, b != 0xFF
        for byte in add:
            if len(data) >= MAX_DATAGRAM:
                events.append(("malformed",))
                counts[2] += 1
                discarding = True
                break
            data.append(byte)
    return events, counts


def command(seq, armed, t_ns, volts):
    body = struct.pack("<4sBBHIIQf", b"CPDP", 1, 2, 32, seq, 1 if armed else 0, t_ns, volts)
    return body + struct.pack("<I", zlib.crc32(body))


def measurement(seq, status, t_ns, counts, applied_seq, volts):
    body = struct.pack("<4sBBHIIQiiiIf", b"CPDP", 1, 1, 48, seq, status, t_ns, *counts,
                       applied_seq, volts)
    return body + struct.pack("<I", zlib.crc32(body))


def tool(args, stdin=None):
    r = subprocess.run([TOOL] + args, input=stdin, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return r.stdout


def tool_deframe(line: bytes):
    out = tool(["decode"], line.hex()).splitlines()
    events = [("frame", bytes.fromhex(l.split()[1])) if l.startswith("frame") else ("malformed",)
              for l in out[:-1]]
    counts = [int(v) for v in out[-1].split()[1:]]
    return events, counts


failures = 0


def check(ok, what):
    global failures
    if not ok:
        failures += 1
        print("FAIL", what)


TOOL, PAGE = sys.argv[1], sys.argv[2]

# 1. the page's worked example: its bytes are the rule's, and the code's
text = open(PAGE, encoding="utf-8").read()
section = text[text.index("**Worked example.**"):text.index("**The line.**")]
m = re.search(r"datagram((?:\s+[0-9a-f]{2})+)\s+frame((?:\s+[0-9a-f]{2})+)", section)
check(m is not None, "the page's worked example has a datagram and a frame")
example = bytes.fromhex("".join(m.group(1).split()))
example_frame = bytes.fromhex("".join(m.group(2).split()))
check(example == open(PAGE.replace("docs/protocol.md", "fuzz/datagram_corpus/command.bin"),
                      "rb").read(), "the example is the seed command")
check(example == command(8, True, 2_000_000, -1.25), "the example is the command struct builds")
check(frame(example) == example_frame, "the page's frame is its rule's")
check(tool(["encode", example.hex()]).strip() == example_frame.hex(), "the code frames the example")
check(tool_deframe(example_frame)[0] == [("frame", example)], "the code deframes the example")

# 2. random datagrams of both kinds (zeros are most of their bytes), each
# framed as the rule says, and a stream of them back to back
rng = random.Random(7)
datagrams = []
for i in range(400):
    if i % 2:
        datagrams.append(command(rng.getrandbits(32) if i % 3 else i, rng.random() < 0.5,
                                 rng.getrandbits(40), rng.uniform(-10, 10)))
    else:
        datagrams.append(measurement(i, rng.getrandbits(4), rng.getrandbits(40),
                                     [rng.randint(-3, 3), rng.randint(-2**31, 2**31 - 1), 0],
                                     rng.getrandbits(8), rng.choice([0.0, 1.5, -7.25])))
for d in datagrams[:60]:
    check(tool(["encode", d.hex()]).strip() == frame(d).hex(), f"the code frames {d.hex()}")
check(tool(["encode", ""]).strip() == "invalid", "no frame of no datagram")
check(tool(["encode", "11" * 65]).strip() == "invalid", "no frame over 64 bytes")
check(tool(["encode", "11" * 64]).strip() == frame(b"\x11" * 64).hex(), "a 64-byte datagram frames")
stream = b"\x00" + b"".join(frame(d) for d in datagrams)
events, counts = tool_deframe(stream)
check(events == [("frame", d) for d in datagrams] and counts == [len(datagrams), 0, 0, 0],
      f"400 frames back to back come out whole: {counts}")

# 3. a line's damage between the ends: bytes dropped, flipped, inserted, and
# noise between frames; the code's events and counts are the rule's
for trial in range(40):
    line = bytearray()
    for d in datagrams[trial * 10:(trial + 1) * 10]:
        if rng.random() < 0.3:
            line += bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 90)))  # noise
        line += frame(d)
    for _ in range(rng.randint(0, 8)):
        at = rng.randrange(len(line))
        kind = rng.choice(["drop", "flip", "insert", "zero"])
        if kind == "drop":
            del line[at]
        elif kind == "flip":
            line[at] ^= 1 << rng.randrange(8)
        elif kind == "insert":
            line.insert(at, rng.getrandbits(8))
        else:
            line[at] = 0
    want = deframe(bytes(line))
    got = tool_deframe(bytes(line))
    check(got == want, f"trial {trial}: the code's verdicts are the rule's ({got[1]} vs {want[1]})")
    check(all(len(e[1]) <= MAX_DATAGRAM for e in got[0] if e[0] == "frame"),
          f"trial {trial}: no frame over 64 bytes")
    # every frame a damaged line still carries whole, after a delimiter (or
    # at the start), comes out
    whole = [d for d in datagrams[trial * 10:(trial + 1) * 10]
             if b"\x00" + frame(d) in bytes(line) or bytes(line).startswith(frame(d))]
    frames = [e[1] for e in got[0] if e[0] == "frame"]
    check(all(d in frames for d in whole), f"trial {trial}: the undamaged frames come out")

print(f"framing: {failures} failure(s)")
sys.exit(1 if failures else 0)
