#include <fmt/format.h>

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <span>
#include <string>

#include "cpdip/core/error.hpp"
#include "cpdip/io/rig_file.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "scenario_schema.hpp"
#include "schema.hpp"
#include "toml_input.hpp"

// Reading a scenario file: the TOML, every key's type and range, the keys
// that exclude each other. Nothing is designed or planned here (that is
// scenario_resolve.cpp's): a file reads the same whether or not its gain
// can be designed or its swing-up planned.

namespace cpdip {
namespace {

using V = ScenarioValue;
using io_detail::KeyName;
using io_detail::Schema;

// the scenario's schema as the one reader's sections
std::vector<io_detail::SchemaSection> Sections() {
  std::vector<io_detail::SchemaSection> out;
  for (const ScenarioSection& s : ScenarioSections()) {
    io_detail::SchemaSection section{s.name, s.meaning, false, {}};
    for (const ScenarioField& f : Schema()) {
      if (f.section == s.name) section.fields.push_back(&f);
    }
    out.push_back(std::move(section));
  }
  return out;
}

// the shared reader, with a scenario field's own name in messages
class ScenarioReader : public io_detail::SchemaReader {
 public:
  using SchemaReader::Node;
  using SchemaReader::Read;
  using SchemaReader::SchemaReader;
  const toml::node* Node(const ScenarioField& f) const { return Node(f.section, f.key); }
  std::optional<V> Read(const ScenarioField& f, const toml::node& n) {
    return Read(f, KeyName(f), n);
  }
};

}  // namespace

ScenarioRead ReadScenario(std::string_view text, std::string_view source,
                          const std::filesystem::path& base_dir) {
  const toml::table root = io_detail::ParseToml(text, source);
  ScenarioReader r(root, source);
  io_detail::RefuseOtherKind(root, source, io_detail::FileKind::kScenario);
  r.CheckUnknown(Sections());
  const auto field = io_detail::SchemaField;
  const auto node = [&](std::string_view section, std::string_view key) {
    return r.Node(field(section, key));
  };

  // the preset first, then the rig: the other keys override what they bring
  ScenarioRead out;
  out.source = std::string(source);
  Scenario& s = out.scenario;
  s = PresetScenario("fig6");
  s.preset.clear();
  if (const toml::node* n = node("", "preset")) {
    if (!n->as_string()) {
      r.Read(field("", "preset"), *n);  // records the error
    } else {
      try {
        // (refuses an unknown name, naming the presets; a swing-up's plan is
        // the resolve step's, made once the file has read without a fault)
        s = PresetScenario(n->as_string()->get(), DefaultRig(), false);
      } catch (const InputError& e) {
        r.Add(r.Where(*n), e.what());
      }
    }
  }
  out.preset = s.config;
  s.name = std::string(source);
  if (const toml::node* n = node("", "rig")) {
    out.where["rig"] = r.Where(*n);
    if (const std::optional<V> v = r.Read(field("", "rig"), *n)) {
      s.rig = std::get<std::string>(*v);
      const std::filesystem::path p = std::filesystem::path(s.rig).is_absolute()
                                          ? std::filesystem::path(s.rig)
                                          : base_dir / s.rig;
      try {
        s.config.rig = LoadRigFile(p);
        s.assumptions.push_back("rig: " + p.string());
        out.given.insert("rig");
      } catch (const InputError& e) {
        r.Add(r.Where(*n), fmt::format("rig = \"{}\": {}", s.rig, e.what()));
      }
    }
  }

  // every other key, in the schema's order
  std::set<std::string>& given = out.given;
  for (const ScenarioField& f : Schema()) {
    if (!f.set) continue;  // preset, rig: read above
    const toml::node* n = r.Node(f);
    if (!n) continue;
    out.where[KeyName(f)] = r.Where(*n);
    if (const std::optional<V> v = r.Read(f, *n)) {
      f.set(s, *v);
      given.insert(KeyName(f));
    }
  }
  for (const ScenarioSection& section : ScenarioSections()) {
    if (section.name.empty()) continue;
    if (const toml::node* n = root.get(section.name)) {
      out.where[fmt::format("[{}]", section.name)] = r.Where(*n);
    }
  }

  // the gain, or its design: any design key, or an empty [controller] (the
  // paper's Q and R on the mechanical model); a design's keys that exclude
  // each other
  const toml::node* controller = root.get("controller");
  const bool empty_controller =
      controller && controller->is_table() && controller->as_table()->empty();
  const bool has_gain = given.count("controller.gain") > 0;
  out.designs =
      empty_controller || std::any_of(given.begin(), given.end(), [](const std::string& k) {
        return k == "controller.model" || k == "controller.actuator" || k == "controller.q" ||
               k == "controller.r" || k == "controller.bryson" || k == "controller.umax" ||
               k == "controller.discrete";
      });
  if (out.designs) {
    io_detail::Design(s);
  } else {
    s.design.reset();
  }
  if (has_gain && out.designs) {
    r.Fail(*node("controller", "gain"), "controller.gain",
           "either a gain or an LQR design (model, q, r, discrete), not both");
  } else if (out.designs) {
    const ControllerDesignSpec& d = *s.design;
    const bool qr = given.count("controller.q") || given.count("controller.r");
    if (d.bryson && qr) {
      r.Fail(*node("controller", "bryson"), "controller.bryson",
             "Bryson's errors or q and r, not both");
    } else if (!d.bryson && given.count("controller.umax")) {
      r.Fail(*node("controller", "umax"), "controller.umax", "it only with controller.bryson");
    }
  }
  r.Throw();
  return out;
}

}  // namespace cpdip
