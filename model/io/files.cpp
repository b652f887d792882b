#include "io/files.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace slv {

std::string read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": missing or unreadable");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write_file_bytes(const std::string& path, const void* data, size_t size) {
  const auto write = [&](const std::string& to) {
    std::ofstream out(to, std::ios::binary | std::ios::trunc);
    out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
    out.close();
    return bool(out);
  };
  // A link, a device or a pipe (/dev/stdout) is written as it is: replacing it would cut it off
  // from what it leads to.
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::symlink_status(path, ec);
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
    if (!write(path)) throw std::runtime_error(path + ": cannot be written");
    return;
  }
  // A file is written aside and renamed over the old one, so that a process killed while
  // writing (a training's checkpoint, an evaluation's result) leaves the old file or the new
  // one, never a part of one.
  const std::string partial = path + ".partial";
  if (!write(partial) || std::rename(partial.c_str(), path.c_str()) != 0) {
    std::remove(partial.c_str());
    throw std::runtime_error(path + ": cannot be written");
  }
}

std::string sequence_file_name(size_t i) {
  std::string number = std::to_string(i);
  number.insert(0, number.size() < 3 ? 3 - number.size() : 0, '0');
  return "seq_" + number + ".safetensors";
}

}  // namespace slv
