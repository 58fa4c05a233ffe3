#!/usr/bin/env python3
"""The PIL image on the emulated Cortex-M4F, driven over its UART by this
script alone (CTest firmware.pil.uart; docs/codegen.md, "Processor in the
loop").

    test_pil_uart.py QEMU IMAGE.elf HOST_LIBRARY.so

The image (firmware/ports/cortex-m/pil_main.c) runs the generated fig6 float
controller behind the CMSDK UART's interrupt-driven receive; HOST_LIBRARY is
the same generated C built for this host. Everything on the wire is built and
read here from the rules of firmware/include/cpdip_fw/pil.h and
docs/protocol.md ("Over a serial line"): COBS by hand, the fields by struct,
the CRC by zlib. Checked:
  - the hello: the controller's real is a float, a calibration of instructions;
  - 2000 periods of counts (slow sines, seeded noise): every result answers
    its period, and its command, the command before the limits, the mode, the
    trip and the saturated flag are bit for bit what the host build computes
    from the same counts (a float widened to double exactly);
  - the controller drives: most commands are not 0 V, and none trips until
    the last period, whose reading is unhealthy (trip 1 on both);
  - a damaged frame (a byte flipped), line noise between frames and an empty
    frame are dropped without an answer, and the next frame is answered;
  - the finish's report: a stack high-water mark above 0 and below the
    painted 32 KB.
"""

import ctypes
import math
import os
import random
import socket
import struct
import subprocess
import sys
import tempfile
import zlib

MAGIC = b"CPIL"
HELLO, STEP, RESULT, FINISH, REPORT = 1, 2, 3, 4, 5
HEALTHY, RESET, ARM = 1, 2, 4
PERIODS = 2000


def cobs(data):
    """A frame: the datagram's COBS blocks, then the zero delimiter."""
    out = bytearray()
    block = bytearray()
    for b in data:
        if b == 0:
            out.append(len(block) + 1)
            out += block
            block = bytearray()
        else:
            block.append(b)
            if len(block) == 254:
                out.append(255)
                out += block
                block = bytearray()
    out.append(len(block) + 1)
    out += block
    out.append(0)
    return bytes(out)


def uncobs(frame):
    out = bytearray()
    i = 0
    while i < len(frame):
        code = frame[i]
        if code == 0 or i + code > len(frame):
            raise ValueError("malformed frame from the target: %s" % frame.hex())
        out += frame[i + 1:i + code]
        i += code
        if code < 255 and i < len(frame):
            out.append(0)
    return bytes(out)


def with_crc(body):
    return body + struct.pack("<I", zlib.crc32(body))


def step_message(period, counts, flags):
    return with_crc(struct.pack("<4sBBBBI3i", MAGIC, 1, STEP, flags, 0, period, *counts))


class Target:
    def __init__(self, conn):
        self.conn = conn
        self.pending = b""

    def send(self, raw):
        self.conn.sendall(raw)

    def receive(self):
        while b"\0" not in self.pending:
            got = self.conn.recv(4096)
            if not got:
                raise SystemExit("FAIL: the target closed its UART")
            self.pending += got
        frame, _, self.pending = self.pending.partition(b"\0")
        if not frame:
            return self.receive()
        msg = uncobs(frame)
        if zlib.crc32(msg[:-4]) != struct.unpack("<I", msg[-4:])[0]:
            raise SystemExit("FAIL: a message from the target fails its CRC: %s" % msg.hex())
        if msg[:4] != MAGIC or msg[4] != 1:
            raise SystemExit("FAIL: not a version-1 PIL message: %s" % msg.hex())
        return msg


class Output(ctypes.Structure):
    # cpdip_ctl_output of the float controller (codegen controller's header)
    _fields_ = [("u_v", ctypes.c_float), ("u_controller_v", ctypes.c_float),
                ("estimate", ctypes.c_float * 6), ("saturated", ctypes.c_int),
                ("mode", ctypes.c_int), ("trip", ctypes.c_int),
                ("planned", ctypes.c_void_p)]


def main():
    if len(sys.argv) != 4:
        raise SystemExit(__doc__)
    qemu, image, library = sys.argv[1:]
    host = ctypes.CDLL(library)
    Counts = ctypes.c_int32 * 3
    state = ctypes.create_string_buffer(65536)  # the host's cpdip_ctl_state, room to spare
    out = Output()
    failures = []

    def check(ok, what):
        if not ok:
            failures.append(what)
            print("FAIL:", what)

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "uart0.sock")
        server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        server.bind(path)
        server.listen(1)
        server.settimeout(30)
        # -icount shift=5: 32 ns of the emulated clock an instruction, so
        # SysTick (25 MHz) counts 0.8 ticks an instruction, the same every run
        emulator = subprocess.Popen(
            [qemu, "-M", "mps2-an386", "-cpu", "cortex-m4", "-nographic", "-monitor", "none",
             "-chardev", "socket,id=uart0,path=" + path, "-serial", "chardev:uart0",
             "-semihosting-config", "enable=on,target=native", "-icount", "shift=5",
             "-kernel", image])
        try:
            conn, _ = server.accept()
            conn.settimeout(30)
            target = Target(conn)
            hello = target.receive()
            _, _, kind, real, _, state_bytes, cal_insns, cal_ticks, stack, cpuid, _ = \
                struct.unpack("<4sBBBBIIIIII", hello)
            check(kind == HELLO and len(hello) == 32, "the first message is the 32-byte hello")
            check(real == 4, "the controller's real is a float (4 bytes), not %d" % real)
            check(cal_insns > 0 and cal_ticks > 0, "a calibration of instructions in ticks")
            check((cpuid >> 4) & 0xFFF == 0xC24, "CPUID names a Cortex-M4 (0x%08x)" % cpuid)
            print("hello: state %d bytes, %d instructions in %d ticks, stack %d bytes"
                  % (state_bytes, cal_insns, cal_ticks, stack))

            rng = random.Random(42)
            nonzero = 0
            ticks = []
            for k in range(PERIODS):
                t = k * 0.001
                counts = [round(300 * math.sin(2 * math.pi * 0.7 * t)) + rng.randint(-2, 2),
                          round(12 * math.sin(2 * math.pi * 1.3 * t)) + rng.randint(-1, 1),
                          round(6 * math.sin(2 * math.pi * 2.1 * t)) + rng.randint(-1, 1)]
                healthy = k != PERIODS - 1
                flags = (HEALTHY if healthy else 0) | (RESET | ARM if k == 0 else 0)
                c = Counts(*counts)
                if k == 0:
                    host.cpdip_ctl_reset(state, c)
                    host.cpdip_ctl_arm(state)
                host.cpdip_ctl_step(state, c, 1 if healthy else 0, ctypes.byref(out))
                if k == 1000:
                    # a damaged copy first (a payload byte flipped: its CRC fails)
                    bad = bytearray(step_message(k, counts, flags))
                    bad[14] ^= 0x40
                    target.send(cobs(bytes(bad)))
                if k == 1400:
                    # line noise between frames, an empty frame, a frame cut short
                    target.send(bytes(rng.randint(1, 255) for _ in range(40)) + b"\0\0")
                    target.send(cobs(step_message(k, counts, flags))[:9] + b"\0")
                target.send(cobs(step_message(k, counts, flags)))
                r = target.receive()
                (_, _, kind, mode, trip, period, u, u_controller, saturated, tick) = \
                    struct.unpack("<4sBBBBIddBxxxI", r[:-4])
                want_u = float(ctypes.c_float(out.u_v).value)
                want_uc = float(ctypes.c_float(out.u_controller_v).value)
                same = (kind == RESULT and period == k
                        and struct.pack("<d", u) == struct.pack("<d", want_u)
                        and struct.pack("<d", u_controller) == struct.pack("<d", want_uc)
                        and mode == out.mode and trip == out.trip
                        and bool(saturated) == bool(out.saturated))
                if not same:
                    check(False, "period %d: the target %r V (mode %d trip %d), the host %r V "
                          "(mode %d trip %d)" % (k, u, mode, trip, want_u, out.mode, out.trip))
                    break
                if u != 0.0:
                    nonzero += 1
                ticks.append(tick)
                if k < PERIODS - 1:
                    check(trip == 0, "period %d: no trip before the unhealthy reading" % k)
                    if trip:
                        break
            check(len(ticks) == PERIODS, "every period answered, in order")
            check(nonzero > 0.9 * PERIODS, "the commands drive (%d of %d not 0 V)"
                  % (nonzero, PERIODS))
            check(out.trip == 1, "the unhealthy last reading trips the controller (trip 1)")
            target.send(cobs(with_crc(struct.pack("<4sBBH", MAGIC, 1, FINISH, 0))))
            report = target.receive()
            _, _, kind, _, used, _ = struct.unpack("<4sBBHII", report)
            check(kind == REPORT, "the finish is answered by the report (nothing else was "
                  "answered: the damaged frames were dropped)")
            check(0 < used < stack, "the stack's high-water mark %d bytes within its %d"
                  % (used, stack))
            if ticks:
                per = [t * cal_insns / cal_ticks for t in ticks]
                print("instructions per step: mean %.1f, max %.1f; stack used %d bytes"
                      % (sum(per) / len(per), max(per), used))
            check(emulator.wait(timeout=30) == 0, "the image exits 0 after its report")
        finally:
            if emulator.poll() is None:
                emulator.kill()
                emulator.wait()
    if failures:
        raise SystemExit("%d failed" % len(failures))
    print("PIL over the UART: all passed")


if __name__ == "__main__":
    main()
