// `prefmarl bt-fit --pairs FILE.csv [--reference ITEM] [--l2 X] [--no-se] [--json]`: the classical
// Bradley-Terry maximum-likelihood scores of the items of a CSV file of comparisons, fitted with
// Ceres (prefmarl/core/bradley_terry.hpp). Items are any strings; they are numbered in sorted order,
// and the first of them is the default reference (score 0).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "prefmarl/core/bradley_terry.hpp"
#include "prefmarl/core/bt_pairs.hpp"
#include "prefmarl/core/error.hpp"

namespace prefmarl::cli {
namespace {

struct BtFitCommand {
  std::string pairs;
  std::string reference;
  double l2 = 0.0;
  bool no_standard_errors = false;
  bool json = false;
};

void Fit(const BtFitCommand& c) {
  if (!(std::isfinite(c.l2) && c.l2 >= 0.0)) {
    char value[32];
    std::snprintf(value, sizeof(value), "%g", c.l2);
    throw ConfigError(std::string("--l2 ") + value + ": expected a finite number >= 0");
  }
  const BtPairsFile file = ReadBtPairsFile(c.pairs);
  BtFitOptions options;
  options.l2_penalty = c.l2;
  options.compute_standard_errors = !c.no_standard_errors;
  if (!c.reference.empty()) {
    const auto it = std::lower_bound(file.items.begin(), file.items.end(), c.reference);
    if (it == file.items.end() || *it != c.reference) {
      std::string known;
      for (std::size_t k = 0; k < std::min<std::size_t>(file.items.size(), 5); ++k) known += (k ? ", " : "") + QuotedItem(file.items[k]);
      if (file.items.size() > 5) known += ", ...";
      throw ConfigError("--reference " + QuotedItem(c.reference) + ": no such item in " + c.pairs + " (" +
                        std::to_string(file.items.size()) + " items: " + known + ")");
    }
    options.reference = static_cast<int32_t>(it - file.items.begin());
  }
  options.item_name = [&file](int32_t i) {
    return QuotedItem(file.items[i]) + " (line " + std::to_string(file.first_line[i]) + ")";
  };
  BtFitSummary fit;
  try {
    fit = FitBradleyTerry(static_cast<int32_t>(file.items.size()), file.comparisons, options);
  } catch (const ConfigError& e) {
    throw ConfigError(c.pairs + ": " + e.what());
  }

  auto standard_error = [&](std::size_t i) {
    return fit.standard_errors.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(fit.standard_errors[i]);
  };
  if (c.json) {
    nlohmann::ordered_json out;
    out["items"] = nlohmann::ordered_json::array();
    for (std::size_t i = 0; i < file.items.size(); ++i) {
      out["items"].push_back({{"item", file.items[i]}, {"score", fit.scores[i]}, {"se", standard_error(i)}});
    }
    out["log_likelihood"] = fit.log_likelihood;
    out["reference"] = file.items[options.reference];
    out["comparisons"] = file.comparisons.size();
    out["iterations"] = fit.iterations;
    out["converged"] = fit.converged;
    std::cout << out.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    return;
  }
  // An item holding a line break or another control character is shown as a JSON string.
  auto shown = [](const std::string& item) {
    return std::any_of(item.begin(), item.end(), [](unsigned char ch) { return ch < 0x20 || ch == 0x7f; }) ? QuotedItem(item)
                                                                                                          : item;
  };
  std::size_t width = 4;
  for (const std::string& item : file.items) width = std::max(width, std::min<std::size_t>(shown(item).size(), 40));
  std::printf("%-*s %12s %12s\n", static_cast<int>(width), "item", "score", "se");
  for (std::size_t i = 0; i < file.items.size(); ++i) {
    char se[32] = "-";
    if (!fit.standard_errors.empty()) std::snprintf(se, sizeof(se), "%.6f", fit.standard_errors[i]);
    std::printf("%-*s %12.6f %12s%s\n", static_cast<int>(width), shown(file.items[i]).c_str(), fit.scores[i], se,
                static_cast<int32_t>(i) == options.reference ? "  (reference)" : "");
  }
  std::printf("log-likelihood %.10g over %zu comparisons\n%s\n", fit.log_likelihood, file.comparisons.size(),
              fit.BriefReport().c_str());
}

const CommandRegistration kBtFit("bt-fit", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("bt-fit", "Bradley-Terry maximum-likelihood scores of items from a CSV of comparisons (Ceres)");
  auto c = std::make_shared<BtFitCommand>();
  cmd->add_option("--pairs", c->pairs, "CSV with a header: winner,loser and optionally count (items are any strings)")
      ->required();
  cmd->add_option("--reference", c->reference, "Item whose score is fixed at 0 (default: the first item in sorted order)");
  cmd->add_option("--l2", c->l2, "Ridge penalty 0.5*l2*s^2 on every free score; > 0 makes the fit exist for any data")
      ->capture_default_str();
  cmd->add_flag("--no-se", c->no_standard_errors, "Skip the standard errors (for large fits)");
  cmd->add_flag("--json", c->json, "Print the scores as JSON");
  cmd->callback([c] { Fit(*c); });
});

}  // namespace
}  // namespace prefmarl::cli
