// The JSON report of a run: the figures later issues and scripts rely on.
#pragma once

#include <nlohmann/json.hpp>

#include "pipeline.h"

namespace hexsort {

// input, validation, surface (after prepare), affine, delaunay, labels, prisms, rails, patches,
// extrusion_pairs, secondary_prisms, ducts, cables, degeneracies, timings.
nlohmann::json make_report(const Analysis& analysis);

// Writes `report` (pretty, 2 spaces) atomically.
Status write_report(const std::string& path, const nlohmann::json& report);

}  // namespace hexsort
