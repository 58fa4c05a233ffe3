// libFuzzer target: any bytes off a serial line through the deframer
// (firmware/src/framing.c): it never crashes or reads past itself, a frame
// it completes is always a datagram's length (1 .. CPDIP_FW_FRAME_MAX_DATAGRAM),
// every frame and every malformed one is counted, and a frame re-encoded
// decodes to the same datagram. Anything else is a bug.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "cpdip_fw/framing.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cpdip_fw_deframer d;
  cpdip_fw_deframer_reset(&d);
  std::uint32_t frames = 0, malformed = 0;
  for (std::size_t i = 0; i < size; ++i) {
    std::size_t n = 0;
    const int r = cpdip_fw_deframer_push(&d, data[i], &n);
    if (r == 1) {
      ++frames;
      if (n == 0 || n > CPDIP_FW_FRAME_MAX_DATAGRAM) std::abort();
      // the datagram framed again and deframed: the same bytes
      std::uint8_t datagram[CPDIP_FW_FRAME_MAX_DATAGRAM], frame[CPDIP_FW_FRAME_MAX];
      std::memcpy(datagram, d.buf, n);
      const long m = cpdip_fw_frame_encode(datagram, n, frame, sizeof frame);
      if (m != static_cast<long>(CPDIP_FW_FRAME_SIZE(n))) std::abort();
      cpdip_fw_deframer again;
      cpdip_fw_deframer_reset(&again);
      int whole = 0;
      for (long k = 0; k < m; ++k) {
        std::size_t got = 0;
        if (cpdip_fw_deframer_push(&again, frame[k], &got) == 1) {
          if (got != n || std::memcmp(again.buf, datagram, n) != 0) std::abort();
          ++whole;
        }
      }
      if (whole != 1) std::abort();
    } else if (r < 0) {
      if (r != CPDIP_FW_E_FRAME) std::abort();
      ++malformed;
    } else if (r != 0) {
      std::abort();
    }
  }
  if (frames != d.frames || malformed != d.truncated + d.oversize) std::abort();
  return 0;
}
