// cpdip.Rig: the built-in rig, a rig file, every key as an attribute.

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <fstream>
#include <memory>

#include "common.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/io/rig_file.hpp"

namespace cpdip::py {
namespace {

struct Key {
  const SectionSpec* section;
  const FieldSpec* field;
};

std::optional<Key> FindKey(std::string_view section, std::string_view key) {
  for (const SectionSpec& s : RigSchema()) {
    if (s.name != section) continue;
    for (const FieldSpec& f : s.fields) {
      if (f.key == key) return Key{&s, &f};
    }
  }
  return std::nullopt;
}

bool IsSection(std::string_view name) {
  return !name.empty() && std::any_of(RigSchema().begin(), RigSchema().end(),
                                      [&](const SectionSpec& s) { return s.name == name; });
}

Key Resolve(std::string_view qualified) {
  const auto dot = qualified.find('.');
  const std::string_view section = dot == std::string_view::npos ? "" : qualified.substr(0, dot);
  const std::string_view key =
      dot == std::string_view::npos ? qualified : qualified.substr(dot + 1);
  if (auto k = FindKey(section, key)) return *k;
  std::vector<std::string> all;
  for (const SectionSpec& s : RigSchema()) {
    for (const FieldSpec& f : s.fields) all.push_back(QualifiedKey(s, f));
  }
  throw InputError(
      fmt::format("rig key '{}': unknown; expected one of {}", qualified, fmt::join(all, ", ")));
}

pyb::object ToPython(const FieldValue& v) {
  return std::visit([](const auto& x) -> pyb::object { return pyb::cast(x); }, v);
}

// the value a key takes from Python, checked as a rig file's is: its type,
// then (after it is set) its range and the checks across keys
FieldValue FromPython(const Key& k, const pyb::handle& v) {
  const std::string key = QualifiedKey(*k.section, *k.field);
  const auto bad = [&](std::string_view expected) {
    return InputError(fmt::format("rig key {} = {}: expected {}", key,
                                  pyb::repr(v).cast<std::string>(), expected));
  };
  switch (k.field->kind) {
    case FieldKind::kNumber: {
      if (pyb::isinstance<pyb::bool_>(v) ||
          !(pyb::isinstance<pyb::float_>(v) || pyb::isinstance<pyb::int_>(v) ||
            pyb::hasattr(v, "__float__"))) {
        throw bad(fmt::format("a number, {}", DescribeRange(*k.field)));
      }
      const double d = pyb::cast<double>(pyb::float_(pyb::reinterpret_borrow<pyb::object>(v)));
      if (!std::isfinite(d)) throw bad(fmt::format("a finite number, {}", DescribeRange(*k.field)));
      return d;
    }
    case FieldKind::kInteger: {
      if (pyb::isinstance<pyb::bool_>(v) || !pyb::isinstance<pyb::int_>(v)) {
        throw bad(fmt::format("a whole number, {}", DescribeRange(*k.field)));
      }
      try {
        return pyb::cast<std::int64_t>(v);
      } catch (const pyb::cast_error&) {
        throw bad(fmt::format("a whole number, {}", DescribeRange(*k.field)));
      }
    }
    case FieldKind::kBoolean:
      if (!pyb::isinstance<pyb::bool_>(v)) throw bad("True or False");
      return pyb::cast<bool>(v);
    case FieldKind::kChoice: {
      if (!pyb::isinstance<pyb::str>(v)) throw bad(DescribeRange(*k.field));
      const std::string s = pyb::cast<std::string>(v);
      if (std::find(k.field->choices.begin(), k.field->choices.end(), s) ==
          k.field->choices.end()) {
        throw bad(DescribeRange(*k.field));
      }
      return s;
    }
    case FieldKind::kText: {
      if (!pyb::isinstance<pyb::str>(v) || pyb::cast<std::string>(v).empty()) {
        throw bad("a non-empty string");
      }
      return pyb::cast<std::string>(v);
    }
    case FieldKind::kTextList: {
      std::vector<std::string> out;
      if (pyb::isinstance<pyb::str>(v) || !pyb::isinstance<pyb::sequence>(v)) {
        throw bad("a list of strings");
      }
      for (const pyb::handle& e : v) {
        if (!pyb::isinstance<pyb::str>(e)) throw bad("a list of strings");
        out.push_back(pyb::cast<std::string>(e));
      }
      return out;
    }
    case FieldKind::kVector:
      break;  // (no rig key holds one)
  }
  throw bad("a value");
}

void SetKey(Rig& rig, const Key& k, const pyb::handle& value) {
  const FieldValue v = FromPython(k, value);
  Rig next = rig;
  k.field->set(next, v);
  // the violations this change makes (the rig was valid before it)
  const std::vector<RigViolation> violations = Violations(next);
  if (!violations.empty()) {
    std::string message;
    for (const RigViolation& x : violations) {
      if (!message.empty()) message += '\n';
      message += fmt::format("rig key {} = {}: expected {}", x.key, x.value, x.expected);
    }
    throw InputError(message);
  }
  rig = std::move(next);
}

using RigPtr = std::shared_ptr<Rig>;

// rig.cart, rig.link1, ...: a view of one section of the rig it came from
// (`frozen`: how to change a read-only rig instead; empty: a rig of one's own)
struct RigSection {
  RigPtr rig;
  std::string name;
  std::string frozen;
};

// how to change `self` when it is a read-only view (a FrozenRig), else empty
std::string FrozenHow(const pyb::handle& self) {
  return pyb::isinstance<FrozenRig>(self) ? self.cast<const FrozenRig&>().how : std::string();
}

[[noreturn]] void RefuseEdit(const std::string& how, const std::string& key) {
  throw InputError(fmt::format("rig key {}: this rig is read-only; {}", key, how));
}

pyb::list SectionKeys(std::string_view section) {
  pyb::list out;
  for (const SectionSpec& s : RigSchema()) {
    if (s.name != section) continue;
    for (const FieldSpec& f : s.fields) out.append(std::string(f.key));
    if (section.empty()) {
      for (const SectionSpec& t : RigSchema()) {
        if (!t.name.empty()) out.append(std::string(t.name));
      }
    }
  }
  return out;
}

pyb::dict SectionDict(const Rig& rig, std::string_view section) {
  pyb::dict out;
  for (const SectionSpec& s : RigSchema()) {
    if (s.name != section) continue;
    for (const FieldSpec& f : s.fields) out[pyb::str(std::string(f.key))] = ToPython(f.get(rig));
  }
  return out;
}

}  // namespace

void BindRig(pyb::module_& m) {
  pyb::class_<RigSection>(m, "RigSection",
                          "One section of a rig ([cart], [link1], ...): its keys as attributes, "
                          "in SI units (docs/rig-files.md); setting one checks it as a rig file "
                          "does")
      .def("__getattr__",
           [](const RigSection& s, const std::string& key) {
             const auto k = FindKey(s.name, key);
             if (!k) {
               throw pyb::attribute_error(fmt::format(
                   "rig section [{}] has no key '{}' (its keys: {})", s.name, key,
                   pyb::str(pyb::str(", ").attr("join")(SectionKeys(s.name))).cast<std::string>()));
             }
             return ToPython(k->field->get(*s.rig));
           })
      .def("__setattr__",
           [](RigSection& s, const std::string& key, const pyb::object& value) {
             const auto k = FindKey(s.name, key);
             if (!k) {
               throw pyb::attribute_error(
                   fmt::format("rig section [{}] has no key '{}'", s.name, key));
             }
             if (!s.frozen.empty()) RefuseEdit(s.frozen, s.name + "." + key);
             SetKey(*s.rig, *k, value);
           })
      .def("__dir__", [](const RigSection& s) { return SectionKeys(s.name); })
      .def(
          "to_dict", [](const RigSection& s) { return SectionDict(*s.rig, s.name); },
          "The section's keys and values as a dict")
      .def("__repr__", [](const RigSection& s) {
        return fmt::format("[{}] {}", s.name,
                           pyb::repr(SectionDict(*s.rig, s.name)).cast<std::string>());
      });

  pyb::class_<Rig, RigPtr>(
      m, "Rig",
      "The physical rig: its cart, links, joints, encoders, filters, drive and rail "
      "(docs/rig-files.md). Rig() is the built-in rig (the paper's, rigs/paper.toml); "
      "Rig.load(path) reads a rig file. Every key is an attribute: rig.gravity (m/s^2), "
      "rig.cart.mass (kg), rig.link1.com (m), rig.actuator.max_voltage (V), ...; setting one "
      "checks its type and range as a rig file's and raises cpdip.InputError.")
      .def(pyb::init([] { return std::make_shared<Rig>(DefaultRig()); }), "The built-in rig")
      .def_static(
          "load",
          [](const pyb::object& path) {
            const std::string p =
                pyb::module_::import("os").attr("fspath")(path).cast<std::string>();
            return std::make_shared<Rig>(LoadRigFile(p));
          },
          pyb::arg("path"),
          "A rig file (TOML, docs/rig-files.md); cpdip.InputError with the file, line and key "
          "of every problem")
      .def_static(
          "parse",
          [](const std::string& text, const std::string& source) {
            return std::make_shared<Rig>(ParseRig(text, source));
          },
          pyb::arg("text"), pyb::arg("source") = "<string>",
          "A rig from TOML text; `source` names it in messages")
      .def(
          "to_toml", [](const Rig& r, bool commented) { return FormatRig(r, commented); },
          pyb::arg("commented") = true,
          "The rig as a rig file (what `cpdip params` prints); Rig.parse reads it back exactly")
      .def(
          "save",
          [](const Rig& r, const pyb::object& path) {
            const std::string p =
                pyb::module_::import("os").attr("fspath")(path).cast<std::string>();
            std::ofstream f(p);
            f << FormatRig(r, true);
            if (!f) throw InputError(fmt::format("{}: cannot write", p));
          },
          pyb::arg("path"), "Writes the rig file")
      .def("copy", [](const Rig& r) { return std::make_shared<Rig>(r); })
      .def("__copy__", [](const Rig& r) { return std::make_shared<Rig>(r); })
      .def("__deepcopy__",
           [](const Rig& r, const pyb::object&) { return std::make_shared<Rig>(r); })
      .def(
          "get",
          [](const Rig& r, const std::string& key) { return ToPython(Resolve(key).field->get(r)); },
          pyb::arg("key"), "The value of a qualified key, 'link1.mass' or 'gravity'")
      .def(
          "set",
          [](const pyb::object& self, const std::string& key, const pyb::object& value) {
            const Key k = Resolve(key);
            if (const std::string how = FrozenHow(self); !how.empty()) RefuseEdit(how, key);
            SetKey(self.cast<Rig&>(), k, value);
          },
          pyb::arg("key"), pyb::arg("value"),
          "Sets a qualified key, checked as in a rig file (InputError)")
      .def_static(
          "keys",
          [] {
            std::vector<std::string> out;
            for (const SectionSpec& s : RigSchema()) {
              for (const FieldSpec& f : s.fields) out.push_back(QualifiedKey(s, f));
            }
            return out;
          },
          "Every qualified key of a rig file, in the file's order")
      .def_static(
          "schema",
          [] {
            pyb::list out;
            for (const SectionSpec& s : RigSchema()) {
              for (const FieldSpec& f : s.fields) {
                pyb::dict d;
                d["key"] = QualifiedKey(s, f);
                d["symbol"] = std::string(f.symbol);
                d["unit"] = std::string(f.unit);
                d["meaning"] = std::string(f.meaning);
                d["range"] = DescribeRange(f);
                d["required"] = f.required && s.required;
                out.append(d);
              }
            }
            return out;
          },
          "Each key's paper symbol, SI unit, meaning and valid range (RigSchema)")
      .def(
          "to_dict",
          [](const Rig& r) {
            pyb::dict out;
            for (const SectionSpec& s : RigSchema()) {
              if (s.name.empty()) {
                for (const FieldSpec& f : s.fields) {
                  out[pyb::str(std::string(f.key))] = ToPython(f.get(r));
                }
              } else {
                out[pyb::str(std::string(s.name))] = SectionDict(r, s.name);
              }
            }
            return out;
          },
          "The rig as nested dicts, as `cpdip params --json`")
      .def("__getattr__",
           [](const pyb::object& self, const std::string& name) -> pyb::object {
             const RigPtr r = self.cast<RigPtr>();
             if (IsSection(name)) return pyb::cast(RigSection{r, name, FrozenHow(self)});
             if (const auto k = FindKey("", name)) return ToPython(k->field->get(*r));
             throw pyb::attribute_error(fmt::format("cpdip.Rig has no attribute '{}'", name));
           })
      .def("__setattr__",
           [](const pyb::object& self, const std::string& name, const pyb::object& value) {
             if (IsSection(name)) {
               throw pyb::attribute_error(
                   fmt::format("rig.{0} is a section: set its keys (rig.{0}.KEY = value)", name));
             }
             const auto k = FindKey("", name);
             if (!k) throw pyb::attribute_error(fmt::format("cpdip.Rig has no key '{}'", name));
             if (const std::string how = FrozenHow(self); !how.empty()) RefuseEdit(how, name);
             SetKey(self.cast<Rig&>(), *k, value);
           })
      .def("__dir__",
           [](const pyb::object& self) {
             pyb::list out = SectionKeys("");
             for (const char* n : {"load", "parse", "to_toml", "save", "copy", "get", "set", "keys",
                                   "schema", "to_dict"}) {
               out.append(n);
             }
             (void)self;
             return out;
           })
      .def("__eq__",
           [](const Rig& a, const pyb::object& b) {
             return pyb::isinstance<Rig>(b) &&
                    FormatRig(a, false) == FormatRig(b.cast<const Rig&>(), false);
           })
      .def("__hash__", [](const Rig& r) { return std::hash<std::string>{}(FormatRig(r, false)); })
      .def("__str__", [](const Rig& r) { return FormatRig(r, false); })
      .def("__repr__",
           [](const Rig& r) {
             return fmt::format(
                 "cpdip.Rig(name={:?}, m0={} kg, m1={} kg, m2={} kg, l1={} m, l2={} m)", r.name,
                 r.cart.mass_kg, r.link1.mass_kg, r.link2.mass_kg, r.link1.com_m, r.link2.com_m);
           })
      .def(pyb::pickle([](const Rig& r) { return FormatRig(r, false); },
                       [](const std::string& text) {
                         return std::make_shared<Rig>(ParseRig(text, "<pickle>"));
                       }));

  // (pickled as a rig of one's own: cpdip/__init__.py's FrozenRig.__reduce__)
  pyb::class_<FrozenRig, Rig, std::shared_ptr<FrozenRig>>(
      m, "FrozenRig",
      "A read-only view of the rig a Model, a Scenario or an environment holds: a cpdip.Rig "
      "whose keys read as any rig's; setting one raises cpdip.InputError saying how to change "
      "it (copy() gives a rig of one's own)")
      .def("__repr__", [](const FrozenRig& r) {
        return fmt::format(
            "cpdip.Rig(name={:?}, m0={} kg, m1={} kg, m2={} kg, l1={} m, l2={} m; read-only)",
            r.name, r.cart.mass_kg, r.link1.mass_kg, r.link2.mass_kg, r.link1.com_m, r.link2.com_m);
      });
}

std::shared_ptr<FrozenRig> Frozen(const Rig& rig, std::string how_to_change) {
  return std::make_shared<FrozenRig>(rig, std::move(how_to_change));
}

}  // namespace cpdip::py
