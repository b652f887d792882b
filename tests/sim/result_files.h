// Reading the files an `slv-sim` run wrote, for the tests that check them.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "io/files.h"

namespace slv::sim {

// Throws std::runtime_error naming the file when it is missing.
inline std::string read_text(const std::filesystem::path& path) {
  return read_file_bytes(path.string());
}

inline nlohmann::json read_json(const std::filesystem::path& path) {
  return nlohmann::json::parse(read_text(path));
}

}  // namespace slv::sim
