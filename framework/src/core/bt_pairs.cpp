// The comparisons file of `prefmarl bt-fit` (bt_pairs.hpp).
#include "prefmarl/core/bt_pairs.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "prefmarl/core/error.hpp"

namespace prefmarl {
namespace {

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

}  // namespace

std::string QuotedItem(const std::string& item) {
  return nlohmann::json(item).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

BtPairsFile ReadBtPairsFile(const std::string& path) {
  const std::vector<CsvRecord> records = ReadCsv(path);
  if (records.empty()) throw FileError(path + ": empty; expected a header line with the columns winner,loser[,count]");
  const CsvRecord& header = records[0];
  const std::string expected = "expected the columns winner, loser and optionally count";
  int winner_column = -1, loser_column = -1, count_column = -1;
  for (int k = 0; k < static_cast<int>(header.fields.size()); ++k) {
    const std::string& name = header.fields[k];
    int* column = name == "winner" ? &winner_column : name == "loser" ? &loser_column : name == "count" ? &count_column : nullptr;
    const std::string at = path + ":" + std::to_string(header.line) + ": ";
    if (column == nullptr) throw FileError(at + "unknown column " + QuotedItem(name) + " in the header; " + expected);
    if (*column >= 0) throw FileError(at + "column " + QuotedItem(name) + " appears twice in the header");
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
        throw FileError(at + "count " + QuotedItem(text) + " is not a number");
      }
      if (!std::isfinite(row.count)) throw FileError(at + "count " + QuotedItem(text) + " is not a finite number");
      if (row.count < 0.0) throw FileError(at + "count " + text + " is negative; expected a number >= 0");
    }
    if (row.winner == row.loser) throw FileError(at + "item " + QuotedItem(row.winner) + " is compared with itself");
    first_line.emplace(row.winner, row.line);
    first_line.emplace(row.loser, row.line);
    rows.push_back(std::move(row));
  }

  BtPairsFile file;
  std::map<std::string, int32_t> index;
  for (const auto& [item, line] : first_line) {
    index.emplace(item, static_cast<int32_t>(file.items.size()));
    file.items.push_back(item);
    file.first_line.push_back(line);
  }
  for (const Row& row : rows) file.comparisons.push_back({index.at(row.winner), index.at(row.loser), row.count});
  return file;
}

}  // namespace prefmarl
