#include "results.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "strata/error.hpp"

namespace strata::bench {
namespace fs = std::filesystem;
using nlohmann::json;

const std::vector<Column>& columns() {
  static const std::vector<Column> c = {
      {"index", "/index", false},
      {"id", "/id", false},
      {"group", "/group", false},
      {"scene", "/scene", false},
      {"scene_key", "/scene_key", false},
      {"method", "/method", false},
      {"label", "/label", false},
      {"x", "/x", false},
      {"layers_param", "/params/layers", false},
      {"pattern", "/params/pattern", false},
      {"moments", "/params/moments", false},
      {"tolerance", "/params/tolerance", false},
      {"stencil", "/params/stencil", false},
      {"envmap", "/params/envmap", false},
      {"env_kind", "/params/env_kind", false},
      {"env_size", "/params/env_size", false},
      {"object_scale", "/params/object_scale", false},
      {"reference", "/reference", false},
      {"width", "/width", false},
      {"height", "/height", false},
      {"views", "/views", false},
      {"row_width", "/row_width", true},
      {"repeats", "/repeats", false},
      {"triangles", "/triangles", false},
      {"fragments", "/fragments", false},
      {"max_depth_complexity", "/max_depth_complexity", false},
      {"mean_depth_complexity", "/mean_depth_complexity", false},
      {"passes", "/passes", false},
      {"layers", "/layers", false},
      {"ms_median", "/ms/median", false},
      {"ms_min", "/ms/min", false},
      {"ms_max", "/ms/max", false},
      {"warmup_frame_ms", "/warmup/frame_ms", false},
      {"warmup_wall_ms", "/warmup/wall_ms", false},
      {"fragments_per_second", "/fragments_per_second", false},
      {"streaming_bound_fps", "/streaming_bound_fps", false},
      {"fraction_of_bound", "/fraction_of_bound", false},
      {"device_bytes", "/device_bytes", true},
      {"fragment_bytes", "/fragment_bytes", true},
      {"rmse", "/error/rmse", false},
      {"psnr_db", "/error/psnr_db", false},
      {"max_abs", "/error/max_abs", false},
      {"over_1_255", "/error/over_1_255", false},
      {"ssim", "/error/ssim", false},
      {"repeat_identical", "/repeat_identical", false},
      {"llvmpipe_ms", "/llvmpipe_ms", true},
      {"llvmpipe_over_this", "/llvmpipe_over_this", true},
      {"cpu_exact_ms", "/cpu_exact_ms", true},
      {"cpu_exact_over_this", "/cpu_exact_over_this", true},
      {"image", "/image", false},
      {"heat_map", "/heat_map", false},
  };
  return c;
}

void link_baselines(json& runs) {
  // (group, scene key, llvmpipe layers) → ms; (group, scene key) → cpu ms
  std::map<std::string, double> gl, cpu;
  for (const json& r : runs) {
    std::string k = r.at("group").get<std::string>() + "|" + r.at("scene_key").get<std::string>();
    if (r.at("method") == "llvmpipe-peel") gl[k + "|" + std::to_string(r.at("params").at("layers").get<int>())] = r.at("ms").at("median");
    if (r.at("method") == "cpu-exact") cpu[k] = r.at("ms").at("median");
  }
  for (json& r : runs) {
    std::string k = r.at("group").get<std::string>() + "|" + r.at("scene_key").get<std::string>();
    const std::string method = r.at("method");
    const double ms = r.at("ms").at("median");
    r["llvmpipe_ms"] = nullptr;
    r["llvmpipe_over_this"] = nullptr;
    r["cpu_exact_ms"] = nullptr;
    r["cpu_exact_over_this"] = nullptr;
    if (r.at("reference") != "abuffer") continue;
    bool budget8 = r.at("params").at("layers").get<int>() == 8 &&
                   (method == "peel" || method == "peel-classic" || method == "dual-peel" || method == "llvmpipe-peel");
    auto g = gl.find(k + "|" + (budget8 ? "8" : "0"));
    if (g != gl.end() && ms > 0) {
      r["llvmpipe_ms"] = g->second;
      r["llvmpipe_over_this"] = g->second / ms;
    }
    auto c = cpu.find(k);
    if (c != cpu.end() && ms > 0) {
      r["cpu_exact_ms"] = c->second;
      r["cpu_exact_over_this"] = c->second / ms;
    }
  }
}

namespace {

std::string csv_cell(const json& v) {
  if (v.is_null()) return "";
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_integer() || v.is_number_unsigned()) return v.dump();
  if (v.is_number()) {
    char b[40];
    std::snprintf(b, sizeof b, "%.9g", v.get<double>());
    return b;
  }
  std::string s = v.is_string() ? v.get<std::string>() : v.dump();
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  f.close();
  if (!f) throw Error(path.string() + ": cannot write the file");
}

// Splits one CSV line (RFC 4180 quoting, no embedded newlines).
std::vector<std::string> csv_split(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') out.back() += '"', ++i;
      else if (c == '"') quoted = false;
      else out.back() += c;
    } else if (c == '"') quoted = true;
    else if (c == ',') out.emplace_back();
    else out.back() += c;
  }
  return out;
}

std::string header_line() {
  std::string h;
  for (size_t i = 0; i < columns().size(); ++i) {
    if (i) h += ',';
    h += columns()[i].name;
  }
  return h;
}

void check_value(const json& v, bool optional, const std::string& where, std::vector<std::string>& problems) {
  if (v.is_null()) {
    if (!optional) problems.push_back(where + ": null in a required field");
  } else if (v.is_number_float() && !std::isfinite(v.get<double>())) {
    problems.push_back(where + ": not finite");
  }
}

}  // namespace

void write_results(const std::string& dir, const json& meta, const json& runs) {
  fs::create_directories(dir);
  write_file(fs::path(dir) / "results.json", json{{"meta", meta}, {"runs", runs}}.dump(1) + "\n");
  std::string csv;
  csv += header_line() + "\n";
  std::string stages = "index,id,stage,launches,ms_median,ms_min,ms_max\n";
  for (const json& r : runs) {
    for (size_t i = 0; i < columns().size(); ++i) {
      json::json_pointer p(columns()[i].pointer);
      if (i) csv += ',';
      csv += csv_cell(r.contains(p) ? r.at(p) : json());
    }
    csv += "\n";
    for (const json& s : r.at("stages"))
      stages += csv_cell(r.at("index")) + "," + csv_cell(r.at("id")) + "," + csv_cell(s.at("name")) + "," +
                csv_cell(s.at("launches")) + "," + csv_cell(s.at("ms").at("median")) + "," +
                csv_cell(s.at("ms").at("min")) + "," + csv_cell(s.at("ms").at("max")) + "\n";
  }
  write_file(fs::path(dir) / "results.csv", csv);
  write_file(fs::path(dir) / "stages.csv", stages);
}

json read_results(const std::string& dir) {
  fs::path p = fs::path(dir) / "results.json";
  std::ifstream f(p);
  if (!f) throw Error(p.string() + ": cannot read the file");
  try {
    json j = json::parse(f);
    if (!j.contains("meta") || !j.contains("runs") || !j.at("runs").is_array())
      throw Error(p.string() + ": not a strata-bench results file (needs 'meta' and 'runs')");
    return j;
  } catch (const json::exception& e) {
    throw Error(p.string() + ": " + e.what());
  }
}

std::vector<std::string> check_results(const std::string& dir, const std::string& same_runs_as, double exact_max_abs) {
  std::vector<std::string> problems;
  json j = read_results(dir);
  const json& runs = j.at("runs");
  const std::string file = (fs::path(dir) / "results.json").string();
  for (const char* m : {"/suite", "/shard", "/machine/hostname", "/machine/cpu_model", "/machine/cores",
                        "/device/name", "/device/driver", "/pocl_version", "/git/revision", "/kernel_build/cold_ms",
                        "/kernel_build/cached_ms", "/kernel_build/this_process_ms", "/streaming_bound/fragments_per_second"}) {
    json::json_pointer p(m);
    if (!j.at("meta").contains(p)) problems.push_back(file + ": meta" + m + " missing");
    else check_value(j.at("meta").at(p), false, file + ": meta" + m, problems);
  }
  if (runs.empty()) problems.push_back(file + ": no runs");
  for (size_t i = 0; i < runs.size(); ++i) {
    const json& r = runs[i];
    std::string where = file + ": run " + std::to_string(i) + " (" + r.value("id", "?") + ")";
    for (const Column& c : columns()) {
      json::json_pointer p(c.pointer);
      if (!r.contains(p)) problems.push_back(where + ": " + c.pointer + " missing");
      else check_value(r.at(p), c.optional, where + ": " + c.pointer, problems);
    }
    if (!r.contains("stages") || !r.at("stages").is_array()) {
      problems.push_back(where + ": /stages missing");
    } else {
      for (const json& s : r.at("stages"))
        for (const char* m : {"/ms/median", "/ms/min", "/ms/max", "/launches"}) {
          json::json_pointer p(m);
          if (!s.contains(p)) problems.push_back(where + ": stage " + s.value("name", "?") + m + " missing");
          else check_value(s.at(p), false, where + ": stage " + m, problems);
        }
    }
    if (r.contains("image") && r.at("image").is_string() && !r.at("image").get<std::string>().empty())
      for (const char* k : {"image", "heat_map"})
        if (!fs::exists(fs::path(dir) / r.at(k).get<std::string>()))
          problems.push_back(where + ": " + k + " file " + r.at(k).get<std::string>() + " missing");
  }
  if (exact_max_abs >= 0)
    for (const json& r : runs) {
      const std::string m = r.value("method", "");
      const json& p = r.at("params");
      bool until_done = p.value("layers", -1) == 0 && p.value("tolerance", -1.0) == 0.0;
      bool exact = m == "abuffer" || m == "cpu-exact" || ((m == "peel" || m == "dual-peel") && until_done);
      if (!exact || r.value("reference", "") != "abuffer") continue;
      double e = r.at("error").value("max_abs", 1e300);
      if (!(e <= exact_max_abs)) {
        char b[64];
        std::snprintf(b, sizeof b, "%.3g", e);
        problems.push_back(file + ": run " + r.value("id", "?") + ": an exact method is " + b +
                           " (max abs) off its abuffer reference, more than " + std::to_string(exact_max_abs));
      }
    }
  // The CSV: the header, one row per run with every column, the same id and numbers finite.
  fs::path csv_path = fs::path(dir) / "results.csv";
  std::ifstream csv(csv_path);
  if (!csv) {
    problems.push_back(csv_path.string() + ": cannot read the file");
  } else {
    std::string line;
    std::getline(csv, line);
    if (line != header_line()) problems.push_back(csv_path.string() + ":1: header differs from the column list");
    size_t row = 0;
    while (std::getline(csv, line)) {
      std::string where = csv_path.string() + ":" + std::to_string(row + 2);
      auto cells = csv_split(line);
      if (cells.size() != columns().size()) {
        problems.push_back(where + ": " + std::to_string(cells.size()) + " cells, expected " + std::to_string(columns().size()));
      } else if (row < runs.size()) {
        if (cells[1] != runs[row].value("id", "")) problems.push_back(where + ": id differs from results.json");
        for (size_t c = 0; c < cells.size(); ++c) {
          const json& v = runs[row].at(json::json_pointer(columns()[c].pointer));
          if (!v.is_number()) continue;
          char* end = nullptr;
          double d = std::strtod(cells[c].c_str(), &end);
          if (cells[c].empty() || *end != '\0' || !std::isfinite(d))
            problems.push_back(where + ": column " + columns()[c].name + " is not a finite number ('" + cells[c] + "')");
        }
      }
      ++row;
    }
    if (row != runs.size())
      problems.push_back(csv_path.string() + ": " + std::to_string(row) + " rows for " + std::to_string(runs.size()) + " runs");
  }
  if (!same_runs_as.empty()) {
    json other = read_results(same_runs_as).at("runs");
    std::vector<std::string> a, b;
    for (const json& r : runs) a.push_back(r.value("id", ""));
    for (const json& r : other) b.push_back(r.value("id", ""));
    if (a != b) {
      size_t k = 0;
      while (k < a.size() && k < b.size() && a[k] == b[k]) ++k;
      problems.push_back(file + ": runs differ from " + same_runs_as + " (" + std::to_string(a.size()) + " against " +
                         std::to_string(b.size()) + " runs; first difference at position " + std::to_string(k) + ")");
    }
  }
  return problems;
}

}  // namespace strata::bench
