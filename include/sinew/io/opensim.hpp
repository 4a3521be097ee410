// Motion for OpenSim users: a table of columns by name over time as an OpenSim Storage file
// (.mot / .sto, version 1): the name, `version=1`, `nRows`, `nColumns`, `inDegrees`, `endheader`,
// then a tab-separated line of labels starting with `time` and one line a row. OpenSim's GUI opens
// it (File > Load Motion; its coordinates by name), and its Python tools read it
// (opensim.TimeSeriesTable). Written to a temporary name and renamed when complete (io/file.hpp).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "sinew/core/error.hpp"
#include "sinew/io/file.hpp"

namespace sinew::io {

/// A table for write_storage: the column labels (without `time`) and one row a time.
struct StorageTable {
  std::string name = "sinew";  ///< the file's first line
  bool in_degrees = true;      ///< the angles in the table are in degrees (`inDegrees=yes`)
  std::vector<std::string> labels;
  std::vector<double> times;
  std::vector<std::vector<double>> rows;  ///< labels.size() values each

  /// Appends a row at time t; throws InvalidInput for a row of the wrong length, a time that is
  /// not finite or not after the last, or a value that is not finite.
  void add(double t, std::vector<double> values) {
    sinew::detail::require(values.size() == labels.size(), "StorageTable::add: " + std::to_string(values.size()) +
                                                               " values for " + std::to_string(labels.size()) +
                                                               " columns");
    sinew::detail::require(
        std::isfinite(t) && (times.empty() || t > times.back()),
        "StorageTable::add: the time " + std::to_string(t) + " s is not finite or not after the last");
    for (std::size_t i = 0; i < values.size(); ++i)
      sinew::detail::require(std::isfinite(values[i]), "StorageTable::add: column '" + labels[i] +
                                                           "' at t = " + std::to_string(t) + " s is not finite");
    times.push_back(t);
    rows.push_back(std::move(values));
  }
};

/// Writes `table` as an OpenSim Storage file. Throws InvalidInput for a label that is empty,
/// `time`, repeated, or holds whitespace (OpenSim splits the labels' line on it), or a name with
/// a line break; OutputError where the file cannot be written.
inline void write_storage(const std::filesystem::path& path, const StorageTable& table) {
  sinew::detail::require(table.name.find_first_of("\r\n") == std::string::npos,
                         "write_storage: the name must be one line, got '" + table.name + "'");
  for (std::size_t i = 0; i < table.labels.size(); ++i) {
    const std::string& l = table.labels[i];
    sinew::detail::require(!l.empty() && l.find_first_of(" \t\r\n\v\f") == std::string::npos && l != "time",
                           "write_storage: column label '" + l + "' must be a word without whitespace, and not 'time'");
    for (std::size_t j = 0; j < i; ++j)
      sinew::detail::require(table.labels[j] != l, "write_storage: column label '" + l + "' appears twice");
  }
  std::string s = table.name + "\nversion=1\nnRows=" + std::to_string(table.rows.size()) +
                  "\nnColumns=" + std::to_string(table.labels.size() + 1) +
                  "\ninDegrees=" + (table.in_degrees ? "yes" : "no") + "\nendheader\ntime";
  for (const std::string& l : table.labels) s += "\t" + l;
  s += "\n";
  char cell[32];
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    std::snprintf(cell, sizeof cell, "%.9g", table.times[r]);
    s += cell;
    for (double v : table.rows[r]) {
      std::snprintf(cell, sizeof cell, "\t%.9g", v);
      s += cell;
    }
    s += "\n";
  }
  write_bytes(path, std::vector<std::uint8_t>(s.begin(), s.end()));
}

}  // namespace sinew::io
