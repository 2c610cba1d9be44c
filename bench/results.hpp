// strata-bench — results: one JSON record per run (nlohmann), the CSV columns drawn from it,
// the baseline ratios that join runs of one scene, merging shards and checking a results folder.
//
// A results folder holds results.json ({"meta": ..., "runs": [...]}), results.csv (one row per
// run, the columns below), stages.csv (one row per run and stage), img/ (each method's image and
// error heat map) and, after charts.py, the charts and index.html. docs/benchmark.md documents
// every field.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace strata::bench {

struct Column {
  const char* name;     // CSV header
  const char* pointer;  // JSON pointer into a run record
  bool optional;        // may be null (not applicable to the run, e.g. a ratio without its baseline)
};

// The columns of results.csv, in order; every run record has every pointer.
const std::vector<Column>& columns();

// Sets each run's ratios against the baselines of the same group and scene: llvmpipe_ms /
// llvmpipe_over_this (llvmpipe's peeling with the same pass budget: an 8-pass run against
// llvmpipe's 8 passes, the others against peeling until done) and cpu_exact_ms /
// cpu_exact_over_this. Null where the baseline is not among `runs`.
void link_baselines(nlohmann::json& runs);

// Writes results.json, results.csv and stages.csv into `dir`.
void write_results(const std::string& dir, const nlohmann::json& meta, const nlohmann::json& runs);

// Reads DIR/results.json. Throws strata::Error naming the file.
nlohmann::json read_results(const std::string& dir);

// Every field of every run present, numbers finite, nulls only in optional columns, the CSV
// matching the JSON; with `same_runs_as`, the same run ids in the same order as that folder; and
// with `exact_max_abs` >= 0, every exact run (abuffer, cpu-exact, peel and dual-peel until done)
// within that max abs error of its abuffer reference. Returns the problems found, one line each
// (empty: all good).
std::vector<std::string> check_results(const std::string& dir, const std::string& same_runs_as = "",
                                       double exact_max_abs = -1);

}  // namespace strata::bench
