#pragma once
/// @file
/// A small HTTP client for a live view's server (`cpdip param`): one
/// request, one answer, bounded in time.

#include <string>

namespace cpdip::live {

struct HttpAnswer {
  int status = 0;
  std::string body;
};

/// `method` ("GET", "POST") `path` at `address` (HOST:PORT, [V6]:PORT),
/// with an optional JSON body and X-Cpdip-Token. InputError naming the
/// address when it cannot be reached or does not answer within
/// `timeout_s`.
HttpAnswer Request(const std::string& address, const std::string& method, const std::string& path,
                   const std::string& body, const std::string& token, double timeout_s = 10.0);

}  // namespace cpdip::live
