// Small order statistics shared by the solver's steps (robust starts, noise scales, checks).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace rigcal {

// The median (the upper one of an even count); NaN when `v` is empty. Takes a copy: nth_element reorders.
inline double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// A normal scatter's standard deviation from values that may hold a few outliers and may be quantised
// (most of them equal, where a MAD reads 0): the standard deviation within their 1st-99th percentiles,
// over 0.9346 (a normal's there). Sorts `v`. NaN with fewer than 20 values.
inline double TrimmedStandardDeviation(std::vector<double>* v) {
  if (v->size() < 20) return NAN;
  std::sort(v->begin(), v->end());
  const size_t cut = v->size() / 100;
  double sum = 0, sq = 0;
  for (size_t i = cut; i + cut < v->size(); ++i) sum += (*v)[i], sq += (*v)[i] * (*v)[i];
  const double n = static_cast<double>(v->size() - 2 * cut), var = std::max(0.0, sq / n - (sum / n) * (sum / n));
  return std::sqrt(var) / 0.9346;
}

}  // namespace rigcal
