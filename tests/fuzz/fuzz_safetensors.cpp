// libFuzzer target for the safetensors parser. Rejecting an input with SafetensorsError is the
// expected outcome for garbage; any other exception, crash or sanitizer report is a bug.
#include <cstring>

#include "io/safetensors.h"

namespace {

bool same_bits(const slv::Tensor& a, const slv::Tensor& b) {
  // memcmp must not see the null data pointer of an empty Eigen array.
  return a.shape == b.shape && a.numel() == b.numel() &&
         (a.numel() == 0 || std::memcmp(a.ptr(), b.ptr(), sizeof(float) * a.numel()) == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  slv::SafetensorsFile file;
  try {
    file = slv::parse_safetensors(data, size);
  } catch (const slv::SafetensorsError&) {
    return 0;
  }
  // Whatever parses must survive an F32 round trip through the writer bit for bit (F16, BF16 and U8
  // widen to float exactly), so the writer is fuzzed too.
  const std::vector<uint8_t> bytes =
      slv::serialize_safetensors(file.tensors, file.metadata, slv::DType::F32);
  const slv::SafetensorsFile again = slv::parse_safetensors(bytes.data(), bytes.size());
  if (again.metadata != file.metadata || again.tensors.size() != file.tensors.size()) {
    __builtin_trap();
  }
  for (const auto& [name, tensor] : file.tensors) {
    const auto it = again.tensors.find(name);
    if (it == again.tensors.end() || !same_bits(tensor, it->second)) __builtin_trap();
  }
  return 0;
}
