#include "cpdip/runtime/protocol.hpp"

#include <boost/crc.hpp>
#include <cstring>

#include "wire.hpp"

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

std::uint32_t Crc32(std::span<const std::uint8_t> bytes) noexcept {
  boost::crc_32_type crc;
  crc.process_bytes(bytes.data(), bytes.size());
  return crc.checksum();
}

namespace {

void Header(std::uint8_t* p, std::uint8_t type, std::size_t size, std::uint32_t seq) noexcept {
  wire::Put32(p, kMagic);
  p[4] = kVersion;
  p[5] = type;
  wire::Put16(p + 6, static_cast<std::uint16_t>(size));
  wire::Put32(p + 8, seq);
}

DecodeError CheckHeader(std::span<const std::uint8_t> b, std::uint8_t type,
                        std::size_t size) noexcept {
  if (b.size() != size) return DecodeError::kSize;
  const std::uint8_t* p = b.data();
  if (wire::Get32(p) != kMagic) return DecodeError::kMagic;
  if (p[4] != kVersion) return DecodeError::kVersion;
  if (p[5] != type) return DecodeError::kType;
  if (wire::Get16(p + 6) != size) return DecodeError::kSize;
  if (wire::Get32(p + size - 4) != Crc32(b.first(size - 4))) return DecodeError::kCrc;
  return DecodeError::kNone;
}

}  // namespace

void Encode(const MeasurementDatagram& m, std::span<std::uint8_t, kMeasurementSize> out) noexcept {
  std::uint8_t* p = out.data();
  Header(p, kTypeMeasurement, kMeasurementSize, m.sequence);
  wire::Put32(p + 12, m.status);
  wire::Put64(p + 16, m.plant_time_ns);
  for (int i = 0; i < 3; ++i) wire::Put32(p + 24 + 4 * i, static_cast<std::uint32_t>(m.counts[i]));
  wire::Put32(p + 36, m.command_sequence);
  wire::PutF32(p + 40, m.applied_v);
  wire::Put32(p + 44, Crc32(out.first(44)));
}

void Encode(const CommandDatagram& c, std::span<std::uint8_t, kCommandSize> out) noexcept {
  std::uint8_t* p = out.data();
  Header(p, kTypeCommand, kCommandSize, c.sequence);
  wire::Put32(p + 12, c.flags);
  wire::Put64(p + 16, c.runner_time_ns);
  wire::PutF32(p + 24, c.command_v);
  wire::Put32(p + 28, Crc32(out.first(28)));
}

DecodeError Decode(std::span<const std::uint8_t> b, MeasurementDatagram& out) noexcept {
  const DecodeError e = CheckHeader(b, kTypeMeasurement, kMeasurementSize);
  if (e != DecodeError::kNone) return e;
  const std::uint8_t* p = b.data();
  out.sequence = wire::Get32(p + 8);
  out.status = wire::Get32(p + 12);
  out.plant_time_ns = wire::Get64(p + 16);
  for (int i = 0; i < 3; ++i)
    out.counts[i] = static_cast<std::int32_t>(wire::Get32(p + 24 + 4 * i));
  out.command_sequence = wire::Get32(p + 36);
  out.applied_v = wire::GetF32(p + 40);
  return DecodeError::kNone;
}

DecodeError Decode(std::span<const std::uint8_t> b, CommandDatagram& out) noexcept {
  const DecodeError e = CheckHeader(b, kTypeCommand, kCommandSize);
  if (e != DecodeError::kNone) return e;
  const std::uint8_t* p = b.data();
  out.sequence = wire::Get32(p + 8);
  out.flags = wire::Get32(p + 12);
  out.runner_time_ns = wire::Get64(p + 16);
  out.command_v = wire::GetF32(p + 24);
  return DecodeError::kNone;
}

SequenceWindow::Verdict SequenceWindow::Accept(std::uint32_t seq) noexcept {
  if (!any_) {
    any_ = true;
    first_ = newest_ = seq;
    seen_ = 1;
    return Verdict::kNewest;
  }
  // serial-number arithmetic: the signed distance from the newest
  const auto ahead = static_cast<std::int32_t>(seq - newest_);
  if (ahead > 0) {
    seen_ = ahead >= 64 ? 0 : seen_ << ahead;
    seen_ |= 1;
    newest_ = seq;
    return Verdict::kNewest;
  }
  const auto behind = static_cast<std::uint32_t>(-static_cast<std::int64_t>(ahead));
  if (behind >= 64) return Verdict::kTooOld;
  const std::uint64_t bit = 1ull << behind;
  if (seen_ & bit) return Verdict::kDuplicate;
  seen_ |= bit;
  return Verdict::kLate;
}

}  // namespace cpdip::protocol
