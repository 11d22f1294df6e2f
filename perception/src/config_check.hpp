// Configure-time checks shared by the stages: one message form for every bad field.
#pragma once

#include <cstdio>
#include <stdexcept>
#include <string>

namespace foresight::perception::internal {

// Throws std::invalid_argument("perception config: <field> is <value>, expected <expected>")
// unless `ok`. NaN fails every comparison, so `ok` expressions reject it by construction.
inline void RequireConfig(bool ok, const char* field, double value, const char* expected) {
  if (ok) return;
  char text[256];
  std::snprintf(text, sizeof text, "perception config: %s is %g, expected %s", field, value, expected);
  throw std::invalid_argument(text);
}

}  // namespace foresight::perception::internal
