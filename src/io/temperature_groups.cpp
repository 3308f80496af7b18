/// \file temperature_groups.cpp
/// Positions grouped by soak temperature (temperature_groups.hpp).

#include "io/temperature_groups.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "io/input_error.hpp"
#include "io/shortest_text.hpp"

namespace balcal::app {

std::vector<TemperatureGroup> group_by_temperature(const std::vector<TurntableData>& files,
                                                   double tolerance_c) {
  struct Entry {
    double temperature_c;
    std::size_t file;
    std::size_t position;
  };
  std::vector<Entry> entries;
  const TurntableData* with = nullptr;
  const TurntableData* without = nullptr;
  for (std::size_t f = 0; f < files.size(); ++f) {
    (files[f].has_temperature ? with : without) = &files[f];
    if (!files[f].has_temperature) continue;
    for (std::size_t p = 0; p < files[f].positions.size(); ++p)
      entries.push_back({files[f].positions[p].mean_temperature_c, f, p});
  }
  if (with == nullptr) return {};
  if (without != nullptr) {
    throw InputError(without->source, 0, "temperature_c",
                     fmt::format("no temperature_c column, while {} has one: grouping the "
                                 "rows by temperature needs the temperature of every row (give "
                                 "every file the column, or none)",
                                 with->source));
  }
  std::stable_sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    return a.temperature_c < b.temperature_c;
  });
  std::vector<TemperatureGroup> groups;
  std::vector<double> row_sum;
  std::vector<long> row_count;
  std::vector<std::vector<long>> part_of;  // per group, per file: index into parts, −1: none
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const Entry& e = entries[i];
    const TurntablePosition& p = files[e.file].positions[e.position];
    if (i == 0 || e.temperature_c - entries[i - 1].temperature_c > tolerance_c) {
      TemperatureGroup g;
      g.min_temperature_c = p.min_temperature_c;
      g.max_temperature_c = p.max_temperature_c;
      groups.push_back(std::move(g));
      row_sum.push_back(0);
      row_count.push_back(0);
      part_of.emplace_back(files.size(), -1);
    }
    TemperatureGroup& g = groups.back();
    g.min_temperature_c = std::min(g.min_temperature_c, p.min_temperature_c);
    g.max_temperature_c = std::max(g.max_temperature_c, p.max_temperature_c);
    row_sum.back() += p.temperature_sum_c;
    row_count.back() += p.temperature_count;
    long& part = part_of.back()[e.file];
    if (part < 0) {
      part = static_cast<long>(g.parts.size());
      TurntableData d;
      d.source = files[e.file].source;
      d.comments = files[e.file].comments;
      d.has_temperature = true;
      g.parts.push_back(std::move(d));
    }
    TurntableData& d = g.parts[static_cast<std::size_t>(part)];
    d.positions.push_back(p);
    d.row_count += p.reading_count;
  }
  for (std::size_t k = 0; k < groups.size(); ++k) {
    groups[k].temperature_c = std::round(row_sum[k] / static_cast<double>(row_count[k]) * 10) / 10;
    // Each file's positions in file order, as build_dataset expects them.
    for (TurntableData& d : groups[k].parts) {
      std::stable_sort(d.positions.begin(), d.positions.end(),
                       [](const TurntablePosition& a, const TurntablePosition& b) {
                         return a.first_line < b.first_line;
                       });
    }
  }
  return groups;
}

std::string describe_temperature(double temperature_c, double min_temperature_c,
                                 double max_temperature_c) {
  return fmt::format("{} °C (rows {} to {} °C)", format_shortest(temperature_c),
                     format_shortest(min_temperature_c), format_shortest(max_temperature_c));
}

std::string describe_temperature_grid(const std::vector<TemperatureGroup>& groups) {
  std::string text;
  for (const TemperatureGroup& g : groups) {
    if (!text.empty()) text += ", ";
    text += describe_temperature(g.temperature_c, g.min_temperature_c, g.max_temperature_c);
  }
  return text;
}

}  // namespace balcal::app
