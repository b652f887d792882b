#include "io/files.h"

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
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) throw std::runtime_error(path + ": cannot be written");
}

std::string sequence_file_name(size_t i) {
  std::string number = std::to_string(i);
  number.insert(0, number.size() < 3 ? 3 - number.size() : 0, '0');
  return "seq_" + number + ".safetensors";
}

}  // namespace slv
