// Reading and writing the safetensors format (huggingface/safetensors).
//
// Layout: an 8-byte little-endian header length N, N bytes of JSON mapping each tensor name to
// {"dtype", "shape", "data_offsets"} (plus an optional "__metadata__" string map), then the packed
// little-endian, row-major data buffer. The reader validates like the reference Rust reader and
// converts F32, F16, BF16 and U8 data to float32 tensors; the writer emits F32, F16 or U8, chosen
// per tensor.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "autodiff/tensor.h"

namespace slv {

// Every malformed input or unsupported request is reported with this type, so callers (and the
// fuzz target) can tell format errors from bugs.
class SafetensorsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Element types in a file. All four can be read; F32, F16 and U8 can be written. U8 holds 8-bit
// data such as camera images: the writer takes integers 0..255 and refuses anything else.
enum class DType { F32, F16, BF16, U8 };

// Tensors are keyed by name: names are unique in the format, and the order of entries in a file
// carries no meaning (the data order follows the offsets), so a map gives lookup without losing
// anything.
struct SafetensorsFile {
  std::map<std::string, Tensor> tensors;
  std::map<std::string, std::string> metadata;
};

// Parses a whole file held in memory; throws SafetensorsError on any malformed input.
SafetensorsFile parse_safetensors(const uint8_t* data, size_t size);
SafetensorsFile load_safetensors(const std::string& path);

// A tensor to write and the element type it is stored as (F16 rounds to nearest even).
struct StoredTensor {
  const Tensor* tensor;
  DType dtype;
};

// Tensors are laid out as the reference writer does: by element size, largest first, then by name.
// Throws SafetensorsError for an unwritable dtype, a shape that does not fit the data, U8 values
// that are not integers 0..255, or names and metadata that are not valid UTF-8.
std::vector<uint8_t> serialize_safetensors(const std::map<std::string, StoredTensor>& tensors,
                                           const std::map<std::string, std::string>& metadata);
void save_safetensors(const std::string& path, const std::map<std::string, StoredTensor>& tensors,
                      const std::map<std::string, std::string>& metadata);

// The same with one element type for every tensor.
std::vector<uint8_t> serialize_safetensors(const std::map<std::string, Tensor>& tensors,
                                           const std::map<std::string, std::string>& metadata,
                                           DType dtype);
void save_safetensors(const std::string& path, const std::map<std::string, Tensor>& tensors,
                      const std::map<std::string, std::string>& metadata, DType dtype);

// IEEE 754 half-precision conversions, exposed for tests and for callers that store F16 directly.
float half_to_float(uint16_t bits);
uint16_t float_to_half(float value);

}  // namespace slv
