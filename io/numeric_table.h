#pragma once
// A table written once, row by row, and read back in order: a CSV file's rows kept as numbers
// (8 bytes a cell in a SpillBuffer: bounded memory, the rest in a temporary file), so that the
// same rows are written as CSV text (trace_<mode>.csv, frames_<mode>.csv) or handed over as
// numbers (the Python module's arrays), each cell formatted once, at the end.
//
// A column is a number (io::CsvField: the shortest text that reads back to the same double,
// empty where it is not finite), an integer (std::to_string of the rounded value: a frame's
// index 10⁶ stays "1000000", not "1e+06") or a name from a fixed list (its index in the list;
// negative: empty).
#include <algorithm>
#include <cstddef>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "core/spill_buffer.h"
#include "io/file.h"

namespace pulsevs::io {

class NumericTable {
 public:
  enum class Kind { kNumber, kInteger, kName };
  struct Column {
    Column(std::string n, Kind k = Kind::kNumber, std::vector<std::string> cell_names = {})
        : name(std::move(n)), kind(k), names(std::move(cell_names)) {}
    std::string name;
    Kind kind;
    std::vector<std::string> names;  // kName: the cell's index into it
  };

  explicit NumericTable(std::vector<Column> columns);
  NumericTable(const NumericTable&) = delete;
  NumericTable& operator=(const NumericTable&) = delete;

  const std::vector<Column>& columns() const { return columns_; }
  std::size_t rows() const { return rows_; }

  // One row of columns().size() cells, in column order.
  void AppendRow(const double* cells);
  void AppendRow(const std::vector<double>& cells);

  // The header line and every row as CSV text, each line ending with '\n'.
  void WriteCsv(AtomicFile* out);
  // Calls row(cells) for each row in order (cells: columns().size() numbers, valid during
  // the call); the table stays as it is.
  template <class Row>
  void ForEachRow(Row&& row);

 private:
  std::string CsvLine(const double* cells) const;

  std::vector<Column> columns_;
  std::size_t rows_ = 0;
  SpillBuffer cells_{std::size_t{1} << 20};  // 1 MiB in memory, the rest on disk
};

template <class Row>
void NumericTable::ForEachRow(Row&& row) {
  // Each row is copied into `cells` (the stored bytes are not doubles to alias) as the chunks
  // of the buffer come, a row possibly split between two of them.
  const std::size_t row_bytes = columns_.size() * sizeof(double);
  std::vector<double> cells(columns_.size());
  char* const bytes = reinterpret_cast<char*>(cells.data());
  std::size_t have = 0;
  cells_.ForEach([&](const char* data, std::size_t n) {
    while (n > 0) {
      const std::size_t take = std::min(n, row_bytes - have);
      std::memcpy(bytes + have, data, take);
      have += take;
      data += take;
      n -= take;
      if (have == row_bytes) {
        row(static_cast<const double*>(cells.data()));
        have = 0;
      }
    }
  });
}

}  // namespace pulsevs::io
