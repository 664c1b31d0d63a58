// Confidence intervals for means and paired differences (Student's t).
#pragma once

#include <span>

namespace skysep {

// The p-quantile of Student's t with `dof` degrees of freedom (dof >= 1, 0 < p < 1).
double StudentTQuantile(double p, double dof);

// A mean with its two-sided t interval. With n < 2 (or zero spread) the interval is the mean
// itself; `valid` says whether it was estimated from a spread (n >= 2).
struct MeanInterval {
  double mean = 0;
  double low = 0;
  double high = 0;
  double sd = 0;  // sample standard deviation (n - 1)
  int n = 0;
  bool valid = false;
};

// mean +- t_{(1 + level) / 2, n - 1} sd / sqrt(n).
MeanInterval TInterval(std::span<const double> values, double level = 0.95);

// The interval of the mean of a[i] - b[i] (a paired t interval); a and b must be equally long.
MeanInterval PairedTInterval(std::span<const double> a, std::span<const double> b,
                             double level = 0.95);

// The q-quantile (0 <= q <= 1) by linear interpolation between order statistics (numpy's
// default); NaN for an empty series.
double Quantile(std::span<const double> values, double q);

}  // namespace skysep
