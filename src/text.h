// Numbers in messages and reasons.
#pragma once

#include <cstdio>
#include <string>

namespace hexsort {

// `x` as printf's "%.<digits>g" writes it: "0.5", "1e+07", "0.358" (digits 3).
inline std::string g_text(double x, int digits = 6) {
  char text[40];
  std::snprintf(text, sizeof text, "%.*g", digits, x);
  return text;
}

}  // namespace hexsort
