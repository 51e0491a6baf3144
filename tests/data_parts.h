// The small parts the repo carries in data/, read for the tests.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "io.h"
#include "types.h"

namespace hexsort::testing {

// data/<name> read as it is; a failed read fails the test and gives an empty mesh.
inline SurfaceMesh data_part(const std::string& name) {
  auto m = read_surface(std::string(HEXSORT_DATA_DIR) + "/" + name);
  EXPECT_TRUE(m.ok()) << m.status().message();
  return m.ok() ? *m : SurfaceMesh{};
}

}  // namespace hexsort::testing
