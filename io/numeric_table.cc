#include "io/numeric_table.h"

#include <cmath>

#include "core/error.h"
#include "io/text.h"

namespace pulsevs::io {

NumericTable::NumericTable(std::vector<Column> columns) : columns_(std::move(columns)) {
  PULSEVS_CHECK(!columns_.empty());
}

void NumericTable::AppendRow(const double* cells) {
  cells_.Append(cells, columns_.size() * sizeof(double));
  ++rows_;
}

void NumericTable::AppendRow(const std::vector<double>& cells) {
  PULSEVS_CHECK(cells.size() == columns_.size());
  AppendRow(cells.data());
}

std::string NumericTable::CsvLine(const double* cells) const {
  std::string line;
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    if (c > 0) line += ',';
    const Column& col = columns_[c];
    const double v = cells[c];
    switch (col.kind) {
      case Kind::kNumber:
        line += CsvField(v);
        break;
      case Kind::kInteger:
        if (std::isfinite(v)) line += std::to_string(std::llround(v));
        break;
      case Kind::kName:
        if (v >= 0.0 && v < static_cast<double>(col.names.size())) {
          line += CsvField(col.names[static_cast<std::size_t>(v)]);
        }
        break;
    }
  }
  line += '\n';
  return line;
}

void NumericTable::WriteCsv(AtomicFile* out) {
  std::string header;
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    if (c > 0) header += ',';
    header += CsvField(columns_[c].name);
  }
  header += '\n';
  out->Write(header);
  std::string block;
  ForEachRow([&](const double* cells) {
    block += CsvLine(cells);
    if (block.size() >= (std::size_t{1} << 16)) {
      out->Write(block);
      block.clear();
    }
  });
  out->Write(block);
}

}  // namespace pulsevs::io
