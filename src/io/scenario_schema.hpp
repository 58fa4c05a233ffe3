#pragma once
// The scenario file's schema, shared by its reader, its resolve step and its
// printer (scenario_schema.cpp holds the table). Private to the library.

#include <string>
#include <string_view>
#include <vector>

#include "cpdip/io/scenario_file.hpp"

// GCC 12 misreads std::optional<std::variant<..., std::vector<...>>> returns
// as possibly uninitialised under -O2 -fsanitize (a false positive: GCC
// PR 107919); every such value in the scenario files' sources is built in
// place.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
// (for the rest of each source that includes this header)

namespace cpdip::io_detail {

/// Every key, in ScenarioSchema()'s order.
const std::vector<ScenarioField>& Schema();
/// The key `section`.`key` ("" the root); it must be in the schema.
const ScenarioField& SchemaField(std::string_view section, std::string_view key);
/// "controller.q", "duration": the key as messages and ScenarioRead::given name it.
std::string KeyName(const ScenarioField& field);
/// The scenario's LQR design, made with the paper's Q and R when it has none.
ControllerDesignSpec& Design(Scenario& scenario);

}  // namespace cpdip::io_detail
