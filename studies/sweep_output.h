#pragma once
// A sweep's results (`pulsevs sweep`, studies/sweep.h): its CSV header, and the merge of
// results CSVs (`pulsevs sweep merge`). The output folder itself (sweep.json, parts/,
// results.csv, timing.csv) is written by RunSweep.
#include <string>
#include <vector>

namespace pulsevs::studies {

// The results.csv header line (with its newline).
std::string SweepCsvHeader();

// Joins results CSVs (same header) into one sorted by run id; a run id in two inputs is
// an InputError. Returns the number of rows.
int MergeSweepCsv(const std::vector<std::string>& inputs, const std::string& out);

}  // namespace pulsevs::studies
