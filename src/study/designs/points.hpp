#pragma once
// kind = "points" (implied by a points key): explicit design points from a CSV file,
//   points = "design.csv"        relative to the study file
// whose first row names one dotted case path per column and every further row is one point
// (integers, decimal numbers, true/false, or text). Blank lines and lines starting with '#' are
// skipped; quoting follows RFC 4180 (Boost.Tokenizer's escaped_list_separator).
#include "study/design.hpp"

namespace motopt::study {

DesignPoints expand_points(const DesignInput& in);

}  // namespace motopt::study
