// The whole-body example directory and a reader for its problem files (tests only).
#pragma once

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace vcmp::test {

inline const std::string kDir = std::string(VCMP_SOURCE_DIR) + "/examples/whole_body/";

inline nlohmann::json read(const std::string& name) {
  std::ifstream f(kDir + name);
  return nlohmann::json::parse(f);
}

}  // namespace vcmp::test
