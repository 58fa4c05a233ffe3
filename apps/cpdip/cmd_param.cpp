// cpdip param list | get | set: the parameters of a running loop
// (docs/tuning.md), read and changed through its live view's server.

#include <fmt/format.h>

#include <cmath>
#include <iostream>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/live/client.hpp"
#include "cpdip/loop/tuning.hpp"

namespace cpdip::cli {
namespace {

struct ParamOptions {
  std::string live = "127.0.0.1:8765", token;
  std::vector<std::string> assignments;
  bool json = false;
};

// a parameter's value as text: true/false, a number, [a, b, ...]; "(none)"
// where the run has none (the weights of a given gain)
std::string ValueText(const nlohmann::json& p) {
  if (!p.contains("value")) return "(none)";
  const nlohmann::json& v = p["value"];
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number()) return fmt::format("{:.6g}", v.get<double>());
  std::string out;
  for (const auto& x : v) out += fmt::format("{}{:.6g}", out.empty() ? "" : ", ", x.get<double>());
  return "[" + out + "]";
}

nlohmann::json Answer(const live::HttpAnswer& a, const std::string& address) {
  nlohmann::json j = nlohmann::json::parse(a.body, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    // (a 404: a server with no tuner; anything else is not a cpdip run)
    std::string text = a.body;
    while (!text.empty() && text.back() == '\n') text.pop_back();
    throw InputError(fmt::format("--live {}: {} ({})", address,
                                 text.empty() ? "not a cpdip live view" : text, a.status));
  }
  return j;
}

}  // namespace

void AddParamCommand(CLI::App& app) {
  static ParamOptions o;
  CLI::App* param = app.add_subcommand(
      "param", "The parameters of a running loop: list them, get or set them (docs/tuning.md)");
  param->require_subcommand(1);

  CLI::App* list = param->add_subcommand("list", "Every tunable parameter: unit, range, meaning");
  list->add_flag("--json", o.json, "as JSON on stdout");
  list->callback([] {
    nlohmann::json j = nlohmann::json::array();
    for (const TunableParameter& p : TunableParameters()) {
      j.push_back({{"name", std::string(p.name)},
                   {"unit", std::string(p.unit)},
                   {"size", p.size},
                   {"boolean", p.boolean},
                   {"meaning", std::string(p.meaning)},
                   {"range", std::string(p.range)}});
    }
    if (o.json) return EmitJson(j);
    for (const auto& p : j) {
      std::cout << fmt::format(
          "{}  ({}{})\n    {}; {}\n", p["name"].get<std::string>(),
          p["boolean"].get<bool>()
              ? "true or false"
              : fmt::format("{} number{}", p["size"].get<int>(), p["size"] == 1 ? "" : "s"),
          p["unit"].get<std::string>().empty() ? "" : ", " + p["unit"].get<std::string>(),
          p["meaning"].get<std::string>(), p["range"].get<std::string>());
    }
  });

  CLI::App* get = param->add_subcommand("get", "The values in force in a running loop");
  get->add_option("--live", o.live, "the run's live view, HOST:PORT (default 127.0.0.1:8765)");
  get->add_option("names", o.assignments, "parameters to show (default: all)");
  get->add_flag("--json", o.json, "as JSON on stdout");
  get->callback([] {
    const nlohmann::json j = Answer(live::Request(o.live, "GET", "/parameters", "", ""), o.live);
    nlohmann::json shown = nlohmann::json::array();
    for (const auto& p : j["parameters"]) {
      const std::string name = p["name"].get<std::string>();
      bool wanted = o.assignments.empty();
      for (const std::string& n : o.assignments) {
        wanted = wanted || n == name || "/cpdip/" + n == name;
      }
      if (wanted) shown.push_back(p);
    }
    if (shown.empty()) {
      throw InputError(fmt::format("no parameter named {} (cpdip param list names them)",
                                   fmt::join(o.assignments, ", ")));
    }
    if (o.json) return EmitJson(nlohmann::json{{"parameters", shown}});
    for (const auto& p : shown) {
      std::cout << fmt::format(
          "{} = {}{}\n", p["name"].get<std::string>(), ValueText(p),
          p.value("unit", std::string()).empty() ? "" : "  (" + p["unit"].get<std::string>() + ")");
    }
  });

  CLI::App* set = param->add_subcommand(
      "set",
      "Change parameters of a running loop, all at once, each checked before it takes "
      "effect (exit 2 with the reason when refused: nothing applied)");
  set->add_option("--live", o.live, "the run's live view, HOST:PORT (default 127.0.0.1:8765)");
  set->add_option("--token", o.token, "the run's token (printed by cpdip run --live)");
  set->add_option("assignments", o.assignments,
                  "NAME=VALUE ... (a number, true or false, or numbers separated by commas; the "
                  "/cpdip/ prefix may be left out)")
      ->required();
  set->add_flag("--json", o.json, "the answer as JSON on stdout");
  set->callback([] {
    nlohmann::json params = nlohmann::json::array();
    for (const std::string& text : o.assignments) {
      const ParameterAssignment a = ParseAssignment(text);
      nlohmann::json p = {{"name", a.name}};
      if (a.boolean) {
        p["value"] = a.numbers[0] != 0.0;
      } else if (a.numbers.size() == 1) {
        p["value"] = a.numbers[0];
      } else {
        p["value"] = a.numbers;
      }
      for (double x : a.numbers) {
        // JSON has no NaN or infinity: refused here, as the loop would
        if (!std::isfinite(x)) {
          throw InputError(fmt::format("{}: {} is not finite (nothing sent)", a.name, x));
        }
      }
      params.push_back(p);
    }
    const nlohmann::json j =
        Answer(live::Request(o.live, "POST", "/parameters",
                             nlohmann::json{{"parameters", params}}.dump(), o.token),
               o.live);
    if (o.json) EmitJson(j);
    if (!j.value("accepted", false)) {
      throw InputError(fmt::format("refused ({}): {}", j.value("reason", std::string("?")),
                                   j.value("message", std::string())));
    }
    if (!o.json) {
      std::cout << fmt::format("accepted (request {})\n", j["request"].get<std::uint64_t>());
      for (const auto& p : j["parameters"]) {
        std::cout << fmt::format("{} = {}\n", p["name"].get<std::string>(), ValueText(p));
      }
    }
  });
}

}  // namespace cpdip::cli
