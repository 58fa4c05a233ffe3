// libFuzzer target: any bytes given to the protocol's decoders, and to the
// processor-in-the-loop messages' (cpdip_fw/pil.h), either decode (and then
// re-encode to exactly the same bytes: the formats have no slack) or are
// rejected with a reason; the sequence window takes any sequence. Anything
// else (a crash, a sanitizer report) is a bug.

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "cpdip/runtime/protocol.hpp"
#include "cpdip_fw/pil.h"
#include "cpdip_fw/plant.h"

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
  cpdip_fw_pil_message pil;
  if (cpdip_fw_pil_decode(data, size, &pil) == CPDIP_FW_OK) {
    std::array<std::uint8_t, CPDIP_FW_PIL_MAX_SIZE> again{};
    if (cpdip_fw_pil_encode(&pil, again.data(), again.size()) != static_cast<long>(size) ||
        std::memcmp(again.data(), data, size) != 0) {
      std::abort();
    }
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
  // the firmware's plant side (firmware/src/plant.c) on the same bytes, as
  // datagrams of every length from two senders: the drive stays a finite
  // voltage within its range whatever arrives
  cpdip_fw_plant plant;
  const cpdip_fw_plant_config config{20u, 10.0f};
  cpdip_fw_plant_init(&plant, &config);
  cpdip_fw_peer a{}, b{};
  a.size = b.size = 4;
  b.bytes[0] = 1;
  std::uint64_t k = 0;
  for (std::size_t i = 0; i < size; i += p::kCommandSize, ++k) {
    const std::size_t n = std::min(size - i, p::kCommandSize);
    cpdip_fw_plant_receive(&plant, data + i, n, (data[i] & 1u) ? &b : &a, k);
    cpdip_fw_plant_watchdog(&plant, k);
    if (!(plant.drive_v >= -10.0f && plant.drive_v <= 10.0f)) std::abort();
  }
  return 0;
}
