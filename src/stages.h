// Stage files for ParaView: what the sorting found, as VTK XML meshes.
#pragma once

#include <string>

#include "pipeline.h"

namespace hexsort {

// The tet mesh in the part's frame with cell data label, prism, block, block_kind.
CellMesh tets_stage(const Analysis& analysis);
// Only the primary prism tets, with prism id, kind and position in the stack.
CellMesh prisms_stage(const Analysis& analysis);
// The surface with cell data patch and kind (0 extrusion, 1 edge, 2 captive) and pair.
CellMesh patches_stage(const Analysis& analysis);
// The rails as lines with rail and prism ids.
CellMesh rails_stage(const Analysis& analysis);

// Writes tets.vtu, prisms.vtu, patches.vtu and rails.vtu into `dir` (created if missing).
Status write_stage_files(const std::string& dir, const Analysis& analysis);

}  // namespace hexsort
