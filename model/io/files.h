// Whole-file reads and writes for the dataset folders, with errors that name the file.
#pragma once

#include <cstddef>
#include <string>

namespace slv {

// Throws std::runtime_error "<path>: missing or unreadable".
std::string read_file_bytes(const std::string& path);
// Replaces the file whole: written to "<path>.partial" first and renamed, so an interrupted write
// leaves the old file. A symbolic link, a device or a pipe is written in place. Throws
// std::runtime_error "<path>: cannot be written".
void write_file_bytes(const std::string& path, const void* data, size_t size);

// "seq_007.safetensors" for i = 7: the sequence files of a dataset folder, three digits at least.
std::string sequence_file_name(size_t i);

}  // namespace slv
