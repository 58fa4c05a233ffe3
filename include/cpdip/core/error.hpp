#pragma once
/// @file
/// Errors that cpdip reports to its users.
///
/// Two kinds of check, as in Drake: bad *user input* (a rig file, a command-line
/// value) throws InputError whose message names what was wrong, the value, and
/// what was expected; broken *internal invariants* are asserts.

#include <stdexcept>
#include <string>
#include <utility>

namespace cpdip {

/// Bad input from a user: a file, a key, a command-line value.
///
/// The message is complete and meant to be printed as is, for example
/// `rig.toml:7: link1.com = 0.5: must be at most link1.length = 0.32 m`.
///
/// A check that knows which value it refused names it as the `subject`: the
/// member of the structure it checked, e.g. "controller.period_s" or
/// "filters.cart_cutoff_hz", so that a file reader can blame the key (and its
/// line) that set it without reading the message's words.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
  InputError(const std::string& message, std::string subject)
      : std::runtime_error(message), subject_(std::move(subject)) {}
  /// The value at fault, "" when the check did not name one.
  const std::string& subject() const noexcept { return subject_; }

 private:
  std::string subject_;
};

/// A numerical result that cannot be trusted (non-finite, outside the domain of
/// a formula); reported with a reason instead of producing NaN.
class NumericalError : public std::runtime_error {
 public:
  explicit NumericalError(const std::string& message) : std::runtime_error(message) {}
};

/// Formats a double the way cpdip's messages and tables do: shortest text that
/// reads back to the same value ("0.32", "1e-09", "inf").
std::string FormatNumber(double value);

}  // namespace cpdip
