#pragma once
// Little-endian fields in byte buffers, for the protocol and the log: byte by
// byte, so the layout does not depend on the host or on alignment.

#include <bit>
#include <cstdint>

namespace cpdip::wire {

inline void Put16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void Put32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void Put64(std::uint8_t* p, std::uint64_t v) noexcept {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void PutF32(std::uint8_t* p, float v) noexcept { Put32(p, std::bit_cast<std::uint32_t>(v)); }
inline void PutF64(std::uint8_t* p, double v) noexcept {
  Put64(p, std::bit_cast<std::uint64_t>(v));
}

inline std::uint16_t Get16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::uint32_t Get32(const std::uint8_t* p) noexcept {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}
inline std::uint64_t Get64(const std::uint8_t* p) noexcept {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return v;
}
inline float GetF32(const std::uint8_t* p) noexcept { return std::bit_cast<float>(Get32(p)); }
inline double GetF64(const std::uint8_t* p) noexcept { return std::bit_cast<double>(Get64(p)); }

}  // namespace cpdip::wire
