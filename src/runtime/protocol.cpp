#include "cpdip/runtime/protocol.hpp"

namespace cpdip::protocol {

std::string_view ToString(DecodeError e) {
  switch (e) {
    case DecodeError::kNone:
      return "none";
    case DecodeError::kSize:
      return "size";
    case DecodeError::kMagic:
      return "magic";
    case DecodeError::kVersion:
      return "version";
    case DecodeError::kType:
      return "type";
    case DecodeError::kCrc:
      return "crc";
  }
  return "?";
}

// The codec is the firmware's (firmware/src/protocol.c): one implementation
// for the rig's side and cpdip's, in C99 for the boards.

std::uint32_t Crc32(std::span<const std::uint8_t> bytes) noexcept {
  return cpdip_fw_crc32(bytes.data(), bytes.size());
}

namespace {

DecodeError FromC(int e) noexcept {
  switch (e) {
    case CPDIP_FW_OK:
      return DecodeError::kNone;
    case CPDIP_FW_E_SIZE:
      return DecodeError::kSize;
    case CPDIP_FW_E_MAGIC:
      return DecodeError::kMagic;
    case CPDIP_FW_E_VERSION:
      return DecodeError::kVersion;
    case CPDIP_FW_E_TYPE:
      return DecodeError::kType;
    default:
      return DecodeError::kCrc;
  }
}

}  // namespace

void Encode(const MeasurementDatagram& m, std::span<std::uint8_t, kMeasurementSize> out) noexcept {
  cpdip_fw_measurement c;
  c.sequence = m.sequence;
  c.status = m.status;
  c.plant_time_ns = m.plant_time_ns;
  for (int i = 0; i < 3; ++i) c.counts[i] = m.counts[i];
  c.command_sequence = m.command_sequence;
  c.applied_v = m.applied_v;
  cpdip_fw_encode_measurement(&c, out.data());
}

void Encode(const CommandDatagram& c, std::span<std::uint8_t, kCommandSize> out) noexcept {
  cpdip_fw_command d;
  d.sequence = c.sequence;
  d.flags = c.flags;
  d.runner_time_ns = c.runner_time_ns;
  d.command_v = c.command_v;
  cpdip_fw_encode_command(&d, out.data());
}

DecodeError Decode(std::span<const std::uint8_t> b, MeasurementDatagram& out) noexcept {
  cpdip_fw_measurement c;
  const DecodeError e = FromC(cpdip_fw_decode_measurement(b.data(), b.size(), &c));
  if (e != DecodeError::kNone) return e;
  out.sequence = c.sequence;
  out.status = c.status;
  out.plant_time_ns = c.plant_time_ns;
  for (int i = 0; i < 3; ++i) out.counts[i] = c.counts[i];
  out.command_sequence = c.command_sequence;
  out.applied_v = c.applied_v;
  return DecodeError::kNone;
}

DecodeError Decode(std::span<const std::uint8_t> b, CommandDatagram& out) noexcept {
  cpdip_fw_command c;
  const DecodeError e = FromC(cpdip_fw_decode_command(b.data(), b.size(), &c));
  if (e != DecodeError::kNone) return e;
  out.sequence = c.sequence;
  out.flags = c.flags;
  out.runner_time_ns = c.runner_time_ns;
  out.command_v = c.command_v;
  return DecodeError::kNone;
}

SequenceWindow::Verdict SequenceWindow::Accept(std::uint32_t seq) noexcept {
  switch (cpdip_fw_window_accept(&window_, seq)) {
    case CPDIP_FW_SEQ_NEWEST:
      return Verdict::kNewest;
    case CPDIP_FW_SEQ_LATE:
      return Verdict::kLate;
    case CPDIP_FW_SEQ_DUPLICATE:
      return Verdict::kDuplicate;
    default:
      return Verdict::kTooOld;
  }
}

}  // namespace cpdip::protocol
