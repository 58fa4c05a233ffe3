// libFuzzer target: any bytes given to the log reader give a scan whose whole
// records end where the damage (if any) begins, never past the input, and
// whose recovered prefix scans again as whole with the same records.

#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "cpdip/runtime/log.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace l = cpdip::runlog;
  const l::Scan s = l::ScanBytes({data, size});
  if (s.valid_bytes > size) std::abort();
  if (s.first_damaged_byte.has_value() != (s.valid_bytes != size)) std::abort();
  if (s.first_damaged_byte && *s.first_damaged_byte != s.valid_bytes) std::abort();
  const l::Scan again = l::ScanBytes({data, static_cast<std::size_t>(s.valid_bytes)});
  if (again.first_damaged_byte || again.records != s.records ||
      again.cycles.size() != s.cycles.size()) {
    std::abort();
  }
  (void)l::FormatCsv(s);  // the export of whatever was read
  return 0;
}
