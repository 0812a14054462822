#include "ehlc/fuzzy/partition.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ehlc::fuzzy {
namespace {

void check_name(const std::string& name) { check_variable_name(name, "input variable"); }

void check_count(const std::string& name, std::size_t sets) {
  if (sets < kMinSetsPerInput || sets > kMaxSetsPerInput) {
    throw std::invalid_argument("input '" + name + "': " + std::to_string(sets) +
                                " fuzzy sets requested; the number must be between " +
                                std::to_string(kMinSetsPerInput) + " and " + std::to_string(kMaxSetsPerInput));
  }
}

}  // namespace

void check_variable_name(const std::string& name, const char* role) {
  if (name.empty()) throw std::invalid_argument(std::string(role) + " has an empty name");
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
    if (!ok) {
      throw std::invalid_argument(std::string(role) + " name '" + name + "' may contain only letters, digits and '_'");
    }
  }
  if (name.size() > 64)
    throw std::invalid_argument(std::string(role) + " name '" + name + "' is longer than 64 characters");
  if (name.front() >= '0' && name.front() <= '9') {
    throw std::invalid_argument(std::string(role) + " name '" + name + "' must not start with a digit");
  }
}

Partition::Partition(std::string name, std::vector<double> centres, bool uniform)
    : uniform_(uniform),
      last_pair_(static_cast<std::uint32_t>(centres.size() - 2)),
      min_(centres.front()),
      inv_step_(uniform ? static_cast<double>(centres.size() - 1) / (centres.back() - centres.front()) : 0.0),
      last_coordinate_(static_cast<double>(centres.size() - 1)),
      max_(centres.back()),
      centres_(std::move(centres)),
      name_(std::move(name)) {}

Partition Partition::uniform(std::string name, double min, double max, std::size_t sets) {
  check_name(name);
  check_count(name, sets);
  if (!std::isfinite(min) || !std::isfinite(max)) {
    throw std::invalid_argument("input '" + name + "': range bounds must be finite");
  }
  if (!(max > min)) {
    throw std::invalid_argument("input '" + name + "': range [" + std::to_string(min) + ", " + std::to_string(max) +
                                "] is empty; max must exceed min");
  }
  const double step = (max - min) / static_cast<double>(sets - 1);
  if (!std::isfinite(max - min) || !std::isfinite(static_cast<double>(sets - 1) / (max - min)) || !(step > 0.0)) {
    throw std::invalid_argument("input '" + name + "': range [" + std::to_string(min) + ", " + std::to_string(max) +
                                "] is too wide or too narrow to divide into " + std::to_string(sets) + " sets");
  }
  std::vector<double> centres(sets);
  for (std::size_t k = 0; k < sets; ++k) centres[k] = min + step * static_cast<double>(k);
  centres.back() = max;  // exact end point, whatever the rounding of the steps
  return Partition(std::move(name), std::move(centres), true);
}

Partition Partition::from_centres(std::string name, std::vector<double> centres) {
  check_name(name);
  check_count(name, centres.size());
  for (std::size_t k = 0; k < centres.size(); ++k) {
    if (!std::isfinite(centres[k])) {
      throw std::invalid_argument("input '" + name + "': centre " + std::to_string(k) + " is not finite");
    }
    if (k > 0 && !(centres[k] > centres[k - 1])) {
      throw std::invalid_argument("input '" + name + "': centres must increase strictly, but centre " +
                                  std::to_string(k) + " (" + std::to_string(centres[k]) + ") does not exceed centre " +
                                  std::to_string(k - 1) + " (" + std::to_string(centres[k - 1]) + ")");
    }
  }
  return Partition(std::move(name), std::move(centres), false);
}

// [rt-begin] inference, every tick
Activation Partition::activate_nonuniform(double x) const noexcept {
  if (!(x > centres_.front())) return {0, 0.0};
  if (!(x < max_)) return {last_pair_, 1.0};
  // Here c_0 < x < c_{N-1}: find k with c_k <= x < c_{k+1}.
  const auto it = std::upper_bound(centres_.begin(), centres_.end(), x);
  auto k = static_cast<std::uint32_t>(it - centres_.begin()) - 1U;
  if (k > last_pair_) k = last_pair_;
  const double frac = (x - centres_[k]) / (centres_[k + 1] - centres_[k]);
  return {k, frac < 1.0 ? frac : 1.0};
}
// [rt-end]

double Partition::membership(std::size_t set, double x) const noexcept {
  const std::size_t n = centres_.size();
  if (set >= n) return 0.0;
  const double c = centres_[set];
  if (x <= c) {
    if (set == 0) return 1.0;
    const double left = centres_[set - 1];
    return x <= left ? 0.0 : (x - left) / (c - left);
  }
  if (set == n - 1) return 1.0;
  const double right = centres_[set + 1];
  return x >= right ? 0.0 : (right - x) / (right - c);
}

}  // namespace ehlc::fuzzy
