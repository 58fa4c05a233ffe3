#pragma once
/// @file
/// The network plant protocol over a serial line (docs/protocol.md, "Over a
/// serial line"): a UART, a USB-CDC port or a pseudo-terminal, opened raw
/// at 8N1 without flow control, each datagram a COBS frame. The line and the
/// frames are the firmware's host port (firmware/ports/host/serial.c), the
/// one implementation `plant serve --serial` runs too.

#include <cstdint>
#include <string>
#include <string_view>

#include "cpdip/runtime/protocol_plant.hpp"

namespace cpdip::rt {

/// A serial device and its rate.
struct SerialLine {
  static constexpr long kDefaultBaud = 921600;
  std::string path;
  long baud = kDefaultBaud;
  std::string text;  ///< as given, for messages
};

/// "serial:PATH" or "serial:PATH?baud=N" (921600 unless given). InputError
/// naming `what` (the option) and the text otherwise.
SerialLine ParseSerialTarget(std::string_view text, std::string_view what);

/// The bytes a second the line carries (8N1: 10 bits a byte) and the most
/// the protocol needs of it at `period_s` (the longer frame, a measurement's,
/// each period).
struct SerialBudget {
  double line_bytes_per_s = 0.0;
  double needed_bytes_per_s = 0.0;
  long needed_baud = 0;
};
SerialBudget SerialBudgetOf(long baud, double period_s);

/// InputError naming `what`, the device and the figures unless the host can
/// set the line to `line.baud` and it carries the protocol at `period_s`.
void CheckSerialLine(const SerialLine& line, double period_s, std::string_view what);

/// What a failed cpdip_fw_serial_open (firmware/ports/host/serial.h) of
/// `line` means: "TEXT: cannot open PATH as a serial line: WHY".
std::string SerialOpenError(const SerialLine& line, int code);

/// The runner's side over a serial line: the other end is the rig.
class SerialPlant final : public ProtocolPlant {
 public:
  /// Opens the device now: InputError naming it and why (not a terminal, no
  /// such device, a rate the host cannot set).
  explicit SerialPlant(const SerialLine& line);
};

}  // namespace cpdip::rt
