// The protocol over a serial line (runtime/serial.hpp, the firmware's host
// port firmware/ports/host/serial.c): the target's text, the rate a period
// needs (the figures by hand from docs/protocol.md: a 48-byte measurement is
// a 50-byte frame, 10 bits a byte at 8N1), and the runner's side on a
// pseudo-terminal pair, the test playing the rig on the other end with the
// protocol's codec and the page's framing rule written out here.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "cpdip/core/error.hpp"
#include "cpdip/runtime/protocol.hpp"
#include "cpdip/runtime/serial.hpp"

namespace cpdip::serial_test {
namespace {

std::string ErrorOf(const auto& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(SerialLine, TheTargetNamesADeviceAndItsRate) {
  const rt::SerialLine a = rt::ParseSerialTarget("serial:/dev/ttyACM0", "--plant");
  EXPECT_EQ(a.path, "/dev/ttyACM0");
  EXPECT_EQ(a.baud, 921600);
  const rt::SerialLine b = rt::ParseSerialTarget("serial:/dev/pts/3?baud=2000000", "--plant");
  EXPECT_EQ(b.path, "/dev/pts/3");
  EXPECT_EQ(b.baud, 2000000);
  for (const auto& [text, why] : std::vector<std::pair<std::string, std::string>>{
           {"serial:", "no device path"},
           {"serial:?baud=9600", "no device path"},
           {"serial:/dev/x?speed=9600", "the only option is baud=N"},
           {"serial:/dev/x?baud=fast", "baud \"fast\" is not a whole number"},
           {"serial:/dev/x?baud=-5", "baud \"-5\" is not a whole number"},
           {"tty:/dev/x", "not a serial line"}}) {
    const std::string given =
        text;  // (a structured binding is not captured before C++20's P1091 in clang)
    const std::string m = ErrorOf([&] { rt::ParseSerialTarget(given, "--plant"); });
    EXPECT_NE(m.find("--plant " + given + ": " + why), std::string::npos) << m;
  }
}

// 1 kHz: a 50-byte frame each period is 50 000 bytes/s, 500 000 baud at 8N1
TEST(SerialLine, ARateTooSlowForThePeriodIsRefusedWithTheFigures) {
  const rt::SerialBudget b = rt::SerialBudgetOf(921600, 1e-3);
  EXPECT_DOUBLE_EQ(b.line_bytes_per_s, 92160.0);
  EXPECT_DOUBLE_EQ(b.needed_bytes_per_s, 50000.0);
  EXPECT_EQ(b.needed_baud, 500000);
  rt::SerialLine line = rt::ParseSerialTarget("serial:/dev/x?baud=115200", "--plant");
  const std::string slow = ErrorOf([&] { rt::CheckSerialLine(line, 1e-3, "--plant"); });
  EXPECT_NE(slow.find("115200 baud carries 11520 bytes/s (8N1), and the measurement's 50-byte "
                      "frame every 0.001 s needs 50000 bytes/s: at least 500000 baud"),
            std::string::npos)
      << slow;
  line.baud = 460800;
  EXPECT_NE(ErrorOf([&] { rt::CheckSerialLine(line, 1e-3, "--plant"); }).find("at least 500000"),
            std::string::npos);
  EXPECT_EQ(ErrorOf([&] { rt::CheckSerialLine(line, 2e-3, "--plant"); }), "(accepted)");
  line.baud = 921600;
  EXPECT_EQ(ErrorOf([&] { rt::CheckSerialLine(line, 1e-3, "--plant"); }), "(accepted)");
  line.baud = 12345;
  EXPECT_NE(ErrorOf([&] {
              rt::CheckSerialLine(line, 1e-3, "--plant");
            }).find("12345 baud is not a rate this host can set"),
            std::string::npos);
}

TEST(SerialLine, ADeviceThatIsNotATerminalIsRefused) {
  const std::string null = ErrorOf([] {
    rt::SerialPlant p(rt::SerialLine{"/dev/null", 921600, "serial:/dev/null"});
  });
  EXPECT_NE(null.find("serial:/dev/null: cannot open /dev/null as a serial line: it is not a "
                      "terminal"),
            std::string::npos)
      << null;
  const std::string none = ErrorOf([] {
    rt::SerialPlant p(rt::SerialLine{"/nonexistent/tty", 921600, "x"});
  });
  EXPECT_NE(none.find("No such file or directory"), std::string::npos) << none;
}

// the page's framing rule (docs/protocol.md, "Over a serial line")
std::vector<std::uint8_t> Frame(const std::vector<std::uint8_t>& d) {
  std::vector<std::uint8_t> out, piece;
  std::vector<std::uint8_t> with_zero = d;
  with_zero.push_back(0);
  for (std::uint8_t b : with_zero) {
    if (b == 0) {
      out.push_back(static_cast<std::uint8_t>(piece.size() + 1));
      out.insert(out.end(), piece.begin(), piece.end());
      piece.clear();
    } else {
      piece.push_back(b);
    }
  }
  out.push_back(0);
  return out;
}

// a pty pair, raw on both sides; the master is the rig's end
struct Pty {
  int master = -1, slave = -1;
  std::string name;
  Pty() {
    std::array<char, 128> n{};
    EXPECT_EQ(openpty(&master, &slave, n.data(), nullptr, nullptr), 0);
    name = n.data();
    termios t{};
    tcgetattr(slave, &t);
    cfmakeraw(&t);
    tcsetattr(slave, TCSANOW, &t);
    fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
  }
  ~Pty() {
    if (master >= 0) close(master);
    if (slave >= 0) close(slave);
  }
  void Send(const std::vector<std::uint8_t>& bytes) const {
    ASSERT_EQ(write(master, bytes.data(), bytes.size()), static_cast<ssize_t>(bytes.size()));
  }
  std::vector<std::uint8_t> Drain() const {
    std::vector<std::uint8_t> all;
    std::array<std::uint8_t, 512> buf;
    for (;;) {
      const ssize_t n = read(master, buf.data(), buf.size());
      if (n <= 0) break;
      all.insert(all.end(), buf.begin(), buf.begin() + n);
    }
    return all;
  }
};

std::vector<std::uint8_t> MeasurementBytes(std::uint32_t seq, std::int32_t x) {
  protocol::MeasurementDatagram m;
  m.sequence = seq;
  m.status = protocol::kStatusHealthy;
  m.counts = {x, -7, 0};
  std::array<std::uint8_t, protocol::kMeasurementSize> b;
  protocol::Encode(m, b);
  return {b.begin(), b.end()};
}

// the pty's line discipline hands bytes over at once, but not within the
// same instant as the write: wait for them, bounded
template <class F>
bool Eventually(F&& f) {
  for (int i = 0; i < 2000; ++i) {
    if (f()) return true;
    usleep(1000);
  }
  return false;
}

TEST(SerialPlant, MeasurementsInCommandsOutDamageCountedAndAHangUpIsSilence) {
  Pty pty;
  rt::SerialPlant plant(rt::SerialLine{pty.name, 921600, "serial:" + pty.name});
  // (the zero the link sends when it opens, to end a half-read frame)
  EXPECT_TRUE(Eventually([&] { return !pty.Drain().empty(); }));
  // a measurement, framed by the page's rule
  pty.Send(Frame(MeasurementBytes(1, 120)));
  Measurement m;
  ASSERT_TRUE(Eventually([&] {
    m = plant.Read();
    return plant.fresh();
  }));
  EXPECT_EQ(m.positions[0], 120);
  EXPECT_EQ(m.positions[1], -7);
  EXPECT_EQ(plant.packets().received, 1u);
  // a command out: one frame that deframes, by the page's rule, to a valid command
  plant.SetArmed(true);
  plant.Write(-2.5);
  std::vector<std::uint8_t> line;
  ASSERT_TRUE(Eventually([&] {
    const auto more = pty.Drain();
    line.insert(line.end(), more.begin(), more.end());
    return line.size() >= 34u;
  }));
  ASSERT_EQ(line.size(), 34u);
  EXPECT_EQ(line.back(), 0u);
  std::vector<std::uint8_t> datagram;
  {
    // decoding by the page: a code byte c, c - 1 data bytes, a zero between blocks
    std::size_t i = 0;
    while (line[i] != 0) {
      const std::uint8_t c = line[i++];
      for (int k = 1; k < c; ++k) datagram.push_back(line[i++]);
      if (line[i] != 0) datagram.push_back(0);
    }
  }
  protocol::CommandDatagram c;
  ASSERT_EQ(protocol::Decode(std::span<const std::uint8_t>(datagram), c),
            protocol::DecodeError::kNone);
  EXPECT_EQ(c.command_v, -2.5f);
  EXPECT_EQ(c.flags & protocol::kFlagArm, protocol::kFlagArm);
  // damage: a frame cut short, a frame too long, noise that decodes to a
  // datagram failing its checks; then a good one
  // (a block of 4 data bytes that the delimiter cuts after 2)
  const std::vector<std::uint8_t> bad = {0x05, 0x11, 0x22, 0x00};
  std::vector<std::uint8_t> long_one(1, 0xFF);
  long_one.insert(long_one.end(), 80, 0x41);
  long_one.push_back(0);
  const std::vector<std::uint8_t> noise = {0x03, 0x11, 0x22, 0x00};
  pty.Send(bad);
  pty.Send(long_one);
  pty.Send(noise);
  pty.Send(Frame(MeasurementBytes(3, 300)));
  ASSERT_TRUE(Eventually([&] {
    m = plant.Read();
    return plant.fresh();
  }));
  EXPECT_EQ(m.positions[0], 300);
  const rt::PacketCounts p = plant.packets();
  EXPECT_EQ(p.framing_errors, 2u);  // cut short, too long
  EXPECT_EQ(p.rejected, 1u);        // the noise: a datagram of 2 bytes
  EXPECT_EQ(p.received, 2u);
  EXPECT_EQ(p.link_failures, 0u);
  // the rig's end gone: reads fail (counted), nothing fresh, no hang
  close(pty.master);
  pty.master = -1;
  for (int i = 0; i < 5; ++i) {
    plant.Read();
    EXPECT_FALSE(plant.fresh());
  }
  EXPECT_GE(plant.packets().link_failures, 1u);
  plant.Write(0.0);  // a send into a gone line: counted, never a crash
}

}  // namespace
}  // namespace cpdip::serial_test
