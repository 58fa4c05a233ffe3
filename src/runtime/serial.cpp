#include "cpdip/runtime/serial.hpp"

#include <fmt/format.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "cpdip/core/error.hpp"
#include "cpdip/runtime/protocol.hpp"
#include "cpdip_fw/framing.h"
#include "serial.h"  // the firmware's host port (firmware/ports/host)

namespace cpdip::rt {

namespace {

// the rates cpdip_fw_serial_speed knows, slowest first
constexpr std::array<long, 16> kRateValues = {9600,    19200,   38400,   57600,  115200,  230400,
                                              460800,  500000,  576000,  921600, 1000000, 1152000,
                                              1500000, 2000000, 3000000, 4000000};
constexpr std::string_view kRates =
    "9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 576000, 921600, 1000000, "
    "1152000, 1500000, 2000000, 3000000, 4000000";

// the line, open, and its frames: the firmware's host port
class SerialLink final : public DatagramLink {
 public:
  explicit SerialLink(const SerialLine& line) {
    const int e = cpdip_fw_serial_open(&s_, line.path.c_str(), line.baud);
    if (e != 0) throw InputError(SerialOpenError(line, e));
  }
  ~SerialLink() override { cpdip_fw_serial_close(&s_); }
  SerialLink(const SerialLink&) = delete;
  SerialLink& operator=(const SerialLink&) = delete;

  bool Send(std::span<const std::uint8_t> datagram) noexcept override {
    return cpdip_fw_serial_send(&s_, datagram.data(), datagram.size()) == CPDIP_FW_OK;
  }
  long Receive(std::span<std::uint8_t> buffer) noexcept override {
    const long n = cpdip_fw_serial_receive(&s_, buffer.data(), buffer.size());
    return n >= 0 ? n : kNone;  // (a device gone: counted, and the rig falls silent)
  }
  std::uint64_t framing_errors() const noexcept override {
    return static_cast<std::uint64_t>(s_.deframer.truncated) + s_.deframer.oversize;
  }
  std::uint64_t link_failures() const noexcept override { return s_.receive_failed; }

 private:
  cpdip_fw_serial s_{};
};

}  // namespace

SerialLine ParseSerialTarget(std::string_view text, std::string_view what) {
  const auto bad = [&](std::string_view why) {
    return InputError(fmt::format(
        "{} {}: {}; expected serial:PATH or serial:PATH?baud=N (serial:/dev/ttyACM0?baud=921600)",
        what, text, why));
  };
  constexpr std::string_view kScheme = "serial:";
  if (!text.starts_with(kScheme)) throw bad("not a serial line");
  SerialLine line;
  line.text = std::string(text);
  std::string_view rest = text.substr(kScheme.size());
  const std::size_t q = rest.find('?');
  line.path = std::string(rest.substr(0, q));
  if (line.path.empty()) throw bad("no device path");
  if (q != std::string_view::npos) {
    const std::string_view query = rest.substr(q + 1);
    constexpr std::string_view kBaud = "baud=";
    if (!query.starts_with(kBaud)) throw bad("the only option is baud=N");
    const std::string digits(query.substr(kBaud.size()));
    char* end = nullptr;
    errno = 0;
    const long baud = digits.empty() ? -1 : std::strtol(digits.c_str(), &end, 10);
    if (digits.empty() || *end != '\0' || errno != 0 || baud <= 0) {
      throw bad(fmt::format("baud \"{}\" is not a whole number of bits per second", digits));
    }
    line.baud = baud;
  }
  return line;
}

SerialBudget SerialBudgetOf(long baud, double period_s) {
  SerialBudget b;
  b.line_bytes_per_s = static_cast<double>(baud) / 10.0;  // 8N1: a start, 8 data, a stop bit
  b.needed_bytes_per_s =
      static_cast<double>(CPDIP_FW_FRAME_SIZE(protocol::kMeasurementSize)) / period_s;
  b.needed_baud = static_cast<long>(std::ceil(10.0 * b.needed_bytes_per_s));
  return b;
}

void CheckSerialLine(const SerialLine& line, double period_s, std::string_view what) {
  if (cpdip_fw_serial_speed(line.baud) == 0) {
    throw InputError(fmt::format("{} {}: {} baud is not a rate this host can set (one of {})", what,
                                 line.text, line.baud, kRates));
  }
  const SerialBudget b = SerialBudgetOf(line.baud, period_s);
  if (b.line_bytes_per_s < b.needed_bytes_per_s) {
    // the slowest rate the host can set that does
    long enough = 0;
    for (long r : kRateValues) {
      if (r >= b.needed_baud && cpdip_fw_serial_speed(r) != 0) {
        enough = r;
        break;
      }
    }
    throw InputError(fmt::format(
        "{} {}: {} baud carries {:g} bytes/s (8N1), and the measurement's {}-byte frame every {:g} "
        "s needs {:g} bytes/s: at least {} baud ({})",
        what, line.text, line.baud, b.line_bytes_per_s,
        CPDIP_FW_FRAME_SIZE(protocol::kMeasurementSize), period_s, b.needed_bytes_per_s,
        b.needed_baud,
        enough > 0 ? fmt::format("{} does", enough)
                   : std::string("no rate this host can set does: a longer period")));
  }
}

std::string SerialOpenError(const SerialLine& line, int code) {
  return fmt::format(
      "{}: cannot open {} as a serial line: {}", line.text, line.path,
      code == CPDIP_FW_E_INVALID
          ? fmt::format("{} baud is not a rate this host can set (one of {})", line.baud, kRates)
      : code == -ENOTTY ? std::string("it is not a terminal")
                        : std::string(std::strerror(-code)));
}

SerialPlant::SerialPlant(const SerialLine& line)
    : ProtocolPlant(std::make_unique<SerialLink>(line)) {}

}  // namespace cpdip::rt
