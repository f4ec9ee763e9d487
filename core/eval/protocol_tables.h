// The tables of the evaluation protocol in the shape of the paper's Tables 3, 5, 6, 7, 9, 10
// and 11, with our numbers (docs/results.md "Evaluation protocol"). One table model is rendered
// both as markdown (tables.md) and into report.html. A table without data keeps its title and
// says why (e.g. "every plant has n_frames = 30").
#pragma once

#include <string>
#include <vector>

#include "core/eval/protocol.h"

namespace plantnerf::eval {

// A table: a title, a header, rows of text cells, and notes under it.
struct TextTable {
  std::string id;                            // "table5", …
  std::string title;                         // "Table 5 — calibration methods at α = 0.10"
  std::vector<std::string> header;           // column names
  std::vector<std::vector<std::string>> rows;  // cells (empty rows vector: no data)
  std::vector<std::string> notes;            // what the columns mean; why there is no data
};

// "0.912 [0.890, 0.931]" — a mean and its bootstrap interval with `decimals` decimals; "n/a"
// for none. With `percent` the values are ×100 and the interval reads "91.2 [89.0, 93.1]".
std::string FormatOverPlants(const OverPlants& o, int decimals, bool percent = false);

// Every table of the protocol result (always the same seven, the two strata tables, the real
// projects and a per-plant table, in order).
std::vector<TextTable> ProtocolTables(const ProtocolResult& result);

// The tables as a markdown document; `command` (the command line that produced them) is written
// at the top.
std::string TablesMarkdown(const ProtocolResult& result, const std::vector<TextTable>& tables,
                           const std::string& command);

}  // namespace plantnerf::eval
