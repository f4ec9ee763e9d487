// report.html of a benchmark evaluation (`plantnerf eval`): self-contained HTML with the
// protocol's tables, coverage vs α with bootstrap intervals, the reliability diagram, AUSE
// sparsification curves and PSNR per plant / vs N, as inline SVG (core/eval/html_writer.h).
#pragma once

#include <string>
#include <vector>

#include "core/conformal/metrics.h"
#include "core/eval/protocol.h"
#include "core/eval/protocol_tables.h"

namespace plantnerf::eval {

class HtmlDocument;

// Adds `table` to `doc` (title as a heading, rows, notes); a table without rows shows its notes.
void AddTable(HtmlDocument& doc, const TextTable& table);

// An AUSE plot: RMSE of the kept rays vs fraction removed, by `uncertainty` and by the oracle.
std::string SparsificationPlotSvg(const conformal::SparsificationCurve& curve,
                                  const std::string& title, const std::string& uncertainty);

// The benchmark report as one HTML document. `command` is shown at the top.
std::string BenchmarkReportHtml(const ProtocolResult& result, const std::vector<TextTable>& tables,
                                const std::string& command);

}  // namespace plantnerf::eval
