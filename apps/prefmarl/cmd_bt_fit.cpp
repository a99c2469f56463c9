// `prefmarl bt-fit --pairs FILE.csv [--reference ITEM] [--l2 X] [--no-se] [--json]`: the classical
// Bradley-Terry maximum-likelihood scores of the items of a CSV file of comparisons, fitted with
// Ceres (prefmarl/bradley_terry.hpp). Items are any strings; they are numbered in sorted order,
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
#include "prefmarl/bradley_terry.hpp"
#include "prefmarl/error.hpp"

namespace prefmarl::cli {
namespace {

struct BtFitCommand {
  std::string pairs;
  std::string reference;
  double l2 = 0.0;
  bool no_standard_errors = false;
  bool json = false;
};

struct CsvRecord {
  int line = 0;  // where the record starts (1-based)
  std::vector<std::string> fields;
};

// RFC 4180 records: fields separated by commas, records by LF or CRLF; a field in double quotes
// may hold commas, line breaks and doubled quotes. Unquoted fields are trimmed of spaces and tabs;
// blank lines are skipped; a UTF-8 byte-order mark is ignored.
std::vector<CsvRecord> ReadCsv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path + ": cannot open");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  std::string text = buffer.str();
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);

  std::vector<CsvRecord> records;
  CsvRecord record;
  std::string field;
  bool quoted = false;     // the current field was quoted
  bool field_started = false;
  int line = 1;
  auto end_field = [&] {
    if (!quoted) {
      const auto first = field.find_first_not_of(" \t");
      field = first == std::string::npos ? "" : field.substr(first, field.find_last_not_of(" \t") - first + 1);
    }
    record.fields.push_back(std::move(field));
    field.clear();
    quoted = field_started = false;
  };
  auto end_record = [&] {
    end_field();
    if (record.fields.size() > 1 || !record.fields[0].empty()) records.push_back(std::move(record));
    record = CsvRecord{};
  };
  record.line = line;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '"' && !field_started) {
      const int opened = line;
      field.clear();  // only spaces came before the quote
      quoted = field_started = true;
      for (++i;; ++i) {
        if (i >= text.size()) throw FileError(path + ":" + std::to_string(opened) + ": a quoted field is never closed");
        if (text[i] == '"') {
          if (i + 1 < text.size() && text[i + 1] == '"') {
            field += '"';
            ++i;
            continue;
          }
          break;
        }
        if (text[i] == '\n') ++line;
        field += text[i];
      }
      // Only spaces may separate the closing quote from the next comma or line end.
      while (i + 1 < text.size() && (text[i + 1] == ' ' || text[i + 1] == '\t')) ++i;
      if (i + 1 < text.size() && text[i + 1] != ',' && text[i + 1] != '\n' && text[i + 1] != '\r') {
        throw FileError(path + ":" + std::to_string(line) + ": unexpected text after a closing quote");
      }
    } else if (c == ',') {
      end_field();
    } else if (c == '\n' || (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n')) {
      if (c == '\r') ++i;
      end_record();
      record.line = ++line;
    } else {
      if (quoted) throw FileError(path + ":" + std::to_string(line) + ": unexpected text after a closing quote");
      if (c != ' ' && c != '\t') field_started = true;
      field += c;
    }
  }
  end_record();
  return records;
}

// An item as a JSON string literal, for messages (bytes that are not UTF-8 become U+FFFD).
std::string Quoted(const std::string& item) {
  return nlohmann::json(item).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

struct PairsFile {
  std::vector<std::string> items;   // sorted; an item's index is its position
  std::vector<int> first_line;      // where each item first appears
  std::vector<BtComparison> comparisons;
};

PairsFile ReadPairs(const std::string& path) {
  const std::vector<CsvRecord> records = ReadCsv(path);
  if (records.empty()) throw FileError(path + ": empty; expected a header line with the columns winner,loser[,count]");
  const CsvRecord& header = records[0];
  const std::string expected = "expected the columns winner, loser and optionally count";
  int winner_column = -1, loser_column = -1, count_column = -1;
  for (int k = 0; k < static_cast<int>(header.fields.size()); ++k) {
    const std::string& name = header.fields[k];
    int* column = name == "winner" ? &winner_column : name == "loser" ? &loser_column : name == "count" ? &count_column : nullptr;
    const std::string at = path + ":" + std::to_string(header.line) + ": ";
    if (column == nullptr) throw FileError(at + "unknown column " + Quoted(name) + " in the header; " + expected);
    if (*column >= 0) throw FileError(at + "column " + Quoted(name) + " appears twice in the header");
    *column = k;
  }
  for (const auto& [name, column] : {std::pair{"winner", winner_column}, std::pair{"loser", loser_column}}) {
    if (column < 0) {
      throw FileError(path + ":" + std::to_string(header.line) + ": no column \"" + name + "\" in the header; " + expected);
    }
  }
  if (records.size() == 1) throw FileError(path + ": no comparisons after the header (line " + std::to_string(header.line) + ")");

  struct Row {
    std::string winner, loser;
    double count;
    int line;
  };
  std::vector<Row> rows;
  std::map<std::string, int> first_line;
  for (std::size_t r = 1; r < records.size(); ++r) {
    const CsvRecord& record = records[r];
    const std::string at = path + ":" + std::to_string(record.line) + ": ";
    if (record.fields.size() != header.fields.size()) {
      throw FileError(at + std::to_string(record.fields.size()) + (record.fields.size() == 1 ? " field" : " fields") +
                      ", expected " + std::to_string(header.fields.size()) + " as in the header");
    }
    Row row{record.fields[winner_column], record.fields[loser_column], 1.0, record.line};
    for (const auto& [name, value] : {std::pair{"winner", &row.winner}, std::pair{"loser", &row.loser}}) {
      if (value->empty()) throw FileError(at + "empty " + name);
    }
    if (count_column >= 0) {
      const std::string& text = record.fields[count_column];
      if (text.empty()) throw FileError(at + "empty count");
      const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), row.count);
      if (error != std::errc() || end != text.data() + text.size()) {
        throw FileError(at + "count " + Quoted(text) + " is not a number");
      }
      if (!std::isfinite(row.count)) throw FileError(at + "count " + Quoted(text) + " is not a finite number");
      if (row.count < 0.0) throw FileError(at + "count " + text + " is negative; expected a number >= 0");
    }
    if (row.winner == row.loser) throw FileError(at + "item " + Quoted(row.winner) + " is compared with itself");
    first_line.emplace(row.winner, row.line);
    first_line.emplace(row.loser, row.line);
    rows.push_back(std::move(row));
  }

  PairsFile file;
  std::map<std::string, int32_t> index;
  for (const auto& [item, line] : first_line) {
    index.emplace(item, static_cast<int32_t>(file.items.size()));
    file.items.push_back(item);
    file.first_line.push_back(line);
  }
  for (const Row& row : rows) file.comparisons.push_back({index.at(row.winner), index.at(row.loser), row.count});
  return file;
}

void Fit(const BtFitCommand& c) {
  if (!(std::isfinite(c.l2) && c.l2 >= 0.0)) {
    char value[32];
    std::snprintf(value, sizeof(value), "%g", c.l2);
    throw ConfigError(std::string("--l2 ") + value + ": expected a finite number >= 0");
  }
  const PairsFile file = ReadPairs(c.pairs);
  BtFitOptions options;
  options.l2_penalty = c.l2;
  options.compute_standard_errors = !c.no_standard_errors;
  if (!c.reference.empty()) {
    const auto it = std::lower_bound(file.items.begin(), file.items.end(), c.reference);
    if (it == file.items.end() || *it != c.reference) {
      std::string known;
      for (std::size_t k = 0; k < std::min<std::size_t>(file.items.size(), 5); ++k) known += (k ? ", " : "") + Quoted(file.items[k]);
      if (file.items.size() > 5) known += ", ...";
      throw ConfigError("--reference " + Quoted(c.reference) + ": no such item in " + c.pairs + " (" +
                        std::to_string(file.items.size()) + " items: " + known + ")");
    }
    options.reference = static_cast<int32_t>(it - file.items.begin());
  }
  options.item_name = [&file](int32_t i) {
    return Quoted(file.items[i]) + " (line " + std::to_string(file.first_line[i]) + ")";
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
    return std::any_of(item.begin(), item.end(), [](unsigned char ch) { return ch < 0x20 || ch == 0x7f; }) ? Quoted(item)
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
