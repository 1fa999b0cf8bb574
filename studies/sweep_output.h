#pragma once
// A sweep's results (`pulsevs sweep`, studies/sweep.h): its CSV header, and the merge of
// results CSVs (`pulsevs sweep merge`). The output folder itself (sweep.json, parts/,
// results.csv, timing.csv) is written by RunSweep: sweep.json and parts/ as it goes (what
// --resume continues from), results.csv and timing.csv at the end as one output set.
#include <functional>
#include <string>
#include <vector>

namespace pulsevs::studies {

struct Study;
struct SweepOptions;
struct SweepReport;

// RunSweep (studies/sweep.h), whose final outputs (results.csv, timing.csv) are one set
// (io/output_set.h) with whatever `finish` writes into the set's staging folder, given as
// its argument, before the commit (the plots drawn from its results.csv): they appear
// together, or, if `finish` throws, not at all. RunSweep(s, o) is RunSweepThen(s, o, {}).
SweepReport RunSweepThen(const Study& s, const SweepOptions& o,
                         const std::function<void(const std::string& staging)>& finish);

// The results.csv header line (with its newline).
std::string SweepCsvHeader();

// What `pulsevs sweep` prints: a JSON object (indented by 2) of the study, the output folder,
// the runs, their wall and CPU time, the workers and their peak memory.
std::string SweepReportJson(const std::string& study, const SweepOptions& o, const SweepReport& r);

// Joins results CSVs (same header) into one sorted by run id; a run id in two inputs is
// an InputError, and so is an input that the manifest of its folder does not list (a file
// left by an earlier command, io::NotCommittedReason). Returns the number of rows.
int MergeSweepCsv(const std::vector<std::string>& inputs, const std::string& out);

}  // namespace pulsevs::studies
