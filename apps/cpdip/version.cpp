#include "cpdip_version.hpp"

#include "cli_util.hpp"

namespace cpdip::cli {

std::string VersionText() { return "cpdip " CPDIP_VERSION " (revision " CPDIP_REVISION ")"; }

}  // namespace cpdip::cli
