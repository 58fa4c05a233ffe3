#pragma once
/// @file
/// The network plant protocol (docs/protocol.md is its full description, for
/// firmware): UDP datagrams, little-endian, version 1, each with a sequence
/// number, a time stamp and a CRC-32 (IEEE 802.3, as zlib's crc32) over every
/// byte before it.
///
///   measurement (plant -> runner, 48 bytes)      command (runner -> plant, 32 bytes)
///    0 u32 magic "CPDP"                            0 u32 magic "CPDP"
///    4 u8  version = 1                             4 u8  version = 1
///    5 u8  type = 1                                5 u8  type = 2
///    6 u16 size = 48                               6 u16 size = 32
///    8 u32 sequence                                8 u32 sequence
///   12 u32 status bits                            12 u32 flags (bit 0: armed)
///   16 u64 plant time, ns                         16 u64 runner time, ns
///   24 i32 counts[3]: cart, link 1, link 2        24 f32 command, V
///   36 u32 sequence of the command applied        28 u32 CRC-32 of bytes 0..27
///   40 f32 the drive's command now, V
///   44 u32 CRC-32 of bytes 0..43
///
/// A datagram whose size, magic, version, type or CRC is wrong is rejected
/// (Decode says which); so is one that repeats a sequence number already
/// seen (SequenceWindow). Nothing here allocates or throws.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "cpdip_fw/protocol.h"

namespace cpdip::protocol {

inline constexpr std::uint32_t kMagic = 0x50445043;  // "CPDP" as bytes on the wire
inline constexpr std::uint8_t kVersion = 1;
inline constexpr std::uint8_t kTypeMeasurement = 1;
inline constexpr std::uint8_t kTypeCommand = 2;
inline constexpr std::size_t kMeasurementSize = 48;
inline constexpr std::size_t kCommandSize = 32;

/// Status bits of a measurement.
enum StatusBits : std::uint32_t {
  kStatusHealthy = 1u << 0,   ///< the encoders read without fault
  kStatusArmed = 1u << 1,     ///< the drive follows the commands
  kStatusWatchdog = 1u << 2,  ///< the plant's watchdog zeroed the drive (no valid command)
  kStatusHeld = 1u << 3,      ///< the links are held (by hand) until the first armed command
};

/// Flags of a command.
enum CommandFlags : std::uint32_t {
  kFlagArm = 1u << 0,  ///< drive the command; clear: 0 V and disarmed
};

struct MeasurementDatagram {
  std::uint32_t sequence = 0;
  std::uint32_t status = 0;
  std::uint64_t plant_time_ns = 0;
  std::array<std::int32_t, 3> counts{};  ///< cart, link 1, link 2 encoders
  std::uint32_t command_sequence = 0;    ///< the last command the drive applied
  float applied_v = 0.0f;                ///< what the drive applies now
};

struct CommandDatagram {
  std::uint32_t sequence = 0;
  std::uint32_t flags = 0;
  std::uint64_t runner_time_ns = 0;
  float command_v = 0.0f;
};

enum class DecodeError { kNone, kSize, kMagic, kVersion, kType, kCrc };
std::string_view ToString(DecodeError e);

/// CRC-32 (IEEE 802.3, reflected, init and final xor 0xFFFFFFFF: zlib's
/// crc32). "123456789" gives 0xCBF43926.
std::uint32_t Crc32(std::span<const std::uint8_t> bytes) noexcept;

void Encode(const MeasurementDatagram& m, std::span<std::uint8_t, kMeasurementSize> out) noexcept;
void Encode(const CommandDatagram& c, std::span<std::uint8_t, kCommandSize> out) noexcept;
/// Decodes `bytes` as a whole datagram; kNone on success, else the first
/// check that failed (size, magic, version, type, CRC), `out` untouched.
DecodeError Decode(std::span<const std::uint8_t> bytes, MeasurementDatagram& out) noexcept;
DecodeError Decode(std::span<const std::uint8_t> bytes, CommandDatagram& out) noexcept;

/// Which sequence numbers were seen, over a sliding window of 64 (as IPsec's
/// anti-replay window), in serial-number arithmetic (a 32-bit wrap is fine).
class SequenceWindow {
 public:
  enum class Verdict {
    kNewest,     ///< newer than every one seen: use it
    kLate,       ///< older than the newest, not seen before: count, do not use
    kDuplicate,  ///< seen before (a duplicate or a replay): reject
    kTooOld,     ///< older than the window: reject
  };
  /// Classifies `seq` and records it as seen.
  Verdict Accept(std::uint32_t seq) noexcept;
  bool any() const noexcept { return window_.any != 0; }
  std::uint32_t newest() const noexcept { return window_.newest; }
  /// Sequence numbers from the first seen to the newest: what was sent.
  std::uint64_t span() const noexcept {
    return window_.any ? window_.newest - window_.first + 1ull : 0ull;
  }

 private:
  cpdip_fw_window window_{0, 0, 0, 0};  ///< the firmware's (firmware/src/protocol.c)
};

}  // namespace cpdip::protocol
