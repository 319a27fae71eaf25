// Sorting the few elements the plant orders at sensor rate.
#pragma once

#include <iterator>
#include <utility>

namespace sail::vehicle_model {

// A stable insertion sort: for the dozen radar objects or detector crossings sorted 10-20
// times a simulated second it beats std::stable_sort, which allocates a buffer per call.
template <typename It, typename Less>
void small_stable_sort(It first, It last, Less less) {
  if (first == last) return;
  for (It i = std::next(first); i != last; ++i) {
    auto value = std::move(*i);
    It j = i;
    for (; j != first && less(value, *std::prev(j)); --j) *j = std::move(*std::prev(j));
    *j = std::move(value);
  }
}

}  // namespace sail::vehicle_model
