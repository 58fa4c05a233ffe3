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
#include "toml_input.hpp"

// Reading a scenario file: the TOML, every key's type and range, the keys
// that exclude each other. Nothing is designed or planned here (that is
// scenario_resolve.cpp's): a file reads the same whether or not its gain
// can be designed or its swing-up planned.

namespace cpdip {
namespace {

using V = ScenarioValue;
using Kind = ScenarioKind;
using io_detail::KeyName;
using io_detail::Schema;

class ScenarioReader {
 public:
  ScenarioReader(const toml::table& root, std::string_view source) : root_(root), source_(source) {}

  std::string Where(const toml::node& n) const {
    return n.source().begin.line ? fmt::format("{}:{}", source_, n.source().begin.line)
                                 : std::string(source_);
  }
  void Add(const std::string& message) { errors_.push_back(message); }
  void Fail(const toml::node& n, const std::string& key, const std::string& what) {
    Add(fmt::format("{}: {} = {}: expected {}", Where(n), key, io_detail::NodeText(n), what));
  }
  bool ok() const { return errors_.empty(); }
  void Throw() const {
    if (errors_.empty()) return;
    std::vector<std::string> sorted = errors_;
    io_detail::SortByLine(sorted, source_);
    std::string m;
    for (const std::string& e : sorted) m += (m.empty() ? "" : "\n") + e;
    throw InputError(m);
  }

  const toml::node* Node(const ScenarioField& f) const {
    if (f.section.empty()) return root_.get(f.key);
    const toml::node* t = root_.get(f.section);
    return t && t->is_table() ? t->as_table()->get(f.key) : nullptr;
  }

  // unknown sections and keys, with hints; sections that are not tables
  void CheckKnown() {
    const std::span<const ScenarioSection> sections = ScenarioSections();
    std::vector<std::string> root_known;
    for (const ScenarioField& f : Schema()) {
      if (f.section.empty()) root_known.emplace_back(f.key);
    }
    for (const ScenarioSection& s : sections) {
      if (!s.name.empty()) root_known.push_back(fmt::format("[{}]", s.name));
    }
    for (auto&& [key, node] : root_) {
      const std::string k(key.str());
      const ScenarioSection* section = nullptr;
      for (const ScenarioSection& s : sections) {
        if (!s.name.empty() && s.name == k) section = &s;
      }
      const bool root_key = std::any_of(Schema().begin(), Schema().end(), [&](const auto& f) {
        return f.section.empty() && f.key == k;
      });
      if (!section && !root_key) {
        Add(fmt::format("{}: unknown {} \"{}\": {}", Where(node),
                        node.is_table() ? "section" : "key", k,
                        io_detail::Hint(node.is_table() ? "[" + k + "]" : k, root_known)));
        continue;
      }
      if (!section) continue;
      if (!node.is_table()) {
        Add(fmt::format("{}: {} = {}: expected a table [{}]", Where(node), k,
                        io_detail::NodeText(node), k));
        continue;
      }
      std::vector<std::string> known;
      for (const ScenarioField& f : Schema()) {
        if (f.section == k) known.emplace_back(f.key);
      }
      for (auto&& [sub, subnode] : *node.as_table()) {
        if (std::find(known.begin(), known.end(), std::string(sub.str())) == known.end()) {
          Add(fmt::format("{}: unknown key \"{}.{}\": {}", Where(subnode), k, sub.str(),
                          io_detail::Hint(sub.str(), known)));
        }
      }
    }
  }

  // the node as the field's kind, checked against its range; nullopt (and an
  // error recorded) when it is not
  std::optional<V> Read(const ScenarioField& f, const toml::node& n) {
    const std::string key = KeyName(f);
    const auto number = [](const toml::node& e) -> std::optional<double> {
      if (const auto* d = e.as_floating_point()) return d->get();
      if (const auto* i = e.as_integer()) return static_cast<double>(i->get());
      return std::nullopt;
    };
    const auto in_range = [&f](double v) {
      if (std::isnan(v)) return false;
      if (std::isinf(v) && !f.allow_inf) return false;
      const bool below = f.min_open ? !(v > f.min) : !(v >= f.min);
      return !below && v <= f.max;
    };
    switch (f.kind) {
      case Kind::kNumber: {
        const std::optional<double> v = number(n);
        if (!v || !in_range(*v)) {
          Fail(n, key, DescribeScenarioRange(f));
          return std::nullopt;
        }
        return V(*v);
      }
      case Kind::kInteger: {
        const auto* i = n.as_integer();
        if (!i || !in_range(static_cast<double>(i->get()))) {
          Fail(n, key, DescribeScenarioRange(f));
          return std::nullopt;
        }
        return V(static_cast<std::int64_t>(i->get()));
      }
      case Kind::kBoolean:
        if (!n.as_boolean()) {
          Fail(n, key, "true or false");
          return std::nullopt;
        }
        return V(n.as_boolean()->get());
      case Kind::kChoice:
      case Kind::kText: {
        const auto* s = n.as_string();
        if (!s || (f.kind == Kind::kText && s->get().empty())) {
          Fail(n, key, DescribeScenarioRange(f));
          return std::nullopt;
        }
        if (f.kind == Kind::kChoice &&
            std::find(f.choices.begin(), f.choices.end(), s->get()) == f.choices.end()) {
          Fail(n, key, DescribeScenarioRange(f));
          return std::nullopt;
        }
        return V(std::string(s->get()));
      }
      case Kind::kTextList: {
        const auto* a = n.as_array();
        std::vector<std::string> items;
        if (a) {
          for (const toml::node& e : *a) {
            if (!e.as_string()) {
              a = nullptr;
              break;
            }
            items.push_back(e.as_string()->get());
          }
        }
        if (!a) {
          Fail(n, key, "an array of strings");
          return std::nullopt;
        }
        return V(items);
      }
      case Kind::kVector: {
        const auto* a = n.as_array();
        if (!a || static_cast<int>(a->size()) != f.size) {
          Fail(n, key, fmt::format("an array of {}", DescribeScenarioRange(f)));
          return std::nullopt;
        }
        std::vector<double> items;
        for (std::size_t i = 0; i < a->size(); ++i) {
          const std::optional<double> v = number(*a->get(i));
          if (!v) {
            Fail(n, key, fmt::format("an array of {} numbers (item {} is not one)", f.size, i + 1));
            return std::nullopt;
          }
          if (!in_range(*v)) {
            Fail(n, key, fmt::format("{} (item {} is not)", DescribeScenarioRange(f), i + 1));
            return std::nullopt;
          }
          items.push_back(*v);
        }
        return V(items);
      }
    }
    return std::nullopt;
  }

 private:
  const toml::table& root_;
  std::string_view source_;
  std::vector<std::string> errors_;
};

}  // namespace

ScenarioRead ReadScenario(std::string_view text, std::string_view source,
                          const std::filesystem::path& base_dir) {
  const toml::table root = io_detail::ParseToml(text, source);
  ScenarioReader r(root, source);
  io_detail::RefuseOtherKind(root, source, io_detail::FileKind::kScenario);
  r.CheckKnown();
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
        s = PresetScenario(n->as_string()->get());  // refuses an unknown name, naming the presets
      } catch (const InputError& e) {
        r.Add(fmt::format("{}: {}", r.Where(*n), e.what()));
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
        r.Add(fmt::format("{}: rig = \"{}\": {}", r.Where(*n), s.rig, e.what()));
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
