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

}  // namespace rigcal
