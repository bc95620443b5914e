#pragma once
// kind = "grid": the Cartesian product of [grid.axes] (one axis per field: a list, or
// {range = [start, stop, step]}, {linspace = [a, b, n]}, {logspace = [a, b, n]} for 10^a … 10^b),
// with each [[grid.zip]] (fields varied together, equal lengths) one more axis; the last axis
// varies fastest. Axes keep the order of the study file.
#include "study/design.hpp"

namespace motopt::study {

DesignPoints expand_grid(const DesignInput& in);

}  // namespace motopt::study
