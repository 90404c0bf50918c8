#pragma once

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "error.h"

namespace grasp {

// Reads DIR/model.json and returns `read(json)`. Throws invalid_input naming the file when it
// cannot be read or parsed, or when `read` throws (a missing or mistyped field, or an Error).
template <typename Read>
auto read_model_json(const std::string& directory, Read&& read) {
  const std::string path = directory + "/model.json";
  std::ifstream file(path);
  if (!file) throw Error(ErrorCode::kInvalidInput, "cannot read " + path);
  try {
    return std::forward<Read>(read)(nlohmann::json::parse(file));
  } catch (const nlohmann::json::exception& e) {
    throw Error(ErrorCode::kInvalidInput, path + ": " + e.what());
  } catch (const Error& e) {
    throw Error(e.code(), path + ": " + e.what());
  }
}

}  // namespace grasp
