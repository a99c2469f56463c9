// The comparisons file of `prefmarl bt-fit`: a CSV file with a header naming the columns winner,
// loser and optionally count, one comparison a record (docs/reward_models.md). Items are any
// strings; they are numbered in sorted order for FitBradleyTerry (bradley_terry.hpp).
#pragma once

#include <string>
#include <vector>

#include "prefmarl/core/bradley_terry.hpp"

namespace prefmarl {

struct BtPairsFile {
  std::vector<std::string> items;  // sorted; an item's index is its position
  std::vector<int> first_line;     // where each item first appears
  std::vector<BtComparison> comparisons;
};

// Reads `path` as RFC 4180 records: fields separated by commas, records by LF or CRLF; a field in
// double quotes may hold commas, line breaks and doubled quotes. Unquoted fields are trimmed of
// spaces and tabs; blank lines are skipped; a UTF-8 byte-order mark is ignored. Throws FileError
// naming the file and line of the first problem: a quoted field never closed, text after a
// closing quote, a bad header, a record with another number of fields, an empty item, a count that
// is not a finite number >= 0, an item compared with itself.
BtPairsFile ReadBtPairsFile(const std::string& path);

// An item as a JSON string literal, for messages (bytes that are not UTF-8 become U+FFFD).
std::string QuotedItem(const std::string& item);

}  // namespace prefmarl
