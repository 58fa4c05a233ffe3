// libFuzzer target: any bytes given to the protocol's decoders either decode
// (and then re-encode to exactly the same bytes: the format has no slack) or
// are rejected with a reason; the sequence window takes any sequence. Anything
// else (a crash, a sanitizer report) is a bug.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "cpdip/runtime/protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace p = cpdip::protocol;
  const std::span<const std::uint8_t> bytes(data, size);
  p::MeasurementDatagram m;
  if (p::Decode(bytes, m) == p::DecodeError::kNone) {
    std::array<std::uint8_t, p::kMeasurementSize> again;
    p::Encode(m, again);
    if (std::memcmp(again.data(), data, size) != 0) std::abort();
  }
  p::CommandDatagram c;
  if (p::Decode(bytes, c) == p::DecodeError::kNone) {
    std::array<std::uint8_t, p::kCommandSize> again;
    p::Encode(c, again);
    if (std::memcmp(again.data(), data, size) != 0) std::abort();
  }
  // the bytes as a stream of sequence numbers: each verdict is one of four,
  // and one seen once is never new again
  p::SequenceWindow w;
  for (std::size_t i = 0; i + 4 <= size; i += 4) {
    std::uint32_t seq;
    std::memcpy(&seq, data + i, 4);
    w.Accept(seq);
    if (w.Accept(seq) == p::SequenceWindow::Verdict::kNewest) std::abort();
  }
  return 0;
}
